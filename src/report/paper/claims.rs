//! Every figure the paper states, next to the value tethermc computes.

use super::claim::{compare, measured, upward_crossings, versus, with_unit, Claim};
use super::figures::relative_to_cm;
use super::runs::{Nominal, PaperRuns, CONVERGED_RTOL, PHASE_ONE_SETTLE_S, TENSION_COMPARE_FROM_S};
use crate::physics::constants::{G0_M_S2, STATE_LEN};
use crate::physics::control::{ControlState, Phase};
use crate::physics::dynamics::Model;
use crate::physics::params::Params;
use crate::physics::scenario::{orbit_centre_offset_m, place, station_keeping_equilibrium};
use crate::report::number;
use std::f64::consts::PI;

/// Every figure the paper states, in the paper's order, with tethermc's value.
pub fn claims(runs: &PaperRuns) -> Vec<Claim> {
    let (sk, dep) = (&runs.stationkeeping, &runs.deployment);
    [
        station(&sk.params),
        design(&sk.params),
        deployment_law(dep),
        deployment_run(dep),
        stationkeeping_run(runs),
        periods(sk),
    ]
    .concat()
}

/// The station and its tethers at equilibrium: the Introduction and Eq. 38.
fn station(p: &Params) -> Vec<Claim> {
    let omega = p.omega_rad_s();
    let omega_l = p.omega_l_rad_s();
    let eq = station_keeping_equilibrium(p);
    vec![
        compare(
            "Tether length, Space Station to end platform (Introduction: 10 km)",
            "10000",
            p.l_sk1_m + p.l_sk2_m,
            "m",
            "l_sk1 + l_sk2, l_sk2 = l_sk1 m1/m3",
        ),
        compare(
            "Orbit centre to C.M., g-laboratory at the C.M. (Introduction)",
            "1.2",
            orbit_centre_offset_m(p, &place(p, &eq, 0.0, 0.0)),
            "m",
            "Eq. 1, inverse-square gravity, station-keeping equilibrium",
        ),
        compare(
            "Gravity gradient at the end platform (Introduction: approximately)",
            "1e-2",
            3.0 * omega * omega * eq.s_m[2].abs() / G0_M_S2,
            "g",
            "3 Ω² l_oc (Eq. 2), l_oc = distance of m3 from the C.M. at equilibrium",
        ),
        compare(
            "Longitudinal frequency ω_l1 = ω_l2 (Eq. 38)",
            "2.74e-2",
            omega_l,
            "rad/s",
            "√(EA/(l_sk1 m1))",
        ),
        compare(
            "Longitudinal frequency in Hz (Eq. 38)",
            "4.4e-3",
            omega_l / (2.0 * PI),
            "Hz",
            "ω_l/2π",
        ),
    ]
}

/// The dampers and the gain the design sizes: Eqs. 39 and 37.
fn design(p: &Params) -> Vec<Claim> {
    vec![
        compare(
            "Damper spring k1 (Eq. 39)",
            "67.81",
            p.damper_k1_n_per_m,
            "N/m",
            "EA/l_sk1",
        ),
        compare(
            "Damper spring k2 (Eq. 39)",
            "6.781",
            p.damper_k2_n_per_m,
            "N/m",
            "EA/l_sk2",
        ),
        compare(
            "Damper dashpot b1 (Eq. 39)",
            "4460.24",
            p.damper_b1_n_s_per_m,
            "N s/m",
            "2 ξ ω_l m1, ξ = 0.9",
        ),
        compare(
            "Damper dashpot b2 (Eq. 39)",
            "446.024",
            p.damper_b2_n_s_per_m,
            "N s/m",
            "2 ξ ω_l m3 (Eq. 39 prints m2, a misprint: MODEL.md)",
        ),
        compare(
            "l_sk1/l_sk2 = m3/m1 (Eq. 39)",
            "0.1",
            p.l_sk1_m / p.l_sk2_m,
            "",
            "the natural lengths",
        ),
        compare(
            "Libration/lateral gain K_θ (Eq. 37)",
            "0.55",
            p.k_theta_per_rad,
            "1/rad",
            "parameter",
        ),
        compare(
            "Tether length change per degree of θ that K_θ is sized for",
            "1",
            100.0 * p.k_theta_per_rad * PI / 180.0,
            "%",
            "100 K_θ × (1 deg in rad)",
        ),
    ]
}

