//! An independent reader: `scripts/check_mcap.py` (PyPI `mcap`, CRCs validated) decodes every
//! message of traces written here, and its counts must equal what the Rust side wrote.
//!
//! The interpreter comes from `python_env` (a `.venv` it creates on first use).

mod common;
mod python_env;

use common::Case;
use std::path::Path;
use std::process::Command;
use tethermc::physics::metrics::Metrics;
use tethermc::physics::params::Params;
use tethermc::physics::recorder::EventKind;

fn check_with_python(case: &Case) {
    let Some(python) = python_env::python() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("trace.mcap");
    std::fs::write(&file, case.trace()).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/check_mcap.py");
    let out = Command::new(&python)
        .arg(&script)
        .arg(&file)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", python.display()));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "check_mcap.py failed:\n{stderr}");
    let counts: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();

    let (mem, _) = case.memory();
    let kind_count = |f: fn(&EventKind) -> bool| mem.events.iter().filter(|e| f(&e.kind)).count();
    let mut kinds = serde_json::Map::new();
    for (name, n) in [
        (
            "phase_change",
            kind_count(|k| matches!(k, EventKind::PhaseChange { .. })),
        ),
        (
            "slack_onset",
            kind_count(|k| matches!(k, EventKind::SlackOnset { .. })),
        ),
        (
            "slack_end",
            kind_count(|k| matches!(k, EventKind::SlackEnd { .. })),
        ),
    ] {
        if n > 0 {
            kinds.insert(name.into(), n.into());
        }
    }
    assert_eq!(
        counts,
        serde_json::json!({
            "state": mem.samples.len(),
            "events": mem.events.len(),
            "microg": 1,
            "accelerometer": mem.readings.len(),
            "event_kinds": kinds,
            "chunks": counts["chunks"],
            "compression": ["zstd"],
            "metadata": { "run": Params::table().len() + 8, "metrics": Metrics::NAMES.len() },
        })
    );
    assert!(counts["chunks"].as_u64().unwrap() >= 1);
}

#[test]
fn python_reader_agrees_on_the_deployment_start_without_events() {
    check_with_python(&Case::deployment_start());
}

#[test]
fn python_reader_agrees_on_the_deployment_trace() {
    check_with_python(&Case::deployment_to_phase_2());
}

#[test]
fn python_reader_agrees_on_the_unmatched_start_trace() {
    check_with_python(&Case::unmatched_start());
}

#[test]
fn python_reader_agrees_on_the_crawl_trace_and_its_readings() {
    let case = Case::crawl_start();
    assert!(case.memory().0.readings.len() > 200);
    check_with_python(&case);
}
