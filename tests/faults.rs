//! Campaigns that outgrow one process and survive faults, with the real binary: shards run as
//! separate processes and merged equal the unsharded run; a run killed (SIGKILL) or stopped
//! (SIGINT) and resumed equals an uninterrupted one; a full disk or a read-only directory is a
//! clear error with nothing presented as complete; runaway cases time out and impossible ones
//! are rejected, each a row.

use polars::prelude::DataFrame;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};
use tethermc::campaign::query;

fn tethermc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tethermc"))
}

/// How the binary's messages name it when these tests call it: its path, relative to the
/// working directory when under it.
fn called_as() -> String {
    let exe = Path::new(env!("CARGO_BIN_EXE_tethermc"));
    let cwd = std::env::current_dir().unwrap();
    exe.strip_prefix(&cwd).unwrap_or(exe).display().to_string()
}

/// `tethermc COMMAND DIR ARGS...`, run to its end.
fn on_dir(command: &str, dir: &Path, args: &[&str]) -> Output {
    tethermc()
        .arg(command)
        .arg(dir)
        .args(args)
        .output()
        .unwrap()
}

fn text(out: &Output) -> String {
    format!(
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The command `tethermc run FILE --out DIR --quiet ARGS...`.
fn run_command(file: &Path, out: &Path, args: &[&str]) -> Command {
    let mut command = tethermc();
    command
        .arg("run")
        .arg(file)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(args);
    command
}

/// [`run_command`], run to its end.
fn run(file: &Path, out: &Path, args: &[&str]) -> Output {
    run_command(file, out, args).output().unwrap()
}

/// `tethermc run FILE --out DIR --quiet ARGS...` started in the background, output captured.
fn spawn_run(file: &Path, out: &Path, args: &[&str]) -> std::process::Child {
    run_command(file, out, args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// [`run`], which must succeed.
fn run_ok(file: &Path, out: &Path, args: &[&str]) {
    let output = run(file, out, args);
    assert!(output.status.success(), "{}", text(&output));
}

/// Every row of `table` in case order (then time), without `wall_ms`.
fn table(dir: &Path, table: &str) -> DataFrame {
    let order = if table == "series" {
        "case_id, t_s"
    } else {
        "case_id"
    };
    let df = query(dir, &format!("SELECT * FROM {table} ORDER BY {order}")).unwrap();
    match df.drop("wall_ms") {
        Ok(d) => d,
        Err(_) => df,
    }
}

fn summary(dir: &Path) -> DataFrame {
    query(dir, "SELECT * FROM summary ORDER BY kind, name").unwrap()
}

/// The two directories hold the same cases, series and summary (bit for bit, nulls equal).
fn assert_same_tables(a: &Path, b: &Path) {
    for name in ["cases", "series"] {
        let (x, y) = (table(a, name), table(b, name));
        assert!(x.height() > 0, "{name} is empty");
        assert!(x.equals_missing(&y), "{name} differs:\n{x}\n{y}");
    }
    assert!(summary(a).equals_missing(&summary(b)), "summaries differ");
}

fn file_names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// Deployments with dispersed masses, EA, initial state and reel speeds: some fail.
const SHARDED: &str = r#"
name = "sharded"
scenario = "deployment"
cases = 90
seed = 11
[dispersions]
m1_kg = { dist = "uniform", low = 0.99, high = 1.01, relative = true }
ea_n = { dist = "uniform", low = 0.95, high = 1.05, relative = true }
theta_i_deg = { dist = "normal", mean = 30, sd = 0.5 }
reel_speed_factor1 = { dist = "uniform", low = 0.9, high = 1.1 }
[criteria]
slack_grace_s = 30.0
libration_deg = 6.0
[traces]
failed_max = 3
worst = 1
series_interval_s = 500
"#;

#[test]
fn four_shards_as_separate_processes_merge_into_the_unsharded_run() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "sharded.toml", SHARDED);
    let whole = tmp.path().join("whole");
    run_ok(&file, &whole, &[]);

    // Shards 0, 2 and 3 run at once, as a job array would; merging without shard 1 fails.
    let sharded = tmp.path().join("sharded");
    let spawn = |i: u32| spawn_run(&file, &sharded, &["--threads=1", &format!("--shard={i}/4")]);
    let children: Vec<_> = [0, 2, 3].into_iter().map(spawn).collect();
    for child in children {
        let out = child.wait_with_output().unwrap();
        assert!(out.status.success(), "{}", text(&out));
    }
    let early = on_dir("merge", &sharded, &[]);
    assert_eq!(early.status.code(), Some(2), "{}", text(&early));
    assert!(
        text(&early).contains("1 of 4 shards missing or unfinished")
            && text(&early).contains("run or continue shard 1 of 4 with `")
            && text(&early).contains("--shard 1/4 --resume`, then merge"),
        "{}",
        text(&early)
    );
    assert!(!sharded.join("cases.parquet").exists());
    // Meanwhile the tools read what is there, and say that it is not all.
    let partial = on_dir("query", &sharded, &["SELECT count(*) AS n FROM cases"]);
    assert!(partial.status.success(), "{}", text(&partial));
    assert!(
        text(&partial).contains("3 of 4 shards finished"),
        "{}",
        text(&partial)
    );
    let report = on_dir("report", &sharded, &[]);
    assert!(report.status.success(), "{}", text(&report));
    let page = std::fs::read_to_string(sharded.join("report.html")).unwrap();
    assert!(
        page.contains("3 of 4 shards finished"),
        "the page says it is partial"
    );
    // Shard 1 of 4 holds cases 22..45.
    let replay = on_dir("replay", &sharded, &["--case", "30"]);
    assert_eq!(replay.status.code(), Some(2), "{}", text(&replay));
    assert!(
        text(&replay).contains("belongs to shard 1/4, which has not finished")
            && text(&replay).contains(&format!(
                "tethermc run {} --out {} --shard 1/4",
                sharded.join("campaign.toml").display(),
                sharded.display()
            )),
        "{}",
        text(&replay)
    );
    let out = spawn(1).wait_with_output().unwrap();
    assert!(out.status.success(), "{}", text(&out));
    // Another split into the same directory is refused before it writes anything.
    let other = run(&file, &sharded, &["--shard=0/3"]);
    assert_eq!(other.status.code(), Some(2), "{}", text(&other));
    assert!(
        text(&other).contains("shards/ holds another split, 4-way")
            && text(&other).contains("remove shards/"),
        "{}",
        text(&other)
    );
    assert!(!sharded.join("shards/0-of-3").exists());

    // A shard cut short after its table (no manifest) and a shard directory holding another
    // shard's run (copied by hand) are left out, and said to be.
    let count = |dir: &Path| query(dir, "SELECT * FROM cases").unwrap().height();
    let rows = |index| {
        let r = tethermc::campaign::shard::Shard { index, count: 4 }.cases(90);
        (r.end - r.start) as usize
    };
    let manifest_of = |i: u32| sharded.join(format!("shards/{i}-of-4/manifest.json"));
    let (one, two) = (
        std::fs::read(manifest_of(1)).unwrap(),
        std::fs::read(manifest_of(2)).unwrap(),
    );
    std::fs::remove_file(manifest_of(1)).unwrap();
    assert_eq!(count(&sharded), 90 - rows(1));
    std::fs::write(manifest_of(2), &one).unwrap();
    assert_eq!(count(&sharded), 90 - rows(1) - rows(2));
    let partial = on_dir("failures", &sharded, &[]);
    assert!(
        text(&partial).contains("2 of 4 shards finished"),
        "{}",
        text(&partial)
    );
    // A shard of another campaign, likewise.
    let json = String::from_utf8(two.clone()).unwrap();
    let hash = serde_json::from_str::<serde_json::Value>(&json).unwrap()["campaign_hash"]
        .as_str()
        .unwrap()
        .to_string();
    std::fs::write(manifest_of(2), json.replace(&hash, "0123456789abcdef")).unwrap();
    assert_eq!(count(&sharded), 90 - rows(1) - rows(2));
    std::fs::write(manifest_of(1), &one).unwrap();
    std::fs::write(manifest_of(2), &two).unwrap();

    // Before the merge, the tools read the shards: their cases, the series parts they keep
    // and a summary computed from both (the shards write none).
    assert_eq!(table(&sharded, "cases").height(), 90);
    assert!(table(&whole, "cases").equals_missing(&table(&sharded, "cases")));
    assert!(table(&whole, "series").equals_missing(&table(&sharded, "series")));
    // The same statistics, bit for bit, although the rows come in another order and split.
    assert!(summary(&whole).equals_missing(&summary(&sharded)));
    assert!(!sharded.join("shards/0-of-4/series.parquet").exists());
    let failures = on_dir("failures", &sharded, &["--format", "json"]);
    assert!(failures.status.success(), "{}", text(&failures));
    let listed: serde_json::Value = serde_json::from_slice(&failures.stdout).unwrap();
    let listed = listed.as_array().unwrap();
    assert!(!listed.is_empty(), "the campaign has failures");
    let traced = listed.iter().filter(|f| f["trace"].is_string()).count();
    assert!(traced >= 1, "shard traces are found: {listed:?}");
    let replay = tethermc()
        .arg("replay")
        .arg(&sharded)
        .args(["--case", "50", "--trace"])
        .arg(tmp.path().join("replayed.mcap"))
        .output()
        .unwrap();
    assert!(replay.status.success(), "{}", text(&replay));
    // Into the traces/ of the shard that holds the case: the merge rewrites the directory's
    // own traces/ as the unsharded run would, and leaves the shards' alone.
    let holder = (0..4)
        .map(|index| tethermc::campaign::shard::Shard { index, count: 4 })
        .find(|s| s.cases(90).contains(&50))
        .unwrap();
    let replayed = holder.dir(&sharded).join("traces/case-000050.mcap");
    let replay = on_dir("replay", &sharded, &["--case", "50"]);
    assert!(replay.status.success(), "{}", text(&replay));
    assert!(replayed.is_file(), "{}", text(&replay));
    let report = on_dir("report", &sharded, &[]);
    assert!(report.status.success(), "{}", text(&report));
    let page = std::fs::read_to_string(sharded.join("report.html")).unwrap();
    assert!(!page.contains("shards finished"), "all four have");

    let merged = on_dir("merge", &sharded, &[]);
    assert!(merged.status.success(), "{}", text(&merged));
    assert!(
        !sharded.join("report.html").exists(),
        "the shards' report is not the merged tables'"
    );
    assert_same_tables(&whole, &sharded);
    // The same traces, byte for byte: chosen from the merged table, not per shard.
    let traces = file_names(&whole.join("traces"));
    assert!(traces.len() >= 3, "{traces:?}");
    assert_eq!(traces, file_names(&sharded.join("traces")));
    for name in &traces {
        let a = std::fs::read(whole.join("traces").join(name)).unwrap();
        let b = std::fs::read(sharded.join("traces").join(name)).unwrap();
        assert!(a == b, "trace {name} differs");
    }
    assert!(replayed.is_file(), "the merge removed the replayed trace");
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(sharded.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["merged_shards"], 4);
    assert_eq!(manifest["cases"], 90);

    // A merge cut short after its tables (no manifest yet) is not taken for finished; a
    // second merge completes it.
    std::fs::remove_file(sharded.join("manifest.json")).unwrap();
    for args in [
        &["query", "SELECT count(*) AS n FROM cases"][..],
        &["failures"],
    ] {
        let out = on_dir(args[0], &sharded, &args[1..]);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", text(&out));
        assert!(
            text(&out).contains("holds a merge that did not finish"),
            "{}",
            text(&out)
        );
    }
    let again = on_dir("merge", &sharded, &["--quiet"]);
    assert!(again.status.success(), "{}", text(&again));
    assert!(again.stdout.is_empty(), "--quiet: {}", text(&again));
    assert_same_tables(&whole, &sharded);

    // A shard of another campaign is refused by name.
    let shard_manifest = sharded.join("shards/2-of-4/manifest.json");
    let original = std::fs::read_to_string(&shard_manifest).unwrap();
    let hash = manifest["campaign_hash"].as_str().unwrap();
    std::fs::write(&shard_manifest, original.replace(hash, "0123456789abcdef")).unwrap();
    let refused = on_dir("merge", &sharded, &[]);
    assert_eq!(refused.status.code(), Some(2), "{}", text(&refused));
    assert!(
        text(&refused).contains("2-of-4") && text(&refused).contains("another campaign"),
        "{}",
        text(&refused)
    );
}

/// Long enough in the debug profile (about 1.5 ms a case) to be stopped part-way.
const LONG: &str = r#"
name = "long"
scenario = "deployment"
cases = 1600
seed = 5
[dispersions]
m3_kg = { dist = "normal", sd = 0.01, relative = true }
theta_i_deg = { dist = "normal", mean = 30, sd = 0.5 }
[traces]
nominal = false
failed_max = 0
worst = 0
series_interval_s = 1000
"#;

/// Complete parts in `dir/parts/` and the rows they hold (from their names).
fn parts_rows(dir: &Path) -> u64 {
    file_names(&dir.join("parts"))
        .iter()
        .filter(|n| n.starts_with("cases-") && n.ends_with(".parquet"))
        .map(|n| {
            let rows = n.trim_end_matches(".parquet").rsplit('-').next().unwrap();
            rows.parse::<u64>().unwrap()
        })
        .sum()
}

/// Starts a one-thread run that checkpoints every 0.2 s and waits until a part has landed.
fn start_and_wait_for_a_part(file: &Path, out: &Path) -> std::process::Child {
    let mut child = spawn_run(file, out, &["--threads=1", "--part-seconds=0.2"]);
    let started = Instant::now();
    while parts_rows(out) == 0 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before its first part"
        );
        assert!(started.elapsed() < Duration::from_secs(120), "no part");
        std::thread::sleep(Duration::from_millis(10));
    }
    child
}

