//! `[sensitivity]` validated: the Saltelli design's size and sampling, the metrics named.
//! (The Sobol' points' 1,000 dimensions hold any campaign's: at most 2 per parameter, sensor
//! bias and mass estimate error, which tests/sensitivity.rs checks.)
//!
//! A `[sensitivity]` section makes the campaign a Saltelli design of `base_samples` rows over
//! the varied inputs (those whose distribution is not fixed): `cases` is at most
//! base_samples x (d + 2), the whole design (fewer are its first runs, with a warning, as
//! `--cases` runs), and with Sobol' sampling base_samples is a power of two.

use super::diagnostics::{CampaignError, Cx};
use super::raw::RawCampaign;
use super::rules::Problems;
use super::validated::{Campaign, Sampling, Sensitivity, SensorSpec, SkLengths, MASS_ERROR_NAMES};
use crate::campaign::dist::{Dispersion, Distribution};
use crate::campaign::store::schema::metric_columns;
use crate::uq::sensitivity::SaltelliDesign;

/// The drawn inputs in draw order, each with whether it varies (its distribution is not
/// fixed); the derived `l_sk2_m` of trimmed lengths is not drawn.
fn drawn_inputs(
    dispersions: &[Dispersion],
    sensor: Option<&SensorSpec>,
    sk_lengths: &SkLengths,
) -> Vec<(String, bool)> {
    let varies = |d: &Distribution| !matches!(d, Distribution::Fixed { .. });
    let mut out: Vec<(String, bool)> = dispersions
        .iter()
        .map(|d| (d.name.clone(), varies(&d.dist)))
        .collect();
    if let Some(s) = sensor {
        out.extend(s.biases().iter().map(|(n, d)| (n.to_string(), varies(d))));
    }
    if let SkLengths::Trimmed { mass_error } = sk_lengths {
        out.extend(
            MASS_ERROR_NAMES
                .iter()
                .map(|n| (n.to_string(), varies(mass_error))),
        );
    }
    out
}

impl Campaign {
    /// The inputs a `[sensitivity]` section attributes variance to: the drawn inputs whose
    /// distribution is not fixed, in draw order.
    pub fn sensitivity_inputs(&self) -> Vec<String> {
        drawn_inputs(&self.dispersions, self.sensor.as_ref(), &self.sk_lengths)
            .into_iter()
            .filter_map(|(name, varies)| varies.then_some(name))
            .collect()
    }

    /// The Saltelli design of a `[sensitivity]` section.
    pub fn saltelli_design(&self) -> Option<SaltelliDesign> {
        self.sensitivity.as_ref().map(|s| SaltelliDesign {
            base_samples: s.base_samples,
            inputs: self.sensitivity_inputs().len(),
        })
    }

    /// What `--cases` may not exceed: the whole Saltelli design, if any.
    pub(super) fn design_problem(&self, cases: u64) -> Option<String> {
        let s = self.sensitivity.as_ref()?;
        let varied = self.sensitivity_inputs();
        let varied: Vec<&str> = varied.iter().map(String::as_str).collect();
        beyond_design(cases, s.base_samples, &varied)
    }

    /// The base rows of the Saltelli design whose runs are all among the cases.
    pub fn complete_base_rows(&self) -> Option<u64> {
        let d = self.saltelli_design()?;
        Some((self.cases / d.runs_per_row()).min(d.base_samples))
    }

    /// A Saltelli design run in part, or Sobol' sampling of a number of cases other than a
    /// power of two.
    pub(super) fn sobol_warning(&self) -> Option<String> {
        if let Some(d) = self.saltelli_design().filter(|d| self.cases < d.runs()) {
            return Some(format!(
                "cases: {} of the Saltelli design's {} runs: the indices use only the {} base \
                 rows whose {} runs are all among them; cases = {} runs the whole design",
                self.cases,
                d.runs(),
                self.complete_base_rows().unwrap_or(0),
                d.runs_per_row(),
                d.runs()
            ));
        }
        let plain = self.sampling == Sampling::Sobol && self.sensitivity.is_none();
        (plain && !self.cases.is_power_of_two()).then(|| {
            format!(
                "cases: {} Sobol' points are not a power of two: the points are balanced \
                 (each input's quantiles evenly covered) only in sets of 2^m; {} or {} would be",
                self.cases,
                self.cases.next_power_of_two() / 2,
                self.cases.next_power_of_two()
            )
        })
    }
}

