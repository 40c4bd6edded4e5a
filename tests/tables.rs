//! The campaign tables: rows written in batches read back unchanged (columns, types, nulls,
//! provenance), the summary agrees with statistics computed here, SQL works over both, the
//! pyarrow reader agrees, and the `query` and `failures` subcommands print what the tables say.

mod python_env;

use polars::prelude::*;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use tethermc::campaign::layout::{CASES_FILE, SUMMARY_FILE};
use tethermc::campaign::margins::Margins;
use tethermc::campaign::store::parquet::CaseTableWriter;
use tethermc::campaign::store::schema::case_frame;
use tethermc::campaign::store::summary::{self, wilson_interval};
use tethermc::campaign::{open_tables, query, CaseRow, ChainStep, ErrorKind, Flags, Status};
use tethermc::physics::metrics::Metrics;

const INPUTS: [&str; 2] = ["m1_kg", "reel_speed_m_s"];

fn metadata() -> Vec<(String, String)> {
    [
        ("tethermc_version", "0.1.0"),
        ("campaign", "table-test"),
        ("campaign_hash", "0123abcd"),
        ("seed", "42"),
        ("created", "2026-12-01T00:00:00Z"),
    ]
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .to_vec()
}

fn input_names() -> Vec<String> {
    INPUTS.map(String::from).to_vec()
}

fn metrics(rms_g: f64) -> Metrics {
    Metrics {
        decel_start_s: Some(5000.0),
        transition_start_s: Some(9000.0),
        transition_end_s: Some(9500.0),
        slack_events_1: 1,
        slack_events_2: 0,
        slack_time_1_s: 12.5,
        slack_time_2_s: 0.0,
        first_slack_s: Some(100.0),
        max_slack_duration_s: 12.5,
        max_slack_after_grace_s: 12.5,
        tension_min_1_n: 0.0,
        tension_max_1_n: 3.5,
        tension_min_2_n: 0.2,
        tension_max_2_n: 2.0,
        stretch_min_1_m: Some(-0.02),
        stretch_min_2_m: Some(0.01),
        settling_time_s: Some(12000.0),
        unsettled_since_s: None,
        residual_accel_peak_g: 2.0 * rms_g,
        residual_accel_rms_g: rms_g,
        residual_accel_mean_g: 0.5 * rms_g,
        residual_accel_qs_rms_g: Some(0.8 * rms_g),
        residual_accel_vib_rms_g: Some(0.6 * rms_g),
        residual_accel_rms_e4_g: None,
        residual_accel_rms_e3_g: Some(0.66 * rms_g),
        residual_accel_rms_e2_g: Some(0.5 * rms_g),
        residual_accel_rms_e1_g: Some(0.33 * rms_g),
        final_theta_deg: 0.1,
        final_eps_m: 0.01,
        max_theta_after_transition_deg: Some(1.0),
        rhs_evals: 1000,
        steps: 80,
        rejected_steps: 3,
        crawl_stretch_min_m: None,
        crawl: None,
    }
}

/// Six cases: 0 fine, 1 and 5 micro-g, 2 slack and libration, 3 an error, 4 fine with a null
/// settling time and a NaN metric.
fn rows() -> Vec<CaseRow> {
    let inputs = [
        [90000.0, 0.5],
        [91000.0, 0.6],
        [89000.0, 2.0],
        [90500.0, 0.55],
        [99000.0, 0.45],
        [90200.0, 0.5],
    ];
    let rms = [1e-8, 5e-8, 2e-8, f64::NAN, 3e-8, 9e-8];
    inputs
        .iter()
        .zip(rms)
        .enumerate()
        .map(|(i, (inputs, rms))| {
            let error = i == 3;
            let mut m = metrics(rms);
            if i == 4 {
                m.settling_time_s = None;
                m.final_eps_m = f64::NAN;
            }
            CaseRow {
                case_id: i as u64,
                inputs: inputs.to_vec(),
                metrics: (!error).then_some(m),
                margins: (!error).then(|| Margins {
                    margin_microg_dex: Some((1e-8 / rms).log10()),
                    ..Margins::default()
                }),
                flags: Flags {
                    flag_microg: i == 1 || i == 5,
                    flag_slack: i == 2,
                    flag_libration: i == 2,
                    ..Flags::default()
                },
                status: if error { Status::Error } else { Status::Ok },
                error: error.then(|| "diverged at t = 812.5 s".to_string()),
                wall_ms: 10.0 + i as f64,
                chain: None,
            }
        })
        .collect()
}

/// A campaign directory with cases.parquet (written in two batches) and summary.parquet.
fn campaign_dir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let rows = rows();
    write_cases(&dir.path().join(CASES_FILE), &rows);
    summary::write_summary(
        &dir.path().join(CASES_FILE),
        &dir.path().join(SUMMARY_FILE),
        &metadata(),
    )
    .unwrap();
    dir
}

fn write_cases(path: &Path, rows: &[CaseRow]) {
    let mut w = CaseTableWriter::create(path, &input_names(), false, &metadata()).unwrap();
    for batch in rows.chunks(4) {
        w.write(batch).unwrap();
    }
    assert_eq!(w.finish().unwrap(), rows.len() as u64);
}

fn read(path: &Path) -> DataFrame {
    ParquetReader::new(File::open(path).unwrap())
        .finish()
        .unwrap()
}