/// While a run writes a directory, a second run, a resume or a merge of it is refused with
/// the writer's pid, and nothing of the first run is disturbed; the lock dies with its process.
#[test]
fn a_directory_being_written_is_refused_to_a_second_process() {
    let tmp = tempfile::tempdir().unwrap();
    // Long enough (about 5 s on one thread) for the checks to run while it writes.
    let file = write(
        tmp.path(),
        "long.toml",
        &LONG.replace("cases = 1600", "cases = 4000"),
    );
    let out = tmp.path().join("busy");
    let mut child = start_and_wait_for_a_part(&file, &out);
    let busy = format!(
        "{} is being written by another tethermc process (pid {}) right now",
        out.display(),
        child.id()
    );
    for refused in [
        run(&file, &out, &[]),
        run(&file, &out, &["--resume"]),
        on_dir("merge", &out, &[]),
    ] {
        assert_eq!(refused.status.code(), Some(4), "{}", text(&refused));
        assert!(text(&refused).contains(&busy), "{}", text(&refused));
    }
    // Meanwhile it can be looked into, and the warning says it is going on.
    let query = on_dir("query", &out, &["SELECT count(*) AS n FROM cases"]);
    assert!(query.status.success(), "{}", text(&query));
    assert!(
        text(&query).contains(&format!("being written right now, by pid {}", child.id()))
            && !text(&query).contains("--resume"),
        "{}",
        text(&query)
    );
    let report = on_dir("report", &out, &[]);
    assert!(report.status.success(), "{}", text(&report));
    assert!(out.join("report.html").is_file());
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run ended before the checks: they tested nothing"
    );
    let first = child.wait_with_output().unwrap();
    assert!(first.status.success(), "{}", text(&first));
    assert!(out.join("manifest.json").is_file());
    // The partial report went with the run's end.
    assert!(!out.join("report.html").exists());
    // Done: the directory is free again (the lock file stays, hidden).
    assert!(out.join(".tethermc.lock").is_file());
    run_ok(&file, &out, &["--resume"]);

    // kill -9 leaves no stale lock.
    let killed = tmp.path().join("killed");
    let mut child = start_and_wait_for_a_part(&file, &killed);
    child.kill().unwrap();
    child.wait().unwrap();
    run_ok(&file, &killed, &["--resume"]);
}

