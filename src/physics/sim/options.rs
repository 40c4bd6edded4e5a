//! What a run is given and what it gives back: the inputs, the integration settings and the
//! tolerances that follow from them, the errors and the outcome.

use crate::error_kind::ErrorKind;
use crate::physics::constants::{damper, pos_x, vel_x, STATE_LEN};
use crate::physics::dynamics::{Mode, Model};
use crate::physics::geometry::{attitude, State};
use crate::physics::integrator::{IntegratorError, Tolerances};
use crate::physics::metrics::Metrics;
use crate::physics::params::{shown, ParamError, Params, Scenario};
use crate::physics::recorder::Recorder;
use crate::physics::scenario::InitialCondition;
use crate::physics::stepping::Method;

use super::hooks::{Sensor, Watchdog};

/// The smallest relative tolerance, SciPy's floor of 100 machine epsilons (2.2e-14) rounded
/// up to a number one can write: below it the error estimate of a step is rounding, steps are
/// rejected down to nothing, and every case would end on its budget.
pub const MIN_RTOL: f64 = 2.5e-14;

/// Integration settings of one run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SimOptions {
    pub duration_s: f64,
    /// Relative tolerance; absolute tolerances follow MODEL.md's convention (see [`tolerances`]).
    pub rtol: f64,
    pub max_step_s: f64,
    /// Budget of right-hand-side evaluations; a run that needs more is an error.
    pub max_rhs_evals: u64,
    /// Which length scales the velocities' absolute tolerances (see [`tolerances`]).
    pub tolerance_scale: ToleranceScale,
    /// The integration method.
    pub method: Method,
}

/// Which shortest commanded length scales the velocities' absolute tolerances in
/// [`tolerances`].
///
/// A deployment grows its shortest tether from 20 m to 918 m. Held to the start's length, m2's
/// near-zero velocity along the line is kept to rtol L Omega = 2.2e-11 m/s at 9 km, and a
/// dispersed case costs 1.5 times the nominal. Positions and damper lengths keep the start's
/// length: they set the stretch, so the tension and the lab's micro-g, whose accuracy is
/// absolute (1e-3 N, 1e-12 g) whatever the length; scaled with the current length too, the
/// micro-g of the quickstart's crawler trim moved by up to 27 % (against 0.37 % with the
/// velocities alone, and 0.065 % for 0.5.0's convention).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ToleranceScale {
    /// The velocities' length is the shortest commanded length now, updated whenever a
    /// commanded length has moved by 1 % (with the step cap) and at every discontinuity.
    #[default]
    Current,
    /// Every tolerance keeps the shortest commanded length at the start (version 0.5.0's
    /// convention), kept for comparisons with it.
    Start,
}

impl ToleranceScale {
    pub fn name(self) -> &'static str {
        match self {
            ToleranceScale::Current => "current",
            ToleranceScale::Start => "start",
        }
    }
}

/// Event times are located to this bracket width on the dense output.
pub const EVENT_TIME_TOL_S: f64 = 1e-7;

impl SimOptions {
    /// Checks the options before anything is run or written.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |what: String| Err(SimError::Options(what));
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return bad(format!(
                "duration {} s must be positive and finite",
                self.duration_s
            ));
        }
        if !(MIN_RTOL..1.0).contains(&self.rtol) {
            return bad(format!(
                "rtol = {} must be in [{}, 1) (below about 100 machine epsilons the error \
                 estimate is rounding noise and the step shrinks to nothing)",
                shown(self.rtol),
                shown(MIN_RTOL)
            ));
        }
        if self.max_step_s.is_nan() || self.max_step_s <= 0.0 {
            return bad(format!("max step = {} s must be positive", self.max_step_s));
        }
        Ok(())
    }

    pub fn for_scenario(scenario: Scenario) -> Self {
        SimOptions {
            duration_s: scenario.nominal_duration_s(),
            rtol: 1e-9,
            max_step_s: f64::INFINITY,
            max_rhs_evals: 5_000_000,
            tolerance_scale: ToleranceScale::Current,
            method: Method::Auto,
        }
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Params(#[from] ParamError),
    /// The integrator gave up; `state` says where the system was (a tumbled system, or a
    /// tether far longer than commanded, is not a numerical accident).
    #[error("{error}; there {state}")]
    Integrator {
        error: IntegratorError,
        state: String,
    },
    #[error("budget of {budget} right-hand-side evaluations exhausted at t = {t_s:.3} s")]
    Budget { budget: u64, t_s: f64 },
    #[error("stopped at t = {t_s:.3} s: {reason}")]
    Stopped { reason: String, t_s: f64 },
    /// A commanded quantity left its physical range: its name, its values, when.
    #[error("unphysical state: {quantity} {values_m:?} m are not positive at t = {t_s:.3} s")]
    Unphysical {
        quantity: &'static str,
        values_m: Vec<f64>,
        t_s: f64,
    },
    #[error("invalid option: {0}")]
    Options(String),
}

impl SimError {
    /// Bad input for parameters and options the user gave; failed for a run that went wrong.
    pub fn kind(&self) -> ErrorKind {
        match self {
            SimError::Params(_) | SimError::Options(_) => ErrorKind::BadInput,
            SimError::Integrator { .. }
            | SimError::Budget { .. }
            | SimError::Stopped { .. }
            | SimError::Unphysical { .. } => ErrorKind::Failed,
        }
    }
}

/// The outcome of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    pub metrics: Metrics,
    pub final_t_s: f64,
    pub final_state: State,
    pub final_mode: Mode,
}

