//! Initial states of the nominal scenarios (MODEL.md, "Nominal scenarios") and the equilibria
//! they are built from.

use super::constants::{damper, pos_x, vel_x, STATE_LEN};
use super::control::{ControlState, Phase};
use super::dynamics::{Gravity, Mode, Model};
use super::geometry::{tether_vector, State};
use super::params::{Params, Scenario};

/// Masses on a straight line through the C.M.: signed distances s_i along z_B (toward m1) and
/// the tensions and damper lengths that go with them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineConfiguration {
    pub s_m: [f64; 3],
    pub l_m: [f64; 2],
    pub tension_n: [f64; 2],
    pub damper_m: [f64; 2],
    /// Where the C.M. sits on the frame's z axis: 0 under Hill's equations; under exact
    /// gravity the line sits so that its orbit centre (Eq. 1) is the frame's origin.
    pub cm_z_m: f64,
}

/// Most fixed-point passes of [`line_configuration`].
const LINE_PASSES: usize = 10_000;

/// Most Newton passes on the offset of the exact equilibrium; it converges in 3 or 4.
const OFFSET_PASSES: usize = 50;

/// The configuration in which tensions balance `gain * m_outer * s_outer` on the end masses
/// (gain = 3 Omega^2 for the static equilibrium, 3 Omega^2 cos^2 theta_c - alpha^2 for the
/// steady deployment), with stretch T l_c/EA and damper length T/k (Eqs. 27, 29).
pub fn line_configuration(p: &Params, lc_m: [f64; 2], gain_per_s2: f64) -> LineConfiguration {
    let m = [p.m1_kg, p.m2_kg, p.m3_kg];
    settle_line(p, lc_m, |s_m| {
        let tension_n = [gain_per_s2 * m[0] * s_m[0], -gain_per_s2 * m[2] * s_m[2]];
        (tension_n, 0.0)
    })
}

/// The static radial equilibrium for commanded lengths `lc_m` under the gravity of `p`:
/// [`line_configuration`] at 3 Omega^2 under Hill's equations; under exact gravity the line's
/// offset c from the origin solves sum m_i f(c + s_i) = 0 (Newton), f the in-frame field of
/// the circular orbit of radius a, and T_1 = m1 f(z_1), T_2 = -m3 f(z_3), so that every mass
/// is in balance. The frame's origin is then the orbit centre (Eq. 1).
pub fn static_configuration(p: &Params, lc_m: [f64; 2]) -> LineConfiguration {
    let w = p.omega_rad_s();
    let Gravity::Exact(orbit) = Gravity::of(p) else {
        return line_configuration(p, lc_m, 3.0 * w * w);
    };
    let at = orbit.circular();
    let m = [p.m1_kg, p.m2_kg, p.m3_kg];
    let f = |z: f64| at.accel(0.0, z, 0.0, 0.0)[1];
    settle_line(p, lc_m, |s_m| {
        let mut c = 0.0;
        for _ in 0..OFFSET_PASSES {
            let (mut sum, mut slope) = (0.0, 0.0);
            for i in 0..3 {
                sum += m[i] * f(c + s_m[i]);
                slope += m[i] * at.radial_stiffness_per_s2(c + s_m[i]);
            }
            let step = sum / slope;
            c -= step;
            if step.abs() <= 1e-15 * (s_m[0] - s_m[2]) {
                break;
            }
        }
        ([m[0] * f(c + s_m[0]), -m[2] * f(c + s_m[2])], c)
    })
}

