//! The campaign tables. `cases.parquet` holds one row per case, streamed to disk one row group
//! per [`CaseTableWriter::write`] call, so memory does not grow with the number of cases;
//! `summary.parquet` holds the statistics of every input, metric, flag and status
//! ([`write_summary`]). Both carry the caller's provenance (tool version, campaign, seed, ...)
//! in their Parquet key-value metadata. [`open_tables`] and [`query`] put polars SQL over them.
//!
//! `cases` columns, in order: `case_id` (UInt64), one Float64 per input, one Float64 per
//! metric ([`Metrics::NAMES`]), the Boolean flags ([`Flags::NAMES`]) and `failed`, then
//! `status`, `error` (String) and `wall_ms` (Float64). Metrics and flags are null for error
//! rows; NaN is written as null.

use super::ledger::FileDigest;
use super::outdir::{read_lock, ReadLock, READ_LOCK_FILE};
use super::query_check::{self, Refusal};
use super::shard::{finished_shards, shards_in};
use super::{CaseRow, Flags, Status};
use crate::physics::metrics::Metrics;
use crate::physics::recorder::Sample;
use crate::trace::{history_fields, HISTORY_FIELD_COUNT};
use polars::prelude::*;
use polars::sql::SQLContext;
use polars_parquet::write::{
    get_dtype_encoding, row_group_iter, schema_to_metadata_key, to_parquet_schema,
    CompressionOptions, Encoding, FileWriter, KeyValue, ParquetType,
    StatisticsOptions as ParquetStatistics, Version, WriteOptions,
};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

/// The campaign as resolved, written into a run directory before its first case: what
/// `replay`, `report`, `merge` and `--resume` read back.
pub const CAMPAIGN_FILE: &str = "campaign.toml";
pub const CASES_FILE: &str = "cases.parquet";
pub const SUMMARY_FILE: &str = "summary.parquet";
pub const SERIES_FILE: &str = "series.parquet";
/// Where a finished shard keeps its series: the part files as written, which `tethermc merge`
/// joins with the other shards' (a shard does not join them itself: that would write the
/// largest table twice).
pub const SHARD_SERIES_DIR: &str = "series";

/// z of the two-sided 95 % normal interval, Phi^-1(0.975).
pub const WILSON_Z_95: f64 = 1.959963984540054;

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

/// What went wrong, and where. The underlying error is the `source`, which `{:#}` prints
/// after the message.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    #[error("{}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}", path.display())]
    Polars { path: PathBuf, source: PolarsError },
    #[error("{}: {what} not found", path.display())]
    NotFound { path: PathBuf, what: &'static str },
    #[error("{} is a file, not a campaign directory", path.display())]
    NotADirectory { path: PathBuf },
    #[error("{}: {message}", path.display())]
    Corrupt { path: PathBuf, message: String },
    #[error(
        "{} holds an unfinished run that has no case done yet (of {total}): nothing to read; \
         continue it with `{}` (its campaign as resolved, or the file it was started from)",
        dir.display(),
        super::outdir::rerun_command(dir, true)
    )]
    Unfinished { dir: PathBuf, total: u64 },
    #[error(
        "{} holds a merge that did not finish (tables, but no manifest.json): run `{}` again",
        dir.display(),
        super::outdir::merge_command(dir)
    )]
    UnfinishedMerge { dir: PathBuf },
    #[error(
        "{} holds tables but no manifest.json, which a run writes last: a later run began to \
         replace them and stopped (or is replacing them now); run the campaign into it again \
         (`{}`)",
        dir.display(),
        super::outdir::rerun_command(dir, false)
    )]
    NoManifest { dir: PathBuf },
    #[error(
        "{} is a sharded run none of whose shards has finished, so it has no tables yet: {hint}",
        dir.display()
    )]
    NoShardFinished { dir: PathBuf, hint: String },
    #[error("SQL query `{sql}`: {message}")]
    Query {
        sql: String,
        /// What went wrong, in SQL's terms ([`sql_message`]), and why a table it names is
        /// missing.
        message: String,
    },
    #[error("SQL query `{sql}`: {refusal}")]
    Refused { sql: String, refusal: Refusal },
    #[error("SQL query `{sql}`: stopped after {seconds_s} s, its time budget")]
    TimedOut { sql: String, seconds_s: f64 },
}

impl TableError {
    /// The error is in what the user asked for (a missing directory or table, a bad query),
    /// not in carrying it out.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            TableError::NotFound { .. }
                | TableError::NotADirectory { .. }
                | TableError::Unfinished { .. }
                | TableError::UnfinishedMerge { .. }
                | TableError::NoManifest { .. }
                | TableError::NoShardFinished { .. }
                | TableError::Query { .. }
                | TableError::Refused { .. }
        )
    }
}

fn polars_at(path: &Path) -> impl FnOnce(PolarsError) -> TableError + '_ {
    move |source| TableError::Polars {
        path: path.to_path_buf(),
        source,
    }
}

