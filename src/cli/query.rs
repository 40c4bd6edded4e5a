//! `tethermc query`: polars SQL over a campaign's tables `cases`, `summary`, `series` and
//! `sensitivity` (when there), printed as a table, CSV or JSON, or written to a Parquet file.

use super::UsageError;
use polars::prelude::{AnyValue, DataFrame, DataType, IntoColumn, PolarsResult, StringChunked};
use serde_json::Value;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;
use tethermc::campaign::guard::{Output, OutputError, OutputKind};
use tethermc::campaign::layout::{self, write_atomic};
use tethermc::campaign::open_tables;
use tethermc::campaign::store::parquet::{write_parquet, FileRole};

#[derive(Debug, clap::Args)]
pub struct QueryArgs {
    /// The campaign directory (cases.parquet, summary.parquet, series.parquet,
    /// sensitivity.parquet)
    dir: PathBuf,
    /// The query, e.g. "SELECT count(*) FROM cases WHERE failed"
    sql: String,
    /// How to print the result; a table shows up to 50 rows (POLARS_FMT_MAX_ROWS), every
    /// column (POLARS_FMT_MAX_COLS), strings up to 200 characters (POLARS_FMT_STR_LEN), does
    /// not wrap (POLARS_TABLE_WIDTH), and prints each float to 6 significant digits (trailing
    /// zeros dropped), below 1e-3 and from 1e6 to 5 in scientific notation (csv and json:
    /// every digit)
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Writes the result to this Parquet file instead of printing it
    #[arg(long, value_name = "FILE.parquet", conflicts_with = "format")]
    out: Option<PathBuf>,
    /// Replaces an --out FILE that is not a query result of tethermc (never a campaign's file)
    #[arg(long, requires = "out")]
    force: bool,
    /// Stops a query that has not finished after this many seconds (exit code 1); 0 waits
    /// however long it takes
    #[arg(long, value_name = "S", default_value_t = 60.0, value_parser = time_budget_s)]
    timeout_s: f64,
}

/// A time budget in seconds: finite and not negative.
fn time_budget_s(arg: &str) -> Result<f64, String> {
    match arg.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!(
            "'{arg}' is not a number of seconds (0 or more; 0 for no limit)"
        )),
    }
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Format {
    Table,
    Csv,
    /// One JSON array of row objects
    Json,
}

pub fn run(args: &QueryArgs) -> anyhow::Result<()> {
    super::warn_if_partial(&args.dir);
    let target = args
        .out
        .as_deref()
        .map(|out| checked_out(args, out))
        .transpose()?;
    let budget = (args.timeout_s > 0.0).then(|| Duration::from_secs_f64(args.timeout_s));
    let df = open_tables(&args.dir)?.query_within(&args.sql, budget)?;
    if let (Some(out), Some(target)) = (&args.out, target) {
        let metadata = [
            ("tethermc_version", env!("CARGO_PKG_VERSION")),
            ("source", &args.dir.display().to_string()),
            ("query", &args.sql),
        ]
        .map(|(k, v)| (k.to_string(), v.to_string()));
        // Renamed into place when complete: a link to the file keeps pointing to it, and a
        // failed write leaves the earlier file as it was.
        write_atomic(
            &target,
            |tmp| write_parquet(&df, tmp, &metadata, FileRole::Table).map_err(anyhow::Error::from),
            |e| anyhow::Error::from(e).context(format!("cannot write {}", out.display())),
        )?;
        let rows = df.height();
        let noun = if rows == 1 { "row" } else { "rows" };
        eprintln!("{rows} {noun} written to {}", out.display());
        return Ok(());
    }
    let mut stdout = std::io::stdout().lock();
    match args.format {
        Format::Table => {
            let defaults = [
                ("POLARS_FMT_MAX_ROWS", "50"),
                ("POLARS_FMT_MAX_COLS", "-1"),
                // Columns at their natural width rather than squeezed into the terminal.
                ("POLARS_TABLE_WIDTH", "65535"),
                // Whole error messages, and headers that hold their type.
                ("POLARS_FMT_STR_LEN", "200"),
            ];
            for (var, value) in defaults {
                if std::env::var_os(var).is_none() {
                    std::env::set_var(var, value);
                }
            }
            // The types are in the headers (see `for_terminal`).
            std::env::set_var("POLARS_FMT_TABLE_HIDE_COLUMN_DATA_TYPES", "1");
            writeln!(stdout, "{}", for_terminal(&df)?)?;
        }
        Format::Csv => write_csv(&df, &mut stdout)?,
        Format::Json => write_json(&df, &mut stdout)?,
    }
    Ok(())
}

/// The file `--out` names, links followed, once it is known not to be a file of a campaign
/// (of the one queried above all) nor, unless forced, a file that is not a query result.
fn checked_out(args: &QueryArgs, out: &Path) -> anyhow::Result<PathBuf> {
    let parquet = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("parquet"));
    if !parquet {
        return Err(UsageError::Option(format!(
            "--out {}: writes Parquet, so FILE must end in .parquet (for CSV or JSON: \
             --format csv|json > FILE)",
            out.display()
        ))
        .into());
    }
    let output = Output {
        path: out,
        kind: OutputKind::QueryResult,
        force: args.force,
        owned: None,
        source: Some(&args.dir),
    };
    output.check().map_err(|e| match e {
        OutputError::InCampaign {
            campaign, entry, ..
        } if args.dir.canonicalize().is_ok_and(|d| d == campaign)
            && TABLES.iter().any(|t| entry == Path::new(t)) =>
        {
            UsageError::Option(format!(
                "--out {}: that is a table of the campaign being queried ({}); write elsewhere",
                out.display(),
                entry.display()
            ))
            .into()
        }
        e => super::refused_output("--out", e),
    })
}

