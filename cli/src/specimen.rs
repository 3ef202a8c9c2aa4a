//! The specimen file: a packed assembly of disks that every test command can load.
//!
//! Format (text, UTF-8; docs/specimen-format.md):
//! ```text
//! # dem specimen v1
//! shape = rectangle          # or annulus
//! width_mm = 63.5            # rectangle: the vessel the disks were packed in
//! height_mm = 127
//! seed = 1
//! rmin_mm = 0.225
//! rratio = 1.66
//! porosity = 0.1603          # achieved (void area over vessel area)
//! emod_mpa = 1000            # contact modulus used during genesis (sets the locked-in overlaps)
//! disks = 23814
//! x_mm y_mm r_mm             # then one line per disk
//! 0.41234 0.38812 0.29100
//! ```
//! Coordinates are in mm with the vessel's lower-left corner at the origin (for an annulus,
//! the centre at the origin, with `outer_mm` and `inner_mm` diameters instead of width and
//! height). Values are written with Rust's shortest round-trip formatting, so a specimen read
//! back is bit-identical to the one written.

use crate::error::{CliError, Result};
use std::fmt::Write as _;
use std::path::Path;

/// The outline the disks were packed in (mm, like the file).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Shape {
    /// A `width x height` rectangle with its lower-left corner at the origin, mm.
    Rectangle {
        /// mm
        width: f64,
        /// mm
        height: f64,
    },
    /// An annulus centred on the origin, diameters in mm.
    Annulus {
        /// Outer diameter, mm.
        outer: f64,
        /// Inner (borehole) diameter, mm.
        inner: f64,
    },
}

/// A packed specimen, in the file's units (mm and MPa) so that writing it and reading it back
/// is exact; [`Specimen::disk_si`] gives metres for the kernel.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Specimen {
    /// Outline.
    pub shape: Shape,
    /// Packing seed.
    pub seed: u64,
    /// Minimum radius requested, mm.
    pub rmin: f64,
    /// Rmax / Rmin.
    pub rratio: f64,
    /// Achieved porosity.
    pub porosity: f64,
    /// Contact modulus used during genesis, MPa.
    pub emod: f64,
    /// Disks as `(x, y, r)`, mm.
    pub disks: Vec<[f64; 3]>,
}

/// Spreads the 16 bits of `v` over the even bits of a u64.
fn interleave(v: u32) -> u64 {
    let mut x = v as u64 & 0xffff;
    x = (x | (x << 8)) & 0x00ff_00ff;
    x = (x | (x << 4)) & 0x0f0f_0f0f;
    x = (x | (x << 2)) & 0x3333_3333;
    x = (x | (x << 1)) & 0x5555_5555;
    x
}

/// Most disks a specimen file may hold (a guard against absurd files before any work).
pub const MAX_DISKS: usize = 2_000_000;

impl Specimen {
    /// Disk `i` as `(x, y, r)` in metres.
    pub fn disk_si(&self, i: usize) -> [f64; 3] {
        let d = self.disks[i];
        [d[0] * 1e-3, d[1] * 1e-3, d[2] * 1e-3]
    }

    /// Minimum radius, m.
    pub fn rmin_si(&self) -> f64 {
        self.rmin * 1e-3
    }

    /// Area of the outline, mm^2.
    pub fn area(&self) -> f64 {
        match self.shape {
            Shape::Rectangle { width, height } => width * height,
            Shape::Annulus { outer, inner } => {
                std::f64::consts::PI / 4.0 * (outer * outer - inner * inner)
            }
        }
    }

    /// Reorders the disks along a Z-order (Morton) curve, so that disks close in space are
    /// close in memory: the contact kernel then finds both disks of a pair in cache. A pure
    /// permutation, deterministic, done before any contact exists.
    pub fn sort_spatially(&mut self) {
        if self.disks.is_empty() {
            return;
        }
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for d in &self.disks {
            x0 = x0.min(d[0]);
            y0 = y0.min(d[1]);
            x1 = x1.max(d[0]);
            y1 = y1.max(d[1]);
        }
        let span = (x1 - x0).max(y1 - y0).max(f64::MIN_POSITIVE);
        let key = |d: &[f64; 3]| {
            let q = |v: f64, o: f64| (((v - o) / span * 65535.0) as u32).min(65535);
            interleave(q(d[0], x0)) | (interleave(q(d[1], y0)) << 1)
        };
        self.disks.sort_by_key(|d| key(d));
    }

