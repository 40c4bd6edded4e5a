//! The shipped campaigns give the tables they gave before the code was reorganised: a digest of
//! every value of `cases`, `summary` and `series` (all columns but `wall_ms`) of 40 cases of
//! each, pinned to what tethermc 0.5.0 (commit 7c9af54) wrote.
//!
//! The pinned digests were computed from run directories that the 0.5.0 binary wrote, with
//! [`table_digest`] as it stands here. A change that moves one value by one bit, reorders rows
//! or columns, renames a column or changes a type changes the digest. A deliberate change of
//! results updates them, and says so in its commit.

use polars::prelude::*;
use std::path::Path;
use std::process::Command;
use tethermc::campaign::margins::Margins;
use tethermc::campaign::query;
use tethermc::physics::metrics::Metrics;
use tethermc::physics::microg::Bands;

/// The digest of each shipped campaign's tables at `--cases 40`, from tethermc 0.5.0, but the
/// quickstart's: issue 21 turned its crawler's trim on and dispersed the accelerometer's bias,
/// a deliberate change of its results (digest from the commit that did it). Issue 22 located
/// the extremes inside the steps: `tension_min_*`/`tension_max_*` and
/// `max_theta_after_transition_deg` (and their summary rows) moved, every other value stayed
/// (digests from the commit that did it). These are the digests under 0.5.0's integration
/// (`tolerance_scale = "start"`, `method = "dop853"`), which must still reproduce them bit for
/// bit; [`PINNED_CURRENT`] holds the default's.
const PINNED: [(&str, &str); 3] = [
    (
        "quickstart",
        "e52da1f2f2d8303b5bf2788a049ccecb03dfca7f7050f614f848f86032a0d104",
    ),
    (
        "slack-hunt",
        "79bb4362fc3eefd8d4b2aed0659ba936a332a4e0bd59bee4d5bf03dc52b6e5c6",
    ),
    (
        "stationkeeping-noise",
        "4c7e5b487afcd9753f41d3d1149dbfdaddd8d9a54839f2487c0484f70efe7f29",
    ),
];

/// The same digests under the default integration (issue 23: the velocities' tolerances follow
/// the shortest commanded length, DOPRI5 between a noisy sensor's samples), from the commit that
/// made it the default. By how much the figures moved against the reference (DOP853 at rtol
/// 1e-12) is what `scripts/integrator-accuracy.py` reports.
const PINNED_CURRENT: [(&str, &str); 3] = [
    (
        "quickstart",
        "eeeb0ee17d2fd262229c488ea241c04bcb86b58fecf54a2d9df3e6479432af8b",
    ),
    (
        "slack-hunt",
        "32783254cfa71c99ce4ea640981f1543e4c8f04140507d94dbfb660910d2af00",
    ),
    (
        "stationkeeping-noise",
        "be8587cdf5b5a7952e71a3be0c3e8e7b58a534bacb67c048c30cb836c6091c7b",
    ),
];

/// Feeds one column into `hasher`: its name, its type and every value (its bits; nulls as a
/// marker of their own).
fn hash_column(hasher: &mut blake3::Hasher, column: &Column) -> PolarsResult<()> {
    hasher.update(column.name().as_bytes());
    hasher.update(column.dtype().to_string().as_bytes());
    let mut value = |bytes: Option<&[u8]>| {
        match bytes {
            Some(b) => hasher
                .update(&[1])
                .update(&(b.len() as u64).to_le_bytes())
                .update(b),
            None => hasher.update(&[0]),
        };
    };
    let series = column.as_materialized_series();
    match column.dtype() {
        DataType::Float64 => series.f64()?.iter().for_each(|v| {
            value(
                v.map(|x| x.to_bits().to_le_bytes())
                    .as_ref()
                    .map(|b| &b[..]),
            )
        }),
        DataType::Float32 => series.f32()?.iter().for_each(|v| {
            value(
                v.map(|x| x.to_bits().to_le_bytes())
                    .as_ref()
                    .map(|b| &b[..]),
            )
        }),
        DataType::UInt64 => series
            .u64()?
            .iter()
            .for_each(|v| value(v.map(u64::to_le_bytes).as_ref().map(|b| &b[..]))),
        DataType::Boolean => series
            .bool()?
            .iter()
            .for_each(|v| value(v.map(|b| [b as u8]).as_ref().map(|b| &b[..]))),
        DataType::String => series
            .str()?
            .iter()
            .for_each(|v| value(v.map(str::as_bytes))),
        other => panic!("column {} of type {other} is not digested", column.name()),
    }
    Ok(())
}

