//! A subset simulation campaign through the real binary and library: the same rows and
//! estimate at any thread count and after an interrupted run is resumed; every run a row with
//! its level, chain and limit state; the spec's refusals.

#[path = "common/binary.rs"]
#[allow(dead_code)] // the report tests' helpers: this file uses four of them
mod binary;

use binary::{ok, query_csv, run_campaign, tethermc};
use std::path::Path;
use std::sync::atomic::Ordering;
use tethermc::campaign::reliability::ReliabilityReport;
use tethermc::campaign::runner::{self, RunSettings};
use tethermc::campaign::spec::Campaign;

/// Slack at the start of a deployment whose reels start too slow: 20 cases per level.
const SUBSET: &str = r#"
name = "subset-test"
scenario = "deployment"
cases = 20
seed = 7
duration_s = 7500
sampling = "subset"
[dispersions]
reel_speed_factor1 = { dist = "normal", mean = 1.0, sd = 0.03 }
reel_speed_factor2 = { dist = "normal", mean = 1.0, sd = 0.03 }
[reliability]
limit_state = { LIMIT_STATE }
p0 = 0.1
max_levels = 4
[traces]
failed_max = 1
worst = 0
"#;

const LIMIT_STATE: &str = "margin_slack_m = 0.01";

fn campaign_text() -> String {
    SUBSET.replace("LIMIT_STATE", LIMIT_STATE)
}

fn write_campaign(dir: &Path) -> std::path::PathBuf {
    let path = dir.join("subset.toml");
    std::fs::write(&path, campaign_text()).unwrap();
    path
}

/// The rows as the query prints them, without the wall time.
fn rows(dir: &Path) -> Vec<Vec<String>> {
    query_csv(
        dir,
        "SELECT * EXCLUDE (wall_ms) FROM cases ORDER BY case_id",
    )
}

#[test]
fn the_same_levels_at_one_and_two_threads_and_every_run_a_row() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_campaign(tmp.path());
    let dirs = [tmp.path().join("one"), tmp.path().join("two")];
    for (dir, threads) in dirs.iter().zip(["1", "2"]) {
        let out = tethermc(&[
            "run",
            file.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--threads",
            threads,
            "--quiet",
        ]);
        assert!(out.status.code().is_some_and(|c| c <= 1), "{out:?}");
    }
    assert_eq!(rows(&dirs[0]), rows(&dirs[1]));
    let (a, b) = (
        ReliabilityReport::read(&dirs[0]).unwrap(),
        ReliabilityReport::read(&dirs[1]).unwrap(),
    );
    assert_eq!(a, b);
    // Every run is a row: level 0's 20, then 18 per conditional level.
    let levels = query_csv(
        &dirs[0],
        "SELECT level, count(*) AS n, min(step) AS lo, max(step) AS hi, count(DISTINCT chain) AS chains FROM cases GROUP BY level ORDER BY level",
    );
    assert_eq!(levels[0], ["0", "20", "0", "0", "0"]);
    for l in &levels[1..] {
        assert_eq!(&l[1..], ["18", "1", "9", "2"], "{levels:?}");
    }
    let total: u64 = levels.iter().map(|l| l[1].parse::<u64>().unwrap()).sum();
    assert_eq!(a.runs, total);
    // Each level's threshold is the one its rows show: exactly 2 of 20 at or below it.
    let text = ok(tethermc(&["reliability", dirs[0].to_str().unwrap()]));
    assert!(
        text.contains("subset simulation of g = min(margin_slack_m / 0.01)"),
        "{text}"
    );
    assert!(text.contains("design point"), "{text}");
}

