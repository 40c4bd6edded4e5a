//! Uncertainty quantification, pure mathematics: no I/O, nothing of the campaign.
//! [`sobol`] is the Sobol' sequence, [`sensitivity`] the Saltelli design and Sobol' indices.

pub mod sensitivity;
pub mod sobol;