/// Readers started again and again while a run goes on and finishes (a query in one thread,
/// reports in another) each see the unfinished run or the finished one: none fails on parts
/// that the finish removed under it, and no report of the unfinished run outlives the finish.
#[test]
fn readers_during_the_finish_see_the_unfinished_run_or_the_finished_one() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(
        tmp.path(),
        "long.toml",
        &LONG.replace("cases = 1600", "cases = 300"),
    );
    for round in 0..3 {
        let out = tmp.path().join(format!("round-{round}"));
        let mut child = start_and_wait_for_a_part(&file, &out);
        let finished = std::sync::atomic::AtomicBool::new(false);
        // Failures are collected, not asserted inside the scope, so that a failed reader
        // stops both loops instead of leaving the other one running.
        let failed_reader = |out: &Output| (!out.status.success()).then(|| text(out));
        let (queries, reports) = std::thread::scope(|scope| {
            let querying = scope.spawn(|| {
                let mut n = 0;
                while !finished.load(std::sync::atomic::Ordering::Relaxed) {
                    let q = on_dir("query", &out, &["SELECT count(*) AS n FROM cases"]);
                    if let Some(failure) = failed_reader(&q) {
                        finished.store(true, std::sync::atomic::Ordering::Relaxed);
                        return Err(failure);
                    }
                    n += 1;
                }
                Ok(n)
            });
            let mut reports = Ok(0);
            while child.try_wait().unwrap().is_none()
                && !finished.load(std::sync::atomic::Ordering::Relaxed)
            {
                let r = on_dir("report", &out, &[]);
                reports = match failed_reader(&r) {
                    Some(failure) => Err(failure),
                    None => reports.map(|n| n + 1),
                };
                if reports.is_err() {
                    break;
                }
            }
            finished.store(true, std::sync::atomic::Ordering::Relaxed);
            (querying.join().unwrap(), reports)
        });
        let run = child.wait_with_output().unwrap();
        assert!(run.status.success(), "{}", text(&run));
        let (queries, reports) = match (queries, reports) {
            (Ok(q), Ok(r)) => (q, r),
            (Err(failure), _) | (_, Err(failure)) => panic!("round {round}: {failure}"),
        };
        assert!(reports > 0 && queries > 0, "round {round}: no reader ran");
        assert!(out.join("manifest.json").is_file());
        assert!(!out.join("parts").exists());
        // A page made while the run went on is gone; one made after it is whole.
        if let Ok(page) = std::fs::read_to_string(out.join("report.html")) {
            assert!(
                !page.contains("Partial"),
                "round {round}: a partial report in a finished run directory"
            );
        }
    }
}

#[test]
fn killed_and_interrupted_runs_resume_to_the_uninterrupted_tables() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "long.toml", LONG);
    let reference = tmp.path().join("reference");
    run_ok(&file, &reference, &[]);

    // kill -9 mid-campaign: complete parts stay, nothing claims to be finished.
    let killed = tmp.path().join("killed");
    let mut child = start_and_wait_for_a_part(&file, &killed);
    child.kill().unwrap();
    child.wait().unwrap();
    let kept = parts_rows(&killed);
    assert!(kept > 0 && kept < 1600, "{kept} cases kept");
    for name in ["manifest.json", "cases.parquet", "summary.parquet"] {
        assert!(!killed.join(name).exists(), "{name} after a kill");
    }
    // The tables of an unfinished run are not there yet: query reads the finished parts, and
    // warns how far it got.
    let query = on_dir("query", &killed, &["SELECT count(*) AS n FROM cases"]);
    assert!(query.status.success(), "{}", text(&query));
    assert!(
        text(&query).contains(&format!("unfinished run ({kept} of 1600 cases done)"))
            && text(&query).contains(&format!("│ {kept} ")),
        "{}",
        text(&query)
    );
    // Those cases are the uninterrupted run's own.
    let done = table(&killed, "cases");
    let same = table(&reference, "cases").slice(0, done.height());
    assert!(done.equals_missing(&same), "{done}\n{same}");
    // A case not done yet is said to be so, not missing.
    let replay = on_dir("replay", &killed, &["--case", "1599"]);
    assert_eq!(replay.status.code(), Some(2), "{}", text(&replay));
    assert!(
        text(&replay).contains("case 1599 is not done yet"),
        "{}",
        text(&replay)
    );
    // A report made now says it is partial, and goes when the run goes on.
    let report = on_dir("report", &killed, &[]);
    assert!(report.status.success(), "{}", text(&report));
    let html = std::fs::read_to_string(killed.join("report.html")).unwrap();
    assert!(html.contains(&format!(
        "Partial: an unfinished run with {kept} of its 1600"
    )));
    // ... and names a command that continues it: the resolved campaign it keeps (used below).
    let resolved = killed.join("campaign.toml");
    let hint = format!(
        "tethermc run {} --out {} --resume",
        resolved.display(),
        killed.display()
    );
    assert!(text(&query).contains(&hint), "{}", text(&query));
    // Without --resume the interrupted run is not overwritten.
    let refused = run(&file, &killed, &[]);
    assert_eq!(refused.status.code(), Some(2), "{}", text(&refused));
    assert!(text(&refused).contains("--resume"), "{}", text(&refused));
    assert_eq!(parts_rows(&killed), kept);
    // Nor continued by another tethermc version ...
    let state = killed.join("parts/run.json");
    let original = std::fs::read_to_string(&state).unwrap();
    let version = format!("\"{}\"", env!("CARGO_PKG_VERSION"));
    std::fs::write(&state, original.replace(&version, "\"0.0.0-older\"")).unwrap();
    let refused = run(&file, &killed, &["--resume"]);
    assert_eq!(refused.status.code(), Some(2), "{}", text(&refused));
    assert!(text(&refused).contains("0.0.0-older"), "{}", text(&refused));
    std::fs::write(&state, original).unwrap();
    // ... or by another campaign.
    let other = write(
        tmp.path(),
        "other.toml",
        &LONG.replace("seed = 5", "seed = 6"),
    );
    let refused = run(&other, &killed, &["--resume"]);
    assert_eq!(refused.status.code(), Some(2), "{}", text(&refused));
    assert!(
        text(&refused).contains("another campaign") && text(&refused).contains("seed: 5 -> 6"),
        "{}",
        text(&refused)
    );
    // Without --resume, the other campaign is told what is in the way and how to clear it.
    let refused = run(&other, &killed, &[]);
    assert_eq!(refused.status.code(), Some(2), "{}", text(&refused));
    assert!(
        text(&refused).contains("holds an interrupted run of something else")
            && text(&refused).contains("seed: 5 -> 6")
            && text(&refused).contains("parts to start over")
            && !text(&refused).contains("cannot resume"),
        "{}",
        text(&refused)
    );
    assert_eq!(parts_rows(&killed), kept);
    // Not quiet: the summary line says how many cases were kept.
    let resumed = tethermc()
        .arg("run")
        .arg(&resolved)
        .arg("--out")
        .arg(&killed)
        .arg("--resume")
        .output()
        .unwrap();
    assert!(resumed.status.success(), "{}", text(&resumed));
    assert!(
        text(&resumed).contains(&format!(
            "{} of 1600 deployment cases run ({kept} kept from the interrupted run)",
            1600 - kept
        )),
        "{}",
        text(&resumed)
    );
    assert!(
        !killed.join("report.html").exists(),
        "the partial report outlived the resume"
    );
    assert_same_tables(&reference, &killed);
    assert!(
        !killed.join("parts").exists(),
        "parts are removed when joined"
    );

    // Ctrl-C: a clean stop with exit code 130 and the way to resume.
    let stopped = tmp.path().join("stopped");
    let child = start_and_wait_for_a_part(&file, &stopped);
    let pid = i32::try_from(child.id()).unwrap();
    // SAFETY: signalling our own child, which has not been reaped yet.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", text(&out));
    assert!(text(&out).contains("--resume"), "{}", text(&out));
    assert!(!stopped.join("manifest.json").exists());
    let kept = parts_rows(&stopped);
    assert!(kept > 0, "finished cases are kept");
    run_ok(&file, &stopped, &["--resume"]);
    assert_same_tables(&reference, &stopped);
}