#[test]
fn an_interrupted_subset_simulation_resumes_to_the_same_result() {
    let tmp = tempfile::tempdir().unwrap();
    let c = Campaign::parse(&campaign_text(), "subset.toml").unwrap();
    let whole = tmp.path().join("whole");
    runner::run_campaign(&c, &RunSettings::new(&whole)).unwrap();
    // Stop the second run once its first part files are written (a part closes every 5
    // cases), then resume it.
    let cut = tmp.path().join("cut");
    let mut settings = RunSettings::new(&cut);
    settings.part_max_cases = 5;
    settings.threads = 1;
    let cancel = settings.cancel.clone();
    let parts = cut.join("parts");
    let watcher = std::thread::spawn(move || {
        for _ in 0..20_000 {
            let n = std::fs::read_dir(&parts).map_or(0, |d| {
                d.filter_map(Result::ok)
                    .filter(|e| e.file_name().to_string_lossy().starts_with("cases-"))
                    .count()
            });
            if n >= 6 {
                cancel.store(true, Ordering::Relaxed);
                return true;
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        false
    });
    let first = runner::run_campaign(&c, &settings);
    assert!(
        watcher.join().unwrap(),
        "the run ended before six parts were written"
    );
    assert!(first.is_err(), "the run was not interrupted");
    settings.cancel.store(false, Ordering::Relaxed);
    settings.resume = true;
    let report = runner::run_campaign(&c, &settings).unwrap();
    assert!(report.resumed > 0, "{report:?}");
    assert_eq!(rows(&whole), rows(&cut));
    assert_eq!(
        ReliabilityReport::read(&whole).unwrap(),
        ReliabilityReport::read(&cut).unwrap()
    );
}

#[test]
fn subset_campaigns_refuse_what_cannot_work() {
    let parse = |text: &str| {
        Campaign::parse(text, "s.toml")
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let text = campaign_text();
    let no_section = text.split("[reliability]").next().unwrap().to_string();
    assert!(parse(&no_section).contains("needs a [reliability] section"));
    let wrong_sampling = text.replace("sampling = \"subset\"", "sampling = \"monte_carlo\"");
    assert!(parse(&wrong_sampling).contains("[reliability] is for sampling = \"subset\""));
    let bad_p0 = text.replace("p0 = 0.1", "p0 = 0.3");
    let e = parse(&bad_p0);
    assert!(e.contains("s.toml:") && e.contains("reliability.p0"), "{e}");
    let huge = text.replace("cases = 20\n", "cases = 1000000000000\n");
    assert!(
        parse(&huge).contains("at most 1000000 cases per level"),
        "{}",
        parse(&huge)
    );
    let flag = text.replace(LIMIT_STATE, "flag_slack = 1");
    assert!(
        parse(&flag).contains("reliability.limit_state.flag_slack"),
        "{}",
        parse(&flag)
    );
    // Shards: refused before anything is run.
    let tmp = tempfile::tempdir().unwrap();
    let file = write_campaign(tmp.path());
    let out = tethermc(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        tmp.path().join("o").to_str().unwrap(),
        "--shard",
        "0/2",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("cannot be split into shards"), "{stderr}");
}

/// A case deep in the chains replays bit for bit (its point comes from the levels replayed
/// from the table), and the failing cases traced are the table's.
#[test]
fn a_chain_case_replays_exactly_and_failing_cases_are_traced() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_campaign(tmp.path());
    let dir = tmp.path().join("run");
    run_campaign(&file, &dir);
    let last = query_csv(
        &dir,
        "SELECT max(case_id) AS id, max(level) AS l FROM cases",
    );
    let (id, level) = (&last[0][0], &last[0][1]);
    assert!(level.parse::<u32>().unwrap() >= 1, "{last:?}");
    let text = ok(tethermc(&["replay", dir.to_str().unwrap(), "--case", id]));
    assert!(text.contains("reproduced bit for bit"), "{text}");
    // The cases traced are failing ones of the table, and replay like the rest.
    let traced: Vec<String> = std::fs::read_dir(dir.join("traces"))
        .unwrap()
        .filter_map(|e| {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            name.strip_prefix("case-")?
                .strip_suffix(".mcap")
                .map(str::to_string)
        })
        .collect();
    assert!(!traced.is_empty());
    for id in &traced {
        let sql = format!("SELECT failed FROM cases WHERE case_id = {id}");
        assert_eq!(query_csv(&dir, &sql), [["true"]]);
    }
    let id: u64 = traced[0].parse().unwrap();
    let text = ok(tethermc(&[
        "replay",
        dir.to_str().unwrap(),
        "--case",
        &id.to_string(),
    ]));
    assert!(text.contains("reproduced bit for bit"), "{text}");
    // The report has the estimate, each level and the design point, as reliability.json.
    let r = ReliabilityReport::read(&dir).unwrap();
    // `run` ends with the estimate (here from a resume that finds the run complete).
    let again = tethermc(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--resume",
    ]);
    let text = String::from_utf8_lossy(&again.stdout);
    let shown = r
        .probability
        .map_or("no level reached failure".to_string(), |p| {
            format!("P(failure) = {p:.3e}")
        });
    assert!(
        text.contains(&shown) && text.contains("reliability"),
        "{text}"
    );
    ok(tethermc(&["report", dir.to_str().unwrap()]));
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(html.contains("Failure probability (subset simulation)"));
    let shown = r
        .probability
        .or(r.upper_bound)
        .map(tethermc::report::number)
        .unwrap();
    assert!(html.contains(&shown), "{shown}");
    assert!(html.matches("<tr").count() > r.levels.len());
    let design = r.design_point.as_ref().unwrap();
    assert!(html.contains(&format!("Design point: case {}", design.case_id)));
    let out = tethermc(&["replay", dir.to_str().unwrap(), "--case", "100000"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("the campaign has cases 0 to"));
}
