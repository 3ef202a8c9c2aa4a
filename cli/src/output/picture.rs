//! An SVG picture of a specimen's damage: the disks in light grey and each broken bond as a
//! short segment between its two disk centres, red where it broke in tension and blue where
//! it broke in shear, so the crack pattern of a test can be seen at a glance without ParaView.
//!
//! The frame is the specimen's, not every disk's: a disk ejected far from the rest (a spalled
//! grain flying off) would otherwise stretch the picture and shrink the specimen to a corner.
//! Disks whose centre lies outside the 1st to 99th percentile of the centres, widened by
//! [`FRAME_MARGIN`] of that span on each side, are left out of the picture (their bonds are
//! still counted in the legend, and the legend says how many disks were left out).
//!
//! Written directly: coordinates are rounded to 0.1 px and the broken bonds of each kind share
//! one `<path>`, which keeps a 25,000-disk specimen near a megabyte.

use std::fmt::Write;

use crate::output::vtk::{SnapshotBond, SnapshotDisk};
use crate::output::xml::{clean, push_escaped};

/// Longer side of the specimen in the picture, in px.
const LONG_SIDE: f64 = 800.0;
const MARGIN: f64 = 20.0;
/// Narrow enough specimens still leave room for the legend text.
const MIN_WIDTH: f64 = 380.0;
const TITLE_HEIGHT: f64 = 34.0;
const LEGEND_ROW: f64 = 22.0;
/// Largest coordinate taken as data: beyond it the extent could overflow to infinity.
const MAX_MAGNITUDE: f64 = 1e300;

/// Margin of the frame beyond the 1st and 99th percentiles of the disk centres, as a fraction
/// of the larger percentile span: wide enough for the 1 % of disks beyond the percentiles and
/// a specimen's bulging sides, far short of a disk flying off.
pub const FRAME_MARGIN: f64 = 0.1;

const TENSION: &str = "#d62728";
const SHEAR: &str = "#1f77b4";
const DISK_FILL: &str = "#d9d9d9";
const DISK_EDGE: &str = "#b0b0b0";

