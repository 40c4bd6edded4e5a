//! Shared by the validation tests: runs with the reels locked at the station-keeping lengths
//! from a given state.

use tethermc::physics::control::{ControlState, Phase};
use tethermc::physics::dynamics::Mode;
use tethermc::physics::geometry::State;
use tethermc::physics::params::{Params, Scenario};
use tethermc::physics::recorder::Recorder;
use tethermc::physics::scenario::InitialCondition;
use tethermc::physics::sim::{CaseSeed, Initial, PerfectSensor, SimOptions, Simulation, Unwatched};

/// Reels locked at the station-keeping lengths, dampers as given.
pub fn fixed_mode(slack: [bool; 2]) -> Mode {
    Mode {
        control: ControlState::new(Phase::Fixed),
        slack,
        thrusting: false,
    }
}

/// The station-keeping options with this duration and tolerance.
pub fn opts(duration_s: f64, rtol: f64) -> SimOptions {
    SimOptions {
        duration_s,
        rtol,
        ..SimOptions::for_scenario(Scenario::Stationkeeping)
    }
}

/// Runs from `y` with the reels locked and the tethers `slack` as given; the final state.
pub fn run_fixed(
    p: &Params,
    y: State,
    slack: [bool; 2],
    o: &SimOptions,
    rec: &mut dyn Recorder,
) -> State {
    let ic = InitialCondition {
        t_s: 0.0,
        y,
        mode: fixed_mode(slack),
    };
    Simulation {
        params: p,
        initial: Initial::Condition(Box::new(ic)),
        options: *o,
        sensor: &mut PerfectSensor,
        recorder: rec,
        watchdog: &Unwatched,
        case: CaseSeed::default(),
        slack_grace_s: 0.0,
    }
    .run()
    .unwrap()
    .final_state
}
