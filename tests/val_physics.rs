//! Validation of model 2 against closed-form results and invariants (MODEL.md, "Checks any
//! implementation must pass"). Each test states its tolerance and why.

use std::f64::consts::PI;
#[path = "common/fixed_run.rs"]
mod fixed_run;
use fixed_run::{fixed_mode, opts, run_fixed};
use tethermc::physics::constants::{pos_x, vel_x, G0_M_S2, STATE_LEN};
use tethermc::physics::dynamics::Model;
use tethermc::physics::geometry::State;
use tethermc::physics::params::{Params, Scenario};
use tethermc::physics::recorder::{MemoryRecorder, Sample};
use tethermc::physics::scenario::{
    line_configuration, orbit_centre_offset_m, place, station_keeping_equilibrium,
};
use tethermc::physics::sim::{simulate, SimOptions};

/// Clohessy-Wiltshire solution with x along-track and z toward nadir (radial r = -z).
fn cw(omega: f64, t: f64, x0: f64, z0: f64, vx0: f64, vz0: f64) -> [f64; 4] {
    let (s, c) = (omega * t).sin_cos();
    let (r0, vr0) = (-z0, -vz0);
    let r = (4.0 - 3.0 * c) * r0 + s / omega * vr0 + 2.0 / omega * (1.0 - c) * vx0;
    let x = 6.0 * (s - omega * t) * r0 + x0 - 2.0 / omega * (1.0 - c) * vr0
        + (4.0 * s / omega - 3.0 * t) * vx0;
    let vr = 3.0 * omega * s * r0 + c * vr0 + 2.0 * s * vx0;
    let vx = 6.0 * omega * (c - 1.0) * r0 - 2.0 * s * vr0 + (4.0 * c - 3.0) * vx0;
    [x, -r, vx, -vr]
}

#[test]
fn val_free_masses_follow_clohessy_wiltshire() {
    // Tethers far longer than the separations: both slack, no tension, reels locked.
    let p = Params::nominal(Scenario::Stationkeeping);
    let omega = p.omega_rad_s();
    let mut y: State = [0.0; STATE_LEN];
    let init = [
        [12.0, 30.0, 0.01, -0.02],
        [-5.0, 2.0, -0.03, 0.005],
        [40.0, -25.0, 0.002, 0.04],
    ];
    for (i, s) in init.iter().enumerate() {
        y[pos_x(i)] = s[0];
        y[pos_x(i) + 1] = s[1];
        y[vel_x(i)] = s[2];
        y[vel_x(i) + 1] = s[3];
    }
    let t_end = 1.3 * 2.0 * PI / omega;
    let yf = run_fixed(
        &p,
        y,
        [true, true],
        &opts(t_end, 1e-11),
        &mut MemoryRecorder::default(),
    );
    for (i, s) in init.iter().enumerate() {
        let e = cw(omega, t_end, s[0], s[1], s[2], s[3]);
        let got = [
            yf[pos_x(i)],
            yf[pos_x(i) + 1],
            yf[vel_x(i)],
            yf[vel_x(i) + 1],
        ];
        for c in 0..4 {
            // Positions of hundreds of metres to 1e-6 m, velocities to 1e-9 m/s.
            let tol = if c < 2 { 1e-6 } else { 1e-9 };
            assert!(
                (got[c] - e[c]).abs() < tol,
                "mass {i} comp {c}: {} vs {}",
                got[c],
                e[c]
            );
        }
    }
}

/// Station-keeping equilibrium rotated to `theta_deg`, lengths fixed at l_sk.
fn rotated_equilibrium(p: &Params, theta_deg: f64, eps_m: f64) -> State {
    let cfg = station_keeping_equilibrium(p);
    place(p, &cfg, theta_deg.to_radians(), eps_m)
}

fn jacobi_drift(p: &Params, y: State, duration_s: f64) -> (f64, f64, usize) {
    let model = Model::new(p);
    let mut rec = MemoryRecorder::every(5.0);
    let yf = run_fixed(p, y, [false, false], &opts(duration_s, 1e-11), &mut rec);
    let j0 = model.jacobi_j(&fixed_mode([false; 2]), 0.0, &y);
    let jf = model.jacobi_j(&fixed_mode([false; 2]), duration_s, &yf);
    let scale = rec
        .samples
        .iter()
        .map(|s: &Sample| s.tension_n[0] * s.tension_n[0] * p.l_sk1_m / (2.0 * p.ea1_n))
        .fold(0.0, f64::max);
    let slack = rec.events.len();
    (jf - j0, scale, slack)
}

