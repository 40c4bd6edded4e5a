//! Uncertainty quantification, pure mathematics: no I/O, nothing of the campaign (which
//! supplies the model). [`normal`] is the standard normal distribution, [`estimate`] a
//! probability with its uncertainty, [`subset`] subset simulation and [`problems`] its checks
//! on limit states whose probability is known exactly; [`sobol`] is the Sobol' sequence,
//! [`sensitivity`] the Saltelli design and Sobol' indices, [`ishigami`] their check on a
//! function whose indices are known exactly.

pub mod estimate;
pub mod ishigami;
pub mod normal;
pub mod problems;
pub mod sensitivity;
pub mod sobol;
pub mod subset;
