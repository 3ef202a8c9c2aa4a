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

mod axis;
mod draw;
mod layout;
mod legend;
mod style;

use layout::Layout;
use plotters::prelude::*;
use style::WIDTH;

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

/// A marked point on the left axis, in data units: a ring on the curve and its label (the
/// peak of a stress-strain curve).
#[derive(Debug, Clone, Copy)]
pub struct Mark<'a> {
    /// x, data units.
    pub x: f64,
    /// y on the left axis, data units.
    pub y: f64,
    /// Text written by the ring; empty for none.
    pub label: &'a str,
}

/// What a chart marks beyond its lines and bands.
#[derive(Debug, Clone, Copy, Default)]
pub struct Marks<'a> {
    /// Points marked with a ring and a label; ones outside the plot are left out.
    pub points: &'a [Mark<'a>],
    /// Indices into [`Chart::series`] of the series drawn with a dot at each data point as
    /// well as the line (a few, far-apart points such as a sweep's values).
    pub dotted: &'a [usize],
}

/// Renders the chart as a complete SVG document (see [`svg_marked`]), with no marks.
pub fn svg(chart: &Chart) -> String {
    svg_marked(chart, &Marks::default())
}

/// Renders the chart with its marks as a complete SVG document.
///
/// Never fails: non-finite points and bands are skipped, empty or flat data get a default
/// range, and the result is always a well-formed SVG (at worst with nothing plotted).
pub fn svg_marked(chart: &Chart, marks: &Marks) -> String {
    let layout = Layout::new(chart);
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (WIDTH, layout.height)).into_drawing_area();
        // Drawing into a string cannot fail on I/O; a layout error would only leave the chart
        // unfinished, and the backend closes its open tags when dropped, so the document
        // stays well-formed either way.
        let _ = draw::draw(&root, chart, &layout, marks);
        let _ = root.present();
    }
    buf
}

#[cfg(test)]
mod tests {
    use super::style::{BASE_HEIGHT, LEGEND_ROW, PALETTE};
    use super::*;

    /// A chart of `series` on axes named x and y (and r on the right), without bands.
    fn xy_chart<'a>(
        title: &'a str,
        y_right: Option<&'a str>,
        series: &'a [Series<'a>],
    ) -> Chart<'a> {
        Chart {
            title,
            x_label: "x",
            y_left: "y",
            y_right,
            series,
            bands: &[],
        }
    }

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
        let out = svg(&xy_chart("many", None, &series));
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

    fn legend_text(label: &str) -> Vec<String> {
        let pts = [(0.0, 1.0), (1.0, 2.0)];
        let series = [Series {
            label,
            points: &pts,
            axis: Axis::Right,
            dashed: false,
        }];
        let out = svg(&xy_chart("", Some("r"), &series));
        texts(&check_xml(&out))
    }

    #[test]
    fn right_axis_is_said_once_in_the_legend() {
        let t = legend_text("modulus (MPa)");
        assert!(t.iter().any(|s| s == "modulus (MPa, right axis)"), "{t:?}");
        let t = legend_text("modulus (MPa, right axis)");
        assert!(t.iter().any(|s| s == "modulus (MPa, right axis)"), "{t:?}");
        assert!(
            !t.iter().any(|s| s.matches("right axis").count() > 1),
            "{t:?}"
        );
    }

    #[test]
    fn marks_draw_a_labelled_ring_and_dots() {
        let stress = curve();
        let (px, py) = stress
            .iter()
            .copied()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        let few = [(0.0, 1.0), (0.5, 2.0), (1.0, 1.5)];
        let series = [
            Series {
                label: "q",
                points: &stress,
                axis: Axis::Left,
                dashed: false,
            },
            Series {
                label: "few",
                points: &few,
                axis: Axis::Right,
                dashed: true,
            },
        ];
        let chart = xy_chart("", Some("r"), &series);
        let plain = svg(&chart);
        let label = "peak q 30.00 MPa";
        let marked = svg_marked(
            &chart,
            &Marks {
                points: &[Mark {
                    x: px,
                    y: py,
                    label,
                }],
                dotted: &[1],
            },
        );
        let circles = |s: &str| {
            check_xml(s)
                .descendants()
                .filter(|n| n.has_tag_name("circle"))
                .count()
        };
        // One ring, a dot per point of the dotted series, and one on its legend sample.
        assert_eq!(circles(&marked) - circles(&plain), 1 + few.len() + 1);
        assert!(texts(&check_xml(&marked)).iter().any(|s| s == label));
    }

    #[test]
    fn the_x_axis_ends_at_the_data() {
        // The data end between two ticks (at 0.975, ticks 0.2 apart).
        let all = curve();
        let stress = &all[..391];
        let last = stress.last().unwrap().0;
        let series = [Series {
            label: "q",
            points: stress,
            axis: Axis::Left,
            dashed: false,
        }];
        let layout = Layout::new(&xy_chart("", None, &series));
        assert_eq!(layout.x.hi, last);
        assert!(layout.x.ticks.iter().all(|&t| t <= last));
    }
}