/// The fixed point of tensions and lengths: lengths from the tensions (stretch T l_c/EA,
/// damper T/k), positions from the lengths with the C.M. at s = 0, tensions and the C.M.'s z
/// from `tensions` of the positions.
fn settle_line(
    p: &Params,
    lc_m: [f64; 2],
    tensions: impl Fn(&[f64; 3]) -> ([f64; 2], f64),
) -> LineConfiguration {
    let m = [p.m1_kg, p.m2_kg, p.m3_kg];
    let m_tot = p.total_mass_kg();
    let ea = [p.ea1_n, p.ea2_n];
    let k = [p.damper_k1_n_per_m, p.damper_k2_n_per_m];
    let mut tension_n = [0.0; 2];
    let mut cfg = LineConfiguration {
        s_m: [0.0; 3],
        l_m: lc_m,
        tension_n,
        damper_m: [0.0; 2],
        cm_z_m: 0.0,
    };
    // Fixed point: it contracts by ~T/EA per pass (~1e-2 at nominal values); it stops when a
    // pass changes nothing.
    for _ in 0..LINE_PASSES {
        let mut l_m = [0.0; 2];
        let mut damper_m = [0.0; 2];
        for i in 0..2 {
            damper_m[i] = if p.dampers_on {
                tension_n[i] / k[i]
            } else {
                0.0
            };
            l_m[i] = lc_m[i] + tension_n[i] * lc_m[i] / ea[i] + damper_m[i];
        }
        let s1 = (m[1] * l_m[0] + m[2] * (l_m[0] + l_m[1])) / m_tot;
        let s_m = [s1, s1 - l_m[0], s1 - l_m[0] - l_m[1]];
        let cm_z_m;
        (tension_n, cm_z_m) = tensions(&s_m);
        if l_m == cfg.l_m && tension_n == cfg.tension_n {
            break;
        }
        cfg = LineConfiguration {
            s_m,
            l_m,
            tension_n,
            damper_m,
            cm_z_m,
        };
    }
    cfg
}

/// Why `p` has no taut starting equilibrium for `scenario` (`None` when it has one): a tension
/// that is not positive, or a stretch that grows without bound because the tethers are too soft
/// for the gravity-gradient tension (T l_c / EA ~ l_c: the fixed point of
/// [`line_configuration`] does not settle).
pub fn equilibrium_problem(p: &Params, scenario: Scenario) -> Option<String> {
    let (cfg, lc_m) = match scenario {
        Scenario::Stationkeeping | Scenario::Crawl => {
            (station_keeping_equilibrium(p), [p.l_sk1_m, p.l_sk2_m])
        }
        Scenario::Deployment => {
            let lc_m = [p.l_i1_m, p.l_i2_m];
            (line_configuration(p, lc_m, deployment_gain_per_s2(p)), lc_m)
        }
    };
    let ea = [p.ea1_n, p.ea2_n];
    let k = [p.damper_k1_n_per_m, p.damper_k2_n_per_m];
    for i in 0..2 {
        let damper_m = if p.dampers_on {
            cfg.tension_n[i] / k[i]
        } else {
            0.0
        };
        let l_m = lc_m[i] + cfg.tension_n[i] * lc_m[i] / ea[i] + damper_m;
        let settled = (l_m - cfg.l_m[i]).abs() <= 1e-9 * l_m;
        if !(cfg.tension_n[i] > 0.0 && l_m.is_finite() && settled) {
            return Some(format!(
                "no taut equilibrium: tether {} (EA = {} N, natural length {} m) does not settle \
                 under the tension that holds the line taut ({:.4e} N after {} passes)",
                i + 1,
                ea[i],
                lc_m[i],
                cfg.tension_n[i],
                LINE_PASSES
            ));
        }
    }
    None
}

/// T / (m_outer s_outer) of the steady deployment: 3 Omega^2 cos^2 theta_c - alpha^2.
fn deployment_gain_per_s2(p: &Params) -> f64 {
    let w = p.omega_rad_s();
    let alpha = p.alpha_per_s();
    let cos_c = p.theta_c_deg.to_radians().cos();
    3.0 * w * w * cos_c * cos_c - alpha * alpha
}

