//! `sensitivity.parquet`: the Sobol' indices of a `[sensitivity]` campaign, one row per metric
//! and varied input, from the Saltelli design's complete base rows ([`crate::uq::sensitivity`]).
//!
//! Columns: `metric`, `input` (String), `first_order`, `first_order_low`, `first_order_high`,
//! `total`, `total_low`, `total_high` (Float64; the bounds are the 95 % bootstrap interval),
//! `variance` (Float64, of the metric over A and B), `complete_rows`, `incomplete_rows`
//! (UInt64: base rows used, and left out for an output missing in one of their runs). The
//! indices are null when fewer than two rows are complete or the metric does not vary.

use super::parquet::{scan, write_parquet, FileRole};
use crate::campaign::error::{polars_at, TableError};
use crate::campaign::spec::Campaign;
use crate::uq::sensitivity::{indices, Indices, SaltelliDesign};
use polars::prelude::*;
use std::path::Path;

/// XORed into the campaign seed for the bootstrap of metric k (stream-free: seed ^ salt ^ k;
/// "bootsobl" in ASCII).
pub const BOOTSTRAP_SEED_SALT: u64 = 0x626f_6f74_736f_626c;

/// The indices of one metric and how many base rows they come from.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricIndices {
    pub metric: String,
    pub complete_rows: u64,
    pub incomplete_rows: u64,
    /// `None` when fewer than two rows are complete or the metric does not vary.
    pub indices: Option<Indices>,
}

/// The Sobol' indices of each of the campaign's metrics from its `cases` table.
pub fn sensitivity_of(
    c: &Campaign,
    design: &SaltelliDesign,
    cases: &Path,
) -> Result<Vec<MetricIndices>, TableError> {
    let metrics = &c
        .sensitivity
        .as_ref()
        .expect("a [sensitivity] campaign")
        .metrics;
    let (lf, _) = scan(cases, false)?;
    let mut select = vec![col("case_id")];
    select.extend(
        metrics
            .iter()
            .map(|m| col(m.as_str()).cast(DataType::Float64)),
    );
    let df = lf.select(select).collect().map_err(polars_at(cases))?;
    let ids: Vec<u64> = df
        .column("case_id")
        .and_then(|c| Ok(c.u64()?.into_no_null_iter().collect()))
        .map_err(polars_at(cases))?;
    metrics
        .iter()
        .enumerate()
        .map(|(k, metric)| {
            let ys: Vec<Option<f64>> = df
                .column(metric)
                .and_then(|c| Ok(c.f64()?.iter().collect()))
                .map_err(polars_at(cases))?;
            let rows = design.complete_rows(ids.iter().copied().zip(ys));
            Ok(MetricIndices {
                metric: metric.clone(),
                complete_rows: rows.rows.len() as u64,
                incomplete_rows: rows.incomplete,
                indices: indices(&rows.rows, c.seed ^ BOOTSTRAP_SEED_SALT ^ k as u64),
            })
        })
        .collect()
}

/// The table of `results` over the `inputs` of the design.
pub fn sensitivity_frame(results: &[MetricIndices], inputs: &[String]) -> PolarsResult<DataFrame> {
    let mut metric = Vec::new();
    let mut input = Vec::new();
    let mut numbers: [Vec<Option<f64>>; 7] = Default::default();
    let (mut complete, mut incomplete) = (Vec::new(), Vec::new());
    for r in results {
        for (i, name) in inputs.iter().enumerate() {
            metric.push(r.metric.clone());
            input.push(name.clone());
            let ix = r.indices.as_ref();
            let at = ix.map(|ix| ix.inputs[i]);
            let values = [
                at.map(|a| a.first_order.estimate),
                at.map(|a| a.first_order.low),
                at.map(|a| a.first_order.high),
                at.map(|a| a.total.estimate),
                at.map(|a| a.total.low),
                at.map(|a| a.total.high),
                ix.map(|ix| ix.variance),
            ];
            for (column, v) in numbers.iter_mut().zip(values) {
                column.push(v);
            }
            complete.push(r.complete_rows);
            incomplete.push(r.incomplete_rows);
        }
    }
    let mut columns = vec![
        Column::new("metric".into(), metric),
        Column::new("input".into(), input),
    ];
    for (name, values) in NUMBER_COLUMNS.iter().zip(numbers) {
        columns.push(Column::new((*name).into(), values));
    }
    columns.push(Column::new("complete_rows".into(), complete));
    columns.push(Column::new("incomplete_rows".into(), incomplete));
    DataFrame::new(inputs.len() * results.len(), columns)
}

/// The Float64 columns of the table, in order.
pub const NUMBER_COLUMNS: [&str; 7] = [
    "first_order",
    "first_order_low",
    "first_order_high",
    "total",
    "total_low",
    "total_high",
    "variance",
];

/// Computes the indices of `c` from `cases` and writes them to `out` with `metadata`.
pub fn write_sensitivity(
    c: &Campaign,
    cases: &Path,
    out: &Path,
    metadata: &[(String, String)],
) -> Result<(), TableError> {
    let whole = c.saltelli_design().expect("a [sensitivity] campaign");
    // A design run in part (`--cases`): the base rows whose runs are all among the cases.
    let design = SaltelliDesign {
        base_samples: c.complete_base_rows().unwrap_or(0),
        ..whole
    };
    let results = sensitivity_of(c, &design, cases)?;
    let df = sensitivity_frame(&results, &c.sensitivity_inputs()).map_err(polars_at(out))?;
    write_parquet(&df, out, metadata, FileRole::Table)
}

/// One row of `sensitivity.parquet`.
#[derive(Debug, Clone, PartialEq)]
pub struct SensitivityRow {
    pub metric: String,
    pub input: String,
    /// The [`NUMBER_COLUMNS`], in order (null: no estimate).
    pub numbers: [Option<f64>; 7],
    pub complete_rows: u64,
    pub incomplete_rows: u64,
}

/// The rows of the `sensitivity.parquet` at `path`.
pub fn read_sensitivity(path: &Path) -> Result<Vec<SensitivityRow>, TableError> {
    let (lf, _) = scan(path, false)?;
    let df = lf.collect().map_err(polars_at(path))?;
    let read = || -> PolarsResult<Vec<SensitivityRow>> {
        let text = |name: &str| -> PolarsResult<Vec<String>> {
            let c = df.column(name)?.str()?;
            Ok(c.iter()
                .map(|s| s.unwrap_or_default().to_string())
                .collect())
        };
        let whole = |name: &str| -> PolarsResult<Vec<u64>> {
            Ok(df.column(name)?.u64()?.into_no_null_iter().collect())
        };
        let mut numbers = Vec::new();
        for name in NUMBER_COLUMNS {
            numbers.push(df.column(name)?.f64()?.iter().collect::<Vec<_>>());
        }
        let (metric, input) = (text("metric")?, text("input")?);
        let (complete, incomplete) = (whole("complete_rows")?, whole("incomplete_rows")?);
        Ok((0..df.height())
            .map(|r| SensitivityRow {
                metric: metric[r].clone(),
                input: input[r].clone(),
                numbers: std::array::from_fn(|k| numbers[k][r]),
                complete_rows: complete[r],
                incomplete_rows: incomplete[r],
            })
            .collect())
    };
    read().map_err(polars_at(path))
}
