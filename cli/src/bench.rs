//! `dem-cli bench`: the loading stage of the shared peer benchmark (`shared/peers`, LAMMPS
//! `lammps/load.in`) on a given packing, timed like LAMMPS's "Loop time".
//!
//! The set-up is exactly the peers': unbonded disks under [`HookeContact`] (LAMMPS
//! `gran/hooke/history`: kn 1e8 N/m, kt kn/1.5, gamma_n 2.2e5 1/s, mu 0.5, no tangential
//! dashpot), four walls with the same law at x = 0, x = 0.0635 m, y = 0, y = 0.127 m, disk
//! density 2650 kg/m^3 at unit thickness, dt 2e-7 s, no local damping, skin 6e-5 m, all
//! velocities zero at the start, top and bottom walls closing at 0.05 m/s each.
//!
//! The reported stress is LAMMPS's `v_syy`: the yy component of the disk-disk contact virial
//! plus the kinetic term, over the current area between the walls, in MPa.

use crate::error::{CliError, Result};
pub use crate::lab::Precision;
use dem_core::measure;
use dem_core::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Box width (distance between the side walls), m.
pub const WIDTH: f64 = 0.0635;
/// Initial box height (distance between the platens), m.
pub const HEIGHT: f64 = 0.127;
/// Speed of each platen (top down, bottom up), m/s.
pub const PLATEN_SPEED: f64 = 0.05;
/// Disk density, kg/m^3 (unit thickness).
pub const DENSITY: f64 = 2650.0;
/// Time step, s.
pub const DT: f64 = 2e-7;
/// Verlet skin, m (LAMMPS `neighbor 6.0e-5 bin`).
pub const SKIN: f64 = 6e-5;
/// Normal stiffness (disk-disk and disk-wall), N/m.
pub const KN: f64 = 1e8;
/// Tangential stiffness, N/m.
pub const KT: f64 = KN / 1.5;
/// Normal damping rate, 1/s.
pub const GAMMA_N: f64 = 2.2e5;
/// Friction coefficient.
pub const MU: f64 = 0.5;
/// How far each wall segment reaches beyond the box corners, m (so the walls act as planes).
pub const WALL_OVERHANG: f64 = 0.01;
/// Contact buffer capacity per disk (tracked pairs within `ri + rj + skin`; the packing has
/// about 2.5 per disk).
pub const CONTACTS_PER_DISK: usize = 8;

/// Flags of `dem-cli bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// The packing file (`x y r` in metres per line, `#` comments).
    #[arg(long)]
    pub packing: PathBuf,
    /// Time steps to run (timed), at least 1.
    #[arg(long, default_value_t = 20000)]
    pub steps: u64,
    /// Worker threads, at least 1 (more than 1 turns on the rayon passes).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Floating-point precision of the kernel.
    #[arg(long, value_enum, default_value_t = Precision::F64)]
    pub precision: Precision,
    /// Linear size of the box relative to the peer's 63.5 x 127 mm, for the scaling study: below
    /// 1 the packing is cropped to the smaller box, above 1 it is tiled (copies side by side)
    /// and cropped, so the particle count scales with size squared.
    #[arg(long, default_value_t = 1.0)]
    pub size: f64,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    pub json: bool,
}

/// The benchmark's box: walls at x = 0, x = width, y = 0, y = height (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchBox {
    /// m
    pub width: f64,
    /// m
    pub height: f64,
}

impl BenchBox {
    /// The peers' box.
    pub const PEER: BenchBox = BenchBox {
        width: WIDTH,
        height: HEIGHT,
    };

    /// The area between the walls at time `t` (platens closing), m^2 (unit thickness).
    pub fn area(&self, t: f64) -> f64 {
        self.width * (self.height - 2.0 * PLATEN_SPEED * t)
    }
}

/// Smallest and largest `--size`.
pub const SIZE_RANGE: (f64, f64) = (0.1, 10.0);

