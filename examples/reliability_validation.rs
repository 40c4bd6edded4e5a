//! The reliability validation: subset simulation on the problems whose probability is known
//! exactly and Sobol' indices of the Ishigami function, repeated over many seeds, written to
//! `reports/reliability/README.md` (run by `scripts/validate-reliability.sh`).

use std::fmt::Write as _;
use tethermc::uq::ishigami::{exact_indices, ishigami_check};
use tethermc::uq::problems::{problems, repeat, Repeats};
use tethermc::uq::subset::Settings;

/// Repeats for the estimator's spread and bias (the 100) and for the intervals'
/// coverage (its 200).
const SPREAD_REPEATS: usize = 100;
const COVERAGE_REPEATS: usize = 200;
/// Ishigami: seeds at the N = 2^13, and more seeds at 2^10.
const ISHIGAMI: [(u64, u64); 2] = [(1 << 13, 30), (1 << 10, 100)];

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
    page += &subset_table();
    page += &ishigami_table();
    std::fs::write(&out, page)?;
    eprintln!("wrote {out}");
    Ok(())
}

/// The subset simulation table and what it shows.
fn subset_table() -> String {
    let mut t = String::from(SUBSET_INTRO);
    t += "| problem | exact P | bias | CoV measured | CoV reported | runs (mean, most) | 95 % coverage |\n";
    t += "|---|---|---|---|---|---|---|\n";
    let mut ratios = Vec::new();
    for p in problems() {
        let spread = repeat(&p, &SETTINGS, 1, SPREAD_REPEATS);
        let cover = repeat(&p, &SETTINGS, 10_001, COVERAGE_REPEATS);
        writeln!(t, "{}", subset_row(p.name, p.exact, &spread, &cover)).unwrap();
        ratios.push(spread.cov_measured / spread.cov_reported);
        eprintln!("{}: {spread:?} {cover:?}", p.name);
    }
    let (lo, hi) = ratios
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
    writeln!(
        t,
        "\nThe measured spread is {lo:.2} to {hi:.2} times the reported coefficient of variation: \
         the reported one sums the levels' variances as if the levels were independent, and \
         each level starts from the last one's samples."
    )
    .unwrap();
    t
}

fn subset_row(name: &str, exact: f64, spread: &Repeats, cover: &Repeats) -> String {
    let mark = |ok: bool| if ok { "" } else { " (misses)" };
    format!(
        "| {name} | {exact:.4e} | {:+.1} %{} | {:.2}{} | {:.2} | {:.0}, {}{} | {:.0} %{} |",
        100.0 * spread.bias,
        mark(spread.bias.abs() < 0.1),
        spread.cov_measured,
        mark(spread.cov_measured <= 0.3),
        spread.cov_reported,
        spread.runs_mean,
        spread.runs_max,
        mark(spread.runs_max <= 6000),
        100.0 * cover.coverage,
        mark(cover.coverage >= 0.9),
    )
}

/// The Ishigami table: the largest error of the six indices and the intervals' coverage.
fn ishigami_table() -> String {
    let (s1, st) = exact_indices();
    let mut t = format!(
        "\n## Sobol' indices: Ishigami (a = 7, b = 0.1)\n\nExact: S1 = {:.4}, {:.4}, {:.4}; ST = {:.4}, {:.4}, {:.4}. \
         Saltelli design on scrambled Sobol' points, first order by Saltelli 2010, total by \
         Jansen 1999, 95 % percentile bootstrap intervals over the base rows. Target: every \
         index within 0.02 at N = 2^13.\n\n",
        s1[0], s1[1], s1[2], st[0], st[1], st[2]
    );
    t += "| N | seeds | largest error, worst seed | mean of the largest errors | intervals holding the exact index |\n|---|---|---|---|---|\n";
    for (n, seeds) in ISHIGAMI {
        let checks: Vec<_> = (1..=seeds).map(|s| ishigami_check(s, n)).collect();
        let worst = checks.iter().map(|c| c.max_error()).fold(0.0, f64::max);
        let mean = checks.iter().map(|c| c.max_error()).sum::<f64>() / seeds as f64;
        let covered: usize = checks.iter().map(|c| c.covered()).sum();
        let mark = if n == 1 << 13 && worst > 0.02 {
            " (misses)"
        } else {
            ""
        };
        writeln!(
            t,
            "| 2^{} | {seeds} | {worst:.4}{mark} | {mean:.4} | {covered} of {} |",
            n.trailing_zeros(),
            6 * seeds
        )
        .unwrap();
        eprintln!("Ishigami N = {n}: worst {worst}, mean {mean}, covered {covered}");
    }
    t += "\nThe first 1,024 unscrambled Sobol' points equal scipy's (the same Joe-Kuo direction \
          numbers) bit for bit: `tests/val_sobol.rs`.\n";
    t
}

const HEADER: &str = "# Reliability and sensitivity: the estimators against exact answers

Written by `scripts/validate-reliability.sh` (`cargo run --example reliability_validation`):
do not edit by hand. \"(misses)\" marks a figure that does not meet the target issue 22 set.
The tether's own check, subset simulation against 10^6 Monte Carlo cases of
`campaigns/slack-rare.toml`, is in [slack-rare.md](slack-rare.md).
";

const SUBSET_INTRO: &str = "
## Subset simulation at P = 1e-6

`src/uq/subset.rs` with p0 = 0.1 and 1,000 cases per level: conditional sampling
(Papaioannou et al. 2015) with the proposal scale adapted after each step of the chains, on
limit states in standard normal space whose failure probability is known in closed form.
Targets: bias under 10 % and a coefficient of variation of at most 0.3 over 100 seeds, from
at most 6,000 runs; the 95 % interval holding the exact value in at least 90 % of 200 repeats.

- bias: the mean of 100 estimates (seeds 1-100) over the exact value, minus 1;
- CoV measured: their standard deviation over their mean; CoV reported: the mean of the
  coefficients of variation the runs report (Au & Beck 2001, with the chains' correlation);
- coverage: the share of 200 runs (seeds 10,001-10,200) whose log-normal 95 % interval holds
  the exact value.

";
