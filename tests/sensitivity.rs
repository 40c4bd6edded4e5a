//! Sobol' sampling and `[sensitivity]` campaigns end to end through the real binary: inputs
//! read back from cases.parquet are the quantiles of the scrambled points, the same at 1 and
//! 2 threads and over 2 shards; the Saltelli design's layout; sensitivity.parquet against a
//! direct computation from cases.parquet; an input the runs do not read gets zero indices;
//! base rows with a rejected case are left out and counted; what the campaign file may say.

use polars::prelude::*;
use std::path::Path;
use tethermc::campaign::query;
use tethermc::campaign::sampling::{Sampler, SOBOL_SEED_SALT};
use tethermc::campaign::spec::{Campaign, MASS_ERROR_NAMES, SENSOR_BIAS_NAMES};
use tethermc::physics::params::Params;
use tethermc::report::campaign::SENSITIVITY_SQL;
use tethermc::report::number;
use tethermc::uq::sobol::{ScrambledSobol, MAX_DIMENSIONS};

/// Station-keeping, 3 varied inputs; `sigma_m` is read by the deployment only, so the runs
/// cannot depend on it.
fn campaign_text(sampling: &str, cases: u64, sensitivity: &str) -> String {
    format!(
        r#"name = "sens"
scenario = "stationkeeping"
cases = {cases}
seed = 7
duration_s = 3000
sampling = "{sampling}"
[dispersions]
m1_kg = {{ dist = "normal", sd = 0.01, relative = true }}
ea_n = {{ dist = "uniform", low = 0.9, high = 1.1, relative = true }}
sigma_m = {{ dist = "uniform", low = 0.5, high = 1.5, relative = true }}
theta_i_deg = {{ dist = "fixed", value = 0.5 }}
[traces]
failed_max = 0
worst = 0
nominal = false
{sensitivity}"#
    )
}

const SENSITIVITY: &str = "[sensitivity]\nmetrics = [\"residual_accel_rms_g\", \
                           \"tension_max_1_n\"]\nbase_samples = 16\n";

fn tethermc(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_tethermc"))
        .args(args)
        .output()
        .unwrap()
}

