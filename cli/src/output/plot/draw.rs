//! Drawing the plot area with plotters: the stage bands, the mesh and both y axes, the frame,
//! the series and the band labels, then the legend below.

use super::layout::{usable, Layout};
use super::legend::draw_legend;
use super::style::{
    series_style, text_width, BAND_ALPHA, BAND_FILLS, DESC_SIZE, DOT_RADIUS, FONT, LABEL_SIZE,
    LEGEND_ROW, MARK_RADIUS, TITLE_SIZE,
};
use super::{Axis, Chart, Marks};
use crate::output::xml::clean;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;

/// Draws `chart` with its `layout` on `root`: title, plot area, legend.
pub(super) fn draw(
    root: &DrawingArea<SVGBackend, Shift>,
    chart: &Chart,
    layout: &Layout,
    marks: &Marks,
) -> Result<(), DrawingAreaErrorKind<std::io::Error>> {
    root.fill(&WHITE)?;
    let title = clean(chart.title);
    let area = if title.trim().is_empty() {
        root.margin(12, 0, 0, 0)
    } else {
        root.titled(&title, (FONT, TITLE_SIZE).into_font().color(&BLACK))?
    };
    let legend_h = layout.legend_rows * LEGEND_ROW + if layout.legend_rows > 0 { 8 } else { 0 };
    let plot_h = area.dim_in_pixel().1.saturating_sub(legend_h);
    let (upper, lower) = area.split_vertically(plot_h);

    let x_desc = clean(chart.x_label);
    let y_desc = clean(chart.y_left);
    let x_fmt = |v: &f64| layout.x.format(*v);
    let yl_fmt = |v: &f64| layout.y_left.format(*v);

    let right_area = if layout.y_right.is_some() { 90 } else { 24 };
    let mut ctx = ChartBuilder::on(&upper)
        .margin_left(12)
        .margin_right(12)
        .margin_top(8)
        .margin_bottom(4)
        .x_label_area_size(56)
        .y_label_area_size(90)
        .right_y_label_area_size(right_area)
        .build_cartesian_2d(layout.x.coord(), layout.y_left.coord())?
        .set_secondary_coord(
            layout.x.coord(),
            layout.y_right.as_ref().unwrap_or(&layout.y_left).coord(),
        );

    // Bands first so that the grid and the curves show through them.
    for (k, &(b0, b1)) in layout.bands.iter().enumerate() {
        let fill = BAND_FILLS[k % BAND_FILLS.len()].mix(BAND_ALPHA).filled();
        ctx.draw_series(std::iter::once(Rectangle::new(
            [(b0, layout.y_left.lo), (b1, layout.y_left.hi)],
            fill,
        )))?;
    }

    ctx.configure_mesh()
        .bold_line_style(RGBColor(0xe3, 0xe3, 0xe3))
        .light_line_style(TRANSPARENT)
        .axis_style(BLACK)
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&yl_fmt)
        .label_style((FONT, LABEL_SIZE).into_font().color(&BLACK))
        .axis_desc_style((FONT, DESC_SIZE).into_font().color(&BLACK))
        .draw()?;

    if let Some(r) = &layout.y_right {
        let desc = clean(chart.y_right.unwrap_or(""));
        let yr_fmt = |v: &f64| r.format(*v);
        ctx.configure_secondary_axes()
            .axis_style(BLACK)
            .y_desc(desc)
            .y_label_formatter(&yr_fmt)
            .label_style((FONT, LABEL_SIZE).into_font().color(&BLACK))
            .axis_desc_style((FONT, DESC_SIZE).into_font().color(&BLACK))
            .draw()?;
    }

    // A closed frame reads as a finished figure; plotters only draws the left and bottom axes.
    ctx.draw_series(std::iter::once(Rectangle::new(
        [
            (layout.x.lo, layout.y_left.lo),
            (layout.x.hi, layout.y_left.hi),
        ],
        BLACK.stroke_width(1),
    )))?;

    for (i, (s, pts)) in chart.series.iter().zip(&layout.series).enumerate() {
        if pts.is_empty() {
            continue;
        }
        let style = series_style(i);
        let on_right = s.axis == Axis::Right && layout.y_right.is_some();
        match (on_right, s.dashed) {
            (false, false) => {
                ctx.draw_series(LineSeries::new(pts.iter().copied(), style))?;
            }
            (false, true) => {
                ctx.draw_series(DashedLineSeries::new(pts.iter().copied(), 9, 6, style))?;
            }
            (true, false) => {
                ctx.draw_secondary_series(LineSeries::new(pts.iter().copied(), style))?;
            }
            (true, true) => {
                ctx.draw_secondary_series(DashedLineSeries::new(pts.iter().copied(), 9, 6, style))?;
            }
        }
    }

    // Dots at the data points of the series that have few, far-apart ones.
    for &i in marks.dotted {
        let (Some(s), Some(pts)) = (chart.series.get(i), layout.series.get(i)) else {
            continue;
        };
        let fill = series_style(i).color.filled();
        let dots = pts.iter().map(|&p| Circle::new(p, DOT_RADIUS, fill));
        if s.axis == Axis::Right && layout.y_right.is_some() {
            ctx.draw_secondary_series(dots)?;
        } else {
            ctx.draw_series(dots)?;
        }
    }

    // Marked points: a ring on the curve and its label above it (below it when the point is
    // near the top of the plot), kept inside the plot.
    let (plot_left, plot_top) = ctx.backend_coord(&(layout.x.lo, layout.y_left.hi));
    let (plot_right, _) = ctx.backend_coord(&(layout.x.hi, layout.y_left.lo));
    for m in marks.points {
        let inside = (layout.x.lo..=layout.x.hi).contains(&m.x)
            && (layout.y_left.lo..=layout.y_left.hi).contains(&m.y);
        if !(usable(m.x) && usable(m.y) && inside) {
            continue;
        }
        ctx.draw_series(std::iter::once(Circle::new(
            (m.x, m.y),
            MARK_RADIUS,
            BLACK.stroke_width(2),
        )))?;
        let text = clean(m.label);
        if text.trim().is_empty() {
            continue;
        }
        let (px, py) = ctx.backend_coord(&(m.x, m.y));
        let half = text_width(&text, LABEL_SIZE) / 2 + 4;
        let cx = px.clamp(plot_left + half, (plot_right - half).max(plot_left + half));
        let gap = MARK_RADIUS + 6;
        let (y, v) = if py - gap - 2 * LABEL_SIZE as i32 > plot_top {
            (py - gap, VPos::Bottom)
        } else {
            (py + gap, VPos::Top)
        };
        let style = (FONT, LABEL_SIZE)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, v));
        root.draw_text(&text, &style, (cx, y))?;
    }

    // Band labels last, so no curve hides them.
    let valid_bands = chart.bands.iter().filter(|b| usable(b.x0) && usable(b.x1));
    for (band, &(b0, b1)) in valid_bands.zip(&layout.bands) {
        let text = clean(band.label);
        if text.trim().is_empty() {
            continue;
        }
        let (left, top) = ctx.backend_coord(&(b0, layout.y_left.hi));
        let (right, bottom) = ctx.backend_coord(&(b1, layout.y_left.lo));
        let centre = (left + right) / 2;
        let colour = RGBColor(0x40, 0x40, 0x40);
        if text_width(&text, LABEL_SIZE) + 6 <= right - left {
            let style = (FONT, LABEL_SIZE)
                .into_font()
                .color(&colour)
                .pos(Pos::new(HPos::Center, VPos::Top));
            root.draw_text(&text, &style, (centre, top + 6))?;
        } else {
            // Too narrow for horizontal text: write it upwards from the bottom, which a
            // narrow stage such as the peak usually leaves free while its curve is high.
            let style = (FONT, LABEL_SIZE)
                .into_font()
                .transform(FontTransform::Rotate270)
                .color(&colour)
                .pos(Pos::new(HPos::Left, VPos::Center));
            root.draw_text(&text, &style, (centre, bottom - 6))?;
        }
    }

    draw_legend(
        &lower,
        chart,
        &layout.legend,
        layout.legend_rows,
        marks.dotted,
    )?;
    Ok(())
}