fn io_at(path: &Path) -> impl FnOnce(std::io::Error) -> TableError + '_ {
    move |source| TableError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The `cases` rows of `rows` (see the module doc for the columns). Fails when a row does not
/// have one input per name.
pub fn case_frame(rows: &[CaseRow], input_names: &[String]) -> PolarsResult<DataFrame> {
    if let Some(r) = rows.iter().find(|r| r.inputs.len() != input_names.len()) {
        polars_bail!(ShapeMismatch: "case {} has {} inputs, the table has {} ({:?})",
            r.case_id, r.inputs.len(), input_names.len(), input_names);
    }
    let ok: Vec<bool> = rows.iter().map(|r| r.status == Status::Ok).collect();
    let metrics: Vec<Option<[Option<f64>; Metrics::NAMES.len()]>> = rows
        .iter()
        .zip(&ok)
        .map(|(r, &ok)| r.metrics.as_ref().filter(|_| ok).map(Metrics::values))
        .collect();
    let flags: Vec<Option<[bool; Flags::NAMES.len()]>> = rows
        .iter()
        .zip(&ok)
        .map(|(r, &ok)| ok.then(|| r.flags.values()))
        .collect();

    let mut columns = vec![Column::new(
        "case_id".into(),
        rows.iter().map(|r| r.case_id).collect::<Vec<u64>>(),
    )];
    for (i, name) in input_names.iter().enumerate() {
        columns.push(float_column(name, rows.iter().map(|r| Some(r.inputs[i]))));
    }
    for (j, name) in Metrics::NAMES.iter().enumerate() {
        let values = metrics.iter().map(|m| m.and_then(|m| m[j]));
        columns.push(if Metrics::COUNTS.contains(name) {
            // Counts below 2^53, exact in the f64 of `Metrics::values`.
            let counts: Vec<Option<u64>> = values.map(|v| v.map(|v| v as u64)).collect();
            Column::new((*name).into(), counts)
        } else {
            float_column(name, values)
        });
    }
    for (j, name) in Flags::NAMES.iter().enumerate() {
        let values: Vec<Option<bool>> = flags.iter().map(|f| f.map(|f| f[j])).collect();
        columns.push(Column::new((*name).into(), values));
    }
    let failed: Vec<Option<bool>> = rows
        .iter()
        .zip(&ok)
        .map(|(r, &ok)| ok.then(|| r.flags.failed()))
        .collect();
    columns.push(Column::new("failed".into(), failed));
    let status: Vec<&str> = rows.iter().map(|r| r.status.name()).collect();
    columns.push(Column::new("status".into(), status));
    let error: Vec<Option<&str>> = rows.iter().map(|r| r.error.as_deref()).collect();
    columns.push(Column::new("error".into(), error));
    columns.push(float_column(
        "wall_ms",
        rows.iter().map(|r| Some(r.wall_ms)),
    ));
    DataFrame::new(rows.len(), columns)
}

/// A Float64 column, NaN written as null.
fn float_column(name: &str, values: impl Iterator<Item = Option<f64>>) -> Column {
    let values: Vec<Option<f64>> = values.map(|v| v.filter(|x| !x.is_nan())).collect();
    Column::new(name.into(), values)
}

/// The input columns of a `cases` schema: those between `case_id` and the first metric.
pub fn input_names(cases: &Schema) -> Vec<String> {
    cases
        .iter_names()
        .skip(1)
        .take_while(|n| n.as_str() != Metrics::NAMES[0])
        .map(|n| n.to_string())
        .collect()
}

/// The `ARROW:schema` entry of a file of `schema`, with strings as Arrow's `large_string`.
/// Left to itself the polars writer declares its own `string_view`, which pyarrow reads but
/// cannot compare or sort (`pc.equal(t["status"], "ok")` has no kernel for it). The hint only
/// says which Arrow type readers build from the Parquet strings, which are the same either way.
fn arrow_schema_hint(schema: &Schema) -> KeyValue {
    schema_to_metadata_key(&schema.to_arrow(CompatLevel::oldest()))
}

/// What a Parquet file is for, which decides how it is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileRole {
    /// A table users read: LZ4 (a third of zstd's cost on the float columns, which hardly
    /// compress) and column statistics (min, max, null count) for readers that skip row groups.
    Table,
    /// A part file, which only the join into the final tables reads, whole: neither
    /// compression nor statistics (their min/max scan was the writer thread's largest cost).
    Part,
}

/// Rows per row group of [`write_parquet`] (polars' default).
const ROW_GROUP_ROWS: usize = 512 * 512;

/// Writes `df` to a new Parquet file with `metadata` as its key-value metadata, as `role` asks,
/// in row groups of [`ROW_GROUP_ROWS`].
pub fn write_parquet(
    df: &DataFrame,
    path: &Path,
    metadata: &[(String, String)],
    role: FileRole,
) -> Result<(), TableError> {
    let mut writer = FrameWriter::create(path, df.schema(), metadata, role)?;
    let mut offset = 0;
    while offset < df.height() {
        let mut group = df.slice(offset as i64, ROW_GROUP_ROWS);
        group.rechunk_mut();
        writer.write(&group)?;
        offset += ROW_GROUP_ROWS;
    }
    writer.finish()?;
    Ok(())
}