/// `tethermc run` of `text` into `dir/out` with `extra` options; its stdout and stderr.
fn run(dir: &Path, text: &str, extra: &[&str]) -> (String, String) {
    let file = dir.join("c.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    let mut args = vec![
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    let o = tethermc(&args);
    let (stdout, stderr) = (
        String::from_utf8_lossy(&o.stdout).to_string(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    );
    assert!(o.status.code().is_some_and(|c| c <= 1), "{stderr}");
    (stdout, stderr)
}

fn f64s(df: &DataFrame, name: &str) -> Vec<Option<f64>> {
    let c = df.column(name).unwrap().cast(&DataType::Float64).unwrap();
    c.f64().unwrap().iter().collect()
}

fn rows(dir: &Path, sql: &str) -> DataFrame {
    query(&dir.join("out"), sql).unwrap()
}

#[test]
fn sobol_inputs_are_the_quantiles_of_the_scrambled_points_at_any_thread_count() {
    let text = campaign_text("sobol", 32, "");
    let c = Campaign::parse(&text, "c.toml").unwrap();
    let (one, two) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    run(one.path(), &text, &["--threads", "1", "--quiet"]);
    run(two.path(), &text, &["--threads", "2", "--quiet"]);
    let sql = "SELECT * EXCLUDE (wall_ms) FROM cases ORDER BY case_id";
    let df = rows(one.path(), sql);
    assert!(df.equals_missing(&rows(two.path(), sql)));
    // By hand: input k of case i is the quantile of coordinate k of scrambled point i, times
    // the nominal for a relative dispersion.
    let points = ScrambledSobol::new(4, c.seed ^ SOBOL_SEED_SALT).unwrap();
    for (k, d) in c.dispersions.iter().enumerate() {
        let nominal = if d.relative {
            c.base.get(&d.name).unwrap()
        } else {
            1.0
        };
        let column = f64s(&df, &d.name);
        for (i, x) in column.iter().enumerate() {
            let u = points.point(i as u32)[k];
            assert_eq!(
                *x,
                Some(nominal * d.dist.quantile(u)),
                "case {i}, {}",
                d.name
            );
        }
        // 32 points of a (0, 5, s)-net: one in each 1/32 of each varied input's range.
        if d.name == "ea_n" {
            let mut strata: Vec<usize> = column
                .iter()
                .map(|x| ((x.unwrap() / nominal - 0.9) / 0.2 * 32.0) as usize)
                .collect();
            strata.sort();
            assert_eq!(strata, (0..32).collect::<Vec<_>>());
        }
    }
}

/// The direction numbers hold any campaign's Sobol' points: a Saltelli design over every
/// parameter, sensor bias and mass estimate error needs 2 dimensions each.
#[test]
fn the_direction_numbers_cover_every_campaign() {
    let inputs = Params::table().len() + SENSOR_BIAS_NAMES.len() + MASS_ERROR_NAMES.len();
    assert!(2 * inputs <= MAX_DIMENSIONS, "{inputs} inputs");
}

#[test]
fn a_saltelli_run_takes_one_input_from_b_and_the_rest_from_a() {
    let c = Campaign::parse(&campaign_text("sobol", 80, SENSITIVITY), "c.toml").unwrap();
    assert_eq!(c.sensitivity_inputs(), ["ea_n", "m1_kg", "sigma_m"]);
    let s = Sampler::new(&c);
    let at = |name: &str| c.input_names().iter().position(|n| n == name).unwrap();
    for row in [0, 5, 15] {
        let case = |k: u64| s.case(row * 5 + k).unwrap();
        let (a, b) = (case(0), case(1));
        assert!((a.noise_id, b.noise_id) == (row, row));
        for (i, name) in ["ea_n", "m1_kg", "sigma_m"].iter().enumerate() {
            let ab = case(2 + i as u64);
            for other in ["ea_n", "m1_kg", "sigma_m"] {
                let from = if other == *name { &b } else { &a };
                assert_eq!(
                    ab.values[at(other)],
                    from.values[at(other)],
                    "{name}, {other}"
                );
            }
            assert_eq!(ab.values[at("theta_i_deg")], 0.5);
        }
        assert!(a.values[at("ea_n")] != b.values[at("ea_n")]);
    }
    assert!(s.case(80).is_err());
}

/// The indices of `metric` computed here from cases.parquet: (S_i, ST_i) per input, with
/// S_i = mean((f_B - m)(f_ABi - f_A)) / V.
fn direct(cases: &DataFrame, metric: &str, d: usize) -> Vec<(f64, f64)> {
    let y: Vec<f64> = f64s(cases, metric)
        .into_iter()
        .map(Option::unwrap)
        .collect();
    let rows: Vec<&[f64]> = y.chunks(d + 2).collect();
    let n = rows.len() as f64;
    let ab: Vec<f64> = rows.iter().flat_map(|r| [r[0], r[1]]).collect();
    let mean = ab.iter().sum::<f64>() / ab.len() as f64;
    let v = ab.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / ab.len() as f64;
    (0..d)
        .map(|i| {
            let s: f64 = rows.iter().map(|r| (r[1] - mean) * (r[2 + i] - r[0])).sum();
            let st: f64 = rows.iter().map(|r| (r[0] - r[2 + i]).powi(2)).sum();
            (s / n / v, st / n / (2.0 * v))
        })
        .collect()
}

#[test]
fn the_sensitivity_table_matches_a_direct_computation_and_an_unread_input_gets_zero() {
    let tmp = tempfile::tempdir().unwrap();
    let (stdout, _) = run(tmp.path(), &campaign_text("sobol", 80, SENSITIVITY), &[]);
    assert!(
        stdout.contains("16 base rows x (3 inputs + 2) = 80 cases"),
        "{stdout}"
    );
    assert!(stdout.contains("Sobol' indices of tension_max_1_n (16 base rows)"));
    let cases = rows(tmp.path(), "SELECT * FROM cases ORDER BY case_id");
    let table = rows(tmp.path(), "SELECT * FROM sensitivity");
    assert_eq!(table.height(), 6);
    let (first, total) = (f64s(&table, "first_order"), f64s(&table, "total"));
    let (low, high) = (f64s(&table, "total_low"), f64s(&table, "total_high"));
    for (m, metric) in ["residual_accel_rms_g", "tension_max_1_n"]
        .iter()
        .enumerate()
    {
        for (i, (s, st)) in direct(&cases, metric, 3).into_iter().enumerate() {
            let r = 3 * m + i;
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
            assert!(
                close(first[r].unwrap(), s),
                "{metric} {i}: {first:?} vs {s}"
            );
            assert!(
                close(total[r].unwrap(), st),
                "{metric} {i}: {total:?} vs {st}"
            );
            assert!(low[r].unwrap() <= high[r].unwrap());
        }
        // sigma_m, third: the station-keeping runs never read it.
        let r = 3 * m + 2;
        assert_eq!((first[r], total[r]), (Some(0.0), Some(0.0)));
        assert_eq!((low[r], high[r]), (Some(0.0), Some(0.0)));
        // m1_kg matters to both.
        assert!(total[3 * m + 1].unwrap() > 0.1, "{total:?}");
    }
    // In the manifest, like the other tables.
    let manifest = std::fs::read_to_string(tmp.path().join("out/manifest.json")).unwrap();
    assert!(manifest.contains("\"sensitivity.parquet\""), "{manifest}");
    report_shows_the_table(&tmp.path().join("out"));
}

/// `tethermc report DIR` has a section whose table is the query's, row for row, as the
/// report formats numbers.
fn report_shows_the_table(dir: &Path) {
    let o = tethermc(&["report", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(html.contains("id=\"sensitivity\""));
    // The page's text, tags and runs of blanks as one space.
    let mut text = String::new();
    let mut in_tag = false;
    for ch in html.chars() {
        match ch {
            '<' => in_tag = true,
            '>' => {
                in_tag = false;
                text.push(' ');
            }
            _ if !in_tag => text.push(ch),
            _ => {}
        }
    }
    let text = text.split_whitespace().collect::<Vec<_>>().join(" ");
    let df = query(dir, SENSITIVITY_SQL).unwrap();
    assert_eq!(df.height(), 6);
    for i in 0..df.height() {
        let cells: Vec<String> = df
            .columns()
            .iter()
            .map(|c| match c.get(i).unwrap() {
                AnyValue::Float64(x) => number(x),
                AnyValue::String(s) => s.to_string(),
                other => other.to_string(),
            })
            .collect();
        let row = cells.join(" ");
        assert!(text.contains(&row), "row {i} not on the page: {row}");
    }
}

/// With sensor noise, an input the runs do not read still gets exactly zero: the runs of a
/// base row share their noise (with a stream per run, f_A - f_AB would be noise).
#[test]
fn the_runs_of_a_base_row_share_their_noise() {
    let noise = "[sensor]\nrate_hz = 0.5\ntheta_sd_deg = 0.01\neps_sd_m = 0.002\n";
    let text = campaign_text("sobol", 40, &SENSITIVITY.replace("16", "8"))
        .replace("[traces]", &format!("{noise}[traces]"));
    let tmp = tempfile::tempdir().unwrap();
    run(tmp.path(), &text, &["--quiet"]);
    let table = rows(
        tmp.path(),
        "SELECT input, first_order, total FROM sensitivity ORDER BY metric, input",
    );
    let (first, total) = (f64s(&table, "first_order"), f64s(&table, "total"));
    for m in 0..2 {
        // ea_n, m1_kg, sigma_m by name: sigma_m third.
        assert_eq!((first[3 * m + 2], total[3 * m + 2]), (Some(0.0), Some(0.0)));
        assert!(total[3 * m + 1].unwrap() > 0.0);
    }
}

#[test]
fn two_shards_merged_give_the_single_run_s_sensitivity_table() {
    let text = campaign_text("sobol", 80, SENSITIVITY);
    let (whole, sharded) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    run(whole.path(), &text, &["--quiet"]);
    for shard in ["0/2", "1/2"] {
        run(sharded.path(), &text, &["--shard", shard, "--quiet"]);
    }
    assert!(!sharded
        .path()
        .join("out/shards/0-of-2/sensitivity.parquet")
        .exists());
    let merged = sharded.path().join("out");
    // Before the merge the report says the indices are still to come.
    let o = tethermc(&["report", merged.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(merged.join("report.html")).unwrap();
    assert!(html.contains("there is no sensitivity.parquet yet"));
    let o = tethermc(&["merge", merged.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        said.contains("Sobol' indices of tension_max_1_n (16 base rows):"),
        "{said}"
    );
    let sql = "SELECT * FROM sensitivity";
    assert!(rows(whole.path(), sql).equals_missing(&rows(sharded.path(), sql)));
}

#[test]
fn cases_fewer_than_the_design_use_the_base_rows_all_run() {
    let tmp = tempfile::tempdir().unwrap();
    let text = campaign_text("sobol", 80, SENSITIVITY);
    let (stdout, stderr) = run(tmp.path(), &text, &["--cases", "12"]);
    assert!(
        stdout.contains("= 80 cases, of which the first 12 run"),
        "{stdout}"
    );
    assert!(!stderr.contains("without a value"), "{stderr}");
    let table = rows(
        tmp.path(),
        "SELECT DISTINCT complete_rows, incomplete_rows FROM sensitivity",
    );
    let got = |name: &str| table.column(name).unwrap().u64().unwrap().get(0).unwrap();
    assert_eq!(
        (table.height(), got("complete_rows"), got("incomplete_rows")),
        (1, 2, 0)
    );
    // The cases are the whole run's first 12.
    let whole = tempfile::tempdir().unwrap();
    run(whole.path(), &text, &["--quiet"]);
    let sql = "SELECT * EXCLUDE (wall_ms) FROM cases WHERE case_id < 12 ORDER BY case_id";
    assert!(rows(tmp.path(), sql).equals_missing(&rows(whole.path(), sql)));
}

#[test]
fn base_rows_with_a_rejected_case_are_counted_and_left_out() {
    // Monte Carlo base rows (any count); m1_kg factors below 0 are rejected (a mass <= 0).
    let text = campaign_text("monte_carlo", 50, SENSITIVITY)
        .replace("base_samples = 16", "base_samples = 10")
        .replace(
            "{ dist = \"normal\", sd = 0.01, relative = true }",
            "{ dist = \"uniform\", low = -0.3, high = 1.5, relative = true }",
        );
    let tmp = tempfile::tempdir().unwrap();
    let (_, stderr) = run(tmp.path(), &text, &[]);
    let cases = rows(
        tmp.path(),
        "SELECT case_id, status FROM cases ORDER BY case_id",
    );
    let ids: Vec<u64> = cases
        .column("case_id")
        .unwrap()
        .u64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    let status = cases.column("status").unwrap().str().unwrap().clone();
    let mut bad_rows: Vec<u64> = ids
        .iter()
        .zip(status.iter())
        .filter(|(_, s)| *s != Some("ok"))
        .map(|(id, _)| id / 5)
        .collect();
    bad_rows.dedup();
    assert!(!bad_rows.is_empty() && bad_rows.len() < 9, "{bad_rows:?}");
    let table = rows(
        tmp.path(),
        "SELECT DISTINCT complete_rows, incomplete_rows FROM sensitivity",
    );
    assert_eq!(table.height(), 1);
    let got = |name: &str| table.column(name).unwrap().u64().unwrap().get(0).unwrap();
    assert_eq!(got("incomplete_rows"), bad_rows.len() as u64);
    assert_eq!(got("complete_rows"), 10 - bad_rows.len() as u64);
    let warning = format!(
        "{} of 10 base rows have a case without a value",
        bad_rows.len()
    );
    assert!(stderr.contains(&warning), "{stderr}");
}

/// The error of the test campaign with `sampling`, `cases` and `[sensitivity]` edited
/// (`from` replaced by `to`).
fn problem(sampling: &str, cases: u64, from: &str, to: &str) -> String {
    let text = campaign_text(sampling, cases, &SENSITIVITY.replace(from, to));
    Campaign::parse(&text, "c.toml").unwrap_err().to_string()
}

#[test]
fn the_campaign_file_says_what_a_design_needs() {
    let metrics = "[\"residual_accel_rms_g\", \"tension_max_1_n\"]";
    for (sampling, cases, from, to, expected) in [
        (
            "sobol",
            81,
            "",
            "",
            "c.toml:3:9: cases: with [sensitivity], cases must be at most \
          base_samples x (d + 2) = 16 x 5 = 80 (the whole design) for the d = 3 varied inputs \
          (ea_n, m1_kg, sigma_m), got 81",
        ),
        (
            "sobol",
            60,
            "16",
            "12",
            "base_samples must be a power of two with sampling = \
          \"sobol\" (the base rows are balanced only in sets of 2^m), got 12; 8 or 16 would do",
        ),
        (
            "latin_hypercube",
            80,
            "",
            "",
            "sampling: a [sensitivity] section takes sampling = \
          \"sobol\"",
        ),
        (
            "sobol",
            80,
            "tension_max_1_n",
            "tension_max_n",
            "metrics: tension_max_n is not a \
          numeric column of cases; one of: ",
        ),
        (
            "sobol",
            80,
            "tension_max_1_n",
            "residual_accel_rms_g",
            "residual_accel_rms_g is \
          named twice",
        ),
        ("sobol", 80, metrics, "[]", "metrics must name at least one"),
        (
            "sobol",
            80,
            "base_samples",
            "extra = 1\nbase_samples",
            "unknown field",
        ),
    ] {
        let e = problem(sampling, cases, from, to);
        assert!(e.contains(expected), "{sampling}, {to}: {e}");
    }
    // 32-bit points: at most 2^32 cases.
    let text = campaign_text("sobol", (1 << 32) + 1, "");
    let e = Campaign::parse(&text, "c.toml").unwrap_err().to_string();
    assert!(
        e.contains("cases: sobol supports at most 2^32 = 4294967296 cases, got 4294967297"),
        "{e}"
    );
    assert!(Campaign::parse(&campaign_text("sobol", 1 << 32, ""), "c.toml").is_ok());
    // Monte Carlo base rows need no power of two.
    let text = campaign_text("monte_carlo", 60, &SENSITIVITY.replace("16", "12"));
    assert!(Campaign::parse(&text, "c.toml").is_ok());
}

#[test]
fn sobol_cases_other_than_a_power_of_two_are_warned_of() {
    let c = Campaign::parse(&campaign_text("sobol", 24, ""), "c.toml").unwrap();
    let w = c.warnings().join("\n");
    assert!(w.contains("cases: 24 Sobol' points are not a power of two: the points are balanced (each input's quantiles evenly covered) only in sets of 2^m; 16 or 32 would be"), "{w}");
    for (sampling, cases) in [("sobol", 32), ("monte_carlo", 24)] {
        let c = Campaign::parse(&campaign_text(sampling, cases, ""), "c.toml").unwrap();
        assert!(
            !c.warnings().join("\n").contains("power of two"),
            "{sampling}"
        );
    }
    // A Saltelli design's N (d + 2) cases are fine: the base rows are 2^m.
    // (sigma_m, which station-keeping does not read, has its own warning.)
    let on_cases = |c: &Campaign| -> Vec<String> {
        c.warnings()
            .into_iter()
            .filter(|w| w.starts_with("cases:"))
            .collect()
    };
    let c = Campaign::parse(&campaign_text("sobol", 80, SENSITIVITY), "c.toml").unwrap();
    assert_eq!(on_cases(&c), Vec::<String>::new());
    // Part of one is warned of.
    let c = Campaign::parse(&campaign_text("sobol", 52, SENSITIVITY), "c.toml").unwrap();
    assert_eq!(on_cases(&c), ["cases: 52 of the Saltelli design's 80 runs: the indices use only the 10 base rows whose 5 runs are all among them; cases = 80 runs the whole design"]);
}

#[test]
fn a_sensitivity_campaign_reads_back_from_its_resolved_toml() {
    let c = Campaign::parse(&campaign_text("sobol", 80, SENSITIVITY), "c.toml").unwrap();
    let toml = c.to_toml();
    assert!(toml.contains("\n[sensitivity]\nmetrics = [\"residual_accel_rms_g\", \"tension_max_1_n\"]\nbase_samples = 16\n"), "{toml}");
    assert_eq!(Campaign::parse(&toml, "resolved.toml").unwrap(), c);
    let plain = Campaign::parse(&campaign_text("sobol", 80, ""), "c.toml").unwrap();
    assert!(!plain.to_toml().contains("sensitivity"));
    assert_ne!(plain.hash(), c.hash());
    // --cases runs the design's first runs, at most all of them.
    let e = c.clone().with_cases(81).unwrap_err();
    assert!(
        e.contains("at most base_samples x (d + 2) = 16 x 5 = 80"),
        "{e}"
    );
    assert_eq!(c.clone().with_cases(80).unwrap(), c);
    let part = c.clone().with_cases(12).unwrap();
    assert_eq!(
        (part.complete_base_rows(), c.complete_base_rows()),
        (Some(2), Some(16))
    );
    assert_eq!(
        Campaign::parse(&part.to_toml(), "resolved.toml").unwrap(),
        part
    );
}
