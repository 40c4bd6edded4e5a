//! The tables on disk: their frames and columns ([`schema`]), the Parquet writer, scans and
//! joins ([`parquet`]), the crash-safe part files of a running campaign ([`parts`]) and the
//! ledger that vouches for them ([`ledger`]), the summary statistics ([`summary`]) and the
//! Sobol' indices of a `[sensitivity]` campaign ([`sensitivity`]).

pub mod ledger;
pub mod parquet;
pub mod parts;
pub mod schema;
pub mod sensitivity;
pub mod summary;
