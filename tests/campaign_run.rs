//! Campaigns end to end: determinism across thread counts, cases re-run alone, sensor noise,
//! slack hunting, and what `tethermc run` writes.

mod python_env;
#[path = "common/shipped.rs"]
mod shipped;

use polars::prelude::DataType;
use std::path::Path;
use tethermc::campaign::query;
use tethermc::campaign::runner::{run_campaign, run_case, RunSettings};
use tethermc::campaign::sampling::Sampler;
use tethermc::campaign::spec::Campaign;
use tethermc::campaign::{ErrorKind, Status};
use tethermc::physics::params::{Params, Scenario};
use tethermc::physics::recorder::{MemoryRecorder, NullRecorder};
use tethermc::physics::sim::{simulate, SimOptions, Unwatched};

/// A small station-keeping campaign: masses, EA and initial conditions dispersed, sensor noise.
const SMALL: &str = r#"
name = "small"
scenario = "stationkeeping"
cases = 24
seed = 7
duration_s = 3000
sampling = "monte_carlo"
[dispersions]
m1_kg = { dist = "normal", sd = 0.01, relative = true }
ea_n = { dist = "uniform", low = 0.9, high = 1.1, relative = true }
theta_i_deg = { dist = "truncated_normal", mean = 1.0, sd = 0.5, low = 0.0, high = 2.0 }
[sensor]
rate_hz = 0.5
theta_sd_deg = 0.01
theta_bias_deg = { dist = "normal", mean = 0.0, sd = 0.005 }
eps_sd_m = 0.002
[traces]
failed_max = 2
worst = 1
"#;

/// The real binary with `args`, run to its end.
fn tethermc<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_tethermc"))
        .args(args)
        .output()
        .unwrap()
}

/// `tethermc run FILE --out DIR --quiet` with the real binary.
fn tethermc_run(file: &Path, out_dir: &Path) -> std::process::Output {
    tethermc(&[
        "run".as_ref(),
        file.as_os_str(),
        "--out".as_ref(),
        out_dir.as_os_str(),
        "--quiet".as_ref(),
    ])
}

/// The rows of `c` run in `dir/one` at 1 thread and in `dir/two` at 2, checked identical.
fn rows_at_one_and_two_threads(dir: &Path, c: &Campaign) -> polars::prelude::DataFrame {
    let one = run_in(&dir.join("one"), c, 1);
    let two = run_in(&dir.join("two"), c, 2);
    assert!(
        one.equals_missing(&two),
        "rows differ between 1 and 2 threads"
    );
    one
}

fn run_in(dir: &Path, c: &Campaign, threads: usize) -> polars::prelude::DataFrame {
    let settings = RunSettings {
        threads,
        ..RunSettings::new(dir)
    };
    let r = run_campaign(c, &settings).unwrap();
    assert_eq!(r.cases, c.cases);
    let df = tethermc::campaign::query(dir, "SELECT * FROM cases ORDER BY case_id").unwrap();
    df.drop("wall_ms").unwrap()
}

#[test]
fn campaign_rows_are_identical_at_one_and_two_threads() {
    let c = Campaign::parse(SMALL, "small.toml").unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let one = rows_at_one_and_two_threads(tmp.path(), &c);
    assert_eq!(one.height(), 24);
    for f in [
        "cases.parquet",
        "summary.parquet",
        "campaign.toml",
        "manifest.json",
    ] {
        assert!(tmp.path().join("one").join(f).exists(), "{f}");
    }
    // The nominal trace says so, and that its sensors were perfect (the campaign's are not).
    let nominal = case_record(&tmp.path().join("one/traces/nominal.mcap"));
    assert_eq!(nominal["case"], "nominal");
    assert_eq!(nominal["sensor"], "perfect");
    assert!(!nominal.contains_key("sensor.theta_sd_deg"), "{nominal:?}");
    assert_eq!(nominal["status"], "ok");
    assert_eq!(nominal["input.m1_kg"], c.base.m1_kg.to_string());
}

/// The `case` metadata record of the MCAP trace at `path`.
fn case_record(path: &Path) -> std::collections::BTreeMap<String, String> {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    summary
        .metadata_indexes
        .iter()
        .map(|ix| mcap::read::metadata(&bytes, ix).unwrap())
        .find(|m| m.name == tethermc::trace::CASE_METADATA)
        .expect("a case record")
        .metadata
}

#[test]
fn a_case_run_alone_equals_the_same_case_inside_the_campaign() {
    let c = Campaign::parse(SMALL, "small.toml").unwrap();
    let sampler = Sampler::new(&c);
    let forward: Vec<_> = (0..6)
        .map(|i| run_case(&c, &sampler, i, &mut NullRecorder, &Unwatched).row)
        .collect();
    // A fresh sampler, cases in reverse order: same inputs, same metrics, same flags.
    let again = Sampler::new(&c);
    for i in (0..6).rev() {
        let mut alone = run_case(&c, &again, i, &mut NullRecorder, &Unwatched).row;
        alone.wall_ms = forward[i as usize].wall_ms;
        assert_eq!(alone, forward[i as usize], "case {i}");
    }
}

