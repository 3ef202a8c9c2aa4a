//! One row of a measurement file into its test: the row's test, kind and confining stress,
//! a new test on its first row, and the row's point (a curve point on the loading envelope,
//! a TWHC point, or a scalar property) checked against what the test's first row said.

use super::cells::{
    Cells, DEFORMATION_ACCEPTED, DEFORMATION_RANGE, RATE_ACCEPTED, RATE_RANGE, STRAIN_ACCEPTED,
    STRAIN_RANGE, STRESS_ACCEPTED, STRESS_RANGE,
};
use super::header::Header;
use super::{CurveTest, Kind, Measured, Origin, ScalarTest, TwhcTest, PROPERTIES};
use crate::error::Result;

/// A test being gathered from its rows.
pub(super) struct Building {
    pub(super) measured: Measured,
    /// Largest axial strain kept so far (the loading envelope).
    envelope: f64,
    /// Each kept point's lateral strain, while every point has one.
    pub(super) lateral_ok: bool,
}

/// What every row says of its test: its name, kind and confining stress (Pa).
pub(super) struct RowKey<'r> {
    pub(super) name: &'r str,
    kind: Kind,
    confining: f64,
}

/// The row's test, kind and confining stress.
pub(super) fn key<'r>(h: &Header, cells: &'r Cells) -> Result<RowKey<'r>> {
    let name = cells.text(h.test);
    if name.is_empty() {
        return Err(cells.err(h.test, "empty test name".into()));
    }
    let kind_text = cells.text(h.kind);
    let kind = Kind::parse(kind_text).ok_or_else(|| {
        cells.err(
            h.kind,
            format!("unknown kind {kind_text:?}: accepted triaxial, uniaxial, twhc"),
        )
    })?;
    let confining = match h.confining {
        Some(c) => cells.number(c, (0.0, 1000.0), "MPa in [0, 1000]")? * 1e6,
        None if kind == Kind::Twhc => 0.0,
        None => {
            return Err(h.missing(
                "confining_mpa",
                &format!("rows of kind {} need it", kind.name()),
            ))
        }
    };
    if kind == Kind::Uniaxial && confining != 0.0 {
        return Err(cells.err(
            h.confining.unwrap_or(h.kind),
            "a uniaxial test has 0 MPa confining (use kind triaxial)".into(),
        ));
    }
    Ok(RowKey {
        name,
        kind,
        confining,
    })
}

/// A new test from its first row (its points are added by [`add`]).
pub(super) fn start(h: &Header, cells: &Cells, row: &RowKey) -> Result<Building> {
    let RowKey {
        name,
        kind,
        confining,
    } = *row;
    let origin = Origin {
        file: h.file.to_string(),
        line: cells.line,
    };
    let measured = if h.scalar {
        if kind == Kind::Twhc {
            return Err(cells.err(
                h.kind,
                "scalar properties of a twhc test are not supported: accepted triaxial, uniaxial"
                    .into(),
            ));
        }
        Measured::Scalar(ScalarTest {
            name: name.to_string(),
            kind,
            confining,
            properties: Vec::new(),
            origin,
        })
    } else if kind == Kind::Twhc {
        Measured::Twhc(TwhcTest {
            name: name.to_string(),
            confining,
            pressure: Vec::new(),
            convergence: Vec::new(),
            origin,
        })
    } else {
        Measured::Curve(CurveTest {
            name: name.to_string(),
            kind,
            confining,
            strain_rate: cells.optional(h.rate, RATE_RANGE, RATE_ACCEPTED)?,
            strain: Vec::new(),
            q: Vec::new(),
            lateral: Some(Vec::new()),
            off_envelope: 0,
            origin,
        })
    };
    Ok(Building {
        measured,
        envelope: f64::NEG_INFINITY,
        lateral_ok: true,
    })
}

