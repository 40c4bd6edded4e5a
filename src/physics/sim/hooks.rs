//! The two things a run asks its caller: the sensor errors the controller sees, and whether to
//! go on.

use crate::physics::control::MeasurementError;

/// Where the sensor errors the controller sees come from. The held error changes only at
/// [`Sensor::next_update_s`], which is a time event of the run.
pub trait Sensor {
    /// Time of the next change of the held measurement error (infinite if none).
    fn next_update_s(&self) -> f64;
    /// Called at [`Sensor::next_update_s`]: the error held from now on.
    fn update(&mut self) -> MeasurementError;
}

/// A sensor that reports the truth.
#[derive(Debug, Clone, Copy, Default)]
pub struct PerfectSensor;

impl Sensor for PerfectSensor {
    fn next_update_s(&self) -> f64 {
        f64::INFINITY
    }
    fn update(&mut self) -> MeasurementError {
        MeasurementError::default()
    }
}

/// Asked every [`WATCH_EVERY_STEPS`] steps whether to give up: the caller's wall-clock budget,
/// an interruption. The core reads no clock itself.
pub trait Watchdog {
    /// `Some(reason)` stops the run with `SimError::Stopped`.
    fn check(&self) -> Option<String>;
}

/// Never stops a run.
#[derive(Debug, Clone, Copy, Default)]
pub struct Unwatched;

impl Watchdog for Unwatched {
    fn check(&self) -> Option<String> {
        None
    }
}

/// Steps between two [`Watchdog::check`]s (a nominal deployment takes about 2,000).
pub const WATCH_EVERY_STEPS: u32 = 64;