fn expected_columns() -> Vec<String> {
    let mut names = vec!["case_id".to_string()];
    names.extend(input_names());
    names.extend(Metrics::NAMES.map(String::from));
    names.extend(Margins::NAMES.map(String::from));
    names.extend(Flags::NAMES.map(String::from));
    names.extend(["failed", "status", "error", "wall_ms"].map(String::from));
    names
}

#[test]
fn cases_read_back_unchanged_with_types_nulls_and_provenance() {
    let dir = campaign_dir();
    let path = dir.path().join(CASES_FILE);
    let df = read(&path);
    assert_eq!(df.height(), 6);
    let names: Vec<String> = df
        .get_column_names()
        .iter()
        .map(|n| n.to_string())
        .collect();
    assert_eq!(names, expected_columns());
    for c in df.columns() {
        let want = match c.name().as_str() {
            n if n == "case_id" || Metrics::COUNTS.contains(&n) => DataType::UInt64,
            "status" | "error" => DataType::String,
            n if Flags::NAMES.contains(&n) || n == "failed" => DataType::Boolean,
            _ => DataType::Float64,
        };
        assert_eq!(c.dtype(), &want, "{}", c.name());
    }
    assert!(df.equals_missing(&case_frame(&rows(), &input_names(), false).unwrap()));

    // Nulls: the error row has no metrics and no flags; NaN became null.
    let f64_at = |col: &str, i: usize| df.column(col).unwrap().f64().unwrap().get(i);
    let bool_at = |col: &str, i: usize| df.column(col).unwrap().bool().unwrap().get(i);
    assert_eq!(f64_at("residual_accel_rms_g", 1), Some(5e-8));
    assert_eq!(f64_at("m1_kg", 3), Some(90500.0));
    for m in Metrics::NAMES.into_iter().chain(Margins::NAMES) {
        assert_eq!(df.column(m).unwrap().get(3).unwrap(), AnyValue::Null, "{m}");
    }
    assert_eq!(
        f64_at("margin_microg_dex", 1),
        Some((1e-8 / 5e-8_f64).log10())
    );
    let u64_at = |col: &str, i: usize| df.column(col).unwrap().u64().unwrap().get(i);
    assert_eq!(
        (u64_at("slack_events_1", 0), u64_at("rhs_evals", 0)),
        (Some(1), Some(1000))
    );
    assert_eq!(
        (bool_at("flag_microg", 3), bool_at("failed", 3)),
        (None, None)
    );
    assert_eq!(f64_at("settling_time_s", 4), None);
    assert_eq!(f64_at("final_eps_m", 4), None);
    assert_eq!(f64_at("final_eps_m", 0), Some(0.01));
    assert_eq!(
        (bool_at("flag_microg", 1), bool_at("failed", 1)),
        (Some(true), Some(true))
    );
    assert_eq!(
        (bool_at("flag_slack", 1), bool_at("failed", 0)),
        (Some(false), Some(false))
    );
    let error = df.column("error").unwrap().str().unwrap();
    assert_eq!(
        (error.get(3), error.get(0)),
        (Some("diverged at t = 812.5 s"), None)
    );

    // One row group per write call; the provenance in the key-value metadata.
    let mut reader = ParquetReader::new(File::open(&path).unwrap());
    let md = reader.get_metadata().unwrap();
    assert_eq!(md.row_groups.len(), 2);
    let kv = md.key_value_metadata().as_ref().unwrap();
    for (k, v) in metadata() {
        let found = kv.iter().find(|e| e.key == k).map(|e| e.value.as_deref());
        assert_eq!(found, Some(Some(v.as_str())), "{k}");
    }
}

/// Sample statistics of the non-null values: mean, std (n - 1), min, p01, p05, p50, p95, p99,
/// max, quantiles by linear interpolation between closest ranks.
fn stats_here(values: &[Option<f64>]) -> [f64; 9] {
    let mut x: Vec<f64> = values.iter().flatten().copied().collect();
    x.sort_by(f64::total_cmp);
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let std = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let q = |p: f64| {
        let h = (n - 1.0) * p;
        let lo = h.floor() as usize;
        let hi = (lo + 1).min(x.len() - 1);
        x[lo] + (h - lo as f64) * (x[hi] - x[lo])
    };
    [
        mean,
        std,
        x[0],
        q(0.01),
        q(0.05),
        q(0.5),
        q(0.95),
        q(0.99),
        x[x.len() - 1],
    ]
}