/// Places a line configuration at angle `theta_rad` and moves m2 across it by `eps_m` along
/// x_B, the end masses the other way so the C.M. stays put (Eq. 8: x_B2 = (1 - R2) eps, x_B1 =
/// x_B3 = -R2 eps). The C.M. is at (0, cm_z_m): the origin under Hill's equations. Velocities
/// are zero.
pub fn place(p: &Params, cfg: &LineConfiguration, theta_rad: f64, eps_m: f64) -> State {
    let (sin, cos) = theta_rad.sin_cos();
    let z_b = [sin, cos];
    let x_b = [cos, -sin];
    let r2 = p.m2_kg / p.total_mass_kg();
    let lateral = [-r2 * eps_m, (1.0 - r2) * eps_m, -r2 * eps_m];
    let mut y = [0.0; STATE_LEN];
    for i in 0..3 {
        for c in 0..2 {
            y[pos_x(i) + c] = cfg.s_m[i] * z_b[c] + lateral[i] * x_b[c];
        }
    }
    // Only when set: adding 0 would turn a -0.0 of Hill's start into +0.0.
    if cfg.cm_z_m != 0.0 {
        for i in 0..3 {
            y[pos_x(i) + 1] += cfg.cm_z_m;
        }
    }
    y[damper(0)] = cfg.damper_m[0];
    y[damper(1)] = cfg.damper_m[1];
    y
}

/// A complete initial condition: state, mode and the time it holds at.
#[derive(Debug, Clone, PartialEq)]
pub struct InitialCondition {
    pub t_s: f64,
    pub y: State,
    pub mode: Mode,
}

/// The station-keeping equilibrium at the natural lengths l_sk at theta = 0 for the gravity
/// of `p` (MODEL.md: l_1 = 918.01 m, T = 305.65 N at nominal values). Settling is measured
/// against its l_1.
pub fn station_keeping_equilibrium(p: &Params) -> LineConfiguration {
    static_configuration(p, [p.l_sk1_m, p.l_sk2_m])
}

/// The initial condition of `scenario` for parameters `p`.
pub fn initial_condition(p: &Params, scenario: Scenario, model: &Model) -> InitialCondition {
    match scenario {
        Scenario::Stationkeeping | Scenario::Crawl => station_keeping_start(p, model),
        Scenario::Deployment => deployment_start(p, model),
    }
}

fn start(model: &Model, phase: Phase, y: State) -> InitialCondition {
    let mut mode = Mode {
        control: ControlState::new(phase),
        slack: [false; 2],
        thrusting: model.burn.is_some_and(|b| b.is_on(0.0)),
    };
    let ts = model.tethers(&mode, 0.0, &y);
    mode.slack = [ts.stretch_m[0] <= 0.0, ts.stretch_m[1] <= 0.0];
    InitialCondition { t_s: 0.0, y, mode }
}

/// Fig. 4: the static equilibrium for the lengths the law commands at t = 0, rotated to
/// theta_I, m2 moved by eps_I; all velocities zero. With `unmatched_start` the equilibrium is
/// that of the natural lengths, so the reels step at t = 0.
fn station_keeping_start(p: &Params, model: &Model) -> InitialCondition {
    let theta = p.theta_i_deg.to_radians();
    let control = ControlState::new(Phase::StationKeeping);
    let mut lc_m = [p.l_sk1_m, p.l_sk2_m];
    let mut y = [0.0; STATE_LEN];
    let passes = if p.unmatched_start { 1 } else { 12 };
    for _ in 0..passes {
        let cfg = static_configuration(p, lc_m);
        y = place(p, &cfg, theta, p.eps_i_m);
        let l_m = [tether_vector(&y, 0).1, tether_vector(&y, 1).1];
        lc_m = model.law.commanded(&control, 0.0, &y, l_m);
    }
    start(model, Phase::StationKeeping, y)
}

