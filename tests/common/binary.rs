//! Driving the real `tethermc` binary from the report tests: a command, its output, a
//! campaign run and a query's rows with numbers as the reports print them; a small crawl
//! campaign.

use std::path::Path;
use std::process::{Command, Output};
use tethermc::report::number;

pub fn tethermc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tethermc"))
        .args(args)
        .output()
        .expect("cannot start tethermc")
}

/// The stdout of a command that succeeded.
pub fn ok(out: Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    String::from_utf8(out.stdout).unwrap()
}

/// `tethermc run FILE --out DIR --quiet`, which must run every case or report those it could
/// not (exit 0 or 1).
pub fn run_campaign(file: &Path, dir: &Path) {
    let run = tethermc(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(run.status.code().is_some_and(|c| c <= 1), "{run:?}");
}

/// `tethermc query DIR SQL --format csv`, as rows of fields (no field here has a comma).
pub fn query_csv(dir: &Path, sql: &str) -> Vec<Vec<String>> {
    let text = ok(tethermc(&[
        "query",
        dir.to_str().unwrap(),
        sql,
        "--format",
        "csv",
    ]));
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

/// A CSV field as the reports print it: floats (written with a '.' or an exponent) through
/// `number`, nulls as "—", integers and names as they are.
pub fn formatted(field: &str) -> String {
    match field.parse::<f64>() {
        Ok(x) if field.contains(['.', 'e']) => number(x),
        _ if field.is_empty() => "—".to_string(),
        _ => field.to_string(),
    }
}

/// Crawl cases under exact gravity, of dispersed crawl speed and accelerometer bias.
pub const CRAWL_CAMPAIGN: &str = r#"
name = "crawl-test"
scenario = "crawl"
cases = 3
seed = 21
[environment]
exact_gravity = true
[dispersions]
crawl_speed_m_s = { dist = "uniform", low = 0.3, high = 0.6 }
accel_bias_g = { dist = "normal", mean = 0, sd = 1e-9 }
[traces]
nominal = false
failed_max = 0
worst = 0
"#;
