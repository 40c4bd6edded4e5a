//! A case's row: how it ended ([`Status`]), its failure flags ([`Flags`]) and the whole row
//! of `cases.parquet` ([`CaseRow`]).

use super::margins::Margins;
use crate::physics::metrics::Metrics;

/// How a case ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// The simulation ran to the end; metrics and flags are set.
    Ok,
    /// It diverged, produced NaN or panicked; `error` says why.
    Error,
    /// It exhausted its budget of RHS evaluations or wall-clock seconds; `error` says which.
    Timeout,
    /// Its sampled inputs are physically impossible (a non-positive mass or length, tethers too
    /// long for the orbit, no equilibrium, ...), so it was not run; `error` says why.
    Rejected,
}

impl Status {
    /// Every status, in the order of the summary's rows.
    pub const ALL: [Status; 4] = [Status::Ok, Status::Error, Status::Timeout, Status::Rejected];

    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Error => "error",
            Status::Timeout => "timeout",
            Status::Rejected => "rejected",
        }
    }
}

/// Failure flags of one case (thresholds from the campaign's `[criteria]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct Flags {
    pub flag_slack: bool,
    pub flag_overtension: bool,
    pub flag_libration: bool,
    pub flag_unsettled: bool,
    pub flag_microg: bool,
    /// The crawler's flags (false without it): a change of target never reached within 1 %,
    /// a slack onset while crawling, a trim that had not converged at the end.
    pub flag_g_target: bool,
    pub flag_crawl_slack: bool,
    pub flag_trim: bool,
}

impl Flags {
    /// Column names, in order; `failed` follows them in the tables.
    pub const NAMES: [&'static str; 8] = [
        "flag_slack",
        "flag_overtension",
        "flag_libration",
        "flag_unsettled",
        "flag_microg",
        "flag_g_target",
        "flag_crawl_slack",
        "flag_trim",
    ];

    pub fn values(&self) -> [bool; 8] {
        [
            self.flag_slack,
            self.flag_overtension,
            self.flag_libration,
            self.flag_unsettled,
            self.flag_microg,
            self.flag_g_target,
            self.flag_crawl_slack,
            self.flag_trim,
        ]
    }

    /// The names of the flags raised, without their `flag_` ("slack, microg"), or "none".
    pub fn raised(&self) -> String {
        let names: Vec<&str> = Flags::NAMES
            .iter()
            .zip(self.values())
            .filter(|(_, on)| *on)
            .map(|(n, _)| n.trim_start_matches("flag_"))
            .collect();
        if names.is_empty() {
            "none".to_string()
        } else {
            names.join(", ")
        }
    }

    /// Any flag raised.
    pub fn failed(&self) -> bool {
        self.values().iter().any(|&f| f)
    }
}

/// One row of `cases.parquet`.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseRow {
    pub case_id: u64,
    /// Sampled inputs, in the order of `Campaign::input_names()`.
    pub inputs: Vec<f64>,
    /// `None` when the case errored.
    pub metrics: Option<Metrics>,
    /// The flags' margins; `None` when the case errored.
    pub margins: Option<Margins>,
    pub flags: Flags,
    pub status: Status,
    pub error: Option<String>,
    /// Wall time of the case (the only column that differs between identical runs).
    pub wall_ms: f64,
    /// Where the case sits in a subset simulation (`None` for other samplings).
    pub chain: Option<ChainStep>,
}

/// A subset simulation's columns of a row: the case's place and its limit-state value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainStep {
    pub level: u32,
    /// `None` on level 0 (independent draws).
    pub chain: Option<u64>,
    pub step: u64,
    /// g = min over `[reliability]`'s margins of margin / scale; NaN (null) when the case did
    /// not run to the end, which counts as failing.
    pub limit_state: f64,
}

impl ChainStep {
    /// The columns after `wall_ms` in a subset simulation's `cases`.
    pub const NAMES: [&'static str; 4] = ["level", "chain", "step", "limit_state"];
}

impl CaseRow {
    /// Failed: any flag raised, or the case did not run to the end.
    pub fn failed(&self) -> bool {
        self.status != Status::Ok || self.flags.failed()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raised_flags_read_by_name() {
        let none = Flags::default();
        assert_eq!(none.raised(), "none");
        let two = Flags {
            flag_slack: true,
            flag_microg: true,
            ..none
        };
        assert_eq!(two.raised(), "slack, microg");
        let crawler = Flags {
            flag_g_target: true,
            flag_trim: true,
            ..none
        };
        assert_eq!(crawler.raised(), "g_target, trim");
        assert!(crawler.failed() && !none.failed());
    }
}
