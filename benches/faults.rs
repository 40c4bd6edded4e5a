//! The cost of surviving faults: the deployment-dispersion campaign run with its part files
//! (one written at the end, the default checkpoints, large parts) and as 4 shards run
//! one after another and merged, each against a plain run (one streaming pass into the final
//! files, as before part files existed; median of 3 runs, traces off, so that only the
//! mechanism is measured); then the peak memory of the `tethermc run` process for
//! station-keeping campaigns of 1,000-s cases at growing case counts. Prints figures; asserts
//! nothing about time.
//!
//! `cargo bench --bench faults [-- CASES [MEMORY_CASES...]]` (defaults: 10,000; 10,000 and
//! 100,000). `cargo test --bench faults -- CASES ...` runs it in the debug profile.

use rayon::prelude::*;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::sync_channel;
use std::time::Instant;
use tethermc::campaign::merge;
use tethermc::campaign::runner::{
    run_campaign, run_case, CaseWatch, RunSettings, CHUNK_CASES, PART_MAX_CASES, PART_MAX_S,
    WRITER_QUEUE_CHUNKS,
};
use tethermc::campaign::sampling::Sampler;
use tethermc::campaign::shard::Shard;
use tethermc::campaign::spec::Campaign;
use tethermc::campaign::store::parquet::{CaseTableWriter, FileRole, FrameWriter};
use tethermc::campaign::store::schema::{series_schema, SeriesColumns};
use tethermc::campaign::store::summary::write_summary;
use tethermc::campaign::CaseRow;
use tethermc::physics::recorder::{MemoryRecorder, Sample};

const REPEATS: usize = 3;
const SHARDS: u64 = 4;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// A labelled way of running the campaign into a directory.
type Run<'a> = (String, Box<dyn Fn(&Path) + 'a>);

/// Median wall time of `REPEATS` runs of each of `runs` (each in a fresh directory), taken in
/// rounds (every run once, then again) so that a drift in the machine's speed reaches them all.
fn timed(dir: &Path, runs: &[Run]) -> Vec<f64> {
    let mut walls = vec![Vec::new(); runs.len()];
    for round in 0..REPEATS {
        for (i, (_, once)) in runs.iter().enumerate() {
            let out = dir.join(format!("run{i}-{round}"));
            let t = Instant::now();
            once(&out);
            walls[i].push(t.elapsed().as_secs_f64());
            std::fs::remove_dir_all(&out).expect("cleans up");
        }
    }
    walls.into_iter().map(median).collect()
}

fn overheads(cases: u64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns/deployment-dispersion.toml");
    let mut c = Campaign::load(&path).expect("shipped campaign loads");
    c.cases = cases;
    c.traces.nominal = false;
    c.traces.failed_max = 0;
    c.traces.worst = 0;
    let tmp = tempfile::tempdir().expect("temp dir");
    let parts = |max_cases: usize, max_s: f64| {
        let c = &c;
        move |out: &Path| {
            let settings = RunSettings {
                threads: 2,
                part_max_cases: max_cases,
                part_max_s: max_s,
                ..RunSettings::new(out)
            };
            run_campaign(c, &settings).expect("campaign runs");
        }
    };
    // The baseline: a plain run as tethermc made them before part files, one pass that
    // streams each chunk's rows and series to the final files, then the summary.
    let sampler = Sampler::new(&c);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("pool");
    let sharded = |out: &Path| {
        for index in 0..SHARDS {
            let settings = RunSettings {
                threads: 2,
                shard: Some(Shard {
                    index,
                    count: SHARDS,
                }),
                ..RunSettings::new(out)
            };
            run_campaign(&c, &settings).expect("shard runs");
        }
        merge(out, 2).expect("shards merge");
    };
    let runs: Vec<Run> = vec![
        (
            "plain: one streaming pass, no parts".to_string(),
            Box::new(|out: &Path| plain_run(&c, &sampler, &pool, out)),
        ),
        (
            "one part, written at the end".to_string(),
            Box::new(parts(usize::MAX, f64::INFINITY)),
        ),
        (
            format!("parts of {PART_MAX_CASES} cases / {PART_MAX_S} s (default)"),
            Box::new(parts(PART_MAX_CASES, PART_MAX_S)),
        ),
        (
            "parts of 4096 cases".to_string(),
            Box::new(parts(4096, f64::INFINITY)),
        ),
        (
            format!("{SHARDS} shards in turn + merge"),
            Box::new(sharded),
        ),
    ];
    let walls = timed(tmp.path(), &runs);
    println!(
        "{cases} deployment cases of 20,000 s, 2 threads, median of {REPEATS} rounds of all runs"
    );
    println!(
        "{:<40} {:>9} {:>10} {:>11}",
        "run", "wall_s", "cases/s", "overhead_%"
    );
    let plain = walls[0];
    for (i, ((label, _), wall)) in runs.iter().zip(walls).enumerate() {
        let overhead = if i == 0 {
            "-".to_string()
        } else {
            format!("{:.2}", 100.0 * (wall / plain - 1.0))
        };
        println!(
            "{:<40} {:>9.3} {:>10.0} {:>11}",
            label,
            wall,
            cases as f64 / wall,
            overhead
        );
    }
}

