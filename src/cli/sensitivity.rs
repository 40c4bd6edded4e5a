//! What `tethermc run` says of a `[sensitivity]` campaign: the design's size before the run,
//! the Sobol' indices after it.

use super::table::{aligned, significant};
use std::path::Path;
use tethermc::campaign::layout::SENSITIVITY_FILE;
use tethermc::campaign::spec::Campaign;
use tethermc::campaign::store::sensitivity::read_sensitivity;

/// The Saltelli design's count of cases, before the run.
pub fn print_design(c: &Campaign) {
    if let (Some(d), Some(s)) = (c.saltelli_design(), &c.sensitivity) {
        let part = if c.cases < d.runs() {
            format!(", of which the first {} run", c.cases)
        } else {
            String::new()
        };
        println!(
            "sensitivity: a Saltelli design of {} base rows x ({} inputs + 2) = {} cases{part} \
             ({}), indices of {}",
            s.base_samples,
            d.inputs,
            d.runs(),
            c.sensitivity_inputs().join(", "),
            s.metrics.join(", ")
        );
    }
}

/// The indices of `DIR/sensitivity.parquet` per metric, with a warning on stderr when base
/// rows were left out for an errored case.
pub fn print_indices(dir: &Path) -> anyhow::Result<()> {
    let rows = read_sensitivity(&dir.join(SENSITIVITY_FILE))?;
    let mut metrics: Vec<&str> = rows.iter().map(|r| r.metric.as_str()).collect();
    metrics.dedup();
    for metric in metrics {
        let of: Vec<_> = rows.iter().filter(|r| r.metric == metric).collect();
        let (complete, incomplete) = (of[0].complete_rows, of[0].incomplete_rows);
        if incomplete > 0 {
            eprintln!(
                "warning: sensitivity of {metric}: {incomplete} of {} base rows have a case \
                 without a value (errored, timed out or rejected); the indices use the \
                 {complete} complete rows",
                complete + incomplete
            );
        }
        if of.iter().all(|r| r.numbers[0].is_none()) {
            println!(
                "Sobol' indices of {metric}: none ({complete} complete base rows; they need at \
                 least 2 and a metric that varies)"
            );
            continue;
        }
        let shown = |v: Option<f64>| v.map_or("-".to_string(), |v| significant(v, 3));
        let interval = |lo: Option<f64>, hi: Option<f64>| format!("[{}, {}]", shown(lo), shown(hi));
        let mut table = vec![["input", "S1", "95 %", "ST", "95 %"]
            .map(String::from)
            .to_vec()];
        for r in &of {
            let n = r.numbers;
            table.push(vec![
                r.input.clone(),
                shown(n[0]),
                interval(n[1], n[2]),
                shown(n[3]),
                interval(n[4], n[5]),
            ]);
        }
        println!("Sobol' indices of {metric} ({complete} base rows):");
        print!("{}", aligned(&table, &[false, true, false, true, false]));
    }
    Ok(())
}
