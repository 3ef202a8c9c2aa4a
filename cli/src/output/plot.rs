//! Line charts as SVG text, for the stress-strain curves of the lab tests, so a run can be
//! judged by eye (and put in a report) without any plotting tool.
//!
//! Drawn with `plotters` and its SVG backend, built without its `ttf` feature: plotters then
//! sizes text with a built-in estimate (no font-kit, no fontconfig, no font file is ever
//! opened) and the SVG backend writes every string as an SVG `<text>` element that the viewer
//! renders with its own fonts. So it works on a clean machine with no fonts installed, and
//! plotters brings what a hand-written SVG would have to redo: axis layout, rotated axis
//! titles, secondary axis, dash patterns and escaping of the text.
//!
//! Plotters panics on NaN ranges and can spin on degenerate ones, so all ranges and ticks are
//! computed here from the finite data first and handed to it as an axis with fixed ticks.

use crate::output::xml::clean;
use std::ops::Range;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;

/// Which y axis a series is plotted against.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// The left axis, labelled by [`Chart::y_left`].
    Left,
    /// The right axis, labelled by [`Chart::y_right`]; it has its own range and ticks.
    Right,
}

/// One curve: points joined in the given order (a stress-strain curve is not a function of
/// strain after the peak, so the points are never sorted).
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    /// Legend text; an empty label leaves the series out of the legend.
    pub label: &'a str,
    /// `(x, y)` points; non-finite ones are skipped.
    pub points: &'a [(f64, f64)],
    /// The y axis the series belongs to.
    pub axis: Axis,
    /// Draw the line dashed, e.g. to tell a derived quantity from a measured one.
    pub dashed: bool,
}

/// A shaded band between x0 and x1 with a label (used to mark curve stages like "elastic", "peak").
#[derive(Debug, Clone, Copy)]
pub struct Band<'a> {
    /// One edge of the band, in x data units.
    pub x0: f64,
    /// The other edge (the edges may come in either order).
    pub x1: f64,
    /// Text written at the top of the band.
    pub label: &'a str,
}

/// Everything one chart shows.
#[derive(Debug, Clone, Copy)]
pub struct Chart<'a> {
    /// Title above the plot; empty for none.
    pub title: &'a str,
    /// Title of the x axis.
    pub x_label: &'a str,
    /// Title of the left y axis.
    pub y_left: &'a str,
    /// Title of the right y axis; the right axis is drawn when this is set or when a series
    /// uses [`Axis::Right`].
    pub y_right: Option<&'a str>,
    /// The curves, drawn in order (later ones on top).
    pub series: &'a [Series<'a>],
    /// Stage bands, drawn behind the curves.
    pub bands: &'a [Band<'a>],
}

const WIDTH: u32 = 960;
/// Height without the legend; the legend adds its rows below.
const BASE_HEIGHT: u32 = 560;
/// Largest magnitude taken as data: beyond it spans of the axes could overflow to infinity.
const MAX_MAGNITUDE: f64 = 1e300;
const TARGET_TICKS: usize = 6;

const FONT: &str = "sans-serif";
// Plotters' SVG backend writes font sizes divided by 1.24, so these give about 19, 14.5 and
// 12.9 px in the file.
const TITLE_SIZE: f64 = 24.0;
const DESC_SIZE: f64 = 18.0;
const LABEL_SIZE: f64 = 16.0;

/// Tableau 10: distinct for the common forms of colour blindness and in greyscale print.
const PALETTE: [RGBColor; 10] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
    RGBColor(0xe3, 0x77, 0xc2),
    RGBColor(0x7f, 0x7f, 0x7f),
    RGBColor(0xbc, 0xbd, 0x22),
    RGBColor(0x17, 0xbe, 0xcf),
];

/// Alternated so that adjacent stages stay apart even when they touch.
const BAND_FILLS: [RGBColor; 4] = [
    RGBColor(0x4e, 0x79, 0xa7),
    RGBColor(0xf2, 0x8e, 0x2b),
    RGBColor(0x59, 0xa1, 0x4f),
    RGBColor(0xb0, 0x7a, 0xa1),
];
const BAND_ALPHA: f64 = 0.13;

const LEGEND_ROW: u32 = 24;
const LEGEND_SAMPLE: i32 = 36;