/// A small campaign for the write failures.
const SMALL: &str = r#"
name = "small"
scenario = "stationkeeping"
cases = 40
seed = 3
duration_s = 1500
[dispersions]
m1_kg = { dist = "normal", sd = 0.01, relative = true }
[traces]
nominal = false
worst = 0
"#;

#[test]
fn a_full_disk_is_an_error_that_loses_nothing_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "small.toml", SMALL);
    let out_dir = tmp.path().join("full");
    // The file-size limit stands in for a full disk: writes past 16 KiB fail with EFBIG.
    let mut command = run_command(&file, &out_dir, &[]);
    // SAFETY: only async-signal-safe calls between fork and exec.
    unsafe {
        command.pre_exec(|| {
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            let limit = libc::rlimit {
                rlim_cur: 16 * 1024,
                rlim_max: 16 * 1024,
            };
            if libc::setrlimit(libc::RLIMIT_FSIZE, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let out = command.output().unwrap();
    // Not 1 (a complete run whose cases partly errored): the run did not finish.
    assert_eq!(out.status.code(), Some(3), "{}", text(&out));
    // The cause is said once, not once per layer of context.
    assert_eq!(
        text(&out).matches("File too large").count(),
        1,
        "{}",
        text(&out)
    );
    assert!(
        text(&out).contains("parts"),
        "names the file: {}",
        text(&out)
    );
    for name in ["manifest.json", "cases.parquet", "summary.parquet"] {
        assert!(!out_dir.join(name).exists(), "{name} after a failed write");
    }
    let debris: Vec<String> = file_names(&out_dir.join("parts"))
        .into_iter()
        .filter(|n| n.ends_with(".tmp") || n.ends_with(".parquet"))
        .collect();
    assert!(debris.is_empty(), "{debris:?}");

    let reference = tmp.path().join("reference");
    run_ok(&file, &reference, &[]);
    run_ok(&file, &out_dir, &["--resume"]);
    assert_same_tables(&reference, &out_dir);
}

/// A run of `file` into `dir` that fails after writing its tables, where a kill or a full
/// disk while it writes the traces would leave it: a finished run whose `traces/` is then
/// replaced by a file, run again. Returns the failed run's output (exit 3).
fn cut_after_its_tables(file: &Path, dir: &Path) -> Output {
    run_ok(file, dir, &[]);
    let traces = dir.join("traces");
    if traces.is_dir() {
        std::fs::remove_dir_all(&traces).unwrap();
    }
    std::fs::write(&traces, "").unwrap();
    let out = run(file, dir, &[]);
    assert_eq!(out.status.code(), Some(3), "{}", text(&out));
    out
}

#[test]
fn a_run_cut_short_after_its_tables_is_not_taken_for_finished() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "small.toml", SMALL);
    let out_dir = tmp.path().join("cut");
    let out = cut_after_its_tables(&file, &out_dir);
    assert!(out_dir.join("cases.parquet").is_file(), "{}", text(&out));
    assert!(!out_dir.join("manifest.json").exists());
    let dir = out_dir.display().to_string();
    // Its tables are not taken for finished: the tools read its parts, and warn.
    for args in [
        vec!["query", &dir, "SELECT count(*) AS n FROM cases"],
        vec!["failures", &dir],
        vec!["report", &dir],
    ] {
        let out = tethermc().args(&args).output().unwrap();
        assert!(out.status.success(), "{args:?}: {}", text(&out));
        assert!(
            text(&out).contains("warning: ")
                && text(&out).contains("unfinished run (40 of 40 cases done)")
                && text(&out).contains("--resume"),
            "{args:?}: {}",
            text(&out)
        );
    }

    std::fs::remove_file(out_dir.join("traces")).unwrap();
    // What a writer killed before its rename leaves (no process has that pid): the finish
    // removes it.
    let orphan = out_dir.join("series.parquet.99999999.tmp");
    std::fs::write(&orphan, "cut short").unwrap();
    // Resumed with the stop flag already set, as a signal after the last case leaves it: every
    // case is in, so there is nothing to stop and the run writes its tables and finishes.
    use tethermc::campaign::runner::{run_campaign, RunSettings};
    let settings = RunSettings {
        resume: true,
        cancel: std::sync::Arc::new(std::sync::atomic::AtomicBool::new(true)),
        ..RunSettings::new(&out_dir)
    };
    let c = tethermc::campaign::spec::Campaign::load(&file).unwrap();
    let report = run_campaign(&c, &settings).expect("a run with every case in finishes");
    assert_eq!((report.cases, report.resumed), (40, 40));
    assert!(!orphan.exists(), "the temporary of a killed writer stays");
    let reference = tmp.path().join("reference");
    run_ok(&file, &reference, &[]);
    assert_same_tables(&reference, &out_dir);
    let out = tethermc()
        .args(["query", &dir, "SELECT count(*) AS n FROM cases"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
}

#[test]
fn unfinished_splits_and_unsharded_runs_say_what_to_run() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "small.toml", SMALL);

    // merge on a whole run: nothing to merge, finished or not.
    let whole = tmp.path().join("whole");
    run_ok(&file, &whole, &[]);
    let out = on_dir("merge", &whole, &[]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(text(&out).contains("nothing to merge"), "{}", text(&out));
    let cut = tmp.path().join("cut");
    cut_after_its_tables(&file, &cut);
    let out = on_dir("merge", &cut, &[]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(
        text(&out).contains("40 of 40 cases done") && text(&out).contains("--resume"),
        "{}",
        text(&out)
    );

    // One shard of two finished: the tables hold its cases, and the warning names the other.
    let split = tmp.path().join("split");
    run_ok(&file, &split, &["--shard", "1/2"]);
    let out = on_dir("query", &split, &["SELECT count(*) AS n FROM cases"]);
    assert!(out.status.success(), "{}", text(&out));
    let hint = format!(
        "shard 0 of 2 with `{} run {} --out {} --shard 0/2 --resume`",
        called_as(),
        split.join("campaign.toml").display(),
        split.display()
    );
    assert!(text(&out).contains(&hint), "{}", text(&out));
    // None finished (the one shard cut short before its manifest): no tables, and what to run.
    std::fs::remove_file(split.join("shards/1-of-2/manifest.json")).unwrap();
    let out = on_dir("query", &split, &["SELECT count(*) AS n FROM cases"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(
        text(&out).contains("none of whose shards has finished")
            && text(&out).contains("shards 0-1 of 2")
            && text(&out).contains("--shard I/2 --resume"),
        "{}",
        text(&out)
    );
}

/// `command`, run as `nobody` when the tests run as root (who writes anywhere), so that
/// permissions bind it.
fn as_nobody(mut command: Command) -> Command {
    // SAFETY: only async-signal-safe calls between fork and exec.
    unsafe {
        command.pre_exec(|| {
            if libc::geteuid() == 0 && (libc::setgid(65534) != 0 || libc::setuid(65534) != 0) {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    command
}

#[test]
fn tables_left_by_a_run_that_could_not_replace_them_are_not_taken_for_finished() {
    use std::os::unix::fs::PermissionsExt;
    let tmp = tempfile::tempdir().unwrap();
    let mode = |path: &Path, m| std::fs::set_permissions(path, std::fs::Permissions::from_mode(m));
    mode(tmp.path(), 0o755).unwrap();
    let first = write(tmp.path(), "small.toml", SMALL);
    let out_dir = tmp.path().join("shared");
    run_ok(&first, &out_dir, &[]);
    // A trace the next run cannot remove: a read-only traces/ stops it while it clears the
    // old run, after the manifest and before the tables.
    let traces = out_dir.join("traces");
    std::fs::create_dir_all(&traces).unwrap();
    std::fs::write(traces.join("case-000001.mcap"), "").unwrap();
    mode(&out_dir, 0o777).unwrap();
    mode(&traces, 0o555).unwrap();
    let second = write(
        tmp.path(),
        "other.toml",
        &SMALL.replace("seed = 3", "seed = 4"),
    );
    mode(&second, 0o644).unwrap();
    let out = as_nobody(run_command(&second, &out_dir, &[]))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3), "{}", text(&out));
    assert!(text(&out).contains("Permission denied"), "{}", text(&out));
    assert!(!out_dir.join("manifest.json").exists());
    assert!(
        out_dir.join("cases.parquet").is_file(),
        "nothing deleted yet"
    );

    // The first run's tables stay, but nothing reads them as a finished run of either campaign.
    let dir = out_dir.display().to_string();
    for args in [
        vec!["query", &dir, "SELECT count(*) AS n FROM cases"],
        vec!["failures", &dir],
        vec!["replay", &dir, "--case", "1"],
        vec!["report", &dir],
    ] {
        let out = tethermc().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", text(&out));
        assert!(
            text(&out).contains("no manifest.json") && text(&out).contains("--out"),
            "{args:?}: {}",
            text(&out)
        );
    }
    mode(&traces, 0o755).unwrap();
    run_ok(&second, &out_dir, &[]);
    let reference = tmp.path().join("reference");
    run_ok(&second, &reference, &[]);
    assert_same_tables(&reference, &out_dir);
}

#[test]
fn a_read_only_directory_is_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "small.toml", SMALL);
    let out_dir = tmp.path().join("read-only");
    std::fs::create_dir(&out_dir).unwrap();
    use std::os::unix::fs::PermissionsExt;
    let mode = |path: &Path, m| std::fs::set_permissions(path, std::fs::Permissions::from_mode(m));
    mode(tmp.path(), 0o755).unwrap();
    mode(&file, 0o644).unwrap();
    mode(&out_dir, 0o555).unwrap();
    let out = as_nobody(run_command(&file, &out_dir, &[]))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3), "{}", text(&out));
    assert_eq!(
        text(&out).matches("Permission denied").count(),
        1,
        "{}",
        text(&out)
    );
    assert!(
        text(&out).contains(&out_dir.display().to_string()),
        "{}",
        text(&out)
    );
    assert!(
        file_names(&out_dir).is_empty(),
        "{:?}",
        file_names(&out_dir)
    );
}

#[test]
fn a_trace_stands_under_its_name_only_when_complete() {
    use tethermc::campaign::runner::traced;
    use tethermc::campaign::spec::Campaign;
    let tmp = tempfile::tempdir().unwrap();
    let c = Campaign::parse(SMALL, "small.toml").unwrap();
    let path = tmp.path().join("case-000001.mcap");
    let temp = tmp
        .path()
        .join(format!("case-000001.mcap.{}.tmp", std::process::id()));
    let case = |_: &()| std::collections::BTreeMap::new();
    let run = |_: &mut dyn tethermc::physics::recorder::Recorder| {
        // Mid-trace, as a kill would find it.
        assert!(!path.exists() && temp.is_file());
        ((), None)
    };
    traced(&c, &c.base, &path, run, case).unwrap();
    assert!(path.is_file() && !temp.exists());
    // A complete MCAP file: it ends with the magic.
    let bytes = std::fs::read(&path).unwrap();
    assert!(
        bytes.ends_with(b"\x89MCAP0\r\n"),
        "{:?}",
        &bytes[bytes.len() - 8..]
    );
}

#[test]
fn an_output_path_that_is_a_file_is_bad_input_and_stays_untouched() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "small.toml", SMALL);
    let taken = write(tmp.path(), "notes.txt", "mine\n");
    // Exit 2 (the option is wrong), not 3 (a run that could not finish and may resume).
    let out = run(&file, &taken, &[]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(
        text(&out).contains("is a file, not a campaign directory"),
        "{}",
        text(&out)
    );
    assert_eq!(std::fs::read_to_string(&taken).unwrap(), "mine\n");

    // The same for a file where a shard's directories go: named, and nothing written.
    let top = tmp.path().join("sharded");
    std::fs::create_dir(&top).unwrap();
    let shards = write(&top, "shards", "mine\n");
    let out = run(&file, &top, &["--shard", "0/2"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(
        text(&out).contains(&format!("{} is a file", shards.display())),
        "{}",
        text(&out)
    );
    assert_eq!(std::fs::read_to_string(&shards).unwrap(), "mine\n");
    let left: Vec<_> = std::fs::read_dir(&top)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        left,
        ["shards"],
        "nothing else written into {}",
        top.display()
    );

    // A directory of other things (a source tree, say): refused, nothing written or cleared.
    let project = tmp.path().join("project");
    std::fs::create_dir_all(project.join("traces")).unwrap();
    write(&project, "Cargo.toml", "mine\n");
    write(&project.join("traces"), "keep.txt", "mine\n");
    let out = run(&file, &project, &[]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(
        text(&out).contains("holds no tethermc run (it has Cargo.toml)"),
        "{}",
        text(&out)
    );
    assert_eq!(file_names(&project), ["Cargo.toml", "traces"]);
    assert_eq!(file_names(&project.join("traces")), ["keep.txt"]);
    // A lone traces/ (from `tethermc sim --trace DIR/traces/x.mcap`, say) is not a run's.
    std::fs::remove_file(project.join("Cargo.toml")).unwrap();
    let out = run(&file, &project, &[]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert_eq!(file_names(&project.join("traces")), ["keep.txt"]);
    // Hidden files alone do not make a directory someone else's, nor the Slurm script's job
    // files, written before its first shard runs.
    let kept = tmp.path().join("kept");
    std::fs::create_dir_all(kept.join("slurm")).unwrap();
    write(&kept, ".gitkeep", "");
    write(&kept.join("slurm"), "shards.sbatch", "#!/bin/sh\n");
    run_ok(&file, &kept, &["--shard", "0/2"]);
}

#[test]
fn runaway_cases_time_out_and_impossible_ones_are_rejected() {
    let tmp = tempfile::tempdir().unwrap();
    let status = |dir: &Path| -> Vec<(String, String)> {
        let df = query(dir, "SELECT status, error FROM cases ORDER BY case_id").unwrap();
        let s = df.column("status").unwrap().str().unwrap().clone();
        let e = df.column("error").unwrap().str().unwrap().clone();
        s.iter()
            .zip(e.iter())
            .map(|(s, e)| (s.unwrap().to_string(), e.unwrap_or("").to_string()))
            .collect()
    };
    let base = "scenario = \"stationkeeping\"\ncases = 4\nseed = 1\nduration_s = 6000\n\
                [traces]\nnominal = false\n";
    let cases = [
        // A station-keeping run of 6,000 s needs some thousands of evaluations.
        (
            "[integrator]\nmax_rhs_evals = 300\n",
            "timeout",
            "right-hand-side evaluations",
        ),
        // Far less than the milliseconds a case takes (checked every 64 of its ~170 steps).
        (
            "[integrator]\nmax_case_wall_s = 1e-5\n",
            "timeout",
            "wall-clock budget",
        ),
        // T l / EA > l: no taut equilibrium to start from.
        (
            "[dispersions]\nea1_n = { dist = \"uniform\", low = 0.001, high = 0.01 }\n",
            "rejected",
            "no taut equilibrium",
        ),
        // Tethers of 1,000 km do not fit Hill's equations.
        (
            "[dispersions]\nl_sk2_m = { dist = \"uniform\", low = 1e6, high = 2e6 }\n",
            "rejected",
            "too long",
        ),
        // A negative length after sampling (a range without any positive length would be an
        // error of the file).
        (
            "[dispersions]\nl_sk1_m = { dist = \"uniform\", low = -20, high = 0.001 }\n",
            "rejected",
            "l_sk1_m",
        ),
    ];
    for (i, (extra, want, why)) in cases.iter().enumerate() {
        // [traces] is last in `base`, so the extra table goes before it.
        let (head, traces) = base.split_at(base.find("[traces]").unwrap());
        let file = write(
            tmp.path(),
            &format!("c{i}.toml"),
            &format!("name = \"c{i}\"\n{head}{extra}{traces}"),
        );
        let dir = tmp.path().join(format!("c{i}"));
        let out = run(&file, &dir, &[]);
        assert_eq!(out.status.code(), Some(1), "{}", text(&out));
        let rows = status(&dir);
        assert_eq!(rows.len(), 4);
        for (s, e) in &rows {
            assert_eq!(s, want, "{extra}: {e}");
            assert!(e.contains(why), "{extra}: {e}");
        }
        let manifest: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("manifest.json")).unwrap()).unwrap();
        assert_eq!(manifest["rows_per_status"][want], 4);
    }
}

/// With a real Slurm (`.ci/run` starts a single-node one with `scripts/slurm-local.sh` and sets
/// `TETHERMC_SLURM=1`): `scripts/slurm-campaign.sh` submits a job array of 3 shards and a
/// dependent merge, whose tables equal the unsharded run's.
#[test]
fn slurm_job_array_runs_the_shards_and_merges() {
    if std::env::var("TETHERMC_SLURM").as_deref() != Ok("1") {
        eprintln!("skipped: no Slurm here (TETHERMC_SLURM=1 after scripts/slurm-local.sh)");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let campaign = SHARDED.replace("cases = 90", "cases = 30");
    let file = write(tmp.path(), "sharded.toml", &campaign);
    let whole = tmp.path().join("whole");
    run_ok(&file, &whole, &[]);
    let out_dir = tmp.path().join("slurm");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/slurm-campaign.sh");
    let submitted = Command::new("bash")
        .arg(&script)
        .arg(&file)
        .arg("3")
        .arg(&out_dir)
        .env("TETHERMC", env!("CARGO_BIN_EXE_tethermc"))
        .env("TETHERMC_CPUS", "1")
        .output()
        .unwrap();
    assert!(submitted.status.success(), "{}", text(&submitted));
    let started = Instant::now();
    while !out_dir.join("manifest.json").is_file() {
        assert!(
            started.elapsed() < Duration::from_secs(300),
            "no merge after 300 s; logs in {}",
            out_dir.join("slurm").display()
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    assert_eq!(
        file_names(&out_dir.join("shards")),
        ["0-of-3", "1-of-3", "2-of-3"]
    );
    assert_same_tables(&whole, &out_dir);
}

/// A whole run into a directory of shards replaces them as it replaces any earlier run: no
/// stale shard of another campaign is left for a later merge to trip on.
#[test]
fn a_whole_run_replaces_the_shards_it_finds() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "small.toml", SMALL);
    let dir = tmp.path().join("mixed");
    run_ok(&file, &dir, &["--shard", "0/2"]);
    assert!(dir.join("shards/0-of-2/manifest.json").is_file());
    let other = write(
        tmp.path(),
        "other.toml",
        &SMALL.replace("seed = 3", "seed = 4"),
    );
    run_ok(&other, &dir, &[]);
    assert!(!dir.join("shards").exists(), "{:?}", file_names(&dir));
    let merge = on_dir("merge", &dir, &[]);
    assert_eq!(merge.status.code(), Some(2), "{}", text(&merge));
    assert!(
        text(&merge).contains("nothing to merge"),
        "{}",
        text(&merge)
    );
    let rows = query(&dir, "SELECT count(*) AS n FROM cases").unwrap();
    assert_eq!(rows.column("n").unwrap().u32().unwrap().get(0), Some(40));
}

/// Before the merge, the tools read what every shard has finished: the tables of the shards
/// that ended and the parts of one still running, whose warning says it is being written
/// (not to run it again), and, once it is killed, how to continue it.
#[test]
fn a_split_is_read_as_far_as_its_shards_got() {
    let tmp = tempfile::tempdir().unwrap();
    // Shard 1 long enough (about 3 s on one thread) to be looked into while it runs.
    let file = write(
        tmp.path(),
        "long.toml",
        &LONG.replace("cases = 1600", "cases = 4000"),
    );
    let dir = tmp.path().join("split");
    run_ok(&file, &dir, &["--shard", "0/2"]);
    let mut child = spawn_run(
        &file,
        &dir,
        &["--shard", "1/2", "--threads=1", "--part-seconds=0.2"],
    );
    let shard = dir.join("shards/1-of-2");
    let started = Instant::now();
    while parts_rows(&shard) == 0 {
        assert!(child.try_wait().unwrap().is_none(), "shard 1 ended first");
        assert!(started.elapsed() < Duration::from_secs(120), "no part");
        std::thread::sleep(Duration::from_millis(10));
    }
    let count = |out: &Output| -> u64 {
        let csv = String::from_utf8_lossy(&out.stdout).to_string();
        csv.lines()
            .nth(1)
            .and_then(|l| l.parse().ok())
            .unwrap_or_else(|| panic!("{csv}"))
    };
    let sql = ["SELECT count(*) AS n FROM cases", "--format", "csv"];
    let live = on_dir("query", &dir, &sql);
    assert!(live.status.success(), "{}", text(&live));
    let n = count(&live);
    assert!(
        n > 2000,
        "{n} rows: shard 1's parts are not read\n{}",
        text(&live)
    );
    assert!(
        text(&live).contains("1 of 2 shards finished")
            && text(&live).contains("shard 1 of 2 is being written now")
            && !text(&live).contains("--resume"),
        "{}",
        text(&live)
    );
    child.kill().unwrap();
    child.wait().unwrap();
    let stopped = on_dir("query", &dir, &sql);
    assert_eq!(
        count(&stopped),
        2000 + parts_rows(&shard),
        "{}",
        text(&stopped)
    );
    assert!(
        text(&stopped).contains("--shard 1/2 --resume`"),
        "{}",
        text(&stopped)
    );
}

/// The case part files in `dir/parts/`, in case order.
fn case_parts(dir: &Path) -> Vec<PathBuf> {
    file_names(&dir.join("parts"))
        .into_iter()
        .filter(|n| n.starts_with("cases-") && n.ends_with(".parquet"))
        .map(|n| dir.join("parts").join(n))
        .collect()
}

/// A one-thread run into `out` with parts of 100 cases, killed once `n` parts have landed.
fn killed_after_parts(file: &Path, out: &Path, n: usize) {
    let mut child = spawn_run(file, out, &["--threads=1", "--part-cases=100"]);
    let started = Instant::now();
    while case_parts(out).len() < n {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before {n} parts"
        );
        assert!(started.elapsed() < Duration::from_secs(120), "no parts");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
}

/// Inverts 16 bytes in the middle of `path`, inside a data page (the footer, at the end, stays
/// readable).
fn flip_bytes(path: &Path) {
    let mut bytes = std::fs::read(path).unwrap();
    let middle = bytes.len() / 2;
    for b in &mut bytes[middle..middle + 16] {
        *b = !*b;
    }
    std::fs::write(path, bytes).unwrap();
}

/// Parts copied over others, cut short, with flipped bytes or swapped names are named on
/// `--resume`, moved aside (not deleted) and their cases run again: the tables equal an
/// uninterrupted run's, in case order.
#[test]
fn untrusted_parts_are_set_aside_on_resume_and_run_again() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "long.toml", LONG);
    let reference = tmp.path().join("reference");
    run_ok(&file, &reference, &[]);
    type Tamper = fn(&[PathBuf]) -> Vec<PathBuf>;
    // Each with the start of the reason given (a swap changes the size or the checksum).
    let tampers: [(&str, &str, Tamper); 5] = [
        ("copied", "its BLAKE3 checksum", |p| {
            // Same rows, other case ids.
            std::fs::copy(&p[0], &p[1]).unwrap();
            vec![p[1].clone()]
        }),
        ("truncated", "it holds", |p| {
            let bytes = std::fs::read(&p[1]).unwrap();
            std::fs::write(&p[1], &bytes[..bytes.len() / 2]).unwrap();
            vec![p[1].clone()]
        }),
        ("flipped", "its BLAKE3 checksum", |p| {
            flip_bytes(&p[0]);
            vec![p[0].clone()]
        }),
        (
            "copied with its ledger line",
            "its case ids are not 100..200 once each",
            |p| {
                // The checksum then matches: the case ids do not.
                std::fs::copy(&p[0], &p[1]).unwrap();
                let ledger = p[0].parent().unwrap().join("ledger.jsonl");
                let lines = std::fs::read_to_string(&ledger).unwrap();
                let first = lines
                    .lines()
                    .find(|l| l.contains(r#""kind":"cases","first":0,"#))
                    .unwrap();
                let forged = first.replace(r#""first":0,"#, r#""first":100,"#);
                std::fs::write(&ledger, format!("{lines}{forged}\n")).unwrap();
                vec![p[1].clone()]
            },
        ),
        ("swapped", "it", |p| {
            let aside = p[0].with_extension("swap");
            std::fs::rename(&p[0], &aside).unwrap();
            std::fs::rename(&p[1], &p[0]).unwrap();
            std::fs::rename(&aside, &p[1]).unwrap();
            vec![p[0].clone(), p[1].clone()]
        }),
    ];
    for (name, reason, tamper) in tampers {
        let dir = tmp.path().join(name);
        killed_after_parts(&file, &dir, 3);
        let untrusted = tamper(&case_parts(&dir));
        let resumed = run(&file, &dir, &["--resume"]);
        assert!(resumed.status.success(), "{name}: {}", text(&resumed));
        for part in &untrusted {
            let warning = format!("warning: {} is not trusted ({reason}", part.display());
            assert!(
                text(&resumed).contains(&warning),
                "{name}: {}",
                text(&resumed)
            );
            // Moved aside under its own name, with its series twin.
            let aside = dir.join("parts-rejected").join(part.file_name().unwrap());
            assert!(aside.is_file(), "{name}: {} is gone", aside.display());
            let series = part
                .file_name()
                .unwrap()
                .to_string_lossy()
                .replace("cases-", "series-");
            assert!(dir.join("parts-rejected").join(series).is_file(), "{name}");
        }
        assert_same_tables(&reference, &dir);
        // The table is in case order, as the uninterrupted run's (not just when sorted).
        let ids = |d: &Path| query(d, "SELECT case_id FROM cases").unwrap();
        assert!(
            ids(&dir).equals(&ids(&reference)),
            "{name}: rows out of order"
        );
        let manifest: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap())
                .unwrap();
        assert!(
            manifest["untrusted_parts"].as_array().unwrap().len() >= untrusted.len(),
            "{name}: {manifest}"
        );
    }
}

/// Parts of another campaign copied in with their ledger lines (checksums and case ids then
/// match) are told by the campaign their metadata names; bytes written over one ledger line
/// cost only that line's part; and a ledger that cannot be read moves nothing aside.
#[test]
fn foreign_parts_and_a_damaged_ledger_cost_only_what_they_touch() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "long.toml", LONG);
    let other = write(
        tmp.path(),
        "other.toml",
        &LONG.replace("seed = 5", "seed = 6"),
    );
    let reference = tmp.path().join("reference");
    run_ok(&file, &reference, &[]);
    let (mine, theirs) = (tmp.path().join("mine"), tmp.path().join("theirs"));
    killed_after_parts(&file, &mine, 2);
    killed_after_parts(&other, &theirs, 2);
    for part in case_parts(&mine) {
        std::fs::remove_file(&part).unwrap();
    }
    for name in file_names(&theirs.join("parts")) {
        if name != "run.json" {
            std::fs::copy(
                theirs.join("parts").join(&name),
                mine.join("parts").join(&name),
            )
            .unwrap();
        }
    }
    let resumed = run(&file, &mine, &["--resume"]);
    assert!(resumed.status.success(), "{}", text(&resumed));
    assert!(
        text(&resumed).contains("it was written by another campaign"),
        "{}",
        text(&resumed)
    );
    assert_same_tables(&reference, &mine);

    // Bytes that are not even UTF-8 over the first ledger line.
    let damaged = tmp.path().join("damaged");
    killed_after_parts(&file, &damaged, 3);
    let ledger = damaged.join("parts/ledger.jsonl");
    let mut bytes = std::fs::read(&ledger).unwrap();
    bytes[..10].copy_from_slice(&[0xff; 10]);
    std::fs::write(&ledger, bytes).unwrap();
    let resumed = run(&file, &damaged, &["--resume"]);
    assert!(resumed.status.success(), "{}", text(&resumed));
    let set_aside = file_names(&damaged.join("parts-rejected"));
    assert_eq!(
        set_aside.len(),
        2,
        "one part and its series twin: {set_aside:?}"
    );
    assert_same_tables(&reference, &damaged);

    // A ledger that is a directory: refused, every part left where it was.
    let unreadable = tmp.path().join("unreadable");
    killed_after_parts(&file, &unreadable, 2);
    let ledger = unreadable.join("parts/ledger.jsonl");
    std::fs::remove_file(&ledger).unwrap();
    std::fs::create_dir(&ledger).unwrap();
    let before = case_parts(&unreadable);
    let refused = run(&file, &unreadable, &["--resume"]);
    assert!(!refused.status.success(), "{}", text(&refused));
    assert!(
        text(&refused).contains("ledger.jsonl"),
        "{}",
        text(&refused)
    );
    assert_eq!(case_parts(&unreadable), before);
    assert!(!unreadable.join("parts-rejected").exists());
}

/// A reader of a run still writing its first part is told that it is being written, by
/// whom, not to continue it with `--resume` (which the run's lock would refuse).
#[test]
fn a_reader_before_the_first_part_is_told_the_run_is_going_on() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "long.toml", LONG);
    let dir = tmp.path().join("first");
    let mut child = spawn_run(
        &file,
        &dir,
        &["--threads=1", "--part-cases=100000", "--part-seconds=1000"],
    );
    let started = Instant::now();
    while !dir.join("parts/run.json").is_file() {
        assert!(child.try_wait().unwrap().is_none(), "the run ended early");
        assert!(started.elapsed() < Duration::from_secs(60), "no run state");
        std::thread::sleep(Duration::from_millis(5));
    }
    let query = on_dir("query", &dir, &["SELECT count(*) AS n FROM cases"]);
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run ended first: nothing tested"
    );
    assert_eq!(query.status.code(), Some(2), "{}", text(&query));
    assert!(
        text(&query).contains(&format!("being written right now by pid {}", child.id()))
            && !text(&query).contains("--resume"),
        "{}",
        text(&query)
    );
    child.kill().unwrap();
    child.wait().unwrap();
}

