//! tethermc: dispersion campaigns for the three-mass tethered micro-g laboratory.
//! [`physics`] is the model and its integrator (no I/O); [`trace`] writes a run's history.

pub mod campaign;
pub mod physics;
pub mod trace;