#[test]
fn val_jacobi_integral_is_conserved_with_dampers_off_and_fixed_lengths() {
    let mut p = Params::nominal(Scenario::Stationkeeping);
    p.dampers_on = false;
    // Libration, lateral and longitudinal motion together: 3 deg, 0.5 m, stretched by 0.3 %.
    let mut y = rotated_equilibrium(&p, 3.0, 0.5);
    for v in y.iter_mut().take(6) {
        *v *= 1.003;
    }
    let (dj, scale, slack) = jacobi_drift(&p, y, 6000.0);
    assert_eq!(slack, 0, "this case stays taut");
    // Relative to the peak elastic energy of tether 1 (~1,000 J): 1e-8.
    eprintln!("Jacobi taut: dJ {dj:e} J, scale {scale} J");
    assert!(
        dj.abs() < 1e-8 * scale,
        "Jacobi drift {dj} J against {scale} J"
    );
}

#[test]
fn val_jacobi_integral_is_conserved_across_slack_episodes() {
    let mut p = Params::nominal(Scenario::Stationkeeping);
    p.dampers_on = false;
    // Stretched by 2 %: the rebound overshoots and both tethers go slack repeatedly.
    let mut y = rotated_equilibrium(&p, 2.0, 0.2);
    for v in y.iter_mut().take(6) {
        *v *= 1.02;
    }
    let (dj, scale, slack) = jacobi_drift(&p, y, 3000.0);
    assert!(slack >= 4, "expected slack episodes, got {slack} events");
    // Event location errors cost (EA/l) stretch^2 at each switch: still below 1e-7.
    eprintln!("Jacobi slack: dJ {dj:e} J, scale {scale} J, {slack} events");
    assert!(
        dj.abs() < 1e-7 * scale,
        "Jacobi drift {dj} J against {scale} J over {slack} events"
    );
}

/// Times where `v` crosses zero upward, by linear interpolation between samples.
fn upward_crossings(t: &[f64], v: &[f64]) -> Vec<f64> {
    (1..v.len())
        .filter(|&k| v[k - 1] < 0.0 && v[k] >= 0.0)
        .map(|k| t[k - 1] + (t[k] - t[k - 1]) * (-v[k - 1]) / (v[k] - v[k - 1]))
        .collect()
}

