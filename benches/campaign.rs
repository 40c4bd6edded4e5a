//! Campaign throughput: the deployment-dispersion campaign (20,000-s deployments) at 1 and 2
//! threads, the parallel speed-up, and where the CPU went: the cases (sampling included), the
//! traced re-runs, and the writing of parts and tables (the rest of the process's CPU time).
//! Sampling alone is timed apart. Also the wall seconds in which writing held the run up.
//! Prints figures; asserts nothing about time. `cargo bench --bench campaign [-- CASES]`.

use std::time::Instant;
use tethermc::campaign::runner::{run_campaign, RunSettings};
use tethermc::campaign::sampling::Sampler;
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

    let sampling = Instant::now();
    let sampler = Sampler::new(&campaign);
    for id in 0..cases {
        std::hint::black_box(sampler.case(id).ok());
    }
    let sampling_s = sampling.elapsed().as_secs_f64();

    println!(
        "{:<7} {:>6} {:>7} {:>7} {:>8} {:>6} {:>6} {:>7} {:>7} {:>10} {:>10}",
        "threads",
        "cases",
        "wall_s",
        "cases/s",
        "speed-up",
        "cpu_s",
        "sim_%",
        "trace_%",
        "write_%",
        "sampling_%",
        "wait_wall%"
    );
    let mut single = None;
    for threads in [1, 2] {
        let settings = RunSettings {
            threads,
            ..RunSettings::new(&dir.path().join(format!("t{threads}")))
        };
        let r = run_campaign(&campaign, &settings).expect("campaign runs");
        let base = *single.get_or_insert(r.wall_s);
        let share = |s: f64| 100.0 * s / r.cpu_s;
        println!(
            "{:<7} {:>6} {:>7.2} {:>7.0} {:>8.2} {:>6.2} {:>6.1} {:>7.1} {:>7.1} {:>10.2} {:>10.1}",
            threads,
            r.cases,
            r.wall_s,
            r.cases as f64 / r.wall_s,
            base / r.wall_s,
            r.cpu_s,
            share(r.simulation_cpu_s),
            share(r.traces_cpu_s),
            share(r.writing_cpu_s),
            share(sampling_s),
            100.0 * r.writing_s / r.wall_s,
        );
    }
}
