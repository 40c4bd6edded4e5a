//! `tethermc reliability`: the failure probability a campaign shows, with its uncertainty.
//!
//! A subset simulation: its estimate, coefficient of variation and interval, the levels and
//! the design point, from `reliability.json`. Any other campaign: each flag's proportion with
//! its Wilson interval, or, with no failure, the one-sided 95 % bound (about 3/n), never 0.

use polars::prelude::*;
use std::path::PathBuf;
use tethermc::campaign::layout::RELIABILITY_FILE;
use tethermc::campaign::reliability::ReliabilityReport;
use tethermc::campaign::Flags;
use tethermc::campaign::{failed_expr, open_tables};
use tethermc::uq::estimate::Estimate;

#[derive(Debug, clap::Args)]
pub struct ReliabilityArgs {
    /// The campaign directory
    dir: PathBuf,
}

pub fn run(args: &ReliabilityArgs) -> anyhow::Result<()> {
    super::warn_if_partial(&args.dir);
    if args.dir.join(RELIABILITY_FILE).is_file() {
        let report = ReliabilityReport::read(&args.dir)
            .map_err(|e| anyhow::anyhow!("{}: {e}", args.dir.join(RELIABILITY_FILE).display()))?;
        print!("{}", subset_text(&report));
    } else {
        print!("{}", monte_carlo_text(&args.dir)?);
    }
    Ok(())
}

/// After a subset simulation's run: its estimate (the first two lines of [`subset_text`])
/// and the command that shows the rest.
pub fn print_estimate(run_dir: &std::path::Path, out_dir: &std::path::Path) {
    if let Ok(r) = ReliabilityReport::read(run_dir) {
        for line in subset_text(&r).lines().take(2) {
            println!("  {line}");
        }
        let me = super::hints::program();
        println!(
            "    {me} reliability {}   # levels and design point",
            out_dir.display()
        );
    }
}

/// The estimate, the levels and the design point of a subset simulation.
fn subset_text(r: &ReliabilityReport) -> String {
    let mut out = format!(
        "subset simulation of g = {}, p0 = {}, {} cases per level: {} runs ({} did not finish, counted as failing)\n",
        r.limit_state_text(),
        r.p0,
        r.cases_per_level,
        r.runs,
        r.errored
    );
    out += &match r.estimate() {
        Some(Estimate::Value {
            probability: p,
            cov,
            low: lo,
            high: hi,
        }) => {
            format!("P(failure) = {p:.3e}, coefficient of variation {cov:.2}, 95 % interval [{lo:.2e}, {hi:.2e}]\n")
        }
        Some(Estimate::Below { upper: bound }) => format!(
            "no level reached failure: P(failure) < {bound:.1e} (p0^levels); a bound, not an estimate\n"
        ),
        None => "no estimate\n".to_string(),
    };
    out += "level  threshold     P(next|this)  gamma  cov    acceptance  runs\n";
    for l in &r.levels {
        let acc = l.acceptance.map_or("-".to_string(), |a| format!("{a:.2}"));
        let shown = |x: Option<f64>, f: fn(f64) -> String| x.map_or("-".to_string(), f);
        out += &format!(
            "{:>5}  {:>12}  {:>12.4}  {:>5.2}  {:>5}  {:>10}  {:>5}\n",
            l.level,
            shown(l.threshold, |t| format!("{t:.5e}")),
            l.p_conditional,
            l.gamma,
            shown(l.cov, |c| format!("{c:.3}")),
            acc,
            l.runs
        );
    }
    if let Some(d) = &r.design_point {
        let what = if d.failed {
            "most probable failing case"
        } else {
            "no case failed; closest to failing"
        };
        out += &format!(
            "design point ({what}): case {}, g = {}, beta = ||u|| = {:.3}\n",
            d.case_id,
            d.limit_state
                .map_or("- (did not finish)".to_string(), |g| format!("{g:.4e}")),
            d.beta
        );
        for (name, value, u) in &d.inputs {
            out += &format!("  {name:<24} {value:>14.6e}  (u = {u:+.3})\n");
        }
    }
    out
}

/// Each flag's failure probability in a plain campaign (all rows count: a case that did not
/// finish fails).
fn monte_carlo_text(dir: &std::path::Path) -> anyhow::Result<String> {
    let tables = open_tables(dir)?;
    let mut sums = vec![len().alias("cases"), failed_expr().sum().alias("failed")];
    for name in Flags::NAMES {
        sums.push(col(name).fill_null(lit(false)).sum().alias(name));
    }
    let totals = tables.cases.clone().select(sums).collect()?;
    let count = |name: &str| -> anyhow::Result<u64> {
        Ok(totals
            .column(name)?
            .cast(&DataType::UInt64)?
            .u64()?
            .get(0)
            .unwrap_or(0))
    };
    let n = count("cases")?;
    let mut out = format!("{n} independent cases: each failure's probability, 95 %\n");
    for name in std::iter::once("failed").chain(Flags::NAMES) {
        let k = count(name)?;
        let line = match Estimate::monte_carlo(k, n) {
            Some(Estimate::Value {
                probability,
                low,
                high,
                ..
            }) => {
                format!("{probability:.3e} [{low:.2e}, {high:.2e}] ({k} of {n}, Wilson)")
            }
            Some(Estimate::Below { upper }) => {
                format!("< {upper:.2e} (none of {n}; one-sided 95 % bound)")
            }
            None => "no cases".to_string(),
        };
        out += &format!("  {name:<18} {line}\n");
    }
    Ok(out)
}
