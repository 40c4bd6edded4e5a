//! Queries over a campaign directory's tables: [`open_tables`] finds them (a finished run's,
//! a merge's, or before those what the shards or the unfinished run finished) and holds them
//! against a writer's switch-over; [`Tables::query`] puts polars SQL over them, checked by
//! [`query_check`] and with messages in SQL's terms.

use super::case::{Flags, Status};
use super::error::{io_at, polars_at, TableError};
use super::inspect::{finished_shards, unfinished_run, unfinished_shard_runs, unfinished_shards};
use super::layout::{
    CAMPAIGN_FILE, CASES_FILE, MANIFEST_FILE, READ_LOCK_FILE, SENSITIVITY_FILE, SERIES_FILE,
    SHARD_SERIES_DIR, SUMMARY_FILE,
};
use super::lock::{read_lock, writer_of, ReadLock};
use super::manifest::recorded_files;
use super::query_check::{self, Refusal};
use super::shard::shards_in;
use super::store::parquet::{scan, scan_files};
use super::store::parts::kept_series_parts;
use super::store::schema::input_names;
use super::store::summary::summarize;
use polars::prelude::*;
use polars::sql::SQLContext;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

/// What the shards of `dir` finished, in shard order: the `cases.parquet` and kept series
/// parts of those that finished ([`finished_shards`]), the part files of those that began
/// and have not ([`unfinished_shard_runs`]).
fn shard_files(dir: &Path) -> Result<(Vec<PathBuf>, Vec<PathBuf>), TableError> {
    let finished = finished_shards(dir);
    let mut unfinished = unfinished_shard_runs(dir);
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
                series.extend(kept_series_parts(&kept)?);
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
    /// `DIR/sensitivity.parquet`, the Sobol' indices of a finished `[sensitivity]` campaign.
    pub sensitivity: Option<LazyFrame>,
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
    if let Some(run) = unfinished_run(dir) {
        if run.done == 0 {
            return Err(TableError::Unfinished {
                dir: dir.to_path_buf(),
                total: run.total(),
                writer: writer_of(dir),
            });
        }
        return computed_tables(dir, &run.cases, &run.series, held);
    }
    let single = dir.join(CASES_FILE);
    let has_shards = !shards_in(dir).is_empty();
    // A run or a merge writes its manifest last: its tables without one, beside the campaign
    // a run writes first, are not all there, or are an earlier run's that a new one began to
    // replace. (Tables copied without the rest of their directory are read as they are.)
    let unpublished =
        single.is_file() && !dir.join(MANIFEST_FILE).is_file() && dir.join(CAMPAIGN_FILE).is_file();
    // A merge going on now: its shards stand as they were until its manifest is written.
    let merging = unpublished && has_shards && writer_of(dir).is_some();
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
                shards: unfinished_shards(dir, count),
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
        sensitivity: optional(SENSITIVITY_FILE)?,
        _held: held,
    })
}

/// Checks the files `full` of the finished run in `dir` against the sizes and checksums its
/// manifest records, and every other recorded file by its size alone: the series, which may
/// be gigabytes, would cost seconds a query. A manifest that records none (an earlier
/// tethermc's) checks nothing.
fn check_recorded(dir: &Path, full: &[&str]) -> Result<(), TableError> {
    for (name, recorded) in recorded_files(dir) {
        let path = dir.join(&name);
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
        sensitivity: None,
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
    /// Runs a polars SQL query over the tables `cases`, `summary`, `series` and
    /// `sensitivity`, however long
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
            ("sensitivity", self.sensitivity.as_ref()),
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
            (
                "sensitivity",
                self.sensitivity.is_none(),
                "no sensitivity.parquet: only a finished campaign with a [sensitivity] section \
                 has one"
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
/// quotes, names in double quotes, `--` and `/* */` comments and the digits inside names (`x1e5`) are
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
            b'/' if b.get(i + 1) == Some(&b'*') => {
                // To the end of the block comment (a quote inside opens no text).
                i = sql[i + 2..]
                    .find("*/")
                    .map_or(b.len(), |end| i + 2 + end + 2);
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

/// A row failed: a flag raised, or a status other than ok.
pub fn failed_expr() -> Expr {
    col("status")
        .neq(lit(Status::Ok.name()))
        .or(col("failed").fill_null(lit(false)))
}

/// Both tethers' slack time (null for a case that did not run), a column that
/// [`failures_worst_first`] adds.
pub const SLACK_TIME_COLUMN: &str = "slack_time_s";

/// The failed cases of a `cases` table (status not ok, or a flag raised), worst first: the
/// rows that did not run, then the most flags raised, then the longest slack (both tethers,
/// in the column [`SLACK_TIME_COLUMN`]), then the largest `residual_accel_rms_g` (nulls
/// last), then the lowest case id. `tethermc failures` lists them in this order and the
/// campaign traces the first `failed_max` of them.
pub fn failures_worst_first(cases: LazyFrame) -> LazyFrame {
    let flags_raised = Flags::NAMES
        .iter()
        .map(|f| col(*f).fill_null(lit(false)).cast(DataType::UInt32))
        .reduce(|a, b| a + b)
        .expect("there are flags");
    // Null for the rows that did not run, as their metrics are.
    let slack_time = when(col("status").eq(lit(Status::Ok.name())))
        .then(col("slack_time_1_s").fill_null(lit(0.0)) + col("slack_time_2_s").fill_null(lit(0.0)))
        .otherwise(lit(NULL));
    cases
        .filter(failed_expr())
        .with_column(slack_time.alias(SLACK_TIME_COLUMN))
        .sort_by_exprs(
            [
                col("status").neq(lit(Status::Ok.name())),
                flags_raised,
                col(SLACK_TIME_COLUMN),
                col("residual_accel_rms_g"),
                col("case_id"),
            ],
            SortMultipleOptions::default()
                .with_order_descending_multi([true, true, true, true, false])
                .with_nulls_last(true),
        )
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
            ("x /* don't 1e5 */ > 1e-8", "x /* don't 1e5 */ > 1.0e-8"),
            ("x /* unclosed 1e5", "x /* unclosed 1e5"),
        ] {
            assert_eq!(exponents_with_point(sql), expected, "{sql}");
        }
    }
}
