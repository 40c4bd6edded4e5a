//! The validated campaign: the types `resolve.rs` builds and the rest of the crate reads,
//! and the limits they keep to.

use crate::campaign::dist::{Dispersion, Distribution};
use crate::physics::params::{ParamSpec, Params, Scenario};
use crate::physics::sim::ToleranceScale;
use crate::physics::stepping::Method;
use serde::Deserialize;

/// After the deceleration starts, a deployment needs about this long before the Eq. 42 trigger.
///
/// The paper's transition starts near 5,500 s, t_E = 4,478 s.
pub const DEPLOYMENT_TRIGGER_MARGIN_S: f64 = 1_000.0;

/// How the cases' inputs are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sampling {
    /// Independent draws per case from (seed, case).
    MonteCarlo,
    /// One sample per stratum of each input: from (seed, cases, case).
    LatinHypercube,
    /// Case i at the quantiles of scrambled Sobol' point i: from (seed, case).
    Sobol,
    /// Subset simulation of `[reliability]`'s limit state: `cases` per level.
    Subset,
}

/// `[reliability]`: what subset simulation estimates the probability of.
#[derive(Debug, Clone, PartialEq)]
pub struct ReliabilitySpec {
    /// The limit state g = min over these of margin / scale (a `cases` margin column and its
    /// scale, in the margin's units): g <= 0 fails.
    pub limit_state: Vec<(String, f64)>,
    pub p0: f64,
    /// The most levels, level 0 included.
    pub max_levels: u32,
}

impl SkLengths {
    /// The `mode` of `[stationkeeping_lengths]`.
    pub fn name(&self) -> &'static str {
        match self {
            SkLengths::Design => "design",
            SkLengths::Trimmed { .. } => "trimmed",
        }
    }
}

impl Sampling {
    pub fn name(self) -> &'static str {
        match self {
            Sampling::MonteCarlo => "monte_carlo",
            Sampling::LatinHypercube => "latin_hypercube",
            Sampling::Subset => "subset",
            Sampling::Sobol => "sobol",
        }
    }
}

/// Noise and bias on what the control law measures (see `NoisySensor` in `noise.rs`).
#[derive(Debug, Clone, PartialEq)]
pub struct SensorSpec {
    pub rate_hz: f64,
    pub theta_sd_deg: f64,
    /// Absolute; drawn once per case.
    pub theta_bias_deg: Distribution,
    pub eps_sd_m: f64,
    pub eps_bias_m: Distribution,
    /// Each tether's length noise is independent; the bias is common to both.
    pub length_sd_m: f64,
    pub length_bias_m: Distribution,
}

impl SensorSpec {
    /// The biases under their input column names, in draw order.
    pub fn biases(&self) -> [(&'static str, &Distribution); 3] {
        let [theta, eps, length] = SENSOR_BIAS_NAMES;
        [
            (theta, &self.theta_bias_deg),
            (eps, &self.eps_bias_m),
            (length, &self.length_bias_m),
        ]
    }

    /// The white noise, 1 sd per sample, under the names of `[sensor]`.
    pub fn noise_sds(&self) -> [(&'static str, f64); 3] {
        [
            ("theta_sd_deg", self.theta_sd_deg),
            ("eps_sd_m", self.eps_sd_m),
            ("length_sd_m", self.length_sd_m),
        ]
    }

    /// Any white noise.
    ///
    /// With it every sample draws a new error and restarts the integrator. Without it the
    /// first sample, the biases alone, is held for ever.
    pub fn is_noisy(&self) -> bool {
        self.theta_sd_deg > 0.0 || self.eps_sd_m > 0.0 || self.length_sd_m > 0.0
    }
}

/// How the station-keeping lengths are chosen (MODEL.md, "When the masses differ").
#[derive(Debug, Clone, PartialEq)]
pub enum SkLengths {
    /// l_sk1, l_sk2 as in the parameters (from the design masses).
    Design,
    /// l_sk2 = l_sk1 m1_est / m3_est, with m_est = m (1 + e) and e ~ `mass_error` (absolute).
    Trimmed { mass_error: Distribution },
}

/// Failure thresholds (see `flags.rs`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criteria {
    pub slack_grace_s: f64,
    pub slack_max_duration_s: f64,
    pub overtension_n: f64,
    pub libration_deg: f64,
    pub microg_g: f64,
}

impl Default for Criteria {
    fn default() -> Self {
        Criteria {
            slack_grace_s: 0.0,
            slack_max_duration_s: 0.0,
            overtension_n: 2000.0,
            // Twice what the nominal deployment reaches just after its transition (4.98 deg),
            // where dispersed deployments scatter too (4.9-5.1 deg): a limit at 5 deg would
            // flag half of them for nothing.
            libration_deg: 10.0,
            microg_g: 1e-8,
        }
    }
}

/// Which cases get an MCAP trace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceSpec {
    pub rate_hz: f64,
    pub nominal: bool,
    pub failed_max: usize,
    pub worst: usize,
    /// Sample interval of every case's coarse history in `series.parquet`; 0 for none.
    pub series_interval_s: f64,
}

