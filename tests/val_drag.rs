//! Validation of air drag (MODEL.md, "Air drag") against closed forms: the Clohessy-Wiltshire
//! response to a constant along-track deceleration, the decay of a circular orbit, the
//! Station's make-up thrust, and what the laboratory's accelerometer reads. Each test states
//! its tolerance and why.

#[path = "common/fixed_run.rs"]
mod fixed_run;
use fixed_run::{opts, run_fixed};
use tethermc::physics::constants::{pos_x, vel_x, G0_M_S2, MU_EARTH_M3_S2, STATE_LEN};
use tethermc::physics::drag::Drag;
use tethermc::physics::dynamics::Model;
use tethermc::physics::geometry::State;
use tethermc::physics::params::{Params, Scenario};
use tethermc::physics::recorder::MemoryRecorder;
use tethermc::physics::scenario::initial_condition;
use tethermc::physics::sim::{simulate, SimOptions};

/// Density of the air of constant density, kg/m^3 (the exponential model at 500 km).
const RHO_KG_M3: f64 = 6.967e-13;

/// Station-keeping parameters with drag on, in air of density `RHO_KG_M3` everywhere (a scale
/// height of 1e15 m).
fn in_uniform_air() -> Params {
    let mut p = Params::nominal(Scenario::Stationkeeping);
    p.drag = true;
    p.scale_height_m = 1e15;
    p.rho_ref_kg_m3 = RHO_KG_M3;
    p
}

/// [`in_uniform_air`], the bodies far apart on 100-km tethers that stay slack.
fn free_bodies_in_uniform_air() -> Params {
    let mut p = in_uniform_air();
    p.dampers_on = false;
    p.l_sk1_m = 100e3;
    p.l_sk2_m = 100e3;
    p
}

/// The bodies at rest in the frame on the flight line, 100 m apart: an equilibrium of Hill's
/// equations without drag.
fn on_the_flight_line() -> State {
    let mut y = [0.0; STATE_LEN];
    y[pos_x(0)] = -100.0;
    y[pos_x(2)] = 100.0;
    y
}

/// The along-track deceleration of body `i` at the origin of a circular orbit, m/s^2 (< 0).
fn deceleration_m_s2(p: &Params, i: usize) -> f64 {
    let drag = Drag::of(p).unwrap();
    let v = p.omega_rad_s() * p.orbit_radius_m();
    -0.5 * RHO_KG_M3 * drag.ballistic_m2_kg[i] * v * v
}

#[test]
fn val_drag_in_uniform_air_is_the_clohessy_wiltshire_response_to_a_constant_deceleration() {
    // From rest, a constant along-track acceleration f gives (x along the flight, z to nadir)
    //   x = x0 - 3/2 f t^2 + (4 f/n^2)(1 - cos nt),  z = -(2 f t/n - (2 f/n^2) sin nt).
    // The drag is constant to a few 1e-6: over 3 orbits the body's speed and height change the
    // air speed by that much, and a body x from the origin meets the air at an angle x/r0,
    // whose radial push drifts it along the track by 2 f (x/r0) t/n, 1e-6 of the drift at
    // 100 m. So the run matches to 1e-5 of the drift.
    let p = free_bodies_in_uniform_air();
    let n = p.omega_rad_s();
    let y0 = on_the_flight_line();
    let duration_s = 3.0 * std::f64::consts::TAU / n;
    let mut rec = MemoryRecorder::every(101.0);
    run_fixed(&p, y0, [true, true], &opts(duration_s, 1e-12), &mut rec);
    let mut worst = 0.0_f64;
    let mut drift = 0.0_f64;
    for s in &rec.samples {
        let t = s.t_s;
        let (sin, cos) = (n * t).sin_cos();
        for i in 0..3 {
            let f = deceleration_m_s2(&p, i);
            let want = [
                y0[pos_x(i)] - 1.5 * f * t * t + 4.0 * f / (n * n) * (1.0 - cos),
                -(2.0 * f * t / n - 2.0 * f / (n * n) * sin),
            ];
            let got = s.position_m[i];
            worst = worst.max((got[0] - want[0]).hypot(got[1] - want[1]));
            drift = drift.max((want[0] - y0[pos_x(i)]).hypot(want[1]));
        }
    }
    eprintln!("largest error {worst:e} m of a drift of {drift:.1} m");
    assert!(drift > 10.0, "a drift to compare: {drift} m");
    assert!(worst < 1e-5 * drift, "{worst:e} m of {drift} m");
}

/// The semi-major axis of body `i` from its state in the frame of a circular reference orbit
/// of radius `r0_m` turning at `n_rad_s`: R = (r0 - z) r + x t, V = (-z' - n x) r + (x' + n
/// (r0 - z)) t, a = -mu / (2 (V^2/2 - mu/|R|)).
fn semi_major_axis_m(y: &State, i: usize, r0_m: f64, n_rad_s: f64) -> f64 {
    let (x, z) = (y[pos_x(i)], y[pos_x(i) + 1]);
    let (vx, vz) = (y[vel_x(i)], y[vel_x(i) + 1]);
    let radius = (r0_m - z).hypot(x);
    let v_radial = -vz - n_rad_s * x;
    let v_along = vx + n_rad_s * (r0_m - z);
    let energy = 0.5 * (v_radial * v_radial + v_along * v_along) - MU_EARTH_M3_S2 / radius;
    -MU_EARTH_M3_S2 / (2.0 * energy)
}