/// One pass without checkpoints: chunks of cases simulated on `pool` while a writer thread
/// streams the previous chunk to `cases.parquet` and `series.parquet`; then the summary.
fn plain_run(c: &Campaign, sampler: &Sampler, pool: &rayon::ThreadPool, out: &Path) {
    std::fs::create_dir_all(out).expect("dir");
    let cases_path = out.join("cases.parquet");
    let mut cases =
        CaseTableWriter::create(&cases_path, &c.input_names(), c.chained(), &[]).expect("cases");
    let schema = series_schema().expect("series schema");
    let mut series =
        FrameWriter::create(&out.join("series.parquet"), &schema, &[], FileRole::Table)
            .expect("series");
    let never = AtomicBool::new(false);
    let (send, receive) = sync_channel::<(Vec<CaseRow>, SeriesColumns)>(WRITER_QUEUE_CHUNKS);
    std::thread::scope(|scope| {
        scope.spawn(move || {
            for (rows, mut columns) in receive {
                cases.write(&rows).expect("writes cases");
                series
                    .write(&columns.take_frame().expect("frame"))
                    .expect("writes series");
            }
            cases.finish().expect("closes cases");
            series.finish().expect("closes series");
        });
        for start in (0..c.cases).step_by(CHUNK_CASES as usize) {
            let ids = start..(start + CHUNK_CASES).min(c.cases);
            let runs: Vec<(CaseRow, Vec<Sample>)> = pool.install(|| {
                ids.into_par_iter()
                    .map(|id| {
                        let watch = CaseWatch::start(c.max_case_wall_s, &never);
                        let mut rec = MemoryRecorder::every(c.traces.series_interval_s);
                        let row = run_case(c, sampler, id, &mut rec, &watch).row;
                        (row, rec.samples)
                    })
                    .collect()
            });
            let mut columns = SeriesColumns::default();
            for (row, history) in &runs {
                columns.push(row.case_id, history);
            }
            let rows = runs.into_iter().map(|(row, _)| row).collect();
            send.send((rows, columns)).expect("writer takes the chunk");
        }
        drop(send);
    });
    write_summary(&cases_path, &out.join("summary.parquet"), &[]).expect("summary");
}

/// Runs `tethermc run` on `cases` station-keeping cases of 1,000 s in a child process and
/// returns (wall seconds, peak resident memory in MiB as the run's manifest records it: the
/// child's own high-water mark, which a parent's rusage would inflate with its own pages).
fn peak_memory(cases: u64, dir: &Path) -> (f64, f64) {
    let file = dir.join(format!("memory-{cases}.toml"));
    let text = format!(
        "name = \"memory\"\nscenario = \"stationkeeping\"\ncases = {cases}\nseed = 9\n\
         duration_s = 1000\n[set]\naccel_window_s = 500\n[dispersions]\n\
         m1_kg = {{ dist = \"normal\", sd = 0.01, relative = true }}\n\
         ea_n = {{ dist = \"uniform\", low = 0.9, high = 1.1, relative = true }}\n\
         [traces]\nnominal = false\nfailed_max = 0\nworst = 0\n"
    );
    std::fs::write(&file, text).expect("writes the campaign");
    let out = dir.join(format!("memory-{cases}"));
    let t = Instant::now();
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_tethermc"))
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .status()
        .expect("tethermc starts");
    let wall = t.elapsed().as_secs_f64();
    assert!(status.success(), "the memory campaign ran");
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("manifest.json")).expect("manifest"))
            .expect("manifest is JSON");
    let mib = manifest["peak_rss_mib"].as_f64().unwrap_or(f64::NAN);
    (wall, mib)
}

fn main() {
    let numbers: Vec<u64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let cases = numbers.first().copied().unwrap_or(10_000);
    let memory_cases = if numbers.len() > 1 {
        numbers[1..].to_vec()
    } else {
        vec![10_000, 100_000]
    };
    overheads(cases);
    let tmp = tempfile::tempdir().expect("temp dir");
    println!("\nstation-keeping cases of 1,000 s, `tethermc run` as a child process");
    println!(
        "{:>9} {:>9} {:>10} {:>13}",
        "cases", "wall_s", "cases/s", "peak_rss_MiB"
    );
    for n in memory_cases {
        let (wall, mib) = peak_memory(n, tmp.path());
        println!("{n:>9} {wall:>9.2} {:>10.0} {mib:>13.1}", n as f64 / wall);
    }
}