/// Renders the chart as a complete SVG document.
///
/// Never fails: non-finite points and bands are skipped, empty or flat data get a default
/// range, and the result is always a well-formed SVG (at worst with nothing plotted).
pub fn svg(chart: &Chart) -> String {
    let layout = Layout::new(chart);
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (WIDTH, layout.height)).into_drawing_area();
        // Drawing into a string cannot fail on I/O; a layout error would only leave the chart
        // unfinished, and the backend closes its open tags when dropped, so the document
        // stays well-formed either way.
        let _ = draw(&root, chart, &layout);
        let _ = root.present();
    }
    buf
}

/// The sanitised data and the fixed geometry, computed before plotters is involved.
struct Layout {
    series: Vec<Vec<(f64, f64)>>,
    bands: Vec<(f64, f64)>,
    x: NiceAxis,
    y_left: NiceAxis,
    y_right: Option<NiceAxis>,
    legend: Vec<LegendEntry>,
    legend_rows: u32,
    height: u32,
}

struct LegendEntry {
    series: usize,
    text: String,
    row: u32,
    x: i32,
}

impl Layout {
    fn new(chart: &Chart) -> Self {
        let series: Vec<Vec<(f64, f64)>> = chart
            .series
            .iter()
            .map(|s| {
                s.points
                    .iter()
                    .copied()
                    .filter(|&(x, y)| usable(x) && usable(y))
                    .collect()
            })
            .collect();
        let bands: Vec<(f64, f64)> = chart
            .bands
            .iter()
            .filter(|b| usable(b.x0) && usable(b.x1))
            .map(|b| (b.x0.min(b.x1), b.x0.max(b.x1)))
            .collect();

        let mut x = Extent::default();
        let mut left = Extent::default();
        let mut right = Extent::default();
        for (s, pts) in chart.series.iter().zip(&series) {
            for &(px, py) in pts {
                x.add(px);
                match s.axis {
                    Axis::Left => left.add(py),
                    Axis::Right => right.add(py),
                }
            }
        }
        for &(b0, b1) in &bands {
            x.add(b0);
            x.add(b1);
        }
        let has_right =
            chart.y_right.is_some() || chart.series.iter().any(|s| s.axis == Axis::Right);

        let x = NiceAxis::new(x.get());
        let y_left = NiceAxis::new(left.get());
        let y_right = has_right.then(|| NiceAxis::new(right.get()));

        // Thinning to about half a pixel keeps the file small for long records without a
        // visible change; the plot area is never wider than the image.
        let rx = x.span() / (2.0 * WIDTH as f64);
        let series = chart
            .series
            .iter()
            .zip(series)
            .map(|(s, pts)| {
                let y_axis = match (s.axis, &y_right) {
                    (Axis::Right, Some(r)) => r,
                    _ => &y_left,
                };
                thin(pts, rx, y_axis.span() / (2.0 * BASE_HEIGHT as f64))
            })
            .collect();

        let mut legend = Vec::new();
        let (mut row, mut cursor) = (0u32, 0i32);
        let max_width = WIDTH as i32 - 40;
        for (i, s) in chart.series.iter().enumerate() {
            if s.label.is_empty() {
                continue;
            }
            let mut text = clean(s.label);
            if y_right.is_some() && s.axis == Axis::Right {
                text.push_str(" (right axis)");
            }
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
        let height = BASE_HEIGHT + legend_rows * LEGEND_ROW + if legend_rows > 0 { 8 } else { 0 };

        Self {
            series,
            bands,
            x,
            y_left,
            y_right,
            legend,
            legend_rows,
            height,
        }
    }
}

/// A linear axis whose ticks are fixed in advance. Plotters' own `f64` axis computes its ticks
/// with an `assert!` on NaN and loops that can spin on degenerate spans, and its key-point
/// wrapper drops the formatter that the mesh needs.
#[derive(Clone)]
struct Coord {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl Ranged for Coord {
    // The labels are always given by our own formatter; this only satisfies the mesh's bound.
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        // `NiceAxis` guarantees hi > lo, both finite; `as` saturates whatever comes out.
        let t = (v - self.lo) / (self.hi - self.lo);
        (f64::from(limit.0) + t * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}

fn draw(
    root: &DrawingArea<SVGBackend, Shift>,
    chart: &Chart,
    layout: &Layout,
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

    draw_legend(&lower, chart, layout)?;
    Ok(())
}

fn draw_legend(
    area: &DrawingArea<SVGBackend, Shift>,
    chart: &Chart,
    layout: &Layout,
) -> Result<(), DrawingAreaErrorKind<std::io::Error>> {
    if layout.legend.is_empty() {
        return Ok(());
    }
    // Centre each row under the plot.
    let mut row_width = vec![0i32; layout.legend_rows as usize];
    for e in &layout.legend {
        if let Some(w) = row_width.get_mut(e.row as usize) {
            let width = LEGEND_SAMPLE + 8 + text_width(&e.text, LABEL_SIZE);
            *w = (*w).max(e.x + width);
        }
    }
    let text_style = (FONT, LABEL_SIZE)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for e in &layout.legend {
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
        area.draw_text(&e.text, &text_style, (x0 + LEGEND_SAMPLE + 8, y))?;
    }
    Ok(())
}

fn series_style(i: usize) -> ShapeStyle {
    PALETTE[i % PALETTE.len()].stroke_width(2)
}

/// Plotters' own estimate is not exposed; this mirrors it (0.55 em per character) closely
/// enough to keep labels inside bands and legend rows from colliding.
fn text_width(text: &str, size: f64) -> i32 {
    let em = size / 1.24;
    (text.chars().count() as f64 * em * 0.55).ceil() as i32
}

fn usable(v: f64) -> bool {
    v.is_finite() && v.abs() <= MAX_MAGNITUDE
}

/// Drops points within a fraction of a pixel of the last kept one; the last point is kept so
/// the curve ends where the data ends.
fn thin(points: Vec<(f64, f64)>, rx: f64, ry: f64) -> Vec<(f64, f64)> {
    let n = points.len();
    if n < 3 {
        return points;
    }
    let mut out = Vec::with_capacity(n.min(8192));
    let mut last = points[0];
    out.push(last);
    for (k, &p) in points.iter().enumerate().skip(1) {
        if k == n - 1 || (p.0 - last.0).abs() > rx || (p.1 - last.1).abs() > ry {
            out.push(p);
            last = p;
        }
    }
    out
}

#[derive(Default)]
struct Extent(Option<(f64, f64)>);

impl Extent {
    fn add(&mut self, v: f64) {
        self.0 = Some(match self.0 {
            None => (v, v),
            Some((lo, hi)) => (lo.min(v), hi.max(v)),
        });
    }
    fn get(&self) -> Option<(f64, f64)> {
        self.0
    }
}

/// An axis range widened to whole tick steps, with its ticks and label format.
struct NiceAxis {
    lo: f64,
    hi: f64,
    step: f64,
    ticks: Vec<f64>,
    /// Scientific notation, for magnitudes where fixed notation gets too long.
    sci: bool,
    /// Digits after the point in fixed notation.
    decimals: usize,
    /// 1 when the step's mantissa is 2.5, which needs one digit more than its exponent says.
    extra: i32,
}

impl NiceAxis {
    /// `extent` holds finite values of magnitude at most [`MAX_MAGNITUDE`].
    fn new(extent: Option<(f64, f64)>) -> Self {
        let (mut lo, mut hi) = extent.unwrap_or((0.0, 1.0));
        let mag = lo.abs().max(hi.abs());
        // A flat or single-valued series still needs a visible range around it.
        if hi - lo <= (mag * 1e-9).max(1e-250) {
            let pad = if mag > 0.0 { mag * 0.1 } else { 1.0 };
            lo -= pad;
            hi += pad;
        }
        let span = hi - lo;
        let raw = span / TARGET_TICKS as f64;
        let p = 10f64.powf(raw.log10().floor());
        let mut step = 10.0 * p;
        let mut extra = 0;
        for m in [1.0, 2.0, 2.5, 5.0] {
            if span / (m * p) <= TARGET_TICKS as f64 {
                step = m * p;
                extra = i32::from(m == 2.5);
                break;
            }
        }
        // The minimum span above bounds these quotients to about 1e10, well inside i64.
        let k0 = (lo / step).floor() as i64;
        let k1 = ((hi / step).ceil() as i64).max(k0 + 1);
        let ticks: Vec<f64> = (k0..=k1).map(|k| k as f64 * step).collect();
        let lo = k0 as f64 * step;
        let hi = k1 as f64 * step;
        let mag = lo.abs().max(hi.abs());
        let step_exp = step.log10().floor() as i32;
        let sci = !(1e-4..1e5).contains(&step) || mag >= 1e7;
        let decimals = (-step_exp + extra).max(0) as usize;
        Self {
            lo,
            hi,
            step,
            ticks,
            sci,
            decimals,
            extra,
        }
    }

