//! The comparison report: its JSON form, the table on stdout, `report.html` (its template in
//! `html.rs`) and one SVG per test overlaying model and measurement, the stages shaded, so a
//! reader sees where the model fails.

use super::campaign::{CurveTest, Measured, Property, ScalarTest, TwhcTest};
use super::twhc::TwhcComparison;
use super::{CurveComparison, Pair, STAGES};
use crate::lab::triaxial::CurvePoint;
use crate::output::plot;
use serde::Serialize;

mod html;

pub use html::html;

/// Per-stage values, one field per stage name.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct PerStage<T> {
    /// Up to level 0.5 of the measured rise.
    pub elastic: T,
    /// From level 0.5 to 0.95.
    pub pre_peak: T,
    /// Above level 0.95 around the peak.
    pub peak: T,
    /// After the peak, before the residual stage.
    pub post_peak: T,
    /// The last 10 % of the points.
    pub residual: T,
}

impl<T: Copy> PerStage<T> {
    fn from(a: [T; 5]) -> Self {
        PerStage {
            elastic: a[0],
            pre_peak: a[1],
            peak: a[2],
            post_peak: a[3],
            residual: a[4],
        }
    }
}

/// One scalar property compared.
#[derive(Debug, Clone, Serialize)]
pub struct PropertyReport {
    /// The `summary.json` key.
    pub property: String,
    /// Measured, in interface units.
    pub measured: f64,
    /// Model, in interface units.
    pub model: f64,
    /// (model - measured) / measured, per cent; `None` when the measured value is 0.
    pub error_pct: Option<f64>,
}

/// One test of the report.
#[derive(Debug, Clone, Serialize)]
pub struct TestReport {
    /// Test name.
    pub test: String,
    /// `triaxial`, `uniaxial` (a scalar test says so in `form`).
    pub kind: String,
    /// `curve` or `scalar`.
    pub form: String,
    /// Confining stress, MPa.
    pub confining_mpa: f64,
    /// The test's own strain rate, 1/s, when the campaign gives one (else the run's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub strain_rate_per_s: Option<f64>,
    /// `file:line` of the test's first row.
    pub source: String,
    /// Curve points compared (on the loading envelope).
    pub points: usize,
    /// Rows left out as off the loading envelope (unload-reload loops).
    pub off_envelope: usize,
    /// A curve: RMS of the q difference over all points / measured peak. Scalars: RMS of the
    /// relative errors of the properties.
    pub error: f64,
    /// Per-stage errors (curves; `null` where a stage has no points or for scalars).
    pub stages: PerStage<Option<f64>>,
    /// Points per stage.
    pub stage_points: PerStage<usize>,
    /// (model - measured) / measured peak q, per cent.
    pub peak_strength_error_pct: Option<f64>,
    /// Same for the axial strain at peak.
    pub peak_strain_error_pct: Option<f64>,
    /// Same for the secant Young's modulus at 50 % of peak.
    pub modulus_error_pct: Option<f64>,
    /// Peak q, MPa.
    pub peak_deviatoric_mpa: Option<Pair>,
    /// Axial strain at peak.
    pub axial_strain_at_peak: Option<Pair>,
    /// Secant modulus, MPa.
    pub youngs_modulus_mpa: Option<Pair>,
    /// Poisson's ratio (when the measurement has lateral strain).
    pub poisson_ratio: Option<Pair>,
    /// Model peak strain minus measured, the shift applied from the peak stage on.
    pub peak_shift_strain: Option<f64>,
    /// Scalar properties compared (for a TWHC test: its failure pressure and elastic
    /// convergence).
    pub properties: Vec<PropertyReport>,
    /// TWHC: measured points above the largest pressure the model's run reached (its run
    /// stopped at 1.2 x its failure pressure), compared with its last convergence.
    #[serde(skip_serializing_if = "is_zero")]
    pub beyond_model: usize,
    /// The test's SVG in the output folder.
    pub plot: Option<String>,
}

/// The worst test and stage.
#[derive(Debug, Clone, Serialize)]
pub struct Worst {
    /// Test name.
    pub test: String,
    /// Stage name (for a campaign of scalars only: the property).
    pub stage: String,
    /// Its error.
    pub error: f64,
}

