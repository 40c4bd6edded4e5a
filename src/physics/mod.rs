//! The physics core: model 2 of the paper, its control laws, an event-aware integrator and the
//! per-run metrics. No I/O and no global state; results leave through [`recorder::Recorder`].

pub mod accelerometer;
pub mod atmosphere;
pub mod constants;
pub mod control;
pub mod crawler;
pub mod disturbance;
pub mod dopri5;
pub mod drag;
pub mod dynamics;
pub mod gcontrol;
pub mod geometry;
pub mod integrator;
pub mod metrics;
pub mod microg;
pub mod model1;
mod nominal;
pub mod orbit;
mod param_spec;
mod param_table;
pub mod params;
pub mod recorder;
pub mod scenario;
pub mod sim;
pub mod step_control;
pub mod stepping;
mod tableau;
pub mod transmissibility;