/// Streams frames of one schema to a Parquet file, one row group per [`write`](Self::write),
/// through polars-parquet's file writer with every column plain-encoded: polars' own writer
/// tries a dictionary on every column and first estimates each one's distinct values over all
/// its rows (a HyperLogLog pass), which for the float columns of the tables is a quarter of
/// a campaign's writing and ends in the plain encoding anyway.
pub struct FrameWriter {
    path: PathBuf,
    writer: FileWriter<BufWriter<File>>,
    fields: Vec<ParquetType>,
    encodings: Vec<Vec<Encoding>>,
    options: WriteOptions,
    key_values: Vec<KeyValue>,
    rows: u64,
}

impl FrameWriter {
    /// Creates (or truncates) `path`; `metadata` goes into the file's key-value metadata.
    pub fn create(
        path: &Path,
        schema: &Schema,
        metadata: &[(String, String)],
        role: FileRole,
    ) -> Result<Self, TableError> {
        let file = File::create(path).map_err(io_at(path))?;
        let (statistics, compression) = match role {
            FileRole::Table => (ParquetStatistics::default(), CompressionOptions::Lz4Raw),
            FileRole::Part => (ParquetStatistics::empty(), CompressionOptions::Uncompressed),
        };
        let options = WriteOptions {
            statistics,
            compression,
            version: Version::V1,
            data_page_size: None,
        };
        let arrow = schema.to_arrow(CompatLevel::newest());
        let fields = to_parquet_schema(&arrow)
            .map_err(polars_at(path))?
            .fields()
            .to_vec();
        let encodings = arrow
            .iter_values()
            .map(|f| vec![Encoding::Plain; get_dtype_encoding(&f.dtype).len()])
            .collect();
        let writer =
            FileWriter::try_new(BufWriter::new(file), arrow, options).map_err(polars_at(path))?;
        let mut key_values = vec![arrow_schema_hint(schema)];
        key_values.extend(metadata.iter().map(|(key, value)| KeyValue {
            key: key.clone(),
            value: Some(value.clone()),
        }));
        Ok(FrameWriter {
            path: path.to_path_buf(),
            writer,
            fields,
            encodings,
            options,
            key_values,
            rows: 0,
        })
    }

    /// Appends `df` as one row group per chunk (nothing for an empty frame); its columns'
    /// chunks must be aligned (one chunk each after `rechunk_mut`).
    pub fn write(&mut self, df: &DataFrame) -> Result<(), TableError> {
        for batch in df.iter_chunks(CompatLevel::newest(), false) {
            let rows = batch.len() as u64;
            if rows == 0 {
                continue;
            }
            let encodings = self.encodings.iter().cloned().collect();
            let group = row_group_iter(batch, encodings, self.fields.clone(), self.options);
            self.writer
                .write(rows, group)
                .map_err(polars_at(&self.path))?;
            self.rows += rows;
        }
        Ok(())
    }

    /// Writes the footer and flushes the file; returns the number of rows written.
    pub fn finish(mut self) -> Result<u64, TableError> {
        self.writer
            .end(Some(self.key_values))
            .map_err(polars_at(&self.path))?;
        // The buffer's last bytes reach the file here, where a full disk is an error.
        self.writer
            .into_inner()
            .into_inner()
            .map_err(|e| io_at(&self.path)(e.into_error()))?;
        Ok(self.rows)
    }
}

/// Streams case rows to `cases.parquet`.
pub struct CaseTableWriter {
    frames: FrameWriter,
    input_names: Vec<String>,
}

impl CaseTableWriter {
    /// Creates (or truncates) `path`; `metadata` goes into the file's key-value metadata.
    pub fn create(
        path: &Path,
        input_names: &[String],
        metadata: &[(String, String)],
    ) -> Result<Self, TableError> {
        let schema = case_schema(input_names).map_err(polars_at(path))?;
        Ok(CaseTableWriter {
            frames: FrameWriter::create(path, &schema, metadata, FileRole::Table)?,
            input_names: input_names.to_vec(),
        })
    }

    /// Appends `rows` as one row group (nothing for an empty slice).
    pub fn write(&mut self, rows: &[CaseRow]) -> Result<(), TableError> {
        let df = case_frame(rows, &self.input_names).map_err(polars_at(&self.frames.path))?;
        self.frames.write(&df)
    }

    /// Writes the footer; returns the number of rows written.
    pub fn finish(self) -> Result<u64, TableError> {
        self.frames.finish()
    }
}