/// The packing scaled to `size` times the peer box: tiled by whole copies (the packing is
/// not periodic, so seams are slightly looser than the bulk), then cropped to the disks lying
/// wholly inside the scaled box. At `size` 1 the packing is returned unchanged.
pub fn resize(disks: &[PackedDisk], size: f64) -> Result<(Vec<PackedDisk>, BenchBox)> {
    if !(size.is_finite() && (SIZE_RANGE.0..=SIZE_RANGE.1).contains(&size)) {
        return Err(CliError::bad(
            "--size",
            size,
            &format!("{} to {} (times the peer box)", SIZE_RANGE.0, SIZE_RANGE.1),
        ));
    }
    if size == 1.0 {
        return Ok((disks.to_vec(), BenchBox::PEER));
    }
    let b = BenchBox {
        width: WIDTH * size,
        height: HEIGHT * size,
    };
    let copies = size.ceil() as usize;
    let mut out = Vec::with_capacity(disks.len() * copies * copies);
    for ty in 0..copies {
        for tx in 0..copies {
            let (dx, dy) = (tx as f64 * WIDTH, ty as f64 * HEIGHT);
            out.extend(
                disks
                    .iter()
                    .map(|d| PackedDisk {
                        x: d.x + dx,
                        y: d.y + dy,
                        r: d.r,
                    })
                    .filter(|d| d.x + d.r <= b.width && d.y + d.r <= b.height),
            );
        }
    }
    if out.is_empty() {
        return Err(CliError::bad(
            "--size",
            size,
            "a box large enough to hold at least one disk",
        ));
    }
    Ok((out, b))
}

/// Peak resident memory of this process so far, MB (Linux `VmHWM`; `None` elsewhere).
pub fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// One disk of a packing: centre and radius, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PackedDisk {
    /// Centre x, m.
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Radius, m.
    pub r: f64,
}

/// What one benchmark run measured.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BenchReport {
    /// Disks.
    pub particles: usize,
    /// Steps timed.
    pub steps: u64,
    /// Wall-clock time of the stepping loop only, s.
    pub wall_seconds: f64,
    /// `particles * steps / wall_seconds`.
    pub particle_steps_per_second: f64,
    /// Mean axial stress (LAMMPS's `v_syy`) at the last step, MPa, compression positive.
    pub mean_axial_stress_mpa: f64,
    /// Worker threads.
    pub threads: usize,
    /// `"f32"` or `"f64"`.
    pub precision: &'static str,
    /// Peak resident memory of the process at the end, MB (absent where unknown).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_memory_mb: Option<f64>,
    /// Neighbour rebuilds during the timed loop (human output only).
    #[serde(skip)]
    pub rebuilds: u64,
}

/// Parses packing text (`x y r` per line, `#` comments, blank lines ignored); `name` is used
/// in messages. Every disk centre must lie inside the benchmark box and every radius be positive.
pub fn parse_packing(text: &str, name: &str) -> Result<Vec<PackedDisk>> {
    let mut out = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let no = k + 1;
        let fields: Vec<&str> = line.split_whitespace().collect();
        if fields.len() != 3 {
            return Err(CliError::bad(
                &format!("{name} line {no}"),
                format!("{line:?} ({} fields)", fields.len()),
                "three numbers `x y r` in metres",
            ));
        }
        let mut v = [0.0f64; 3];
        for (slot, (field, text)) in v.iter_mut().zip(["x", "y", "r"].into_iter().zip(&fields)) {
            *slot = match text.parse::<f64>() {
                Ok(x) if x.is_finite() => x,
                _ => {
                    return Err(CliError::bad(
                        &format!("{name} line {no} field {field}"),
                        format!("{text:?}"),
                        "a finite number in metres",
                    ))
                }
            };
        }
        let [x, y, r] = v;
        if r <= 0.0 {
            return Err(CliError::bad(
                &format!("{name} line {no} radius r"),
                r,
                "r > 0 m",
            ));
        }
        if !(0.0..=WIDTH).contains(&x) {
            return Err(CliError::bad(
                &format!("{name} line {no} centre x"),
                x,
                &format!("0 <= x <= {WIDTH} m (inside the box)"),
            ));
        }
        if !(0.0..=HEIGHT).contains(&y) {
            return Err(CliError::bad(
                &format!("{name} line {no} centre y"),
                y,
                &format!("0 <= y <= {HEIGHT} m (inside the box)"),
            ));
        }
        if out.len() == crate::specimen::MAX_DISKS {
            return Err(CliError::bad(
                &format!("{name} line {no}"),
                "one disk too many",
                &format!("at most {} disks", crate::specimen::MAX_DISKS),
            ));
        }
        out.push(PackedDisk { x, y, r });
    }
    if out.is_empty() {
        return Err(CliError::bad(
            name,
            "a file with no disks",
            "at least one `x y r` line",
        ));
    }
    Ok(out)
}

