//! The two nominal runs the paper's figures and claims come from.

use crate::physics::params::{Params, Scenario};
use crate::physics::recorder::{MemoryRecorder, NullRecorder, Sample};
use crate::physics::sim::{simulate, RunResult, SimError, SimOptions};
use crate::report::reference::PageError;

/// Sampling of the reruns: fine enough for the 229-s longitudinal oscillation of Fig. 4.
pub const SAMPLE_INTERVAL_S: f64 = 5.0;
/// Phase I starts with a short transient while the initial state settles onto the
/// exponential law; theta is compared with theta_c after it.
pub const PHASE_ONE_SETTLE_S: f64 = 300.0;
/// The tensions are compared after the first seconds of the deployment, as in
/// `tests/paper_claims.rs`.
pub const TENSION_COMPARE_FROM_S: f64 = 100.0;

/// What can go wrong reproducing the paper ([`crate::report::reference::PageError`]).
pub type PaperError = PageError;

/// The error of the nominal run of `scenario`.
fn failed(scenario: Scenario) -> impl FnOnce(SimError) -> PaperError {
    move |source| PageError::Sim {
        what: format!("the nominal {scenario} run"),
        source,
    }
}

/// One nominal run and its history.
#[derive(Debug, Clone)]
pub struct Nominal {
    pub params: Params,
    pub result: RunResult,
    pub samples: Vec<Sample>,
}

impl Nominal {
    /// The paper's run of `scenario`: nominal parameters, the paper's duration, rtol 1e-9.
    pub fn simulate(scenario: Scenario) -> Result<Self, PaperError> {
        Self::of(Params::nominal(scenario), scenario)
    }

    /// The run of `scenario` with `params`: the scenario's duration, rtol 1e-9.
    pub fn of(params: Params, scenario: Scenario) -> Result<Self, PaperError> {
        let mut rec = MemoryRecorder::every(SAMPLE_INTERVAL_S);
        let opts = SimOptions::for_scenario(scenario);
        let result = simulate(&params, scenario, &opts, &mut rec).map_err(failed(scenario))?;
        Ok(Nominal {
            params,
            result,
            samples: rec.samples,
        })
    }

    /// max of `f` over the samples from `t0_s` to `t1_s`.
    pub(super) fn max_over(&self, t0_s: f64, t1_s: f64, f: impl Fn(&Sample) -> f64) -> f64 {
        self.samples
            .iter()
            .filter(|s| s.t_s >= t0_s && s.t_s <= t1_s)
            .map(f)
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// The tolerance at which the station-keeping micro-g has converged (to 3 digits: rtol 1e-10
/// and 1e-11 give the same peak to 15 %, 1-s steps the same to 0.01 %).
pub const CONVERGED_RTOL: f64 = 1e-12;

/// Both runs of the paper.
#[derive(Debug, Clone)]
pub struct PaperRuns {
    pub stationkeeping: Nominal,
    pub deployment: Nominal,
    /// The station-keeping run's `residual_accel_peak_g` at [`CONVERGED_RTOL`]: how much of
    /// the figure at rtol 1e-9 is the physics.
    pub stationkeeping_converged_peak_g: f64,
}

impl PaperRuns {
    pub fn simulate() -> Result<Self, PaperError> {
        let scenario = Scenario::Stationkeeping;
        let opts = SimOptions {
            rtol: CONVERGED_RTOL,
            ..SimOptions::for_scenario(scenario)
        };
        let converged = simulate(
            &Params::nominal(scenario),
            scenario,
            &opts,
            &mut NullRecorder,
        )
        .map_err(failed(scenario))?;
        Ok(PaperRuns {
            stationkeeping: Nominal::simulate(scenario)?,
            deployment: Nominal::simulate(Scenario::Deployment)?,
            stationkeeping_converged_peak_g: converged.metrics.residual_accel_peak_g,
        })
    }

    pub(super) fn of(&self, scenario: Scenario) -> &Nominal {
        match scenario {
            Scenario::Stationkeeping => &self.stationkeeping,
            Scenario::Deployment => &self.deployment,
            Scenario::Crawl => unreachable!("the paper has no crawl run"),
        }
    }
}