/// The coarse history of cases for `series.parquet`, filled one case at a time: `case_id`,
/// then the columns of `tethermc sim --csv` (without the phase): `t_s` as Float64, the others
/// as Float32 (seven digits are plenty for envelopes and plots, and the table is by far the
/// largest output). Samples go straight into the columns, without an intermediate row copy.
#[derive(Debug, Default)]
pub struct SeriesColumns {
    case_id: Vec<u64>,
    t_s: Vec<f64>,
    values: [Vec<f32>; HISTORY_FIELD_COUNT - 1],
}

impl SeriesColumns {
    /// Appends the history of one case.
    pub fn push(&mut self, case_id: u64, history: &[Sample]) {
        self.t_s.reserve(history.len());
        for column in &mut self.values {
            column.reserve(history.len());
        }
        self.case_id
            .extend(std::iter::repeat_n(case_id, history.len()));
        for s in history {
            let [(_, t_s), rest @ ..] = history_fields(s);
            self.t_s.push(t_s);
            for (column, (_, v)) in self.values.iter_mut().zip(rest) {
                column.push(v as f32);
            }
        }
    }

    pub fn len(&self) -> usize {
        self.case_id.len()
    }

    pub fn is_empty(&self) -> bool {
        self.case_id.is_empty()
    }

    /// The table of everything pushed so far; leaves the builder empty.
    pub fn take_frame(&mut self) -> PolarsResult<DataFrame> {
        let height = self.len();
        let names = history_fields(&Sample::zero()).map(|(name, _)| name);
        let mut columns = vec![
            Column::new("case_id".into(), std::mem::take(&mut self.case_id)),
            Column::new(names[0].into(), std::mem::take(&mut self.t_s)),
        ];
        for (name, values) in names[1..].iter().zip(&mut self.values) {
            columns.push(Column::new((*name).into(), std::mem::take(values)));
        }
        DataFrame::new(height, columns)
    }
}