#[test]
fn zero_sensor_noise_gives_exactly_the_noiseless_run() {
    let text = SMALL
        .replace("theta_sd_deg = 0.01", "theta_sd_deg = 0.0")
        .replace("eps_sd_m = 0.002", "eps_sd_m = 0.0")
        .replace(
            "theta_bias_deg = { dist = \"normal\", mean = 0.0, sd = 0.005 }",
            "theta_bias_deg = 0.0",
        );
    let noisy_off = Campaign::parse(&text, "quiet.toml").unwrap();
    let no_sensor =
        Campaign::parse(&SMALL[..SMALL.find("[sensor]").unwrap()], "nosensor.toml").unwrap();
    let (a, b) = (Sampler::new(&noisy_off), Sampler::new(&no_sensor));
    for i in 0..4 {
        let ra = run_case(&noisy_off, &a, i, &mut NullRecorder, &Unwatched).row;
        let rb = run_case(&no_sensor, &b, i, &mut NullRecorder, &Unwatched).row;
        let (ma, mb) = (ra.metrics.unwrap(), rb.metrics.unwrap());
        // Sensor updates restart the integrator, so step counts differ; the physics must not.
        for ((name, va), (_, vb)) in ma.columns().zip(mb.columns()) {
            if ["rhs_evals", "steps", "rejected_steps"].contains(&name) {
                continue;
            }
            let (va, vb) = (va.unwrap_or(f64::NAN), vb.unwrap_or(f64::NAN));
            let tol = 1e-6 * va.abs().max(vb.abs()).max(1e-12);
            assert!(
                (va - vb).abs() <= tol || (va.is_nan() && vb.is_nan()),
                "case {i} {name}: {va} vs {vb}"
            );
        }
    }
}

#[test]
fn sensor_noise_of_a_known_sd_shows_in_what_the_reels_were_commanded() {
    // Station-keeping, theta noise only: the law commands l_c1 = l_sk1 (1 - K theta_1,measured),
    // so (1 - l_c1/l_sk1)/K - theta_1,true is the held noise at every sample.
    let text = r#"
name = "noise"
scenario = "stationkeeping"
cases = 1
seed = 3
duration_s = 4000
[sensor]
rate_hz = 1.0
theta_sd_deg = 0.02
"#;
    let c = Campaign::parse(text, "noise.toml").unwrap();
    let ci = Sampler::new(&c).case(0).unwrap();
    let p = ci.params.clone();
    let mut rec = MemoryRecorder::every(1.0);
    tethermc::campaign::runner::simulate_case(&c, ci, &mut rec, &tethermc::physics::sim::Unwatched)
        .unwrap();
    let noise_deg: Vec<f64> = rec
        .samples
        .iter()
        .skip(1)
        .map(|s| {
            let theta1 = s.theta_deg.to_radians() - s.eps_m / s.l_m[0];
            ((1.0 - s.lc_m[0] / p.l_sk1_m) / p.k_theta_per_rad - theta1).to_degrees()
        })
        .collect();
    let n = noise_deg.len() as f64;
    let mean = noise_deg.iter().sum::<f64>() / n;
    let sd = (noise_deg.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    eprintln!("recovered noise: n {n}, mean {mean:e} deg, sd {sd:e} deg (configured 0.02)");
    // sd of a sample sd from ~4000 normal draws: 0.02/sqrt(2 n) = 2.2e-4 deg; allow 5 of them.
    assert!((sd - 0.02).abs() < 5.0 * 0.02 / (2.0 * n).sqrt(), "{sd}");
    assert!(mean.abs() < 5.0 * 0.02 / n.sqrt(), "{mean}");
}

#[test]
fn slack_hunt_finds_slack_and_the_nominal_deployment_has_none() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns/slack-hunt.toml");
    let mut c = Campaign::load(&path).unwrap();
    c.cases = 16;
    let sampler = Sampler::new(&c);
    let rows: Vec<_> = (0..c.cases)
        .map(|i| run_case(&c, &sampler, i, &mut NullRecorder, &Unwatched).row)
        .collect();
    let slack = rows
        .iter()
        .filter(|r| r.status == Status::Ok && r.flags.flag_slack)
        .count();
    eprintln!("slack-hunt: {slack} of {} cases went slack", rows.len());
    assert!(slack >= 2, "slack-hunt must find slack cases");
    let p = Params::nominal(Scenario::Deployment);
    let m = simulate(
        &p,
        Scenario::Deployment,
        &SimOptions::for_scenario(Scenario::Deployment),
        &mut NullRecorder,
    )
    .unwrap()
    .metrics;
    assert_eq!(m.slack_events_1 + m.slack_events_2, 0);
    // Nor does the default libration limit flag it, or deployments dispersed around it: it
    // stays clear of the 4.98 deg the nominal reaches just after the transition.
    let limit = tethermc::campaign::spec::Criteria::default().libration_deg;
    let theta = m
        .max_theta_after_transition_deg
        .expect("the transition ends");
    assert!(limit > 1.5 * theta, "{limit} deg against {theta} deg");
}

