//! Validation of exact gravity in the frame of a Keplerian reference orbit (MODEL.md, "Exact
//! gravity and the reference orbit") against closed forms and invariants. Each test states
//! its tolerance and why.

use std::f64::consts::TAU;
#[path = "common/fixed_run.rs"]
mod fixed_run;
use fixed_run::{fixed_mode, opts, run_fixed};
use tethermc::campaign::spec::Campaign;
use tethermc::physics::constants::{pos_x, vel_x, G0_M_S2, STATE_LEN};
use tethermc::physics::dynamics::Model;
use tethermc::physics::geometry::State;
use tethermc::physics::orbit::Orbit;
use tethermc::physics::params::{Params, Scenario};
use tethermc::physics::recorder::{MemoryRecorder, Sample};
use tethermc::physics::scenario::{
    initial_condition, orbit_centre_offset_m, place, station_keeping_equilibrium,
};
use tethermc::physics::sim::{simulate, RunResult, SimOptions};

fn exact(scenario: Scenario, e: f64) -> Params {
    let mut p = Params::nominal(scenario);
    p.exact_gravity = true;
    p.eccentricity = e;
    p
}

/// A Keplerian orbit in the reference orbit's plane, its periapsis `omega_rad` from the
/// reference's.
struct Kepler {
    orbit: Orbit,
    omega_rad: f64,
}

/// x, z, x', z' of the mass on `m` in the frame of `reference` at time t, in closed form:
/// x = r sin d, z = r0 - r cos d with d the angle between the two radius vectors.
fn relative(reference: &Orbit, m: &Kepler, t: f64) -> [f64; 4] {
    let (p0, pm) = (reference.at(t), m.orbit.at(t));
    let d = m.omega_rad + m.orbit.true_anomaly_rad(t) - reference.true_anomaly_rad(t);
    let d = d - TAU * (d / TAU).round();
    let (s, c) = d.sin_cos();
    let dd = pm.nu_rate_rad_s - p0.nu_rate_rad_s;
    let half = (0.5 * d).sin();
    [
        pm.r_m * s,
        (p0.r_m - pm.r_m) + 2.0 * pm.r_m * half * half,
        pm.r_rate_m_s * s + pm.r_m * c * dd,
        p0.r_rate_m_s - pm.r_rate_m_s * c + pm.r_m * s * dd,
    ]
}

/// Largest error of the simulated free masses against their Kepler orbits, over `orbits`
/// periods, relative to the largest separation from the origin.
fn free_mass_error(e: f64, orbits: f64) -> (f64, f64) {
    let mut p = exact(Scenario::Stationkeeping, e);
    p.true_anomaly_i_deg = 40.0;
    p.dampers_on = false;
    // Tethers of 100 km: slack however the masses drift apart.
    p.l_sk1_m = 100e3;
    p.l_sk2_m = 100e3;
    let reference = Orbit::new(p.orbit_radius_m(), e, p.true_anomaly_i_deg.to_radians());
    let a = p.orbit_radius_m();
    let nu0 = p.true_anomaly_i_deg.to_radians();
    // Each mass on an orbit of its own: a few hundred metres off, drifting by ~1 km per orbit.
    let masses = [
        (0.0, 2e-5, 0.0, 1e-5),
        (50.0, 0.0, 2e-5, -2e-5),
        (-30.0, 1e-5, -1e-5, 3e-5),
    ]
    .map(|(da, de, dw, dnu)| Kepler {
        orbit: Orbit::new(a + da, e + de, nu0 + dnu - dw),
        omega_rad: dw,
    });
    let mut y: State = [0.0; STATE_LEN];
    for (i, m) in masses.iter().enumerate() {
        let s = relative(&reference, m, 0.0);
        y[pos_x(i)] = s[0];
        y[pos_x(i) + 1] = s[1];
        y[vel_x(i)] = s[2];
        y[vel_x(i) + 1] = s[3];
    }
    let duration = orbits * reference.period_s();
    let mut rec = MemoryRecorder::every(97.0);
    run_fixed(&p, y, [true, true], &opts(duration, 1e-13), &mut rec);
    // Slack from the start (reported at t = 0) and never taut.
    assert!(rec.events.iter().all(|e| e.t_s == 0.0), "{:?}", rec.events);
    let (mut worst, mut span) = (0.0_f64, 0.0_f64);
    for s in &rec.samples {
        for (i, m) in masses.iter().enumerate() {
            let want = relative(&reference, m, s.t_s);
            let got = s.position_m[i];
            worst = worst.max((got[0] - want[0]).hypot(got[1] - want[1]));
            span = span.max(want[0].hypot(want[1]));
        }
    }
    assert!(rec.samples.last().unwrap().t_s > duration - 97.0);
    (worst / span, span)
}

