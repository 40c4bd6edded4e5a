//! Single-thread cost of the nominal runs at rtol 1e-9, tracing off (events and metrics on).
//! Prints figures; asserts nothing about time. Run with `cargo bench --bench sim`.

use std::hint::black_box;
use std::time::Instant;
use tethermc::physics::params::{Params, Scenario};
use tethermc::physics::recorder::NullRecorder;
use tethermc::physics::sim::{simulate, SimOptions};

fn main() {
    println!(
        "{:<16} {:>10} {:>9} {:>9} {:>12} {:>11}",
        "scenario", "rhs_evals", "accepted", "rejected", "ns/rhs_eval", "ms/run"
    );
    for scenario in [Scenario::Deployment, Scenario::Stationkeeping] {
        let p = Params::nominal(scenario);
        let opts = SimOptions::for_scenario(scenario);
        let first = simulate(&p, scenario, &opts, &mut NullRecorder).expect("nominal run");
        // Repeat for at least a second of wall time; report the best of five batches.
        let once = Instant::now();
        simulate(&p, scenario, &opts, &mut NullRecorder).unwrap();
        let per_run = once.elapsed().as_secs_f64();
        let reps = ((0.2 / per_run) as usize).max(5);
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let t = Instant::now();
            for _ in 0..reps {
                black_box(simulate(black_box(&p), scenario, &opts, &mut NullRecorder).unwrap());
            }
            best = best.min(t.elapsed().as_secs_f64() / reps as f64);
        }
        let m = &first.metrics;
        println!(
            "{:<16} {:>10} {:>9} {:>9} {:>12.1} {:>11.3}",
            scenario.name(),
            m.rhs_evals,
            m.steps,
            m.rejected_steps,
            best * 1e9 / m.rhs_evals as f64,
            best * 1e3
        );
    }
}