/// The 95 % Wilson score interval of a proportion, `None` without trials.
pub fn wilson_interval(successes: u64, trials: u64) -> Option<(f64, f64)> {
    if trials == 0 {
        return None;
    }
    let n = trials as f64;
    let p = successes as f64 / n;
    let z2 = WILSON_Z_95 * WILSON_Z_95;
    let denominator = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denominator;
    let half = WILSON_Z_95 / denominator * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    // Exact at the ends, where rounding would leave 1e-17 from 0 or 1.
    let low = if successes == 0 { 0.0 } else { centre - half };
    let high = if successes == trials {
        1.0
    } else {
        centre + half
    };
    Some((low, high))
}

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
fn summarize(cases: LazyFrame, inputs: &[String]) -> PolarsResult<DataFrame> {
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

/// The schema of the `cases` table of a campaign with these inputs.
pub fn case_schema(input_names: &[String]) -> PolarsResult<Schema> {
    Ok(case_frame(&[], input_names)?.schema().as_ref().clone())
}

/// The value of `key` in the key-value metadata of the Parquet file `path` (where tethermc
/// writes its provenance), if the file has one.
pub fn parquet_metadata_value(path: &Path, key: &str) -> Option<String> {
    let mut reader = ParquetReader::new(File::open(path).ok()?);
    let metadata = reader.get_metadata().ok()?;
    let kv = metadata.key_value_metadata().as_ref()?;
    kv.iter().find(|e| e.key == key)?.value.clone()
}

/// The schema of the `series` table.
pub fn series_schema() -> PolarsResult<Schema> {
    Ok(SeriesColumns::default()
        .take_frame()?
        .schema()
        .as_ref()
        .clone())
}

/// A lazy scan of `path` (a glob when `glob`), with its schema, which reading the footer
/// checks.
pub(crate) fn scan(path: &Path, glob: bool) -> Result<(LazyFrame, SchemaRef), TableError> {
    let args = ScanArgsParquet {
        glob,
        ..Default::default()
    };
    let mut lf = LazyFrame::scan_parquet(PlRefPath::new(path.to_string_lossy()), args)
        .map_err(polars_at(path))?;
    let schema = lf.collect_schema().map_err(polars_at(path))?;
    Ok((lf, schema))
}

/// [`scan`] of the Parquet files `paths` (at least one) as one table; errors name `dir`.
fn scan_files(dir: &Path, paths: &[PathBuf]) -> Result<(LazyFrame, SchemaRef), TableError> {
    let paths: Vec<PlRefPath> = paths
        .iter()
        .map(|p| PlRefPath::new(p.to_string_lossy()))
        .collect();
    let mut lf = LazyFrame::scan_parquet_files(paths.into(), ScanArgsParquet::default())
        .map_err(polars_at(dir))?;
    let schema = lf.collect_schema().map_err(polars_at(dir))?;
    Ok((lf, schema))
}

/// What the shards of `dir` finished, in shard order: the `cases.parquet` and kept series
/// parts of those that finished ([`finished_shards`]), the part files of those that began
/// and have not ([`unfinished_shard_runs`]).
fn shard_files(dir: &Path) -> Result<(Vec<PathBuf>, Vec<PathBuf>), TableError> {
    let finished = finished_shards(dir);
    let mut unfinished = super::shard::unfinished_shard_runs(dir);
    let mut cases = Vec::new();
    let mut series = Vec::new();
    for shard in shards_in(dir) {
        let shard_dir = shard.dir(dir);
        if finished.contains(&shard) {
            check_recorded(&shard_dir, &[CASES_FILE])?;
            let file = shard_dir.join(CASES_FILE);
            if file.is_file() {
                cases.push(file);
            }
            let kept = shard_dir.join(SHARD_SERIES_DIR);
            if kept.is_dir() {
                series.extend(super::parts::kept_series_parts(&kept)?);
            }
        } else if let Some(i) = unfinished.iter().position(|(s, _)| *s == shard) {
            let (_, run) = unfinished.swap_remove(i);
            cases.extend(run.cases);
            series.extend(run.series);
        }
    }
    Ok((cases, series))
}

/// The tables of a campaign directory.
pub struct Tables {
    dir: PathBuf,
    /// `DIR/cases.parquet`; or those of the finished shards, `DIR/shards/*/cases.parquet`,
    /// when that is missing; or, while a run is unfinished, the case parts it finished.
    pub cases: LazyFrame,
    /// The input columns of `cases`.
    pub inputs: Vec<String>,
    /// `DIR/summary.parquet`, when it exists; before the shards are merged, or the run has
    /// finished, the summary of the cases there are.
    pub summary: Option<LazyFrame>,
    /// `DIR/series.parquet` (every case's coarse history), when it exists; before the shards
    /// are merged, the series parts the finished ones keep in `shards/*/series/`.
    pub series: Option<LazyFrame>,
    /// The directory and its shards held in the state they were opened in: the files above
    /// are read lazily, and a run that finishes meanwhile must not remove them.
    _held: Vec<ReadLock>,
}

/// Opens the tables of the campaign in `dir` (reading their footers only).
pub fn open_tables(dir: &Path) -> Result<Tables, TableError> {
    if dir.exists() && !dir.is_dir() {
        return Err(TableError::NotADirectory {
            path: dir.to_path_buf(),
        });
    }
    if !dir.is_dir() {
        return Err(TableError::NotFound {
            path: dir.to_path_buf(),
            what: "campaign directory",
        });
    }
    let held = hold(dir)?;
    // Before the shards: a run of the whole campaign that has not finished, even one that got
    // as far as its tables, is read from the parts it finished (or says it has none yet).
    if let Some(run) = super::parts::unfinished_run(dir) {
        if run.done == 0 {
            return Err(TableError::Unfinished {
                dir: dir.to_path_buf(),
                total: run.total(),
            });
        }
        return computed_tables(dir, &run.cases, &run.series, held);
    }
    let single = dir.join(CASES_FILE);
    let has_shards = !shards_in(dir).is_empty();
    // A run or a merge writes its manifest last: its tables without one, beside the campaign
    // a run writes first, are not all there, or are an earlier run's that a new one began to
    // replace. (Tables copied without the rest of their directory are read as they are.)
    let unpublished = single.is_file()
        && !dir.join(super::parts::MANIFEST_FILE).is_file()
        && dir.join(CAMPAIGN_FILE).is_file();
    // A merge going on now: its shards stand as they were until its manifest is written.
    let merging = unpublished && has_shards && super::outdir::writer_of(dir).is_some();
    if unpublished && !merging {
        let dir = dir.to_path_buf();
        return Err(if has_shards {
            TableError::UnfinishedMerge { dir }
        } else {
            TableError::NoManifest { dir }
        });
    }
    if !single.is_file() || merging {
        // Before a merge, what the shards finished (the tables of those that did, the parts
        // of those still going or stopped).
        let (shard_cases, shard_series) = shard_files(dir)?;
        if !shard_cases.is_empty() {
            return computed_tables(dir, &shard_cases, &shard_series, held);
        }
        if let Some(count) = shards_in(dir).first().map(|s| s.count) {
            return Err(TableError::NoShardFinished {
                dir: dir.to_path_buf(),
                hint: super::outdir::unfinished_shards_hint(dir, count),
            });
        }
        return Err(TableError::NotFound {
            path: single,
            what: "case table",
        });
    }
    check_recorded(dir, &[CASES_FILE, SUMMARY_FILE])?;
    let (cases, schema) = scan(&single, false)?;
    let optional = |name: &str| -> Result<Option<LazyFrame>, TableError> {
        let file = dir.join(name);
        Ok(if file.is_file() {
            Some(scan(&file, false)?.0)
        } else {
            None
        })
    };
    Ok(Tables {
        dir: dir.to_path_buf(),
        cases,
        inputs: input_names(&schema),
        summary: optional(SUMMARY_FILE)?,
        series: optional(SERIES_FILE)?,
        _held: held,
    })
}

/// Checks the files `full` of the finished run in `dir` against the sizes and checksums its
/// manifest records, and every other recorded file by its size alone: the series, which may
/// be gigabytes, would cost seconds a query. A manifest that records none (an earlier
/// tethermc's) checks nothing.
fn check_recorded(dir: &Path, full: &[&str]) -> Result<(), TableError> {
    let manifest = std::fs::read(dir.join(super::parts::MANIFEST_FILE)).ok();
    let files: BTreeMap<String, FileDigest> = manifest
        .and_then(|bytes| serde_json::from_slice::<serde_json::Value>(&bytes).ok())
        .and_then(|m| serde_json::from_value(m["files"].clone()).ok())
        .unwrap_or_default();
    for (name, recorded) in &files {
        let path = dir.join(name);
        let problem = if full.contains(&name.as_str()) {
            recorded.check(&path)
        } else {
            recorded.check_size(&path)
        };
        if let Some(reason) = problem {
            return Err(TableError::Corrupt {
                path,
                message: format!(
                    "is not the file its run wrote ({reason}): run the campaign again, or \
                     restore the file"
                ),
            });
        }
    }
    Ok(())
}

/// Read locks on `dir` and on each of its shard directories ([`read_lock`]), taken in that
/// order, which is the order no writer waits in: a run or a merge switches over one
/// directory at a time.
pub(crate) fn hold(dir: &Path) -> Result<Vec<ReadLock>, TableError> {
    let dirs =
        std::iter::once(dir.to_path_buf()).chain(shards_in(dir).into_iter().map(|s| s.dir(dir)));
    dirs.map(|d| {
        read_lock(&d).map_err(|source| TableError::Io {
            path: d.join(READ_LOCK_FILE),
            source,
        })
    })
    .collect()
}

/// The tables of what is finished so far, the case and series files of the finished shards
/// or of an unfinished run's parts: their cases, the summary of those computed here, and
/// their series.
fn computed_tables(
    dir: &Path,
    case_files: &[PathBuf],
    series_files: &[PathBuf],
    held: Vec<ReadLock>,
) -> Result<Tables, TableError> {
    let (cases, schema) = scan_files(dir, case_files)?;
    let inputs = input_names(&schema);
    let summary = summarize(cases.clone(), &inputs).map_err(polars_at(dir))?;
    let series = if series_files.is_empty() {
        None
    } else {
        Some(scan_files(dir, series_files)?.0)
    };
    Ok(Tables {
        dir: dir.to_path_buf(),
        cases,
        inputs,
        summary: Some(summary.lazy()),
        series,
        _held: held,
    })
}

/// The stack of the thread a query runs on. Planning recurses once per level of an
/// expression, about 50 KiB each in a debug build (a 200-term chain overflowed 8 MiB), so
/// [`query_check::MAX_EXPR_DEPTH`] levels take about 3 MiB; the parsed tree of the longest
/// chain [`query_check::MAX_SQL_BYTES`] allows (9000 levels, refused) is dropped recursively.
const QUERY_STACK_BYTES: usize = 64 * 1024 * 1024;

/// What the query's thread sends back: a refusal, or what polars made of the query.
type QueryOutcome = Result<PolarsResult<DataFrame>, Refusal>;

impl Tables {
    /// Runs a polars SQL query over the tables `cases`, `summary` and `series`, however long
    /// it takes ([`query_within`](Self::query_within)).
    pub fn query(&self, sql: &str) -> Result<DataFrame, TableError> {
        self.query_within(sql, None)
    }

    /// Runs a polars SQL query over the tables `cases`, `summary` and `series` once
    /// [`query_check::check`] accepts it, and waits at most `budget` for its result.
    /// Polars cannot stop a query from outside, so it runs on a thread of its own, which a
    /// query out of time leaves running (a command that then exits ends it).
    pub fn query_within(
        &self,
        sql: &str,
        budget: Option<Duration>,
    ) -> Result<DataFrame, TableError> {
        let tables: Vec<(&str, LazyFrame)> = [
            ("cases", Some(&self.cases)),
            ("summary", self.summary.as_ref()),
            ("series", self.series.as_ref()),
        ]
        .into_iter()
        .filter_map(|(name, lf)| Some((name, lf?.clone())))
        .collect();
        let normalised = exponents_with_point(sql);
        let (sender, receiver) = mpsc::channel();
        let worker = std::thread::Builder::new()
            .name("query".into())
            .stack_size(QUERY_STACK_BYTES)
            .spawn(move || {
                // The receiver is gone only when the budget ran out: nobody wants the result.
                let _ = sender.send(checked_query(&normalised, tables));
            })
            .map_err(io_at(&self.dir))?;
        let outcome = match budget {
            Some(budget) => receiver.recv_timeout(budget),
            None => receiver.recv().map_err(|_| RecvTimeoutError::Disconnected),
        };
        match outcome {
            Ok(Ok(result)) => result.map_err(|e| self.query_error(&e, sql)),
            Ok(Err(refusal)) => Err(TableError::Refused {
                sql: sql.to_string(),
                refusal,
            }),
            Err(RecvTimeoutError::Timeout) => Err(TableError::TimedOut {
                sql: sql.to_string(),
                seconds_s: budget.unwrap_or_default().as_secs_f64(),
            }),
            // The thread panicked (and said so on stderr): so does the caller, as before.
            Err(RecvTimeoutError::Disconnected) => match worker.join() {
                Err(panic) => std::panic::resume_unwind(panic),
                Ok(()) => unreachable!("the query's thread ended without sending its result"),
            },
        }
    }

    /// A failed query as its user reads it ([`sql_message`]), and why a table it names is
    /// missing.
    fn query_error(&self, e: &PolarsError, sql: &str) -> TableError {
        let mut message = sql_message(e, sql);
        let why_missing = [
            (
                "summary",
                self.summary.is_none(),
                format!("{} does not exist", self.dir.join(SUMMARY_FILE).display()),
            ),
            (
                "series",
                self.series.is_none(),
                "no series.parquet, nor a finished shard's series parts; a campaign \
             keeps none when its [traces] series_interval_s is 0"
                    .to_string(),
            ),
        ];
        for (table, missing, why) in why_missing {
            if missing && message.contains(&format!("'{table}'")) {
                message += &format!(" ({why}, so there is no table `{table}`)");
            }
        }
        TableError::Query {
            sql: sql.to_string(),
            message,
        }
    }
}

/// Checks `sql` ([`query_check::check`]), then runs it over `tables`. A syntax error is
/// polars' error, as polars would have reported it.
fn checked_query(sql: &str, tables: Vec<(&str, LazyFrame)>) -> QueryOutcome {
    match query_check::check(sql) {
        Err(Refusal::Syntax { message }) => Ok(Err(PolarsError::SQLInterface(message.into()))),
        Err(refusal) => Err(refusal),
        Ok(()) => {
            let mut ctx = SQLContext::new();
            for (name, lf) in tables {
                ctx.register(name, lf);
            }
            Ok(ctx.execute(sql).and_then(LazyFrame::collect))
        }
    }
}

/// What a failed query tells its user: polars' innermost message, without the query plan it
/// appends (twice, through its layers of context), and with the SQL remedy where polars gives
/// its Python one.
fn sql_message(e: &PolarsError, sql: &str) -> String {
    let mut inner = e;
    while let PolarsError::Context { error, .. } | PolarsError::ExprContext { error, .. } = inner {
        inner = error;
    }
    let text = inner.to_string();
    let text = text
        .split("\n\nResolved plan until failure")
        .next()
        .unwrap_or_default()
        .trim_end()
        .replace(
            "try renaming the columns with `.alias(\"new_name\")`",
            "name them with AS (`SELECT min(x) AS lo, max(x) AS hi FROM cases`)",
        )
        .replace("\n\nDid you mean", ". Did you mean");
    // A bare word that is no column's near miss, and is not quoted in the query, may be a
    // text value without its quotes.
    let missing = text
        .strip_prefix("not found: unable to find column \"")
        .and_then(|rest| rest.split('"').next());
    let bare_word = missing.filter(|name| compared_bare(sql, name));
    let upper = sql.to_ascii_uppercase();
    // What polars' SQL does not do, and what does instead (the README's list).
    let hint = if let (Some(name), false) = (bare_word, text.contains("Did you mean")) {
        format!(" (a text value takes single quotes: '{name}'; double quotes name a column)")
    } else if missing.is_some() && upper.contains(" JOIN ") && upper.contains(" ON ") {
        " (polars joins ON columns of both tables; to join on a constant, CROSS JOIN a \
         subquery: `CROSS JOIN (SELECT p50 FROM summary WHERE name = 'x')`)"
            .to_string()
    } else if text.contains("unsupported function") && upper.contains(" OVER") {
        " (window functions are not supported: ORDER BY ... LIMIT ranks instead)".to_string()
    } else if text.contains("subquery comparisons") {
        " (compare with a CROSS JOIN of the subquery instead: `... FROM cases CROSS JOIN \
         (SELECT avg(x) AS m FROM cases) a WHERE x > a.m`)"
            .to_string()
    } else {
        String::new()
    };
    text + &hint
}

/// `sql` with a point in the mantissa of every number written with an exponent but without
/// one (`1e-8` becomes `1.0e-8`), which polars' SQL otherwise refuses to parse. Text in single
/// quotes, names in double quotes, `--` comments and the digits inside names (`x1e5`) are
/// left as they are.
fn exponents_with_point(sql: &str) -> String {
    let b = sql.as_bytes();
    let mut out = String::with_capacity(sql.len() + 8);
    let (mut copied, mut i) = (0, 0);
    let word = |c: u8| c.is_ascii_alphanumeric() || c == b'_' || c == b'.' || c >= 0x80;
    while i < b.len() {
        match b[i] {
            quote @ (b'\'' | b'"') => {
                // To the closing quote (a doubled quote inside is an escaped one, and is
                // skipped as a closing and an opening quote).
                i += 1;
                while i < b.len() && b[i] != quote {
                    i += 1;
                }
                i += 1;
            }
            b'-' if b.get(i + 1) == Some(&b'-') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            c if c.is_ascii_digit() && (i == 0 || !word(b[i - 1])) => {
                let digits_end = |mut j: usize| {
                    while j < b.len() && b[j].is_ascii_digit() {
                        j += 1;
                    }
                    j
                };
                let mantissa_end = digits_end(i);
                let mut j = mantissa_end;
                if matches!(b.get(j), Some(b'e' | b'E')) {
                    j += 1;
                    if matches!(b.get(j), Some(b'+' | b'-')) {
                        j += 1;
                    }
                    let exponent_end = digits_end(j);
                    if exponent_end > j && !b.get(exponent_end).is_some_and(|&c| word(c)) {
                        out.push_str(&sql[copied..mantissa_end]);
                        out.push_str(".0");
                        copied = mantissa_end;
                    }
                    j = exponent_end.max(j);
                }
                i = j;
            }
            _ => i += 1,
        }
    }
    out.push_str(&sql[copied..]);
    out
}

/// `name` stands unquoted right after a comparison in `sql` (`= ok`, `<> ok`), where a text
/// value was meant.
fn compared_bare(sql: &str, name: &str) -> bool {
    sql.match_indices(name).any(|(at, _)| {
        let before = sql[..at].trim_end();
        let after = sql[at + name.len()..].chars().next();
        // In double quotes, which name a column in SQL ("ok" for 'ok').
        let (before, quoted) = match before.strip_suffix('"') {
            Some(b) => (b.trim_end(), true),
            None => (before, false),
        };
        let ends = if quoted {
            after == Some('"')
        } else {
            !after.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '\'')
        };
        before.ends_with(['=', '<', '>']) && ends
    })
}