/// A shard started while a whole run writes the campaign directory is refused (exit 4) with
/// the run's pid, as the whole run refuses to start while a shard runs: one writer at a time.
#[test]
fn a_shard_waits_for_the_whole_run_of_its_directory() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "long.toml", LONG);
    let dir = tmp.path().join("whole");
    let mut child = start_and_wait_for_a_part(&file, &dir);
    let shard = run(&file, &dir, &["--shard", "0/2"]);
    assert!(
        child.try_wait().unwrap().is_none(),
        "the whole run ended first: nothing tested"
    );
    assert_eq!(shard.status.code(), Some(4), "{}", text(&shard));
    assert!(
        text(&shard).contains(&format!("(pid {})", child.id())),
        "{}",
        text(&shard)
    );
    assert!(!dir.join("shards").exists());
    child.kill().unwrap();
    child.wait().unwrap();
}

/// A merge after a shard was stopped names that shard to run or continue: it holds every
/// shard's lock itself, so none is "being written".
#[test]
fn a_merge_after_a_stopped_shard_says_to_run_it_not_that_it_is_running() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "long.toml", LONG);
    let dir = tmp.path().join("stopped");
    let mut child = spawn_run(
        &file,
        &dir,
        &["--shard", "1/2", "--threads=1", "--part-cases=100"],
    );
    let shard = dir.join("shards/1-of-2");
    let started = Instant::now();
    while case_parts(&shard).is_empty() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the shard ended before a part"
        );
        assert!(started.elapsed() < Duration::from_secs(120), "no part");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let merge = on_dir("merge", &dir, &[]);
    assert_eq!(merge.status.code(), Some(2), "{}", text(&merge));
    assert!(!text(&merge).contains("being written"), "{}", text(&merge));
    assert!(
        text(&merge).contains("2 of 2 shards missing or unfinished"),
        "{}",
        text(&merge)
    );
    assert!(text(&merge).contains("shards 0-1 of 2"), "{}", text(&merge));
}