#[test]
fn val_exact_free_masses_follow_their_own_kepler_orbits() {
    for e in [0.0, 0.05] {
        let (error, span) = free_mass_error(e, 3.0);
        eprintln!("e = {e}: error {error:e} of the separation ({span:.0} m) over 3 orbits");
        // The figure: 1e-9 of the separation over 3 orbits.
        assert!(error < 1e-9, "e = {e}: {error:e}");
    }
}

#[test]
fn val_exact_radial_equilibrium_stays_put_1_165_m_from_the_cm() {
    let p = exact(Scenario::Stationkeeping, 0.0);
    let eq = station_keeping_equilibrium(&p);
    let y = place(&p, &eq, 0.0, 0.0);
    // Eq. 1: the frame's origin is the orbit centre; the C.M. sits above it.
    let offset = orbit_centre_offset_m(&p, &y);
    let hill = Params::nominal(Scenario::Stationkeeping);
    let hill_offset = orbit_centre_offset_m(
        &hill,
        &place(&hill, &station_keeping_equilibrium(&hill), 0.0, 0.0),
    );
    eprintln!(
        "C.M. at z = {} m; orbit centre {offset:e} m from the origin; Hill's line: {hill_offset} m",
        eq.cm_z_m
    );
    // To the rounding of a radius of 6,878 km (9.3e-10 m).
    assert!(offset.abs() < 3e-9, "{offset}");
    assert!((-eq.cm_z_m - 1.165).abs() < 5e-4, "{}", eq.cm_z_m);
    assert!((-eq.cm_z_m - hill_offset).abs() < 1e-3);
    let mut rec = MemoryRecorder::every(10.0);
    let yf = run_fixed(&p, y, [false, false], &opts(1.2 * 5677.0, 1e-11), &mut rec);
    let drift = (0..6).map(|k| (yf[k] - y[k]).abs()).fold(0.0, f64::max);
    let speed = (6..12).map(|k| yf[k].abs()).fold(0.0, f64::max);
    let t0 = rec.samples[0].tension_n;
    let dt = rec
        .samples
        .iter()
        .map(|s: &Sample| {
            (s.tension_n[0] - t0[0])
                .abs()
                .max((s.tension_n[1] - t0[1]).abs())
        })
        .fold(0.0, f64::max);
    eprintln!("after 1.2 orbits: moved {drift:e} m, speed {speed:e} m/s, tensions by {dt:e} N");
    // Rounding-level: positions of 10 km still to 1e-9 m, tensions of 300 N to 1e-7 N (a
    // stretch of 1e-8 m in the 9 km tether, 1e-12 of its length).
    assert!(drift < 1e-9 && speed < 1e-11, "{drift:e} m {speed:e} m/s");
    assert!(dt < 1e-7, "{dt:e} N");
}

/// Every length of the nominal station-keeping case times s: tethers, stiffness (so that
/// tensions scale as s too), eps_I; dampers as they are (their forces scale with their
/// lengths). Under Hill's equations the run is then exactly s times the nominal one.
fn scaled(s: f64, exact_gravity: bool) -> Params {
    let mut p = Params::nominal(Scenario::Stationkeeping);
    p.exact_gravity = exact_gravity;
    p.l_sk1_m *= s;
    p.l_sk2_m *= s;
    p.ea1_n *= s;
    p.ea2_n *= s;
    p.eps_i_m *= s;
    p
}

/// Largest difference between the `exact` and `hill` runs at scale s: of the tether vectors
/// (m), and of the tensions (N).
fn exact_minus_hill(s: f64) -> (f64, f64) {
    let run = |exact_gravity: bool| {
        let mut rec = MemoryRecorder::every(25.0);
        let p = scaled(s, exact_gravity);
        simulate(&p, Scenario::Stationkeeping, &opts(6000.0, 1e-11), &mut rec).unwrap();
        rec.samples
    };
    let (e, h) = (run(true), run(false));
    assert_eq!(e.len(), h.len());
    let (mut dl, mut dt) = (0.0_f64, 0.0_f64);
    for (a, b) in e.iter().zip(&h) {
        for k in 0..2 {
            for c in 0..2 {
                let da = a.position_m[k + 1][c] - a.position_m[k][c];
                let db = b.position_m[k + 1][c] - b.position_m[k][c];
                dl = dl.max((da - db).abs());
            }
            dt = dt.max((a.tension_n[k] - b.tension_n[k]).abs());
        }
    }
    (dl, dt)
}

