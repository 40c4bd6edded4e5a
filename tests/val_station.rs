//! Validation of the Station's reboost burn and docking impulse (MODEL.md, "Station
//! disturbances"): under Hill's equations, which are linear, the tethers' forces cancel in the
//! C.M.'s equation, so the C.M. follows the Clohessy-Wiltshire response to the external force
//! over the total mass, whatever the tethers and the control law do. The random forcing's
//! reference is that response integrated on its own, finely, from the same draw.

use tethermc::physics::disturbance::RandomForcing;
use tethermc::physics::params::{Params, Scenario};
use tethermc::physics::recorder::{MemoryRecorder, Sample};
use tethermc::physics::sim::{simulate, SimOptions};

/// The C.M. of a sample's positions.
fn cm(p: &Params, s: &Sample) -> [f64; 2] {
    let m = [p.m1_kg, p.m2_kg, p.m3_kg];
    [0, 1].map(|k| (0..3).map(|i| m[i] * s.position_m[i][k]).sum::<f64>() / p.total_mass_kg())
}

/// Clohessy-Wiltshire from rest at the origin (x along the flight, z to nadir) under a constant
/// acceleration (f_x, f_z) applied from t = 0: the response at t >= 0.
fn cw_step(n: f64, f: [f64; 2], t: f64) -> [f64; 2] {
    if t <= 0.0 {
        return [0.0; 2];
    }
    let (sin, cos) = (n * t).sin_cos();
    // Along-track part: r = 2 f t/n - 2 f sin(nt)/n^2 up, y = -3/2 f t^2 + 4 f (1 - cos nt)/n^2.
    let along = [
        -1.5 * f[0] * t * t + 4.0 * f[0] * (1.0 - cos) / (n * n),
        -(2.0 * f[0] * t / n - 2.0 * f[0] * sin / (n * n)),
    ];
    // Radial part (f_z toward nadir): z = f_z (1 - cos nt)/n^2, x = 2 f_z (nt - sin nt)/n^2.
    let radial = [
        2.0 * f[1] * (n * t - sin) / (n * n),
        f[1] * (1.0 - cos) / (n * n),
    ];
    [along[0] + radial[0], along[1] + radial[1]]
}

/// Runs `duration_s` of station-keeping with `p` and returns the largest distance of the C.M.
/// from `want(t)` (every 20 s) and the largest distance of `want` from the origin.
fn cm_against(p: &Params, duration_s: f64, want: impl Fn(f64) -> [f64; 2]) -> (f64, f64) {
    let mut rec = MemoryRecorder::every(20.0);
    let opts = SimOptions {
        duration_s,
        rtol: 1e-11,
        ..SimOptions::for_scenario(Scenario::Stationkeeping)
    };
    simulate(p, Scenario::Stationkeeping, &opts, &mut rec).unwrap();
    let (mut worst, mut span) = (0.0_f64, 0.0_f64);
    for s in &rec.samples {
        let (got, w) = (cm(p, s), want(s.t_s));
        worst = worst.max((got[0] - w[0]).hypot(got[1] - w[1]));
        span = span.max(w[0].hypot(w[1]));
    }
    (worst, span)
}

#[test]
fn val_a_reboost_moves_the_cm_as_its_force_over_the_total_mass() {
    // 20 N for 600 s at 30 deg below the flight direction: the force over M applied on
    // [t1, t2] is a step at t1 minus a step at t2.
    let mut p = Params::nominal(Scenario::Stationkeeping);
    p.reboost_thrust_n = 20.0;
    p.reboost_start_s = 1_000.0;
    p.reboost_duration_s = 600.0;
    p.reboost_direction_deg = 30.0;
    let n = p.omega_rad_s();
    let a = 20.0 / p.total_mass_kg();
    let f = [a * 30f64.to_radians().cos(), a * 30f64.to_radians().sin()];
    let (t1, t2) = (1_000.0, 1_600.0);
    let (worst, span) = cm_against(&p, 8_000.0, |t| {
        let (on, off) = (cw_step(n, f, t - t1), cw_step(n, f, t - t2));
        [on[0] - off[0], on[1] - off[1]]
    });
    eprintln!("reboost: C.M. off the closed form by {worst:e} m of {span:.1} m");
    assert!(span > 100.0, "{span}");
    // Linear equations: only the integrator's error is left (rtol 1e-11 of 10-km lengths).
    assert!(worst < 1e-9 * span, "{worst:e} of {span}");
}