    /// The file text.
    pub fn to_text(&self) -> String {
        let mut s = String::with_capacity(40 * self.disks.len() + 400);
        s.push_str("# dem specimen v1\n");
        match self.shape {
            Shape::Rectangle { width, height } => {
                let _ = writeln!(
                    s,
                    "shape = rectangle\nwidth_mm = {}\nheight_mm = {}",
                    width, height
                );
            }
            Shape::Annulus { outer, inner } => {
                let _ = writeln!(
                    s,
                    "shape = annulus\nouter_mm = {}\ninner_mm = {}",
                    outer, inner
                );
            }
        }
        let _ = writeln!(
            s,
            "seed = {}\nrmin_mm = {}\nrratio = {}\nporosity = {}\nemod_mpa = {}\ndisks = {}\nx_mm y_mm r_mm",
            self.seed,
            self.rmin,
            self.rratio,
            self.porosity,
            self.emod,
            self.disks.len()
        );
        for d in &self.disks {
            let _ = writeln!(s, "{} {} {}", d[0], d[1], d[2]);
        }
        s
    }

    /// Parses a specimen file; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Specimen> {
        let bad = |line: usize, what: String| CliError::Input(format!("{origin}:{line}: {what}"));
        let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
        match lines.next() {
            Some((_, l)) if l.trim() == "# dem specimen v1" => {}
            _ => {
                return Err(bad(
                    1,
                    "not a dem specimen file (first line must be `# dem specimen v1`)".into(),
                ))
            }
        }
        let mut kv = std::collections::HashMap::new();
        let mut header_end = 0;
        for (n, l) in lines.by_ref() {
            let l = l.split('#').next().unwrap_or("").trim();
            if l.is_empty() {
                continue;
            }
            if l == "x_mm y_mm r_mm" {
                header_end = n;
                break;
            }
            let (k, v) = l
                .split_once('=')
                .ok_or_else(|| bad(n, format!("expected key = value, found {l:?}")))?;
            if kv
                .insert(k.trim().to_string(), (n, v.trim().to_string()))
                .is_some()
            {
                return Err(bad(n, format!("duplicated key {:?}", k.trim())));
            }
        }
        if header_end == 0 {
            return Err(bad(
                1,
                "missing the `x_mm y_mm r_mm` line that starts the disk list".into(),
            ));
        }
        let num = |k: &str, lo: f64, hi: f64| -> Result<f64> {
            let (n, v) = kv
                .get(k)
                .ok_or_else(|| bad(1, format!("missing key {k}")))?;
            let x: f64 = v
                .parse()
                .map_err(|_| bad(*n, format!("{k} = {v:?} is not a number")))?;
            if !(x.is_finite() && x > lo && x <= hi) {
                return Err(bad(*n, format!("{k} = {x}: accepted ({lo}, {hi}]")));
            }
            Ok(x)
        };
        let shape = match kv.get("shape").map(|(_, v)| v.as_str()) {
            Some("rectangle") => Shape::Rectangle {
                width: num("width_mm", 0.0, 1e5)?,
                height: num("height_mm", 0.0, 1e5)?,
            },
            Some("annulus") => {
                let outer = num("outer_mm", 0.0, 1e5)?;
                let inner = num("inner_mm", 0.0, 1e5)?;
                if inner >= outer {
                    return Err(bad(
                        1,
                        format!(
                            "inner_mm = {} must be smaller than outer_mm = {}",
                            inner, outer
                        ),
                    ));
                }
                Shape::Annulus { outer, inner }
            }
            Some(other) => {
                return Err(bad(
                    1,
                    format!("shape = {other:?}: accepted rectangle, annulus"),
                ))
            }
            None => return Err(bad(1, "missing key shape".into())),
        };
        let count = num("disks", 0.0, MAX_DISKS as f64)?;
        if count.fract() != 0.0 {
            return Err(bad(1, format!("disks = {count} must be a whole number")));
        }
        let count = count as usize;
        let seed = num("seed", -1.0, u64::MAX as f64)? as u64;
        let rmin = num("rmin_mm", 0.0, 1e5)?;
        let rratio = num("rratio", 0.0, 100.0)?;
        // Genesis scales radii by a few per cent around [rmin, rratio rmin]; a radius far
        // outside, or a disk outside the outline, is a file in other units or not a packing.
        let (r_lo, r_hi) = (0.5 * rmin, 2.0 * rratio.max(1.0) * rmin);
        let mut disks = Vec::with_capacity(count);
        for (n, l) in lines {
            let l = l.trim();
            if l.is_empty() || l.starts_with('#') {
                continue;
            }
            let mut it = l.split_ascii_whitespace();
            let mut v = [0.0; 3];
            for (k, name) in ["x_mm", "y_mm", "r_mm"].iter().enumerate() {
                let s = it.next().ok_or_else(|| {
                    bad(
                        n,
                        format!("expected 3 numbers (x_mm y_mm r_mm), found {l:?}"),
                    )
                })?;
                let x: f64 = s
                    .parse()
                    .map_err(|_| bad(n, format!("{name} = {s:?} is not a number")))?;
                if !x.is_finite() {
                    return Err(bad(n, format!("{name} = {s}: must be finite")));
                }
                v[k] = x;
            }
            if it.next().is_some() {
                return Err(bad(
                    n,
                    format!("expected 3 numbers (x_mm y_mm r_mm), found {l:?}"),
                ));
            }
            if v[2] <= 0.0 {
                return Err(bad(n, format!("r_mm = {}: accepted > 0", v[2])));
            }
            if v[2] < r_lo || v[2] > r_hi {
                return Err(bad(
                    n,
                    format!(
                        "r_mm = {}: accepted [{r_lo}, {r_hi}] for rmin_mm = {rmin} and rratio = {rratio} (is the file in mm?)",
                        v[2]
                    ),
                ));
            }
            let [x, y, r] = v;
            let inside = match shape {
                Shape::Rectangle { width, height } => {
                    (-r..=width + r).contains(&x) && (-r..=height + r).contains(&y)
                }
                Shape::Annulus { outer, .. } => x.hypot(y) <= 0.5 * outer + r,
            };
            if !inside {
                return Err(bad(
                    n,
                    format!("the disk at ({x}, {y}) mm lies outside the specimen's outline (is the file in mm?)"),
                ));
            }
            if disks.len() == count {
                return Err(bad(
                    n,
                    format!("more disks than the header's disks = {count}"),
                ));
            }
            disks.push(v);
        }
        if disks.len() != count {
            return Err(bad(
                header_end,
                format!(
                    "the header says disks = {count} but the file holds {}",
                    disks.len()
                ),
            ));
        }
        Ok(Specimen {
            shape,
            seed,
            rmin,
            rratio,
            porosity: num("porosity", -1.0, 1.0)?,
            emod: num("emod_mpa", 0.0, 1e9)?,
            disks,
        })
    }

    /// Reads a specimen file.
    pub fn load(path: &Path) -> Result<Specimen> {
        let meta = std::fs::metadata(path).map_err(|e| {
            CliError::Input(format!("--specimen {}: cannot read: {e}", path.display()))
        })?;
        if meta.len() > 200 * MAX_DISKS as u64 {
            return Err(CliError::Input(format!(
                "--specimen {}: {} bytes is larger than any specimen of at most {MAX_DISKS} disks",
                path.display(),
                meta.len()
            )));
        }
        let bytes = std::fs::read(path).map_err(|e| {
            CliError::Input(format!("--specimen {}: cannot read: {e}", path.display()))
        })?;
        let text = String::from_utf8(bytes).map_err(|_| {
            CliError::Input(format!(
                "--specimen {}: not a text file (invalid UTF-8)",
                path.display()
            ))
        })?;
        Specimen::parse(&text, &format!("--specimen {}", path.display()))
    }
}