/// Renders the specimen as a complete SVG document, y up, equal aspect, its longer side about
/// 800 px. Intact bonds (kind 1) are not drawn; the legend counts every kind in `bonds`, even
/// bonds that cannot be drawn because a disk index is out of range or a disk is not finite
/// (such disks are left out of the picture).
pub fn damage_svg(disks: &[SnapshotDisk], bonds: &[SnapshotBond], title: &str) -> String {
    let finite = |d: &SnapshotDisk| {
        [d.x, d.y, d.r]
            .iter()
            .all(|v| v.is_finite() && v.abs() <= MAX_MAGNITUDE)
    };

    let bound = frame_bound(disks.iter().filter(|d| finite(d)));
    let inside = |d: &SnapshotDisk| {
        finite(d)
            && bound
                .is_none_or(|(x0, x1, y0, y1)| (x0..=x1).contains(&d.x) && (y0..=y1).contains(&d.y))
    };
    let ejected = disks.iter().filter(|d| finite(d) && !inside(d)).count();
    let finite = inside;
    let mut ext: Option<(f64, f64, f64, f64)> = None;
    for d in disks.iter().filter(|d| finite(d)) {
        let r = d.r.abs();
        let (x0, x1, y0, y1) = (d.x - r, d.x + r, d.y - r, d.y + r);
        ext = Some(match ext {
            None => (x0, x1, y0, y1),
            Some((a, b, c, e)) => (a.min(x0), b.max(x1), c.min(y0), e.max(y1)),
        });
    }
    let (xmin, xmax, ymin, ymax) = ext.unwrap_or((0.0, 1.0, 0.0, 1.0));
    let (w, h) = (xmax - xmin, ymax - ymin);
    let scale = LONG_SIDE / w.max(h);
    // A single point-like disk (or extents below float resolution) has no size to fit: it is
    // drawn at the centre of an empty square instead.
    let scale = if scale.is_finite() && scale > 0.0 {
        scale
    } else {
        0.0
    };
    let (plot_w, plot_h) = if scale > 0.0 {
        (w * scale, h * scale)
    } else {
        (LONG_SIDE, LONG_SIDE)
    };

    let title = clean(title);
    let has_title = !title.trim().is_empty();
    // Wide enough for the title too (about 0.55 em a character at 18 px), so that a tall,
    // narrow specimen does not cut it.
    let title_w = if has_title {
        title.chars().count() as f64 * 18.0 * 0.55 + 2.0 * MARGIN
    } else {
        0.0
    };
    let width = (plot_w + 2.0 * MARGIN).max(MIN_WIDTH).max(title_w).ceil();
    let top = MARGIN + if has_title { TITLE_HEIGHT } else { 0.0 };
    let left = ((width - plot_w) / 2.0).max(0.0);

    let mut counts = [0usize; 4]; // intact, tension, shear, other
    for b in bonds {
        let slot = match b.kind {
            1 => 0,
            2 => 1,
            3 => 2,
            _ => 3,
        };
        counts[slot] += 1;
    }
    let mut legend: Vec<(Option<&str>, String)> = vec![
        (Some(TENSION), format!("broken in tension: {}", counts[1])),
        (Some(SHEAR), format!("broken in shear: {}", counts[2])),
        (None, format!("intact (not drawn): {}", counts[0])),
    ];
    if counts[3] > 0 {
        legend.push((None, format!("other kind (not drawn): {}", counts[3])));
    }
    if ejected > 0 {
        legend.push((
            None,
            format!("disks outside the specimen's frame (not drawn): {ejected}"),
        ));
    }
    let legend_top = top + plot_h + 14.0;
    let height = (legend_top + legend.len() as f64 * LEGEND_ROW + MARGIN - 6.0).ceil();

    let to_px = |x: f64, y: f64| {
        if scale > 0.0 {
            (left + (x - xmin) * scale, top + (ymax - y) * scale)
        } else {
            (left + plot_w / 2.0, top + plot_h / 2.0)
        }
    };

    let n_kept = disks.iter().filter(|d| finite(d)).count();
    let mut s = String::with_capacity(600 + n_kept * 40 + (counts[1] + counts[2]) * 26);
    s.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" \
         viewBox=\"0 0 {width} {height}\" font-family=\"sans-serif\">"
    );
    s.push_str("<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
    if has_title {
        s.push_str("<text x=\"");
        push_px(&mut s, width / 2.0);
        s.push_str("\" y=\"");
        push_px(&mut s, MARGIN + 18.0);
        s.push_str("\" font-size=\"18\" text-anchor=\"middle\">");
        push_escaped(&mut s, &title);
        s.push_str("</text>\n");
    }

    // Edges thin relative to the disks so that a dense specimen does not turn grey-black.
    let mut r_sum = 0.0;
    let _ = writeln!(
        s,
        "<g fill=\"{DISK_FILL}\" stroke=\"{DISK_EDGE}\" stroke-width=\"0.3\">"
    );
    for d in disks.iter().filter(|d| finite(d)) {
        let (cx, cy) = to_px(d.x, d.y);
        let r = d.r.abs() * scale;
        r_sum += r;
        if (r * 10.0).round() <= 0.0 {
            continue;
        }
        s.push_str("<circle cx=\"");
        push_px(&mut s, cx);
        s.push_str("\" cy=\"");
        push_px(&mut s, cy);
        s.push_str("\" r=\"");
        push_px(&mut s, r);
        s.push_str("\"/>\n");
    }
    s.push_str("</g>\n");

    // Cracks must stay visible over disks of a few px, yet not swamp large ones.
    let mean_r = if n_kept > 0 {
        r_sum / n_kept as f64
    } else {
        0.0
    };
    let crack_w = (mean_r * 0.45).clamp(1.0, 3.0);
    let centre = |i: u32| {
        disks
            .get(i as usize)
            .filter(|d| finite(d))
            .map(|d| to_px(d.x, d.y))
    };
    s.push_str("<g fill=\"none\" stroke-linecap=\"round\" stroke-width=\"");
    push_px(&mut s, crack_w);
    s.push_str("\">\n");
    for (kind, colour) in [(2u8, TENSION), (3u8, SHEAR)] {
        let mut d = String::new();
        for b in bonds.iter().filter(|b| b.kind == kind) {
            let (Some(p), Some(q)) = (centre(b.i), centre(b.j)) else {
                continue;
            };
            d.push('M');
            push_px(&mut d, p.0);
            d.push(' ');
            push_px(&mut d, p.1);
            d.push('L');
            push_px(&mut d, q.0);
            d.push(' ');
            push_px(&mut d, q.1);
        }
        if !d.is_empty() {
            let _ = writeln!(s, "<path stroke=\"{colour}\" d=\"{d}\"/>");
        }
    }
    s.push_str("</g>\n");

    s.push_str("<g font-size=\"14\">\n");
    for (k, (colour, text)) in legend.iter().enumerate() {
        let y = legend_top + k as f64 * LEGEND_ROW + LEGEND_ROW / 2.0;
        let x = MARGIN;
        if let Some(colour) = colour {
            s.push_str("<line x1=\"");
            push_px(&mut s, x);
            s.push_str("\" y1=\"");
            push_px(&mut s, y);
            s.push_str("\" x2=\"");
            push_px(&mut s, x + 24.0);
            s.push_str("\" y2=\"");
            push_px(&mut s, y);
            let _ = writeln!(
                s,
                "\" stroke=\"{colour}\" stroke-width=\"3\" stroke-linecap=\"round\"/>"
            );
        }
        s.push_str("<text x=\"");
        push_px(&mut s, x + 32.0);
        s.push_str("\" y=\"");
        push_px(&mut s, y + 5.0);
        s.push_str("\">");
        push_escaped(&mut s, text);
        s.push_str("</text>\n");
    }
    s.push_str("</g>\n</svg>\n");
    s
}

