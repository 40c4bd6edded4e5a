//! The property every campaign text must keep, shared by the property test of
//! `tests/campaign_spec.rs` and the fuzz target `fuzz/fuzz_targets/campaign_parser.rs` (both
//! include this file by path): `Campaign::parse` gives either
//! - a campaign whose resolved form (`to_toml`) reads back to the same campaign and hash, and
//!   whose first and last cases can be sampled (a rejected case is fine), or
//! - `CampaignError::Invalid` at a real position (1 <= line <= lines + 1, 1 <= column <= the
//!   line's length + 1) with a non-empty field and message, or `Several` of them (two or
//!   more) in file order.
//!
//! A panic anywhere breaks it too; the callers catch or report it.

use tethermc::campaign::sampling::Sampler;
use tethermc::campaign::spec::{Campaign, CampaignError, Sampling};

/// What a text that keeps the property gave.
pub enum Outcome {
    /// An error: its problems' fields, and whether it was `Several`.
    Invalid { fields: Vec<String>, several: bool },
    /// A campaign; `None` when it was not sampled (a Latin hypercube of more than
    /// `max_lhs_cells` cases x inputs), else how many of its first and last cases were
    /// rejected.
    Valid { rejected: Option<usize> },
}

/// Checks the property on `text`: what it gave, or why it breaks the property.
pub fn check(text: &str, origin: &str, max_lhs_cells: u64) -> Result<Outcome, String> {
    let c = match Campaign::parse(text, origin) {
        Ok(c) => c,
        Err(e) => return located(text, &e),
    };
    let resolved = c.to_toml();
    match Campaign::parse(&resolved, "resolved") {
        Ok(back) if back.hash() == c.hash() && back == c => {}
        Ok(_) => {
            return Err(format!(
                "the resolved form reads back differently:\n{resolved}"
            ))
        }
        Err(e) => return Err(format!("the resolved form does not parse: {e}\n{resolved}")),
    }
    let inputs = c.input_names().len() as u64;
    if c.sampling == Sampling::LatinHypercube && c.cases.saturating_mul(inputs) > max_lhs_cells {
        return Ok(Outcome::Valid { rejected: None });
    }
    let sampler = Sampler::new(&c);
    let mut rejected = 0;
    for id in [0, c.cases - 1] {
        let values = sampler.values(id);
        match sampler.case(id) {
            Ok(case) => {
                if case.values.len() != c.input_names().len() {
                    return Err(format!("case {id}: values do not match the inputs"));
                }
                if values.as_ref() != Ok(&case.values) {
                    return Err(format!("case {id}: values() differs from case()"));
                }
            }
            Err(_) => rejected += 1,
        }
    }
    Ok(Outcome::Valid {
        rejected: Some(rejected),
    })
}

/// The error `e` of `text` as the property wants it: every problem an `Invalid` at a usable
/// position, in file order, `Several` only for two or more.
fn located(text: &str, e: &CampaignError) -> Result<Outcome, String> {
    let problems = e.problems();
    let several = matches!(e, CampaignError::Several(_));
    if several && problems.len() < 2 {
        return Err(format!("Several with {} problem(s): {e}", problems.len()));
    }
    let lines: Vec<&str> = text.split('\n').collect();
    let mut last = (0, 0);
    let mut fields = Vec::new();
    for problem in problems {
        let CampaignError::Invalid {
            line,
            column,
            field,
            message,
            ..
        } = problem
        else {
            return Err(format!("not an Invalid error: {problem}"));
        };
        let (line, column) = (*line, *column);
        if !(1..=text.lines().count() + 1).contains(&line) {
            return Err(format!(
                "line {line} of {} lines: {field}: {message}",
                lines.len()
            ));
        }
        let width = lines[line - 1].chars().count();
        if !(1..=width + 1).contains(&column) {
            return Err(format!(
                "column {column} of a {width}-character line {line}: {field}: {message}"
            ));
        }
        if field.is_empty() || message.trim().is_empty() {
            return Err(format!(
                "empty field or message: {line}:{column}: '{field}': '{message}'"
            ));
        }
        if (line, column) < last {
            return Err(format!("problems out of file order: {e}"));
        }
        last = (line, column);
        fields.push(field.clone());
    }
    Ok(Outcome::Invalid { fields, several })
}