#[test]
fn the_traced_failures_are_the_worst_ones() {
    use tethermc::campaign::{failures_worst_first, SLACK_TIME_COLUMN};
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns/slack-hunt.toml");
    let mut c = Campaign::load(&path).unwrap();
    c.cases = 40;
    c.duration_s = 600.0;
    c.traces.failed_max = 3;
    c.traces.nominal = false;
    let tmp = tempfile::tempdir().unwrap();
    run_in(tmp.path(), &c, 2);
    let tables = tethermc::campaign::open_tables(tmp.path()).unwrap();
    let worst = failures_worst_first(tables.cases).collect().unwrap();
    assert!(worst.height() > 3, "slack-hunt fails more than the cap");
    // All fail by slack alone here, so the order is the slack time, longest first.
    let slack: Vec<f64> = worst[SLACK_TIME_COLUMN]
        .f64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    assert!(slack.windows(2).all(|w| w[0] >= w[1]), "{slack:?}");
    let ids: Vec<u64> = worst["case_id"]
        .u64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    let mut traced: Vec<String> = std::fs::read_dir(tmp.path().join("traces"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    traced.sort();
    let mut expected: Vec<String> = ids[..3]
        .iter()
        .map(|id| format!("case-{id:06}.mcap"))
        .collect();
    expected.sort();
    assert_eq!(traced, expected);

    // Each trace says which case of which campaign it is, with what inputs, and how it ended.
    let inputs = c.input_names();
    for (row, id) in ids[..3].iter().enumerate() {
        let case = case_record(&tmp.path().join(format!("traces/case-{id:06}.mcap")));
        assert_eq!(case["campaign"], c.name);
        assert_eq!(case["case"], id.to_string());
        assert_eq!(case["seed"], c.seed.to_string());
        assert_eq!(case["status"], "ok");
        assert_eq!(case["failed"], "true");
        assert!(case["flags_raised"].contains("slack"), "{case:?}");
        for name in &inputs {
            let stored = worst[name.as_str()].f64().unwrap().get(row).unwrap();
            let traced: f64 = case[&format!("input.{name}")].parse().unwrap();
            assert_eq!(traced, stored, "{name} of case {id}");
        }
    }
}

#[test]
fn a_bad_campaign_file_exits_2_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("bad.toml");
    std::fs::write(
        &bad,
        SMALL.replace("sd = 0.01, relative", "sd = -0.01, relative"),
    )
    .unwrap();
    let out_dir = tmp.path().join("out");
    let out = tethermc_run(&bad, &out_dir);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("bad.toml:") && stderr.contains("m1_kg"),
        "{stderr}"
    );
    assert!(!out_dir.exists(), "nothing may be written for bad input");

    // Bad options, likewise.
    let good = tmp.path().join("good.toml");
    std::fs::write(&good, SMALL).unwrap();
    for (option, says) in [
        ("--part-cases=0", "--part-cases 0"),
        ("--part-seconds=0", "--part-seconds 0"),
        ("--shard=4/4", "the index must be below the count"),
        ("--threads=100000", "at most 1024 threads"),
    ] {
        let out = tethermc(&[
            "run".as_ref(),
            good.as_os_str(),
            "--out".as_ref(),
            out_dir.as_os_str(),
            option.as_ref(),
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{option}: {stderr}");
        assert!(stderr.contains(says), "{option}: {stderr}");
        assert!(
            !out_dir.exists(),
            "{option}: nothing may be written for bad input"
        );
    }
}

#[test]
fn a_fresh_run_clears_what_the_old_run_left() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("small.toml");
    std::fs::write(&file, SMALL).unwrap();
    let out_dir = tmp.path().join("out");
    assert!(tethermc_run(&file, &out_dir).status.success());
    let report = tethermc(&["report".as_ref(), out_dir.as_os_str()]);
    assert!(
        report.status.success(),
        "{}",
        String::from_utf8_lossy(&report.stderr)
    );
    assert!(out_dir.join("report.html").is_file());
    // Another seed into the same directory: a fresh run, whose results the old report does
    // not describe.
    let reseeded = SMALL.replace("seed = ", "seed = 1");
    assert_ne!(reseeded, SMALL);
    std::fs::write(&file, reseeded).unwrap();
    let out = tethermc_run(&file, &out_dir);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("note: replacing the finished run of another campaign")
            && stderr.contains("seed: 7 -> 17"),
        "{stderr}"
    );
    assert!(!out_dir.join("report.html").exists());
    // The same campaign again: no news.
    let again = tethermc_run(&file, &out_dir);
    assert!(again.status.success());
    assert!(!String::from_utf8_lossy(&again.stderr).contains("note:"));
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("manifest.json")).unwrap()).unwrap();
    let c = Campaign::load(&file).unwrap();
    assert_eq!(manifest["seed"], c.seed);
}

