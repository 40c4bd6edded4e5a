//! Campaign files: what to run, what to perturb and how, what counts as a failure.
//!
//! A campaign file is TOML. It is parsed into raw structs (`deny_unknown_fields`, spans kept
//! with [`toml::Spanned`]) and then resolved into a validated [`Campaign`], so that every
//! mistake is reported at load time as `file:line:column: field: message`, before anything is
//! run or written. Loading never runs or writes anything.
//!
//! # Format
//!
//! ```toml
//! name = "quickstart"        # required, [A-Za-z0-9_-]+; names the output dir reports/<name>/
//! scenario = "deployment"    # required: "deployment" or "stationkeeping"
//! cases = 300                # required, >= 1
//! seed = 42                  # required: case i's inputs and noise come from (seed, i) alone
//! duration_s = 20000         # default: the scenario's nominal duration (20,000 s / 14,000 s);
//!                            #   deployment: >= t_E + 1000 s + transition_s, stationkeeping:
//!                            #   > accel_window_s
//! sampling = "monte_carlo"   # or "latin_hypercube" (at most 10,000,000 cases); default monte_carlo
//!
//! [integrator]               # optional; defaults shown
//! rtol = 1e-9                # in [2.5e-14, 1)
//! max_step_s = inf           # > 0
//! max_rhs_evals = 5000000    # >= 1; a case that needs more is a "timeout" row
//! max_case_wall_s = 60.0     # > 0 (inf: none); a case running longer is a "timeout" row
//!
//! [set]                      # optional: fixed overrides of the nominal parameters
//! theta_i_deg = 30           # any `tethermc params` name; flags take true/false or 1/0
//!
//! [dispersions]              # optional: one distribution per parameter (any name but flags)
//! m1_kg = { dist = "normal", sd = 0.01, relative = true }
//! ea_n = { dist = "uniform", low = 0.95, high = 1.05, relative = true }   # both tethers
//! theta_i_deg = { dist = "truncated_normal", mean = 30, sd = 1, low = 28, high = 32 }
//!
//! [sensor]                   # optional: noise and bias on what the control law measures
//! rate_hz = 1.0              # sample rate, > 0 (default 1.0); each sample is held until the
//!                            # next; with any white noise the integrator restarts at each
//!                            # (steps <= 1/rate_hz)
//! theta_sd_deg = 0.0         # white noise, sd per sample, >= 0 (default 0)
//! theta_bias_deg = 0.0       # constant per case: a number or an absolute distribution
//! eps_sd_m = 0.0
//! eps_bias_m = { dist = "normal", sd = 0.001 }
//! length_sd_m = 0.0          # tether lengths (each tether its own noise, one bias for both)
//! length_bias_m = 0.0
//!
//! [stationkeeping_lengths]   # optional
//! mode = "design"            # or "trimmed": l_sk2 = l_sk1 m1_est / m3_est (MODEL.md)
//! mass_estimate_error = { dist = "normal", sd = 0.001 }   # trimmed only (default 0): the
//!                            # relative error e of each estimate, m_est = m (1 + e), m1 and m3
//!                            # drawn independently
//!
//! [criteria]                 # optional; defaults shown
//! slack_grace_s = 0.0        # slack starting before this time is ignored
//! slack_max_duration_s = 0.0 # 0: any slack episode after the grace fails; else only longer ones
//! overtension_n = 2000.0
//! libration_deg = 10.0       # |theta| after the transition (station-keeping: whole run);
//!                            # the nominal deployment reaches 4.98 deg just after it
//! microg_g = 1e-8            # residual_accel_rms_g above this fails
//!
//! [traces]                   # optional; defaults shown
//! rate_hz = 1.0
//! nominal = true             # trace the undispersed, noiseless run
//! failed_max = 20            # trace at most this many failed cases, worst first (`failures`)
//! worst = 3                  # and the worst N by residual accel and the worst N by settling time
//! series_interval_s = 100    # coarse history of every case in series.parquet (0: none)
//! ```
//!
//! # Distributions
//!
//! `dist` is one of `fixed` (`value`), `uniform` (`low`, `high`), `normal` (`mean`, `sd`),
//! `truncated_normal` (`mean`, `sd`, `low`, `high`; true truncation, never clipping) and
//! `lognormal` or `log_normal` (`median`, `sigma` = sd of ln). With `relative = true` (default
//! false) the numbers are factors on the nominal value: value = nominal x draw. `mean` and
//! `median` default to 1 when relative and to the nominal value when absolute. Sensor biases
//! and mass estimate errors are absolute, with a nominal value of 0.
//!
//! Dispersions are drawn in the order of their names, then the sensor biases, then the mass
//! estimate errors; [`Campaign::input_names`] lists the resulting columns.

pub use super::dist::Dispersion;
use super::dist::{DistError, Distribution};
use crate::physics::params::{shown, ParamSpec, Params, Range as ParamRange, Scenario};
use crate::physics::sim::{SimOptions, MIN_RTOL};
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt::{self, Write as _};
use std::ops::Range;
use std::path::Path;
use toml::Spanned;

/// After the deceleration starts, a deployment needs about this long before the Eq. 42 trigger
/// (the paper's transition starts near 5,500 s, t_E = 4,478 s).
pub const DEPLOYMENT_TRIGGER_MARGIN_S: f64 = 1_000.0;

/// How the cases' inputs are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sampling {
    /// Independent draws per case from (seed, case).
    MonteCarlo,
    /// One sample per stratum of each input: from (seed, cases, case).
    LatinHypercube,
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
        }
    }
}

/// Noise and bias on what the control law measures (see [`super::noise::NoisySensor`]).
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

    /// Any white noise: every sample draws a new error (and restarts the integrator); without
    /// it the first sample, the biases alone, is held for ever.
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

/// Failure thresholds (see [`super::flags`]).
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

/// The first line of the resolved campaign a run writes into its directory (by which a
/// directory is known for a run's, see [`super::outdir`]).
pub const RESOLVED_HEADER: &str =
    "# Resolved campaign: every default filled in, [set] holds every parameter.";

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
}

/// A campaign file that cannot be used. `Invalid` reads
/// `campaigns/x.toml:12:5: dispersions.m1_kg.sd: sd must be >= 0, got -1`.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    #[error("{origin}: cannot read the campaign file")]
    Read {
        origin: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{origin}:{line}:{column}: {field}: {message}")]
    Invalid {
        origin: String,
        /// 1-based.
        line: usize,
        /// 1-based, in characters.
        column: usize,
        /// Dotted path of the offending key (`dispersions.m1_kg.sd`), or `(syntax)`.
        field: String,
        message: String,
    },
    /// Two or more `Invalid`s, in file order, one per line.
    #[error("{} problems, in file order:\n{}", .0.len(), lines(.0))]
    Several(Vec<CampaignError>),
}

fn lines(errors: &[CampaignError]) -> String {
    let shown: Vec<String> = errors.iter().map(|e| e.to_string()).collect();
    shown.join("\n")
}

impl CampaignError {
    /// The problems this error holds: itself, or each of `Several`.
    pub fn problems(&self) -> &[CampaignError] {
        match self {
            CampaignError::Several(all) => all,
            one => std::slice::from_ref(one),
        }
    }

    /// (line, column) of an `Invalid`, for ordering.
    fn position(&self) -> (usize, usize) {
        match self {
            CampaignError::Invalid { line, column, .. } => (*line, *column),
            _ => (0, 0),
        }
    }
}

