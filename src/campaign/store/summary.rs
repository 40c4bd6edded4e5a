//! `summary.parquet`: the statistics of every input and metric, and the proportion of each
//! flag and status with its 95 % Wilson interval.

use super::parquet::{scan, write_parquet, FileRole};
use super::schema::input_names;
use crate::campaign::case::{Flags, Status};
use crate::campaign::error::{polars_at, TableError};
use crate::physics::metrics::Metrics;
use polars::prelude::*;
use std::path::Path;

pub use crate::uq::estimate::{wilson_interval, WILSON_Z_95};

/// A statistic of the summary's input and metric rows.
#[derive(Clone, Copy)]
enum Stat {
    Mean,
    /// Sample standard deviation (ddof = 1).
    Std,
    Min,
    /// Linear interpolation between the closest ranks.
    Quantile(f64),
    Max,
}

impl Stat {
    fn of(self, column: &str) -> Expr {
        let c = col(column);
        match self {
            Stat::Mean => c.mean(),
            Stat::Std => c.std(1),
            Stat::Min => c.min(),
            Stat::Quantile(q) => c.quantile(lit(q), QuantileMethod::Linear),
            Stat::Max => c.max(),
        }
    }
}

/// The statistics columns of the summary, in order.
const STATS: [(&str, Stat); 9] = [
    ("mean", Stat::Mean),
    ("std", Stat::Std),
    ("min", Stat::Min),
    ("p01", Stat::Quantile(0.01)),
    ("p05", Stat::Quantile(0.05)),
    ("p50", Stat::Quantile(0.5)),
    ("p95", Stat::Quantile(0.95)),
    ("p99", Stat::Quantile(0.99)),
    ("max", Stat::Max),
];

/// The rows of `summary.parquet`, column by column.
#[derive(Default)]
struct SummaryRows {
    kind: Vec<&'static str>,
    name: Vec<String>,
    count: Vec<u64>,
    stats: Vec<[Option<f64>; STATS.len()]>,
    failures: Vec<Option<u64>>,
    /// (successes, trials) of the row's proportion.
    proportion: Vec<Option<(u64, u64)>>,
}

impl SummaryRows {
    fn push(
        &mut self,
        kind: &'static str,
        name: &str,
        count: u64,
        stats: [Option<f64>; STATS.len()],
        failures: Option<u64>,
        proportion: Option<(u64, u64)>,
    ) {
        self.kind.push(kind);
        self.name.push(name.to_string());
        self.count.push(count);
        self.stats.push(stats);
        self.failures.push(failures);
        self.proportion.push(proportion);
    }

    fn into_frame(self) -> PolarsResult<DataFrame> {
        let height = self.kind.len();
        let mut columns = vec![
            Column::new("kind".into(), self.kind),
            Column::new("name".into(), self.name),
            Column::new("count".into(), self.count),
        ];
        for (i, (stat, _)) in STATS.iter().enumerate() {
            let values: Vec<Option<f64>> = self.stats.iter().map(|s| s[i]).collect();
            columns.push(Column::new((*stat).into(), values));
        }
        columns.push(Column::new("failures".into(), self.failures));
        let probability: Vec<Option<f64>> = self
            .proportion
            .iter()
            .map(|p| p.filter(|&(_, n)| n > 0).map(|(k, n)| k as f64 / n as f64))
            .collect();
        let wilson: Vec<Option<(f64, f64)>> = self
            .proportion
            .iter()
            .map(|p| p.and_then(|(k, n)| wilson_interval(k, n)))
            .collect();
        columns.push(Column::new("probability".into(), probability));
        let low: Vec<Option<f64>> = wilson.iter().map(|w| w.map(|w| w.0)).collect();
        let high: Vec<Option<f64>> = wilson.iter().map(|w| w.map(|w| w.1)).collect();
        columns.push(Column::new("wilson_low".into(), low));
        columns.push(Column::new("wilson_high".into(), high));
        DataFrame::new(height, columns)
    }
}

