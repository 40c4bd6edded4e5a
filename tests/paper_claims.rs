//! The paper's stated results (Figs. 4 and 5, "Numerical Simulation"), reproduced by the
//! nominal scenarios and their variants.

use tethermc::physics::params::{Params, Scenario};
use tethermc::physics::recorder::{EventKind, MemoryRecorder};
use tethermc::physics::sim::{simulate, RunResult, SimOptions};

fn run(p: &Params, scenario: Scenario, rtol: f64, rec: &mut MemoryRecorder) -> RunResult {
    let opts = SimOptions {
        rtol,
        ..SimOptions::for_scenario(scenario)
    };
    simulate(p, scenario, &opts, rec).unwrap()
}

fn nominal_deployment() -> (RunResult, MemoryRecorder) {
    let p = Params::nominal(Scenario::Deployment);
    let mut rec = MemoryRecorder::every(10.0);
    (run(&p, Scenario::Deployment, 1e-9, &mut rec), rec)
}

#[test]
fn paper_deployment_holds_theta_c_through_phase_one() {
    let (r, rec) = nominal_deployment();
    let t_e = r.metrics.decel_start_s.unwrap();
    let worst = rec
        .samples
        .iter()
        .filter(|s| s.t_s >= 300.0 && s.t_s <= t_e)
        .map(|s| (s.theta_deg - 30.0).abs())
        .fold(0.0, f64::max);
    eprintln!("phase I: max |theta - theta_c| after 300 s = {worst:.4} deg");
    assert!(worst < 0.1, "{worst} deg");
}

#[test]
fn paper_deployment_transition_and_settling_times() {
    let (r, _) = nominal_deployment();
    let m = &r.metrics;
    let t_t = m.transition_start_s.unwrap();
    let t_end = m.transition_end_s.unwrap();
    let settle = m.settling_time_s.unwrap();
    eprintln!(
        "t_E {:?} s, t_T {t_t} s, end {t_end} s, settled {settle} s",
        m.decel_start_s
    );
    // Fig. 5b: ripples at about 5,500 s (transition starts) and 7,500 s (it ends).
    assert!((5000.0..6000.0).contains(&t_t), "{t_t}");
    assert!((7000.0..8000.0).contains(&t_end), "{t_end}");
    // "The deployment is completed in approximately 3 h."
    assert!((2.5 * 3600.0..3.5 * 3600.0).contains(&settle), "{settle} s");
    assert_eq!(
        (m.slack_events_1, m.slack_events_2),
        (0, 0),
        "no slack in the nominal case"
    );
    assert!(m.residual_accel_peak_g < 1e-8);
}

/// Eq. 42: phase III starts when the phase-II reel speed of tether 1, beta (l_f1 - l_c1)
/// (Eq. 41), has fallen to the speed the station-keeping law commands, -l_sk1 K theta_1'; the
/// f_0T term of Eq. 43 starts with zero slope, so the commanded reel speed does not jump at t_T.
#[test]
fn paper_transition_starts_where_the_reel_speeds_meet() {
    let p = Params::nominal(Scenario::Deployment);
    let dt = 0.5;
    let mut rec = MemoryRecorder::every(dt);
    let r = run(&p, Scenario::Deployment, 1e-9, &mut rec);
    let t_t = r.metrics.transition_start_s.unwrap();
    let lc1 = |t: f64| {
        rec.samples
            .iter()
            .find(|s| (s.t_s - t).abs() < 1e-9)
            .unwrap_or_else(|| panic!("no sample at {t} s"))
            .lc_m[0]
    };
    // Grid points on either side of t_T, and speeds from differences 2 s wide.
    let a = (t_t / dt).floor() * dt;
    let b = a + dt;
    let before = (lc1(a) - lc1(a - 2.0)) / 2.0;
    let after = (lc1(b + 2.0) - lc1(b)) / 2.0;
    let phase_two = p.beta_per_s() * (p.l_f1_m() - lc1(a - 1.0));
    eprintln!("t_T {t_t} s: l_c1' {before:e} m/s before, {after:e} after, Eq. 41 {phase_two:e}");
    // A difference 2 s wide is l_c1' at the midpoint to beta^2 (1 s)^2 / 6 ~ 1e-7 of it.
    assert!(
        (before - phase_two).abs() < 1e-4 * phase_two.abs(),
        "{before} vs {phase_two}"
    );
    // After t_T the law follows theta_1, whose rate changes on the libration time scale
    // (~500 s): over the 3.5 s between the two differences, well under 1 %.
    assert!(
        (after - before).abs() < 0.01 * before.abs(),
        "reel speed jumps at t_T: {before} m/s before, {after} m/s after"
    );
}