/// The problems found so far: validation goes on past the first, so that a file with several
/// mistakes is mended in one round. Sections that need another one resolved (the dispersions
/// need `[set]`) are checked only when it was.
#[derive(Default)]
struct Problems(Vec<CampaignError>);

impl Problems {
    /// The value, or `None` with its error kept.
    fn take<T>(&mut self, r: Result<T, CampaignError>) -> Option<T> {
        r.map_err(|e| self.0.push(e)).ok()
    }

    /// The value, or `fallback` with the error kept (so that the rest of a section is
    /// checked too).
    fn or<T>(&mut self, r: Result<T, CampaignError>, fallback: T) -> T {
        self.take(r).unwrap_or(fallback)
    }

    /// `value` when no problem was found since there were `before`.
    fn unless_since<T>(&self, before: usize, value: T) -> Option<T> {
        (self.0.len() == before).then_some(value)
    }

    /// Ok when nothing was found; else the one error, or all of them in file order.
    fn finish(mut self) -> Result<(), CampaignError> {
        self.0.sort_by_key(CampaignError::position);
        match self.0.len() {
            0 => Ok(()),
            1 => Err(self.0.remove(0)),
            _ => Err(CampaignError::Several(self.0)),
        }
    }
}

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

/// Input column names of trimmed station-keeping lengths: the two mass estimate errors, then
/// the resulting l_sk2 (derived).
pub const TRIMMED_NAMES: [&str; 3] = [MASS_ERROR_NAMES[0], MASS_ERROR_NAMES[1], "l_sk2_m"];

impl Campaign {
    /// Reads and validates a campaign file; errors name `path`.
    pub fn load(path: &Path) -> Result<Campaign, CampaignError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| CampaignError::Read {
            origin: origin.clone(),
            source,
        })?;
        Campaign::parse(&text, &origin)
    }

    /// Parses and validates campaign text; errors name `origin` (a file name).
    pub fn parse(text: &str, origin: &str) -> Result<Campaign, CampaignError> {
        let cx = Cx { text, origin };
        let raw: RawCampaign = toml::from_str(text).map_err(|e| cx.serde_error(&e))?;
        resolve(&cx, raw)
    }

    /// The campaign with `cases` cases instead of its own number (`tethermc run --cases`):
    /// under Monte Carlo sampling its cases are the first `cases` of this one, case for case
    /// (case i depends on the seed and i only); a Latin hypercube is drawn anew for `cases`.
    pub fn with_cases(mut self, cases: u64) -> Result<Campaign, String> {
        match cases_problem(cases, self.sampling) {
            Some(problem) => Err(problem),
            None => {
                self.cases = cases;
                Ok(self)
            }
        }
    }

    /// Integration settings of every case.
    pub fn sim_options(&self) -> SimOptions {
        SimOptions {
            duration_s: self.duration_s,
            rtol: self.rtol,
            max_step_s: self.max_step_s,
            max_rhs_evals: self.max_rhs_evals,
        }
    }

    /// What in the campaign looks like a mistake without being an error, one line per
    /// dispersion: a parameter the scenario does not read, or an absolute dispersion whose
    /// values look like factors or fractions of the nominal (`relative = true` forgotten).
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        for d in &self.dispersions {
            let at = format!("dispersions.{}", d.name);
            if !self.scenario.uses(&d.name) {
                out.push(format!(
                    "{at}: the {} scenario does not use {}: its column varies, the runs do not",
                    self.scenario.name(),
                    d.name
                ));
                continue;
            }
            let Some(spec) = find_spec(&d.name) else {
                continue;
            };
            let nominal = (spec.get)(&self.base);
            if d.relative || nominal == 0.0 {
                continue;
            }
            let (center, spread) = d.dist.center_and_spread();
            let unit = spec.unit;
            let ratio = center / nominal;
            if (0.1..=10.0).contains(&center.abs()) && !(1e-3..=1e3).contains(&ratio.abs()) {
                out.push(format!(
                    "{at}: values around {center} {unit} are {ratio:.1e} times the nominal \
                     {nominal} {unit}; if they are factors of the nominal, add relative = true"
                ));
            } else if spread > 0.0 && spread <= 0.5 && spread < 1e-4 * nominal.abs() {
                out.push(format!(
                    "{at}: a spread of {spread} {unit} is {:.1e} of the nominal {nominal} \
                     {unit}; if it is a fraction of the nominal, add relative = true",
                    spread / nominal.abs()
                ));
            }
        }
        out
    }

    /// [`Campaign::warnings`] located in the campaign's `text` (read from `origin`), as
    /// errors are: `origin:line:column: field: message`, in the order of the file.
    pub fn warnings_at(&self, origin: &str, text: &str) -> Vec<String> {
        let mut located: Vec<(Option<(usize, usize)>, String)> = self
            .warnings()
            .into_iter()
            .map(|w| {
                let field = w.split(": ").next().unwrap_or_default();
                let at = key_position(text, field);
                let line = match at {
                    Some((line, column)) => format!("{origin}:{line}:{column}: {w}"),
                    None => format!("{origin}: {w}"),
                };
                (at, line)
            })
            .collect();
        // Unlocated ones (none expected) last.
        located.sort_by_key(|(at, _)| at.unwrap_or((usize::MAX, 0)));
        located.into_iter().map(|(_, line)| line).collect()
    }

    /// Names of the sampled input columns: the dispersed parameters (by name), then the sensor
    /// biases when a sensor is configured, then the mass estimate errors and the resulting
    /// `l_sk2_m` when the lengths are trimmed (`l_sk2_m` cannot then be dispersed itself).
    pub fn input_names(&self) -> Vec<String> {
        let mut names: Vec<String> = self.dispersions.iter().map(|d| d.name.clone()).collect();
        if self.sensor.is_some() {
            names.extend(SENSOR_BIAS_NAMES.iter().map(|s| s.to_string()));
        }
        if matches!(self.sk_lengths, SkLengths::Trimmed { .. }) {
            names.extend(TRIMMED_NAMES.iter().map(|s| s.to_string()));
        }
        names
    }

    /// The parameters `[set]` moved away from the design: (parameter, its value here, its
    /// design value), in the order of `tethermc params` (names that set several parameters at
    /// once, like `ea_n`, appear as the parameters they set). A parameter also dispersed
    /// varies from this value ([`Campaign::varies`]).
    pub fn set_values(&self) -> Vec<(&'static ParamSpec, f64, f64)> {
        let design = Params::nominal(self.scenario);
        Params::table()
            .iter()
            .filter(|spec| !spec.is_alias())
            .map(|spec| (spec, (spec.get)(&self.base), (spec.get)(&design)))
            .filter(|(_, value, design)| value.to_bits() != design.to_bits())
            .collect()
    }

    /// How the parameter `spec` varies from case to case, if it does: dispersed (by its name
    /// or by a name that sets it) relative to its base value or in place of it, or (`l_sk2_m`)
    /// trimmed to the estimated masses.
    pub fn varies(&self, spec: &ParamSpec) -> Option<&'static str> {
        let sets_it = |d: &&Dispersion| {
            find_spec(&d.name).is_some_and(|s| s.name == spec.name || s.overlaps(spec))
        };
        match self.dispersions.iter().find(sets_it) {
            Some(d) if d.relative => Some("scaled in each case by its dispersion"),
            Some(_) => Some("replaced in each case by its dispersion"),
            None if spec.name == "l_sk2_m"
                && matches!(self.sk_lengths, SkLengths::Trimmed { .. }) =>
            {
                Some("replaced in each case by the trim to the estimated masses")
            }
            None => None,
        }
    }

    /// The resolved campaign as TOML, every default filled in and `[set]` holding every
    /// parameter; [`Campaign::parse`] reads it back to an equal campaign.
    pub fn to_toml(&self) -> String {
        let mut s = String::new();
        let f = fmt_f64;
        let _ = writeln!(s, "{RESOLVED_HEADER}");
        let _ = writeln!(s, "name = \"{}\"", self.name);
        let _ = writeln!(s, "scenario = \"{}\"", self.scenario.name());
        let _ = writeln!(s, "cases = {}", self.cases);
        let _ = writeln!(s, "seed = {}", self.seed);
        let _ = writeln!(s, "duration_s = {}", f(self.duration_s));
        let _ = writeln!(s, "sampling = \"{}\"", self.sampling.name());
        let _ = writeln!(s, "\n[integrator]");
        let _ = writeln!(s, "rtol = {}", f(self.rtol));
        let _ = writeln!(s, "max_step_s = {}", f(self.max_step_s));
        let _ = writeln!(s, "max_rhs_evals = {}", self.max_rhs_evals);
        let _ = writeln!(s, "max_case_wall_s = {}", f(self.max_case_wall_s));
        let _ = writeln!(s, "\n[set]");
        for spec in Params::table() {
            if spec.is_alias() {
                continue;
            }
            let v = (spec.get)(&self.base);
            if spec.range == ParamRange::Flag {
                let _ = writeln!(s, "{} = {}", spec.name, v != 0.0);
            } else {
                let _ = writeln!(s, "{} = {}", spec.name, f(v));
            }
        }
        let _ = writeln!(s, "\n[dispersions]");
        for d in &self.dispersions {
            let _ = writeln!(s, "{} = {}", d.name, inline_dist(&d.dist, Some(d.relative)));
        }
        if let Some(sensor) = &self.sensor {
            let _ = writeln!(s, "\n[sensor]");
            let _ = writeln!(s, "rate_hz = {}", f(sensor.rate_hz));
            let _ = writeln!(s, "theta_sd_deg = {}", f(sensor.theta_sd_deg));
            let _ = writeln!(
                s,
                "theta_bias_deg = {}",
                number_or_dist(&sensor.theta_bias_deg)
            );
            let _ = writeln!(s, "eps_sd_m = {}", f(sensor.eps_sd_m));
            let _ = writeln!(s, "eps_bias_m = {}", number_or_dist(&sensor.eps_bias_m));
            let _ = writeln!(s, "length_sd_m = {}", f(sensor.length_sd_m));
            let _ = writeln!(
                s,
                "length_bias_m = {}",
                number_or_dist(&sensor.length_bias_m)
            );
        }
        let _ = writeln!(s, "\n[stationkeeping_lengths]");
        let _ = writeln!(s, "mode = \"{}\"", self.sk_lengths.name());
        if let SkLengths::Trimmed { mass_error } = &self.sk_lengths {
            let _ = writeln!(s, "mass_estimate_error = {}", number_or_dist(mass_error));
        }
        let c = &self.criteria;
        let _ = writeln!(s, "\n[criteria]");
        let _ = writeln!(s, "slack_grace_s = {}", f(c.slack_grace_s));
        let _ = writeln!(s, "slack_max_duration_s = {}", f(c.slack_max_duration_s));
        let _ = writeln!(s, "overtension_n = {}", f(c.overtension_n));
        let _ = writeln!(s, "libration_deg = {}", f(c.libration_deg));
        let _ = writeln!(s, "microg_g = {}", f(c.microg_g));
        let t = &self.traces;
        let _ = writeln!(s, "\n[traces]");
        let _ = writeln!(s, "rate_hz = {}", f(t.rate_hz));
        let _ = writeln!(s, "nominal = {}", t.nominal);
        let _ = writeln!(s, "failed_max = {}", t.failed_max);
        let _ = writeln!(s, "worst = {}", t.worst);
        let _ = writeln!(s, "series_interval_s = {}", f(t.series_interval_s));
        s
    }

    /// FNV-1a 64 of [`Campaign::to_toml`], as 16 hex digits: equal for equal campaigns,
    /// whatever the formatting, comments and defaults of the file they came from.
    pub fn hash(&self) -> String {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in self.to_toml().bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        format!("{h:016x}")
    }

    /// The settings in which `self` differs from the resolved campaign `old` (the text
    /// [`Campaign::to_toml`] wrote for an earlier run), one `key: old -> new` each, keys dotted
    /// by table (`integrator.rtol`, `dispersions.m1_kg`) and values as that text writes them.
    pub fn changes_since(&self, old: &str) -> Vec<String> {
        // `to_toml` writes one `key = value` per line under `[table]` headers.
        fn settings(text: &str) -> BTreeMap<String, String> {
            let mut table = String::new();
            let mut out = BTreeMap::new();
            for line in text.lines().map(str::trim) {
                if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
                    table = format!("{name}.");
                } else if let Some((key, value)) = line.split_once(" = ") {
                    if !key.starts_with('#') {
                        out.insert(format!("{table}{key}"), value.to_string());
                    }
                }
            }
            out
        }
        let (before, now) = (settings(old), settings(&self.to_toml()));
        let keys: std::collections::BTreeSet<&String> = before.keys().chain(now.keys()).collect();
        let shown = |v: Option<&String>| v.map_or("(absent)", |v| v.as_str()).to_string();
        keys.into_iter()
            .filter(|k| before.get(*k) != now.get(*k))
            .map(|k| format!("{k}: {} -> {}", shown(before.get(k)), shown(now.get(k))))
            .collect()
    }
}

