//! Runs the hybrid system: DOP853 between events, events located on the dense output and the
//! integration restarted at each one, so that no step straddles a kink.
//!
//! The kinks are slack onset and end, phase switches, the end of the transition and sensor
//! updates. Read from the bottom: `options` and `hooks` (what a run is given and returns),
//! `extremes` (peaks and troughs inside a step), `events` (the crossing search), `observe` (the
//! mode and what watches it), `stepper` (the loop); this file puts them together.

mod events;
mod extremes;
mod hooks;
mod observe;
mod options;
mod stepper;

pub use hooks::{PerfectSensor, Sensor, Unwatched, Watchdog, WATCH_EVERY_STEPS};
pub use options::{
    tolerances, CaseSeed, Initial, RunResult, SimError, SimOptions, Simulation, ToleranceScale,
    EVENT_TIME_TOL_S, MIN_RTOL,
};

use super::dynamics::Model;
use super::gcontrol::GControl;
use super::params::{Params, Scenario};
use super::recorder::Recorder;
use super::scenario::initial_condition;
use stepper::Stepper;

impl Simulation<'_> {
    /// Runs to the end of `options.duration_s`, or to the first error.
    pub fn run(self) -> Result<RunResult, SimError> {
        let model = Model::new(self.params);
        let ic = match &self.initial {
            Initial::Scenario(scenario) => initial_condition(self.params, *scenario, &model),
            Initial::Condition(ic) => (**ic).clone(),
        };
        self.options.validate()?;
        let CaseSeed { seed, case_id } = self.case;
        let model = model.with_station_forcing(self.params, seed, case_id);
        let gc = GControl::of(self.params, seed, case_id);
        let mut stepper = Stepper::start(&model, ic, self, gc);
        while stepper.unfinished() {
            stepper.step()?;
        }
        Ok(stepper.finish())
    }
}

/// Runs a nominal scenario (or its dispersed variant) with perfect sensors.
pub fn simulate(
    p: &Params,
    scenario: Scenario,
    opts: &SimOptions,
    rec: &mut dyn Recorder,
) -> Result<RunResult, SimError> {
    p.validate()?;
    Simulation {
        params: p,
        initial: Initial::Scenario(scenario),
        options: *opts,
        sensor: &mut PerfectSensor,
        recorder: rec,
        watchdog: &Unwatched,
        case: CaseSeed::default(),
        slack_grace_s: 0.0,
    }
    .run()
}
