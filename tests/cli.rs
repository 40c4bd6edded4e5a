//! Drives the real `tethermc` binary in a fresh temporary directory.

use std::path::Path;
use std::process::{Command, Output};
use tethermc::physics::metrics::Metrics;
use tethermc::physics::params::Params;
use tethermc::trace::CSV_HEADER;

fn tethermc(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tethermc"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("cannot start tethermc")
}

/// `tethermc sim stationkeeping --duration-s 1000 EXTRA...` in `dir`.
fn sim_1000_s(dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["sim", "stationkeeping", "--duration-s", "1000"];
    args.extend_from_slice(extra);
    tethermc(dir, &args)
}

fn stdout(out: &Output) -> String {
    String::from_utf8(out.stdout.clone()).unwrap()
}

fn stderr(out: &Output) -> String {
    String::from_utf8(out.stderr.clone()).unwrap()
}

fn metric_names() -> Vec<&'static str> {
    Metrics::NAMES.to_vec()
}

#[test]
fn sim_json_has_exactly_the_metric_keys() {
    let dir = tempfile::tempdir().unwrap();
    let out = tethermc(
        dir.path(),
        &["sim", "stationkeeping", "--duration-s", "2000", "--json"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    let mut expected = metric_names();
    keys.sort_unstable();
    expected.sort_unstable();
    assert_eq!(keys, expected);
    assert!(v["decel_start_s"].is_null());
    assert!(v["rhs_evals"].as_u64().unwrap() > 0);
}

#[test]
fn sim_table_names_every_metric_after_a_header() {
    let dir = tempfile::tempdir().unwrap();
    let out = tethermc(
        dir.path(),
        &["sim", "stationkeeping", "--duration-s", "500"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(
        text.starts_with("scenario   stationkeeping\nduration   500 s\n"),
        "{text}"
    );
    for name in metric_names() {
        assert!(
            text.lines().any(|l| l.starts_with(&format!("{name} "))),
            "{name} missing:\n{text}"
        );
    }
    assert!(text
        .lines()
        .any(|l| l.starts_with("decel_start_s") && l.contains("never")));
}

#[test]
fn unphysical_set_fails_with_code_2_naming_the_parameter() {
    let dir = tempfile::tempdir().unwrap();
    let out = tethermc(dir.path(), &["sim", "stationkeeping", "--set", "m1_kg=-1"]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains("--set m1_kg=-1") && err.contains("> 0"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "printed once: {err}");
}

#[test]
fn unknown_set_lists_the_valid_names() {
    let dir = tempfile::tempdir().unwrap();
    let out = tethermc(dir.path(), &["sim", "deployment", "--set", "nonsense=1"]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(err.contains("nonsense"), "{err}");
    for spec in Params::table() {
        assert!(err.contains(spec.name), "{} not listed: {err}", spec.name);
    }
}

#[test]
fn malformed_set_and_inconsistent_parameters_are_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["sim", "stationkeeping", "--set", "m1_kg"][..],
        &["sim", "stationkeeping", "--set", "m1_kg=heavy"],
        &["sim", "stationkeeping", "--set", "l_e1_m=10"],
        &["sim", "stationkeeping", "--duration-s", "-5"],
        &["sim", "stationkeeping", "--rtol", "2"],
        &["sim", "stationkeeping", "--rtol", "1e-20"],
        &["sim", "orbit"],
        // More than 1e6 samples: refused before anything is written.
        &[
            "sim",
            "stationkeeping",
            "--trace-rate-hz",
            "1e300",
            "--csv",
            "h.csv",
        ],
    ] {
        let out = tethermc(dir.path(), args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        // The run never started.
        assert!(
            !stderr(&out).contains("simulation failed"),
            "{args:?}: {}",
            stderr(&out)
        );
    }
    assert!(!dir.path().join("h.csv").exists());
}

#[test]
fn sets_apply_in_order_and_name_each_parameter_once() {
    let dir = tempfile::tempdir().unwrap();
    let base = ["sim", "stationkeeping", "--duration-s", "200", "--json"];
    let run = |extra: &[&str]| {
        let out = tethermc(dir.path(), &[&base[..], extra].concat());
        assert!(out.status.success(), "{}", stderr(&out));
        serde_json::from_str::<serde_json::Value>(&stdout(&out)).unwrap()
    };
    let split = run(&["--set", "theta_i_deg=2", "--set", "eps_i_m=0.2"]);
    let joined = run(&["--set", "theta_i_deg=2,eps_i_m=0.2"]);
    assert_eq!(split, joined);
    assert_ne!(split, run(&[]));
    // A parameter given twice, or by two names (ea_n sets ea1_n too), is ambiguous, as it is
    // in a campaign file: refused, whichever comes first.
    for (sets, says) in [
        (
            "ea_n=61645,ea1_n=50000",
            "ea_n and ea1_n set the same parameter",
        ),
        (
            "ea1_n=50000,ea_n=61645",
            "ea1_n and ea_n set the same parameter",
        ),
        ("m1_kg=90000,m1_kg=91000", "m1_kg is set twice"),
    ] {
        let out = tethermc(dir.path(), &[&base[..], &["--set", sets]].concat());
        assert_eq!(out.status.code(), Some(2), "{sets}: {}", stderr(&out));
        assert!(stderr(&out).contains(says), "{sets}: {}", stderr(&out));
    }
    // Different parameters of one tether pair are fine.
    run(&["--set", "ea1_n=50000,ea2_n=60000"]);
}

#[test]
fn params_lists_every_settable_name_with_both_defaults() {
    let dir = tempfile::tempdir().unwrap();
    let out = tethermc(dir.path(), &["params"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    for spec in Params::table() {
        assert!(
            text.lines()
                .any(|l| l.starts_with(&format!("{} ", spec.name))),
            "{} missing",
            spec.name
        );
    }
    let theta = text.lines().find(|l| l.starts_with("theta_i_deg")).unwrap();
    assert!(theta.contains(" 30 ") && theta.contains(" 1 "), "{theta}");
    // The crawl scenario's own column: the g-control on, its excursion to 1e-3 g.
    let header = text.lines().next().unwrap();
    assert!(header.contains(" crawl "), "{header}");
    let trim = text.lines().find(|l| l.starts_with("trim ")).unwrap();
    let cells: Vec<&str> = trim.split_whitespace().collect();
    assert_eq!(&cells[5..8], ["0", "0", "1"], "{trim}");

    let out = tethermc(
        dir.path(),
        &["params", "--scenario", "stationkeeping", "--json"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let list: Vec<serde_json::Value> = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(list.len(), Params::table().len());
    let eps = list.iter().find(|p| p["name"] == "eps_i_m").unwrap();
    assert_eq!(
        eps["defaults"],
        serde_json::json!({ "stationkeeping": 0.1 })
    );
    // The environment's parameters, what a campaign's [environment] takes, are marked.
    assert_eq!(eps["environment"], false);
    for name in tethermc::physics::params::ENVIRONMENT {
        let p = list.iter().find(|p| p["name"] == name).unwrap();
        assert_eq!(p["environment"], true, "{name}");
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("{name} ")))
            .unwrap();
        assert!(line.contains("[environment] "), "{line}");
    }
}

#[test]
fn csv_has_the_exact_header_and_rows_at_the_requested_rate() {
    let dir = tempfile::tempdir().unwrap();
    let out = tethermc(
        dir.path(),
        &[
            "sim",
            "stationkeeping",
            "--duration-s",
            "100",
            "--trace-rate-hz",
            "4",
            "--csv",
            "h.csv",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(dir.path().join("h.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("t_s,theta_deg,eps_m,l1_m,l2_m,lc1_m,lc2_m,T1_N,T2_N,a_lab_g,"));
    assert_eq!(header, CSV_HEADER);
    let columns = header.split(',').count();
    let times: Vec<f64> = lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), columns, "{l}");
            cells[0].parse().unwrap()
        })
        .collect();
    assert_eq!(times.len(), 401);
    for (k, t) in times.iter().enumerate() {
        assert!((t - k as f64 * 0.25).abs() < 1e-9, "row {k}: t = {t}");
    }
}

#[test]
fn trace_and_csv_together_get_the_same_samples() {
    let dir = tempfile::tempdir().unwrap();
    let out = tethermc(
        dir.path(),
        &[
            "sim",
            "stationkeeping",
            "--duration-s",
            "50",
            "--trace",
            "t.mcap",
            "--csv",
            "t.csv",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let bytes = std::fs::read(dir.path().join("t.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let rows = std::fs::read_to_string(dir.path().join("t.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    let state = summary
        .channels
        .values()
        .find(|c| c.topic == "/state")
        .unwrap()
        .id;
    assert_eq!(rows, 51);
    assert_eq!(
        summary.stats.unwrap().channel_message_counts[&state],
        rows as u64
    );
}

#[test]
fn unwritable_trace_is_an_error_with_the_path() {
    let dir = tempfile::tempdir().unwrap();
    // A file where the trace's directory would go.
    std::fs::write(dir.path().join("blocker"), "").unwrap();
    let out = tethermc(
        dir.path(),
        &["sim", "stationkeeping", "--trace", "blocker/dir/t.mcap"],
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("blocker/dir/t.mcap"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn a_missing_directory_for_the_trace_and_csv_is_made() {
    let dir = tempfile::tempdir().unwrap();
    let out = sim_1000_s(
        dir.path(),
        &["--trace", "new/a/t.mcap", "--csv", "new/b/h.csv"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let mcap = std::fs::read(dir.path().join("new/a/t.mcap")).unwrap();
    assert!(mcap.starts_with(b"\x89MCAP0\r\n"));
    let csv = std::fs::read_to_string(dir.path().join("new/b/h.csv")).unwrap();
    assert!(csv.starts_with(CSV_HEADER), "{}", &csv[..80.min(csv.len())]);
}

#[test]
fn failed_simulation_exits_1_and_still_closes_the_trace() {
    let dir = tempfile::tempdir().unwrap();
    // A step limit this small exhausts the budget of right-hand-side evaluations.
    let out = sim_1000_s(dir.path(), &["--max-step-s", "1e-5", "--trace", "f.mcap"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("budget"), "{}", stderr(&out));
    let bytes = std::fs::read(dir.path().join("f.mcap")).unwrap();
    let stats = mcap::Summary::read(&bytes).unwrap().unwrap().stats.unwrap();
    assert!(stats.message_count > 0);
}

#[test]
fn a_run_names_the_next_commands_as_this_binary_is_called() {
    let tmp = tempfile::tempdir().unwrap();
    let campaign = tmp.path().join("c.toml");
    std::fs::write(
        &campaign,
        "name = \"c\"\nscenario = \"stationkeeping\"\ncases = 2\nseed = 1\nduration_s = 1500\n",
    )
    .unwrap();
    let exe = Path::new(env!("CARGO_BIN_EXE_tethermc"));
    let call = |program: &Path, cwd: &Path, args: &[&str]| {
        let path = format!(
            "{}:{}",
            exe.parent().unwrap().display(),
            std::env::var("PATH").unwrap_or_default()
        );
        Command::new(program)
            .env("PATH", path)
            .args(args)
            .current_dir(cwd)
            .output()
            .unwrap()
    };
    let c = campaign.display().to_string();
    // The commands after "next:", one a line, each starting with the program as called.
    let next = |program: &Path, cwd: &Path, out: &str| {
        let run = call(program, cwd, &["run", &c, "--out", out]);
        assert!(run.status.success(), "{}", stderr(&run));
        let text = stdout(&run);
        let commands: Vec<String> = text
            .lines()
            .skip_while(|l| l.trim() != "next:")
            .skip(1)
            .map(|l| l.trim().to_string())
            .collect();
        assert_eq!(commands.len(), 3, "{text}");
        commands
    };
    let expect = |me: &str, out: &str| {
        [
            format!("{me} failures {out}"),
            format!("{me} report {out}"),
            format!("{me} query {out} \"SELECT * FROM summary\""),
        ]
    };
    // From elsewhere: the binary's full path, which works from anywhere.
    let out = tmp.path().join("a").display().to_string();
    let me = exe.display().to_string();
    assert_eq!(next(exe, tmp.path(), &out), expect(&me, &out));
    // Found on the PATH: by its name.
    let out = tmp.path().join("c").display().to_string();
    assert_eq!(
        next(Path::new("tethermc"), tmp.path(), &out),
        expect("tethermc", &out)
    );
    // From a directory above it (the project, after `cargo run`): the path from there.
    let above = exe.parent().unwrap().parent().unwrap();
    let relative = exe.strip_prefix(above).unwrap().display().to_string();
    let out = tmp.path().join("b").display().to_string();
    assert_eq!(next(exe, above, &out), expect(&relative, &out));
    // From its own directory: `./tethermc`, not whatever the PATH holds under that name.
    let out = tmp.path().join("d").display().to_string();
    assert_eq!(
        next(exe, exe.parent().unwrap(), &out),
        expect("./tethermc", &out)
    );

    // The library's hints call it the same way: a merge with a shard missing says how to
    // run it, and the shard's own summary how to merge.
    let out = tmp.path().join("s").display().to_string();
    let shard = call(exe, above, &["run", &c, "--out", &out, "--shard", "0/2"]);
    assert!(shard.status.success(), "{}", stderr(&shard));
    assert!(
        stdout(&shard).contains(&format!("when every shard has run: {relative} merge {out}")),
        "{}",
        stdout(&shard)
    );
    let merge = call(exe, above, &["merge", &out]);
    assert_eq!(merge.status.code(), Some(2), "{}", stderr(&merge));
    let resolved = Path::new(&out).join("campaign.toml").display().to_string();
    assert!(
        stderr(&merge).contains(&format!(
            "`{relative} run {resolved} --out {out} --shard 1/2 --resume`"
        )),
        "{}",
        stderr(&merge)
    );
}

/// A tether of 6 % of the design stiffness lets the deployment tumble (theta past 90 deg)
/// until the integrator gives up: the error says where the system was, so that a tumble is
/// not taken for a numerical accident.
#[test]
fn an_integrator_failure_says_where_the_system_was() {
    let dir = tempfile::tempdir().unwrap();
    let out = tethermc(dir.path(), &["sim", "deployment", "--set", "ea_n=3797"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let said = stderr(&out);
    assert!(said.contains("fell below the minimum at t = "), "{said}");
    let theta: f64 = said
        .split("; there theta = ")
        .nth(1)
        .and_then(|rest| rest.split(" deg").next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no theta in: {said}"));
    assert!(theta.abs() > 90.0, "theta = {theta} deg: {said}");
    assert!(said.contains(" m commanded"), "{said}");
}

/// `--set` of a parameter the scenario does not read warns, as a campaign's dispersion of one
/// does; one it reads does not.
#[test]
fn a_set_the_scenario_ignores_is_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let base = ["sim", "stationkeeping", "--duration-s", "200", "--json"];
    let out = tethermc(
        dir.path(),
        &[&base[..], &["--set", "reel_speed_factor2=0.9"]].concat(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains(
            "warning: --set reel_speed_factor2=0.9: the stationkeeping scenario does not use \
             reel_speed_factor2"
        ),
        "{}",
        stderr(&out)
    );
    let out = tethermc(dir.path(), &[&base[..], &["--set", "m1_kg=90000"]].concat());
    assert!(!stderr(&out).contains("warning: --set"), "{}", stderr(&out));
}

#[test]
fn sim_tolerance_scale_start_is_the_library_s_start_convention() {
    use tethermc::physics::params::Scenario;
    use tethermc::physics::recorder::NullRecorder;
    use tethermc::physics::sim::{simulate, SimOptions, ToleranceScale};
    let dir = tempfile::tempdir().unwrap();
    let evals = |extra: &[&str]| {
        let mut args = vec!["sim", "deployment", "--duration-s", "3000", "--json"];
        args.extend_from_slice(extra);
        let out = tethermc(dir.path(), &args);
        assert!(out.status.success(), "{}", stderr(&out));
        let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
        v["rhs_evals"].as_u64().unwrap()
    };
    let library = |tolerance_scale| {
        let opts = SimOptions {
            duration_s: 3000.0,
            tolerance_scale,
            ..SimOptions::for_scenario(Scenario::Deployment)
        };
        let p = Params::nominal(Scenario::Deployment);
        let run = simulate(&p, Scenario::Deployment, &opts, &mut NullRecorder).unwrap();
        run.metrics.rhs_evals
    };
    let start = library(ToleranceScale::Start);
    let current = library(ToleranceScale::Current);
    // Phase I grows the lengths: the two conventions take different steps.
    assert!(current < start, "{current} against {start}");
    assert_eq!(evals(&["--tolerance-scale", "start"]), start);
    assert_eq!(evals(&[]), current);
    let out = tethermc(
        dir.path(),
        &["sim", "deployment", "--tolerance-scale", "initial"],
    );
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
}
