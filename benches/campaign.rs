//! Campaign throughput: the deployment-dispersion campaign (20,000-s deployments) at 1 and 2
//! threads, the parallel speed-up, the share of wall time spent writing tables (waiting for
//! the writer, closing the tables, the summary) and the fixed cost of the traced re-runs.
//! Prints figures; asserts nothing about time. `cargo bench --bench campaign [-- CASES]`.

use tethermc::campaign::runner::{run_campaign, RunSettings};
use tethermc::campaign::spec::Campaign;

fn main() {
    let cases: u64 = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(10_000);
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("campaigns/deployment-dispersion.toml");
    let mut campaign = Campaign::load(&path).expect("shipped campaign loads");
    campaign.cases = cases;
    let dir = tempfile::tempdir().expect("temp dir");
    println!(
        "{:<8} {:>7} {:>9} {:>10} {:>9} {:>10} {:>9}",
        "threads", "cases", "wall_s", "cases/s", "speed-up", "writing_%", "traces_s"
    );
    let mut single = None;
    for threads in [1, 2] {
        let settings = RunSettings {
            threads,
            ..RunSettings::new(&dir.path().join(format!("t{threads}")))
        };
        let r = run_campaign(&campaign, &settings).expect("campaign runs");
        let rate = r.cases as f64 / r.wall_s;
        let base = *single.get_or_insert(r.wall_s);
        println!(
            "{:<8} {:>7} {:>9.2} {:>10.0} {:>9.2} {:>10.2} {:>9.2}",
            threads,
            r.cases,
            r.wall_s,
            rate,
            base / r.wall_s,
            100.0 * r.writing_s / r.wall_s,
            r.traces_s
        );
    }
}