/// Adds the row's point to its test `b`, refused where the row contradicts the test's first
/// row (kind, confining stress, strain rate) or a property is given twice.
pub(super) fn add(h: &Header, cells: &Cells, row: &RowKey, b: &mut Building) -> Result<()> {
    let RowKey {
        name,
        kind,
        confining,
    } = *row;
    let (first_kind, first_conf) = match &b.measured {
        Measured::Curve(t) => (t.kind, t.confining),
        Measured::Twhc(t) => (Kind::Twhc, t.confining),
        Measured::Scalar(t) => (t.kind, t.confining),
    };
    if kind != first_kind {
        return Err(cells.err(
            h.kind,
            format!(
                "test {name:?} changes kind from {} (line {}) to {}",
                first_kind.name(),
                b.measured.origin().line,
                kind.name()
            ),
        ));
    }
    if confining != first_conf {
        return Err(cells.err(
            h.confining.unwrap_or(h.kind),
            format!(
                "test {name:?} changes confining stress from {} MPa (line {})",
                first_conf / 1e6,
                b.measured.origin().line
            ),
        ));
    }
    match &mut b.measured {
        Measured::Scalar(t) => {
            let p = cells.text(h.prop);
            let Some(&(_, prop, factor)) = PROPERTIES.iter().find(|e| e.0 == p) else {
                let names: Vec<&str> = PROPERTIES.iter().map(|e| e.0).collect();
                return Err(cells.err(
                    h.prop,
                    format!("unknown property {p:?}: accepted {}", names.join(", ")),
                ));
            };
            if p == "ucs_mpa" && kind != Kind::Uniaxial {
                return Err(cells.err(h.prop, "ucs_mpa belongs to a uniaxial test".into()));
            }
            let v = cells.number(h.value, (-1e6, 1e6), "a number in [-1e6, 1e6]")?;
            if t.properties.iter().any(|&(q, _)| q == prop) {
                return Err(cells.err(h.prop, format!("test {name:?} gives {} twice", prop.name())));
            }
            t.properties.push((prop, v * factor));
        }
        Measured::Twhc(t) => {
            let cp = h
                .pressure
                .ok_or_else(|| cells.missing("pressure_mpa", "needed by twhc rows"))?;
            let cc = h
                .convergence
                .ok_or_else(|| cells.missing("convergence_mm", "needed by twhc rows"))?;
            t.pressure
                .push(cells.number(cp, STRESS_RANGE, STRESS_ACCEPTED)? * 1e6);
            t.convergence
                .push(cells.number(cc, (-1e3, 1e3), "mm in [-1000, 1000]")? * 1e-3);
        }
        Measured::Curve(t) => {
            let rate = cells.optional(h.rate, RATE_RANGE, RATE_ACCEPTED)?;
            if rate != t.strain_rate {
                let show = |r: Option<f64>| r.map_or("none".to_string(), |r| format!("{r} /s"));
                return Err(cells.err(
                    h.rate.unwrap_or(h.kind),
                    format!(
                        "test {name:?} changes strain rate from {} (line {}) to {}: one rate per test",
                        show(t.strain_rate),
                        t.origin.line,
                        show(rate)
                    ),
                ));
            }
            let why = "needed by triaxial and uniaxial rows";
            let ce = h.axial.ok_or_else(|| cells.missing("axial_strain", why))?;
            let cq = h
                .deviatoric
                .ok_or_else(|| cells.missing("deviatoric_mpa", why))?;
            let ea = cells.number(ce, STRAIN_RANGE, STRAIN_ACCEPTED)?;
            let q = cells.number(cq, STRESS_RANGE, STRESS_ACCEPTED)? * 1e6;
            let el = cells.optional(h.lateral, DEFORMATION_RANGE, DEFORMATION_ACCEPTED)?;
            let ev = cells.optional(h.volumetric, DEFORMATION_RANGE, DEFORMATION_ACCEPTED)?;
            // The loading envelope: unloading and reloading up to the previous largest
            // strain are left out; the curve goes on where reloading passes it.
            if ea <= b.envelope {
                t.off_envelope += 1;
                return Ok(());
            }
            b.envelope = ea;
            t.strain.push(ea);
            t.q.push(q);
            // Area strain ev = 1 - (1 - ea)(1 - el) gives el when only ev is measured,
            // held to the same bound as a measured one.
            let el = match (el, ev, h.volumetric) {
                (None, Some(ev), Some(cv)) => {
                    let el = 1.0 - (1.0 - ev) / (1.0 - ea);
                    if !(DEFORMATION_RANGE.0..=DEFORMATION_RANGE.1).contains(&el) {
                        return Err(cells.err(
                            cv,
                            format!(
                                "with axial strain {ea} it gives a lateral strain {el}: accepted {DEFORMATION_ACCEPTED}"
                            ),
                        ));
                    }
                    Some(el)
                }
                _ => el,
            };
            match (el, t.lateral.as_mut()) {
                (Some(el), Some(v)) if b.lateral_ok => v.push(el),
                _ => b.lateral_ok = false,
            }
        }
    }
    Ok(())
}
