//! The report's first section: the campaign at a glance, what `[set]` fixed away from the
//! design, the dispersions, and the cases per status.

use super::error::ReportError;
use super::page::{input_label, query_table};
use crate::campaign::dist::Distribution;
use crate::campaign::sampling::nominal_inputs;
use crate::campaign::spec::{Campaign, SkLengths, MASS_ERROR_NAMES};
use crate::campaign::{RunRecord, Tables};
use crate::physics::params::Range;
use crate::report::html::{Page, Row};
use crate::report::number;

/// The status rows of the summary.
pub const STATUS_SQL: &str = "SELECT name, count, probability FROM summary WHERE kind = 'status'";

/// Writes the section: the campaign's settings, whether the tables are partial, the values
/// fixed by `[set]`, the dispersions and the cases per status.
pub(super) fn glance(
    page: &mut Page,
    c: &Campaign,
    manifest: &RunRecord,
    tables: &Tables,
) -> Result<(), ReportError> {
    page.section("glance", "The campaign at a glance");
    page.table("campaign", &["", "value"], &campaign_rows(c, manifest));
    partial_note(page, c, manifest);
    set_table(page, c);
    dispersions_table(page, c);
    page.heading("Cases per status");
    query_table(page, tables, "status", STATUS_SQL)
}

/// The campaign's settings and the run's figures from its manifest, a row each.
fn campaign_rows(c: &Campaign, manifest: &RunRecord) -> Vec<Row> {
    let figures = &manifest.figures;
    let field = |value: Option<f64>| value.map_or("—".to_string(), number);
    let sensor = c.sensor.as_ref().map_or("perfect".to_string(), |s| {
        let noise: Vec<String> = s
            .noise_sds()
            .iter()
            .map(|(name, sd)| format!("{name} = {}", number(*sd)))
            .collect();
        format!(
            "sampled at {} Hz and held; white noise, 1 sd per sample (each tether's length \
             apart): {}; biases drawn once per case (see Dispersions)",
            number(s.rate_hz),
            noise.join(", ")
        )
    });
    let lengths = match c.sk_lengths {
        SkLengths::Design => "design (l_sk as given)",
        SkLengths::Trimmed { .. } => {
            "trimmed to the estimated masses, l_sk2 = l_sk1 m1_est / m3_est (the estimate errors \
             under Dispersions)"
        }
    };
    let rows = [
        ("campaign", c.name.clone()),
        ("scenario", c.scenario.name().to_string()),
        ("cases", c.cases.to_string()),
        ("seed", c.seed.to_string()),
        ("sampling", c.sampling.name().to_string()),
        ("duration of each case (s)", number(c.duration_s)),
        (
            "integrator",
            format!(
                "rtol {}, {}; a case stops (timeout) after {} RHS evaluations{}",
                number(c.rtol),
                if c.max_step_s.is_finite() {
                    format!("steps of at most {} s", number(c.max_step_s))
                } else {
                    "no step limit".to_string()
                },
                c.max_rhs_evals,
                if c.max_case_wall_s.is_finite() {
                    format!(" or {} s of wall time", number(c.max_case_wall_s))
                } else {
                    String::new()
                }
            ),
        ),
        ("sensors", sensor),
        ("station-keeping lengths", lengths.to_string()),
        ("wall time (s)", field(figures.wall_s)),
        ("threads", field(figures.threads.map(|t| t as f64))),
        (
            "tethermc version",
            figures.tethermc_version.clone().unwrap_or("—".to_string()),
        ),
    ];
    rows.into_iter()
        .map(|(k, v)| Row::new(vec![k.to_string(), v]))
        .collect()
}

/// Says when the tables hold only part of the campaign: a sharded run not all of whose shards
/// finished, or an unfinished run.
fn partial_note(page: &mut Page, c: &Campaign, manifest: &RunRecord) {
    if let Some((done, count)) = manifest.partial_shards() {
        let begun = manifest.cases_in_unfinished_shards();
        let others = if begun > 0 {
            format!(" and the {begun} the others have finished so far")
        } else {
            String::new()
        };
        page.paragraph(&format!(
            "Partial: a sharded run with {done} of {count} shards finished; every table and \
             figure below holds only their cases{others}, not the {} of the campaign.",
            c.cases
        ));
    } else if let Some((done, total)) = manifest.partial_run() {
        page.paragraph(&format!(
            "Partial: an unfinished run with {done} of its {total} cases done; every table and \
             figure below holds only those (the worst cases' traces come when it finishes)."
        ));
    }
}

/// The parameters `[set]` fixed away from their design values, beside those values.
fn set_table(page: &mut Page, c: &Campaign) {
    page.heading("Fixed away from the design ([set])");
    let set = c.set_values();
    if set.is_empty() {
        page.paragraph("Nothing: every parameter that is not dispersed has its design value.");
    } else {
        let rows: Vec<Row> = set
            .iter()
            .map(|(spec, value, design)| {
                let shown = |v: f64| match spec.range {
                    Range::Flag => (if v != 0.0 { "true" } else { "false" }).to_string(),
                    _ => number(v),
                };
                let value = match c.varies(spec) {
                    Some(how) => format!("{}, {how}", shown(*value)),
                    None => shown(*value),
                };
                Row::new(vec![
                    input_label(spec.name),
                    value,
                    shown(*design),
                    spec.doc.to_string(),
                ])
                .with_id(format!("set-{}", spec.name))
            })
            .collect();
        page.table(
            "set",
            &[
                "parameter",
                "value in every case",
                "design value",
                "meaning",
            ],
            &rows,
        );
    }
}

/// Each dispersed input, the sensor biases and the mass estimate errors: distribution,
/// parameters, how it is applied and its nominal value.
fn dispersions_table(page: &mut Page, c: &Campaign) {
    page.heading("Dispersions");
    let nominal = nominal_inputs(c);
    let row = |name: &str, dist: &Distribution, applied: &str, nominal: f64| {
        let fields: Vec<String> = dist
            .fields()
            .iter()
            .map(|(k, v)| format!("{k} = {}", number(*v)))
            .collect();
        Row::new(vec![
            input_label(name),
            dist.kind().to_string(),
            fields.join(", "),
            applied.to_string(),
            number(nominal),
        ])
        .with_id(format!("dispersion-{name}"))
    };
    let mut rows: Vec<Row> = c
        .dispersions
        .iter()
        .zip(&nominal.values)
        .map(|(d, nominal)| {
            let applied = if d.relative {
                "factor on nominal"
            } else {
                "absolute"
            };
            row(&d.name, &d.dist, applied, *nominal)
        })
        .collect();
    // The other sampled inputs: the sensors' biases and the mass estimate errors.
    if let Some(s) = &c.sensor {
        for (name, dist) in s.biases() {
            rows.push(row(name, dist, "added to the measurement", 0.0));
        }
    }
    if let SkLengths::Trimmed { mass_error } = &c.sk_lengths {
        for name in MASS_ERROR_NAMES {
            rows.push(row(
                name,
                mass_error,
                "relative error: m_est = m (1 + e)",
                0.0,
            ));
        }
    }
    page.table(
        "dispersions",
        &[
            "input",
            "distribution",
            "parameters",
            "applied as",
            "nominal",
        ],
        &rows,
    );
}
