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
//! scenario = "deployment"    # required: "deployment", "stationkeeping" or "crawl"
//! cases = 300                # required, >= 1
//! seed = 42                  # required: case i's inputs and noise come from (seed, i) alone
//! duration_s = 20000         # default: the scenario's nominal duration (20,000 s / 14,000 s
//!                            #   / 20,000 s); deployment: >= t_E + 1000 s + transition_s,
//!                            #   stationkeeping and crawl: > accel_window_s
//! sampling = "monte_carlo"   # or "latin_hypercube" (at most 10,000,000 cases) or "sobol"
//!                            #   (scrambled Sobol' points, at most 2^32 cases, balanced in
//!                            #   sets of 2^m); default monte_carlo
//!
//! [integrator]               # optional; defaults shown
//! rtol = 1e-9                # in [2.5e-14, 1)
//! max_step_s = inf           # > 0
//! max_rhs_evals = 5000000    # >= 1; a case that needs more is a "timeout" row
//! max_case_wall_s = 60.0     # > 0 (inf: none); a case running longer is a "timeout" row
//! tolerance_scale = "current" # or "start": the length L of MODEL.md's tolerances, the
//!                            # shortest commanded length now or at the start (0.5.0)
//! method = "auto"            # or "dop853" (the reference) or "dopri5"; auto: DOPRI5 where a
//!                            # noisy sensor's samples bound the steps, DOP853 elsewhere
//!
//! [set]                      # optional: fixed overrides of the nominal parameters
//! theta_i_deg = 30           # any `tethermc params` name; flags take true/false or 1/0
//!
//! [environment]              # optional: as [set], for the environment's parameters only
//! exact_gravity = true       #   (gravity, orbit, drag, Station disturbances: MODEL.md); a
//! drag = true                #   parameter is given in [set] or here, not in both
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
//!
//! [sensitivity]              # optional: the cases become a Saltelli design
//! metrics = ["residual_accel_rms_g"]   # numeric columns of cases
//! base_samples = 64          # N >= 2 (a power of two with sobol); cases must be N (d + 2)
//!                            #   for the d varied inputs (`Campaign::sensitivity_inputs`)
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

//!
//! # Layout
//!
//! Dependencies run one way, each file using only those listed before it:
//! - `validated`: the types of a validated [`Campaign`] and the limits they keep to;
//! - `diagnostics`: [`CampaignError`], spans to `file:line:column`, "did you mean";
//! - `raw`: the serde structs the file is read into;
//! - `rules`: the problems found so far, the rules numbers obey, known parameter names;
//! - `dispersions`: distributions resolved (`[dispersions]`, biases, mass estimate errors);
//! - `sensitivity`: Sobol' sampling's dimensions and `[sensitivity]`'s design checked;
//! - `resolve`: the whole file validated into a [`Campaign`];
//! - `emit`: the resolved TOML written from one list of settings, its hash, what changed;
//! - this file: the API the rest of the crate uses.

mod diagnostics;
mod dispersions;
mod emit;
mod raw;
pub mod reliability;
mod resolve;
mod rules;
mod sensitivity;
mod validated;

pub use super::dist::Dispersion;
pub use diagnostics::CampaignError;
pub use emit::RESOLVED_HEADER;
pub use validated::{
    Campaign, Criteria, ReliabilitySpec, Sampling, Sensitivity, SensorSpec, SkLengths, TraceSpec,
    DEFAULT_MAX_CASE_WALL_S, DEPLOYMENT_TRIGGER_MARGIN_S, LHS_MAX_CASES, MASS_ERROR_NAMES,
    MAX_DURATION_S, MAX_SERIES_SAMPLES, MAX_TRACE_SAMPLES, SENSOR_BIAS_NAMES, SOBOL_MAX_CASES,
    TRIMMED_NAMES,
};