/// The whole report (`--json`).
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// RMS over the tests of each test's error: tests weigh alike whatever their strength.
    pub overall_error: f64,
    /// Per test, in file order.
    pub tests: Vec<TestReport>,
    /// The largest stage error.
    pub worst: Worst,
    /// How the model was run and what it is.
    pub settings: serde_json::Value,
    /// Remarks a reader needs (unload-reload loops, shifted stages).
    pub notes: Vec<String>,
    /// compare's record of its run (crate::output::record: `dem_version`, `flags`,
    /// `measured_sha256`, `specimen_sha256`), for `dem-cli rerun`; empty in the reports a
    /// calibration or a diagnosis writes as parts of its own.
    #[serde(flatten)]
    pub record: serde_json::Map<String, serde_json::Value>,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

fn fin(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

/// The report of a compared curve test.
pub fn curve_test(t: &CurveTest, c: &CurveComparison, plot: Option<String>) -> TestReport {
    TestReport {
        test: t.name.clone(),
        kind: t.kind.name().into(),
        form: "curve".into(),
        confining_mpa: t.confining / 1e6,
        strain_rate_per_s: t.strain_rate,
        source: format!("{}:{}", t.origin.file, t.origin.line),
        points: t.strain.len(),
        off_envelope: t.off_envelope,
        error: fin(c.error),
        stages: PerStage::from(c.stage_errors.map(|e| e.map(fin))),
        stage_points: PerStage::from(c.stage_points),
        peak_strength_error_pct: c.peak.error_pct,
        peak_strain_error_pct: c.strain_at_peak.error_pct,
        modulus_error_pct: c.modulus.error_pct,
        peak_deviatoric_mpa: Some(c.peak.scaled(1e-6)),
        axial_strain_at_peak: Some(c.strain_at_peak),
        youngs_modulus_mpa: Some(c.modulus.scaled(1e-6)),
        poisson_ratio: c.poisson,
        peak_shift_strain: Some(fin(c.peak_shift)),
        properties: Vec::new(),
        beyond_model: 0,
        plot,
    }
}

/// The report of a scalar test; `model(p)` is the model's value of `p` in SI.
pub fn scalar_test(t: &ScalarTest, model: impl Fn(Property) -> f64) -> TestReport {
    let mut props = Vec::new();
    let (mut sum, mut n) = (0.0, 0usize);
    let mut pairs: [Option<Pair>; 4] = [None; 4];
    for &(p, v) in &t.properties {
        let pair = Pair::new(v, model(p));
        if pair.measured != 0.0 {
            let r = (pair.model - pair.measured) / pair.measured.abs();
            sum += r * r;
            n += 1;
        }
        let slot = match p {
            Property::PeakDeviatoric => Some(0),
            Property::StrainAtPeak => Some(1),
            Property::YoungsModulus => Some(2),
            Property::PoissonRatio => Some(3),
            _ => None,
        };
        if let Some(k) = slot {
            pairs[k] = Some(pair);
        }
        let f = p.to_interface();
        props.push(PropertyReport {
            property: p.name().into(),
            measured: pair.measured * f,
            model: pair.model * f,
            error_pct: pair.error_pct,
        });
    }
    TestReport {
        test: t.name.clone(),
        kind: t.kind.name().into(),
        form: "scalar".into(),
        confining_mpa: t.confining / 1e6,
        strain_rate_per_s: None,
        source: format!("{}:{}", t.origin.file, t.origin.line),
        points: 0,
        off_envelope: 0,
        error: if n > 0 {
            fin((sum / n as f64).sqrt())
        } else {
            0.0
        },
        stages: PerStage::default(),
        stage_points: PerStage::default(),
        peak_strength_error_pct: pairs[0].and_then(|p| p.error_pct),
        peak_strain_error_pct: pairs[1].and_then(|p| p.error_pct),
        modulus_error_pct: pairs[2].and_then(|p| p.error_pct),
        peak_deviatoric_mpa: pairs[0].map(|p| p.scaled(1e-6)),
        axial_strain_at_peak: pairs[1],
        youngs_modulus_mpa: pairs[2].map(|p| p.scaled(1e-6)),
        poisson_ratio: pairs[3],
        peak_shift_strain: None,
        properties: props,
        beyond_model: 0,
        plot: None,
    }
}

fn stage_array(s: &PerStage<Option<f64>>) -> [Option<f64>; 5] {
    [s.elastic, s.pre_peak, s.peak, s.post_peak, s.residual]
}

/// Assembles the report: overall error and the worst stage.
pub fn assemble(tests: Vec<TestReport>, settings: serde_json::Value) -> Report {
    let overall = if tests.is_empty() {
        0.0
    } else {
        (tests.iter().map(|t| t.error * t.error).sum::<f64>() / tests.len() as f64).sqrt()
    };
    let mut worst: Option<Worst> = None;
    for t in &tests {
        for (k, e) in stage_array(&t.stages).iter().enumerate() {
            if let Some(e) = *e {
                let better = match &worst {
                    None => true,
                    Some(w) => e > w.error,
                };
                if better {
                    worst = Some(Worst {
                        test: t.test.clone(),
                        stage: STAGES[k].into(),
                        error: e,
                    });
                }
            }
        }
    }
    // Scalars only: the worst test, and its worst property in place of a stage.
    let worst = worst.unwrap_or_else(|| {
        let t = tests.iter().max_by(|a, b| a.error.total_cmp(&b.error));
        let prop = t.and_then(|t| {
            t.properties
                .iter()
                .max_by(|a, b| {
                    let m = |p: &PropertyReport| p.error_pct.map_or(0.0, f64::abs);
                    m(a).total_cmp(&m(b))
                })
                .map(|p| p.property.clone())
        });
        Worst {
            test: t.map_or(String::new(), |t| t.test.clone()),
            stage: prop.unwrap_or_default(),
            error: t.map_or(0.0, |t| t.error),
        }
    });
    let mut notes = Vec::new();
    for t in &tests {
        if t.off_envelope > 0 {
            notes.push(format!(
                "{}: {} row(s) off the loading envelope (unload-reload) left out",
                t.test, t.off_envelope
            ));
        }
    }
    for t in &tests {
        if t.beyond_model > 0 {
            notes.push(format!(
                "{}: the model's TWHC run stopped below the measured largest pressure (at 1.2 x \
                 its failure pressure); {} measured point(s) above it are compared with its last \
                 convergence",
                t.test, t.beyond_model
            ));
        }
    }
    if tests.iter().any(|t| t.peak_shift_strain.is_some()) {
        notes.push(
            "from the peak stage on, the model is read at the measured strain plus the peak-strain \
             difference (peak_shift_strain), so a stiffness error is not counted again after the peak"
                .into(),
        );
    }
    Report {
        overall_error: fin(overall),
        tests,
        worst,
        settings,
        notes,
        record: serde_json::Map::new(),
    }
}

fn cell(x: Option<f64>, worst: bool) -> String {
    match x {
        Some(v) => format!("{v:.4}{}", if worst { "*" } else { " " }),
        None => "-".into(),
    }
}

fn pct(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:+.1}"))
}