/// The columns added since 0.5.0, issue 20's micro-g bands, issue 21's crawler metrics and
/// flags, issue 22's least stretches, slack and settling figures and margins: the digest
/// leaves out their columns of `cases` and their rows of `summary`, so that every value 0.5.0
/// wrote stays pinned.
fn added_since_0_5_0() -> Vec<&'static str> {
    let issue_22 = [
        "stretch_min_1_m",
        "stretch_min_2_m",
        "max_slack_after_grace_s",
        "unsettled_since_s",
    ];
    let crawler = Metrics::NAMES
        .into_iter()
        .filter(|n| ["crawl_", "g_", "trim_"].iter().any(|p| n.starts_with(p)));
    let crawler_flags = ["flag_g_target", "flag_crawl_slack", "flag_trim"];
    let bands = Bands::EMPTY.columns().map(|(name, _)| name);
    bands
        .into_iter()
        .chain(crawler)
        .chain(crawler_flags)
        .chain(issue_22)
        .chain(Margins::NAMES)
        .collect()
}

/// The digest of the tables of the run directory `dir`, `wall_ms` and [`added_since_0_5_0`]
/// left out.
fn table_digest(dir: &Path) -> String {
    let mut hasher = blake3::Hasher::new();
    let added_columns = added_since_0_5_0();
    let added: Vec<String> = added_columns.iter().map(|n| format!("'{n}'")).collect();
    let added = added.join(", ");
    for (table, order) in [
        ("cases", "case_id"),
        ("summary", "kind, name"),
        ("series", "case_id, t_s"),
    ] {
        let only_old = match table {
            "summary" => format!("WHERE name NOT IN ({added})"),
            _ => String::new(),
        };
        let sql = format!("SELECT * FROM {table} {only_old} ORDER BY {order}");
        let df = query(dir, &sql).unwrap();
        let df = df.drop("wall_ms").unwrap_or(df);
        let df = df.drop_many(added_columns.iter().copied());
        hasher.update(table.as_bytes());
        hasher.update(&(df.height() as u64).to_le_bytes());
        for column in df.columns() {
            hash_column(&mut hasher, column).unwrap();
        }
    }
    hasher.finalize().to_hex().to_string()
}

/// Runs 40 cases of the shipped campaign `name`, with `appended` added to its file, in `dir`.
fn run_40_cases(name: &str, appended: &str, dir: &Path) {
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("campaigns/{name}.toml"));
    let text = std::fs::read_to_string(shipped).unwrap();
    let campaign = dir.with_extension("toml");
    std::fs::write(&campaign, text + appended).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_tethermc"))
        .arg("run")
        .arg(&campaign)
        .args(["--cases", "40", "--quiet", "--out"])
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.code().is_some_and(|c| c <= 1),
        "{name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn regress_shipped_campaigns_give_the_tables_of_0_5_0() {
    let tmp = tempfile::tempdir().unwrap();
    let start = "\n[integrator]\ntolerance_scale = \"start\"\nmethod = \"dop853\"\n";
    for (name, pinned) in PINNED {
        let dir = tmp.path().join(format!("{name}-start"));
        run_40_cases(name, start, &dir);
        assert_eq!(table_digest(&dir), pinned, "{name}: the tables changed");
    }
}

#[test]
fn regress_shipped_campaigns_give_their_tables_under_the_default_tolerances() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, pinned) in PINNED_CURRENT {
        let dir = tmp.path().join(name);
        run_40_cases(name, "", &dir);
        assert_eq!(table_digest(&dir), pinned, "{name}: the tables changed");
    }
}