/// The summary of a `cases` table, in one pass over it. Rows, in order:
/// - kind `input` (each input) and `metric` (each metric): `count` non-null values and
///   [`STATS`];
/// - kind `flag` (each flag, then `failed`): `count` cases evaluated (status ok), `failures`
///   the cases where it is raised, `probability` = failures / count and its Wilson interval;
/// - kind `status` (each status): `count` cases with it, `probability` = count / all cases and
///   its Wilson interval.
pub(crate) fn summarize(cases: LazyFrame, inputs: &[String]) -> PolarsResult<DataFrame> {
    // The aliases of the one-row aggregate: column, unit separator, statistic.
    let key = |name: &str, stat: &str| format!("{name}\u{1f}{stat}");
    let values: Vec<(&'static str, &str)> = inputs
        .iter()
        .map(|n| ("input", n.as_str()))
        .chain(Metrics::NAMES.iter().map(|n| ("metric", *n)))
        .collect();
    let flags: Vec<&str> = Flags::NAMES.iter().copied().chain(["failed"]).collect();

    // One column at a time: the quantiles hold a whole column, not the whole table.
    let mut exprs = vec![len().alias("\u{1f}cases")];
    for &name in &flags {
        exprs.push(col(name).count().alias(key(name, "count")));
        exprs.push(col(name).sum().alias(key(name, "failures")));
    }
    for s in Status::ALL {
        let e = col("status").eq(lit(s.name())).sum();
        exprs.push(e.alias(key(s.name(), "status")));
    }
    let mut one = cases.clone().select(exprs).collect()?;
    for &(_, name) in &values {
        let mut exprs = vec![col(name).count().alias(key(name, "count"))];
        for (stat, s) in STATS {
            exprs.push(s.of(name).alias(key(name, stat)));
        }
        // The column in case order and in one piece: its sums (mean, std) then do not depend
        // on how the rows were split into files and row groups (shards before a merge).
        let mut column = cases
            .clone()
            .select([col("case_id"), col(name)])
            .sort(["case_id"], SortMultipleOptions::default())
            .collect()?;
        column.rechunk_mut();
        let stats = column.lazy().select(exprs).collect()?;
        one.hstack_mut(stats.columns())?;
    }
    let get = |k: &str| -> PolarsResult<Option<f64>> {
        let c = one.column(k)?.cast(&DataType::Float64)?;
        Ok(c.f64()?.get(0))
    };
    let get_count = |k: &str| -> PolarsResult<u64> { Ok(get(k)?.unwrap_or(0.0) as u64) };

    let mut rows = SummaryRows::default();
    for (kind, name) in values {
        let mut stats = [None; STATS.len()];
        for (s, (stat, _)) in stats.iter_mut().zip(STATS) {
            *s = get(&key(name, stat))?;
        }
        rows.push(
            kind,
            name,
            get_count(&key(name, "count"))?,
            stats,
            None,
            None,
        );
    }
    for name in flags {
        let count = get_count(&key(name, "count"))?;
        let failures = get_count(&key(name, "failures"))?;
        let stats = [None; STATS.len()];
        rows.push(
            "flag",
            name,
            count,
            stats,
            Some(failures),
            Some((failures, count)),
        );
    }
    let cases = get_count("\u{1f}cases")?;
    for s in Status::ALL {
        let count = get_count(&key(s.name(), "status"))?;
        let stats = [None; STATS.len()];
        rows.push("status", s.name(), count, stats, None, Some((count, cases)));
    }
    rows.into_frame()
}

/// Reads `cases` (lazily, one pass), writes its summary to `summary` with `metadata` and
/// returns it. See [`summarize`] for the rows; columns: `kind`, `name`, `count` (UInt64),
/// `mean`, `std`, `min`, `p01`, `p05`, `p50`, `p95`, `p99`, `max` (Float64), `failures`
/// (UInt64), `probability`, `wilson_low`, `wilson_high` (Float64), null where not applicable.
pub fn write_summary(
    cases: &Path,
    summary: &Path,
    metadata: &[(String, String)],
) -> Result<DataFrame, TableError> {
    let (lf, schema) = scan(cases, false)?;
    let df = summarize(lf, &input_names(&schema)).map_err(polars_at(cases))?;
    write_parquet(&df, summary, metadata, FileRole::Table)?;
    Ok(df)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_matches_the_textbook_values() {
        for (k, n, low, high) in [(0, 10, 0.0, 0.2775), (5, 10, 0.2366, 0.7634)] {
            let (l, h) = wilson_interval(k, n).unwrap();
            assert!(
                (l - low).abs() < 5e-5 && (h - high).abs() < 5e-5,
                "{k}/{n}: [{l}, {h}]"
            );
        }
        let (l, h) = wilson_interval(10, 10).unwrap();
        assert!(
            (l - (1.0 - 0.2775)).abs() < 5e-5 && h == 1.0,
            "10/10: [{l}, {h}]"
        );
        assert_eq!(wilson_interval(0, 0), None);
    }
}