/// Reads and parses a packing file (see [`parse_packing`]).
pub fn read_packing(path: &Path) -> Result<Vec<PackedDisk>> {
    // A line per disk of at most about 80 bytes: a bigger file cannot be a packing we take.
    let limit = 80 * crate::specimen::MAX_DISKS as u64;
    if let Ok(m) = std::fs::metadata(path) {
        if m.len() > limit {
            return Err(CliError::bad(
                "--packing",
                format!("{} ({} bytes)", path.display(), m.len()),
                &format!("a file of at most {limit} bytes"),
            ));
        }
    }
    let text = std::fs::read_to_string(path).map_err(|e| {
        CliError::bad(
            "--packing",
            path.display(),
            &format!("a readable text file ({e})"),
        )
    })?;
    parse_packing(&text, &format!("--packing {}", path.display()))
}

/// The benchmark world in the peers' box (see [`build_world_in`]).
pub fn build_world<R: Real>(
    disks: &[PackedDisk],
    parallel: bool,
) -> Result<World<R, HookeContact<R>, Heap>> {
    build_world_in(disks, BenchBox::PEER, parallel)
}

/// The benchmark world: the disks at rest, the four walls of `bx`, the platens moving,
/// neighbour lists built (so the first timed step does no set-up work).
pub fn build_world_in<R: Real>(
    disks: &[PackedDisk],
    bx: BenchBox,
    parallel: bool,
) -> Result<World<R, HookeContact<R>, Heap>> {
    let BenchBox {
        width: wd,
        height: ht,
    } = bx;
    let law = HookeContact {
        kn: R::of(KN),
        kt: R::of(KT),
        gamma_n: R::of(GAMMA_N),
        mu: R::of(MU),
    };
    let mut cfg = WorldConfig::new(R::of(DT), R::of(SKIN));
    cfg.damping = R::ZERO;
    let n = disks.len();
    let mut w: World<R, HookeContact<R>, Heap> = World::new(cfg, law, n, CONTACTS_PER_DISK * n)?;
    w.parallel = parallel;
    for d in disks {
        w.add_disk(Disk::new(point::<R>(d.x, d.y), R::of(d.r), R::of(DENSITY)))?;
    }
    let p = WallContactParams {
        kn: R::of(KN),
        ks: R::of(KT),
        fric: R::of(MU),
    };
    let e = WALL_OVERHANG;
    // Counter-clockwise round the box, so that each wall's front (the left of a -> b) faces in.
    let walls = [
        ((-e, 0.0), (wd + e, 0.0), PLATEN_SPEED), // bottom, normal +y, moving up
        ((wd, -e), (wd, ht + e), 0.0),            // right, normal -x
        ((wd + e, ht), (-e, ht), -PLATEN_SPEED),  // top, normal -y, moving down
        ((0.0, ht + e), (0.0, -e), 0.0),          // left, normal +x
    ];
    for (a, b, vy) in walls {
        let mut wall = Wall::new(point::<R>(a.0, a.1), point::<R>(b.0, b.1), p);
        wall.vel = point::<R>(0.0, vy);
        w.add_wall(wall)?;
    }
    w.rebuild()?;
    Ok(w)
}

/// LAMMPS's `v_syy`: yy of the disk-disk contact virial plus the kinetic term over the current
/// area between the walls of `bx`, MPa, compression positive.
pub fn axial_stress_mpa<R: Real>(w: &World<R, HookeContact<R>, Heap>, bx: BenchBox) -> f64 {
    measure::stress(w, bx.area(w.time()), true)[1] * 1e-6
}

/// Runs `steps` timed steps on `threads` threads in precision `R`, in the peers' box.
pub fn bench<R: Real>(disks: &[PackedDisk], steps: u64, threads: usize) -> Result<BenchReport> {
    bench_in::<R>(disks, BenchBox::PEER, steps, threads)
}

