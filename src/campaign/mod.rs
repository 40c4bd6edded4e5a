//! Dispersion campaigns: a campaign file ([`spec`]) says what to perturb and how
//! ([`dist`], [`sampling`], [`noise`]); [`runner`] runs the cases in parallel, or one
//! [`shard`] of them, and streams one row per case ([`case`]) into crash-safe part files that
//! become the Parquet tables ([`store`]), which queries read ([`query`], [`query_check`]);
//! [`merge`] joins the shards; [`flags`] turns each case's metrics into failure flags;
//! [`replay`] re-runs one case; [`guard`] checks a file the user names before it is written.
//! Depends on [`crate::physics`], never the reverse.
//!
//! The storage layer runs one way, bottom to top: [`layout`] (every name in a run directory and
//! the one atomic write), [`error`] (what went wrong, as data, and its kind), [`lock`],
//! [`manifest`] (the typed run state and manifest), [`store`] (schemas, Parquet, part files,
//! the summary), [`inspect`] (what a directory holds), then [`query`], [`runner`] and
//! [`merge`]. This file only declares the modules and re-exports what the rest of the crate
//! uses, so no module here depends on it.

mod case;
pub mod columns;
pub mod dist;
mod error;
pub mod flags;
pub mod guard;
mod inspect;
pub mod layout;
mod lock;
mod manifest;
pub mod margins;
pub mod merge;
pub mod noise;
mod query;
pub mod query_check;
pub mod reliability;
pub mod replay;
pub mod runner;
pub mod sampling;
pub mod shard;
pub mod spec;
pub mod store;
pub mod usage;

pub use self::case::{CaseRow, ChainStep, Flags, Status};
pub use self::error::{
    Changes, ErrorKind, ResumeRefusal, RunError, ShardsError, ShardsLeft, TableError,
};
pub use self::inspect::{unfinished_shards, Progress, RunRecord};
pub use self::lock::writer_of;
pub use self::manifest::{JsonError, Manifest, ManifestFigures, Mismatch, RunReport, RunState};
pub use self::merge::merge;
pub use self::query::{
    failed_expr, failures_worst_first, open_tables, query, Tables, SLACK_TIME_COLUMN,
};
pub use self::shard::Shard;

pub(crate) use self::query::hold;
