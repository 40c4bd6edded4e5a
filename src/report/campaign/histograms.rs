//! The report's histograms of the metrics users decide on, the nominal case marked.

use super::cases::{Cases, NominalRun};
use super::error::ReportError;
use super::page::show;
use crate::campaign::spec::Campaign;
use crate::report::html::Page;
use crate::report::number;
use crate::report::plot::{Axis, Figure, Scale, Shape, BLUE, DARK, RED};
use crate::report::stats::histogram;

pub const HISTOGRAM_BINS: usize = 30;

/// A histogram of the report: which metrics (summed), how to label and scale them.
struct HistogramSpec {
    metrics: &'static [&'static str],
    title: &'static str,
    label: &'static str,
    scale: Scale,
    /// What a missing value means, for the caption.
    missing: &'static str,
}

const HISTOGRAMS: [HistogramSpec; 5] = [
    HistogramSpec {
        metrics: &["settling_time_s"],
        title: "Settling time",
        label: "settling time (s)",
        scale: Scale::Linear,
        missing: "never settled",
    },
    HistogramSpec {
        metrics: &["residual_accel_rms_g"],
        title: "Residual acceleration at the g-laboratory (RMS over the end window)",
        label: "residual acceleration |a_lab|, RMS (g)",
        scale: Scale::Log,
        missing: "no value",
    },
    HistogramSpec {
        metrics: &["tension_min_1_n"],
        title: "Minimum tension in tether 1",
        label: "minimum tension T1 (N)",
        scale: Scale::Linear,
        missing: "no value",
    },
    HistogramSpec {
        metrics: &["tension_min_2_n"],
        title: "Minimum tension in tether 2",
        label: "minimum tension T2 (N)",
        scale: Scale::Linear,
        missing: "no value",
    },
    HistogramSpec {
        metrics: &["slack_time_1_s", "slack_time_2_s"],
        title: "Slack time, tethers 1 and 2 together",
        label: "total slack time (s)",
        scale: Scale::Linear,
        missing: "no value",
    },
];

/// Histogram bars of `values` on `scale`: equal bins in plot coordinates.
fn histogram_bars(values: &[f64], scale: Scale) -> Vec<(f64, f64, f64)> {
    let u: Vec<f64> = values
        .iter()
        .map(|&v| scale.forward(v))
        .filter(|u| u.is_finite())
        .collect();
    let (mut lo, mut hi) = u
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if u.is_empty() {
        return Vec::new();
    }
    // All equal: one bar of unit width, from 0 when they are all 0 (no slack anywhere), so
    // that the axis shows no negative durations.
    let bins = if lo == hi {
        (lo, hi) = if lo == 0.0 {
            (0.0, 1.0)
        } else {
            (lo - 0.5, hi + 0.5)
        };
        1
    } else {
        HISTOGRAM_BINS
    };
    let width = (hi - lo) / bins as f64;
    histogram(&u, lo, hi, bins)
        .into_iter()
        .enumerate()
        .map(|(k, n)| {
            let edge = |k: usize| scale.inverse(lo + k as f64 * width);
            (edge(k), edge(k + 1), n as f64)
        })
        .collect()
}

/// Writes the section: a histogram of each of [`HISTOGRAMS`], the nominal case marked.
pub(super) fn histograms(
    page: &mut Page,
    c: &Campaign,
    cases: &Cases,
    nominal: &NominalRun,
) -> Result<(), ReportError> {
    page.section("histograms", "Distributions of the key metrics");
    if let Err(e) = &nominal.run {
        page.paragraph(&format!(
            "The nominal case failed to run, so it is not marked: {e}"
        ));
    }
    for spec in &HISTOGRAMS {
        let values: Vec<f64> = (0..cases.len())
            .map(|i| spec.metrics.iter().map(|m| cases.metric(m)[i]).sum())
            .collect();
        let nominal_value: Option<f64> = spec
            .metrics
            .iter()
            .map(|m| nominal.metric(m))
            .sum::<Option<f64>>();
        let mut fig = Figure::new(
            &format!("{}: {} cases", spec.title, cases.len()),
            Axis::new(spec.label, spec.scale),
            Axis::linear("cases"),
        )
        .layer(Shape::Bars(histogram_bars(&values, spec.scale)), BLUE, "");
        if let Some(v) = nominal_value {
            fig = fig.layer(
                Shape::VLine(v),
                DARK,
                &format!("nominal case: {}", number(v)),
            );
        }
        if spec.scale == Scale::Log {
            let req = c.criteria.microg_g;
            fig = fig.layer(
                Shape::VLine(req),
                RED,
                &format!("requirement {} g", number(req)),
            );
        }
        let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        let missing = values.len() - finite.len();
        let mut caption = format!("{}: histogram over the cases that ran", spec.title);
        if let [first, rest @ ..] = finite.as_slice() {
            if rest.iter().all(|v| v == first) {
                caption += &format!("; every one at {}", number(*first));
            }
        }
        if missing > 0 {
            caption += &format!("; {missing} cases {} (not shown)", spec.missing);
        }
        if nominal_value.is_none() {
            caption += "; the nominal case has no value";
        }
        if spec.scale == Scale::Log {
            let at = if c.rtol == 1e-9 {
                "the campaign ran at the default rtol 1e-9, at which".to_string()
            } else {
                format!(
                    "the campaign ran at rtol {}; at the default 1e-9",
                    number(c.rtol)
                )
            };
            caption += &format!(
                "; {at} the figures agree with rtol 1e-12 to about 0.1 % (README, \"How small \
                 a micro-g the figures resolve\")"
            );
        }
        show(page, &fig, &caption)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_values_make_one_unit_bar_that_starts_at_zero_for_zeros() {
        assert_eq!(histogram_bars(&[0.0; 3], Scale::Linear), [(0.0, 1.0, 3.0)]);
        assert_eq!(
            histogram_bars(&[2.0, 2.0], Scale::Linear),
            [(1.5, 2.5, 2.0)]
        );
        let bars = histogram_bars(&[0.0, 1.0, 2.0, 4.0], Scale::Linear);
        assert_eq!(bars.len(), HISTOGRAM_BINS);
        assert_eq!((bars[0].0, bars[HISTOGRAM_BINS - 1].1), (0.0, 4.0));
        assert_eq!(bars.iter().map(|b| b.2).sum::<f64>(), 4.0);
    }
}