/// The `/microg` message of a trace of case `case` gives the band columns of its row in the
/// campaign's `cases` table at `dir` (nulls as nulls).
fn microg_message_holds_the_case_columns(trace: &[u8], dir: &Path, case: u64) {
    let messages: Vec<serde_json::Value> = mcap::MessageStream::new(trace)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == tethermc::trace::MICROG_TOPIC)
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .collect();
    let [msg] = &messages[..] else {
        panic!("case {case}: {} /microg messages", messages.len());
    };
    let columns = tethermc::physics::microg::Bands::EMPTY.columns();
    let names: Vec<&str> = columns.iter().map(|(name, _)| *name).collect();
    let sql = format!(
        "SELECT {} FROM cases WHERE case_id = {case}",
        names.join(", ")
    );
    let row = tethermc::campaign::query(dir, &sql).unwrap();
    for name in names {
        let stored = row.column(name).unwrap().f64().unwrap().get(0);
        let traced = msg[name].as_f64();
        let same = match (stored, traced) {
            (Some(a), Some(b)) => (a - b).abs() <= 4.0 * f64::EPSILON * a.abs(),
            (a, b) => a.is_none() && b.is_none(),
        };
        assert!(
            same,
            "case {case} {name}: {stored:?} stored, {traced:?} traced"
        );
    }
    assert!(msg["residual_accel_qs_rms_g"].as_f64().is_some(), "{msg}");
}

#[test]
fn replay_reproduces_stored_rows_bit_for_bit_and_writes_the_trace() {
    let c = Campaign::parse(SMALL, "small.toml").unwrap();
    let tmp = tempfile::tempdir().unwrap();
    run_in(tmp.path(), &c, 2);
    for case in [0, 5, 23] {
        let trace = tmp.path().join(format!("replay-{case}.mcap"));
        let r = tethermc::campaign::replay::replay(tmp.path(), case, Some(&trace), false).unwrap();
        assert!(r.differences.is_empty(), "case {case}: {:?}", r.differences);
        assert!(r.compared > 30);
        let bytes = std::fs::read(&trace).unwrap();
        let summary = mcap::Summary::read(&bytes)
            .unwrap()
            .expect("summary section");
        assert!(summary.stats.unwrap().message_count > 100);
        microg_message_holds_the_case_columns(&bytes, tmp.path(), case);
    }
    let err = tethermc::campaign::replay::replay(tmp.path(), 99, None, false).unwrap_err();
    assert!(err.to_string().contains("case 99"), "{err}");
    assert_eq!(err.kind(), ErrorKind::BadInput, "{err}");
    let out = tethermc(&["replay", &tmp.path().display().to_string(), "--case", "99"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!("cases 0 to {}", c.cases - 1)),
        "{stderr}"
    );

    // A stored value one part in 1e15 off is caught.
    use polars::prelude::*;
    let cases = tmp.path().join("cases.parquet");
    let mut df = tethermc::campaign::query(tmp.path(), "SELECT * FROM cases").unwrap();
    df = df
        .lazy()
        .with_column(col("tension_max_1_n") * lit(1.0 + 1e-15))
        .collect()
        .unwrap();
    tethermc::campaign::store::parquet::write_parquet(
        &df,
        &cases,
        &[],
        tethermc::campaign::store::parquet::FileRole::Table,
    )
    .unwrap();
    // Its manifest then records no checksums (as an earlier tethermc's), or readers would
    // refuse the changed table before replay compares it.
    let manifest_path = tmp.path().join("manifest.json");
    let mut manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&manifest_path).unwrap()).unwrap();
    manifest.as_object_mut().unwrap().remove("files");
    std::fs::write(&manifest_path, manifest.to_string()).unwrap();
    let r = tethermc::campaign::replay::replay(tmp.path(), 5, None, false).unwrap();
    let columns: Vec<&str> = r.differences.iter().map(|d| d.column.as_str()).collect();
    assert_eq!(columns, ["tension_max_1_n"]);
}

/// The libration pump (K_theta < 0) drives the station-keeping run to a singular reel command
/// near 5,300 s (an error row); impossible masses are rejected before running (a rejected
/// row).
const DIVERGING: &str = r#"
name = "diverging"
scenario = "stationkeeping"
cases = 10
seed = 1
duration_s = 6000
[set]
k_theta_per_rad = -0.55
[dispersions]
m2_kg = { dist = "normal", mean = 5000.0, sd = 6000.0 }
"#;

