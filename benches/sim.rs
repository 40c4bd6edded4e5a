//! Single-thread cost of the nominal runs at rtol 1e-9, tracing off (events and metrics on),
//! in each environment: Hill's equations (the paper), exact gravity on a circular reference
//! orbit and on an elliptic one (which solves Kepler's equation at each evaluation), and air
//! drag with either gravity, and the Station's random forcing. Prints figures; asserts nothing about time. Run with `cargo bench
//! --bench sim`.

use std::hint::black_box;
use std::time::Instant;

use tethermc::campaign::usage::thread_cpu_s;
use tethermc::physics::dynamics::Model;
use tethermc::physics::integrator::fused_available;
use tethermc::physics::params::{Params, Scenario};
use tethermc::physics::recorder::NullRecorder;
use tethermc::physics::scenario::initial_condition;
use tethermc::physics::sim::{simulate, SimOptions};

/// What an environment sets on the nominal parameters.
type Setting = fn(&mut Params);

/// The environments measured: a name and its setting.
const ENVIRONMENTS: [(&str, Setting); 6] = [
    ("hill", |_| {}),
    ("exact", |p| p.exact_gravity = true),
    ("exact e=0.001", |p| {
        p.exact_gravity = true;
        p.eccentricity = 0.001;
    }),
    ("hill+drag", |p| p.drag = true),
    ("exact+drag", |p| {
        p.exact_gravity = true;
        p.drag = true;
    }),
    // 1 N rms of crew activity over 0.01-1 Hz: 128 sinusoids, and steps that resolve 1 Hz.
    ("hill+crew", |p| p.station_psd_n2_per_hz = 1.0),
];

/// The best of five batches of `reps` calls of `f`, in thread CPU seconds per call.
fn best_cpu_s(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let cpu = thread_cpu_s();
        for _ in 0..reps {
            f();
        }
        best = best.min((thread_cpu_s() - cpu) / reps as f64);
    }
    best
}

/// CPU time of one right-hand-side evaluation alone, at the scenario's initial state.
fn ns_per_rhs(p: &Params, scenario: Scenario) -> f64 {
    let model = Model::new(p).with_station_forcing(p, 0, 0);
    let ic = initial_condition(p, scenario, &model);
    let mut dy = ic.y;
    let mut t = 0.0;
    let reps = 200_000;
    1e9 * best_cpu_s(reps, || {
        t += 1e-3;
        black_box(model.rhs(&ic.mode, black_box(t), black_box(&ic.y), &mut dy));
    })
}

fn main() {
    let path = if fused_available() {
        "AVX2+FMA copy of the step"
    } else {
        "portable step (no AVX2+FMA on this CPU)"
    };
    println!("integrator arithmetic: {path}");
    println!(
        "{:<16} {:<14} {:>10} {:>9} {:>9} {:>8} {:>12} {:>12} {:>12}",
        "scenario",
        "environment",
        "rhs_evals",
        "accepted",
        "rejected",
        "ns/rhs",
        "ns/rhs_eval",
        "ms/run_cpu",
        "ms/run_wall"
    );
    for scenario in [Scenario::Deployment, Scenario::Stationkeeping] {
        for (environment, set) in ENVIRONMENTS {
            let mut p = Params::nominal(scenario);
            set(&mut p);
            run_row(&p, scenario, environment);
        }
    }
    println!("ns/rhs: one evaluation alone; ns/rhs_eval: a run's CPU time over its evaluations");
}

/// One line of the table: the run's statistics and its cost, batches of about 0.2 s.
fn run_row(p: &Params, scenario: Scenario, environment: &str) {
    let opts = SimOptions::for_scenario(scenario);
    let first = simulate(p, scenario, &opts, &mut NullRecorder).expect("nominal run");
    let once = Instant::now();
    simulate(p, scenario, &opts, &mut NullRecorder).unwrap();
    let reps = ((0.2 / once.elapsed().as_secs_f64()) as usize).max(5);
    let (mut best_cpu, mut best_wall) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..5 {
        let (wall, cpu) = (Instant::now(), thread_cpu_s());
        for _ in 0..reps {
            black_box(simulate(black_box(p), scenario, &opts, &mut NullRecorder).unwrap());
        }
        best_cpu = best_cpu.min((thread_cpu_s() - cpu) / reps as f64);
        best_wall = best_wall.min(wall.elapsed().as_secs_f64() / reps as f64);
    }
    let m = &first.metrics;
    println!(
        "{:<16} {:<14} {:>10} {:>9} {:>9} {:>8.1} {:>12.1} {:>12.3} {:>12.3}",
        scenario.name(),
        environment,
        m.rhs_evals,
        m.steps,
        m.rejected_steps,
        ns_per_rhs(p, scenario),
        best_cpu * 1e9 / m.rhs_evals as f64,
        best_cpu * 1e3,
        best_wall * 1e3
    );
}