/// Runs `steps` timed steps on `threads` threads in precision `R`, in box `bx`.
pub fn bench_in<R: Real>(
    disks: &[PackedDisk],
    bx: BenchBox,
    steps: u64,
    threads: usize,
) -> Result<BenchReport> {
    if steps == 0 {
        return Err(CliError::bad("--steps", steps, "an integer >= 1"));
    }
    if threads == 0 {
        return Err(CliError::bad("--threads", threads, "an integer >= 1"));
    }
    let pool = crate::args::thread_pool(threads)?;
    let mut w = build_world_in::<R>(disks, bx, threads > 1)?;
    let rebuilds0 = w.rebuilds();
    let elapsed = pool.install(|| -> Result<f64> {
        let t0 = Instant::now();
        for _ in 0..steps {
            w.step()?;
        }
        Ok(t0.elapsed().as_secs_f64())
    })?;
    let stepped = w.steps();
    let stress = axial_stress_mpa(&w, bx);
    let finite = stress.is_finite()
        && w.disks().iter().all(|d| {
            d.pos.x().is_finite()
                && d.pos.y().is_finite()
                && d.vel.x().is_finite()
                && d.vel.y().is_finite()
        });
    if !finite {
        return Err(CliError::Unstable(format!(
            "bench: the run became unstable (non-finite state) within {steps} steps at dt = {DT} s"
        )));
    }
    let particles = disks.len();
    Ok(BenchReport {
        particles,
        steps: stepped,
        wall_seconds: elapsed,
        particle_steps_per_second: particles as f64 * stepped as f64 / elapsed.max(1e-12),
        mean_axial_stress_mpa: stress,
        threads,
        precision: R::NAME,
        rebuilds: w.rebuilds() - rebuilds0,
        peak_memory_mb: peak_memory_mb(),
    })
}

/// The human summary of a report.
pub fn human(r: &BenchReport) -> String {
    format!(
        "dem bench: peer loading stage (unbonded Hooke law, 4 walls, platens at {PLATEN_SPEED} m/s each)\n\
         particles                  {}\n\
         steps                      {}\n\
         precision                  {}\n\
         threads                    {}\n\
         wall_seconds               {:.3}\n\
         particle_steps_per_second  {:.4e}\n\
         mean_axial_stress_mpa      {:.6}\n\
         neighbour rebuilds         {}\n\
         peak_memory_mb             {}\n",
        r.particles,
        r.steps,
        r.precision,
        r.threads,
        r.wall_seconds,
        r.particle_steps_per_second,
        r.mean_axial_stress_mpa,
        r.rebuilds,
        r.peak_memory_mb
            .map_or("unknown".to_string(), |m| format!("{m:.1}")),
    )
}

