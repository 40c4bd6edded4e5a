//! Margins end to end: in the rows real campaigns write (read back from `cases.parquet`), every
//! flag is its margin's sign and the margins read the figures they rest on; the extremes under
//! them do not move with the integrator's step.

use polars::prelude::*;
use std::path::Path;
use tethermc::campaign::margins::Margins;
use tethermc::campaign::query;
use tethermc::campaign::spec::Campaign;
use tethermc::physics::params::{Params, Scenario};
use tethermc::physics::recorder::NullRecorder;
use tethermc::physics::sim::{simulate, SimOptions};

/// Each flag with a margin, and its margin.
const PAIRS: [(&str, &str); 7] = [
    ("flag_slack", "margin_slack_m"),
    ("flag_overtension", "margin_overtension_n"),
    ("flag_libration", "margin_libration_deg"),
    ("flag_unsettled", "margin_unsettled_s"),
    ("flag_microg", "margin_microg_dex"),
    ("flag_crawl_slack", "margin_crawl_slack_m"),
    ("flag_trim", "margin_trim_g"),
];

fn shipped(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("campaigns/{name}.toml"))
}

/// `tethermc run FILE --cases N --out DIR --quiet` with the real binary; every case must run.
fn run(file: &Path, cases: u64, dir: &Path) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tethermc"))
        .arg("run")
        .arg(file)
        .args(["--cases", &cases.to_string(), "--quiet", "--out"])
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// One number of a one-row query.
fn count(dir: &Path, sql: &str) -> u64 {
    let df = query(dir, sql).unwrap();
    let c = df.columns()[0].cast(&DataType::UInt64).unwrap();
    c.u64().unwrap().get(0).unwrap()
}

#[test]
fn every_flag_is_its_margin_s_sign_in_real_campaign_rows() {
    let tmp = tempfile::tempdir().unwrap();
    assert_eq!(PAIRS.map(|p| p.1), Margins::NAMES);
    let mut raised = [0; PAIRS.len()];
    for (name, cases) in [("quickstart", 40), ("slack-hunt", 40), ("variable-g", 6)] {
        let dir = tmp.path().join(name);
        run(&shipped(name), cases, &dir);
        assert_eq!(
            count(&dir, "SELECT count(*) FROM cases WHERE status <> 'ok'"),
            0
        );
        for (k, (flag, margin)) in PAIRS.iter().enumerate() {
            let sql =
                format!("SELECT count(*) FROM cases WHERE {flag} <> coalesce({margin} < 0, false)");
            assert_eq!(count(&dir, &sql), 0, "{name}: {flag} against {margin}");
            raised[k] += count(&dir, &format!("SELECT count(*) FROM cases WHERE {flag}"));
        }
        // The margins that every run has are never null.
        let sql = "SELECT count(*) FROM cases WHERE margin_overtension_n IS NULL \
                   OR margin_unsettled_s IS NULL OR margin_microg_dex IS NULL";
        assert_eq!(count(&dir, sql), 0, "{name}");
        let c = Campaign::load(&shipped(name)).unwrap().criteria;
        // They read their figures: the least stretch, the limit minus the peak tension.
        let sql = format!(
            "SELECT count(*) FROM cases WHERE margin_slack_m <> least(stretch_min_1_m, \
             stretch_min_2_m) OR margin_overtension_n <> {:?} - greatest(tension_max_1_n, \
             tension_max_2_n)",
            c.overtension_n
        );
        assert_eq!(count(&dir, &sql), 0, "{name}");
    }
    eprintln!("flags raised over the three campaigns, in the order of {PAIRS:?}: {raised:?}");
    // Slack (slack-hunt), micro-g and the trim (quickstart, variable-g) are raised in some
    // rows and not in others: the equality above is not that of two constants.
    for k in [0, 4, 6] {
        assert!(
            raised[k] > 0 && raised[k] < 86,
            "{}: {}",
            PAIRS[k].0,
            raised[k]
        );
    }
}

