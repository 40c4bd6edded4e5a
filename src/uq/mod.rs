//! Uncertainty quantification, pure mathematics: no I/O, nothing of the campaign.
//! [`sobol`] is the Sobol' sequence, [`sensitivity`] the Saltelli design and Sobol' indices,
//! [`ishigami`] their check on a function whose indices are known exactly.

pub mod ishigami;
pub mod sensitivity;
pub mod sobol;