/// The frame's bound on disk centres, `(xmin, xmax, ymin, ymax)`: the 1st to 99th percentile
/// of the centres widened by [`FRAME_MARGIN`] of the larger span; none for no disks.
fn frame_bound<'a>(disks: impl Iterator<Item = &'a SnapshotDisk>) -> Option<(f64, f64, f64, f64)> {
    let (mut xs, mut ys): (Vec<f64>, Vec<f64>) = disks.map(|d| (d.x, d.y)).unzip();
    if xs.is_empty() {
        return None;
    }
    xs.sort_by(f64::total_cmp);
    ys.sort_by(f64::total_cmp);
    let at = |v: &[f64], q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    let (x0, x1, y0, y1) = (at(&xs, 0.01), at(&xs, 0.99), at(&ys, 0.01), at(&ys, 0.99));
    let m = FRAME_MARGIN * (x1 - x0).max(y1 - y0);
    Some((x0 - m, x1 + m, y0 - m, y1 + m))
}

/// Writes `v` rounded to 0.1 px, without a trailing ".0", via integers so that no float noise
/// ("12.300000000000001") or "-0" can appear. Every value passed is within the picture.
fn push_px(s: &mut String, v: f64) {
    let t = if v.is_finite() {
        (v * 10.0).round() as i64
    } else {
        0
    };
    if t < 0 {
        s.push('-');
    }
    let a = t.unsigned_abs();
    let _ = write!(s, "{}", a / 10);
    if a % 10 != 0 {
        let _ = write!(s, ".{}", a % 10);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disk(x: f64, y: f64, r: f64) -> SnapshotDisk {
        SnapshotDisk {
            x,
            y,
            r,
            vx: 0.0,
            vy: 0.0,
            rot: 0.0,
            spin: 0.0,
        }
    }

    fn parse(text: &str) -> roxmltree::Document<'_> {
        let doc = roxmltree::Document::parse(text).expect("well-formed SVG");
        let lower = text.to_ascii_lowercase();
        assert!(!lower.contains("nan") && !lower.contains("inf"));
        doc
    }

    fn texts(doc: &roxmltree::Document) -> Vec<String> {
        doc.descendants()
            .filter(|n| n.has_tag_name("text"))
            .filter_map(|n| n.text().map(str::to_string))
            .collect()
    }

    /// A square lattice of `n` x `n` disks of radius 0.5 mm, bonded to the right and up.
    fn lattice(n: u32) -> (Vec<SnapshotDisk>, Vec<SnapshotBond>) {
        let mut disks = Vec::new();
        let mut bonds = Vec::new();
        for row in 0..n {
            for col in 0..n {
                disks.push(disk(col as f64 * 1e-3, row as f64 * 1e-3, 0.5e-3));
                let i = row * n + col;
                let kind = match (row + col) % 7 {
                    0 => 2,
                    1 => 3,
                    _ => 1,
                };
                if col + 1 < n {
                    bonds.push(SnapshotBond { i, j: i + 1, kind });
                }
                if row + 1 < n {
                    bonds.push(SnapshotBond { i, j: i + n, kind });
                }
            }
        }
        (disks, bonds)
    }

    #[test]
    fn picture_shows_disks_cracks_and_counts() {
        let (disks, bonds) = lattice(10);
        let count = |k| bonds.iter().filter(|b| b.kind == k).count();
        let out = damage_svg(&disks, &bonds, "UCS <run 1> & more");
        let doc = parse(&out);
        let circles = doc
            .descendants()
            .filter(|n| n.has_tag_name("circle"))
            .count();
        assert_eq!(circles, disks.len());
        let t = texts(&doc);
        assert!(t.contains(&"UCS <run 1> & more".to_string()));
        assert!(t.contains(&format!("broken in tension: {}", count(2))));
        assert!(t.contains(&format!("broken in shear: {}", count(3))));
        assert!(t.contains(&format!("intact (not drawn): {}", count(1))));

        let paths: Vec<_> = doc
            .descendants()
            .filter(|n| n.has_tag_name("path"))
            .collect();
        assert_eq!(paths.len(), 2);
        let segs = |colour: &str| {
            paths
                .iter()
                .find(|p| p.attribute("stroke") == Some(colour))
                .map(|p| p.attribute("d").unwrap().matches('M').count())
                .unwrap()
        };
        assert_eq!(segs(TENSION), count(2));
        assert_eq!(segs(SHEAR), count(3));

        // Fitted: the square specimen spans about 800 px.
        let w: f64 = doc
            .root_element()
            .attribute("width")
            .unwrap()
            .parse()
            .unwrap();
        assert!((800.0..=850.0).contains(&w), "{w}");
    }

    #[test]
    fn y_points_up_and_aspect_is_equal() {
        let disks = [
            disk(0.0, 0.0, 1.0),
            disk(0.0, 10.0, 1.0),
            disk(2.0, 0.0, 1.0),
        ];
        let doc_text = damage_svg(&disks, &[], "");
        let doc = parse(&doc_text);
        let c: Vec<(f64, f64, f64)> = doc
            .descendants()
            .filter(|n| n.has_tag_name("circle"))
            .map(|n| {
                let a = |k| n.attribute(k).unwrap().parse::<f64>().unwrap();
                (a("cx"), a("cy"), a("r"))
            })
            .collect();
        assert!(c[1].1 < c[0].1, "higher disk must be nearer the top");
        let dy = c[0].1 - c[1].1;
        let dx = c[2].0 - c[0].0;
        assert!((dy / dx - 5.0).abs() < 0.01);
        assert!((c[0].2 - LONG_SIDE / 12.0).abs() <= 0.05);
    }

    #[test]
    fn hostile_inputs_give_valid_files() {
        let disks = [
            disk(f64::NAN, 0.0, 1.0),
            disk(0.0, f64::INFINITY, 1.0),
            disk(0.0, 0.0, f64::NAN),
            disk(1.0, 1.0, -0.5),
            disk(1e308, -1e308, 1.0),
        ];
        let bonds = [
            SnapshotBond {
                i: 0,
                j: 3,
                kind: 2,
            },
            SnapshotBond {
                i: 3,
                j: 3,
                kind: 3,
            },
            SnapshotBond {
                i: 3,
                j: 999,
                kind: 3,
            },
            SnapshotBond {
                i: 1,
                j: 2,
                kind: 9,
            },
        ];
        let out = damage_svg(&disks, &bonds, "bad\u{0}title\u{ffff}");
        let doc = parse(&out);
        let t = texts(&doc);
        assert!(t.contains(&"broken in tension: 1".to_string()));
        assert!(t.contains(&"broken in shear: 2".to_string()));
        assert!(t.contains(&"other kind (not drawn): 1".to_string()));
        assert_eq!(
            doc.descendants()
                .filter(|n| n.has_tag_name("circle"))
                .count(),
            1
        );

        parse(&damage_svg(&[], &[], ""));
        parse(&damage_svg(&[disk(3.0, 4.0, 0.0)], &[], "point"));
        parse(&damage_svg(
            &[disk(1e300, 1e300, 0.0), disk(1e300, 1e300, 0.0)],
            &[],
            "",
        ));
        parse(&damage_svg(
            &[disk(-1e300, -1e300, 1e300), disk(1e300, 1e300, 1e300)],
            &[],
            "",
        ));
    }

    #[test]
    fn large_specimen_stays_small() {
        let (disks, bonds) = lattice(160); // 25,600 disks
        let out = damage_svg(&disks, &bonds, "large");
        assert!(out.len() < 2_000_000, "{} bytes", out.len());
        let doc = parse(&out);
        // Every coordinate has at most one decimal.
        for n in doc.descendants().filter(|n| n.has_tag_name("circle")) {
            for a in ["cx", "cy", "r"] {
                let v = n.attribute(a).unwrap();
                if let Some(frac) = v.split('.').nth(1) {
                    assert_eq!(frac.len(), 1, "{v}");
                }
            }
        }
    }

    #[test]
    fn px_rounding() {
        let f = |v| {
            let mut s = String::new();
            push_px(&mut s, v);
            s
        };
        assert_eq!(f(12.3000000001), "12.3");
        assert_eq!(f(-0.04), "0");
        assert_eq!(f(-1.25), "-1.3");
        assert_eq!(f(7.0), "7");
        assert_eq!(f(f64::NAN), "0");
    }

    #[test]
    fn an_ejected_disk_does_not_stretch_the_frame() {
        let (mut disks, bonds) = lattice(20);
        let size = |text: &str| {
            let doc = parse(text);
            let a = |k| {
                doc.root_element()
                    .attribute(k)
                    .unwrap()
                    .parse::<f64>()
                    .unwrap()
            };
            (a("width"), a("height"))
        };
        let before = damage_svg(&disks, &bonds, "t");
        // One disk flung five specimen widths away.
        disks.push(disk(0.1, 0.05, 0.5e-3));
        let after = damage_svg(&disks, &bonds, "t");
        let (w0, h0) = size(&before);
        let (w1, h1) = size(&after);
        assert_eq!(w0, w1);
        // The legend gains one row, which says so.
        assert!((h1 - h0 - LEGEND_ROW).abs() < 1.0, "{h0} -> {h1}");
        assert!(texts(&parse(&after))
            .contains(&"disks outside the specimen's frame (not drawn): 1".to_string()));
        let circles = parse(&after)
            .descendants()
            .filter(|n| n.has_tag_name("circle"))
            .count();
        assert_eq!(circles, disks.len() - 1);
    }
}
