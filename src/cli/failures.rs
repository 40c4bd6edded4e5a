//! `tethermc failures`: the failed cases of a campaign (an error, or any flag raised), worst
//! first, with their flags, the inputs that stand out and the trace path when one exists.
//!
//! Worst first as `campaign::failures_worst_first` orders them (the order in which the
//! campaign chose the failures it traced): error rows, then the most flags raised, then the
//! longest slack, then the largest `residual_accel_rms_g`, then the lowest case id.

use super::table;
use polars::prelude::*;
use serde_json::json;
use std::path::{Path, PathBuf};
use tethermc::campaign::margins::Margins;
use tethermc::campaign::runner::find_trace;
use tethermc::campaign::Flags;
use tethermc::campaign::{failed_expr, failures_worst_first, open_tables};

/// How many inputs a case shows as standing out.
const STANDOUT_INPUTS: usize = 3;
const RANK_METRIC: &str = "residual_accel_rms_g";

#[derive(Debug, clap::Args)]
pub struct FailuresArgs {
    /// The campaign directory (cases.parquet, traces/)
    dir: PathBuf,
    /// Shows at most N cases (N >= 1)
    #[arg(long, value_name = "N", default_value_t = 20,
          value_parser = clap::value_parser!(u32).range(1..))]
    limit: u32,
    /// How to print them
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Format {
    Table,
    /// One JSON array of {case_id, status, error, flags, margins (of the flags raised),
    /// slack_time_1_s, slack_time_2_s, residual_accel_rms_g, inputs, trace}
    Json,
}

/// The slack time columns of `cases` that the list shows.
const SLACK_TIME_COLUMNS: [&str; 2] = ["slack_time_1_s", "slack_time_2_s"];

/// An input of a case, in units of the input's spread over the campaign.
struct Standout {
    name: String,
    value: f64,
    z: f64,
}

/// One failed case.
struct Failure {
    case_id: u64,
    status: String,
    error: Option<String>,
    /// The names of the flags raised.
    flags: Vec<&'static str>,
    /// The margins of those flags that have one (a table of an earlier tethermc has none).
    margins: serde_json::Map<String, serde_json::Value>,
    /// Each tether's slack time, as in `cases` (null for a case that did not run).
    slack_s: [Option<f64>; 2],
    rank_metric: Option<f64>,
    standouts: Vec<Standout>,
    trace: Option<PathBuf>,
}

pub fn run(args: &FailuresArgs) -> anyhow::Result<()> {
    super::warn_if_partial(&args.dir);
    let tables = open_tables(&args.dir)?;

    // One pass for the counts and the mean and spread of each input, one for the worst cases.
    let mut totals = vec![len().alias("cases"), failed_expr().sum().alias("failed")];
    for name in &tables.inputs {
        totals.push(col(name).mean().alias(format!("{name}\u{1f}mean")));
        totals.push(col(name).std(1).alias(format!("{name}\u{1f}std")));
    }
    let totals = tables.cases.clone().select(totals).collect()?;
    let scalar = |name: &str| -> PolarsResult<Option<f64>> {
        Ok(totals.column(name)?.cast(&DataType::Float64)?.f64()?.get(0))
    };
    let spread: Vec<(Option<f64>, Option<f64>)> = tables
        .inputs
        .iter()
        .map(|n| {
            Ok((
                scalar(&format!("{n}\u{1f}mean"))?,
                scalar(&format!("{n}\u{1f}std"))?,
            ))
        })
        .collect::<PolarsResult<_>>()?;

    let worst = failures_worst_first(tables.cases.clone())
        .limit(args.limit)
        .collect()?;

    let failures = failures(&worst, &tables.inputs, &spread, &args.dir)?;
    let cases = scalar("cases")?.unwrap_or(0.0);
    let failed = scalar("failed")?.unwrap_or(0.0);
    match args.format {
        Format::Json => println!("{}", to_json(&failures)),
        Format::Table if failures.is_empty() => println!("no failed cases among {cases}"),
        Format::Table => {
            println!(
                "{failed} of {cases} cases failed; the worst {} (errors, then most flags, then \
                 longest slack, then largest {RANK_METRIC}):",
                failures.len()
            );
            print!("{}", to_table(&failures));
        }
    }
    Ok(())
}

