//! Helpers shared by the report's sections: columns as floats, query results as tables,
//! figures into the page.

use super::error::ReportError;
use crate::campaign::Tables;
use crate::physics::params::Params;
use crate::report::html::{Page, Row};
use crate::report::number;
use crate::report::plot::Figure;
use polars::prelude::*;

/// A column as f64, nulls as NaN (booleans as 0 and 1).
pub(super) fn floats(df: &DataFrame, name: &str) -> PolarsResult<Vec<f64>> {
    let c = df.column(name)?.cast(&DataType::Float64)?;
    Ok(c.f64()?.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
}

/// The cells of a query result's rows: floats through [`number`], nulls as "—".
pub(crate) fn frame_cells(df: &DataFrame) -> PolarsResult<Vec<Vec<String>>> {
    (0..df.height())
        .map(|i| {
            df.columns()
                .iter()
                .map(|c| {
                    Ok(match c.get(i)? {
                        AnyValue::Null => "—".to_string(),
                        AnyValue::Float64(x) => number(x),
                        AnyValue::String(s) => s.to_string(),
                        other => other.to_string(),
                    })
                })
                .collect()
        })
        .collect()
}

/// The rows of a query result as table rows ([`frame_cells`]); each row's id is `prefix` and
/// its first cell.
pub(super) fn frame_rows(df: &DataFrame, prefix: &str) -> PolarsResult<Vec<Row>> {
    Ok(frame_cells(df)?
        .into_iter()
        .map(|cells| {
            let id = format!("{prefix}{}", cells[0]);
            Row::new(cells).with_id(id)
        })
        .collect())
}

/// Draws `fig` into the page, described (title and axes) in its alt text.
pub(super) fn show(page: &mut Page, fig: &Figure, caption: &str) -> Result<(), ReportError> {
    page.figure(&fig.png()?, &fig.description(), caption);
    Ok(())
}

/// A query result as a table, followed by the query.
pub(super) fn query_table(
    page: &mut Page,
    tables: &Tables,
    id: &str,
    sql: &str,
) -> Result<(), ReportError> {
    let df = tables.query(sql)?;
    let header: Vec<&str> = df.columns().iter().map(|c| c.name().as_str()).collect();
    page.table(id, &header, &frame_rows(&df, &format!("{id}-"))?);
    page.query(sql);
    Ok(())
}

/// An input's axis label: its name with the unit of the parameter it disperses (a ratio of
/// two has none).
pub(super) fn input_label(name: &str) -> String {
    match Params::table().iter().find(|s| s.name == name) {
        Some(spec) if spec.unit != "-" => format!("{name} ({})", spec.unit),
        _ => name.to_string(),
    }
}