/// The tables of a campaign directory.
const TABLES: [&str; 3] = [
    layout::CASES_FILE,
    layout::SUMMARY_FILE,
    layout::SERIES_FILE,
];

/// `df` for polars' table, each float cell as text on its own ([`terminal_float`]): polars
/// formats a float column as a whole, six decimals (3.2e-6 as 0.000003) or, when one value
/// is small, every value in scientific notation (a mass as 9.0587e4). Each header carries the
/// column's own data type (name, ---, type, as polars lays it out), so that a column shown as
/// text still says f64 or f32; the caller hides polars' row of types.
fn for_terminal(df: &DataFrame) -> PolarsResult<DataFrame> {
    let mut columns = Vec::with_capacity(df.width());
    for column in df.columns() {
        let header = format!("{}\n---\n{}", column.name(), column.dtype());
        let mut shown = column.clone();
        if column.dtype().is_float() {
            let values = column.cast(&DataType::Float64)?;
            let text: StringChunked = values
                .f64()?
                .iter()
                .map(|v| v.map(terminal_float))
                .collect();
            shown = text.into_column();
        }
        columns.push(shown.with_name(header.into()));
    }
    DataFrame::new(df.height(), columns)
}

/// A float for the terminal: six significant digits, trailing zeros dropped, from 1e-3 to
/// 1e6 (90468.7, 0.048894, 1), five in scientific notation outside (4.0577e-9).
fn terminal_float(v: f64) -> String {
    let text = super::table::significant(v, 6);
    if text.contains('e') {
        super::table::significant(v, 5)
    } else if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// A cell as JSON: numbers, booleans, strings and nulls as such (NaN as null), anything else
/// (dates, lists) as its polars text.
fn json_value(value: AnyValue) -> Value {
    match value {
        AnyValue::Null => Value::Null,
        AnyValue::Boolean(b) => b.into(),
        AnyValue::String(s) => s.into(),
        AnyValue::StringOwned(s) => s.as_str().into(),
        AnyValue::UInt8(x) => x.into(),
        AnyValue::UInt16(x) => x.into(),
        AnyValue::UInt32(x) => x.into(),
        AnyValue::UInt64(x) => x.into(),
        AnyValue::Int8(x) => x.into(),
        AnyValue::Int16(x) => x.into(),
        AnyValue::Int32(x) => x.into(),
        AnyValue::Int64(x) => x.into(),
        AnyValue::Float32(x) => f64::from(x).into(),
        AnyValue::Float64(x) => x.into(),
        other => other.to_string().into(),
    }
}

/// The cells of row `i`, in column order.
fn row(df: &DataFrame, i: usize) -> PolarsResult<Vec<Value>> {
    df.columns()
        .iter()
        .map(|c| Ok(json_value(c.get(i)?)))
        .collect()
}

/// One JSON array of `{column: value}` objects, keys in column order.
fn write_json(df: &DataFrame, out: &mut impl Write) -> anyhow::Result<()> {
    let keys: Vec<String> = df
        .columns()
        .iter()
        .map(|c| Value::from(c.name().as_str()).to_string())
        .collect();
    write!(out, "[")?;
    for i in 0..df.height() {
        let fields: Vec<String> = keys
            .iter()
            .zip(row(df, i)?)
            .map(|(k, v)| format!("{k}:{v}"))
            .collect();
        let comma = if i > 0 { "," } else { "" };
        write!(out, "{comma}{{{}}}", fields.join(","))?;
    }
    writeln!(out, "]")?;
    Ok(())
}

/// RFC 4180 CSV with a header: nulls empty, fields with a comma, quote or line break quoted.
fn write_csv(df: &DataFrame, out: &mut impl Write) -> anyhow::Result<()> {
    let field = |text: &str| {
        if text.contains([',', '"', '\n', '\r']) {
            format!("\"{}\"", text.replace('"', "\"\""))
        } else {
            text.to_string()
        }
    };
    let header: Vec<String> = df.columns().iter().map(|c| field(c.name())).collect();
    writeln!(out, "{}", header.join(","))?;
    for i in 0..df.height() {
        let fields: Vec<String> = row(df, i)?
            .iter()
            .map(|v| match v {
                Value::Null => String::new(),
                Value::String(s) => field(s),
                other => field(&other.to_string()),
            })
            .collect();
        writeln!(out, "{}", fields.join(","))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_read_on_their_own() {
        let shown: Vec<String> = [90468.659722, 0.048894, 1.0, 300.0, 4.0577e-9, -2.0e7, 0.0]
            .map(terminal_float)
            .to_vec();
        assert_eq!(
            shown,
            [
                "90468.7",
                "0.048894",
                "1",
                "300",
                "4.0577e-9",
                "-2.0000e7",
                "0"
            ]
        );
    }
}