/// Resolves `[sensitivity]` (`None` when a problem was found, `Some(None)` without the
/// section).
pub(super) fn resolve_sensitivity(
    cx: &Cx,
    raw: &RawCampaign,
    sampling: Sampling,
    dispersions: &[Dispersion],
    sensor: Option<&SensorSpec>,
    sk_lengths: &SkLengths,
    p: &mut Problems,
) -> Option<Option<Sensitivity>> {
    let drawn = drawn_inputs(dispersions, sensor, sk_lengths);
    let varied: Vec<&str> = drawn
        .iter()
        .filter_map(|(n, v)| v.then_some(n.as_str()))
        .collect();
    let before = p.0.len();
    let Some(section) = &raw.sensitivity else {
        return Some(None);
    };
    let s = section.get_ref();
    if matches!(sampling, Sampling::LatinHypercube | Sampling::Subset) {
        let at = raw.sampling.as_ref().map_or(section.span(), |s| s.span());
        p.0.push(cx.err(
            at,
            "sampling",
            "a [sensitivity] section takes sampling = \"sobol\" (or monte_carlo): a Latin \
             hypercube's rows are not independent base rows, nor are a subset simulation's \
             chains",
        ));
    }
    let metrics = p.take(check_metrics(cx, &s.metrics));
    let n = *s.base_samples.get_ref();
    let n_problem = if n < 2 {
        Some(format!("base_samples must be >= 2, got {n}"))
    } else if sampling == Sampling::Sobol && !n.is_power_of_two() {
        Some(format!(
            "base_samples must be a power of two with sampling = \"sobol\" (the base rows are \
             balanced only in sets of 2^m), got {n}; {} or {} would do",
            n.next_power_of_two() / 2,
            n.next_power_of_two()
        ))
    } else {
        None
    };
    if let Some(message) = n_problem {
        p.0.push(cx.err(s.base_samples.span(), "sensitivity.base_samples", message));
    }
    if varied.is_empty() {
        p.0.push(cx.err(
            section.span(),
            "sensitivity",
            "a [sensitivity] section needs at least one dispersed input (none varies)",
        ));
    } else if p.0.len() == before {
        let cases = *raw.cases.get_ref();
        if let Some(message) = beyond_design(cases, n, &varied) {
            p.0.push(cx.err(raw.cases.span(), "cases", message));
        }
    }
    p.unless_since(
        before,
        Some(Sensitivity {
            metrics: metrics?,
            base_samples: n,
        }),
    )
}

/// Why `cases` do not fit a design of `n` base rows over `varied`, if they do not.
fn beyond_design(cases: u64, n: u64, varied: &[&str]) -> Option<String> {
    let runs = n * (varied.len() as u64 + 2);
    (cases > runs).then(|| {
        format!(
            "with [sensitivity], cases must be at most base_samples x (d + 2) = {n} x {} = \
             {runs} (the whole design) for the d = {} varied inputs ({}), got {cases}",
            varied.len() + 2,
            varied.len(),
            varied.join(", ")
        )
    })
}

/// `metrics`: one or more numeric `cases` columns, each once.
fn check_metrics(
    cx: &Cx,
    metrics: &toml::Spanned<Vec<toml::Spanned<String>>>,
) -> Result<Vec<String>, CampaignError> {
    let known = metric_columns();
    let names: Vec<String> = metrics
        .get_ref()
        .iter()
        .map(|m| m.get_ref().clone())
        .collect();
    if names.is_empty() {
        return Err(cx.err(
            metrics.span(),
            "sensitivity.metrics",
            "metrics must name at least one numeric column of cases",
        ));
    }
    for (i, m) in metrics.get_ref().iter().enumerate() {
        let name = m.get_ref();
        let message = if !known.contains(name) {
            format!(
                "{name} is not a numeric column of cases; one of: {}",
                known.join(", ")
            )
        } else if names[..i].contains(name) {
            format!("{name} is named twice")
        } else {
            continue;
        };
        return Err(cx.err(m.span(), "sensitivity.metrics", message));
    }
    Ok(names)
}