#[test]
fn paper_deployment_tensions_in_the_two_tethers_agree() {
    let (_, rec) = nominal_deployment();
    let worst = rec
        .samples
        .iter()
        .filter(|s| s.t_s >= 100.0)
        .map(|s| (s.tension_n[0] - s.tension_n[1]).abs() / s.tension_n[0].max(s.tension_n[1]))
        .fold(0.0, f64::max);
    eprintln!("max |T1 - T2|/T after 100 s: {:.3} %", 100.0 * worst);
    assert!(worst < 0.01, "{worst}");
}

#[test]
fn paper_station_keeping_ends_well_below_1e_8_g() {
    let p = Params::nominal(Scenario::Stationkeeping);
    let r = run(
        &p,
        Scenario::Stationkeeping,
        1e-9,
        &mut MemoryRecorder::default(),
    );
    let m = &r.metrics;
    eprintln!(
        "station-keeping: residual peak {:e} g, rms {:e} g, settled {:?} s",
        m.residual_accel_peak_g, m.residual_accel_rms_g, m.settling_time_s
    );
    assert!(m.residual_accel_peak_g < 1e-8);
    assert!(m.settling_time_s.is_some());
    assert_eq!(m.slack_events_1 + m.slack_events_2, 0);
}

/// Onset/end pairs of tether `tether` from an event list.
fn slack_episodes(rec: &MemoryRecorder, tether: u8) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut onset = None;
    for e in &rec.events {
        match e.kind {
            EventKind::SlackOnset { tether: t } if t == tether => onset = Some(e.t_s),
            EventKind::SlackEnd { tether: t } if t == tether => {
                out.push((onset.take().expect("end without onset"), e.t_s))
            }
            _ => {}
        }
    }
    assert!(onset.is_none(), "episode still open at the end");
    out
}

fn unmatched(rtol: f64) -> (RunResult, MemoryRecorder) {
    let mut p = Params::nominal(Scenario::Stationkeeping);
    p.unmatched_start = true;
    let mut rec = MemoryRecorder::events_only();
    (run(&p, Scenario::Stationkeeping, rtol, &mut rec), rec)
}

#[test]
fn paper_unmatched_start_goes_slack_on_both_tethers_near_94_s() {
    let (r, rec) = unmatched(1e-9);
    for tether in [1, 2] {
        let ep = slack_episodes(&rec, tether);
        eprintln!("tether {tether}: {ep:?}");
        let (on, off) = ep[0];
        assert!((on - 94.0).abs() < 10.0, "tether {tether} slack at {on} s");
        assert!(
            (20.0..60.0).contains(&(off - on)),
            "about 40 s: {}",
            off - on
        );
    }
    assert_eq!(
        r.metrics.slack_events_1 as usize,
        slack_episodes(&rec, 1).len()
    );
    assert!(r.metrics.tension_max_1_n > 2.5 * 305.65, "tensions triple");
}

#[test]
fn paper_slack_times_do_not_move_when_the_tolerance_tightens() {
    let (_, loose) = unmatched(1e-9);
    let (_, tight) = unmatched(1e-10);
    assert_eq!(loose.events.len(), tight.events.len());
    let moved = loose
        .events
        .iter()
        .zip(&tight.events)
        .map(|(a, b)| (a.t_s - b.t_s).abs())
        .fold(0.0, f64::max);
    eprintln!("slack times move by at most {moved:e} s from rtol 1e-9 to 1e-10");
    for (a, b) in loose.events.iter().zip(&tight.events) {
        assert_eq!(a.kind, b.kind);
        assert!((a.t_s - b.t_s).abs() < 1e-3, "{a:?} vs {b:?}");
    }
}