/// Fig. 5: l_c = (l_I1, l_I2) on a line at theta_I with the steady-deployment tensions
/// T/m_outer = (3 Omega^2 cos^2 theta_c - alpha^2) s_outer; m2 moved by eps_I; velocities
/// r' = alpha r, then each tether's separation rate scaled by its reel-speed factor.
fn deployment_start(p: &Params, model: &Model) -> InitialCondition {
    let alpha = p.alpha_per_s();
    let cfg = line_configuration(p, [p.l_i1_m, p.l_i2_m], deployment_gain_per_s2(p));
    let theta = p.theta_i_deg.to_radians();
    let mut y = place(p, &cfg, theta, p.eps_i_m);
    for i in 0..3 {
        y[vel_x(i)] = alpha * y[pos_x(i)];
        y[vel_x(i) + 1] = alpha * y[pos_x(i) + 1];
    }
    // Along-line speed changes da_i with da1 - da2 = (f1 - 1) alpha l1, da2 - da3 =
    // (f2 - 1) alpha l2 and no momentum, so the C.M. stays at rest.
    let d1 = (p.reel_speed_factor1 - 1.0) * alpha * cfg.l_m[0];
    let d2 = (p.reel_speed_factor2 - 1.0) * alpha * cfg.l_m[1];
    let c = (p.m3_kg * d2 - p.m1_kg * d1) / p.total_mass_kg();
    let da = [c + d1, c, c - d2];
    let z_b = [theta.sin(), theta.cos()];
    for i in 0..3 {
        y[vel_x(i)] += da[i] * z_b[0];
        y[vel_x(i) + 1] += da[i] * z_b[1];
    }
    if let Gravity::Exact(_) = model.gravity {
        put_orbit_centre_at_origin(p, &mut y);
    }
    start(model, Phase::Acceleration, y)
}

/// Moves the masses along z, velocities unchanged, until the orbit centre (Eq. 1) of their
/// positions is the frame's origin: the frame's reference orbit then passes through it.
fn put_orbit_centre_at_origin(p: &Params, y: &mut State) {
    // Each pass leaves ~offset x l/a: three reach rounding.
    for _ in 0..3 {
        let offset_m = orbit_centre_offset_m(p, y);
        for i in 0..3 {
            y[pos_x(i) + 1] -= offset_m;
        }
    }
}

