//! tethermc: dispersion campaigns for the three-mass tethered micro-g laboratory.
//! [`physics`] is the model and its integrator (no I/O); [`trace`] writes a run's history;
//! [`report`] turns campaigns and the nominal runs into figures and pages; `suggest` guesses
//! what a mistyped name means; [`error_kind`] sorts every error by whose it is to fix; [`uq`]
//! is pure mathematics: probability estimates and subset simulation, Sobol' points and indices.

pub mod campaign;
pub mod error_kind;
pub mod physics;
pub mod report;
mod suggest;
pub mod trace;
pub mod uq;