/// [`open_tables`] then [`Tables::query`].
pub fn query(dir: &Path, sql: &str) -> Result<DataFrame, TableError> {
    open_tables(dir)?.query(sql)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponents_get_a_point_outside_quotes_and_names() {
        for (sql, expected) in [
            ("x > 1e-8", "x > 1.0e-8"),
            ("x > 1E+8 AND y < 25e3", "x > 1.0E+8 AND y < 25.0e3"),
            ("x BETWEEN 1.5e-8 AND 2.e-8", "x BETWEEN 1.5e-8 AND 2.e-8"),
            ("(1e-8)", "(1.0e-8)"),
            ("-1e-8", "-1.0e-8"),
            ("x1e5 > 2", "x1e5 > 2"),
            (
                "s = '1e-8' AND t = 'it''s 1e5'",
                "s = '1e-8' AND t = 'it''s 1e5'",
            ),
            ("\"1e5\" > 1e5", "\"1e5\" > 1.0e5"),
            ("x > 1e-8 -- not 1e5\nAND y", "x > 1.0e-8 -- not 1e5\nAND y"),
            ("1e", "1e"),
            ("1e8x", "1e8x"),
            ("'unclosed 1e5", "'unclosed 1e5"),
        ] {
            assert_eq!(exponents_with_point(sql), expected, "{sql}");
        }
    }

    #[test]
    fn series_columns_hold_each_case_history_in_order() {
        use crate::physics::params::{Params, Scenario};
        use crate::physics::recorder::MemoryRecorder;
        use crate::physics::sim::{simulate, SimOptions};
        let history = |duration_s: f64| {
            let p = Params::nominal(Scenario::Deployment);
            let opts = SimOptions {
                duration_s,
                ..SimOptions::for_scenario(Scenario::Deployment)
            };
            let mut rec = MemoryRecorder::every(10.0);
            simulate(&p, Scenario::Deployment, &opts, &mut rec).unwrap();
            rec.samples
        };
        let (a, b) = (history(50.0), history(30.0));
        let mut columns = SeriesColumns::default();
        columns.push(7, &a);
        columns.push(9, &b);
        let df = columns.take_frame().unwrap();
        assert!(columns.is_empty(), "taking the frame empties the builder");
        assert_eq!(df.height(), a.len() + b.len());
        assert_eq!(df.schema().as_ref(), &series_schema().unwrap());
        let ids: Vec<u64> = df["case_id"].u64().unwrap().into_no_null_iter().collect();
        let expected: Vec<u64> = [7]
            .repeat(a.len())
            .into_iter()
            .chain([9].repeat(b.len()))
            .collect();
        assert_eq!(ids, expected);
        let rows = a.iter().chain(&b);
        for (r, s) in rows.enumerate() {
            let fields = history_fields(s);
            assert_eq!(df["t_s"].f64().unwrap().get(r), Some(fields[0].1));
            for (name, v) in &fields[1..] {
                assert_eq!(
                    df[*name].f32().unwrap().get(r),
                    Some(*v as f32),
                    "{name} row {r}"
                );
            }
        }
    }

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
