//! The crawler against closed forms (MODEL.md, "The crawler"): the steady acceleration of a
//! lab held off the orbit centre, the C.M. left alone by the crawler, the trim with a perfect
//! and with a biased accelerometer, and the libration a radial crawl drives by Coriolis.

#[path = "common/fixed_run.rs"]
#[allow(dead_code)]
mod fixed_run;

use fixed_run::{fixed_mode, opts};
use tethermc::physics::constants::vel_x;
use tethermc::physics::crawler::Move;
use tethermc::physics::dynamics::{Gravity, Model};
use tethermc::physics::metrics::Metrics;
use tethermc::physics::params::{Params, Scenario};
use tethermc::physics::recorder::{MemoryRecorder, Sample};
use tethermc::physics::scenario::{place, static_configuration, InitialCondition};
use tethermc::physics::sim::{
    simulate, CaseSeed, Initial, PerfectSensor, RunResult, SimOptions, Simulation, Unwatched,
};

/// Runs `p` in `scenario` for `duration_s`, sampled every `every_s`.
fn run(p: &Params, scenario: Scenario, duration_s: f64, every_s: f64) -> (Metrics, Vec<Sample>) {
    let (r, samples) = run_to_end(p, scenario, duration_s, every_s);
    (r.metrics, samples)
}

fn run_to_end(
    p: &Params,
    scenario: Scenario,
    duration_s: f64,
    every_s: f64,
) -> (RunResult, Vec<Sample>) {
    let o = SimOptions {
        duration_s,
        ..SimOptions::for_scenario(scenario)
    };
    let mut rec = MemoryRecorder::every(every_s);
    let r = simulate(p, scenario, &o, &mut rec).unwrap();
    (r, rec.samples)
}

/// The lab's distance from the C.M. along z_B (up the tether, toward m3: positive above it).
fn lab_above_cm_m(p: &Params, s: &Sample) -> f64 {
    let m = [p.m1_kg, p.m2_kg, p.m3_kg];
    let cm =
        [0, 1].map(|c| (0..3).map(|i| m[i] * s.position_m[i][c]).sum::<f64>() / p.total_mass_kg());
    let up = [
        s.position_m[2][0] - s.position_m[0][0],
        s.position_m[2][1] - s.position_m[0][1],
    ];
    let span = up[0].hypot(up[1]);
    ((s.position_m[1][0] - cm[0]) * up[0] + (s.position_m[1][1] - cm[1]) * up[1]) / span
}

/// The static equilibrium with the crawler parked at `s_m`, run for 300 s with the reels
/// locked: the lab's along-tether reading and its height above the frame's origin (the orbit
/// centre, Eq. 1) at the end.
fn held_at(p: &Params, s_m: f64) -> (f64, f64) {
    let cfg = static_configuration(p, [p.l_sk1_m + s_m, p.l_sk2_m - s_m]);
    let mut mode = fixed_mode([false; 2]);
    mode.control.crawl = Move::parked(s_m);
    let ic = InitialCondition {
        t_s: 0.0,
        y: place(p, &cfg, 0.0, 0.0),
        mode,
    };
    let mut rec = MemoryRecorder::every(100.0);
    Simulation {
        params: p,
        initial: Initial::Condition(Box::new(ic)),
        options: opts(300.0, 1e-10),
        sensor: &mut PerfectSensor,
        recorder: &mut rec,
        watchdog: &Unwatched,
        case: CaseSeed::default(),
        slack_grace_s: 0.0,
    }
    .run()
    .unwrap();
    let last = rec.samples.last().unwrap();
    (last.accel_along_across_g[0], -last.position_m[1][1])
}

