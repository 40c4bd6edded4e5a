//! The tables on disk: their frames and columns ([`schema`]), the Parquet writer, scans and
//! joins ([`parquet`]), the crash-safe part files of a running campaign ([`parts`]) and the
//! ledger that vouches for them ([`ledger`]), and the summary statistics ([`summary`]).

pub mod ledger;
pub mod parquet;
pub mod parts;
pub mod schema;
pub mod summary;