/// The failures of the rows of `worst`, with the inputs farthest from their campaign mean in
/// standard deviations (inputs without spread never stand out).
fn failures(
    worst: &DataFrame,
    inputs: &[String],
    spread: &[(Option<f64>, Option<f64>)],
    dir: &Path,
) -> PolarsResult<Vec<Failure>> {
    let floats = |name: &str| -> PolarsResult<Vec<Option<f64>>> {
        Ok(worst.column(name)?.f64()?.iter().collect())
    };
    let strings = |name: &str| -> PolarsResult<Vec<Option<String>>> {
        Ok(worst
            .column(name)?
            .str()?
            .iter()
            .map(|s| s.map(str::to_string))
            .collect())
    };
    let case_ids: Vec<u64> = worst.column("case_id")?.u64()?.iter().flatten().collect();
    let status = strings("status")?;
    let error = strings("error")?;
    let rank_metric = floats(RANK_METRIC)?;
    let slack = [
        floats(SLACK_TIME_COLUMNS[0])?,
        floats(SLACK_TIME_COLUMNS[1])?,
    ];
    let flags: Vec<Vec<Option<bool>>> = Flags::NAMES
        .iter()
        .map(|f| Ok(worst.column(f)?.bool()?.iter().collect()))
        .collect::<PolarsResult<_>>()?;
    let margins: Vec<Option<Vec<Option<f64>>>> = Margins::NAMES
        .iter()
        .map(|n| Some(worst.column(n).ok()?.f64().ok()?.iter().collect()))
        .collect();
    let input_values: Vec<Vec<Option<f64>>> = inputs
        .iter()
        .map(|n| floats(n))
        .collect::<PolarsResult<_>>()?;

    Ok((0..worst.height())
        .map(|i| {
            let mut standouts: Vec<Standout> = inputs
                .iter()
                .zip(spread)
                .zip(&input_values)
                .filter_map(|((name, &(mean, std)), values)| {
                    let (value, mean, std) = (values[i]?, mean?, std?);
                    (std > 0.0).then(|| Standout {
                        name: name.clone(),
                        value,
                        z: (value - mean) / std,
                    })
                })
                .collect();
            standouts.sort_by(|a, b| b.z.abs().total_cmp(&a.z.abs()));
            standouts.truncate(STANDOUT_INPUTS);
            let raised: Vec<&'static str> = Flags::NAMES
                .iter()
                .zip(&flags)
                .filter(|(_, raised)| raised[i] == Some(true))
                .map(|(name, _)| *name)
                .collect();
            let margins = margins_of(&raised, &margins, i);
            Failure {
                case_id: case_ids[i],
                status: status[i].clone().unwrap_or_default(),
                error: error[i].clone(),
                flags: raised,
                margins,
                slack_s: [slack[0][i], slack[1][i]],
                rank_metric: rank_metric[i],
                standouts,
                trace: find_trace(dir, case_ids[i]),
            }
        })
        .collect())
}

/// The margins of case `i` (row `i` of each margin's column, `None` for a column the table
/// does not have) of the flags `raised`, by name.
fn margins_of(
    raised: &[&str],
    margins: &[Option<Vec<Option<f64>>>],
    i: usize,
) -> serde_json::Map<String, serde_json::Value> {
    Margins::NAMES
        .iter()
        .zip(margins)
        .filter(|(n, _)| raised.iter().any(|f| Margins::of_flag(f) == Some(**n)))
        .filter_map(|(n, values)| Some(((*n).to_string(), json!(values.as_ref()?[i]?))))
        .collect()
}

/// Four significant digits, scientific notation below 1e-3 and from 1e6.
fn short(v: f64) -> String {
    table::significant(v, 4)
}

fn to_table(failures: &[Failure]) -> String {
    let mut rows = vec![[
        "case",
        "status",
        "flags / error",
        SLACK_TIME_COLUMNS[0],
        SLACK_TIME_COLUMNS[1],
        RANK_METRIC,
        "inputs that stand out",
        "trace",
    ]
    .map(String::from)
    .to_vec()];
    for f in failures {
        let what = match &f.error {
            Some(e) => e.clone(),
            None => f
                .flags
                .iter()
                .map(|n| n.trim_start_matches("flag_"))
                .collect::<Vec<_>>()
                .join(","),
        };
        let standouts: Vec<String> = f
            .standouts
            .iter()
            .map(|s| format!("{}={} (z={:+.1})", s.name, short(s.value), s.z))
            .collect();
        rows.push(vec![
            f.case_id.to_string(),
            f.status.clone(),
            what,
            f.slack_s[0].map_or("-".into(), short),
            f.slack_s[1].map_or("-".into(), short),
            f.rank_metric.map_or("-".into(), short),
            standouts.join("  "),
            f.trace
                .as_ref()
                .map_or("-".into(), |p| p.display().to_string()),
        ]);
    }
    table::aligned(&rows, &[true, false, false, true, true, true, false, false])
}

fn to_json(failures: &[Failure]) -> serde_json::Value {
    failures
        .iter()
        .map(|f| {
            json!({
                "case_id": f.case_id,
                "status": f.status,
                "error": f.error,
                "flags": f.flags,
                "margins": f.margins,
                SLACK_TIME_COLUMNS[0]: f.slack_s[0],
                SLACK_TIME_COLUMNS[1]: f.slack_s[1],
                RANK_METRIC: f.rank_metric,
                "inputs": f.standouts.iter().map(|s| json!({
                    "name": s.name, "value": s.value, "z": s.z,
                })).collect::<Vec<_>>(),
                "trace": f.trace,
            })
        })
        .collect()
}
