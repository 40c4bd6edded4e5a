//! The frames of the tables and their columns.
//!
//! `cases` columns, in order: `case_id` (UInt64), one Float64 per input, one Float64 per
//! metric ([`Metrics::NAMES`]), one Float64 per margin ([`Margins::NAMES`]), the Boolean flags
//! ([`Flags::NAMES`]) and `failed`, then `status`, `error` (String) and `wall_ms` (Float64),
//! and in a subset simulation its `level`, `chain`, `step` and `limit_state` ([`ChainStep`]).
//! Metrics, margins and flags are null for error rows; NaN is written as null (a margin is
//! never NaN: [`Margins::of`] makes a figure that cannot be computed -inf). `series`: `case_id`, then the columns of a history sample
//! ([`SeriesColumns`]).

use crate::campaign::case::{CaseRow, ChainStep, Flags, Status};
use crate::campaign::margins::Margins;
use crate::physics::metrics::Metrics;
use crate::physics::recorder::Sample;
use crate::trace::{history_fields, HISTORY_FIELD_COUNT};
use polars::prelude::*;

/// The `cases` rows of `rows` (see the module doc for the columns). Fails when a row does not
/// have one input per name.
pub fn case_frame(
    rows: &[CaseRow],
    input_names: &[String],
    chained: bool,
) -> PolarsResult<DataFrame> {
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
    for (j, name) in Margins::NAMES.iter().enumerate() {
        let values = rows.iter().zip(&ok).map(|(r, &ok)| {
            let margins = r.margins.as_ref().filter(|_| ok);
            margins.and_then(|m| m.values()[j])
        });
        columns.push(float_column(name, values));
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
    if chained {
        columns.extend(chain_columns(rows));
    }
    DataFrame::new(rows.len(), columns)
}

/// A subset simulation's `level`, `chain`, `step` and `limit_state` ([`ChainStep`]).
fn chain_columns(rows: &[CaseRow]) -> [Column; 4] {
    let [level, chain, step, g] = ChainStep::NAMES;
    let of = |f: fn(&ChainStep) -> Option<u64>| -> Vec<Option<u64>> {
        rows.iter().map(|r| r.chain.as_ref().and_then(f)).collect()
    };
    [
        Column::new(level.into(), of(|c| Some(u64::from(c.level)))),
        Column::new(chain.into(), of(|c| c.chain)),
        Column::new(step.into(), of(|c| Some(c.step))),
        float_column(g, rows.iter().map(|r| r.chain.map(|c| c.limit_state))),
    ]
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

/// The numeric metric columns of `cases` a `[sensitivity]` section may name: every Float64
/// or UInt64 column but `case_id`, the inputs and `wall_ms` (the machine's, not the model's).
pub fn metric_columns() -> Vec<String> {
    let schema = case_schema(&[], false).expect("the cases schema builds");
    schema
        .iter()
        .filter(|(name, dtype)| {
            dtype.is_primitive_numeric() && !["case_id", "wall_ms"].contains(&name.as_str())
        })
        .map(|(name, _)| name.to_string())
        .collect()
}

/// The schema of the `cases` table of a campaign with these inputs (and a subset
/// simulation's columns when `chained`).
pub fn case_schema(input_names: &[String], chained: bool) -> PolarsResult<Schema> {
    Ok(case_frame(&[], input_names, chained)?
        .schema()
        .as_ref()
        .clone())
}

/// The schema of the `series` table.
pub fn series_schema() -> PolarsResult<Schema> {
    Ok(SeriesColumns::default()
        .take_frame()?
        .schema()
        .as_ref()
        .clone())
}

/// The coarse history of cases for `series.parquet`, filled one case at a time: `case_id`,
/// then the columns of `tethermc sim --csv` (without the phase and the crawler's): `t_s` as
/// Float64, the others as Float32 (seven digits are plenty for envelopes and plots, and the
/// table is by far the largest output). Samples go straight into the columns, without an
/// intermediate row copy.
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