/// The deployment law's figures and the phase switches located in the run: Eqs. 41 and 44.
fn deployment_law(dep: &Nominal) -> Vec<Claim> {
    let dm = &dep.result.metrics;
    let nan = f64::NAN;
    let (t_e, t_t, t_end) = (
        dm.decel_start_s.unwrap_or(nan),
        dm.transition_start_s.unwrap_or(nan),
        dm.transition_end_s.unwrap_or(nan),
    );
    let phase_one = ControlState::new(Phase::Acceleration);
    let l_e1 = Model::new(&dep.params)
        .law
        .commanded(&phase_one, t_e, &[0.0; STATE_LEN], [0.0; 2])[0];
    vec![
        Claim {
            what: "Deployment rate α from θ_c = 30 deg (Eq. 41)",
            paper: "(3/4) Ω sin 2θ_c".into(),
            computed: with_unit(dep.params.alpha_per_s(), "1/s"),
            difference: "formula only".into(),
            how: "Params::alpha_per_s".into(),
        },
        compare(
            "l_E1, tether 1 at the end of phase I (Eq. 44)",
            "500",
            l_e1,
            "m",
            "the phase I law at the run's switch to phase II, t_E",
        ),
        compare(
            "l_f1 = l_sk1 + σ (Eq. 44)",
            "1009",
            dep.params.l_f1_m(),
            "m",
            "Params::l_f1_m",
        ),
        compare(
            "Transition duration ΔT (Eq. 44)",
            "2000",
            t_end - t_t,
            "s",
            "end minus start of phase III in the run",
        ),
        compare(
            "Transition starts: first ripple of Fig. 5b (approximately)",
            "5500",
            t_t,
            "s",
            "Eq. 42 trigger located in the run",
        ),
        compare(
            "Transition ends: second ripple of Fig. 5b (approximately)",
            "7500",
            t_end,
            "s",
            "t_T + ΔT in the run",
        ),
        compare(
            "Deployment completed in approximately 3 h",
            "3",
            dm.settling_time_s.unwrap_or(nan) / 3600.0,
            "h",
            "settling time: last exceedance of 0.5 deg, 1 cm, 1 % of l_1eq (MODEL.md)",
        ),
    ]
}

/// What Figs. 5c, 5d and 5f show of the deployment run.
fn deployment_run(dep: &Nominal) -> Vec<Claim> {
    let dm = &dep.result.metrics;
    let t_e = dm.decel_start_s.unwrap_or(f64::NAN);
    let theta_c = dep.params.theta_c_deg;
    let phase_one_dev = dep.max_over(PHASE_ONE_SETTLE_S, t_e, |s| (s.theta_deg - theta_c).abs());
    let tension_gap = dep.max_over(TENSION_COMPARE_FROM_S, f64::INFINITY, |s| {
        (s.tension_n[0] - s.tension_n[1]).abs() / s.tension_n[0].max(s.tension_n[1])
    });
    let m2_from_cm = dep.max_over(0.0, f64::INFINITY, |s| {
        let r = relative_to_cm(s, &dep.params, 1);
        r[0].hypot(r[1])
    });
    let dep_end = last_sample(dep);
    vec![
        measured(
            "θ constantly equal to θ_c during phase I (Fig. 5c)",
            "θ = θ_c = 30 deg",
            "max |θ − θ_c|",
            with_unit(phase_one_dev, "deg"),
            "samples from 300 s (start transient) to t_E",
        ),
        measured(
            "Tension in tether 1 very close to tether 2 (Fig. 5f)",
            "very close",
            "max |T1 − T2|/T",
            format!("{} %", number(100.0 * tension_gap)),
            "samples after the first 100 s",
        ),
        measured(
            "Mass 2 very close to the C.M. throughout the deployment (Fig. 5d)",
            "very close",
            "max |r2 − r_cm|",
            with_unit(m2_from_cm, "m"),
            "all samples",
        ),
        compare(
            "Tether 2 like tether 1 scaled up by 10 (deployment)",
            "10",
            dep_end.l_m[1] / dep_end.l_m[0],
            "",
            "l_2/l_1 at the end of the run",
        ),
        measured(
            "No tether slackening in the nominal deployment",
            "none",
            "slack events",
            (dm.slack_events_1 + dm.slack_events_2).to_string(),
            "slack onsets located in the run",
        ),
    ]
}