#[test]
fn val_a_lab_held_off_the_orbit_centre_feels_three_omega_squared_d() {
    let mut p = Params::nominal(Scenario::Stationkeeping);
    let w = p.omega_rad_s();
    let g0 = tethermc::physics::constants::G0_M_S2;
    // From 1 m to 8.6 km above the orbit centre (the lab cannot pass within 100 m of m3), and
    // below it.
    let offsets_m = [1.05, 10.5, 105.0, 1_050.0, 8_990.0, -500.0];
    for s in offsets_m {
        let (along_g, d_m) = held_at(&p, s);
        let want = 3.0 * w * w * d_m / g0;
        assert!(
            (along_g / want - 1.0).abs() < 1e-3,
            "Hill, s {s}: {along_g} vs {want}"
        );
        println!(
            "Hill, d = {d_m:.2} m: {along_g:.6e} g, {:.1e} off 3 Omega^2 d",
            along_g / want - 1.0
        );
        assert!(
            d_m.abs() > 0.9 * s.abs() && d_m.abs() < s.abs(),
            "s {s}: d {d_m}"
        );
    }
    // Exact gravity: the reading is the field the lab is held against, -f(z), which departs
    // from 3 Omega^2 d by O(d/a).
    p.exact_gravity = true;
    let Gravity::Exact(orbit) = Model::new(&p).gravity else {
        unreachable!()
    };
    let at = orbit.circular();
    for s in offsets_m {
        let (along_g, d_m) = held_at(&p, s);
        let field_g = -at.accel(0.0, -d_m, 0.0, 0.0)[1] / g0;
        assert!(
            (along_g / field_g - 1.0).abs() < 1e-6,
            "exact, s {s}: {along_g} vs {field_g}"
        );
        let hill = 3.0 * w * w * d_m / g0;
        assert!((along_g / hill - 1.0).abs() < 3.0 * d_m.abs() / p.orbit_radius_m());
    }
}

/// The crawl scenario with an excursion to 1e-3 g at `speed_m_s`, from 500 s, held 1,000 s.
fn crawl_params(speed_m_s: f64) -> Params {
    let mut p = Params::nominal(Scenario::Crawl);
    p.crawler.crawl_speed_m_s = speed_m_s;
    p.crawler.profile1_start_s = 500.0;
    p.crawler.profile1_hold_s = 1_000.0;
    p
}

#[test]
fn val_crawling_leaves_the_cm_at_rest() {
    // Internal forces only: under Hill's equations the C.M. of a system at rest stays put.
    let p = crawl_params(1.0);
    let (r, samples) = run_to_end(&p, Scenario::Crawl, 9_000.0, 50.0);
    assert!(
        r.metrics.crawl.unwrap().travel_m > 5_000.0,
        "{:?}",
        r.metrics.crawl
    );
    let mass = [p.m1_kg, p.m2_kg, p.m3_kg];
    let worst = samples
        .iter()
        .map(|s| {
            let cm = [0, 1].map(|c| (0..3).map(|i| mass[i] * s.position_m[i][c]).sum::<f64>());
            cm[0].hypot(cm[1]) / p.total_mass_kg()
        })
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "the C.M. moved {worst} m");
    let y = r.final_state;
    let v =
        [0, 1].map(|c| (0..3).map(|i| mass[i] * y[vel_x(i) + c]).sum::<f64>() / p.total_mass_kg());
    assert!(v[0].hypot(v[1]) < 1e-12, "the C.M. moves at {v:?} m/s");
    // Not for want of motion: the lab went up 2.8 km and came back.
    let highest = samples
        .iter()
        .map(|s| -s.position_m[1][1])
        .fold(0.0, f64::max);
    assert!(highest > 2_500.0, "{highest}");
}

/// The mistrimmed case: m1 1 % heavy with l_sk2 trimmed to it, the dampers not, run
/// 30,000 s so that the libration of the start has decayed (e^(-K Omega t) = 1e-8).
fn mistrimmed(trim: bool) -> Params {
    let mut p = Params::nominal(Scenario::Stationkeeping);
    p.m1_kg = 91_506.0;
    p.l_sk2_m = 9_180.9;
    p.crawler.trim = trim;
    p.crawler.trim_dead_band_g = 1e-12;
    p.crawler.trim_max_moves = 30.0;
    p
}

#[test]
fn val_trim_with_a_perfect_accelerometer_nulls_a_mistrimmed_lab() {
    let (untrimmed, _) = run(&mistrimmed(false), Scenario::Stationkeeping, 30_000.0, 1e4);
    let qs = |m: &Metrics| m.residual_accel_qs_rms_g.unwrap();
    assert!(qs(&untrimmed) > 1e-8, "{}", qs(&untrimmed));
    let (trimmed, _) = run(&mistrimmed(true), Scenario::Stationkeeping, 30_000.0, 1e4);
    let c = trimmed.crawl.unwrap();
    assert!(
        qs(&trimmed) < 1e-11,
        "{} after {} moves",
        qs(&trimmed),
        c.trim_moves
    );
    // Centimetres of crawl, not metres.
    assert!(c.travel_m < 1.0, "{c:?}");
}