/// Reel-out factors of tethers 1 and 2 and the initial angle (deg) of slack-hunt cases
/// (`campaigns/slack-hunt.toml`) whose violent starts once hid slack inside a step: 431 (a
/// step proposal made while tether 2 was slack carried an 11-s step across its oscillation
/// once it took up tension: it pushed with -6.9 N for 4 s), 86 (the stretch dipped below zero
/// and back between two step ends) and 399 (the rounding noise of the stretch at a root just
/// located was taken for a new crossing: an end and an onset nanoseconds apart).
const VIOLENT_STARTS: [(f64, f64, f64); 3] = [
    (1.0364683504670151, 0.8957272246838369, 29.784313247696666),
    (0.8604167960531073, 1.0351653534706977, 29.999657204950005),
    (0.9450999871965018, 0.8616008546493136, 29.90287798308856),
];

#[test]
fn paper_violent_starts_give_the_same_slack_at_a_tenfold_tighter_tolerance() {
    let run_start = |(f1, f2, theta_deg): (f64, f64, f64), rtol: f64| {
        let mut p = Params::nominal(Scenario::Deployment);
        p.reel_speed_factor1 = f1;
        p.reel_speed_factor2 = f2;
        p.theta_i_deg = theta_deg;
        let opts = SimOptions {
            duration_s: 300.0,
            rtol,
            ..SimOptions::for_scenario(Scenario::Deployment)
        };
        let mut rec = MemoryRecorder::every(0.25);
        let r = simulate(&p, Scenario::Deployment, &opts, &mut rec).unwrap();
        (r, rec)
    };
    for start in VIOLENT_STARTS {
        let (r, loose) = run_start(start, 1e-9);
        let (_, tight) = run_start(start, 1e-10);
        let m = &r.metrics;
        assert!(
            m.slack_events_1 + m.slack_events_2 > 0,
            "{start:?} goes slack"
        );
        for tether in [1, 2] {
            let (a, b) = (
                slack_episodes(&loose, tether),
                slack_episodes(&tight, tether),
            );
            assert_eq!(
                a.len(),
                b.len(),
                "{start:?} tether {tether}: {a:?} vs {b:?}"
            );
            for ((on_a, off_a), (on_b, off_b)) in a.iter().zip(&b) {
                assert!(
                    (on_a - on_b).abs() < 1e-3 && (off_a - off_b).abs() < 1e-3,
                    "{start:?} tether {tether}: {a:?} vs {b:?}"
                );
            }
        }
        // A tether never pushes: taut means a positive stretch (rounding aside).
        assert!(
            m.tension_min_1_n >= 0.0 && m.tension_min_2_n >= 0.0,
            "{m:?}"
        );
        for s in &loose.samples {
            assert!(
                s.tension_n.iter().all(|&t| t > -1e-9),
                "{start:?}: tension {:?} N at {} s",
                s.tension_n,
                s.t_s
            );
        }
    }
}

#[test]
fn paper_slow_initial_reel_out_makes_the_deployment_go_slack() {
    let opts = SimOptions {
        duration_s: 600.0,
        ..SimOptions::for_scenario(Scenario::Deployment)
    };
    let mut first = Vec::new();
    for factor in [0.9, 1.1] {
        let mut p = Params::nominal(Scenario::Deployment);
        p.set("reel_speed_factor", factor).unwrap();
        let r = simulate(
            &p,
            Scenario::Deployment,
            &opts,
            &mut MemoryRecorder::default(),
        )
        .unwrap();
        first.push(r.metrics.first_slack_s);
    }
    eprintln!("first slack at 0.9: {:?}, at 1.1: {:?}", first[0], first[1]);
    let t = first[0].expect("10 % slow reel-out goes slack");
    assert!(t < 10.0, "in its first seconds: {t} s");
    assert_eq!(first[1], None, "10 % fast reel-out stays taut");
}
