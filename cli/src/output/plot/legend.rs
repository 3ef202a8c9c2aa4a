//! The legend under the plot: one entry per labelled series (a line sample and its text),
//! laid out in rows that wrap at the image width and centred.

use super::style::{
    series_style, text_width, DOT_RADIUS, FONT, LABEL_SIZE, LEGEND_ROW, LEGEND_SAMPLE, WIDTH,
};
use super::{Axis, Chart};
use crate::output::xml::clean;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One legend entry: the series it samples, its text, its row and its x offset in the row.
pub(super) struct LegendEntry {
    series: usize,
    text: String,
    row: u32,
    x: i32,
}

/// The legend's entries and its rows (at most 40: very many series would otherwise make an
/// absurdly tall image).
pub(super) fn entries(chart: &Chart, has_right: bool) -> (Vec<LegendEntry>, u32) {
    let mut legend = Vec::new();
    let (mut row, mut cursor) = (0u32, 0i32);
    let max_width = WIDTH as i32 - 40;
    for (i, s) in chart.series.iter().enumerate() {
        if s.label.is_empty() {
            continue;
        }
        let text = clean(s.label);
        let text = if has_right && s.axis == Axis::Right {
            right_axis(&text)
        } else {
            text
        };
        let width = LEGEND_SAMPLE + 8 + text_width(&text, LABEL_SIZE) + 28;
        if cursor > 0 && cursor + width > max_width {
            row += 1;
            cursor = 0;
        }
        legend.push(LegendEntry {
            series: i,
            text,
            row,
            x: cursor,
        });
        cursor += width;
    }
    let legend_rows = if legend.is_empty() { 0 } else { row + 1 };
    // Very many series would otherwise make an absurdly tall image.
    let legend_rows = legend_rows.min(40);
    (legend, legend_rows)
}

/// A right-axis series' legend text: "(right axis)" said once, inside the label's own closing
/// parentheses when it has them ("q (MPa)" -> "q (MPa, right axis)"), and not again when the
/// label already says it.
fn right_axis(text: &str) -> String {
    if text.contains("right axis") {
        text.to_string()
    } else if let Some(head) = text.strip_suffix(')') {
        format!("{head}, right axis)")
    } else {
        format!("{text} (right axis)")
    }
}

/// Draws the `rows` rows of `legend` into `area`, each row centred under the plot.
pub(super) fn draw_legend(
    area: &DrawingArea<SVGBackend, Shift>,
    chart: &Chart,
    legend: &[LegendEntry],
    rows: u32,
    dotted: &[usize],
) -> Result<(), DrawingAreaErrorKind<std::io::Error>> {
    if legend.is_empty() {
        return Ok(());
    }
    // Centre each row under the plot.
    let mut row_width = vec![0i32; rows as usize];
    for e in legend {
        if let Some(w) = row_width.get_mut(e.row as usize) {
            let width = LEGEND_SAMPLE + 8 + text_width(&e.text, LABEL_SIZE);
            *w = (*w).max(e.x + width);
        }
    }
    let text_style = (FONT, LABEL_SIZE)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for e in legend {
        let Some(&w) = row_width.get(e.row as usize) else {
            continue;
        };
        let x0 = (WIDTH as i32 - w) / 2 + e.x;
        let y = (e.row * LEGEND_ROW) as i32 + LEGEND_ROW as i32 / 2;
        let style = series_style(e.series);
        let sample = vec![(x0, y), (x0 + LEGEND_SAMPLE, y)];
        if chart.series.get(e.series).is_some_and(|s| s.dashed) {
            area.draw(&DashedPathElement::new(sample, 9, 6, style))?;
        } else {
            area.draw(&PathElement::new(sample, style))?;
        }
        if dotted.contains(&e.series) {
            area.draw(&Circle::new(
                (x0 + LEGEND_SAMPLE / 2, y),
                DOT_RADIUS,
                style.color.filled(),
            ))?;
        }
        area.draw_text(&e.text, &text_style, (x0 + LEGEND_SAMPLE + 8, y))?;
    }
    Ok(())
}