#[test]
fn val_exact_minus_hill_scales_as_the_square_of_the_length() {
    // Exact gravity adds terms of order W^2 l^2/a to Hill's W^2 l: at scale s lengths and
    // tensions go as s, their difference as s^2, so the ratio of differences is 2^k, k = 2,
    // up to the next order (l/a ~ 1e-3).
    let (l1, t1) = exact_minus_hill(1.0);
    let (l2, t2) = exact_minus_hill(2.0);
    let (kl, kt) = ((l2 / l1).log2(), (t2 / t1).log2());
    eprintln!(
        "exact - hill: {l1:e} m, {t1:e} N at s = 1; {l2:e} m, {t2:e} N at s = 2: k = {kl}, {kt}"
    );
    assert!((kl - 2.0).abs() < 0.02, "lengths: k = {kl}");
    assert!((kt - 2.0).abs() < 0.02, "tensions: k = {kt}");
    // And the difference is of the next order: l/a of the lengths themselves.
    assert!(l1 < 1e-2 * 918.0 && l1 > 1e-6, "{l1}");
}

#[test]
fn val_exact_jacobi_integral_is_conserved() {
    let mut p = exact(Scenario::Stationkeeping, 0.0);
    p.dampers_on = false;
    let model = Model::new(&p);
    let eq = station_keeping_equilibrium(&p);
    // Libration, lateral and longitudinal motion: 3 deg, 0.5 m, stretched by 0.3 %.
    let mut y = place(&p, &eq, 3f64.to_radians(), 0.5);
    for v in y.iter_mut().take(6) {
        *v *= 1.003;
    }
    let mut rec = MemoryRecorder::every(5.0);
    let yf = run_fixed(&p, y, [false, false], &opts(6000.0, 1e-11), &mut rec);
    assert!(rec.events.is_empty(), "this case stays taut");
    let j0 = model.jacobi_j(&fixed_mode([false; 2]), 0.0, &y);
    let jf = model.jacobi_j(&fixed_mode([false; 2]), 6000.0, &yf);
    let scale = rec
        .samples
        .iter()
        .map(|s| s.tension_n[0] * s.tension_n[0] * p.l_sk1_m / (2.0 * p.ea1_n))
        .fold(0.0, f64::max);
    eprintln!("exact Jacobi: dJ {:e} J, scale {scale} J", jf - j0);
    // As under Hill's equations (val_physics): 1e-8 of the peak elastic energy of tether 1.
    assert!(
        (jf - j0).abs() < 1e-8 * scale,
        "{} J against {scale} J",
        jf - j0
    );
}

/// A run of `scenario` over its nominal duration, untraced.
fn nominal_run(p: &Params, scenario: Scenario) -> RunResult {
    let o = SimOptions::for_scenario(scenario);
    simulate(p, scenario, &o, &mut MemoryRecorder::default()).unwrap()
}

#[test]
fn val_exact_station_keeping_lab_feels_the_orbit_centre_offset() {
    // Issue 20: the lab parked on the C.M. sits 1.165 m above the orbit centre and feels
    // 3 W^2 x 1.165 m = 4.4e-7 g once the transients are gone (Eq. 2).
    let p = exact(Scenario::Stationkeeping, 0.0);
    let r = nominal_run(&p, Scenario::Stationkeeping);
    let w = p.omega_rad_s();
    let expect = 3.0 * w * w * 1.165 / G0_M_S2;
    let got = r.metrics.residual_accel_rms_g;
    eprintln!("exact station-keeping: residual {got:e} g vs 3 W^2 l_oc = {expect:e} g");
    assert!((got / expect - 1.0).abs() < 0.01, "{got:e} vs {expect:e}");
}

