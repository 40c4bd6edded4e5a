//! Saltelli designs and Sobol' indices.
