//! The report's time histories: the nominal case and the worst ones over the p5-p95 envelope
//! of every case, from `series`.

use super::cases::{Cases, NominalRun, NOMINAL_INTERVAL_S};
use super::error::ReportError;
use super::page::{floats, show};
use crate::campaign::spec::Campaign;
use crate::campaign::Tables;
use crate::report::html::Page;
use crate::report::number;
use crate::report::plot::{Axis, Figure, Scale, Shape, BLUE, DARK, PALETTE, RED};
use polars::prelude::*;

/// How many worst cases the time histories show at most.
pub const WORST_CASES: usize = 3;

/// A quantity of the time histories: its `series` column, label and scale.
const HISTORIES: [(&str, &str, &str, Scale); 5] = [
    (
        "theta_deg",
        "Libration angle",
        "libration angle θ (deg)",
        Scale::Linear,
    ),
    (
        "eps_m",
        "Lateral displacement of m2",
        "lateral displacement ε (m)",
        Scale::Linear,
    ),
    (
        "l1_m",
        "Tether 1 length",
        "tether 1 length l1 (m)",
        Scale::Linear,
    ),
    (
        "T1_N",
        "Tension in tether 1",
        "tension in tether 1 T1 (N)",
        Scale::Linear,
    ),
    (
        "a_lab_g",
        "Residual acceleration at the g-laboratory",
        "residual acceleration |a_lab| (g)",
        Scale::Log,
    ),
];