#[test]
fn summary_agrees_with_statistics_computed_here() {
    let dir = campaign_dir();
    let s = read(&dir.path().join(SUMMARY_FILE));
    let names: Vec<&str> = s.get_column_names().iter().map(|n| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "kind",
            "name",
            "count",
            "mean",
            "std",
            "min",
            "p01",
            "p05",
            "p50",
            "p95",
            "p99",
            "max",
            "failures",
            "probability",
            "wilson_low",
            "wilson_high"
        ]
    );
    assert_eq!(
        s.height(),
        INPUTS.len() + Metrics::NAMES.len() + Flags::NAMES.len() + 1 + Status::ALL.len()
    );
    let row = |kind: &str, name: &str| -> usize {
        let kinds = s.column("kind").unwrap().str().unwrap();
        let names = s.column("name").unwrap().str().unwrap();
        (0..s.height())
            .find(|&i| kinds.get(i) == Some(kind) && names.get(i) == Some(name))
            .unwrap_or_else(|| panic!("no summary row {kind} {name}"))
    };
    let f = |column: &str, i: usize| s.column(column).unwrap().f64().unwrap().get(i);
    let u = |column: &str, i: usize| s.column(column).unwrap().u64().unwrap().get(i);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-300);

    let rows = rows();
    let m1: Vec<Option<f64>> = rows.iter().map(|r| Some(r.inputs[0])).collect();
    let rms: Vec<Option<f64>> = rows
        .iter()
        .map(|r| r.metrics.as_ref().map(|m| m.residual_accel_rms_g))
        .collect();
    // The helper against a value by hand: p95 of 1, 2, 3, 4, 10 is 4 + 0.8 * (10 - 4).
    assert!(close(
        stats_here(&[1.0, 2.0, 3.0, 4.0, 10.0].map(Some))[6],
        8.8
    ));
    let stat_names = [
        "mean", "std", "min", "p01", "p05", "p50", "p95", "p99", "max",
    ];
    for (kind, name, values, count) in [
        ("input", "m1_kg", &m1, 6),
        ("metric", "residual_accel_rms_g", &rms, 5),
    ] {
        let i = row(kind, name);
        assert_eq!(u("count", i), Some(count), "{name}");
        for (stat, want) in stat_names.iter().zip(stats_here(values)) {
            let got = f(stat, i).unwrap();
            assert!(close(got, want), "{name} {stat}: {got} != {want}");
        }
        assert_eq!((u("failures", i), f("probability", i)), (None, None));
    }
    // A metric that is null in some ok rows: counted over the non-null ones.
    assert_eq!(u("count", row("metric", "settling_time_s")), Some(4));
    assert_eq!(u("count", row("metric", "final_eps_m")), Some(4));

    // Flags over the 5 ok cases: micro-g in 2 (Wilson [0.1176, 0.7693]), any flag in 3.
    for (name, failures, low, high) in [
        ("flag_microg", 2, 0.117621, 0.769276),
        ("failed", 3, 0.230724, 0.882379),
        ("flag_overtension", 0, 0.0, 0.434482),
    ] {
        let i = row("flag", name);
        assert_eq!(
            (u("count", i), u("failures", i)),
            (Some(5), Some(failures)),
            "{name}"
        );
        assert!(
            close(f("probability", i).unwrap(), failures as f64 / 5.0),
            "{name}"
        );
        let (l, h) = (f("wilson_low", i).unwrap(), f("wilson_high", i).unwrap());
        assert!(
            (l - low).abs() < 1e-6 && (h - high).abs() < 1e-6,
            "{name}: [{l}, {h}]"
        );
        assert_eq!(f("mean", i), None);
    }
    for (status, count) in [("ok", 5), ("error", 1), ("timeout", 0), ("rejected", 0)] {
        let i = row("status", status);
        assert_eq!(u("count", i), Some(count));
        assert!(close(f("probability", i).unwrap(), count as f64 / 6.0));
        assert_eq!(
            (f("wilson_low", i), f("wilson_high", i)),
            (
                wilson_interval(count, 6).map(|w| w.0),
                wilson_interval(count, 6).map(|w| w.1)
            )
        );
    }
}

#[test]
fn a_campaign_of_errors_has_a_summary_without_statistics() {
    let dir = tempfile::tempdir().unwrap();
    let (cases, summary) = (dir.path().join(CASES_FILE), dir.path().join(SUMMARY_FILE));
    let errors: Vec<CaseRow> = rows().into_iter().filter(|r| r.metrics.is_none()).collect();
    write_cases(&cases, &errors);
    let s = summary::write_summary(&cases, &summary, &metadata()).unwrap();
    let metric_rows = s
        .clone()
        .lazy()
        .filter(col("kind").eq(lit("metric")))
        .collect()
        .unwrap();
    assert_eq!(metric_rows.height(), Metrics::NAMES.len());
    assert_eq!(
        metric_rows.column("count").unwrap().u64().unwrap().sum(),
        Some(0)
    );
    assert_eq!(
        metric_rows.column("p50").unwrap().null_count(),
        Metrics::NAMES.len()
    );
    let failed = query(
        dir.path(),
        "SELECT count, failures, probability, wilson_low FROM summary WHERE name = 'failed'",
    )
    .unwrap();
    assert_eq!(
        failed.get_row(0).unwrap().0[..2],
        [AnyValue::UInt64(0), AnyValue::UInt64(0)]
    );
    assert_eq!(
        failed.get_row(0).unwrap().0[2..],
        [AnyValue::Null, AnyValue::Null]
    );
}

fn single_count(df: &DataFrame) -> u64 {
    df.columns()[0]
        .cast(&DataType::UInt64)
        .unwrap()
        .u64()
        .unwrap()
        .get(0)
        .unwrap()
}

#[test]
fn sql_counts_failures_and_joins_the_summary() {
    let dir = campaign_dir();
    let failed = query(dir.path(), "SELECT count(*) FROM cases WHERE failed").unwrap();
    assert_eq!(single_count(&failed), 3);
    let above_mean = query(
        dir.path(),
        "SELECT c.case_id FROM cases c CROSS JOIN (SELECT mean FROM summary \
         WHERE kind = 'metric' AND name = 'residual_accel_rms_g') s \
         WHERE c.residual_accel_rms_g > s.mean ORDER BY c.case_id",
    )
    .unwrap();
    let ids: Vec<Option<u64>> = above_mean
        .column("case_id")
        .unwrap()
        .u64()
        .unwrap()
        .iter()
        .collect();
    // mean of 1, 5, 2, 3, 9 (e-8) is 4e-8
    assert_eq!(ids, [Some(1), Some(5)]);
    // A threshold written as physicists write it (polars' SQL alone refuses `4e-8`).
    for threshold in ["4e-8", "4E-8", "4.0e-8", "0.00000004"] {
        let sql = format!(
            "SELECT case_id FROM cases WHERE residual_accel_rms_g > {threshold} ORDER BY case_id"
        );
        let above = query(dir.path(), &sql).unwrap();
        assert!(above.equals(&above_mean), "{threshold}: {above}");
    }
    let flags = query(
        dir.path(),
        "SELECT name, failures FROM summary WHERE kind = 'flag' AND failures > 0 ORDER BY name",
    )
    .unwrap();
    assert_eq!(flags.height(), 4, "{flags}");
}