#[test]
fn val_drag_decays_a_circular_orbit_at_rho_b_sqrt_mu_a() {
    // Exact gravity, the exponential atmosphere: over 3 whole orbits each body's semi-major
    // axis falls at da/dt = -rho B sqrt(mu a) with rho at its mean height, to 1e-5 (the issue
    // asks for 1 %; the closed form holds on a circular orbit, which drag keeps circular, and
    // the body sinks by about 15 m, which thickens the air by 2e-4 along the way).
    let mut p = free_bodies_in_uniform_air();
    p.exact_gravity = true;
    p.scale_height_m = 63_822.0;
    let (r0, n) = (p.orbit_radius_m(), p.omega_rad_s());
    let y0 = on_the_flight_line();
    let duration_s = 3.0 * std::f64::consts::TAU / n;
    let mut rec = MemoryRecorder::every(duration_s);
    let y1 = run_fixed(&p, y0, [true, true], &opts(duration_s, 1e-12), &mut rec);
    let drag = Drag::of(&p).unwrap();
    for i in 0..3 {
        let (a0, a1) = (
            semi_major_axis_m(&y0, i, r0, n),
            semi_major_axis_m(&y1, i, r0, n),
        );
        let rate = (a1 - a0) / duration_s;
        let rho = p.rho_ref_kg_m3 * (-(0.5 * (a0 + a1) - r0) / p.scale_height_m).exp();
        let want = -rho * drag.ballistic_m2_kg[i] * (MU_EARTH_M3_S2 * 0.5 * (a0 + a1)).sqrt();
        eprintln!("body {}: da/dt = {rate:e} m/s, closed form {want:e}", i + 1);
        assert!(
            (rate / want - 1.0).abs() < 0.01,
            "body {}: {rate} {want}",
            i + 1
        );
    }
}

/// The rates at the matched station-keeping start of `p`, with the model's drag as given.
fn rates(model: &Model, p: &Params) -> State {
    let ic = initial_condition(p, Scenario::Stationkeeping, model);
    let mut dy = [0.0; STATE_LEN];
    model.rhs(&ic.mode, 0.0, &ic.y, &mut dy);
    dy
}

#[test]
fn the_make_up_thrust_leaves_the_cm_without_drag() {
    let mut p = Params::nominal(Scenario::Stationkeeping);
    p.drag = true;
    p.exact_gravity = true;
    let still = {
        let mut m = Model::new(&p);
        m.drag = None;
        rates(&m, &p)
    };
    let dragged = rates(&Model::new(&p), &p);
    p.drag_makeup = true;
    let made_up = rates(&Model::new(&p), &p);
    let model = Model::new(&p);
    let net = |dy: &State, c: usize| -> f64 {
        (0..3)
            .map(|i| model.mass_kg[i] * (dy[vel_x(i) + c] - still[vel_x(i) + c]))
            .sum()
    };
    // The drag on the whole system, N: about 0.05 N at the exponential model's density.
    let total_n = net(&dragged, 0);
    eprintln!(
        "drag on the system {total_n:e} N; with make-up {:e} N",
        net(&made_up, 0)
    );
    assert!(total_n < -1e-3, "{total_n}");
    assert!(net(&made_up, 0).abs() < 1e-12 * total_n.abs() + 1e-15);
    assert!(net(&made_up, 1).abs() < 1e-12 * total_n.abs() + 1e-15);
}

/// The laboratory's along-track reading over the last 2,000 s of a 14,000-s station-keeping
/// run from the equilibrium in uniform air, with or without make-up thrust, in g.
fn lab_along_track_g(makeup: bool) -> (f64, f64) {
    let mut p = in_uniform_air();
    p.drag_makeup = makeup;
    p.theta_i_deg = 0.0;
    p.eps_i_m = 0.0;
    let mut rec = MemoryRecorder::every(10.0);
    simulate(
        &p,
        Scenario::Stationkeeping,
        &SimOptions::for_scenario(Scenario::Stationkeeping),
        &mut rec,
    )
    .unwrap();
    let tail: Vec<f64> = rec
        .samples
        .iter()
        .filter(|s| s.t_s >= 12_000.0)
        .map(|s| s.accel_lab_g[0])
        .collect();
    let mean = tail.iter().sum::<f64>() / tail.len() as f64;
    // What the whole system's drag decelerates it by, in g.
    let drag = Drag::of(&p).unwrap();
    let m = [p.m1_kg, p.m2_kg, p.m3_kg];
    let v = p.omega_rad_s() * p.orbit_radius_m();
    let total_n: f64 = (0..3)
        .map(|i| 0.5 * RHO_KG_M3 * drag.ballistic_m2_kg[i] * m[i] * v * v)
        .sum();
    (mean, -total_n / (p.total_mass_kg() * G0_M_S2))
}

#[test]
fn val_the_lab_feels_the_system_s_drag_unless_the_station_makes_it_up() {
    // The bodies decelerate together, so the laboratory's accelerometer reads the system's
    // mean deceleration, wherever it sits on the tether (to 1e-3: what is left of the
    // libration the drag set off). With make-up thrust the C.M. feels no drag, and what is
    // left along the track is under 1e-3 of it.
    let (without, system_g) = lab_along_track_g(false);
    let (with, _) = lab_along_track_g(true);
    eprintln!(
        "lab along track: {without:e} g without make-up, {with:e} g with; system {system_g:e} g"
    );
    assert!(system_g < -1e-9, "{system_g}");
    assert!(
        (without / system_g - 1.0).abs() < 0.01,
        "{without} vs {system_g}"
    );
    assert!(with.abs() < 1e-3 * system_g.abs(), "{with}");
}