#[test]
fn val_exact_deployment_starts_with_its_orbit_centre_on_the_reference_orbit() {
    let p = exact(Scenario::Deployment, 0.0);
    let model = Model::new(&p);
    let ic = initial_condition(&p, Scenario::Deployment, &model);
    let offset = orbit_centre_offset_m(&p, &ic.y);
    assert!(offset.abs() < 3e-9, "{offset}");
    let m = [p.m1_kg, p.m2_kg, p.m3_kg];
    let cm_z: f64 = (0..3).map(|i| m[i] * ic.y[pos_x(i) + 1]).sum::<f64>() / p.total_mass_kg();
    let cm_v: f64 = (0..3).map(|i| m[i] * ic.y[vel_x(i) + 1]).sum::<f64>();
    eprintln!("compact line: C.M. at z = {cm_z:e} m");
    assert!(cm_z < 0.0 && cm_z > -0.01, "{cm_z}");
    assert!(cm_v.abs() < 1e-9, "{cm_v}");
    let r = nominal_run(&p, Scenario::Deployment);
    let hill = nominal_run(&Params::nominal(Scenario::Deployment), Scenario::Deployment);
    eprintln!(
        "deployment exact vs hill: settles {:?} vs {:?} s, residual {:e} vs {:e} g",
        r.metrics.settling_time_s,
        hill.metrics.settling_time_s,
        r.metrics.residual_accel_rms_g,
        hill.metrics.residual_accel_rms_g
    );
    assert!(r.metrics.settling_time_s.is_some());
}

#[test]
fn hill_gravity_refuses_an_eccentric_orbit() {
    let mut p = Params::nominal(Scenario::Stationkeeping);
    p.eccentricity = 0.01;
    let why = p.validate().unwrap_err().to_string();
    assert!(
        why.contains("eccentricity = 0.01") && why.contains("exact_gravity"),
        "{why}"
    );
    p.exact_gravity = true;
    assert_eq!(p.validate(), Ok(()));
    p.eccentricity = 0.1;
    let why = p.validate().unwrap_err().to_string();
    assert!(why.contains("perigee"), "{why}");
}

#[test]
fn val_exact_eccentric_orbit_drives_libration() {
    // An eccentric orbit forces the libration once per orbit: in the true anomaly,
    // theta'' + 3 theta = 2 e sin(nu) to first order, forced response e sin(nu), plus the free
    // libration the start leaves: an amplitude of e to 2 e rad, 0.1-0.3 deg at e = 0.002.
    let run = |e: f64| {
        let mut p = exact(Scenario::Stationkeeping, e);
        p.theta_i_deg = 0.0;
        p.eps_i_m = 0.0;
        p.k_theta_per_rad = 0.0;
        let mut rec = MemoryRecorder::every(10.0);
        simulate(
            &p,
            Scenario::Stationkeeping,
            &opts(2.0 * 5677.0, 1e-10),
            &mut rec,
        )
        .unwrap();
        rec.samples
            .iter()
            .map(|s| s.theta_deg.abs())
            .fold(0.0, f64::max)
    };
    let (circular, eccentric) = (run(0.0), run(0.002));
    eprintln!("max |theta| over 2 orbits: e = 0: {circular:e} deg, e = 0.002: {eccentric:e} deg");
    assert!(circular < 1e-6, "{circular}");
    assert!(eccentric > 0.05 && eccentric < 2.0, "{eccentric}");
}

#[test]
fn environment_parameters_leave_the_resolved_campaign_alone_at_their_defaults() {
    let text = "name = \"env\"\nscenario = \"stationkeeping\"\ncases = 2\nseed = 1\n";
    let plain = Campaign::parse(text, "env.toml").unwrap();
    let toml = plain.to_toml();
    for name in ["exact_gravity", "eccentricity", "true_anomaly_i_deg"] {
        assert!(!toml.contains(name), "{name} in\n{toml}");
    }
    let set = format!("{text}[set]\nexact_gravity = true\neccentricity = 0.001\n");
    let env = Campaign::parse(&set, "env.toml").unwrap();
    let toml = env.to_toml();
    assert!(toml.contains("exact_gravity = true") && toml.contains("eccentricity = 0.001"));
    assert!(!toml.contains("true_anomaly_i_deg"), "{toml}");
    assert_ne!(env.hash(), plain.hash());
    // The resolved text reads back to the same campaign.
    assert_eq!(
        Campaign::parse(&toml, "campaign.toml").unwrap().hash(),
        env.hash()
    );
    // Dispersed like any parameter; Hill with an eccentric orbit is refused at load time.
    let dispersed = format!("{set}\n[dispersions]\neccentricity = {{ dist = \"uniform\", low = 0, high = 0.002 }}\ntrue_anomaly_i_deg = {{ dist = \"uniform\", low = 0, high = 360 }}\n");
    assert!(Campaign::parse(&dispersed, "env.toml").is_ok());
    let hill = format!("{text}[set]\neccentricity = 0.001\n");
    let err = Campaign::parse(&hill, "env.toml").unwrap_err().to_string();
    assert!(err.contains("exact_gravity"), "{err}");
}
