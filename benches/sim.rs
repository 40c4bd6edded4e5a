//! Single-thread cost of the nominal runs at rtol 1e-9, tracing off (events and metrics on).
//! Prints figures; asserts nothing about time. Run with `cargo bench --bench sim`.

use std::hint::black_box;
use std::time::Instant;

use tethermc::campaign::usage::thread_cpu_s;
use tethermc::physics::integrator::fused_available;
use tethermc::physics::params::{Params, Scenario};
use tethermc::physics::recorder::NullRecorder;
use tethermc::physics::sim::{simulate, SimOptions};

fn main() {
    let path = if fused_available() {
        "AVX2+FMA copy of the step"
    } else {
        "portable step (no AVX2+FMA on this CPU)"
    };
    println!("integrator arithmetic: {path}");
    println!(
        "{:<16} {:>10} {:>9} {:>9} {:>12} {:>12} {:>12}",
        "scenario", "rhs_evals", "accepted", "rejected", "ns/rhs_eval", "ms/run_cpu", "ms/run_wall"
    );
    for scenario in [Scenario::Deployment, Scenario::Stationkeeping] {
        let p = Params::nominal(scenario);
        let opts = SimOptions::for_scenario(scenario);
        let first = simulate(&p, scenario, &opts, &mut NullRecorder).expect("nominal run");
        // Batches of about 0.2 s; the best of five, in thread CPU time and in wall time.
        let once = Instant::now();
        simulate(&p, scenario, &opts, &mut NullRecorder).unwrap();
        let reps = ((0.2 / once.elapsed().as_secs_f64()) as usize).max(5);
        let (mut best_cpu, mut best_wall) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..5 {
            let (wall, cpu) = (Instant::now(), thread_cpu_s());
            for _ in 0..reps {
                black_box(simulate(black_box(&p), scenario, &opts, &mut NullRecorder).unwrap());
            }
            best_cpu = best_cpu.min((thread_cpu_s() - cpu) / reps as f64);
            best_wall = best_wall.min(wall.elapsed().as_secs_f64() / reps as f64);
        }
        let m = &first.metrics;
        println!(
            "{:<16} {:>10} {:>9} {:>9} {:>12.1} {:>12.3} {:>12.3}",
            scenario.name(),
            m.rhs_evals,
            m.steps,
            m.rejected_steps,
            best_cpu * 1e9 / m.rhs_evals as f64,
            best_cpu * 1e3,
            best_wall * 1e3
        );
    }
}
