//! The thick-walled hollow cylinder (TWHC) test in 2D, and the plate with a hole.
//!
//! The TWHC specimen is the cross-section of the lab's hollow cylinder: an annulus cut from a
//! square block made by the usual genesis. Its outer boundary carries a flexible membrane: the
//! outer chain of disks, each pushed along the chain's local inward normal with the pressure
//! times its share of the chain's current length, recomputed every step, so the load follows
//! the shape as it deforms (a rigid box would not). The borehole is free. The pressure ramps
//! at a constant rate up to a maximum, or to a hold pressure that is then held.
//!
//! The plate variant (Figure 1b of the paper) is the biaxial test of [`super::triaxial`] on a
//! rectangle with a central hole: the same servo side walls and platens, here watched by the
//! same convergence gauge and bond-break record as the annulus.
//!
//! What both record ([`Observer`]): borehole convergence (the reduction of the hole's
//! diameter) from the disks lining the hole, along 0, 45, 90 and 135 degrees and as the mean
//! over all directions; every bond break with its time, pressure, kind and place. From these
//! [`onset`] finds the onset of borehole failure and [`breakout`] the breakout's axis and
//! depth (docs/twhc.md gives the criterion).

pub mod analysis;
pub mod annulus;
pub mod cut;
pub mod gauge;
pub mod membrane;
pub mod plate;

pub use analysis::*;
pub use annulus::*;
pub use cut::*;
pub use gauge::*;
pub use membrane::*;
pub use plate::*;

/// Steps between two scans of the contact list for new bond breaks (the time resolution of
/// the break record; a scan costs a fraction of a step).
pub const BREAK_SCAN: u64 = 16;
/// The elastic range ends once this fraction of the installed bonds is broken.
pub const ELASTIC_BROKEN: f64 = 0.005;
/// The elastic line is fitted over this part of the elastic range's pressure.
pub const FIT_RANGE: (f64, f64) = (0.1, 0.6);
/// The hole has failed once its convergence exceeds the elastic line by this factor.
pub const FAILURE_FACTOR: f64 = 1.25;
/// After failure the annulus is loaded on to this multiple of the failure pressure.
pub const POST_FAILURE: f64 = 1.2;
/// Breakouts: half-width of the angular window about the axis that counts for the depth, deg.
pub const DEPTH_WINDOW_DEG: f64 = 30.0;
/// Fewest mean disk diameters a borehole's diameter must span for its lining to be a wall.
pub const MIN_HOLE_DIAMETERS: f64 = 4.0;
/// Default rate of the external pressure, MPa/s: quasi-static at `--rmin 1` (docs/twhc.md:
/// 25 -> 12.5 -> 6.25 MPa/s changed the elastic convergence by +0.1 % and +0.1 %, the failure
/// pressure by -29 % and then 0 %: the damage before failure needs the time).
pub const DEFAULT_PRESSURE_RATE: f64 = 12.5;
/// Default pressure between curve points, MPa.
pub const DEFAULT_OUTPUT_EVERY: f64 = 0.25;

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn membrane_forces_have_no_resultant_and_no_moment_on_any_shape() {
        // A lumpy, off-centre closed chain.
        let pts: Vec<(f64, f64)> = (0..37)
            .map(|k| {
                let t = 2.0 * PI * k as f64 / 37.0;
                let r = 0.03 * (1.0 + 0.1 * (3.0 * t).sin() + 0.05 * (7.0 * t).cos());
                (0.01 + r * t.cos(), -0.02 + r * t.sin())
            })
            .collect();
        let p = 10e6;
        let f = membrane_forces(&pts, p);
        let (fx, fy) = f.iter().fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        let m: f64 = pts.iter().zip(&f).map(|(x, g)| x.0 * g.1 - x.1 * g.0).sum();
        let total: f64 = f.iter().map(|g| g.0.hypot(g.1)).sum();
        assert!(
            fx.hypot(fy) < 1e-12 * total,
            "resultant {fx} {fy} of {total}"
        );
        assert!(m.abs() < 1e-12 * total * 0.03, "moment {m}");
        // On a circle the load is the pressure times the perimeter, pointing inwards.
        let circle: Vec<(f64, f64)> = (0..400)
            .map(|k| {
                let t = 2.0 * PI * k as f64 / 400.0;
                (0.03 * t.cos(), 0.03 * t.sin())
            })
            .collect();
        let f = membrane_forces(&circle, p);
        let total: f64 = f.iter().map(|g| g.0.hypot(g.1)).sum();
        assert!((total / (p * 2.0 * PI * 0.03) - 1.0).abs() < 1e-4);
        assert!(f[0].0 < 0.0 && f[0].1.abs() < 1e-9 * total);
    }

    #[test]
    fn the_membrane_bridges_a_dent() {
        // A square with one point pushed in on its right side: the hull leaves it out.
        let pts = [(0.0, 0.0), (1.0, 0.0), (0.7, 0.5), (1.0, 1.0), (0.0, 1.0)];
        assert_eq!(convex_hull(&pts), vec![0, 1, 3, 4]);
    }

    fn pt(p: f64, c: f64, broken: usize) -> TwhcPoint {
        TwhcPoint {
            time: p * 1e-7,
            pressure: p,
            convergence: c,
            directions: [c; 4],
            broken_tension: broken,
            broken_shear: 0,
        }
    }

    #[test]
    fn onset_finds_the_elastic_line_and_the_first_point_above_1_25_times_it() {
        // Elastic at 2e-9 m/Pa up to 10 MPa, where 0.5 % of 1000 bonds are broken; then the
        // convergence grows as (p - 10 MPa)^2 and crosses 1.25 x the line at 15 MPa.
        let s = 2e-9;
        let curve: Vec<TwhcPoint> = (0..=40)
            .map(|k| {
                let p = 0.5e6 * k as f64;
                let extra = if p > 10e6 {
                    0.25 * s * 15e6 * ((p - 10e6) / 5e6).powi(2)
                } else {
                    0.0
                };
                pt(p, s * p + extra, if p >= 10e6 { 5 + k } else { 0 })
            })
            .collect();
        let o = onset(&curve, 1000);
        assert_eq!(o.elastic_end, Some(20));
        assert!((o.slope / s - 1.0).abs() < 1e-9 && o.intercept.abs() < 1e-15);
        let k = o.failure.unwrap();
        assert!(
            curve[k].pressure > 15e6 && curve[k - 1].pressure <= 15e6,
            "{}",
            curve[k].pressure
        );
    }

    #[test]
    fn breakout_axis_is_the_doubled_angle_mean_of_opposite_pairs() {
        let a = 7.5e-3;
        let mut breaks = Vec::new();
        // Two opposite clusters about 80 and 260 degrees, near the wall; a far break elsewhere.
        for (k, deg) in [76.0f64, 80.0, 84.0, 256.0, 260.0, 264.0]
            .iter()
            .enumerate()
        {
            let r = a + 1e-3 * (1 + k % 3) as f64;
            let t = deg.to_radians();
            breaks.push(Break {
                time: k as f64,
                pressure: 0.0,
                kind: 2,
                x: r * t.cos(),
                y: r * t.sin(),
            });
        }
        breaks.push(Break {
            time: 0.0,
            pressure: 0.0,
            kind: 3,
            x: 0.05,
            y: 0.0,
        });
        let b = breakout(&breaks, a, f64::INFINITY).unwrap();
        assert!((b.angle_deg - 80.0).abs() < 1e-6, "{}", b.angle_deg);
        assert!((b.depth - 3e-3).abs() < 1e-9, "{}", b.depth);
        assert_eq!(b.breaks, 6);
    }
}