/// The table on stdout; the worst test's line and its worst stage are marked with `*`.
pub fn table(r: &Report) -> String {
    let mut s = String::new();
    let w = r
        .tests
        .iter()
        .map(|t| t.test.len())
        .max()
        .unwrap_or(4)
        .max(4);
    s.push_str(&format!(
        "  {:<w$} {:<8} {:>7} {:>8} {:>9} {:>9} {:>9} {:>9} {:>9} {:>8} {:>8} {:>8}\n",
        "test",
        "kind",
        "conf MPa",
        "error",
        "elastic",
        "pre_peak",
        "peak",
        "post_peak",
        "residual",
        "peak q %",
        "e_peak %",
        "E %"
    ));
    for t in &r.tests {
        let is_worst = t.test == r.worst.test;
        let st = stage_array(&t.stages);
        let cells: Vec<String> = (0..5)
            .map(|k| cell(st[k], is_worst && STAGES[k] == r.worst.stage))
            .collect();
        s.push_str(&format!(
            "{} {:<w$} {:<8} {:>7} {:>8.4} {:>9} {:>9} {:>9} {:>9} {:>9} {:>8} {:>8} {:>8}\n",
            if is_worst { "*" } else { " " },
            t.test,
            t.kind,
            t.confining_mpa,
            t.error,
            cells[0],
            cells[1],
            cells[2],
            cells[3],
            cells[4],
            pct(t.peak_strength_error_pct),
            pct(t.peak_strain_error_pct),
            pct(t.modulus_error_pct)
        ));
        for p in &t.properties {
            s.push_str(&format!(
                "    {:<w$} {}: measured {}, model {:.4}, {} %\n",
                "",
                p.property,
                p.measured,
                p.model,
                pct(p.error_pct)
            ));
        }
    }
    s.push_str(&format!(
        "overall error {:.4}; worst: test {}, stage {} ({:.4})\n",
        r.overall_error, r.worst.test, r.worst.stage, r.worst.error
    ));
    s
}

/// A file name for a test's SVG: the name with anything unusual replaced, numbered.
pub fn plot_name(k: usize, test: &str) -> String {
    let clean: String = test
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .take(60)
        .collect();
    format!("{:02}-{clean}.svg", k + 1)
}