/// Part files whose run state is gone are refused, resume or not, and left as they are: a
/// fresh start deleted them, and nothing says which run they belong to.
#[test]
fn parts_without_their_run_state_are_refused_and_kept() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "long.toml", LONG);
    let dir = tmp.path().join("stateless");
    killed_after_parts(&file, &dir, 1);
    std::fs::remove_file(dir.join("parts/run.json")).unwrap();
    let before = file_names(&dir.join("parts"));
    for args in [&["--resume"][..], &[]] {
        let refused = run(&file, &dir, args);
        assert_eq!(refused.status.code(), Some(2), "{}", text(&refused));
        assert!(
            text(&refused).contains("but no run state (parts/run.json)")
                && text(&refused).contains(&dir.join("parts").display().to_string()),
            "{}",
            text(&refused)
        );
        assert_eq!(file_names(&dir.join("parts")), before);
    }
}

/// A reader of an unfinished run leaves out a part that fails its checksum or has no ledger
/// line, says so and moves nothing.
#[test]
fn readers_of_an_unfinished_run_leave_out_untrusted_parts() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "long.toml", LONG);
    let dir = tmp.path().join("read");
    killed_after_parts(&file, &dir, 3);
    let parts = case_parts(&dir);
    let count = || {
        let out = on_dir(
            "query",
            &dir,
            &["SELECT count(*) AS n FROM cases", "--format", "csv"],
        );
        assert!(out.status.success(), "{}", text(&out));
        let n: u64 = String::from_utf8_lossy(&out.stdout)
            .lines()
            .nth(1)
            .unwrap()
            .parse()
            .unwrap();
        (n, text(&out))
    };
    let (all, _) = count();
    flip_bytes(&parts[0]);
    let (n, said) = count();
    assert_eq!(n, all - 100, "{said}");
    assert!(
        said.contains(&format!(
            "warning: {} is left out of the tables: its BLAKE3 checksum",
            parts[0].display()
        )) && said.contains(&format!(
            "unfinished run ({} of 1600 cases done)",
            all - 100
        )),
        "{said}"
    );
    assert!(parts[0].is_file() && !dir.join("parts-rejected").exists());
    // A part with no ledger line was not written there by the run.
    let ledger = dir.join("parts/ledger.jsonl");
    let lines = std::fs::read_to_string(&ledger).unwrap();
    let line = r#""kind":"cases","first":100,"rows":100,"#;
    assert!(lines.contains(line), "{lines}");
    let kept: Vec<&str> = lines.lines().filter(|l| !l.contains(line)).collect();
    std::fs::write(&ledger, kept.join("\n") + "\n").unwrap();
    let (fewer, said) = count();
    assert_eq!(fewer, n - 100, "{said}");
    assert!(
        said.contains(&format!(
            "warning: {} is left out of the tables: the ledger has no line for it",
            parts[1].display()
        )),
        "{said}"
    );
}