#[test]
fn val_a_docking_changes_the_cm_velocity_by_its_impulse_over_the_total_mass() {
    // After an impulse J along the flight at t_d the C.M. moves as CW from a velocity J/M:
    // x = (J/M)(4 sin(n t)/n - 3 t), z = -(2 J/M)(1 - cos nt)/n (t from t_d).
    let mut p = Params::nominal(Scenario::Stationkeeping);
    p.docking_impulse_n_s = 500.0;
    p.docking_time_s = 2_000.0;
    let n = p.omega_rad_s();
    let dv = 500.0 / p.total_mass_kg();
    let (worst, span) = cm_against(&p, 8_000.0, |t| {
        let t = t - 2_000.0;
        if t <= 0.0 {
            return [0.0; 2];
        }
        let (sin, cos) = (n * t).sin_cos();
        [dv * (4.0 * sin / n - 3.0 * t), -2.0 * dv * (1.0 - cos) / n]
    });
    eprintln!("docking: C.M. off the closed form by {worst:e} m of {span:.1} m");
    assert!(span > 50.0, "{span}");
    assert!(worst < 1e-9 * span, "{worst:e} of {span}");
}

#[test]
fn without_a_burn_or_an_impulse_the_cm_stays_put() {
    let p = Params::nominal(Scenario::Stationkeeping);
    let (worst, _) = cm_against(&p, 8_000.0, |_| [0.0; 2]);
    eprintln!("quiet Station: C.M. moved {worst:e} m");
    assert!(worst < 1e-6, "{worst:e}");
}

/// The Clohessy-Wiltshire response from rest at the origin to the acceleration `a(t)`, at
/// every multiple of `every_s` up to `end_s`: classical RK4 with steps of `h_s`.
fn cw_response(
    n: f64,
    a: impl Fn(f64) -> [f64; 2],
    h_s: f64,
    every_s: f64,
    end_s: f64,
) -> Vec<[f64; 2]> {
    let rate = |t: f64, y: [f64; 4]| {
        let f = a(t);
        [
            y[2],
            y[3],
            2.0 * n * y[3] + f[0],
            3.0 * n * n * y[1] - 2.0 * n * y[2] + f[1],
        ]
    };
    let add = |y: [f64; 4], k: [f64; 4], c: f64| [0, 1, 2, 3].map(|i| y[i] + c * k[i]);
    let (per_sample, samples) = ((every_s / h_s).round() as usize, (end_s / every_s) as usize);
    let mut y = [0.0; 4];
    let mut out = vec![[0.0; 2]];
    for j in 0..samples * per_sample {
        let t = j as f64 * h_s;
        let k1 = rate(t, y);
        let k2 = rate(t + 0.5 * h_s, add(y, k1, 0.5 * h_s));
        let k3 = rate(t + 0.5 * h_s, add(y, k2, 0.5 * h_s));
        let k4 = rate(t + h_s, add(y, k3, h_s));
        y = [0, 1, 2, 3].map(|i| y[i] + h_s / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]));
        if (j + 1) % per_sample == 0 {
            out.push([y[0], y[1]]);
        }
    }
    out
}

#[test]
fn val_random_forcing_moves_the_cm_as_its_force_over_the_total_mass() {
    // Crew activity of 20 N/sqrt(Hz) over 0.01-0.5 Hz on each axis (14 N rms). A run outside a
    // campaign is case 0 of seed 0: its forcing is RandomForcing::of(p, 0, 0).
    let mut p = Params::nominal(Scenario::Stationkeeping);
    p.station_psd_n2_per_hz = 400.0;
    p.station_psd_f_lo_hz = 0.01;
    p.station_psd_f_hi_hz = 0.5;
    let duration_s = 2_000.0;
    let forcing = RandomForcing::of(&p, 0, 0).unwrap();
    let m = p.total_mass_kg();
    let accel = |t: f64| forcing.force_n(t).map(|f| f / m);
    let want = cw_response(p.omega_rad_s(), accel, 0.005, 20.0, duration_s);
    let (worst, span) = cm_against(&p, duration_s, |t| want[(t / 20.0).round() as usize]);
    eprintln!("random forcing: C.M. off the reference by {worst:e} m of {span:e} m");
    assert!(span > 1e-3, "{span}");
    assert!(worst < 1e-7 * span, "{worst:e} of {span:e}");
}