/// Every `stride`-th point (and the last), so a logger file of a million rows plots quickly.
fn thin(points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    const MAX: usize = 4000;
    if points.len() <= MAX {
        return points;
    }
    let stride = points.len().div_ceil(MAX);
    let last = *points.last().unwrap_or(&(0.0, 0.0));
    let mut v: Vec<(f64, f64)> = points.into_iter().step_by(stride).collect();
    v.push(last);
    v
}

/// The SVG of one compared curve: measurement, model, model as aligned after the peak, and
/// the difference on the right axis, with the stages shaded and labelled by their error.
pub fn curve_svg(t: &CurveTest, c: &CurveComparison, model: &[CurvePoint]) -> String {
    let measured = thin(
        t.strain
            .iter()
            .zip(&t.q)
            .map(|(&e, &q)| (e, q / 1e6))
            .collect(),
    );
    let last = *t.strain.last().unwrap_or(&0.0);
    let model_pts = thin(
        model
            .iter()
            .filter(|p| p.axial_strain <= last)
            .map(|p| (p.axial_strain, p.q() / 1e6))
            .collect(),
    );
    let shifted = thin(
        t.strain
            .iter()
            .zip(&c.aligned)
            .zip(&c.stage_of)
            .filter(|(_, &s)| s >= 2)
            .map(|((&e, &a), _)| (e, a / 1e6))
            .collect(),
    );
    let diff = thin(
        t.strain
            .iter()
            .zip(c.aligned.iter().zip(&t.q))
            .map(|(&e, (&a, &q))| (e, (a - q) / 1e6))
            .collect(),
    );
    // The sign apart from the number, so a negative shift reads "strain - 0.00141", not
    // "strain + -0.00141" (issue 28).
    let shift_label = format!(
        "model, from the peak on read at strain {} {:.5} (peak aligned)",
        if c.peak_shift < 0.0 { '-' } else { '+' },
        c.peak_shift.abs()
    );
    let mut series = vec![
        plot::Series {
            label: "measured q (MPa)",
            points: &measured,
            axis: plot::Axis::Left,
            dashed: false,
        },
        plot::Series {
            label: "model q (MPa)",
            points: &model_pts,
            axis: plot::Axis::Left,
            dashed: false,
        },
    ];
    if c.peak_shift != 0.0 {
        series.push(plot::Series {
            label: &shift_label,
            points: &shifted,
            axis: plot::Axis::Left,
            dashed: true,
        });
    }
    series.push(plot::Series {
        label: "model - measured, as compared (MPa)",
        points: &diff,
        axis: plot::Axis::Right,
        dashed: true,
    });
    let (bounds, labels) = stage_bands(&c.stage_of, &t.strain, &c.stage_errors);
    let bands = bands_of(&bounds, &labels);
    let title = format!(
        "{} ({} {} MPa): error {:.4}; peak q {} %, strain at peak {} %, E {} %",
        t.name,
        t.kind.name(),
        t.confining / 1e6,
        c.error,
        pct(c.peak.error_pct),
        pct(c.strain_at_peak.error_pct),
        pct(c.modulus.error_pct)
    );
    stage_chart(&title, CURVE_AXES, &series, &bands)
}

/// Each stage's span along x, from its first point to the next stage's first point, and its
/// label (name and error).
fn stage_bands(
    stage_of: &[usize],
    xs: &[f64],
    errors: &[Option<f64>; 5],
) -> (Vec<(usize, f64, f64)>, Vec<String>) {
    let mut bounds: Vec<(usize, f64, f64)> = Vec::new();
    for (&s, &e) in stage_of.iter().zip(xs) {
        match bounds.last_mut() {
            Some(b) if b.0 == s => b.2 = e,
            _ => {
                if let Some(b) = bounds.last_mut() {
                    b.2 = e;
                }
                bounds.push((s, e, e));
            }
        }
    }
    let labels = bounds
        .iter()
        .map(|b| {
            format!(
                "{} {}",
                STAGES[b.0],
                errors[b.0].map_or("-".into(), |e| format!("{e:.3}"))
            )
        })
        .collect();
    (bounds, labels)
}

fn bands_of<'a>(bounds: &[(usize, f64, f64)], labels: &'a [String]) -> Vec<plot::Band<'a>> {
    bounds
        .iter()
        .zip(labels)
        .map(|(b, l)| plot::Band {
            x0: b.1,
            x1: b.2,
            label: l,
        })
        .collect()
}

