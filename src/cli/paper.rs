//! `tethermc paper`: reruns the paper's two nominal scenarios and writes the figures equivalent
//! to Figs. 4a-f and 5a-f and a README with every figure the paper states next to tethermc's.

use std::path::PathBuf;
use tethermc::report::paper;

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