use crate::physics::params::{ParamSpec, Params};
use crate::physics::sim::SimOptions;
use diagnostics::key_position;
use std::path::Path;
use validated::{cases_problem, find_spec};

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
        resolve::parse(text, origin)
    }

    /// The campaign with `cases` cases instead of its own number (`tethermc run --cases`).
    ///
    /// Under Monte Carlo sampling its cases are the first `cases` of this one, case for case:
    /// case i depends on the seed and i only (Sobol': the first `cases` points; a Saltelli
    /// design: its first `cases` runs, at most the whole design). A Latin hypercube is drawn
    /// anew for `cases`.
    pub fn with_cases(mut self, cases: u64) -> Result<Campaign, String> {
        let problem = cases_problem(cases, self.sampling)
            .or_else(|| self.design_problem(cases))
            .or_else(|| self.levels_problem(cases));
        match problem {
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
            tolerance_scale: self.tolerance_scale,
            method: self.method,
        }
    }

    /// What in the campaign looks like a mistake without being an error, one line each.
    ///
    /// A dispersion may disperse a parameter the scenario does not read. An absolute one may
    /// have values that look like factors or fractions of the nominal: `relative = true`
    /// forgotten.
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
        out.extend(self.aliasing_warning());
        out.extend(self.sobol_warning());
        out
    }

    /// The Station's random forcing reaching above the Nyquist frequency of the micro-g
    /// samples: the `residual_accel_*` bands would count it at the wrong frequency.
    fn aliasing_warning(&self) -> Option<String> {
        let b = &self.base;
        let dispersed = self
            .dispersions
            .iter()
            .any(|d| d.name == "station_psd_n2_per_hz");
        let nyquist_hz = 0.5 / b.accel_sample_dt_s;
        let forced = b.station_psd_n2_per_hz > 0.0 || dispersed;
        (forced && b.station_psd_f_hi_hz > nyquist_hz).then(|| {
            format!(
                "station_psd_f_hi_hz: the Station's random forcing reaches {} Hz, above the \
                 Nyquist frequency {nyquist_hz} Hz of the micro-g samples (accel_sample_dt_s = \
                 {} s): the residual_accel_* bands alias it; set accel_sample_dt_s to at most {} s",
                b.station_psd_f_hi_hz,
                b.accel_sample_dt_s,
                0.5 / b.station_psd_f_hi_hz
            )
        })
    }

    /// [`Campaign::warnings`] located in the campaign's `text`, read from `origin`.
    ///
    /// They read as errors do, `origin:line:column: field: message`, in the order of the file.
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

    /// Whether the cases are a subset simulation's chains: `cases` has their columns
    /// (`ChainStep`).
    pub fn chained(&self) -> bool {
        self.sampling == Sampling::Subset
    }

    /// Names of the sampled input columns.
    ///
    /// First the dispersed parameters, by name. Then the sensor biases when a sensor is
    /// configured. Then, when the lengths are trimmed, the mass estimate errors and the
    /// resulting `l_sk2_m`, which cannot then be dispersed itself.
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

    /// The parameters `[set]` moved away from the design: (parameter, value here, design value).
    ///
    /// They come in the order of `tethermc params`. A name that sets several parameters at
    /// once, like `ea_n`, appears as the parameters it sets. A parameter also dispersed varies
    /// from this value, see [`Campaign::varies`].
    pub fn set_values(&self) -> Vec<(&'static ParamSpec, f64, f64)> {
        let design = Params::nominal(self.scenario);
        Params::table()
            .iter()
            .filter(|spec| !spec.is_alias())
            .map(|spec| (spec, (spec.get)(&self.base), (spec.get)(&design)))
            .filter(|(_, value, design)| value.to_bits() != design.to_bits())
            .collect()
    }

    /// How the parameter `spec` varies from case to case, if it does.
    ///
    /// A dispersion of it, or of a name that sets it, scales its base value or replaces it.
    /// `l_sk2_m` may instead be trimmed to the estimated masses.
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
}
