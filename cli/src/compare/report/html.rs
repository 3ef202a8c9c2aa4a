//! `report.html` through its askama template (cli/templates/report.html): the table of the
//! tests with the worst stage's cell marked, each test's section and plot, the notes and the
//! settings, every value escaped by the template.

use super::{pct, stage_array, Report};
use crate::compare::campaign::Measured;
use crate::compare::STAGES;

/// `report.html`'s template (cli/templates/report.html): every `{{ }}` is escaped by
/// askama with [`crate::output::xml::Markup`] (cli/askama.toml).
#[derive(askama::Template)]
#[template(path = "report.html")]
struct Html<'a> {
    overall_error: String,
    worst_test: &'a str,
    worst_stage: &'a str,
    worst_error: String,
    stages: &'a [&'a str],
    rows: Vec<HtmlRow<'a>>,
    sections: Vec<HtmlSection<'a>>,
    notes: &'a [String],
    settings: String,
}

/// A test's line of the table.
struct HtmlRow<'a> {
    test: &'a str,
    kind: &'a str,
    confining_mpa: f64,
    error: String,
    stages: Vec<HtmlCell>,
    peak_strength: String,
    peak_strain: String,
    modulus: String,
}

/// A stage's cell, the worst one marked.
struct HtmlCell {
    worst: bool,
    value: String,
}

/// A test's section: where it came from, its properties and its plot.
struct HtmlSection<'a> {
    test: &'a str,
    source: &'a str,
    /// A curve's points on the loading envelope and those left out as unload-reload.
    envelope: Option<(usize, usize)>,
    properties: Vec<HtmlProperty<'a>>,
    plot: Option<&'a str>,
}

/// A scalar property's line.
struct HtmlProperty<'a> {
    property: &'a str,
    measured: f64,
    model: String,
    error: String,
}

/// `report.html`: the table with the worst cell marked, then each test's plot.
pub fn html(r: &Report, measured: &[Measured]) -> crate::error::Result<String> {
    let rows = r
        .tests
        .iter()
        .map(|t| HtmlRow {
            test: &t.test,
            kind: &t.kind,
            confining_mpa: t.confining_mpa,
            error: format!("{:.4}", t.error),
            stages: stage_array(&t.stages)
                .iter()
                .enumerate()
                .map(|(k, e)| HtmlCell {
                    worst: t.test == r.worst.test && STAGES[k] == r.worst.stage,
                    value: e.map_or("-".into(), |e| format!("{e:.4}")),
                })
                .collect(),
            peak_strength: pct(t.peak_strength_error_pct),
            peak_strain: pct(t.peak_strain_error_pct),
            modulus: pct(t.modulus_error_pct),
        })
        .collect();
    let sections = r
        .tests
        .iter()
        .zip(measured)
        .map(|(t, m)| HtmlSection {
            test: &t.test,
            source: &t.source,
            envelope: match m {
                Measured::Curve(c) => Some((c.strain.len(), c.off_envelope)),
                _ => None,
            },
            properties: t
                .properties
                .iter()
                .map(|p| HtmlProperty {
                    property: &p.property,
                    measured: p.measured,
                    model: format!("{:.4}", p.model),
                    error: pct(p.error_pct),
                })
                .collect(),
            plot: t.plot.as_deref(),
        })
        .collect();
    let page = Html {
        overall_error: format!("{:.4}", r.overall_error),
        worst_test: &r.worst.test,
        worst_stage: &r.worst.stage,
        worst_error: format!("{:.4}", r.worst.error),
        stages: &STAGES,
        rows,
        sections,
        notes: &r.notes,
        settings: serde_json::to_string_pretty(&r.settings).unwrap_or_default(),
    };
    askama::Template::render(&page)
        .map_err(|e| crate::error::CliError::Other(format!("report.html: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::campaign;
    use crate::compare::report::{assemble, scalar_test, Report};

    /// The report of a scalar table whose one test is named `name`, with a note and
    /// settings that hold markup characters too.
    fn report_of(name: &str) -> (Report, Vec<Measured>) {
        let csv = format!(
            "test,kind,confining_mpa,property,value\n{},uniaxial,0,ucs_mpa,30\n{},uniaxial,0,youngs_modulus_mpa,9000\n",
            quoted(name),
            quoted(name)
        );
        let measured = campaign::read_from(csv.as_bytes(), "m.csv").unwrap();
        let tests = measured
            .iter()
            .map(|m| match m {
                Measured::Scalar(t) => scalar_test(t, |_| 1.0),
                _ => unreachable!("a scalar table"),
            })
            .collect();
        let mut r = assemble(tests, serde_json::json!({ "model": "it's <b>" }));
        r.notes.push("a & b's <note>".into());
        (r, measured)
    }

    /// A CSV field holding `s`, quotes doubled.
    fn quoted(s: &str) -> String {
        format!("\"{}\"", s.replace('"', "\"\""))
    }

    #[test]
    fn a_test_name_with_markup_comes_out_escaped() {
        let name = r#"s<1 & "dry""#;
        let (r, measured) = report_of(name);
        let html = html(&r, &measured).unwrap();
        let escaped = "s&lt;1 &amp; &quot;dry&quot;";
        assert!(html.contains(&format!("<tr><td>{escaped}</td>")), "{html}");
        assert!(html.contains(&format!("<h2>{escaped}</h2>")), "{html}");
        assert!(html.contains(&format!("test <b>{escaped}</b>")), "{html}");
        assert!(!html.contains("s<1"), "{html}");
        assert!(!html.contains("\"dry"), "{html}");
        assert!(html.contains("a &amp; b&apos;s &lt;note&gt;"), "{html}");
        assert!(html.contains("it&apos;s &lt;b&gt;"), "{html}");
    }
}