/// A merge refuses a shard whose case table or kept series part changed after the shard
/// finished, naming the file; restored, it merges.
#[test]
fn a_merge_and_readers_refuse_tables_that_are_not_the_ones_written() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "sharded.toml", SHARDED);
    let dir = tmp.path().join("sharded");
    for shard in ["0/2", "1/2"] {
        run_ok(&file, &dir, &["--shard", shard]);
    }
    let series = dir.join("shards/1-of-2/series");
    let kept = series.join(&file_names(&series)[0]);
    for target in [dir.join("shards/0-of-2/cases.parquet"), kept] {
        let original = std::fs::read(&target).unwrap();
        flip_bytes(&target);
        let refused = on_dir("merge", &dir, &[]);
        assert_eq!(refused.status.code(), Some(2), "{}", text(&refused));
        assert!(
            text(&refused).contains(&format!(
                "{} is not the file its shard wrote (its BLAKE3 checksum",
                target.display()
            )),
            "{}",
            text(&refused)
        );
        assert!(!dir.join("manifest.json").exists());
        // Readers of the unmerged shards check the tables too (a series part by its size).
        if target.ends_with("cases.parquet") {
            assert_refused_to_readers(&dir, &target);
        }
        std::fs::write(&target, original).unwrap();
    }
    // A shard's kept series gone: the shard is named to run again (exit 2), not a write error.
    let kept = dir.join("shards/1-of-2/series");
    let aside = dir.join("series-aside");
    std::fs::rename(&kept, &aside).unwrap();
    let refused = on_dir("merge", &dir, &[]);
    assert_eq!(refused.status.code(), Some(2), "{}", text(&refused));
    assert!(
        text(&refused).contains(&format!("{} is missing", kept.display()))
            && text(&refused).contains("run shard 1/2 again"),
        "{}",
        text(&refused)
    );
    std::fs::rename(&aside, &kept).unwrap();
    let merged = on_dir("merge", &dir, &[]);
    assert!(merged.status.success(), "{}", text(&merged));
    // The merged tables are checked against the merge's manifest: the case and summary tables
    // by checksum, the series by size.
    for (table, tamper) in [
        ("cases.parquet", flip_bytes as fn(&Path)),
        ("summary.parquet", flip_bytes),
        ("series.parquet", |p: &Path| {
            let bytes = std::fs::read(p).unwrap();
            std::fs::write(p, &bytes[..bytes.len() - 1]).unwrap();
        }),
    ] {
        let target = dir.join(table);
        let original = std::fs::read(&target).unwrap();
        tamper(&target);
        assert_refused_to_readers(&dir, &target);
        std::fs::write(&target, original).unwrap();
    }
    let query = on_dir("query", &dir, &["SELECT count(*) AS n FROM cases"]);
    assert!(query.status.success(), "{}", text(&query));
}