#[test]
fn diverging_and_impossible_cases_are_error_and_rejected_rows_and_the_campaign_goes_on() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("diverging.toml");
    std::fs::write(&file, DIVERGING).unwrap();
    let dir = tmp.path().join("out");
    let out = tethermc_run(&file, &dir);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let df = tethermc::campaign::query(
        &dir,
        "SELECT case_id, m2_kg, status, error FROM cases ORDER BY case_id",
    )
    .unwrap();
    assert_eq!(df.height(), 10);
    let status: Vec<_> = df
        .column("status")
        .unwrap()
        .str()
        .unwrap()
        .iter()
        .map(|s| s.unwrap())
        .collect();
    let errors: Vec<_> = df
        .column("error")
        .unwrap()
        .str()
        .unwrap()
        .iter()
        .map(|s| s.unwrap())
        .collect();
    let m2: Vec<f64> = df
        .column("m2_kg")
        .unwrap()
        .f64()
        .unwrap()
        .iter()
        .map(|v| v.unwrap())
        .collect();
    for ((e, m), s) in errors.iter().zip(&m2).zip(&status) {
        if *m <= 0.0 {
            assert_eq!(*s, "rejected", "{df}");
            assert!(e.contains("m2_kg"), "{e}");
        } else {
            assert_eq!(*s, "error", "{df}");
        }
    }
    assert!(
        m2.iter().any(|&m| m <= 0.0) && m2.iter().any(|&m| m > 0.0),
        "{m2:?}"
    );
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    let rows = &manifest["rows_per_status"];
    let rejected = m2.iter().filter(|&&m| m <= 0.0).count();
    assert_eq!(rows["rejected"], rejected);
    assert_eq!(rows["error"], 10 - rejected);
    assert_eq!(rows["ok"], 0);
    // A rejected case replays to its row, with nothing to trace; an error case to its row
    // and the trace of how far it got.
    let first = |want: &str| status.iter().position(|s| *s == want).unwrap() as u64;
    let rejected =
        tethermc::campaign::replay::replay(&dir, first("rejected"), None, false).unwrap();
    assert!(rejected.differences.is_empty() && rejected.trace.is_none());
    let errored = tethermc::campaign::replay::replay(&dir, first("error"), None, false).unwrap();
    assert!(errored.differences.is_empty());
    assert!(errored.trace.is_some_and(|t| t.is_file()));
    let shown = tethermc(&[
        "replay".as_ref(),
        dir.as_os_str(),
        "--case".as_ref(),
        first("rejected").to_string().as_ref(),
    ]);
    let said = String::from_utf8_lossy(&shown.stdout);
    assert!(
        said.contains(
            "status rejected, it did not run to its end, no trace (rejected before it ran)"
        ) && !said.contains("(failed)"),
        "{said}"
    );
}