/// The integrator's error `e` with the state it stopped at (t, y): theta, eps and each
/// tether's length against its commanded length.
pub(super) fn failed_at(
    e: IntegratorError,
    model: &Model,
    mode: &Mode,
    t: f64,
    y: &State,
) -> SimError {
    let att = attitude(y);
    let ts = model.tethers(mode, t, y);
    SimError::Integrator {
        error: e,
        state: format!(
            "theta = {:.2} deg, eps = {:.3} m, tether lengths {:.1} and {:.1} m for {:.1} and \
             {:.1} m commanded",
            att.theta_rad.to_degrees(),
            att.eps_m,
            ts.l_m[0],
            ts.l_m[1],
            ts.lc_m[0],
            ts.lc_m[1]
        ),
    }
}

/// Absolute tolerances per MODEL.md: positions rtol L_0, velocities rtol L Omega, damper
/// lengths 0.01 rtol L_0, with `[L_0, L]` = `l_short_m` the shortest commanded length at the
/// start and now ([`ToleranceScale`]).
pub fn tolerances(rtol: f64, l_short_m: [f64; 2], omega_rad_s: f64) -> Tolerances<STATE_LEN> {
    let [l_start_m, l_now_m] = l_short_m;
    let mut atol = [0.0; STATE_LEN];
    for i in 0..3 {
        for c in 0..2 {
            atol[pos_x(i) + c] = rtol * l_start_m;
            atol[vel_x(i) + c] = rtol * l_now_m * omega_rad_s;
        }
    }
    atol[damper(0)] = 0.01 * rtol * l_start_m;
    atol[damper(1)] = 0.01 * rtol * l_start_m;
    Tolerances { rtol, atol }
}

/// Where a run starts.
#[derive(Debug, Clone, PartialEq)]
pub enum Initial {
    /// The initial condition of a scenario, built from the run's parameters.
    Scenario(Scenario),
    /// An explicit state, mode and time; the slack flags are set from the stretches.
    Condition(Box<InitialCondition>),
}

/// Everything one run needs. [`Simulation::run`] builds the model from `params`, once per run,
/// so the model and the parameters cannot disagree.
pub struct Simulation<'a> {
    pub params: &'a Params,
    pub initial: Initial,
    pub options: SimOptions,
    /// Where the sensor errors the controller sees come from.
    pub sensor: &'a mut dyn Sensor,
    /// Receives the trace samples and the events.
    pub recorder: &'a mut dyn Recorder,
    /// Asked now and then whether to go on.
    pub watchdog: &'a dyn Watchdog,
    /// Which case of which campaign this is: the Station's random forcing is drawn from it.
    pub case: CaseSeed,
    /// When the least stretch of each tether starts counting (`stretch_min_*_m`): the
    /// campaign's `slack_grace_s`, 0 outside campaigns.
    pub slack_grace_s: f64,
}

/// A case of a campaign: its seed and number, from which its random inputs are drawn. A run
/// outside a campaign is case 0 of seed 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CaseSeed {
    pub seed: u64,
    pub case_id: u64,
}
