//! The reliability validation: subset simulation on the problems whose probability is known
//! exactly, repeated over many seeds, written to `reports/reliability/README.md` (run by
//! `scripts/validate-reliability.sh`).

use std::fmt::Write as _;
use tethermc::uq::problems::{problems, repeat, Repeats};
use tethermc::uq::subset::Settings;

/// Repeats for the estimator's spread and bias (the 100) and for the intervals'
/// coverage (its 200).
const SPREAD_REPEATS: usize = 100;
const COVERAGE_REPEATS: usize = 200;

const SETTINGS: Settings = Settings {
    p0: 0.1,
    per_level: 1000,
    max_levels: 10,
    seed: 0,
};

fn main() -> std::io::Result<()> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or("reports/reliability/README.md".into());
    let mut page = String::from(HEADER);
    page += "| problem | exact P | bias | CoV measured | CoV reported | runs (most) | 95 % coverage |\n";
    page += "|---|---|---|---|---|---|---|\n";
    for p in problems() {
        let spread = repeat(&p, &SETTINGS, 1, SPREAD_REPEATS);
        let cover = repeat(&p, &SETTINGS, 10_001, COVERAGE_REPEATS);
        writeln!(page, "{}", row(p.name, p.exact, &spread, &cover)).unwrap();
        eprintln!("{}: {spread:?} {cover:?}", p.name);
    }
    page += FOOTER;
    std::fs::write(&out, page)?;
    eprintln!("wrote {out}");
    Ok(())
}

fn row(name: &str, exact: f64, spread: &Repeats, cover: &Repeats) -> String {
    let mark = |ok: bool| if ok { "" } else { " (misses)" };
    format!(
        "| {name} | {exact:.4e} | {:+.1} %{} | {:.2}{} | {:.2} | {}{} | {:.0} %{} |",
        100.0 * spread.bias,
        mark(spread.bias.abs() < 0.1),
        spread.cov_measured,
        mark(spread.cov_measured <= 0.3),
        spread.cov_reported,
        spread.runs_max,
        mark(spread.runs_max <= 6000),
        100.0 * cover.coverage,
        mark(cover.coverage >= 0.9),
    )
}

const HEADER: &str = "# Reliability: the estimators against exact answers

Written by `scripts/validate-reliability.sh` (`cargo run --example reliability_validation`):
do not edit by hand. Subset simulation (`src/uq/subset.rs`) with p0 = 0.1, 1,000 cases per
level, conditional sampling with the proposal scale adapted after each step of the chains,
on limit states in standard normal space whose failure probability is known in closed form.

Targets (issue 22): bias under 10 %, coefficient of variation at most 0.3 over 100 seeds from
at most 6,000 runs, the 95 % interval covering the exact value in at least 90 % of 200
repeats. \"(misses)\" marks a figure that does not meet its target.

- bias: the mean of 100 estimates over the exact value, minus 1 (seeds 1-100).
- CoV measured: their standard deviation over their mean; CoV reported: the mean of the
  coefficient of variation each run reports (Au & Beck 2001, with the chains' correlation,
  summed over levels as if independent).
- coverage: the share of 200 runs (seeds 10,001-10,200) whose log-normal 95 % interval holds
  the exact value.

";

const FOOTER: &str = "
## Reading

- The estimates are unbiased to within their noise, but their spread is 0.42-0.66, not 0.3:
  at p = 1e-6 and p0 = 0.1 six levels are needed, and half the runs need a seventh (6,400
  runs). The chains' correlation (gamma 1-2.5 per level) and the correlation between levels
  that the reported CoV leaves out make the rest.
- The reported CoV is below the measured one by a factor 1.2-1.7: the levels are not
  independent (each starts from the last one's samples). Hence coverage under 90 %, worst on
  the hypersphere, whose failure domain surrounds the origin.
";
