//! tethermc: dispersion campaigns for the three-mass tethered micro-g laboratory.
//! [`physics`] is the model and its integrator (no I/O); [`trace`] writes a run's history;
//! [`report`] turns campaigns and the nominal runs into figures and pages; `suggest` guesses
//! what a mistyped name means; [`error_kind`] sorts every error by whose it is to fix; [`uq`]
//! estimates probabilities (subset simulation) with no model of its own.

pub mod campaign;
pub mod error_kind;
pub mod physics;
pub mod report;
mod suggest;
pub mod trace;
pub mod uq;
