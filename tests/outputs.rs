//! Files that tethermc writes where the user says (`query --out`, `sim --trace` and `--csv`,
//! `replay --trace`) never replace a campaign's file, however the path reaches it (a symbolic
//! link, another campaign's directory), and replace another existing file only when it is
//! tethermc's own output of that kind or `--force` is given; a rerun or a merge clears only
//! the traces tethermc wrote, and says what else `traces/` keeps. With the real binary.

use polars::prelude::{ParquetReader, SerReader};
use std::os::unix::fs::symlink;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use tethermc::trace::CSV_HEADER;

/// Six short station-keeping cases, the nominal and the worst traced.
const CAMPAIGN: &str = r#"
name = "outputs"
scenario = "stationkeeping"
cases = 6
seed = 5
duration_s = 1500
[dispersions]
m1_kg = { dist = "normal", sd = 0.01, relative = true }
[traces]
nominal = true
worst = 1
"#;

fn tethermc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tethermc"))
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

fn arg(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Runs [`CAMPAIGN`] (with `seed`) into `tmp/name`.
fn campaign(tmp: &Path, name: &str, seed: u64) -> PathBuf {
    let file = tmp.join(format!("{name}.toml"));
    std::fs::write(
        &file,
        CAMPAIGN.replace("seed = 5", &format!("seed = {seed}")),
    )
    .unwrap();
    let dir = tmp.join(name);
    let out = tethermc(&["run", arg(&file), "--out", arg(&dir), "--quiet"]);
    assert!(out.status.code().is_some_and(|c| c <= 1), "{}", text(&out));
    dir
}

/// A short `sim` with `args`.
fn sim(args: &[&str]) -> Output {
    let mut all = vec!["sim", "stationkeeping", "--duration-s", "200"];
    all.extend(args);
    tethermc(&all)
}

/// `out` was refused as bad input, saying `says`.
fn assert_refused(out: &Output, says: &str) {
    assert_eq!(out.status.code(), Some(2), "{}", text(out));
    assert!(text(out).contains(says), "{}", text(out));
}

#[test]
fn query_out_reaching_a_campaign_table_is_refused_and_the_table_kept() {
    let tmp = tempfile::tempdir().unwrap();
    let a = campaign(tmp.path(), "a", 5);
    let b = campaign(tmp.path(), "b", 6);
    let table = a.join("cases.parquet");
    let before = std::fs::read(&table).unwrap();
    let link = tmp.path().join("link.parquet");
    symlink(&table, &link).unwrap();
    let query = |dir: &Path, out: &Path, force: bool| {
        let mut args = vec!["query", arg(dir), "SELECT 1 AS x", "--out", arg(out)];
        if force {
            args.push("--force");
        }
        tethermc(&args)
    };
    for force in [false, true] {
        // Through a link: the campaign queried.
        let out = query(&a, &link, force);
        assert_refused(
            &out,
            "a table of the campaign being queried (cases.parquet)",
        );
        // Another campaign's table, by its own path and through the link.
        for target in [&table, &link] {
            let out = query(&b, target, force);
            assert_refused(&out, "is cases.parquet of the campaign directory");
            assert!(text(&out).contains("write elsewhere"), "{}", text(&out));
        }
    }
    assert_eq!(std::fs::read(&table).unwrap(), before);
    assert!(std::fs::symlink_metadata(&link).unwrap().is_symlink());
    let failures = tethermc(&["failures", arg(&a), "--format", "json"]);
    assert!(failures.status.success(), "{}", text(&failures));
}

#[test]
fn query_out_replaces_its_own_result_and_other_parquet_only_when_forced() {
    let tmp = tempfile::tempdir().unwrap();
    let a = campaign(tmp.path(), "a", 5);
    let query = |out: &Path, extra: &[&str]| {
        let mut args = vec![
            "query",
            arg(&a),
            "SELECT case_id FROM cases",
            "--out",
            arg(out),
        ];
        args.extend(extra);
        tethermc(&args)
    };
    let mine = tmp.path().join("picked.parquet");
    for _ in 0..2 {
        let out = query(&mine, &[]);
        assert!(out.status.success(), "{}", text(&out));
    }
    // Through a link to it: the link stays, and leads to the new result.
    let link = tmp.path().join("latest.parquet");
    symlink(&mine, &link).unwrap();
    std::fs::remove_file(&mine).unwrap();
    std::fs::copy(a.join("summary.parquet"), &mine).unwrap();
    let out = query(&link, &[]);
    assert_refused(
        &out,
        "is not a query result of tethermc (Parquet); give --force",
    );
    // A hard link to a campaign's table, outside it, is not a query result; forced, the new
    // file replaces the link's name, and the campaign keeps its table.
    let table = a.join("cases.parquet");
    let before = std::fs::read(&table).unwrap();
    let copy = tmp.path().join("cases-copy.parquet");
    std::fs::hard_link(&table, &copy).unwrap();
    let out = query(&copy, &[]);
    assert_refused(&out, "give --force to replace it");
    assert_eq!(std::fs::read(&copy).unwrap(), before);
    for forced in [&copy, &link] {
        let out = query(forced, &["--force"]);
        assert!(out.status.success(), "{}", text(&out));
    }
    assert_eq!(std::fs::read(&table).unwrap(), before);
    assert_ne!(std::fs::read(&copy).unwrap(), before);
    let rows = tethermc(&["query", arg(&a), "SELECT count(*) AS n FROM cases"]);
    assert!(text(&rows).contains('6'), "{}", text(&rows));
    assert!(std::fs::symlink_metadata(&link).unwrap().is_symlink());
    let picked = ParquetReader::new(std::fs::File::open(&mine).unwrap())
        .finish()
        .unwrap();
    assert_eq!(
        picked.shape(),
        (6, 1),
        "the link led the result to its target"
    );
}

#[test]
fn sim_never_writes_a_campaign_file_and_replaces_another_only_when_forced() {
    let tmp = tempfile::tempdir().unwrap();
    let a = campaign(tmp.path(), "a", 5);
    let table = a.join("cases.parquet");
    let before = std::fs::read(&table).unwrap();
    for option in ["--trace", "--csv"] {
        for force in [&[][..], &["--force"][..]] {
            let mut args = vec![option, arg(&table)];
            args.extend(force);
            assert_refused(&sim(&args), "is cases.parquet of the campaign directory");
        }
        // Nor a new file among its traces.
        let new = a.join("traces/mine.mcap");
        assert_refused(
            &sim(&[option, arg(&new)]),
            "traces/mine.mcap of the campaign",
        );
        assert!(!new.exists());
    }
    assert_eq!(std::fs::read(&table).unwrap(), before);

    // A user's file: refused, then replaced with --force.
    let notes = tmp.path().join("notes.csv");
    std::fs::write(&notes, "my,own\n1,2\n").unwrap();
    for option in ["--csv", "--trace"] {
        let out = sim(&[option, arg(&notes)]);
        assert_refused(&out, "exists and is not");
        assert!(text(&out).contains("--force"), "{}", text(&out));
        assert_eq!(std::fs::read_to_string(&notes).unwrap(), "my,own\n1,2\n");
    }
    let out = sim(&["--csv", arg(&notes), "--force"]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(std::fs::read_to_string(&notes)
        .unwrap()
        .starts_with(CSV_HEADER));

    // Its own earlier outputs: rewritten without --force, also through a link.
    let (trace, csv) = (tmp.path().join("t.mcap"), tmp.path().join("h.csv"));
    let link = tmp.path().join("h-link.csv");
    symlink(&csv, &link).unwrap();
    for history in [&csv, &link] {
        let out = sim(&["--trace", arg(&trace), "--csv", arg(history)]);
        assert!(out.status.success(), "{}", text(&out));
    }
    assert!(std::fs::symlink_metadata(&link).unwrap().is_symlink());
    assert!(std::fs::read_to_string(&csv)
        .unwrap()
        .starts_with(CSV_HEADER));
    // The other kind of tethermc file is not its own: a history is no trace.
    assert_refused(&sim(&["--trace", arg(&csv)]), "is not a trace of tethermc");
    // Nor both outputs one file, however named.
    let out = sim(&["--trace", arg(&link), "--csv", arg(&csv), "--force"]);
    assert_refused(&out, "name one file; give each its own");
    assert!(std::fs::read_to_string(&csv)
        .unwrap()
        .starts_with(CSV_HEADER));
}

#[test]
fn replay_writes_its_case_trace_but_no_other_campaign_file() {
    let tmp = tempfile::tempdir().unwrap();
    let a = campaign(tmp.path(), "a", 5);
    let replay = |args: &[&str]| {
        let mut all = vec!["replay", arg(&a), "--case", "2"];
        all.extend(args);
        tethermc(&all)
    };
    let own = a.join("traces/case-000002.mcap");
    let out = replay(&["--trace", arg(&own)]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(own.is_file());
    for (file, says) in [
        (a.join("cases.parquet"), "is cases.parquet of the campaign"),
        (
            a.join("traces/case-000003.mcap"),
            "is traces/case-000003.mcap of the campaign",
        ),
    ] {
        let before = std::fs::read(&file).ok();
        assert_refused(&replay(&["--trace", arg(&file), "--force"]), says);
        assert_eq!(std::fs::read(&file).ok(), before);
    }
    let notes = tmp.path().join("notes.mcap");
    std::fs::write(&notes, "not a trace").unwrap();
    assert_refused(&replay(&["--trace", arg(&notes)]), "give --force");
    let out = replay(&["--trace", arg(&notes), "--force"]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(std::fs::read(&notes).unwrap().starts_with(b"\x89MCAP0\r\n"));
}

/// The names in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// The file names of the traces `dir/manifest.json` lists, sorted.
fn listed_traces(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("manifest.json")).unwrap();
    let manifest: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut names: Vec<String> = manifest["traces"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let p = Path::new(p.as_str().unwrap());
            p.file_name().unwrap().to_string_lossy().into_owned()
        })
        .collect();
    names.sort();
    names
}

/// Puts a user's notes, a layout folder, a stale trace and a trace temporary in `traces`.
fn clutter(traces: &Path) {
    std::fs::write(traces.join("notes.txt"), "keep me").unwrap();
    std::fs::create_dir_all(traces.join("layouts")).unwrap();
    std::fs::write(traces.join("layouts/foxglove.json"), "{}").unwrap();
    std::fs::write(traces.join("case-999999.mcap"), "stale").unwrap();
    std::fs::write(traces.join("nominal.mcap.4242.tmp"), "cut short").unwrap();
}

/// `traces` holds exactly the traces the manifest lists and the user's two entries.
fn assert_own_traces_and_the_users(dir: &Path, out: &Output) {
    let traces = dir.join("traces");
    let mut expected = listed_traces(dir);
    assert!(
        expected.contains(&"nominal.mcap".to_string()),
        "{expected:?}"
    );
    expected.extend(["layouts".to_string(), "notes.txt".to_string()]);
    expected.sort();
    assert_eq!(names(&traces), expected, "{}", text(out));
    assert_eq!(
        std::fs::read_to_string(traces.join("notes.txt")).unwrap(),
        "keep me"
    );
    assert!(traces.join("layouts/foxglove.json").is_file());
    assert!(
        text(out).contains(&format!(
            "warning: {}/ keeps 2 files tethermc did not write: layouts/, notes.txt",
            traces.display()
        )),
        "{}",
        text(out)
    );
}

#[test]
fn a_rerun_replaces_its_traces_and_keeps_what_the_user_put_there() {
    let tmp = tempfile::tempdir().unwrap();
    let a = campaign(tmp.path(), "a", 5);
    let traces = a.join("traces");
    let nominal = std::fs::read(traces.join("nominal.mcap")).unwrap();
    clutter(&traces);
    // Another seed: new traces, none of the old ones left to pass for them.
    let file = tmp.path().join("a.toml");
    std::fs::write(&file, CAMPAIGN.replace("seed = 5", "seed = 9")).unwrap();
    let out = tethermc(&["run", arg(&file), "--out", arg(&a), "--quiet"]);
    assert!(out.status.code().is_some_and(|c| c <= 1), "{}", text(&out));
    assert_own_traces_and_the_users(&a, &out);
    assert_ne!(std::fs::read(traces.join("nominal.mcap")).unwrap(), nominal);
}

#[test]
fn a_merge_replaces_its_traces_and_keeps_what_the_user_put_there() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("s.toml");
    std::fs::write(&file, CAMPAIGN).unwrap();
    let dir = tmp.path().join("s");
    for shard in ["0/2", "1/2"] {
        let out = tethermc(&[
            "run",
            arg(&file),
            "--out",
            arg(&dir),
            "--shard",
            shard,
            "--quiet",
        ]);
        assert!(out.status.code().is_some_and(|c| c <= 1), "{}", text(&out));
    }
    let merge = || tethermc(&["merge", arg(&dir), "--quiet"]);
    let out = merge();
    assert!(out.status.code().is_some_and(|c| c <= 1), "{}", text(&out));
    clutter(&dir.join("traces"));
    let out = merge();
    assert!(out.status.code().is_some_and(|c| c <= 1), "{}", text(&out));
    assert_own_traces_and_the_users(&dir, &out);
}
