//! Uncertainty quantification without a model: probability estimates and subset simulation.
//! Pure numerics, no I/O; the campaign layer supplies the model.

pub mod estimate;
pub mod normal;
pub mod problems;
pub mod subset;