#[test]
fn val_trim_with_a_biased_accelerometer_ends_at_its_bias() {
    // The trim nulls the reading, truth + b: the lab is left at -b, within the noise averaged
    // over a window, N/sqrt(2 W), and can do no better.
    let b_g = 2e-9;
    let noise = 5e-9;
    let mut p = mistrimmed(true);
    p.crawler.accel_bias_g = b_g;
    p.crawler.accel_noise_g_rt_hz = noise;
    p.crawler.trim_dead_band_g = 3e-10;
    let sigma_avg_g = noise / (2.0 * p.crawler.trim_window_s).sqrt();
    for case_id in 0..4 {
        let o = SimOptions {
            duration_s: 30_000.0,
            ..SimOptions::for_scenario(Scenario::Stationkeeping)
        };
        let r = Simulation {
            params: &p,
            initial: Initial::Scenario(Scenario::Stationkeeping),
            options: o,
            sensor: &mut PerfectSensor,
            recorder: &mut MemoryRecorder::events_only(),
            watchdog: &Unwatched,
            case: CaseSeed { seed: 7, case_id },
            slack_grace_s: 0.0,
        }
        .run()
        .unwrap();
        let mean = r.metrics.residual_accel_mean_g;
        // The dead band and four averaged sds of noise on either side.
        let margin = 3e-10 + 4.0 * sigma_avg_g;
        assert!(
            (mean - b_g).abs() < margin,
            "case {case_id}: {mean} vs {b_g} +- {margin}"
        );
    }
}

#[test]
fn val_a_slow_crawl_drives_the_coriolis_libration() {
    // d/dt (I (theta' - Omega)) = -3 Omega^2 I theta: a crawl that changes I at I' = 2 m2 r2 v
    // (r2 the lab's distance from the C.M.) holds theta at I'/(3 Omega I) when it is slow
    // against the libration (v << sqrt(3) Omega r2 = 5 m/s at 1e-3 g).
    let v = 0.2;
    let p = crawl_params(v);
    let (m, samples) = run(&p, Scenario::Crawl, 16_000.0, 50.0);
    let c = m.crawl.unwrap();
    assert_eq!(
        (m.slack_events_1, m.slack_events_2, c.slack_events),
        (0, 0, 0)
    );
    assert_eq!(c.targets_missed, 0, "{c:?}");
    let mass = [p.m1_kg, p.m2_kg, p.m3_kg];
    let w = p.omega_rad_s();
    let mut checked = 0;
    let mut worst: f64 = 0.0;
    for s in samples
        .iter()
        .filter(|s| s.crawl_speed_m_s == v && s.t_s > 8_000.0)
    {
        let cm = [0, 1]
            .map(|k| (0..3).map(|i| mass[i] * s.position_m[i][k]).sum::<f64>() / p.total_mass_kg());
        let inertia: f64 = (0..3)
            .map(|i| {
                mass[i] * (s.position_m[i][0] - cm[0]).powi(2)
                    + mass[i] * (s.position_m[i][1] - cm[1]).powi(2)
            })
            .sum();
        let r2 = lab_above_cm_m(&p, s);
        let want_deg = (2.0 * p.m2_kg * r2 * v / (3.0 * w * inertia)).to_degrees();
        worst = worst.max((s.theta_deg / want_deg - 1.0).abs());
        assert!(
            (s.theta_deg / want_deg - 1.0).abs() < 0.2,
            "t {}: {} vs {want_deg}",
            s.t_s,
            s.theta_deg
        );
        checked += 1;
    }
    assert!(checked > 50, "{checked} samples in the cruise");
    println!(
        "Coriolis libration: {checked} samples within {:.1} % of the estimate",
        100.0 * worst
    );
}

#[test]
fn a_deployment_trims_only_once_its_transition_has_ended() {
    let mut p = Params::nominal(Scenario::Deployment);
    p.crawler.trim = true;
    let (m, samples) = run(&p, Scenario::Deployment, 20_000.0, 20.0);
    let end_s = m.transition_end_s.expect("the transition ends");
    let c = m.crawl.unwrap();
    assert!(c.trim_moves > 0 && c.travel_m > 0.0, "{c:?}");
    let first_move_s = samples
        .iter()
        .find(|s| s.crawl_m != 0.0)
        .map(|s| s.t_s)
        .unwrap();
    // Not before the transition's end, its settling time and a window.
    let earliest_s = end_s + p.crawler.trim_settle_s + p.crawler.trim_window_s;
    assert!(first_move_s > earliest_s, "{first_move_s} vs {earliest_s}");
}