#[test]
fn bad_queries_and_missing_tables_are_bad_input_naming_what() {
    let dir = campaign_dir();
    let err = query(dir.path(), "SELEC nothing").unwrap_err();
    assert_eq!(err.kind(), ErrorKind::BadInput);
    assert!(err.to_string().contains("SELEC nothing"), "{err}");

    // What polars' SQL does not do says what does instead.
    for (sql, hint) in [
        (
            "SELECT count(*) FROM cases WHERE status = \"ok\"",
            "(a text value takes single quotes: 'ok'; double quotes name a column)",
        ),
        (
            "SELECT c.case_id FROM cases c JOIN summary s ON s.name = 'm1_kg'",
            "CROSS JOIN a subquery",
        ),
        (
            "SELECT case_id, rank() OVER (ORDER BY case_id) FROM cases",
            "window functions are not supported: ORDER BY ... LIMIT ranks instead",
        ),
        (
            "SELECT case_id FROM cases WHERE wall_ms > (SELECT avg(wall_ms) FROM cases)",
            "compare with a CROSS JOIN of the subquery instead",
        ),
    ] {
        let err = query(dir.path(), sql).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::BadInput, "{err}");
        assert!(err.to_string().contains(hint), "{sql}: {err}");
    }

    let missing = dir.path().join("nope");
    let err = query(&missing, "SELECT 1").unwrap_err();
    assert_eq!(err.kind(), ErrorKind::BadInput);
    assert!(
        err.to_string().contains(&missing.display().to_string()),
        "{err}"
    );

    std::fs::remove_file(dir.path().join(SUMMARY_FILE)).unwrap();
    let err = query(dir.path(), "SELECT * FROM summary").unwrap_err();
    assert!(
        err.to_string().contains("summary.parquet does not exist"),
        "{err}"
    );
    assert!(query(dir.path(), "SELECT * FROM cases").is_ok());
}

#[test]
fn sharded_case_tables_are_read_as_one() {
    let dir = tempfile::tempdir().unwrap();
    let rows = rows();
    let count = rows.chunks(4).count();
    // The campaign the shards ran (its hash is in their manifests).
    let campaign = "name = \"t\"\nscenario = \"deployment\"\ncases = 6\nseed = 1\n";
    std::fs::write(dir.path().join("campaign.toml"), campaign).unwrap();
    let hash = tethermc::campaign::spec::Campaign::parse(campaign, "campaign.toml")
        .unwrap()
        .hash();
    for (index, part) in rows.chunks(4).enumerate() {
        let shard_dir = dir.path().join(format!("shards/{index}-of-{count}"));
        std::fs::create_dir_all(&shard_dir).unwrap();
        write_cases(&shard_dir.join(CASES_FILE), part);
        // What the tables need of a finished shard's manifest: that it exists, which shard
        // it ran, and of which campaign.
        let manifest = serde_json::json!({
            "shard": { "index": index, "count": count },
            "campaign_hash": hash,
        });
        std::fs::write(shard_dir.join("manifest.json"), manifest.to_string()).unwrap();
    }
    let tables = open_tables(dir.path()).unwrap();
    assert_eq!(tables.inputs, input_names());
    let ids = tables
        .query("SELECT case_id FROM cases ORDER BY case_id")
        .unwrap();
    assert_eq!(ids.height(), rows.len());
    // The shards write no summary: the unmerged directory computes the one a single table of
    // the same rows has.
    let sharded = tables
        .summary
        .expect("a computed summary")
        .collect()
        .unwrap();
    let whole = read(&campaign_dir().path().join(SUMMARY_FILE));
    assert!(sharded.equals_missing(&whole), "{sharded}\n{whole}");
    assert!(tables.series.is_none(), "no shard kept a series");
}

#[test]
fn python_reader_agrees_on_both_tables() {
    let Some(python) = python_env::python() else {
        return;
    };
    let dir = campaign_dir();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/check_parquet.py");
    let out = Command::new(&python)
        .arg(&script)
        .arg(dir.path())
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", python.display()));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "check_parquet.py failed:\n{stderr}");
    let got: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();

    let mut keys: Vec<String> = metadata().into_iter().map(|(k, _)| k).collect();
    keys.push("ARROW:schema".into());
    keys.sort();
    let cases = &got["cases"];
    assert_eq!(cases["rows"], 6);
    assert_eq!(cases["row_groups"], 2);
    assert_eq!(cases["metadata"], serde_json::json!(keys));
    let columns: Vec<(String, String)> = serde_json::from_value(cases["columns"].clone()).unwrap();
    let names: Vec<String> = columns.iter().map(|(n, _)| n.clone()).collect();
    assert_eq!(names, expected_columns());
    for (name, arrow_type) in &columns {
        let want = match name.as_str() {
            n if n == "case_id" || Metrics::COUNTS.contains(&n) => "uint64",
            "status" | "error" => "large_string",
            n if Flags::NAMES.contains(&n) || n == "failed" => "bool",
            _ => "double",
        };
        assert_eq!(arrow_type, want, "{name}");
    }
    let summary = &got["summary"];
    assert_eq!(
        summary["rows"],
        INPUTS.len() + Metrics::NAMES.len() + Flags::NAMES.len() + 1 + Status::ALL.len()
    );
    assert_eq!(summary["metadata"], serde_json::json!(keys));
}