fn mean_period(c: &[f64]) -> f64 {
    (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64
}

fn libration_period(ea_scale: f64) -> f64 {
    let mut p = Params::nominal(Scenario::Stationkeeping);
    p.dampers_on = false;
    p.ea1_n *= ea_scale;
    p.ea2_n *= ea_scale;
    let y = rotated_equilibrium(&p, 0.5, 0.0);
    let mut rec = MemoryRecorder::every(1.0);
    run_fixed(&p, y, [false, false], &opts(5.0 * 3288.0, 1e-10), &mut rec);
    let t: Vec<f64> = rec.samples.iter().map(|s| s.t_s).collect();
    let th: Vec<f64> = rec.samples.iter().map(|s| s.theta_deg).collect();
    let c = upward_crossings(&t, &th);
    assert!(c.len() >= 4, "{c:?}");
    mean_period(&c)
}

#[test]
fn val_libration_period_has_the_elastic_correction() {
    let p = Params::nominal(Scenario::Stationkeeping);
    let w = p.omega_rad_s();
    let wl = p.omega_l_rad_s();
    let rigid_s = 2.0 * PI / (3.0_f64.sqrt() * w);
    let elastic_s = 2.0 * PI / (3.0 * w * w / (1.0 + 4.0 * w * w / (wl * wl))).sqrt();
    assert!((rigid_s - 3277.6).abs() < 0.1 && (elastic_s - 3288.3).abs() < 0.1);
    // The two formulas differ by 10.7 s; each run must land within 1 s of its own.
    let measured = libration_period(1.0);
    let stiff = libration_period(1000.0);
    eprintln!("libration period: {measured} s (elastic formula {elastic_s}), EA x 1000: {stiff} s (rigid {rigid_s})");
    assert!(
        (measured - elastic_s).abs() < 1.0,
        "elastic tethers: {measured} s vs {elastic_s} s"
    );
    assert!(
        (stiff - rigid_s).abs() < 1.0,
        "EA x 1000: {stiff} s vs {rigid_s} s"
    );
}

#[test]
fn val_longitudinal_frequency_includes_the_coriolis_term() {
    let mut p = Params::nominal(Scenario::Stationkeeping);
    p.dampers_on = false;
    // Stretch the line uniformly (the slow longitudinal mode: m2 stays quasi-static).
    let mut y = rotated_equilibrium(&p, 0.0, 0.0);
    for v in y.iter_mut().take(6) {
        *v *= 1.0005;
    }
    let mut rec = MemoryRecorder::every(0.25);
    run_fixed(&p, y, [false, false], &opts(2300.0, 1e-11), &mut rec);
    let t: Vec<f64> = rec.samples.iter().map(|s| s.t_s).collect();
    let l1: Vec<f64> = rec.samples.iter().map(|s| s.l_m[0]).collect();
    let mean = l1.iter().sum::<f64>() / l1.len() as f64;
    let dev: Vec<f64> = l1.iter().map(|l| l - mean).collect();
    let c = upward_crossings(&t, &dev);
    let omega_measured = 2.0 * PI / mean_period(&c);
    let wl = p.omega_l_rad_s();
    let w = p.omega_rad_s();
    let expected = (wl * wl + w * w).sqrt();
    assert!((expected - 2.738e-2).abs() < 1e-5);
    // The Coriolis term moves the frequency by expected - omega_l = 2.2e-5 rad/s; resolve a
    // quarter of it.
    let coriolis = expected - wl;
    eprintln!(
        "longitudinal: {omega_measured:.7e} rad/s, expected {expected:.7e}, omega_l {wl:.7e}"
    );
    assert!(
        (omega_measured - expected).abs() < 0.25 * coriolis,
        "measured {omega_measured:.7e} rad/s, expected {expected:.7e} (omega_l {wl:.7e})"
    );
}

/// Angular frequency of the ringing of the g-laboratory's accelerometer (its z reading, along
/// the line) after m2 alone is moved 1 cm along the line, reels locked, over `duration_s`.
fn ringing_of_m2_rad_s(p: &Params, duration_s: f64) -> f64 {
    let mut y = rotated_equilibrium(p, 0.0, 0.0);
    y[pos_x(1) + 1] += 0.01;
    let mut rec = MemoryRecorder::every(0.25);
    run_fixed(p, y, [false, false], &opts(duration_s, 1e-10), &mut rec);
    let t: Vec<f64> = rec.samples.iter().map(|s| s.t_s).collect();
    let a: Vec<f64> = rec.samples.iter().map(|s| s.accel_lab_g[1]).collect();
    let mean = a.iter().sum::<f64>() / a.len() as f64;
    let dev: Vec<f64> = a.iter().map(|v| v - mean).collect();
    2.0 * PI / mean_period(&upward_crossings(&t, &dev))
}

#[test]
fn val_fastest_rate_bounds_the_ringing_of_m2() {
    // Moving m2 alone excites both longitudinal modes of the line; its accelerometer sees the
    // fast one ((0.125/0.027)^2 = 21 times the slow one's weight), whose frequency the step cap
    // is built on. Dampers off, the chain is exactly the formula's (the dashpots locked);
    // dampers on, the mode is damped and a little slower, and the formula bounds it.
    let mut p = Params::nominal(Scenario::Stationkeeping);
    p.dampers_on = false;
    let bound = Model::new(&p).fastest_rate_rad_s([p.l_sk1_m, p.l_sk2_m]);
    let measured = ringing_of_m2_rad_s(&p, 1000.0);
    eprintln!("m2 rings at {measured:.6e} rad/s, dampers off; the formula gives {bound:.6e}");
    // The gravity gradient and Coriolis terms move it by ~Omega^2/omega^2 = 1e-4 relative.
    assert!(
        (measured / bound - 1.0).abs() < 1e-3,
        "dampers off: {measured:.6e} rad/s against {bound:.6e}"
    );
    p.dampers_on = true;
    let bound_on = Model::new(&p).fastest_rate_rad_s([p.l_sk1_m, p.l_sk2_m]);
    let measured_on = ringing_of_m2_rad_s(&p, 400.0);
    eprintln!("dampers on: {measured_on:.6e} rad/s; the formula gives {bound_on:.6e}");
    assert!(
        measured_on <= bound_on && measured_on > 0.97 * bound_on,
        "dampers on: {measured_on:.6e} rad/s against {bound_on:.6e}"
    );
}

#[test]
fn val_residual_micro_g_at_rtol_1e_9_is_the_converged_figure() {
    // With the step held inside the stability region of the fastest mode, the default
    // tolerance resolves the headline figure: peak and rms |a_lab| over the last 1000 s of
    // the nominal station-keeping agree with rtol 1e-12 to 1 % (uncapped, the peak came out at
    // 4.9e-9 g against 2.5e-10 g).
    let p = Params::nominal(Scenario::Stationkeeping);
    let run = |rtol: f64| {
        let o = SimOptions {
            rtol,
            ..SimOptions::for_scenario(Scenario::Stationkeeping)
        };
        simulate(
            &p,
            Scenario::Stationkeeping,
            &o,
            &mut MemoryRecorder::every(1e9),
        )
        .unwrap()
        .metrics
    };
    let (loose, tight) = (run(1e-9), run(1e-12));
    eprintln!(
        "micro-g at rtol 1e-9: peak {:e} rms {:e}; at 1e-12: peak {:e} rms {:e}",
        loose.residual_accel_peak_g,
        loose.residual_accel_rms_g,
        tight.residual_accel_peak_g,
        tight.residual_accel_rms_g
    );
    for (a, b) in [
        (loose.residual_accel_peak_g, tight.residual_accel_peak_g),
        (loose.residual_accel_rms_g, tight.residual_accel_rms_g),
    ] {
        assert!((a / b - 1.0).abs() < 0.01, "{a:e} g against {b:e} g");
    }
}

/// Peaks of |theta| per half cycle and a least-squares slope of their logarithm.
fn libration_rate(k_theta: f64, theta_i_deg: f64, duration_s: f64) -> f64 {
    let mut p = Params::nominal(Scenario::Stationkeeping);
    p.k_theta_per_rad = k_theta;
    p.theta_i_deg = theta_i_deg;
    let mut rec = MemoryRecorder::every(2.0);
    simulate(
        &p,
        Scenario::Stationkeeping,
        &opts(duration_s, 1e-10),
        &mut rec,
    )
    .unwrap();
    let s = &rec.samples;
    let peaks: Vec<(f64, f64)> = (1..s.len() - 1)
        .filter(|&k| {
            let a = s[k].theta_deg.abs();
            a > s[k - 1].theta_deg.abs() && a >= s[k + 1].theta_deg.abs()
        })
        .map(|k| (s[k].t_s, s[k].theta_deg.abs().ln()))
        .collect();
    assert!(peaks.len() >= 3, "{peaks:?}");
    let n = peaks.len() as f64;
    let (mt, ml) = (
        peaks.iter().map(|p| p.0).sum::<f64>() / n,
        peaks.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let num: f64 = peaks.iter().map(|p| (p.0 - mt) * (p.1 - ml)).sum();
    let den: f64 = peaks.iter().map(|p| (p.0 - mt).powi(2)).sum();
    num / den
}

#[test]
fn val_libration_decays_at_k_theta_omega_and_grows_with_the_opposite_sign() {
    let p = Params::nominal(Scenario::Stationkeeping);
    let rate = p.k_theta_per_rad * p.omega_rad_s();
    assert!((rate - 6.09e-4).abs() < 1e-5);
    // K Omega is the small-angle, rigid-tether rate: the libration amplitude (theta^2 <
    // 5e-3 up to 4 deg) and the elastic tethers (4 Omega^2 / omega_l^2 = 6.5e-3, the
    // period's correction) move it by about 1 %; 3 % allows for those and the fit of the
    // peaks, and still tells a gain 5 % off.
    let decay = libration_rate(0.55, 1.0, 10_000.0);
    assert!(
        (decay + rate).abs() < 0.03 * rate,
        "decay {decay:e} 1/s vs -{rate:e}"
    );
    // From 0.1 deg, so that 6,000 s of growth stays in the small-angle regime (~4 deg).
    let growth = libration_rate(-0.55, 0.1, 6_000.0);
    eprintln!("libration rate: decay {decay:e}, growth {growth:e}, K Omega {rate:e} 1/s");
    assert!(
        (growth - rate).abs() < 0.03 * rate,
        "growth {growth:e} 1/s vs {rate:e}"
    );
}

#[test]
fn val_orbit_centre_sits_1_2_m_from_the_cm() {
    let p = Params::nominal(Scenario::Stationkeeping);
    let y = rotated_equilibrium(&p, 0.0, 0.0);
    let offset = orbit_centre_offset_m(&p, &y);
    // Paper, Introduction: "the offset ... is 1.2 m" (quoted to 0.1 m).
    eprintln!("orbit centre offset {offset} m");
    assert!((offset.abs() - 1.2).abs() < 0.05, "offset {offset} m");
}

#[test]
fn val_lab_off_the_cm_feels_three_omega_squared_l() {
    // A 1 % heavier end platform with the design lengths moves the equilibrium off the C.M.
    let mut p = Params::nominal(Scenario::Stationkeeping);
    p.m3_kg *= 1.01;
    let eq = station_keeping_equilibrium(&p);
    let l_oc = eq.s_m[1].abs();
    assert!((5.0..15.0).contains(&l_oc), "about 9 m: {l_oc}");
    let w = p.omega_rad_s();
    let expect_g = 3.0 * w * w * l_oc / G0_M_S2;
    let r = simulate(
        &p,
        Scenario::Stationkeeping,
        &opts(14_000.0, 1e-9),
        &mut MemoryRecorder::default(),
    )
    .unwrap();
    let got = r.metrics.residual_accel_rms_g;
    eprintln!("off-C.M. lab: {got:e} g vs {expect_g:e} g (l_oc {l_oc} m)");
    assert!(
        (got / expect_g - 1.0).abs() < 0.01,
        "{got:e} g vs 3 Omega^2 l_oc = {expect_g:e} g"
    );
    assert!(
        got > 2e-6,
        "MODEL.md: a 1 % mass error costs about 3e-6 g, got {got:e}"
    );
}

#[test]
fn val_line_configuration_balances_forces() {
    let p = Params::nominal(Scenario::Deployment);
    let w = p.omega_rad_s();
    let cfg = line_configuration(&p, [20.0, 200.0], 3.0 * w * w);
    let m = [p.m1_kg, p.m2_kg, p.m3_kg];
    // Net force on each mass along the line is zero: T1 = g m1 s1, T2 - T1 = g m2 s2.
    let g = 3.0 * w * w;
    assert!((cfg.tension_n[0] - g * m[0] * cfg.s_m[0]).abs() < 1e-9);
    assert!((cfg.tension_n[1] - cfg.tension_n[0] - g * m[1] * cfg.s_m[1]).abs() < 1e-9);
    let cm: f64 = (0..3).map(|i| m[i] * cfg.s_m[i]).sum();
    assert!(cm.abs() < 1e-9);
}

#[test]
fn val_model_1_and_model_2_give_the_same_station_keeping_history() {
    for dampers_on in [true, false] {
        let mut p = Params::nominal(Scenario::Stationkeeping);
        p.dampers_on = dampers_on;
        model_1_against_model_2(&p);
    }
}

fn model_1_against_model_2(p: &Params) {
    use tethermc::physics::integrator::{Dop853, Tolerances};
    use tethermc::physics::model1::Model1;
    use tethermc::physics::step_control::Tracked;
    let model = Model::new(p);
    let ic = tethermc::physics::scenario::initial_condition(p, Scenario::Stationkeeping, &model);
    let mut rec = MemoryRecorder::every(50.0);
    simulate(p, Scenario::Stationkeeping, &opts(6000.0, 1e-10), &mut rec).unwrap();

    let m1 = Model1::new(p);
    let mut f = |t: f64, q: &[f64; 10], dq: &mut [f64; 10]| m1.rhs(t, q, dq);
    let q0 = Model1::from_cartesian_at_rest(&ic.y);
    let tol = Tolerances {
        rtol: 1e-10,
        atol: [
            1e-12, 1e-10, 1e-8, 1e-8, 1e-15, 1e-13, 1e-11, 1e-11, 1e-10, 1e-10,
        ],
    };
    let mut ig = Dop853::new(&mut f, 0.0, q0, tol, f64::INFINITY);
    let (mut worst_theta_deg, mut worst_eps_m, mut worst_l1_m) = (0.0_f64, 0.0_f64, 0.0_f64);
    for s in &rec.samples[1..] {
        while ig.t() < s.t_s {
            ig.step(&mut f, s.t_s).unwrap();
        }
        let q = *ig.y();
        worst_theta_deg = worst_theta_deg.max((q[0].to_degrees() - s.theta_deg).abs());
        worst_eps_m = worst_eps_m.max((q[1] - s.eps_m).abs());
        // Model 1's l_1 is the projection on the m1-m3 line; the tether is sqrt(l1^2 + eps^2).
        worst_l1_m = worst_l1_m.max((q[2].hypot(q[1]) - s.l_m[0]).abs());
    }
    eprintln!(
        "model 1 vs 2 over 6000 s, dampers on: {}: theta {worst_theta_deg:e} deg, eps {worst_eps_m:e} m, l1 {worst_l1_m:e} m",
        p.dampers_on
    );
    // Eq. 17 neglects terms of relative order (eps/l)^2 ~ 1e-8 here; against a libration of
    // 1 deg, an eps of 0.1 m and a 918-m tether the histories must agree to 1e-6 deg, 0.1 mm.
    assert!(worst_theta_deg < 1e-6, "{worst_theta_deg}");
    assert!(worst_eps_m < 1e-4, "{worst_eps_m}");
    // Without dampers the longitudinal ringing that the 1-deg start excites never dies out,
    // and the two models' l_1 drift apart by 1.8e-4 m over the run (not an integration
    // error: it stays at rtol 1e-12); the libration, which model 1 is for, still agrees, and
    // the lengths to the millimetre.
    let l1_tolerance_m = if p.dampers_on { 1e-4 } else { 1e-3 };
    assert!(worst_l1_m < l1_tolerance_m, "{worst_l1_m}");
}

/// Settling (MODEL.md, "Deployment"): the last time any of |theta| > 0.5 deg, |eps| > 0.01 m,
/// |l_1 - l_1eq|/l_1eq > 1 % holds, with l_1eq = 918.01 m at nominal values. Read off a 1-s
/// history of each nominal run, it must fall within one sample of the metric.
#[test]
fn val_settling_time_is_the_last_excursion_of_any_criterion() {
    let l1_eq_m = 918.01;
    for scenario in [Scenario::Stationkeeping, Scenario::Deployment] {
        let p = Params::nominal(scenario);
        let mut rec = MemoryRecorder::every(1.0);
        let r = simulate(&p, scenario, &SimOptions::for_scenario(scenario), &mut rec).unwrap();
        let last = |exceeds: &dyn Fn(&Sample) -> bool| {
            rec.samples
                .iter()
                .filter(|s| exceeds(s))
                .map(|s| s.t_s)
                .fold(0.0, f64::max)
        };
        let by = [
            last(&|s| s.theta_deg.abs() > 0.5),
            last(&|s| s.eps_m.abs() > 0.01),
            last(&|s| (s.l_m[0] - l1_eq_m).abs() / l1_eq_m > 0.01),
        ];
        let expected = by.iter().copied().fold(0.0, f64::max);
        let settled = r.metrics.settling_time_s.expect("settles");
        eprintln!("{scenario:?}: settled {settled} s; last excursion of theta, eps, l1: {by:?} s");
        assert!(
            settled >= expected && settled <= expected + 1.0,
            "{scenario:?}: settled at {settled} s, last excursion at {expected} s"
        );
    }
}

/// The residual micro-g figures are the peak and RMS of |a_lab| over the last accel_window_s
/// of the run, on a 2-s grid: those of a 2-s history over the same window, for two windows
/// of a deployment whose micro-g still decays (so that the two differ).
#[test]
fn val_residual_accel_covers_the_last_window() {
    let duration_s = 9000.0;
    let mut figures = Vec::new();
    for window_s in [1000.0, 400.0] {
        let mut p = Params::nominal(Scenario::Deployment);
        p.accel_window_s = window_s;
        let o = SimOptions {
            duration_s,
            ..SimOptions::for_scenario(Scenario::Deployment)
        };
        let mut rec = MemoryRecorder::every(2.0);
        let m = simulate(&p, Scenario::Deployment, &o, &mut rec)
            .unwrap()
            .metrics;
        let a: Vec<f64> = rec
            .samples
            .iter()
            .filter(|s| s.t_s >= duration_s - window_s - 1e-9)
            .map(|s| s.accel_lab_abs_g)
            .collect();
        assert_eq!(a.len() as f64, window_s / 2.0 + 1.0);
        let rms = (a.iter().map(|v| v * v).sum::<f64>() / a.len() as f64).sqrt();
        let peak = a.iter().copied().fold(0.0, f64::max);
        eprintln!(
            "window {window_s} s: rms {rms:e} g (metric {:e}), peak {peak:e} g",
            m.residual_accel_rms_g
        );
        assert!(
            (m.residual_accel_rms_g - rms).abs() <= 1e-9 * rms,
            "{window_s} s"
        );
        assert!(
            (m.residual_accel_peak_g - peak).abs() <= 1e-9 * peak,
            "{window_s} s"
        );
        figures.push(rms);
    }
    assert!(
        (figures[0] - figures[1]).abs() > 0.01 * figures[0],
        "{figures:?}"
    );
}

/// The residual window in frequency, in a real run (a 3,000-s station-keeping whose libration,
/// longitudinal and m2 modes still ring): the quasi-steady and vibratory parts add up in
/// quadrature to the RMS of |a_lab|, and so do the mean and the four decades (T = 1,002 s: no
/// bin below 1e-4 Hz); the recorder's spectrum gives the run's columns; a finer
/// `accel_sample_dt_s` moves the Nyquist frequency and fills the window with more samples.
#[test]
fn val_micro_g_bands_add_up_to_the_rms_in_a_station_keeping_run() {
    let o = SimOptions {
        duration_s: 3000.0,
        ..SimOptions::for_scenario(Scenario::Stationkeeping)
    };
    let run = |dt_s: f64| {
        let mut p = Params::nominal(Scenario::Stationkeeping);
        p.accel_sample_dt_s = dt_s;
        let mut rec = MemoryRecorder::events_only();
        let m = simulate(&p, Scenario::Stationkeeping, &o, &mut rec)
            .unwrap()
            .metrics;
        (m, rec.spectrum.expect("the run ends with its spectrum"))
    };
    let (m, spectrum) = run(2.0);
    let sq = |v: Option<f64>| v.expect("a band with bins").powi(2);
    let rms2 = m.residual_accel_rms_g.powi(2);
    let qs_vib = sq(m.residual_accel_qs_rms_g) + sq(m.residual_accel_vib_rms_g);
    let decades = [
        m.residual_accel_rms_e4_g,
        m.residual_accel_rms_e3_g,
        m.residual_accel_rms_e2_g,
        m.residual_accel_rms_e1_g,
    ];
    let mean_decades = m.residual_accel_mean_g.powi(2) + decades.map(sq).iter().sum::<f64>();
    eprintln!(
        "rms {:e} g: mean {:e}, qs {:e}, vib {:e}, decades {decades:?}",
        m.residual_accel_rms_g,
        m.residual_accel_mean_g,
        m.residual_accel_qs_rms_g.unwrap(),
        m.residual_accel_vib_rms_g.unwrap()
    );
    for sum in [qs_vib, mean_decades] {
        assert!((sum / rms2 - 1.0).abs() < 1e-12, "{sum:e} against {rms2:e}");
    }
    assert!(
        m.residual_accel_vib_rms_g.unwrap() > 1e-3 * m.residual_accel_rms_g,
        "the modes still ring"
    );
    let b = spectrum.bands();
    assert_eq!(
        (b.mean_g, b.qs_rms_g, b.vib_rms_g, b.decade_rms_g),
        (
            m.residual_accel_mean_g,
            m.residual_accel_qs_rms_g,
            m.residual_accel_vib_rms_g,
            decades
        )
    );
    assert_eq!((spectrum.samples(), spectrum.dt_s), (501, 2.0));
    assert_eq!(spectrum.t0_s, 2000.0);

    let (fine, spectrum) = run(0.5);
    assert_eq!((spectrum.samples(), spectrum.nyquist_hz()), (2001, 1.0));
    assert!((fine.residual_accel_rms_g / m.residual_accel_rms_g - 1.0).abs() < 0.01);
    let (coarse, _) = run(10.0);
    assert_eq!(coarse.residual_accel_rms_e1_g, None, "Nyquist 0.05 Hz");
    assert!(coarse.residual_accel_rms_e2_g.is_some());
}
