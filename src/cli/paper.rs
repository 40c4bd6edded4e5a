//! The reference pages: `tethermc paper` reruns the paper's two nominal scenarios and writes
//! the figures equivalent to Figs. 4a-f and 5a-f and a README with every figure the paper
//! states next to tethermc's; `tethermc environment` writes the micro-g budget of the real
//! environment and the Station-to-lab transmissibility; `tethermc variable-g` the crawler's
//! default profile and the shipped crawl campaigns.

use std::path::PathBuf;
use tethermc::report::{environment, paper, variable_g};

#[derive(Debug, clap::Args)]
pub struct PaperArgs {
    /// Output directory
    #[arg(long, value_name = "DIR", default_value = "reports/paper")]
    out: PathBuf,
}

pub fn run(args: &PaperArgs) -> anyhow::Result<()> {
    for path in paper::write(&args.out)? {
        println!("{}", path.display());
    }
    Ok(())
}

#[derive(Debug, clap::Args)]
pub struct EnvironmentArgs {
    /// Output directory
    #[arg(long, value_name = "DIR", default_value = "reports/environment")]
    out: PathBuf,
}

pub fn run_environment(args: &EnvironmentArgs) -> anyhow::Result<()> {
    for path in environment::write(&args.out)? {
        println!("{}", path.display());
    }
    Ok(())
}

#[derive(Debug, clap::Args)]
pub struct VariableGArgs {
    /// Output directory
    #[arg(long, value_name = "DIR", default_value = "reports/variable-g")]
    out: PathBuf,
    /// Where the shipped crawl campaigns (variable-g.toml, crawl-speed.toml) are
    #[arg(long, value_name = "DIR", default_value = "campaigns")]
    campaigns: PathBuf,
}

pub fn run_variable_g(args: &VariableGArgs) -> anyhow::Result<()> {
    for path in variable_g::write(&args.out, &args.campaigns)? {
        println!("{}", path.display());
    }
    Ok(())
}