/// The worst cases, each with why: highest residual micro-g, longest (or no) settling, lowest
/// minimum tension in tether 1.
fn worst_cases(cases: &Cases) -> Vec<(u64, String)> {
    let pick = |metric: &str, key: fn(f64) -> f64| {
        let v = cases.metric(metric);
        (0..cases.len())
            .max_by(|&a, &b| key(v[a]).total_cmp(&key(v[b])).then(b.cmp(&a)))
            .map(|i| cases.ids[i])
    };
    let candidates = [
        (
            pick("residual_accel_rms_g", |v| v),
            "highest residual micro-g",
        ),
        (
            pick("settling_time_s", |v| {
                if v.is_nan() {
                    f64::INFINITY
                } else {
                    v
                }
            }),
            "longest settling",
        ),
        (
            pick("tension_min_1_n", |v| -v),
            "lowest tension in tether 1",
        ),
    ];
    // A case worst by several criteria is drawn once, with every reason.
    let mut out: Vec<(u64, Vec<&'static str>)> = Vec::new();
    for (id, why) in candidates {
        let Some(id) = id else { continue };
        match out.iter_mut().find(|(o, _)| *o == id) {
            Some((_, reasons)) => reasons.push(why),
            None => out.push((id, vec![why])),
        }
    }
    out.truncate(WORST_CASES);
    out.into_iter()
        .map(|(id, reasons)| (id, reasons.join(" and ")))
        .collect()
}

/// Writes the section: every [`HISTORIES`] quantity against time, for the nominal case and
/// the [`worst_cases`], over the envelope of all cases.
pub(super) fn histories(
    page: &mut Page,
    c: &Campaign,
    tables: &Tables,
    cases: &Cases,
    nominal: &NominalRun,
) -> Result<(), ReportError> {
    page.section("histories", "Time histories");
    let Some(series) = &tables.series else {
        page.paragraph("No series.parquet in this campaign (traces.series_interval_s = 0).");
        return Ok(());
    };
    let envelope = envelope(series)?;
    let worst = worst_cases(cases);
    let mut worst_series = Vec::new();
    for (id, _) in &worst {
        let df = series
            .clone()
            .filter(col("case_id").eq(lit(*id)))
            .sort(["t_s"], Default::default())
            .collect()?;
        worst_series.push(df);
    }
    let who: Vec<String> = worst
        .iter()
        .map(|(id, why)| format!("case {id} ({why})"))
        .collect();
    intro(page, c, nominal, &who);
    for history in HISTORIES {
        let worst = (&worst_series[..], &who[..]);
        history_figure(page, c, &envelope, worst, nominal, history)?;
    }
    Ok(())
}

/// The 5th and 95th percentiles of every [`HISTORIES`] column at each instant, over all cases.
fn envelope(series: &LazyFrame) -> PolarsResult<DataFrame> {
    let quantile = |q: f64, name: &str, suffix: &str| {
        col(name)
            .quantile(lit(q), QuantileMethod::Linear)
            .alias(format!("{name}{suffix}"))
    };
    let aggs: Vec<Expr> = HISTORIES
        .iter()
        .flat_map(|(name, ..)| [quantile(0.05, name, "_p05"), quantile(0.95, name, "_p95")])
        .collect();
    series
        .clone()
        .group_by([col("t_s")])
        .agg(aggs)
        .sort(["t_s"], Default::default())
        .collect()
}

/// What the figures show, and what the series' sampling cannot.
fn intro(page: &mut Page, c: &Campaign, nominal: &NominalRun, who: &[String]) {
    let listed = if who.is_empty() {
        "none".to_string()
    } else {
        who.join(", ")
    };
    let drawn = match &nominal.run {
        Ok(_) => format!(
            "The nominal case (rerun, sampled every {} s) and the worst cases: {listed}",
            number(NOMINAL_INTERVAL_S)
        ),
        Err(e) => format!(
            "The worst cases: {listed} (the nominal case is not drawn: it failed to run, {e})"
        ),
    };
    page.paragraph(&format!(
        "{drawn}; over the band between the 5th and 95th percentiles of all cases at each \
         instant (series.parquet, every {} s). The worst cases and the band come from those \
         samples: motion faster than them (m2 ringing along the line, a period near 50 s at \
         the station-keeping lengths) shows aliased, as jagged lines; a case's MCAP trace holds \
         it at the trace rate (traces/, when the campaign traced the case; `tethermc replay DIR \
         --case N` writes one for any case).",
        number(c.traces.series_interval_s)
    ));
}

/// One quantity against time: the envelope, the worst cases (their series and labels), the
/// nominal case and, on a log scale, the micro-g requirement.
fn history_figure(
    page: &mut Page,
    c: &Campaign,
    envelope: &DataFrame,
    (worst_series, who): (&[DataFrame], &[String]),
    nominal: &NominalRun,
    (name, title, label, scale): (&str, &str, &str, Scale),
) -> Result<(), ReportError> {
    let t = floats(envelope, "t_s")?;
    let (lo, hi) = (
        floats(envelope, &format!("{name}_p05"))?,
        floats(envelope, &format!("{name}_p95"))?,
    );
    let band = (0..t.len()).map(|i| (t[i], lo[i], hi[i])).collect();
    let mut fig = Figure::new(
        &format!("{title}: nominal, worst cases and the p5-p95 envelope"),
        Axis::linear("time (s)"),
        Axis::new(label, scale),
    )
    .layer(Shape::Band(band), BLUE, "p5-p95 of all cases");
    for (k, (df, who)) in worst_series.iter().zip(who).enumerate() {
        let points = floats(df, "t_s")?
            .into_iter()
            .zip(floats(df, name)?)
            .collect();
        fig = fig.layer(Shape::Line(points), PALETTE[k % PALETTE.len()], who);
    }
    fig = fig.layer(Shape::Line(nominal.history(name)), DARK, "nominal");
    if scale == Scale::Log {
        let req = c.criteria.microg_g;
        fig = fig.layer(
            Shape::HLine(req),
            RED,
            &format!("requirement {} g", number(req)),
        );
    }
    show(page, &fig, &format!("{title} against time."))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::metrics::Metrics;

    #[test]
    fn a_case_worst_by_two_criteria_is_drawn_once_with_both_reasons() {
        let mut metrics = vec![vec![0.0; 3]; Metrics::NAMES.len()];
        let mut put = |name: &str, v: [f64; 3]| {
            let j = Metrics::NAMES.iter().position(|n| *n == name).unwrap();
            metrics[j] = v.to_vec();
        };
        put("residual_accel_rms_g", [3e-8, 1e-8, 2e-8]);
        put("settling_time_s", [100.0, f64::NAN, 200.0]);
        put("tension_min_1_n", [5.0, 1.0, 4.0]);
        let cases = Cases {
            ids: vec![10, 11, 12],
            inputs: Vec::new(),
            constant: Vec::new(),
            metrics,
            failed: vec![false; 3],
        };
        assert_eq!(
            worst_cases(&cases),
            [
                (10, "highest residual micro-g".to_string()),
                (
                    11,
                    "longest settling and lowest tension in tether 1".to_string()
                )
            ]
        );
    }
}