impl Default for TraceSpec {
    fn default() -> Self {
        TraceSpec {
            rate_hz: 1.0,
            nominal: true,
            failed_max: 20,
            worst: 3,
            series_interval_s: 100.0,
        }
    }
}

/// A validated campaign: everything resolved, every default filled in.
#[derive(Debug, Clone, PartialEq)]
pub struct Campaign {
    pub name: String,
    pub scenario: Scenario,
    pub cases: u64,
    pub seed: u64,
    pub duration_s: f64,
    pub sampling: Sampling,
    pub rtol: f64,
    pub max_step_s: f64,
    pub max_rhs_evals: u64,
    /// What scales the absolute tolerances (MODEL.md, "Tolerances").
    pub tolerance_scale: ToleranceScale,
    /// The integration method (`auto`: DOPRI5 where a noisy sensor's samples bound the steps).
    pub method: Method,
    /// Wall-clock budget of one case; the only setting whose effect depends on the machine.
    pub max_case_wall_s: f64,
    /// Nominal parameters of the scenario with `[set]` applied.
    pub base: Params,
    /// Sorted by name: the draw order.
    pub dispersions: Vec<Dispersion>,
    pub sensor: Option<SensorSpec>,
    pub sk_lengths: SkLengths,
    pub criteria: Criteria,
    pub traces: TraceSpec,
    /// With `sampling = "subset"` only.
    pub reliability: Option<ReliabilitySpec>,
    /// `[sensitivity]`: the cases are a Saltelli design.
    pub sensitivity: Option<Sensitivity>,
}

/// A `[sensitivity]` section: Sobol' indices of `metrics` from a Saltelli design of
/// `base_samples` rows over the varied inputs ([`Campaign::sensitivity_inputs`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Sensitivity {
    /// Numeric `cases` columns, in the file's order.
    pub metrics: Vec<String>,
    pub base_samples: u64,
}

/// Most cases of Sobol' sampling: its points have 32 bits.
pub const SOBOL_MAX_CASES: u64 = 1 << 32;

/// Most cases of a Latin hypercube: its permutations take 4 bytes per case and input.
pub const LHS_MAX_CASES: u64 = 10_000_000;

/// Default wall-clock budget of one case (`[integrator] max_case_wall_s`).
pub const DEFAULT_MAX_CASE_WALL_S: f64 = 60.0;

/// Input column names of the sensor biases, in draw order.
pub const SENSOR_BIAS_NAMES: [&str; 3] = [
    "sensor_theta_bias_deg",
    "sensor_eps_bias_m",
    "sensor_length_bias_m",
];

/// Input column names of the mass estimate errors of trimmed station-keeping lengths (drawn).
pub const MASS_ERROR_NAMES: [&str; 2] = ["m1_estimate_error", "m3_estimate_error"];

/// Input column names of trimmed station-keeping lengths.
///
/// The two mass estimate errors, drawn, then the resulting l_sk2, derived.
pub const TRIMMED_NAMES: [&str; 3] = [MASS_ERROR_NAMES[0], MASS_ERROR_NAMES[1], "l_sk2_m"];

/// The longest run a case may be, about 116 days.
///
/// Beyond it the per-case budgets, not the physics, would end every case.
pub const MAX_DURATION_S: f64 = 1e7;
/// At most this many `series.parquet` rows per case (duration_s / series_interval_s).
pub const MAX_SERIES_SAMPLES: f64 = 1e5;
/// At most this many `/state` messages per MCAP trace (duration_s x traces.rate_hz).
pub const MAX_TRACE_SAMPLES: f64 = 1e6;

/// Most cases per level of a subset simulation: a level's points and limit-state values are
/// held in memory (about 130 MB for 10 inputs at this many).
pub const SUBSET_MAX_CASES_PER_LEVEL: u64 = 1_000_000;

/// What is wrong with `n` cases under `sampling`, if anything.
pub(super) fn cases_problem(n: u64, sampling: Sampling) -> Option<String> {
    if n == 0 {
        Some("cases must be >= 1, got 0".to_string())
    } else if sampling == Sampling::LatinHypercube && n > LHS_MAX_CASES {
        Some(format!(
            "latin_hypercube supports at most {LHS_MAX_CASES} cases (it holds a permutation of \
             the cases per input), got {n}; use monte_carlo"
        ))
    } else if sampling == Sampling::Subset && n > SUBSET_MAX_CASES_PER_LEVEL {
        Some(format!(
            "subset sampling supports at most {SUBSET_MAX_CASES_PER_LEVEL} cases per level (it \
             holds a level's points in memory), got {n}"
        ))
    } else if sampling == Sampling::Sobol && n > SOBOL_MAX_CASES {
        Some(format!(
            "sobol supports at most 2^32 = {SOBOL_MAX_CASES} cases, got {n}; use monte_carlo"
        ))
    } else {
        None
    }
}

pub(super) fn find_spec(name: &str) -> Option<&'static ParamSpec> {
    Params::table().iter().find(|s| s.name == name)
}