/// The report of a compared TWHC test: its stages, and as properties the failure pressure and
/// the elastic convergence per MPa (the driver's `summary.json` names).
pub fn twhc_test(t: &TwhcTest, c: &TwhcComparison, plot: Option<String>) -> TestReport {
    let prop = |name: &str, p: Pair| PropertyReport {
        property: name.into(),
        measured: fin(p.measured),
        model: fin(p.model),
        error_pct: p.error_pct,
    };
    TestReport {
        test: t.name.clone(),
        kind: "twhc".into(),
        form: "curve".into(),
        confining_mpa: 0.0,
        strain_rate_per_s: None,
        source: format!("{}:{}", t.origin.file, t.origin.line),
        points: t.pressure.len(),
        off_envelope: 0,
        error: fin(c.error),
        stages: PerStage::from(c.stage_errors.map(|e| e.map(fin))),
        stage_points: PerStage::from(c.stage_points),
        peak_strength_error_pct: None,
        peak_strain_error_pct: None,
        modulus_error_pct: None,
        peak_deviatoric_mpa: None,
        axial_strain_at_peak: None,
        youngs_modulus_mpa: None,
        poisson_ratio: None,
        peak_shift_strain: None,
        properties: vec![
            prop("failure_pressure_mpa", c.failure_pressure.scaled(1e-6)),
            // m/Pa to mm/MPa: 1e3 * 1e6.
            prop(
                "elastic_convergence_mm_per_mpa",
                c.elastic_slope.scaled(1e9),
            ),
        ],
        beyond_model: c.beyond_model,
        plot,
    }
}

/// Measured and model convergence against pressure, the stages shaded.
pub fn twhc_svg(t: &TwhcTest, c: &TwhcComparison, pressure: &[f64], conv: &[f64]) -> String {
    let mm = |p: &[f64], v: &[f64]| -> Vec<(f64, f64)> {
        thin(p.iter().zip(v).map(|(&p, &v)| (p / 1e6, v * 1e3)).collect())
    };
    let measured = mm(&t.pressure, &t.convergence);
    let model = mm(pressure, conv);
    let series = [
        plot::Series {
            label: "measured convergence (mm)",
            points: &measured,
            axis: plot::Axis::Left,
            dashed: false,
        },
        plot::Series {
            label: "model convergence (mm)",
            points: &model,
            axis: plot::Axis::Left,
            dashed: false,
        },
    ];
    let p_mpa: Vec<f64> = t.pressure.iter().map(|p| p / 1e6).collect();
    let (bounds, labels) = stage_bands(&c.stage_of, &p_mpa, &c.stage_errors);
    let bands = bands_of(&bounds, &labels);
    let title = format!(
        "{} (twhc): error {:.4}; failure pressure {} %, elastic convergence {} %",
        t.name,
        c.error,
        pct(c.failure_pressure.error_pct),
        pct(c.elastic_slope.error_pct)
    );
    stage_chart(&title, TWHC_AXES, &series, &bands)
}

/// Writes a report folder: the plots, `report.json` and `report.html`, each atomically; the
/// folder is made here, after the runs. Returns the JSON text.
pub fn write_folder(
    dir: &std::path::Path,
    rep: &Report,
    plots: &[(String, String)],
    measured: &[Measured],
) -> crate::error::Result<String> {
    use crate::output::atomic;
    crate::output::create_dir(dir)?;
    for (name, svg) in plots {
        atomic::write(&dir.join(name), svg.as_bytes())?;
    }
    let json = atomic::write_json(&dir.join("report.json"), rep)?;
    atomic::write(&dir.join("report.html"), html(rep, measured)?.as_bytes())?;
    Ok(json)
}

/// A chart's axis titles: x, left y, and the right y axis where there is one.
type Axes = (&'static str, &'static str, Option<&'static str>);
/// A compression test's: q against axial strain, the model's misfit on the right.
const CURVE_AXES: Axes = (
    "axial strain (-)",
    "deviatoric stress q (MPa)",
    Some("model - measured (MPa)"),
);
/// A TWHC test's: the borehole's convergence against the external pressure.
const TWHC_AXES: Axes = ("external pressure (MPa)", "borehole convergence (mm)", None);

/// The SVG of a measured-against-model chart with its stage bands.
fn stage_chart(title: &str, axes: Axes, series: &[plot::Series], bands: &[plot::Band]) -> String {
    plot::svg(&plot::Chart {
        title,
        x_label: axes.0,
        y_left: axes.1,
        y_right: axes.2,
        series,
        bands,
    })
}