/// Distance of the orbit centre (Eq. 1, inverse-square gravity) from the origin, positive
/// toward the Earth, for masses at the positions of state `y` with the origin on a circle of
/// radius a; with the C.M. at the origin, the C.M.-to-orbit-centre offset.
pub fn orbit_centre_offset_m(p: &Params, y: &State) -> f64 {
    let a = p.orbit_radius_m();
    let m = [p.m1_kg, p.m2_kg, p.m3_kg];
    let (mut num, mut den) = (0.0, 0.0);
    for (i, mi) in m.iter().enumerate() {
        // The Earth's centre is at z = +a in the orbiting frame (z toward nadir).
        let r = (y[pos_x(i)].powi(2) + (a - y[pos_x(i) + 1]).powi(2)).sqrt();
        num += mi * r;
        den += mi / (r * r);
    }
    a - (num / den).cbrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::geometry::attitude;

    #[test]
    fn impossible_equilibria_are_named() {
        for scenario in [Scenario::Stationkeeping, Scenario::Deployment] {
            assert_eq!(
                equilibrium_problem(&Params::nominal(scenario), scenario),
                None
            );
            // T l_c / EA > l_c: each pass stretches the line further.
            let mut soft = Params::nominal(scenario);
            soft.ea1_n = 0.01;
            let why = equilibrium_problem(&soft, scenario).expect("too soft");
            assert!(why.contains("tether 1"), "{why}");
        }
        // Soft but holding (T l_c / EA ~ 0.7 l_c): an equilibrium exists and is found.
        let mut soft = Params::nominal(Scenario::Stationkeeping);
        soft.ea1_n = 450.0;
        soft.ea2_n = 450.0;
        assert_eq!(equilibrium_problem(&soft, Scenario::Stationkeeping), None);
    }

    #[test]
    fn station_keeping_equilibrium_matches_model_md() {
        let p = Params::nominal(Scenario::Stationkeeping);
        let eq = station_keeping_equilibrium(&p);
        assert!((eq.l_m[0] - 918.01).abs() < 0.01, "{:?}", eq.l_m);
        assert!((eq.l_m[1] - 9180.14).abs() < 0.01, "{:?}", eq.l_m);
        assert!(
            (eq.tension_n[0] - 305.65).abs() < 0.01,
            "{:?}",
            eq.tension_n
        );
        assert!((eq.tension_n[0] - eq.tension_n[1]).abs() < 1e-6);
        assert!(eq.s_m[1].abs() < 1e-9, "m2 at the C.M.: {}", eq.s_m[1]);
    }

    #[test]
    fn initial_states_have_the_stated_angles_and_a_fixed_cm() {
        for scenario in [Scenario::Stationkeeping, Scenario::Deployment] {
            let p = Params::nominal(scenario);
            let model = Model::new(&p);
            let ic = initial_condition(&p, scenario, &model);
            let att = attitude(&ic.y);
            assert!((att.theta_rad.to_degrees() - p.theta_i_deg).abs() < 1e-12);
            assert!((att.eps_m - p.eps_i_m).abs() < 1e-12);
            let m = [p.m1_kg, p.m2_kg, p.m3_kg];
            for c in 0..2 {
                let cm: f64 = (0..3).map(|i| m[i] * ic.y[pos_x(i) + c]).sum();
                let cv: f64 = (0..3).map(|i| m[i] * ic.y[vel_x(i) + c]).sum();
                assert!(cm.abs() < 1e-6 && cv.abs() < 1e-9, "{scenario}: {cm} {cv}");
            }
            assert_eq!(ic.mode.slack, [false, false]);
        }
    }

    #[test]
    fn matched_station_keeping_start_commands_what_it_was_built_for() {
        let p = Params::nominal(Scenario::Stationkeeping);
        let model = Model::new(&p);
        let ic = initial_condition(&p, Scenario::Stationkeeping, &model);
        let ts = model.tethers(&ic.mode, 0.0, &ic.y);
        // The start is the static configuration of the very lengths the law commands in it
        // (a fixed point: no step of the reels at t = 0), dampers at their deflection T/k.
        let w = p.omega_rad_s();
        let cfg = line_configuration(&p, ts.lc_m, 3.0 * w * w);
        let expected = place(&p, &cfg, p.theta_i_deg.to_radians(), p.eps_i_m);
        for (k, (got, want)) in ic.y.iter().zip(&expected).enumerate() {
            assert!((got - want).abs() < 1e-9, "state {k}: {got} vs {want}");
        }
        // theta_I = 1 deg commands l_sk (1 - K theta_1): a few metres off the unrotated
        // equilibrium (918.01 m, 305.65 N).
        assert!(
            (ts.tension_n[0] / 305.65 - 1.0).abs() < 0.02,
            "{:?}",
            ts.tension_n
        );
        assert!((ts.l_m[0] - 918.01).abs() < 10.0);
    }

    #[test]
    fn deployment_start_rates_follow_the_reel_speed_factor() {
        let mut p = Params::nominal(Scenario::Deployment);
        p.reel_speed_factor1 = 0.9;
        p.reel_speed_factor2 = 1.1;
        let model = Model::new(&p);
        let ic = initial_condition(&p, Scenario::Deployment, &model);
        let alpha = p.alpha_per_s();
        for (i, f) in [(0, 0.9), (1, 1.1)] {
            let l = tether_vector(&ic.y, i).1;
            let rate = crate::physics::geometry::tether_rate_m_s(&ic.y, i);
            assert!(
                (rate / (alpha * l) - f).abs() < 1e-6,
                "tether {i}: {}",
                rate / (alpha * l)
            );
        }
    }
}
