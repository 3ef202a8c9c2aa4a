//! The chart's look: image size, fonts, the series palette, the band fills, and the text
//! width estimate the layout uses to keep labels apart.

use plotters::prelude::*;

pub(super) const WIDTH: u32 = 960;
/// Height without the legend; the legend adds its rows below.
pub(super) const BASE_HEIGHT: u32 = 560;
pub(super) const FONT: &str = "sans-serif";
// Plotters' SVG backend writes font sizes divided by 1.24, so these give about 19, 14.5 and
// 12.9 px in the file.
pub(super) const TITLE_SIZE: f64 = 24.0;
pub(super) const DESC_SIZE: f64 = 18.0;
pub(super) const LABEL_SIZE: f64 = 16.0;

/// Tableau 10: distinct for the common forms of colour blindness and in greyscale print.
pub(super) const PALETTE: [RGBColor; 10] = [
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
pub(super) const BAND_FILLS: [RGBColor; 4] = [
    RGBColor(0x4e, 0x79, 0xa7),
    RGBColor(0xf2, 0x8e, 0x2b),
    RGBColor(0x59, 0xa1, 0x4f),
    RGBColor(0xb0, 0x7a, 0xa1),
];
pub(super) const BAND_ALPHA: f64 = 0.13;

pub(super) const LEGEND_ROW: u32 = 24;
pub(super) const LEGEND_SAMPLE: i32 = 36;

/// Radius of a series' point dots, px.
pub(super) const DOT_RADIUS: i32 = 4;
/// Radius of a marked point's ring, px.
pub(super) const MARK_RADIUS: i32 = 7;

pub(super) fn series_style(i: usize) -> ShapeStyle {
    PALETTE[i % PALETTE.len()].stroke_width(2)
}

/// Plotters' own estimate is not exposed; this mirrors it (0.55 em per character) closely
/// enough to keep labels inside bands and legend rows from colliding.
pub(super) fn text_width(text: &str, size: f64) -> i32 {
    let em = size / 1.24;
    (text.chars().count() as f64 * em * 0.55).ceil() as i32
}