/// `query` and `report` on `dir` fail (exit 1) naming `target` as not the file its run wrote.
fn assert_refused_to_readers(dir: &Path, target: &Path) {
    for (command, args) in [
        ("query", vec!["SELECT count(*) AS n FROM cases"]),
        ("report", vec![]),
    ] {
        let refused = on_dir(command, dir, &args);
        assert_eq!(
            refused.status.code(),
            Some(1),
            "{command}: {}",
            text(&refused)
        );
        assert!(
            text(&refused).contains(&format!(
                "{}: is not the file its run wrote",
                target.display()
            )),
            "{command}: {}",
            text(&refused)
        );
    }
}

/// A resume stopped by Ctrl-C still names the parts it set aside: the next resume no longer
/// finds them.
#[test]
fn a_resume_stopped_early_still_names_the_parts_it_set_aside() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "long.toml", LONG);
    let dir = tmp.path().join("again");
    killed_after_parts(&file, &dir, 2);
    let parts = case_parts(&dir);
    flip_bytes(&parts[0]);
    let child = spawn_run(
        &file,
        &dir,
        &["--resume", "--threads=1", "--part-cases=100"],
    );
    let started = Instant::now();
    // Set aside, and its cases landed again.
    while !(dir.join("parts-rejected").is_dir() && parts[0].is_file()) {
        assert!(started.elapsed() < Duration::from_secs(120), "no new part");
        std::thread::sleep(Duration::from_millis(5));
    }
    let pid = i32::try_from(child.id()).unwrap();
    // SAFETY: signalling our own child, which has not been reaped yet.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", text(&out));
    assert!(
        text(&out).contains(&format!(
            "warning: {} is not trusted (its BLAKE3 checksum",
            parts[0].display()
        )),
        "{}",
        text(&out)
    );
}