/// Runs the benchmark.
pub fn run(a: BenchArgs) -> Result<()> {
    if a.steps == 0 {
        return Err(CliError::bad("--steps", a.steps, "an integer >= 1"));
    }
    if a.threads == 0 {
        return Err(CliError::bad("--threads", a.threads, "an integer >= 1"));
    }
    let disks = read_packing(&a.packing)?;
    let (disks, bx) = resize(&disks, a.size)?;
    let report = match a.precision {
        Precision::F32 => bench_in::<f32>(&disks, bx, a.steps, a.threads)?,
        Precision::F64 => bench_in::<f64>(&disks, bx, a.steps, a.threads)?,
    };
    debug_assert_eq!(report.precision, a.precision.name());
    if a.json {
        let s =
            serde_json::to_string(&report).map_err(|e| CliError::Other(format!("json: {e}")))?;
        println!("{s}");
    } else {
        print!("{}", human(&report));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_comments_and_blank_lines() {
        let d =
            parse_packing("# header\n\n0.01 0.02 3e-4\n  # x\n0.03 0.04 2.5e-4\n", "p").unwrap();
        assert_eq!(d.len(), 2);
        assert_eq!(
            d[1],
            PackedDisk {
                x: 0.03,
                y: 0.04,
                r: 2.5e-4
            }
        );
    }

    fn input_message(r: Result<Vec<PackedDisk>>) -> String {
        match r {
            Err(CliError::Input(m)) => m,
            other => panic!("expected an input error, got {other:?}"),
        }
    }

    #[test]
    fn bad_lines_name_the_line_value_and_range() {
        let m = input_message(parse_packing("# h\n0.01 0.02 3e-4\n0.01 abc 3e-4\n", "p"));
        assert!(
            m.contains("line 3") && m.contains("abc") && m.contains("field y"),
            "{m}"
        );
        let m = input_message(parse_packing("0.01 0.02 -1e-4\n", "p"));
        assert!(
            m.contains("line 1") && m.contains("-0.0001") && m.contains("r > 0"),
            "{m}"
        );
        let m = input_message(parse_packing("0.01 0.02\n", "p"));
        assert!(m.contains("line 1") && m.contains("2 fields"), "{m}");
        let m = input_message(parse_packing("0.2 0.02 1e-4\n", "p"));
        assert!(m.contains("centre x") && m.contains("0.2"), "{m}");
        let m = input_message(parse_packing("# only comments\n", "p"));
        assert!(m.contains("no disks"), "{m}");
    }

    #[test]
    fn zero_steps_and_threads_are_input_errors() {
        let d = [PackedDisk {
            x: 0.03,
            y: 0.06,
            r: 3e-4,
        }];
        assert!(matches!(bench::<f64>(&d, 0, 1), Err(CliError::Input(m)) if m.contains("--steps")));
        assert!(
            matches!(bench::<f64>(&d, 1, 0), Err(CliError::Input(m)) if m.contains("--threads"))
        );
        let e = read_packing(Path::new("/nonexistent/packing.txt")).unwrap_err();
        assert_eq!(e.code(), 2);
    }

    #[test]
    fn resizing_scales_the_count_with_the_area() {
        // A regular lattice of disks filling the peer box: a crop to half size keeps about a
        // quarter, a tile to twice the size about four times as many; all inside the new box.
        let mut disks = Vec::new();
        let r = 5e-4;
        let (nx, ny) = ((WIDTH / (2.0 * r)) as usize, (HEIGHT / (2.0 * r)) as usize);
        for j in 0..ny {
            for i in 0..nx {
                disks.push(PackedDisk {
                    x: r + 2.0 * r * i as f64,
                    y: r + 2.0 * r * j as f64,
                    r,
                });
            }
        }
        let n = disks.len() as f64;
        for size in [0.5, 2.0, 2.5] {
            let (d, b) = resize(&disks, size).unwrap();
            let ratio = d.len() as f64 / (n * size * size);
            assert!((0.9..=1.05).contains(&ratio), "size {size}: ratio {ratio}");
            assert!(d
                .iter()
                .all(|d| d.x + d.r <= b.width && d.y + d.r <= b.height && d.x >= d.r));
        }
        assert_eq!(resize(&disks, 1.0).unwrap().0.len(), disks.len());
        assert_eq!(resize(&disks, 0.0).unwrap_err().code(), 2);
        assert_eq!(resize(&disks, f64::NAN).unwrap_err().code(), 2);
    }

    #[test]
    fn walls_face_into_the_box() {
        let w = build_world::<f64>(
            &[PackedDisk {
                x: 0.03,
                y: 0.06,
                r: 3e-4,
            }],
            false,
        )
        .unwrap();
        let inward = [(0.0, 1.0), (-1.0, 0.0), (0.0, -1.0), (1.0, 0.0)];
        for (wall, (nx, ny)) in w.walls().iter().zip(inward) {
            let n = wall.normal();
            assert!(
                (n.x - nx).abs() < 1e-12 && (n.y - ny).abs() < 1e-12,
                "{n:?}"
            );
        }
    }

    #[test]
    fn a_small_column_is_compressed() {
        // A column of disks touching the bottom platen only: after some steps the platen has
        // pushed the bottom disk and the stress is finite and compressive or zero.
        let disks: Vec<PackedDisk> = (0..5)
            .map(|k| PackedDisk {
                x: 0.03,
                y: 3e-4 + 6e-4 * k as f64,
                r: 3e-4,
            })
            .collect();
        let r = bench::<f64>(&disks, 200, 1).unwrap();
        assert_eq!((r.particles, r.steps, r.precision), (5, 200, "f64"));
        assert!(
            r.mean_axial_stress_mpa.is_finite() && r.mean_axial_stress_mpa >= 0.0,
            "{r:?}"
        );
        let r32 = bench::<f32>(&disks, 200, 2).unwrap();
        assert_eq!(r32.threads, 2);
        let json = serde_json::to_value(&r).unwrap();
        for key in [
            "particles",
            "steps",
            "wall_seconds",
            "particle_steps_per_second",
            "mean_axial_stress_mpa",
            "threads",
            "precision",
        ] {
            assert!(json.get(key).is_some(), "{key}");
        }
    }
}