// The command line, on the same tables.

fn tethermc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tethermc"))
        .args(args)
        .output()
        .expect("cannot start tethermc")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8(bytes.to_vec()).unwrap()
}

fn dir_arg(dir: &tempfile::TempDir) -> String {
    dir.path().display().to_string()
}

#[test]
fn query_prints_a_table_csv_and_json_or_writes_parquet() {
    let dir = campaign_dir();
    let d = dir_arg(&dir);
    let sql = "SELECT case_id, status, error, failed, residual_accel_rms_g FROM cases \
               WHERE case_id IN (1, 3) ORDER BY case_id";

    let out = tethermc(&["query", &d, sql]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let table = text(&out.stdout);
    assert!(
        table.contains("shape: (2, 5)") && table.contains("diverged"),
        "{table}"
    );

    // Micro-g in the 1e-6 band keeps its digits in the table (polars alone prints 0.000005).
    let out = tethermc(&[
        "query",
        &d,
        "SELECT residual_accel_rms_g * 100.0 AS x FROM cases WHERE case_id = 1",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let table = text(&out.stdout);
    assert!(table.contains("5.0000e-6"), "{table}");
    // ... and says the column's type, not that of the text it is printed as.
    let types: Vec<&str> = table
        .lines()
        .skip_while(|l| !l.contains("---"))
        .nth(1)
        .map(|l| {
            l.split(['│', '┆'])
                .map(str::trim)
                .filter(|c| !c.is_empty())
                .collect()
        })
        .unwrap_or_default();
    assert_eq!(types, ["f64"], "{table}");
    // Each value on its own: a small one does not turn its column's others into 1.2500e1.
    let out = tethermc(&[
        "query",
        &d,
        "SELECT case_id, CASE WHEN case_id = 1 THEN 0.0000001 ELSE 12.5 END AS mixed \
         FROM cases WHERE case_id IN (1, 2) ORDER BY case_id",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let table = text(&out.stdout);
    assert!(
        table.contains("1.0000e-7") && table.contains("12.5 ") && !table.contains("e1"),
        "{table}"
    );

    let out = tethermc(&["query", &d, sql, "--format", "csv"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(
        text(&out.stdout),
        "case_id,status,error,failed,residual_accel_rms_g\n\
         1,ok,,true,5e-8\n\
         3,error,diverged at t = 812.5 s,,\n"
    );

    let out = tethermc(&["query", &d, sql, "--format", "json"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let json = text(&out.stdout);
    assert!(
        json.starts_with(r#"[{"case_id":1,"status":"ok","#),
        "keys in column order: {json}"
    );
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(
        v,
        serde_json::json!([
            {"case_id": 1, "status": "ok", "error": null, "failed": true, "residual_accel_rms_g": 5e-8},
            {"case_id": 3, "status": "error", "error": "diverged at t = 812.5 s", "failed": null,
             "residual_accel_rms_g": null},
        ])
    );

    let file = dir.path().join("picked.parquet");
    let out = tethermc(&["query", &d, sql, "--out", &file.display().to_string()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let picked = read(&file);
    assert_eq!(picked.shape(), (2, 5));
    let expected = query(dir.path(), sql).unwrap();
    assert!(picked.equals_missing(&expected));
}

#[test]
fn query_errors_exit_2_and_say_what() {
    let dir = campaign_dir();
    let missing = dir.path().join("no-such-campaign").display().to_string();
    let out = tethermc(&["query", &missing, "SELECT 1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains(&missing),
        "{}",
        text(&out.stderr)
    );

    let out = tethermc(&["query", &dir_arg(&dir), "SELECT nosuchcolumn FROM cases"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("SQL query `SELECT nosuchcolumn FROM cases`: ")
            && stderr.contains("not found"),
        "{stderr}"
    );

    // Polars' messages in SQL's terms, once each, without its query plan.
    for (sql, says) in [
        (
            "SELECT min(wall_ms), max(wall_ms) FROM cases",
            "name them with AS (`SELECT min(x) AS lo, max(x) AS hi FROM cases`)",
        ),
        (
            "SELECT case_id FROM cases WHERE status = ok",
            "unable to find column \"ok\"",
        ),
        (
            "SELECT name FROM summary WHERE status = 'ok'",
            "unable to find column \"status\"",
        ),
        (
            "SELECT * FROM series",
            "relation 'series' was not found (no series.parquet, nor a finished shard's \
             series parts; a campaign keeps none when its [traces] series_interval_s is 0, so \
             there is no table `series`)",
        ),
        (
            "SELECT case_idd FROM cases",
            "valid columns: [\"case_id\", ",
        ),
        ("SELECT case_idd FROM cases", ". Did you mean \"case_id\"?"),
    ] {
        let out = tethermc(&["query", &dir_arg(&dir), sql]);
        assert_eq!(out.status.code(), Some(2), "{sql}");
        let stderr = text(&out.stderr);
        assert_eq!(stderr.matches(says).count(), 1, "{stderr}");
        assert!(
            !stderr.contains("Resolved plan") && !stderr.contains(".alias("),
            "{stderr}"
        );
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        // The hint about quotes only where no column is a near miss.
        assert_eq!(
            stderr.contains("single quotes"),
            sql.ends_with("status = ok"),
            "{stderr}"
        );
    }

    // Without summary.parquet: said where the table is asked for, and only there.
    let bare = campaign_dir();
    std::fs::remove_file(bare.path().join(SUMMARY_FILE)).unwrap();
    let why = "summary.parquet does not exist, so there is no table `summary`)";
    let out = tethermc(&["query", &dir_arg(&bare), "SELECT * FROM summary"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains(why), "{}", text(&out.stderr));
    let out = tethermc(&["query", &dir_arg(&bare), "SELECT nothing FROM cases"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        !text(&out.stderr).contains("summary"),
        "{}",
        text(&out.stderr)
    );

    // --out writes Parquet only, and not over the campaign's own tables: refused before the
    // query runs, the file as it was.
    for (file, says) in [
        (dir.path().join("picked.csv"), "must end in .parquet"),
        (
            dir.path().join(CASES_FILE),
            "a table of the campaign being queried",
        ),
    ] {
        let before = std::fs::read(&file).ok();
        let out = tethermc(&[
            "query",
            &dir_arg(&dir),
            "SELECT 1 AS x",
            "--out",
            &file.display().to_string(),
        ]);
        assert_eq!(out.status.code(), Some(2));
        assert!(text(&out.stderr).contains(says), "{}", text(&out.stderr));
        assert_eq!(std::fs::read(&file).ok(), before);
    }

    let out = tethermc(&["failures", &missing]);
    assert_eq!(out.status.code(), Some(2));
    // A file given for the directory.
    let file = dir.path().join(CASES_FILE).display().to_string();
    let out = tethermc(&["query", &file, "SELECT 1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("is a file, not a campaign directory"),
        "{}",
        text(&out.stderr)
    );

    // Replay of a directory that holds no campaign.
    let out = tethermc(&["replay", &missing, "--case", "1"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
}

/// The refusal a failed query prints, without the query it echoes.
fn refusal(out: &Output) -> String {
    let stderr = text(&out.stderr);
    stderr
        .split_once("`: ")
        .map_or(stderr.clone(), |(_, why)| why.to_string())
}

#[test]
fn query_reads_no_file_nor_url_outside_the_campaign() {
    let dir = campaign_dir();
    let cases = dir.path().join(CASES_FILE).display().to_string();
    let missing = dir.path().join("nope.parquet").display().to_string();
    let glob = format!("{}/*.parquet", dir.path().display());
    let mut said = Vec::new();
    for sql in [
        format!("SELECT * FROM read_parquet('{cases}')"),
        format!("SELECT * FROM read_parquet('{missing}')"),
        format!("SELECT * FROM read_parquet('{glob}')"),
        "SELECT * FROM read_parquet('https://example.com/cases.parquet')".to_string(),
        format!("SELECT case_id FROM cases WHERE case_id IN (SELECT case_id FROM read_parquet('{cases}'))"),
        format!("WITH c AS (SELECT * FROM read_parquet('{cases}')) SELECT * FROM c"),
    ] {
        let out = tethermc(&["query", &dir_arg(&dir), &sql]);
        assert_eq!(out.status.code(), Some(2), "{sql}: {}", text(&out.stderr));
        assert!(out.stdout.is_empty(), "{sql}");
        said.push(refusal(&out));
    }
    // The same words whether the file exists, is missing, is a glob or a URL.
    assert!(said.iter().all(|s| s == &said[0]), "{said:#?}");
    assert!(
        said[0].contains(
            "table function `read_parquet(...)` is refused: a query reads only \
                          the campaign's tables (cases, summary, series)"
        ),
        "{}",
        said[0]
    );
    let out = tethermc(&[
        "query",
        &dir_arg(&dir),
        "SELECT * FROM read_csv('/etc/passwd')",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(refusal(&out).contains("table function `read_csv(...)` is refused"));
}

#[test]
fn long_expressions_are_refused_before_they_crash_or_stall() {
    let dir = campaign_dir();
    let d = dir_arg(&dir);
    let chain = |op: &str, terms: usize| {
        let terms: Vec<String> = (0..terms)
            .map(|i| format!("case_id <> {}", i + 100))
            .collect();
        format!("SELECT count(*) AS n FROM cases WHERE {}", terms.join(op))
    };
    // 0.5.0 aborted on the first (stack overflow) and spent a minute on the second.
    for sql in [chain(" OR ", 200), chain(" AND ", 600)] {
        let out = tethermc(&["query", &d, &sql]);
        assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
        assert!(
            refusal(&out).starts_with("expressions nested more than 64 deep"),
            "{}",
            refusal(&out)
        );
    }
    // 600 comparisons ANDed as a balanced tree, 10 deep: 0.5.0 planned it for a minute.
    fn balanced(ids: std::ops::Range<u32>) -> String {
        match ids.len() {
            1 => format!("case_id <> {}", ids.start),
            n => {
                let mid = ids.start + n as u32 / 2;
                format!(
                    "({} AND {})",
                    balanced(ids.start..mid),
                    balanced(mid..ids.end)
                )
            }
        }
    }
    let sql = format!("SELECT count(*) AS n FROM cases WHERE {}", balanced(0..600));
    let out = tethermc(&["query", &d, &sql]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(
        refusal(&out).starts_with("more than the 500 expression terms"),
        "{}",
        refusal(&out)
    );
    // As long as a query may be, and one byte more.
    let mut longest = chain(" OR ", 4000);
    longest.truncate(longest[..65536].rfind(" OR ").unwrap());
    let out = tethermc(&["query", &d, &longest]);
    assert!(
        refusal(&out).starts_with("expressions nested"),
        "{}",
        refusal(&out)
    );
    let too_long = format!("{longest}{}", " ".repeat(65537 - longest.len()));
    let out = tethermc(&["query", &d, &too_long]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        refusal(&out).starts_with("the query is 65537 bytes long, more than the 65536"),
        "{}",
        refusal(&out)
    );
    // The message quotes the start of such a query, not all of it.
    let stderr = text(&out.stderr);
    assert!(
        stderr.len() < 1000 && stderr.contains("... (65537 bytes in all)`"),
        "{} bytes: {}",
        stderr.len(),
        &stderr[..stderr.len().min(600)]
    );

    // Realistic queries pass: a 40-term chain, a 5000-value IN list, every column by name.
    let out = tethermc(&["query", &d, &chain(" AND ", 40), "--format", "csv"]);
    assert_eq!(text(&out.stdout), "n\n6\n", "{}", text(&out.stderr));
    let values: Vec<String> = (2..5002).map(|i| i.to_string()).collect();
    let sql = format!(
        "SELECT count(*) AS n FROM cases WHERE case_id IN ({})",
        values.join(", ")
    );
    let out = tethermc(&["query", &d, &sql, "--format", "csv"]);
    assert_eq!(text(&out.stdout), "n\n4\n", "{}", text(&out.stderr));
    let columns: Vec<String> = expected_columns()
        .iter()
        .map(|c| format!("\"{c}\""))
        .collect();
    let sql = format!("SELECT {} FROM cases", columns.join(", "));
    let out = tethermc(&["query", &d, &sql]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains(&format!("shape: (6, {})", columns.len())),
        "{}",
        text(&out.stdout)
    );
}

#[test]
fn statements_that_would_change_a_table_are_refused_as_read_only() {
    let dir = campaign_dir();
    let d = dir_arg(&dir);
    let before = std::fs::read(dir.path().join(CASES_FILE)).unwrap();
    for (sql, keyword) in [
        ("DROP TABLE cases", "DROP"),
        ("DELETE FROM cases WHERE failed", "DELETE"),
        ("TRUNCATE TABLE cases", "TRUNCATE"),
        ("INSERT INTO cases SELECT * FROM cases", "INSERT"),
        ("UPDATE cases SET wall_ms = 0", "UPDATE"),
        ("CREATE TABLE copy AS SELECT * FROM cases", "CREATE"),
        ("EXPLAIN DROP TABLE cases", "DROP"),
    ] {
        let out = tethermc(&["query", &d, sql]);
        assert_eq!(out.status.code(), Some(2), "{sql}: {}", text(&out.stderr));
        assert!(
            refusal(&out).starts_with(&format!(
                "{keyword} is refused: queries are read-only (SELECT, WITH ... SELECT"
            )),
            "{sql}: {}",
            refusal(&out)
        );
    }
    let out = tethermc(&["query", &d, "SELECT 1 AS a; SELECT 2 AS b"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        refusal(&out).starts_with("2 statements"),
        "{}",
        refusal(&out)
    );
    assert_eq!(std::fs::read(dir.path().join(CASES_FILE)).unwrap(), before);
    // What only reads still runs.
    for (sql, says) in [
        ("SHOW TABLES", "name\ncases\n"),
        ("EXPLAIN SELECT count(*) FROM cases", "Logical Plan\n"),
        (
            "WITH bad AS (SELECT case_id FROM cases WHERE failed) SELECT count(*) AS n FROM bad",
            "n\n3\n",
        ),
    ] {
        let out = tethermc(&["query", &d, sql, "--format", "csv"]);
        assert!(out.status.success(), "{sql}: {}", text(&out.stderr));
        assert!(text(&out.stdout).contains(says), "{}", text(&out.stdout));
    }
}

#[test]
fn a_query_out_of_time_stops_with_exit_1() {
    // 8000 cases: the 64 million pairs of a cross join take seconds.
    let dir = tempfile::tempdir().unwrap();
    let many: Vec<CaseRow> = (0..8000)
        .map(|i| CaseRow {
            case_id: i,
            ..rows()[(i % 6) as usize].clone()
        })
        .collect();
    let mut cases = CaseTableWriter::create(
        &dir.path().join(CASES_FILE),
        &input_names(),
        false,
        &metadata(),
    )
    .unwrap();
    cases.write(&many).unwrap();
    cases.finish().unwrap();
    let sql = "SELECT count(*) AS n FROM cases a CROSS JOIN cases b \
               WHERE a.wall_ms + b.wall_ms > 21.0";
    let out = tethermc(&["query", &dir_arg(&dir), sql, "--timeout-s", "0.5"]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    assert_eq!(
        text(&out.stderr),
        format!("error: SQL query `{sql}`: stopped after 0.5 s, its time budget\n")
    );
    assert!(out.stdout.is_empty());
    for bad in ["-1", "nan", "inf", "soon"] {
        let arg = format!("--timeout-s={bad}");
        let out = tethermc(&["query", &dir_arg(&dir), "SELECT 1", &arg]);
        assert_eq!(out.status.code(), Some(2), "{bad}");
        assert!(
            text(&out.stderr).contains(&format!(
                "'{bad}' is not a number of seconds (0 or more; 0 for no limit)"
            )),
            "{}",
            text(&out.stderr)
        );
    }
}

#[test]
fn the_readme_queries_run() {
    let dir = campaign_dir();
    for sql in [
        "SELECT name, probability, wilson_low, wilson_high FROM summary WHERE kind = 'flag'",
        "SELECT case_id, reel_speed_m_s, first_slack_s FROM cases WHERE flag_slack \
         ORDER BY first_slack_s",
        "SELECT case_id FROM cases WHERE residual_accel_peak_g > 1e-8",
        "SELECT min(wall_ms) AS lo, max(wall_ms) AS hi FROM cases",
        "SELECT quantile_cont(wall_ms, 0.95) AS p95 FROM cases",
        "SELECT count(*) FROM cases WHERE status = 'ok'",
        "SELECT c.case_id FROM cases c CROSS JOIN (SELECT p50 FROM summary \
         WHERE name = 'm1_kg') s WHERE c.m1_kg > s.p50",
        "SELECT case_id FROM cases ORDER BY wall_ms DESC LIMIT 3",
    ] {
        let out = tethermc(&["query", &dir_arg(&dir), sql, "--format", "csv"]);
        assert!(out.status.success(), "{sql}: {}", text(&out.stderr));
        assert!(text(&out.stdout).lines().count() > 1, "{sql}");
    }
}

#[test]
fn failures_lists_the_worst_first_with_standout_inputs_and_traces() {
    let dir = campaign_dir();
    let traces = dir.path().join("traces");
    std::fs::create_dir_all(&traces).unwrap();
    std::fs::write(traces.join("case-000003.mcap"), b"dummy").unwrap();
    let trace: PathBuf = traces.join("case-000003.mcap");

    let out = tethermc(&["failures", &dir_arg(&dir)]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert!(lines[0].starts_with("4 of 6 cases failed"), "{stdout}");
    // Error first, then 2 flags, then 1 flag with the larger rms, then the smaller one.
    let first_cells: Vec<&str> = lines[2..]
        .iter()
        .map(|l| l.split_whitespace().next().unwrap())
        .collect();
    assert_eq!(first_cells, ["3", "2", "5", "1"], "{stdout}");
    assert!(lines[2].contains("diverged") && lines[2].contains(&trace.display().to_string()));
    assert!(lines[3].contains("slack,libration"), "{stdout}");
    // Case 2's reel speed (2.0 against a mean of 0.77) stands out most.
    let z = {
        let v = [0.5, 0.6, 2.0, 0.55, 0.45, 0.5];
        let mean = v.iter().sum::<f64>() / 6.0;
        let std = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 5.0).sqrt();
        (2.0 - mean) / std
    };
    assert!(
        lines[3].contains(&format!("reel_speed_m_s=2.000 (z={z:+.1})")),
        "{stdout}"
    );

    let out = tethermc(&[
        "failures",
        &dir_arg(&dir),
        "--limit",
        "2",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let list = v.as_array().unwrap();
    assert_eq!(list.len(), 2);
    assert_eq!(list[0]["trace"], trace.display().to_string());
    // The case that did not run has no slack time (nor any metric), not zero; the others
    // each tether's, as in `cases`.
    for tether in ["slack_time_1_s", "slack_time_2_s"] {
        assert_eq!(list[0][tether], serde_json::Value::Null, "{}", list[0]);
        assert!(list[1][tether].is_f64(), "{}", list[1]);
    }
    assert_eq!(list[1]["case_id"], 2);
    assert_eq!(
        list[1]["flags"],
        serde_json::json!(["flag_slack", "flag_libration"])
    );
    assert_eq!(list[1]["trace"], serde_json::Value::Null);
    let top = &list[1]["inputs"][0];
    assert_eq!(top["name"], "reel_speed_m_s");
    assert!((top["z"].as_f64().unwrap() - z).abs() < 1e-12);
}

#[test]
fn columns_documents_every_column_of_the_written_tables() {
    let dir = campaign_dir();
    let out = tethermc(&["columns", "--json"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let docs: Vec<serde_json::Value> = serde_json::from_slice(&out.stdout).unwrap();
    let documented = |table: &str| -> Vec<String> {
        docs.iter()
            .filter(|d| d["table"] == table)
            .map(|d| d["name"].as_str().unwrap().to_string())
            .collect()
    };
    assert!(docs
        .iter()
        .all(|d| !d["meaning"].as_str().unwrap().is_empty()));
    let summary = read(&dir.path().join(SUMMARY_FILE));
    let names: Vec<String> = summary
        .get_column_names()
        .iter()
        .map(|n| n.to_string())
        .collect();
    assert_eq!(documented("summary"), names);
    // The cases table, its inputs standing for the placeholder.
    let cases = read(&dir.path().join(CASES_FILE));
    let mut names: Vec<String> = Vec::new();
    for n in cases.get_column_names() {
        let n = if INPUTS.contains(&n.as_str()) {
            "<input>"
        } else {
            n.as_str()
        };
        if names.last().map(String::as_str) != Some(n) {
            names.push(n.to_string());
        }
    }
    // A subset simulation's columns are documented too; this campaign has none.
    let documented_cases: Vec<_> = documented("cases")
        .into_iter()
        .filter(|n| !ChainStep::NAMES.contains(&n.as_str()))
        .collect();
    assert_eq!(documented_cases, names);
}