/// Shortest text that reads back to the same f64, in a form TOML accepts (`1e-9`, `20000.0`,
/// `inf`).
fn fmt_f64(v: f64) -> String {
    format!("{v:?}")
}

fn inline_dist(d: &Distribution, relative: Option<bool>) -> String {
    let mut s = format!("{{ dist = \"{}\"", d.kind());
    for (key, v) in d.fields() {
        let _ = write!(s, ", {key} = {}", fmt_f64(v));
    }
    if let Some(r) = relative {
        let _ = write!(s, ", relative = {r}");
    }
    s.push_str(" }");
    s
}

fn number_or_dist(d: &Distribution) -> String {
    match d {
        Distribution::Fixed { value } => fmt_f64(*value),
        other => inline_dist(other, None),
    }
}

// ---------------------------------------------------------------------------------------------
// Raw file structs.

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCampaign {
    name: Spanned<String>,
    scenario: Spanned<Scenario>,
    cases: Spanned<u64>,
    seed: Spanned<u64>,
    duration_s: Option<Spanned<f64>>,
    sampling: Option<Spanned<Sampling>>,
    integrator: Option<Spanned<RawIntegrator>>,
    set: Option<Spanned<BTreeMap<Spanned<String>, Spanned<Number>>>>,
    dispersions: Option<Spanned<BTreeMap<Spanned<String>, Spanned<RawDist>>>>,
    sensor: Option<Spanned<RawSensor>>,
    stationkeeping_lengths: Option<Spanned<RawSkLengths>>,
    criteria: Option<Spanned<RawCriteria>>,
    traces: Option<Spanned<RawTraces>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawIntegrator {
    rtol: Option<Spanned<f64>>,
    max_step_s: Option<Spanned<f64>>,
    max_rhs_evals: Option<Spanned<u64>>,
    max_case_wall_s: Option<Spanned<f64>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum DistKind {
    Fixed,
    Uniform,
    Normal,
    TruncatedNormal,
    #[serde(rename = "lognormal", alias = "log_normal")]
    LogNormal,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a distribution table such as { dist = \"normal\", sd = 0.01 }"
)]
struct RawDist {
    dist: Spanned<DistKind>,
    value: Option<Spanned<f64>>,
    low: Option<Spanned<f64>>,
    high: Option<Spanned<f64>>,
    mean: Option<Spanned<f64>>,
    sd: Option<Spanned<f64>>,
    median: Option<Spanned<f64>>,
    sigma: Option<Spanned<f64>>,
    relative: Option<Spanned<bool>>,
}

/// A plain number (a fixed value) or a distribution table.
enum RawDistOrNumber {
    Number(f64),
    Dist(Box<RawDist>),
}

impl<'de> Deserialize<'de> for RawDistOrNumber {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawDistOrNumber;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a number or a distribution table such as { dist = \"normal\", sd = 0.001 }",
                )
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                Ok(RawDistOrNumber::Number(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok(RawDistOrNumber::Number(v as f64))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Ok(RawDistOrNumber::Number(v))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
                RawDist::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(|d| RawDistOrNumber::Dist(Box::new(d)))
            }
        }
        d.deserialize_any(V)
    }
}

/// A parameter value in `[set]`: a number, or a boolean for flags.
struct Number(f64, IsBool);

/// Whether a `[set]` value was written true/false (a flag's) rather than as a number.
#[derive(Clone, Copy)]
struct IsBool(bool);

impl<'de> Deserialize<'de> for Number {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Number;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number (or true/false for a flag)")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Number, E> {
                Ok(Number(v as f64, IsBool(false)))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Number, E> {
                Ok(Number(v as f64, IsBool(false)))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Number, E> {
                Ok(Number(v, IsBool(false)))
            }
            fn visit_bool<E: de::Error>(self, v: bool) -> Result<Number, E> {
                Ok(Number(if v { 1.0 } else { 0.0 }, IsBool(true)))
            }
        }
        d.deserialize_any(V)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSensor {
    rate_hz: Option<Spanned<f64>>,
    theta_sd_deg: Option<Spanned<f64>>,
    theta_bias_deg: Option<Spanned<RawDistOrNumber>>,
    eps_sd_m: Option<Spanned<f64>>,
    eps_bias_m: Option<Spanned<RawDistOrNumber>>,
    length_sd_m: Option<Spanned<f64>>,
    length_bias_m: Option<Spanned<RawDistOrNumber>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum SkMode {
    Design,
    Trimmed,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSkLengths {
    mode: Option<Spanned<SkMode>>,
    mass_estimate_error: Option<Spanned<RawDistOrNumber>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCriteria {
    slack_grace_s: Option<Spanned<f64>>,
    slack_max_duration_s: Option<Spanned<f64>>,
    overtension_n: Option<Spanned<f64>>,
    libration_deg: Option<Spanned<f64>>,
    microg_g: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTraces {
    rate_hz: Option<Spanned<f64>>,
    nominal: Option<Spanned<bool>>,
    failed_max: Option<Spanned<usize>>,
    worst: Option<Spanned<usize>>,
    series_interval_s: Option<Spanned<f64>>,
}

// ---------------------------------------------------------------------------------------------
// Errors with positions.

/// The text being parsed and its name, for error positions.
struct Cx<'a> {
    text: &'a str,
    origin: &'a str,
}

impl Cx<'_> {
    fn err(
        &self,
        span: Range<usize>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> CampaignError {
        let (line, column) = line_column(self.text, span.start);
        CampaignError::Invalid {
            origin: self.origin.to_string(),
            line,
            column,
            field: field.into(),
            message: message.into(),
        }
    }

    /// A toml/serde error: its span locates the key path in the document.
    fn serde_error(&self, e: &toml::de::Error) -> CampaignError {
        let span = e.span().unwrap_or(0..0);
        let mut message = e.message().trim().to_string();
        // serde names Rust's types; the file's reader wants the values they hold.
        for rust in ["u64", "usize", "u32"] {
            if let Some(head) = message.strip_suffix(&format!(", expected {rust}")) {
                message = format!("{head}, expected a whole number, 0 or more");
            }
        }
        let field = match toml::de::DeTable::parse(self.text) {
            // toml's message does not name the key its span covers.
            Err(_) if message == "duplicate key" => {
                let key = self.text.get(span.clone()).unwrap_or_default().trim();
                let header = self.text[..span.start].trim_end().ends_with('[');
                message = if header {
                    format!("table `[{key}]` is defined twice")
                } else {
                    format!("duplicate key `{key}`: it is set earlier in the same table")
                };
                // toml's message does not say where: the document with this one key renamed
                // (to a bare key of the same length, so that no offset moves) parses, and
                // the renamed key's path there is the duplicate's.
                let placeholder = "Z".repeat(span.len());
                let mut renamed = self.text.to_string();
                renamed.replace_range(span.clone(), &placeholder);
                let mut path = Vec::new();
                if let Ok(root) = toml::de::DeTable::parse(&renamed) {
                    find_path(root.get_ref(), span.start, &mut path);
                }
                if path.last() == Some(&placeholder) {
                    path.pop();
                }
                path.push(key.trim_matches(|c| c == '"' || c == '\'').to_string());
                path.join(".")
            }
            Err(_) => "(syntax)".to_string(),
            Ok(root) => {
                let mut path = Vec::new();
                // An empty span (serde's missing top-level field) points at no key.
                if !span.is_empty() {
                    find_path(root.get_ref(), span.start, &mut path);
                }
                if let Some(missing) = backticked_after(&message, "missing field ") {
                    path.push(missing);
                }
                if path.is_empty() {
                    "(top level)".to_string()
                } else {
                    path.join(".")
                }
            }
        };
        // A misspelt key: the one it most likely means among those expected.
        if let Some(unknown) = backticked_after(&message, "unknown field ") {
            if let Some((_, expected)) = message.split_once("expected one of ") {
                let names = expected.split(", ").map(|n| n.trim_matches('`'));
                if let Some(meant) = crate::physics::params::closest(&unknown, names) {
                    message = format!("{message} (did you mean `{meant}`?)");
                }
            }
        }
        // A table where a number goes, most often a distribution where a value is fixed.
        if message.starts_with("invalid type: map") {
            if field.starts_with("set.") {
                message = "[set] fixes a value: a number (or true/false for a flag); a \
                           distribution goes under [dispersions]"
                    .to_string();
            } else if !field.starts_with("dispersions.") && message.ends_with("expected f64") {
                message = "expected a number here, not a table: only [dispersions], the \
                           sensor biases and mass_estimate_error take distributions"
                    .to_string();
            }
        }
        self.err(span, field, message)
    }
}

/// 1-based line and column (in characters) of byte offset `pos`.
fn line_column(text: &str, pos: usize) -> (usize, usize) {
    let mut pos = pos.min(text.len());
    while !text.is_char_boundary(pos) {
        pos -= 1;
    }
    let before = &text[..pos];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

/// The name in backticks right after `prefix` in `message` (serde's "missing field `x`").
fn backticked_after(message: &str, prefix: &str) -> Option<String> {
    let rest = &message[message.find(prefix)? + prefix.len()..];
    let rest = rest.strip_prefix('`')?;
    Some(rest[..rest.find('`')?].to_string())
}

/// Appends to `path` the keys leading to the innermost key or value that contains byte `pos`.
fn find_path(table: &toml::de::DeTable<'_>, pos: usize, path: &mut Vec<String>) -> bool {
    for (key, value) in table.iter() {
        if key.span().contains(&pos) {
            path.push(dotted_key(key.get_ref()));
            return true;
        }
        if let toml::de::DeValue::Table(inner) = value.get_ref() {
            path.push(dotted_key(key.get_ref()));
            if find_path(inner, pos, path) {
                return true;
            }
            path.pop();
        }
        if value.span().contains(&pos) {
            path.push(dotted_key(key.get_ref()));
            return true;
        }
    }
    false
}

/// Where the key at the dotted `path` (`dispersions.m1_kg`) is written in `text`: 1-based
/// line and column, when the text parses and holds it.
fn key_position(text: &str, path: &str) -> Option<(usize, usize)> {
    let root = toml::de::DeTable::parse(text).ok()?;
    let mut table = root.get_ref();
    let keys: Vec<&str> = path.split('.').collect();
    for (k, want) in keys.iter().enumerate() {
        let (key, value) = table
            .iter()
            .find(|(key, _)| key.get_ref().as_ref() == *want)?;
        if k + 1 == keys.len() {
            return Some(line_column(text, key.span().start));
        }
        match value.get_ref() {
            toml::de::DeValue::Table(inner) => table = inner,
            _ => return None,
        }
    }
    None
}

/// A key as a part of a dotted field path: bare when TOML allows it (`m1_kg`), else quoted
/// (`""`, `"a.b"`), so that a field is never empty and its dots always separate keys.
fn dotted_key(key: &str) -> String {
    let bare = !key.is_empty()
        && key
            .chars()
            .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-');
    if bare {
        key.to_string()
    } else {
        format!("{key:?}")
    }
}

// ---------------------------------------------------------------------------------------------
// Resolution: raw structs to a validated Campaign.

/// A requirement on a number: a test and how it reads in an error message.
#[derive(Clone, Copy)]
struct Rule {
    ok: fn(f64) -> bool,
    reads: &'static str,
}

const NON_NEGATIVE: Rule = Rule {
    ok: |x| x.is_finite() && x >= 0.0,
    reads: ">= 0 and finite",
};
const POSITIVE: Rule = Rule {
    ok: |x| x.is_finite() && x > 0.0,
    reads: "> 0 and finite",
};
const POSITIVE_OR_INF: Rule = Rule {
    ok: |x| x > 0.0,
    reads: "> 0 (inf for no limit)",
};
const RTOL: Rule = Rule {
    ok: |x| (MIN_RTOL..1.0).contains(&x),
    // MIN_RTOL as `shown` writes it (a test holds them together).
    reads: "in [2.5e-14, 1) (below about 100 machine epsilons the error estimate is rounding \
            noise and the step shrinks to nothing)",
};

/// `v` checked against `rule` (NaN never passes), else an error naming `path`.
fn check(cx: &Cx, v: &Spanned<f64>, path: &str, rule: Rule) -> Result<f64, CampaignError> {
    let x = *v.get_ref();
    if x.is_nan() || !(rule.ok)(x) {
        let key = path.rsplit('.').next().unwrap_or(path);
        return Err(cx.err(
            v.span(),
            path,
            format!("{key} must be {}, got {}", rule.reads, shown(x)),
        ));
    }
    Ok(x)
}

/// An optional number: checked when given, `default` otherwise.
fn opt(
    cx: &Cx,
    v: &Option<Spanned<f64>>,
    default: f64,
    path: &str,
    rule: Rule,
) -> Result<f64, CampaignError> {
    match v {
        Some(v) => check(cx, v, path, rule),
        None => Ok(default),
    }
}

fn find_spec(name: &str) -> Option<&'static ParamSpec> {
    Params::table().iter().find(|s| s.name == name)
}

fn unknown_parameter(name: &str) -> String {
    crate::physics::params::unknown(name).to_string()
}

fn resolve(cx: &Cx, raw: RawCampaign) -> Result<Campaign, CampaignError> {
    let mut p = Problems::default();
    let name = p.take(resolve_name(cx, &raw.name));
    let scenario = *raw.scenario.get_ref();
    let sampling = raw
        .sampling
        .as_ref()
        .map_or(Sampling::MonteCarlo, |s| *s.get_ref());
    p.take(check_cases(cx, &raw.cases, sampling));
    let integrator = resolve_integrator(cx, raw.integrator.as_ref(), scenario, &mut p);
    let max_case_wall_s = p.take(match raw.integrator.as_ref() {
        Some(int) => opt(
            cx,
            &int.get_ref().max_case_wall_s,
            DEFAULT_MAX_CASE_WALL_S,
            "integrator.max_case_wall_s",
            POSITIVE_OR_INF,
        ),
        None => Ok(DEFAULT_MAX_CASE_WALL_S),
    });
    let base = resolve_set(cx, raw.set.as_ref(), scenario, &mut p);
    let duration_s = base
        .as_ref()
        .and_then(|b| p.take(resolve_duration(cx, &raw, scenario, b)));
    let sk_lengths = p.take(resolve_sk_lengths(cx, raw.stationkeeping_lengths.as_ref()));
    let dispersions = match (&base, &sk_lengths) {
        (Some(b), Some(sk)) => Some(resolve_dispersions(
            cx,
            raw.dispersions.as_ref(),
            b,
            sk,
            &mut p,
        )),
        _ => None,
    };
    let sensor = match &raw.sensor {
        None => Some(None),
        Some(s) => resolve_sensor(cx, s.get_ref(), &mut p).map(Some),
    };
    let criteria = match &raw.criteria {
        None => Some(Criteria::default()),
        Some(c) => resolve_criteria(cx, c.get_ref(), &mut p),
    };
    let traces = match &raw.traces {
        None => Some(TraceSpec::default()),
        Some(t) => resolve_traces(cx, t.get_ref(), &mut p),
    };
    if let (Some(d), Some(t)) = (duration_s, &traces) {
        p.take(check_output_sizes(cx, &raw, d, t));
    }
    if let (Some(d), Some(Some(s)), Some(int)) = (duration_s, &sensor, &integrator) {
        p.take(check_sensor_rate(cx, &raw, d, s, int.max_rhs_evals));
    }
    p.finish()?;
    let (
        Some(name),
        Some(integrator),
        Some(max_case_wall_s),
        Some(base),
        Some(duration_s),
        Some(sk_lengths),
        Some(dispersions),
        Some(sensor),
        Some(criteria),
        Some(traces),
    ) = (
        name,
        integrator,
        max_case_wall_s,
        base,
        duration_s,
        sk_lengths,
        dispersions,
        sensor,
        criteria,
        traces,
    )
    else {
        unreachable!("a section that did not resolve left a problem behind");
    };
    Ok(Campaign {
        name,
        scenario,
        cases: *raw.cases.get_ref(),
        seed: *raw.seed.get_ref(),
        duration_s,
        sampling,
        rtol: integrator.rtol,
        max_step_s: integrator.max_step_s,
        max_rhs_evals: integrator.max_rhs_evals,
        max_case_wall_s,
        base,
        dispersions,
        sensor,
        sk_lengths,
        criteria,
        traces,
    })
}

/// `cases`: at least one, and within what the sampling can hold.
fn check_cases(cx: &Cx, cases: &Spanned<u64>, sampling: Sampling) -> Result<(), CampaignError> {
    match cases_problem(*cases.get_ref(), sampling) {
        Some(message) => Err(cx.err(cases.span(), "cases", message)),
        None => Ok(()),
    }
}

/// What is wrong with `n` cases under `sampling`, if anything.
fn cases_problem(n: u64, sampling: Sampling) -> Option<String> {
    if n == 0 {
        Some("cases must be >= 1, got 0".to_string())
    } else if sampling == Sampling::LatinHypercube && n > LHS_MAX_CASES {
        Some(format!(
            "latin_hypercube supports at most {LHS_MAX_CASES} cases (it holds a permutation of \
             the cases per input), got {n}; use monte_carlo"
        ))
    } else {
        None
    }
}

/// The name becomes a directory: [A-Za-z0-9_-]+.
fn resolve_name(cx: &Cx, name: &Spanned<String>) -> Result<String, CampaignError> {
    let n = name.get_ref();
    let ok = !n.is_empty()
        && n.chars()
            .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-');
    if !ok {
        return Err(cx.err(
            name.span(),
            "name",
            format!("name must be non-empty and use only [A-Za-z0-9_-] (it names the output directory), got \"{n}\""),
        ));
    }
    Ok(n.clone())
}

/// `[integrator]` over the scenario's defaults; `duration_s` is set apart.
fn resolve_integrator(
    cx: &Cx,
    raw: Option<&Spanned<RawIntegrator>>,
    scenario: Scenario,
    p: &mut Problems,
) -> Option<SimOptions> {
    let mut o = SimOptions::for_scenario(scenario);
    let Some(int) = raw else {
        return Some(o);
    };
    let before = p.0.len();
    let int = int.get_ref();
    o.rtol = p.or(opt(cx, &int.rtol, o.rtol, "integrator.rtol", RTOL), o.rtol);
    let max_step_s = opt(
        cx,
        &int.max_step_s,
        o.max_step_s,
        "integrator.max_step_s",
        POSITIVE_OR_INF,
    );
    o.max_step_s = p.or(max_step_s, o.max_step_s);
    if let Some(m) = &int.max_rhs_evals {
        if *m.get_ref() == 0 {
            p.0.push(cx.err(
                m.span(),
                "integrator.max_rhs_evals",
                "max_rhs_evals must be >= 1, got 0",
            ));
        }
        o.max_rhs_evals = *m.get_ref();
    }
    p.unless_since(before, o)
}

/// The base parameters: the scenario's nominal with `[set]` applied, each value in its range
/// and the whole consistent.
fn resolve_set(
    cx: &Cx,
    raw: Option<&Spanned<BTreeMap<Spanned<String>, Spanned<Number>>>>,
    scenario: Scenario,
    p: &mut Problems,
) -> Option<Params> {
    let mut base = Params::nominal(scenario);
    let Some(set) = raw else {
        return Some(base);
    };
    let before = p.0.len();
    let mut seen: Vec<&'static ParamSpec> = Vec::new();
    for (key, value) in set.get_ref() {
        let path = format!("set.{}", dotted_key(key.get_ref()));
        let Some(spec) = p.take(known_param(cx, key, &path, &seen, "set")) else {
            continue;
        };
        seen.push(spec);
        let Number(v, IsBool(boolean)) = *value.get_ref();
        let applied = if boolean {
            base.set_flag(spec.name, v == 1.0)
        } else {
            base.set(spec.name, v)
        };
        p.take(applied.map_err(|e| cx.err(value.span(), &path, e.to_string())));
    }
    if p.0.len() > before {
        return None;
    }
    p.take(
        base.validate()
            .map_err(|e| cx.err(set.span(), "set", e.to_string())),
    )?;
    Some(base)
}

/// A `[set]` or `[dispersions]` key: a `Params::table()` name that does not overlap one
/// already `seen` (`ea_n` with `ea1_n`).
fn known_param(
    cx: &Cx,
    key: &Spanned<String>,
    path: &str,
    seen: &[&'static ParamSpec],
    verb: &str,
) -> Result<&'static ParamSpec, CampaignError> {
    let name = key.get_ref().as_str();
    let spec = find_spec(name).ok_or_else(|| cx.err(key.span(), path, unknown_parameter(name)))?;
    if let Some(other) = seen.iter().find(|o| o.overlaps(spec)) {
        return Err(cx.err(
            key.span(),
            path,
            format!(
                "{name} and {} {verb} the same parameter; give only one",
                other.name
            ),
        ));
    }
    Ok(spec)
}

/// `duration_s`, long enough for the scenario to play out: a deployment to finish its
/// transition, a station-keeping run to fill its micro-g window.
fn resolve_duration(
    cx: &Cx,
    raw: &RawCampaign,
    scenario: Scenario,
    base: &Params,
) -> Result<f64, CampaignError> {
    let (long_enough, why): (Box<dyn Fn(f64) -> bool>, String) = match scenario {
        Scenario::Deployment => {
            let t_e = base.decel_start_s();
            let min_s = t_e + DEPLOYMENT_TRIGGER_MARGIN_S + base.transition_s;
            (
                Box::new(move |d| d >= min_s),
                format!(
                    "a deployment needs at least {min_s:.0} s (t_E {t_e:.0} s + {DEPLOYMENT_TRIGGER_MARGIN_S} s + transition_s {} s) to finish the transition",
                    base.transition_s
                ),
            )
        }
        Scenario::Stationkeeping => {
            let window_s = base.accel_window_s;
            (
                Box::new(move |d| d > window_s),
                format!("a station-keeping run must be longer than accel_window_s = {window_s} s (the residual micro-g window)"),
            )
        }
    };
    match &raw.duration_s {
        Some(d) => {
            let v = *d.get_ref();
            if !v.is_finite() {
                return Err(cx.err(
                    d.span(),
                    "duration_s",
                    format!("duration_s must be a finite number of seconds, got {v}"),
                ));
            }
            if !long_enough(v) {
                return Err(cx.err(
                    d.span(),
                    "duration_s",
                    format!("duration_s = {v:?} s is too short: {why}"),
                ));
            }
            Ok(v)
        }
        None => {
            let v = scenario.nominal_duration_s();
            if !long_enough(v) {
                let span = raw.set.as_ref().map_or(0..0, |s| s.span());
                return Err(cx.err(
                    span,
                    "duration_s",
                    format!("the default duration_s = {v} s is too short for these parameters: {why}; set duration_s"),
                ));
            }
            Ok(v)
        }
    }
}

/// The longest run a case may be (about 116 days): beyond it the per-case budgets, not the
/// physics, would end every case.
pub const MAX_DURATION_S: f64 = 1e7;
/// At most this many `series.parquet` rows per case (duration_s / series_interval_s).
pub const MAX_SERIES_SAMPLES: f64 = 1e5;
/// At most this many `/state` messages per MCAP trace (duration_s x traces.rate_hz).
pub const MAX_TRACE_SAMPLES: f64 = 1e6;

/// What a case writes must fit in memory and on disk: the run length and the sample counts of
/// the series and the traces are bounded.
fn check_output_sizes(
    cx: &Cx,
    raw: &RawCampaign,
    duration_s: f64,
    traces: &TraceSpec,
) -> Result<(), CampaignError> {
    let duration_span = raw.duration_s.as_ref().map_or(0..0, |d| d.span());
    if duration_s > MAX_DURATION_S {
        return Err(cx.err(
            duration_span,
            "duration_s",
            format!(
                "duration_s = {duration_s:?} s is longer than a case may run ({MAX_DURATION_S:.0} \
                 s, about 116 days)"
            ),
        ));
    }
    let raw_traces = raw.traces.as_ref().map(|t| t.get_ref());
    let span_of = |v: Option<&Spanned<f64>>| v.map_or(duration_span.clone(), |v| v.span());
    let interval = traces.series_interval_s;
    if interval > 0.0 && duration_s / interval > MAX_SERIES_SAMPLES {
        return Err(cx.err(
            span_of(raw_traces.and_then(|t| t.series_interval_s.as_ref())),
            "traces.series_interval_s",
            format!(
                "series_interval_s = {interval:?} s over duration_s = {duration_s:?} s is {:.3e} \
                 series rows per case; at most {MAX_SERIES_SAMPLES:.0} (series_interval_s >= \
                 {} s, or 0 for no series)",
                duration_s / interval,
                duration_s / MAX_SERIES_SAMPLES
            ),
        ));
    }
    let samples = duration_s * traces.rate_hz;
    if samples > MAX_TRACE_SAMPLES {
        return Err(cx.err(
            span_of(raw_traces.and_then(|t| t.rate_hz.as_ref())),
            "traces.rate_hz",
            format!(
                "rate_hz = {:?} Hz over duration_s = {duration_s:?} s is {samples:.3e} samples \
                 per trace; at most {MAX_TRACE_SAMPLES:.0} (rate_hz <= {} Hz)",
                traces.rate_hz,
                MAX_TRACE_SAMPLES / duration_s
            ),
        ));
    }
    Ok(())
}

/// A noisy sensor restarts the integrator at every sample, and a restart costs at least one
/// step of 12 RHS evaluations: its samples must fit the per-case budget.
fn check_sensor_rate(
    cx: &Cx,
    raw: &RawCampaign,
    duration_s: f64,
    sensor: &SensorSpec,
    max_rhs_evals: u64,
) -> Result<(), CampaignError> {
    let samples = duration_s * sensor.rate_hz;
    let most = max_rhs_evals as f64 / 12.0;
    if sensor.is_noisy() && samples > most {
        let table = raw.sensor.as_ref();
        let span = table
            .and_then(|s| s.get_ref().rate_hz.as_ref().map(|r| r.span()))
            .or_else(|| table.map(|s| s.span()))
            .unwrap_or(0..0);
        return Err(cx.err(
            span,
            "sensor.rate_hz",
            format!(
                "rate_hz = {:?} Hz over duration_s = {duration_s:?} s is {samples:.3e} noisy \
                 samples, each restarting the integrator (>= 12 RHS evaluations): more than \
                 integrator.max_rhs_evals = {max_rhs_evals} allows (rate_hz <= {:.3e} Hz)",
                sensor.rate_hz,
                most / duration_s
            ),
        ));
    }
    Ok(())
}

fn resolve_sk_lengths(
    cx: &Cx,
    raw: Option<&Spanned<RawSkLengths>>,
) -> Result<SkLengths, CampaignError> {
    let Some(sk) = raw else {
        return Ok(SkLengths::Design);
    };
    let sk = sk.get_ref();
    let path = "stationkeeping_lengths.mass_estimate_error";
    let mode = sk.mode.as_ref().map_or(SkMode::Design, |m| *m.get_ref());
    match (mode, &sk.mass_estimate_error) {
        (SkMode::Design, Some(e)) => Err(cx.err(
            e.span(),
            path,
            "mass_estimate_error applies only to mode = \"trimmed\"",
        )),
        (SkMode::Design, None) => Ok(SkLengths::Design),
        (SkMode::Trimmed, None) => Ok(SkLengths::Trimmed {
            mass_error: Distribution::Fixed { value: 0.0 },
        }),
        (SkMode::Trimmed, Some(e)) => {
            let d = absolute_dist(
                cx,
                e,
                path,
                "a mass estimate error is already a fraction of the mass",
            )?;
            if let Distribution::Fixed { value } = d {
                if value <= -1.0 {
                    return Err(cx.err(
                        e.span(),
                        path,
                        format!("a mass estimate error must be > -1 (a positive estimated mass), got {value}"),
                    ));
                }
            }
            Ok(SkLengths::Trimmed { mass_error: d })
        }
    }
}

/// `[dispersions]`, sorted by name (the draw order); an entry with a problem is left out.
fn resolve_dispersions(
    cx: &Cx,
    raw: Option<&Spanned<BTreeMap<Spanned<String>, Spanned<RawDist>>>>,
    base: &Params,
    sk_lengths: &SkLengths,
    p: &mut Problems,
) -> Vec<Dispersion> {
    let mut dispersions = Vec::new();
    let Some(table) = raw else {
        return dispersions;
    };
    let mut seen: Vec<&'static ParamSpec> = Vec::new();
    for (key, value) in table.get_ref() {
        let path = format!("dispersions.{}", dotted_key(key.get_ref()));
        let Some(spec) = p.take(known_param(cx, key, &path, &seen, "disperse")) else {
            continue;
        };
        seen.push(spec);
        let one = resolve_dispersion(cx, spec, (key, value), &path, base, sk_lengths);
        dispersions.extend(p.take(one));
    }
    dispersions
}

/// The dispersion of the parameter `spec` that the entry (key, value) at `path` describes.
fn resolve_dispersion(
    cx: &Cx,
    spec: &'static ParamSpec,
    (key, value): (&Spanned<String>, &Spanned<RawDist>),
    path: &str,
    base: &Params,
    sk_lengths: &SkLengths,
) -> Result<Dispersion, CampaignError> {
    let name = spec.name;
    if spec.range == ParamRange::Flag {
        return Err(cx.err(
            key.span(),
            path,
            format!("{name} is a flag (0 or 1) and cannot be dispersed; fix it in [set]"),
        ));
    }
    if name == "l_sk2_m" && matches!(sk_lengths, SkLengths::Trimmed { .. }) {
        return Err(cx.err(
            key.span(),
            path,
            "l_sk2_m is computed by [stationkeeping_lengths] mode = \"trimmed\"; it cannot also be dispersed",
        ));
    }
    let raw_dist = value.get_ref();
    let relative = raw_dist.relative.as_ref().is_some_and(|r| *r.get_ref());
    let nominal = (spec.get)(base);
    if relative && nominal == 0.0 {
        return Err(cx.err(
            value.span(),
            path,
            format!("a relative dispersion of {name} does nothing: its nominal value is 0; use an absolute one"),
        ));
    }
    let center = if relative { 1.0 } else { nominal };
    let dist = resolve_dist(cx, raw_dist, value.span(), path, center)?;
    if let Distribution::Fixed { value: x } = dist {
        // A fixed value must be physical like any [set] value.
        let v = if relative { nominal * x } else { x };
        base.clone().set(name, v).map_err(|e| {
            let span = raw_dist.value.as_ref().map_or(value.span(), |s| s.span());
            cx.err(span, format!("{path}.value"), e.to_string())
        })?;
    }
    let dispersion = Dispersion {
        name: name.to_string(),
        dist,
        relative,
    };
    // Values partly outside the range are rejected case by case; entirely outside, every
    // case would be.
    let (lo, hi) = dispersion.values_within(nominal);
    if !spec.range.meets(lo, hi) {
        return Err(cx.err(
            value.span(),
            path,
            format!(
                "every value this distribution gives {name} ({lo} to {hi} {}{}) is \
                 outside its range ({}): every case would be rejected",
                spec.unit,
                if relative {
                    format!(", the nominal {nominal} {} times the draw", spec.unit)
                } else {
                    String::new()
                },
                spec.range.describe()
            ),
        ));
    }
    Ok(dispersion)
}

fn resolve_sensor(cx: &Cx, s: &RawSensor, p: &mut Problems) -> Option<SensorSpec> {
    let before = p.0.len();
    let zero = || Distribution::Fixed { value: 0.0 };
    let sd = |p: &mut Problems, v: &Option<Spanned<f64>>, key: &str| {
        p.or(opt(cx, v, 0.0, &format!("sensor.{key}"), NON_NEGATIVE), 0.0)
    };
    let bias = |p: &mut Problems, v: &Option<Spanned<RawDistOrNumber>>, key: &str| match v {
        None => zero(),
        Some(v) => p.or(
            absolute_dist(
                cx,
                v,
                &format!("sensor.{key}"),
                "a bias is absolute (its nominal value is 0)",
            ),
            zero(),
        ),
    };
    let spec = SensorSpec {
        rate_hz: p.or(opt(cx, &s.rate_hz, 1.0, "sensor.rate_hz", POSITIVE), 1.0),
        theta_sd_deg: sd(p, &s.theta_sd_deg, "theta_sd_deg"),
        theta_bias_deg: bias(p, &s.theta_bias_deg, "theta_bias_deg"),
        eps_sd_m: sd(p, &s.eps_sd_m, "eps_sd_m"),
        eps_bias_m: bias(p, &s.eps_bias_m, "eps_bias_m"),
        length_sd_m: sd(p, &s.length_sd_m, "length_sd_m"),
        length_bias_m: bias(p, &s.length_bias_m, "length_bias_m"),
    };
    p.unless_since(before, spec)
}

fn resolve_criteria(cx: &Cx, c: &RawCriteria, p: &mut Problems) -> Option<Criteria> {
    let before = p.0.len();
    let d = Criteria::default();
    let mut get = |v: &Option<Spanned<f64>>, default: f64, path: &str, rule: Rule| {
        p.or(opt(cx, v, default, path, rule), default)
    };
    let criteria = Criteria {
        slack_grace_s: get(
            &c.slack_grace_s,
            d.slack_grace_s,
            "criteria.slack_grace_s",
            NON_NEGATIVE,
        ),
        slack_max_duration_s: get(
            &c.slack_max_duration_s,
            d.slack_max_duration_s,
            "criteria.slack_max_duration_s",
            NON_NEGATIVE,
        ),
        overtension_n: get(
            &c.overtension_n,
            d.overtension_n,
            "criteria.overtension_n",
            POSITIVE,
        ),
        libration_deg: get(
            &c.libration_deg,
            d.libration_deg,
            "criteria.libration_deg",
            POSITIVE,
        ),
        microg_g: get(&c.microg_g, d.microg_g, "criteria.microg_g", POSITIVE),
    };
    p.unless_since(before, criteria)
}

fn resolve_traces(cx: &Cx, t: &RawTraces, p: &mut Problems) -> Option<TraceSpec> {
    let before = p.0.len();
    let d = TraceSpec::default();
    let rate_hz = p.or(
        opt(cx, &t.rate_hz, d.rate_hz, "traces.rate_hz", POSITIVE),
        d.rate_hz,
    );
    let series_interval_s = p.or(
        opt(
            cx,
            &t.series_interval_s,
            d.series_interval_s,
            "traces.series_interval_s",
            NON_NEGATIVE,
        ),
        d.series_interval_s,
    );
    let traces = TraceSpec {
        rate_hz,
        nominal: t.nominal.as_ref().map_or(d.nominal, |n| *n.get_ref()),
        failed_max: t.failed_max.as_ref().map_or(d.failed_max, |n| *n.get_ref()),
        worst: t.worst.as_ref().map_or(d.worst, |n| *n.get_ref()),
        series_interval_s,
    };
    p.unless_since(before, traces)
}

/// A number or a distribution that must be absolute (nominal value 0): sensor biases and mass
/// estimate errors.
fn absolute_dist(
    cx: &Cx,
    v: &Spanned<RawDistOrNumber>,
    path: &str,
    why_absolute: &str,
) -> Result<Distribution, CampaignError> {
    match v.get_ref() {
        RawDistOrNumber::Number(x) => {
            if !x.is_finite() {
                return Err(cx.err(
                    v.span(),
                    path,
                    format!("{path} must be finite, got {}", shown(*x)),
                ));
            }
            Ok(Distribution::Fixed { value: *x })
        }
        RawDistOrNumber::Dist(d) => {
            if let Some(r) = &d.relative {
                if *r.get_ref() {
                    return Err(cx.err(
                        r.span(),
                        format!("{path}.relative"),
                        format!("relative = true does not apply here: {why_absolute}"),
                    ));
                }
            }
            resolve_dist(cx, d, v.span(), path, 0.0)
        }
    }
}

/// A raw distribution table into a validated [`Distribution`]. `default_center` is what `mean`
/// and `median` default to (1 when relative, the nominal value when absolute).
fn resolve_dist(
    cx: &Cx,
    raw: &RawDist,
    span: Range<usize>,
    path: &str,
    default_center: f64,
) -> Result<Distribution, CampaignError> {
    let kind = *raw.dist.get_ref();
    let kind_name = match kind {
        DistKind::Fixed => "fixed",
        DistKind::Uniform => "uniform",
        DistKind::Normal => "normal",
        DistKind::TruncatedNormal => "truncated_normal",
        DistKind::LogNormal => "lognormal",
    };
    let fields: [(&str, &Option<Spanned<f64>>); 7] = [
        ("value", &raw.value),
        ("low", &raw.low),
        ("high", &raw.high),
        ("mean", &raw.mean),
        ("sd", &raw.sd),
        ("median", &raw.median),
        ("sigma", &raw.sigma),
    ];
    let (required, optional): (&[&str], &[&str]) = match kind {
        DistKind::Fixed => (&["value"], &[]),
        DistKind::Uniform => (&["low", "high"], &[]),
        DistKind::Normal => (&["sd"], &["mean"]),
        DistKind::TruncatedNormal => (&["sd", "low", "high"], &["mean"]),
        DistKind::LogNormal => (&["sigma"], &["median"]),
    };
    let allowed: Vec<&str> = required.iter().chain(optional).copied().collect();
    for (key, v) in fields {
        if let Some(v) = v {
            if !allowed.contains(&key) {
                return Err(cx.err(
                    v.span(),
                    format!("{path}.{key}"),
                    format!(
                        "{key} does not apply to dist = \"{kind_name}\" (its fields: {})",
                        allowed.join(", ")
                    ),
                ));
            }
        }
    }
    let get = |key: &str| -> Result<f64, CampaignError> {
        let v = fields
            .iter()
            .find(|(k, _)| *k == key)
            .and_then(|(_, v)| v.as_ref());
        match v {
            Some(v) => Ok(*v.get_ref()),
            None if optional.contains(&key) => Ok(default_center),
            None => Err(cx.err(
                span.clone(),
                format!("{path}.{key}"),
                format!("dist = \"{kind_name}\" needs {key}"),
            )),
        }
    };
    let dist = match kind {
        DistKind::Fixed => Distribution::Fixed {
            value: get("value")?,
        },
        DistKind::Uniform => Distribution::Uniform {
            low: get("low")?,
            high: get("high")?,
        },
        DistKind::Normal => Distribution::Normal {
            mean: get("mean")?,
            sd: get("sd")?,
        },
        DistKind::TruncatedNormal => Distribution::TruncatedNormal {
            mean: get("mean")?,
            sd: get("sd")?,
            low: get("low")?,
            high: get("high")?,
        },
        DistKind::LogNormal => Distribution::LogNormal {
            median: get("median")?,
            sigma: get("sigma")?,
        },
    };
    dist.validate()
        .map_err(|DistError { field, message }| match field {
            Some(key) => {
                let at = fields
                    .iter()
                    .find(|(k, _)| *k == key)
                    .and_then(|(_, v)| v.as_ref())
                    .map_or(span.clone(), |v| v.span());
                cx.err(at, format!("{path}.{key}"), message)
            }
            None => cx.err(span.clone(), path, message),
        })?;
    Ok(dist)
}