    fn span(&self) -> f64 {
        self.hi - self.lo
    }

    fn coord(&self) -> Coord {
        Coord {
            lo: self.lo,
            hi: self.hi,
            ticks: self.ticks.clone(),
        }
    }

    fn format(&self, v: f64) -> String {
        if !v.is_finite() {
            return String::new();
        }
        // Ticks are whole multiples of the step; anything closer to zero than a step's
        // fraction is zero and must not print as "-0.0" or "1e-17".
        if v.abs() < self.step * 1e-6 {
            return "0".to_string();
        }
        if self.sci {
            let exp = v.abs().log10().floor() as i32;
            let digits =
                (exp - self.step.log10().floor() as i32 + self.extra).clamp(0, 15) as usize;
            let s = format!("{:.*e}", digits, v);
            // "1.50e6" -> "1.5e6", "1.0e7" -> "1e7".
            match s.split_once('e') {
                Some((m, e)) if m.contains('.') => {
                    format!("{}e{}", m.trim_end_matches('0').trim_end_matches('.'), e)
                }
                _ => s,
            }
        } else {
            format!("{:.*}", self.decimals, v)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_xml(svg: &str) -> roxmltree::Document<'_> {
        let doc = roxmltree::Document::parse(svg).expect("well-formed SVG");
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        let lower = svg.to_ascii_lowercase();
        assert!(!lower.contains("nan"), "NaN in output");
        assert!(!lower.contains("inf"), "inf in output");
        doc
    }

    fn texts(doc: &roxmltree::Document) -> Vec<String> {
        doc.descendants()
            .filter(|n| n.has_tag_name("text"))
            .filter_map(|n| n.text().map(|t| t.trim().to_string()))
            .collect()
    }

    fn curve() -> Vec<(f64, f64)> {
        (0..=400)
            .map(|k| {
                let e = k as f64 * 2.5e-5;
                (e * 100.0, 30.0 * (e / 4e-3) * (-(e / 4e-3 - 1.0)).exp())
            })
            .collect()
    }

    #[test]
    fn full_chart_is_well_formed_and_labelled() {
        let stress = curve();
        let vol: Vec<(f64, f64)> = stress.iter().map(|&(e, _)| (e, -0.3 * e + e * e)).collect();
        let series = [
            Series {
                label: "deviator stress",
                points: &stress,
                axis: Axis::Left,
                dashed: false,
            },
            Series {
                label: "volumetric strain",
                points: &vol,
                axis: Axis::Right,
                dashed: true,
            },
        ];
        let bands = [
            Band {
                x0: 0.0,
                x1: 0.2,
                label: "elastic",
            },
            Band {
                x0: 0.45,
                x1: 0.35,
                label: "peak",
            },
        ];
        let chart = Chart {
            title: "UCS test <A&B>",
            x_label: "axial strain (%)",
            y_left: "stress (MPa)",
            y_right: Some("volumetric strain (%)"),
            series: &series,
            bands: &bands,
        };
        let out = svg(&chart);
        let doc = check_xml(&out);
        let t = texts(&doc);
        for label in [
            "UCS test <A&B>",
            "axial strain (%)",
            "stress (MPa)",
            "volumetric strain (%)",
            "deviator stress",
            "volumetric strain (right axis)",
            "elastic",
            "peak",
        ] {
            assert!(
                t.iter().any(|s| s == label),
                "missing text {label:?} in {t:?}"
            );
        }
        // Nice ticks: the stress axis runs over whole steps from zero.
        assert!(t.iter().any(|s| s == "0"), "{t:?}");
        assert!(t.iter().any(|s| s == "1.0"), "{t:?}");
        // The dashed series is drawn as many short polylines.
        let lines = doc
            .descendants()
            .filter(|n| n.has_tag_name("polyline"))
            .count();
        assert!(lines > 10, "{lines}");
        // Translucent band fills.
        assert!(doc
            .descendants()
            .any(|n| n.has_tag_name("rect") && n.attribute("opacity") == Some("0.13")));
    }

    #[test]
    fn hostile_inputs_give_valid_files() {
        let nasty = [
            (f64::NAN, 1.0),
            (1.0, f64::INFINITY),
            (f64::NEG_INFINITY, f64::NAN),
            (2.0, 3.0),
            (1e308, -1e308),
        ];
        let flat = [(5.0, 7.0), (5.0, 7.0)];
        let huge = [(-1e300, 1e300), (1e300, -1e300)];
        let tiny = [(0.0, 1e-300), (1e-300, 2e-300)];
        let only_bad = [(f64::NAN, f64::NAN)];
        let series = [
            Series {
                label: "nasty\u{1}\u{ffff}",
                points: &nasty,
                axis: Axis::Left,
                dashed: true,
            },
            Series {
                label: "flat",
                points: &flat,
                axis: Axis::Right,
                dashed: false,
            },
            Series {
                label: "",
                points: &[],
                axis: Axis::Left,
                dashed: false,
            },
            Series {
                label: "only bad",
                points: &only_bad,
                axis: Axis::Right,
                dashed: true,
            },
        ];
        let bands = [
            Band {
                x0: f64::NAN,
                x1: 1.0,
                label: "bad band",
            },
            Band {
                x0: 2.0,
                x1: 2.0,
                label: "zero width",
            },
        ];
        let charts = [
            Chart {
                title: "",
                x_label: "",
                y_left: "",
                y_right: None,
                series: &[],
                bands: &[],
            },
            Chart {
                title: "hostile",
                x_label: "x",
                y_left: "y",
                y_right: None,
                series: &series,
                bands: &bands,
            },
            Chart {
                title: "huge",
                x_label: "x",
                y_left: "y",
                y_right: Some("r"),
                series: &[Series {
                    label: "h",
                    points: &huge,
                    axis: Axis::Left,
                    dashed: true,
                }],
                bands: &[],
            },
            Chart {
                title: "tiny",
                x_label: "x",
                y_left: "y",
                y_right: None,
                series: &[Series {
                    label: "t",
                    points: &tiny,
                    axis: Axis::Left,
                    dashed: false,
                }],
                bands: &[],
            },
        ];
        for chart in &charts {
            let out = svg(chart);
            check_xml(&out);
        }
        let out = svg(&charts[1]);
        assert!(!out.contains("bad band"));
        assert!(out.contains("zero width"));
    }

    #[test]
    fn many_series_get_distinct_colours_and_wrap_the_legend() {
        let pts: Vec<Vec<(f64, f64)>> = (0..12)
            .map(|k| (0..50).map(|i| (i as f64, (i * k) as f64)).collect())
            .collect();
        let names: Vec<String> = (0..12).map(|k| format!("specimen number {k}")).collect();
        let series: Vec<Series> = pts
            .iter()
            .zip(&names)
            .map(|(p, n)| Series {
                label: n,
                points: p,
                axis: Axis::Left,
                dashed: false,
            })
            .collect();
        let out = svg(&Chart {
            title: "many",
            x_label: "x",
            y_left: "y",
            y_right: None,
            series: &series,
            bands: &[],
        });
        let doc = check_xml(&out);
        let height: u32 = doc
            .root_element()
            .attribute("height")
            .unwrap()
            .parse()
            .unwrap();
        assert!(height > BASE_HEIGHT + LEGEND_ROW);
        for c in &PALETTE {
            let hex = format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
            assert!(out.contains(&hex), "colour {hex} unused");
        }
    }

    #[test]
    fn tick_labels_are_round() {
        let a = NiceAxis::new(Some((0.0, 0.0123)));
        assert_eq!(a.lo, 0.0);
        assert!(a.hi >= 0.0123);
        let labels: Vec<String> = a.ticks.iter().map(|&v| a.format(v)).collect();
        assert_eq!(labels[0], "0");
        assert!(labels.iter().all(|l| l.len() <= 6), "{labels:?}");

        let b = NiceAxis::new(Some((0.0, 2.3e7)));
        let labels: Vec<String> = b.ticks.iter().map(|&v| b.format(v)).collect();
        assert!(labels.contains(&"1e7".to_string()), "{labels:?}");

        let c = NiceAxis::new(Some((-0.3, 0.3)));
        let labels: Vec<String> = c.ticks.iter().map(|&v| c.format(v)).collect();
        assert!(labels.contains(&"0.0".to_string()) || labels.contains(&"0".to_string()));
        assert!(!labels
            .iter()
            .any(|l| l.starts_with("-0") && l.trim_matches(['-', '0', '.']).is_empty()));

        let d = NiceAxis::new(Some((0.0, 10.0)));
        assert!(d.ticks.len() >= 3 && d.ticks.len() <= TARGET_TICKS + 2);
    }
}