/// The dampers and the micro-g at the end of the station-keeping run.
fn stationkeeping_run(runs: &PaperRuns) -> Vec<Claim> {
    let sk = &runs.stationkeeping;
    let sm = &sk.result.metrics;
    let sk_end = last_sample(sk);
    vec![
        compare(
            "Damper 2 like damper 1 scaled up by 10 (station-keeping)",
            "10",
            sk_end.ld_m[1] / sk_end.ld_m[0],
            "",
            "l_d2/l_d1 at the end of the run",
        ),
        Claim {
            what: "Acceleration at the g-laboratory at the end of station-keeping",
            paper: "well below 1e-8 g".into(),
            computed: with_unit(sm.residual_accel_peak_g, "g"),
            difference: format!("{} × the bound", number(sm.residual_accel_peak_g / 1e-8)),
            how: format!(
                "peak |a_lab| over the last 1000 s; at rtol {CONVERGED_RTOL:e}: {} g ({} % \
                 apart)",
                number(runs.stationkeeping_converged_peak_g),
                number(
                    100.0 * (sm.residual_accel_peak_g / runs.stationkeeping_converged_peak_g - 1.0)
                )
            ),
        },
    ]
}

/// The orbit and the libration period, the latter measured in Fig. 4c: Eq. 31.
fn periods(sk: &Nominal) -> Vec<Claim> {
    let p = &sk.params;
    let omega = p.omega_rad_s();
    let omega_l = p.omega_l_rad_s();
    let crossings = upward_crossings(&sk.samples, |s| s.theta_deg);
    let libration_measured_s = match crossings.as_slice() {
        [first, .., last] => (last - first) / (crossings.len() - 1) as f64,
        _ => f64::NAN,
    };
    let libration_s = 2.0 * PI / (3f64.sqrt() * omega);
    // Damped by the law (rate K_theta Omega) and lengthened by the elastic tethers (MODEL.md).
    let elastic = 3.0 * omega * omega / (1.0 + 4.0 * omega * omega / (omega_l * omega_l));
    let damping = p.k_theta_per_rad * omega;
    let libration_expected_s = 2.0 * PI / (elastic - damping * damping).sqrt();
    vec![
        compare(
            "1 orbit (Figs. 4 and 5)",
            "5677",
            2.0 * PI / omega,
            "s",
            "2π/Ω at 500 km",
        ),
        versus(
            "Libration period 2π/(√3 Ω) (Eq. 31), measured in Fig. 4c",
            format!("{} s", number(libration_s)),
            libration_s,
            libration_measured_s,
            "s",
            &format!(
                "mean spacing of the upward zero crossings of θ; the law's damping K_θ Ω and \
                 the elastic tethers give 2π/√(3Ω²/(1 + 4Ω²/ω_l²) − (K_θ Ω)²) = {} s",
                number(libration_expected_s)
            ),
        ),
    ]
}

/// The last sample of a run.
fn last_sample(run: &Nominal) -> crate::physics::recorder::Sample {
    *run.samples.last().expect("a run has samples")
}