#[test]
fn the_slack_flag_is_the_one_the_events_gave_and_the_margin_its_depth() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("slack-hunt");
    run(&shipped("slack-hunt"), 40, &dir);
    // No grace, no allowed duration: slack is any slack onset, and the margin is negative
    // exactly then, by the depth of the slack.
    let sql = "SELECT count(*) FROM cases WHERE \
               flag_slack <> (slack_events_1 + slack_events_2 > 0)";
    assert_eq!(count(&dir, sql), 0);
    let sql = "SELECT count(*) FROM cases WHERE flag_slack AND NOT margin_slack_m < 0";
    assert_eq!(count(&dir, sql), 0);
    assert!(count(&dir, "SELECT count(*) FROM cases WHERE flag_slack") >= 5);
    // `failures` gives the margins of the flags raised.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tethermc"))
        .arg("failures")
        .arg(&dir)
        .args(["--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let listed: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let listed = listed.as_array().unwrap();
    assert!(listed.len() >= 5);
    for f in listed {
        assert_eq!(f["flags"], serde_json::json!(["flag_slack"]), "{f}");
        let margins = f["margins"].as_object().unwrap();
        assert_eq!(margins.len(), 1, "{f}");
        assert!(margins["margin_slack_m"].as_f64().unwrap() < 0.0, "{f}");
    }
    // With an allowed duration of 20 s only the longer episodes fail, and the margin follows.
    let text = std::fs::read_to_string(shipped("slack-hunt")).unwrap();
    let allowed = text.replace("slack_max_duration_s = 0.0", "slack_max_duration_s = 20.0");
    assert_ne!(allowed, text);
    let file = tmp.path().join("allowed.toml");
    std::fs::write(&file, allowed).unwrap();
    let dir = tmp.path().join("allowed");
    run(&file, 40, &dir);
    let sql = "SELECT count(*) FROM cases WHERE flag_slack <> (max_slack_after_grace_s > 20) \
               OR flag_slack <> (margin_slack_m < 0)";
    assert_eq!(count(&dir, sql), 0);
    let short = "SELECT count(*) FROM cases WHERE slack_events_1 + slack_events_2 > 0 \
                 AND NOT flag_slack AND margin_slack_m > 0";
    let long = "SELECT count(*) FROM cases WHERE flag_slack";
    let (short, long) = (count(&dir, short), count(&dir, long));
    eprintln!("slack-hunt, 20 s allowed: {short} cases slack for less, {long} for longer");
    assert!(short > 0 && long > 0, "{short} short, {long} long");
}

/// The nominal deployment's extremes at rtol `rtol` and largest step `max_step_s`.
fn deployment_extremes(rtol: f64, max_step_s: f64) -> [f64; 7] {
    let p = Params::nominal(Scenario::Deployment);
    let o = SimOptions {
        rtol,
        max_step_s,
        ..SimOptions::for_scenario(Scenario::Deployment)
    };
    let m = simulate(&p, Scenario::Deployment, &o, &mut NullRecorder)
        .unwrap()
        .metrics;
    [
        m.tension_min_1_n,
        m.tension_max_1_n,
        m.tension_min_2_n,
        m.tension_max_2_n,
        m.max_theta_after_transition_deg.unwrap(),
        m.stretch_min_1_m.unwrap(),
        m.stretch_min_2_m.unwrap(),
    ]
}

#[test]
fn val_extremes_on_the_dense_output_do_not_move_with_the_step() {
    // Read at step ends, the peak tension of tether 1 was 398.1345 N at rtol 1e-9 and
    // 398.1559 N at 1e-12 (0.021 N apart), the least 4.1767 and 4.1736 N, the peak theta
    // 4.982 and 5.024 deg. Located inside the steps they agree to 3e-8 N and 1e-11 deg
    // (measured), with 2.8 times as many steps at 1e-12 and 10 times as many at 1 s.
    let coarse = deployment_extremes(1e-9, f64::INFINITY);
    let fine = deployment_extremes(1e-12, f64::INFINITY);
    let short = deployment_extremes(1e-9, 1.0);
    // N, N, N, N, deg, m, m: far below the 0.01 N that the step ends moved by.
    let tol = [1e-6, 1e-6, 1e-6, 1e-6, 1e-8, 1e-8, 1e-8];
    for other in [fine, short] {
        for k in 0..7 {
            let d = (other[k] - coarse[k]).abs();
            assert!(
                d < tol[k],
                "extreme {k}: {} against {}",
                other[k],
                coarse[k]
            );
        }
    }
}