#[test]
fn pyarrow_reads_the_tables_of_a_real_campaign() {
    let Some(python) = python_env::python() else {
        return;
    };
    let c = Campaign::parse(SMALL, "small.toml").unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let polars_rows = run_in(tmp.path(), &c, 2);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/check_parquet.py");
    let out = std::process::Command::new(python)
        .arg(script)
        .arg(tmp.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["cases"]["rows"], 24);
    let columns: Vec<&str> = report["cases"]["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c[0].as_str().unwrap())
        .collect();
    let mut expected: Vec<&str> = polars_rows
        .get_column_names()
        .iter()
        .map(|n| n.as_str())
        .collect();
    expected.push("wall_ms");
    assert_eq!(columns, expected);
    for input in c.input_names() {
        assert!(columns.contains(&input.as_str()), "{input}");
    }
}

/// How sensor noise reaches the g-laboratory (Eq. 37): theta enters theta_1 and theta_2 alike,
/// so both reels move in proportion to their lengths, both tensions change by EA K_theta
/// dtheta and their difference, which is what m2 feels, does not; eps enters them with
/// opposite signs, so the tensions move apart by EA K_theta deps (1/l_1 + 1/l_2), quasi-
/// statically 8.4e-4 g per metre at the nominal values. With unequal EAs theta noise reaches
/// it too.
#[test]
fn eps_noise_reaches_the_laboratory_and_theta_noise_only_with_unequal_tethers() {
    // `set`: more [set] lines.
    let rms_set_g = |set: &str, sensor: &str| -> f64 {
        let c = Campaign::parse(
            &format!(
                "name = \"n\"\nscenario = \"stationkeeping\"\ncases = 1\nseed = 3\n\
                 duration_s = 3000\n[set]\ntheta_i_deg = 0.0\neps_i_m = 0.0\n{set}\n\
                 [sensor]\nrate_hz = 1.0\n{sensor}\n"
            ),
            "noise.toml",
        )
        .unwrap();
        let run = run_case(&c, &Sampler::new(&c), 0, &mut NullRecorder, &Unwatched);
        assert_eq!(run.row.status, Status::Ok, "{:?}", run.row.error);
        run.row.metrics.unwrap().residual_accel_rms_g
    };
    let rms_g = |sensor: &str| rms_set_g("", sensor);
    // From rest at the equilibrium, with the same 1-s sensor steps and noise too small to
    // matter: the numerical floor.
    let floor = rms_g("theta_sd_deg = 1e-9");
    let theta = rms_g("theta_sd_deg = 0.01");
    // 0.01 deg is 0.17 mrad: felt like eps noise of l_1 theta (0.16 m), it would cost 1e-4 g.
    assert!(
        floor < 1e-12 && theta < 1e-12,
        "theta noise {theta:e} g, floor {floor:e} g"
    );
    let p = Params::nominal(Scenario::Stationkeeping);
    let sd_m = 1e-4;
    let l = tethermc::physics::scenario::station_keeping_equilibrium(&p).l_m;
    let quasi_static_g = p.ea1_n * p.k_theta_per_rad * (1.0 / l[0] + 1.0 / l[1]) * sd_m
        / (p.m2_kg * tethermc::physics::constants::G0_M_S2);
    let eps = rms_g(&format!("eps_sd_m = {sd_m}"));
    assert!(
        eps > 100.0 * floor,
        "eps noise {eps:e} g, floor {floor:e} g"
    );
    assert!(
        (eps / quasi_static_g - 1.0).abs() < 0.5,
        "eps noise {eps:e} g against {quasi_static_g:e} g quasi-static"
    );
    // With the tethers' EAs apart the two tensions no longer change alike: theta noise moves
    // their difference by (EA2 - EA1) K_theta dtheta, quasi-statically.
    let ea1_n = 0.97 * p.ea2_n;
    let mismatched = |sensor: &str| rms_set_g(&format!("ea1_n = {ea1_n}"), sensor);
    let sd_deg: f64 = 1e-3;
    let quasi_static_g = (p.ea2_n - ea1_n) * p.k_theta_per_rad * sd_deg.to_radians()
        / (p.m2_kg * tethermc::physics::constants::G0_M_S2);
    let theta = mismatched(&format!("theta_sd_deg = {sd_deg}"));
    let quiet = mismatched("theta_sd_deg = 1e-9");
    assert!(
        theta > 0.5 * quasi_static_g && theta < 2.0 * quasi_static_g && quiet < 0.2 * theta,
        "theta noise {theta:e} g against {quasi_static_g:e} g quasi-static, {quiet:e} g without"
    );
}

#[test]
fn run_warns_of_likely_mistakes_and_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("w.toml");
    std::fs::write(
        &file,
        "name = \"w\"\nscenario = \"stationkeeping\"\ncases = 2\nseed = 1\nduration_s = 1500\n\
         [dispersions]\nreel_speed_factor1 = { dist = \"uniform\", low = 0.9, high = 1.1 }\n\
         [traces]\nnominal = false\n",
    )
    .unwrap();
    let out = tethermc_run(&file, &tmp.path().join("out"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("warning: ")
            && stderr.contains(
                "dispersions.reel_speed_factor1: the stationkeeping scenario does not use"
            ),
        "{stderr}"
    );
}

/// Cases that did not run to their end are traced as far as they got, and their trace says
/// so as the table does (status, error, and no `failed`: null in the table); cases rejected
/// before they ran have nothing to trace.
#[test]
fn unfinished_cases_are_traced_as_the_table_has_them_and_rejected_ones_not_at_all() {
    let tmp = tempfile::tempdir().unwrap();
    let base = "scenario = \"stationkeeping\"\ncases = 3\nseed = 1\nduration_s = 1500\n";
    let traced = |name: &str, extra: &str| {
        let file = tmp.path().join(format!("{name}.toml"));
        std::fs::write(&file, format!("name = \"{name}\"\n{base}{extra}")).unwrap();
        let out_dir = tmp.path().join(name);
        let out = tethermc_run(&file, &out_dir);
        assert_eq!(
            out.status.code(),
            Some(1),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let mut names: Vec<String> = std::fs::read_dir(out_dir.join("traces"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        (out_dir, names)
    };
    let (dir, names) = traced("budget", "[integrator]\nmax_rhs_evals = 300\n");
    assert_eq!(
        names,
        [
            "case-000000.mcap",
            "case-000001.mcap",
            "case-000002.mcap",
            "nominal.mcap"
        ]
    );
    let failed = query(&dir, "SELECT count(*) AS n FROM cases WHERE failed IS NULL").unwrap();
    assert_eq!(failed.column("n").unwrap().u32().unwrap().get(0), Some(3));
    // The nominal case has the same budget.
    for name in &names {
        let case = case_record(&dir.join("traces").join(name));
        assert_eq!(case["status"], "timeout", "{case:?}");
        assert!(
            case["error"].contains("right-hand-side evaluations"),
            "{case:?}"
        );
        assert_eq!(case["failed"], "", "{case:?}");
    }

    let (dir, names) = traced(
        "impossible",
        "[dispersions]\nea1_n = { dist = \"uniform\", low = 0.001, high = 0.01 }\n",
    );
    assert_eq!(names, ["nominal.mcap"]);
    // The nominal (not dispersed) ran to its end: passed or failed on its flags.
    let nominal = case_record(&dir.join("traces/nominal.mcap"));
    assert_eq!(nominal["status"], "ok", "{nominal:?}");
    assert!(
        ["true", "false"].contains(&nominal["failed"].as_str()),
        "{nominal:?}"
    );
}

/// `--cases N` runs the file's first N Monte Carlo cases, the same rows as the full run's,
/// into a directory of their own by default; N = 0 is bad input.
#[test]
fn fewer_cases_are_the_first_cases_of_the_full_campaign() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("small.toml");
    std::fs::write(&file, SMALL).unwrap();
    let c = Campaign::parse(SMALL, "small.toml").unwrap();
    let full = run_in(&tmp.path().join("full"), &c, 2);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tethermc"))
        .args([
            "run".as_ref(),
            file.as_os_str(),
            "--cases".as_ref(),
            "5".as_ref(),
        ])
        .arg("--quiet")
        .current_dir(tmp.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let dir = tmp.path().join("reports/small-5-cases");
    let few = query(&dir, "SELECT * FROM cases ORDER BY case_id").unwrap();
    let few = few.drop("wall_ms").unwrap();
    let first = full.slice(0, 5);
    assert_eq!(few.height(), 5);
    assert!(few.equals_missing(&first), "{few}\n{first}");
    assert!(
        std::fs::read_to_string(dir.join("campaign.toml"))
            .unwrap()
            .contains("\ncases = 5\n"),
        "the resolved campaign records the cases it ran"
    );
    let zero = tethermc(&[
        "run".as_ref(),
        file.as_os_str(),
        "--cases".as_ref(),
        "0".as_ref(),
    ]);
    assert_eq!(zero.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&zero.stderr).contains("--cases 0: cases must be >= 1"));
}

/// Station-keeping under the Station's random forcing (crew activity), its level dispersed.
const CREW: &str = r#"
name = "crew"
scenario = "stationkeeping"
cases = 6
seed = 11
duration_s = 2000
[set]
station_psd_f_lo_hz = 0.01
station_psd_f_hi_hz = 0.3
[dispersions]
station_psd_n2_per_hz = { dist = "lognormal", median = 100.0, sigma = 0.5 }
"#;

#[test]
fn the_station_forcing_is_the_cases_own_at_any_thread_count_and_on_replay() {
    let c = Campaign::parse(CREW, "crew.toml").unwrap();
    let tmp = tempfile::tempdir().unwrap();
    rows_at_one_and_two_threads(tmp.path(), &c);
    for case in [0, 4] {
        let r =
            tethermc::campaign::replay::replay(&tmp.path().join("two"), case, None, false).unwrap();
        assert!(r.differences.is_empty(), "case {case}: {:?}", r.differences);
    }
    // Each case draws its own forcing: at the same level, two cases feel different forces.
    let text = CREW[..CREW.find("[dispersions]").unwrap()]
        .replace("[set]\n", "[set]\nstation_psd_n2_per_hz = 100.0\n");
    let fixed = Campaign::parse(&text, "fixed.toml").unwrap();
    let sampler = Sampler::new(&fixed);
    let rms: Vec<f64> = (0..2)
        .map(|i| {
            let row = run_case(&fixed, &sampler, i, &mut NullRecorder, &Unwatched).row;
            row.metrics.unwrap().residual_accel_rms_g
        })
        .collect();
    assert!(rms[0] > 1e-8 && rms[1] > 1e-8, "{rms:?}");
    assert_ne!(rms[0], rms[1]);
}

/// A short crawl campaign under exact gravity: a 1,000-s excursion from t = 500 s, crawl speeds
/// and accelerations from gentle to fast, accelerometers from quiet to noisy.
const CRAWL: &str = r#"
name = "crawl"
scenario = "crawl"
cases = 8
seed = 5
duration_s = 8000
sampling = "latin_hypercube"
[set]
profile1_start_s = 500
profile1_hold_s = 1000
[environment]
exact_gravity = true
[dispersions]
profile1_level_g = { dist = "uniform", low = 2e-4, high = 2e-3 }
crawl_speed_m_s = { dist = "uniform", low = 0.5, high = 5.0 }
crawl_accel_m_s2 = { dist = "uniform", low = 0.001, high = 0.03 }
accel_noise_g_rt_hz = { dist = "lognormal", median = 1e-9, sigma = 2.0 }
accel_bias_g = { dist = "normal", mean = 0.0, sd = 1e-9 }
"#;

#[test]
fn crawl_rows_are_identical_at_one_and_two_threads_and_replay_bit_for_bit() {
    let c = Campaign::parse(CRAWL, "crawl.toml").unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let one = rows_at_one_and_two_threads(tmp.path(), &c);
    let travel = one.column("crawl_travel_m").unwrap().f64().unwrap();
    assert!(travel.iter().all(|t| t.is_some_and(|t| t > 100.0)), "{one}");
    for case in 0..c.cases {
        let trace = tmp.path().join(format!("replay-{case}.mcap"));
        let dir = tmp.path().join("two");
        let r = tethermc::campaign::replay::replay(&dir, case, Some(&trace), false).unwrap();
        assert!(r.differences.is_empty(), "case {case}: {:?}", r.differences);
        // The trace has every accelerometer sample of the run: one per 10 s, ends included.
        let bytes = std::fs::read(&trace).unwrap();
        let readings = mcap::MessageStream::new(&bytes)
            .unwrap()
            .filter(|m| m.as_ref().unwrap().channel.topic == tethermc::trace::ACCELEROMETER_TOPIC)
            .count();
        assert_eq!(readings, 801, "case {case}");
    }
}

/// Crawl campaigns of two cases under Hill's equations, the trim from the matched state, with
/// `set` as their `[set]`.
fn crawl_variant(set: &str) -> String {
    format!(
        "name = \"variant\"\nscenario = \"crawl\"\ncases = 2\nseed = 3\nduration_s = 8000\n\
         [set]\n{set}\n\
         [dispersions]\nm2_kg = {{ dist = \"uniform\", low = 0.99, high = 1.01, relative = true }}\n"
    )
}

#[test]
fn the_crawler_s_flags_follow_its_columns_and_count_in_failed() {
    let tmp = tempfile::tempdir().unwrap();
    let excursion = "profile1_start_s = 500\nprofile1_level_g = 1e-4\nprofile1_hold_s = 1000";
    // (what is set, the crawler's flags expected: g_target, crawl_slack, trim)
    let variants = [
        // No excursion, the lab at the C.M. reads 0: the trim's first check is within its
        // dead band.
        ("profile1_hold_s = 0".into(), [false; 3]),
        // Under exact gravity the lab is 1.2 m from the orbit centre (4.4e-7 g) and the trim
        // may not move.
        (
            "profile1_hold_s = 0\ntrim_max_moves = 0\nexact_gravity = 1".into(),
            [false, false, true],
        ),
        // 280 m at 2 cm/s: the target is not reached by the end, and no check comes after.
        (
            format!("{excursion}\ncrawl_speed_m_s = 0.02"),
            [true, false, true],
        ),
        // 0.05 m/s^2 over ramps of 20 s pulls harder than the tension holds: slack.
        (
            format!(
                "{excursion}\ncrawl_accel_m_s2 = 0.05\ncrawl_ramp_min_s = 1\ncrawl_speed_m_s = 1"
            ),
            [true, true, true],
        ),
    ];
    for (k, (set, expected)) in variants.iter().enumerate() {
        let file = tmp.path().join(format!("variant-{k}.toml"));
        std::fs::write(&file, crawl_variant(set)).unwrap();
        let dir = tmp.path().join(format!("variant-{k}"));
        let out = tethermc_run(&file, &dir);
        assert!(
            out.status.success(),
            "{set}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let rows = query(
            &dir,
            "SELECT flag_g_target, flag_crawl_slack, flag_trim, g_targets_missed > 0 AS missed, \
             crawl_slack_events > 0 AS slack, trim_converged = 0 AS unconverged, \
             flag_slack OR flag_overtension OR flag_libration OR flag_unsettled OR flag_microg \
             AS others, failed FROM cases WHERE status = 'ok'",
        )
        .unwrap();
        assert_eq!(rows.height(), 2, "{set}: {rows}");
        let column = |name: &str| -> Vec<bool> {
            let values = rows.column(name).unwrap().bool().unwrap();
            values.iter().map(Option::unwrap).collect()
        };
        let flags = ["flag_g_target", "flag_crawl_slack", "flag_trim"].map(column);
        let from_columns = ["missed", "slack", "unconverged"].map(column);
        let (others, failed) = (column("others"), column("failed"));
        for i in 0..2 {
            let raised = flags.each_ref().map(|f| f[i]);
            assert_eq!(raised, *expected, "{set}: case {i}: {rows}");
            assert_eq!(
                raised,
                from_columns.each_ref().map(|f| f[i]),
                "{set}: {rows}"
            );
            assert_eq!(
                failed[i],
                others[i] || raised.contains(&true),
                "{set}: {rows}"
            );
        }
    }
    // Without the crawler none is raised (its columns are null).
    let small = tmp.path().join("small.toml");
    std::fs::write(&small, SMALL.replace("cases = 24", "cases = 3")).unwrap();
    assert!(tethermc_run(&small, &tmp.path().join("small"))
        .status
        .success());
    let raised = query(
        &tmp.path().join("small"),
        "SELECT count(*) AS n FROM cases WHERE flag_g_target OR flag_crawl_slack OR flag_trim \
         OR crawl_travel_m IS NOT NULL",
    )
    .unwrap();
    assert_eq!(raised.column("n").unwrap().u32().unwrap().get(0), Some(0));
}

/// Every shipped campaign runs: its first cases (2; a Latin hypercube drawn anew for them;
/// a subset simulation 10 per level, at least 10 runs) all run to their end.
#[test]
fn every_shipped_campaign_runs_its_first_cases() {
    let tmp = tempfile::tempdir().unwrap();
    let files = shipped::shipped();
    assert!(files.len() >= 7, "{files:?}");
    for file in &files {
        let name = file.file_stem().unwrap().to_string_lossy();
        let out_dir = tmp.path().join(name.as_ref());
        let subset = std::fs::read_to_string(file)
            .unwrap()
            .contains("sampling = \"subset\"");
        let cases = if subset { "10" } else { "2" };
        let out = tethermc(&[
            "run".as_ref(),
            file.as_os_str(),
            "--cases".as_ref(),
            cases.as_ref(),
            "--out".as_ref(),
            out_dir.as_os_str(),
            "--quiet".as_ref(),
        ]);
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let counts = query(
            &out_dir,
            "SELECT count(*) AS n, sum(CAST(status = 'ok' AS INT)) AS ok FROM cases",
        )
        .unwrap();
        let n = counts.column("n").unwrap().u32().unwrap().get(0).unwrap();
        let ok = counts
            .column("ok")
            .unwrap()
            .cast(&DataType::UInt32)
            .unwrap();
        assert_eq!(ok.u32().unwrap().get(0), Some(n), "{name}");
        assert!(if subset { n >= 10 } else { n == 2 }, "{name}: {n} cases");
    }
}
