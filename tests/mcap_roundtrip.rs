//! Reads back, with the `mcap` crate, traces written by `McapRecorder` and compares them
//! message by message with what a `MemoryRecorder` gets from the same run.

mod common;

use common::Case;
use mcap::{MessageStream, Summary};
use serde_json::Value;
use std::collections::BTreeMap;
use tethermc::physics::metrics::Metrics;
use tethermc::physics::microg::Bands;
use tethermc::physics::params::Params;
use tethermc::physics::recorder::{EventKind, MemoryRecorder, Reading, Sample};
use tethermc::trace::{
    state_field_names, state_fields, ACCELEROMETER_TOPIC, EVENTS_TOPIC, MICROG_TOPIC, RUN_METADATA,
    STATE_TOPIC,
};

/// The fields the issues ask every /state message to carry (the crawler's last).
const REQUIRED_STATE_FIELDS: [&str; 28] = [
    "t_s",
    "phase",
    "theta_deg",
    "eps_m",
    "l1_m",
    "l2_m",
    "lc1_m",
    "lc2_m",
    "ld1_m",
    "ld2_m",
    "tension1_n",
    "tension2_n",
    "accel_lab_x_g",
    "accel_lab_z_g",
    "accel_lab_g",
    "m1_x_m",
    "m1_z_m",
    "m2_x_m",
    "m2_z_m",
    "m3_x_m",
    "m3_z_m",
    "l1_rate_m_s",
    "l2_rate_m_s",
    "accel_along_g",
    "accel_across_g",
    "crawl_m",
    "crawl_speed_m_s",
    "g_target_g",
];

/// serde_json parses floats to within one unit in the last place (no `float_roundtrip`).
fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs())
}

fn time_ns(t_s: f64) -> u64 {
    (t_s * 1e9).round() as u64
}

fn check_state(msg: &Value, sample: &Sample) {
    for name in REQUIRED_STATE_FIELDS {
        assert!(msg.get(name).is_some(), "{name} missing from {msg}");
    }
    assert_eq!(msg["phase"], sample.phase.name());
    for (name, value) in state_fields(sample) {
        let got = msg[name]
            .as_f64()
            .unwrap_or_else(|| panic!("{name}: {msg}"));
        assert!(close(got, value), "{name}: {got} != {value}");
    }
}

/// An `/accelerometer` message: the reading the memory recorder got, field by field.
fn check_reading(log_ns: u64, msg: &Value, reading: &Reading) {
    assert_eq!(log_ns, time_ns(reading.t_s));
    let fields = [
        ("t_s", reading.t_s),
        ("along_g", reading.along_g),
        ("across_g", reading.across_g),
        ("target_g", reading.target_g),
    ];
    assert_eq!(msg.as_object().unwrap().len(), fields.len(), "{msg}");
    for (name, value) in fields {
        let got = msg[name]
            .as_f64()
            .unwrap_or_else(|| panic!("{name}: {msg}"));
        assert!(close(got, value), "{name}: {got} != {value}");
    }
}

fn event_json(kind: &EventKind) -> Value {
    match *kind {
        EventKind::PhaseChange { from, to } => {
            serde_json::json!({ "kind": "phase_change", "from": from.name(), "to": to.name() })
        }
        EventKind::SlackOnset { tether } => {
            serde_json::json!({ "kind": "slack_onset", "tether": tether })
        }
        EventKind::SlackEnd { tether } => {
            serde_json::json!({ "kind": "slack_end", "tether": tether })
        }
    }
}

/// The `/microg` message: at the end of the run, the memory recorder's spectrum bin by bin
/// and the band RMS of the run's metric columns.
fn check_microg(log_ns: u64, msg: &Value, mem: &MemoryRecorder, metrics: &Metrics) {
    let spectrum = mem.spectrum.as_ref().expect("a spectrum at the end");
    let end_s = msg["t_s"].as_f64().unwrap();
    assert_eq!(log_ns, time_ns(end_s));
    assert_eq!(msg["samples"], spectrum.samples());
    let numbers = |name: &str| -> Vec<f64> {
        let list = msg[name]
            .as_array()
            .unwrap_or_else(|| panic!("{name}: {msg}"));
        list.iter().map(|v| v.as_f64().unwrap()).collect()
    };
    let (f, px, pz) = (
        numbers("f_hz"),
        numbers("psd_x_g2_hz"),
        numbers("psd_z_g2_hz"),
    );
    let (hx, hz) = (numbers("psd_hann_x_g2_hz"), numbers("psd_hann_z_g2_hz"));
    let hann = spectrum.hann_psd_g2_per_hz();
    assert_eq!(f.len(), spectrum.power_g2.len());
    assert_eq!(hann.len(), f.len());
    for k in 0..f.len() {
        assert!(
            close(hx[k], hann[k][0]) && close(hz[k], hann[k][1]),
            "hann[{k}]"
        );
        let psd = spectrum.psd_g2_per_hz(k);
        assert!(close(f[k], spectrum.freq_hz(k)), "f_hz[{k}]");
        assert!(close(px[k], psd[0]) && close(pz[k], psd[1]), "psd[{k}]");
    }
    let columns: BTreeMap<&str, Option<f64>> = metrics.columns().collect();
    let band_columns = Bands::EMPTY.columns().map(|(name, _)| name);
    for name in band_columns {
        match columns[name] {
            Some(v) => assert!(close(msg[name].as_f64().unwrap(), v), "{name}: {msg}"),
            None => assert!(msg[name].is_null(), "{name}"),
        }
    }
    assert_eq!(
        msg["bands"].as_array().unwrap().len(),
        band_columns.len() - 1
    );
}

fn roundtrip(case: &Case, mem: &MemoryRecorder, metrics: &Metrics) {
    let bytes = case.trace();
    let summary = Summary::read(&bytes).unwrap().expect("summary section");

    // Channels, schemas and encodings.
    let by_topic: BTreeMap<&str, _> = summary
        .channels
        .values()
        .map(|c| (c.topic.as_str(), c.clone()))
        .collect();
    assert_eq!(
        by_topic.keys().copied().collect::<Vec<_>>(),
        [ACCELEROMETER_TOPIC, EVENTS_TOPIC, MICROG_TOPIC, STATE_TOPIC]
    );
    for (topic, schema_name) in [
        (STATE_TOPIC, "tethermc.State"),
        (EVENTS_TOPIC, "tethermc.Event"),
        (MICROG_TOPIC, "tethermc.Microg"),
        (ACCELEROMETER_TOPIC, "tethermc.Accelerometer"),
    ] {
        let c = &by_topic[topic];
        assert_eq!(c.message_encoding, "json");
        let schema = c.schema.as_ref().unwrap();
        assert_eq!(
            (schema.name.as_str(), schema.encoding.as_str()),
            (schema_name, "jsonschema")
        );
        let schema: Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(schema["type"], "object");
        if topic == STATE_TOPIC {
            for name in REQUIRED_STATE_FIELDS {
                assert!(
                    schema["properties"].get(name).is_some(),
                    "schema lacks {name}"
                );
            }
        }
    }

    // Counts in the summary.
    let stats = summary.stats.as_ref().unwrap();
    let count = |topic: &str| {
        stats
            .channel_message_counts
            .get(&by_topic[topic].id)
            .copied()
            .unwrap_or(0)
    };
    assert_eq!(count(STATE_TOPIC), mem.samples.len() as u64);
    assert_eq!(count(EVENTS_TOPIC), mem.events.len() as u64);
    assert_eq!(count(MICROG_TOPIC), 1);
    assert_eq!(count(ACCELEROMETER_TOPIC), mem.readings.len() as u64);

    // zstd chunks.
    assert!(!summary.chunk_indexes.is_empty());
    for ci in &summary.chunk_indexes {
        assert_eq!(ci.compression, "zstd");
    }

    // Metadata: every parameter, the scenario, the version, the options; the metrics.
    let metadata: BTreeMap<String, BTreeMap<String, String>> = summary
        .metadata_indexes
        .iter()
        .map(|ix| {
            let m = mcap::read::metadata(&bytes, ix).unwrap();
            (m.name, m.metadata)
        })
        .collect();
    let run = &metadata[RUN_METADATA];
    for spec in Params::table() {
        let v: f64 = run[spec.name].parse().unwrap();
        assert_eq!(v, case.params.get(spec.name).unwrap(), "{}", spec.name);
    }
    assert_eq!(run["scenario"], case.scenario.name());
    assert_eq!(run["tethermc_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(
        run["duration_s"].parse::<f64>().unwrap(),
        case.options.duration_s
    );
    assert_eq!(run["rtol"].parse::<f64>().unwrap(), case.options.rtol);
    assert_eq!(run["max_step_s"], "inf");
    assert!(run.contains_key("max_rhs_evals"));
    let written: Vec<(&str, &str)> = metadata["metrics"]
        .iter()
        .map(|(k, v)| (k.as_str(), v.as_str()))
        .collect();
    let mut expected: Vec<(&str, String)> = metrics
        .columns()
        .map(|(name, v)| (name, v.map_or("null".into(), |v| v.to_string())))
        .collect();
    expected.sort_unstable();
    let expected: Vec<(&str, &str)> = expected.iter().map(|(k, v)| (*k, v.as_str())).collect();
    assert_eq!(written, expected);

    // Every message, in file order.
    let (mut states, mut events, mut microg) = (Vec::new(), Vec::new(), Vec::new());
    let mut readings = Vec::new();
    for message in MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        assert_eq!(message.publish_time, message.log_time);
        let msg: Value = serde_json::from_slice(&message.data).unwrap();
        let list = match message.channel.topic.as_str() {
            STATE_TOPIC => &mut states,
            EVENTS_TOPIC => &mut events,
            MICROG_TOPIC => &mut microg,
            ACCELEROMETER_TOPIC => &mut readings,
            other => panic!("unexpected topic {other}"),
        };
        assert_eq!(message.sequence as usize, list.len());
        list.push((message.log_time, msg));
    }
    assert_eq!(states.len(), mem.samples.len());
    assert_eq!(events.len(), mem.events.len());
    assert_eq!(readings.len(), mem.readings.len());
    for list in [&states, &events, &readings] {
        assert!(
            list.windows(2).all(|w| w[0].0 <= w[1].0),
            "log times decrease"
        );
    }
    for ((log_ns, msg), sample) in states.iter().zip(&mem.samples) {
        assert_eq!(*log_ns, time_ns(sample.t_s));
        check_state(msg, sample);
    }
    let [(log_ns, msg)] = &microg[..] else {
        panic!("{} /microg messages", microg.len());
    };
    check_microg(*log_ns, msg, mem, metrics);
    for ((log_ns, msg), reading) in readings.iter().zip(&mem.readings) {
        check_reading(*log_ns, msg, reading);
    }
    for ((log_ns, msg), event) in events.iter().zip(&mem.events) {
        assert_eq!(*log_ns, time_ns(event.t_s));
        assert!(close(msg["t_s"].as_f64().unwrap(), event.t_s));
        let mut expected = event_json(&event.kind);
        expected["t_s"] = msg["t_s"].clone();
        assert_eq!(*msg, expected);
    }
}

#[test]
fn deployment_trace_reads_back_with_an_empty_events_channel() {
    let case = Case::deployment_start();
    let (mem, metrics) = case.memory();
    assert_eq!(mem.samples.len(), 601);
    assert!(mem.events.is_empty(), "{:?}", mem.events);
    roundtrip(&case, &mem, &metrics);
}

#[test]
fn deployment_trace_reads_back_with_its_phase_change() {
    let case = Case::deployment_to_phase_2();
    let (mem, metrics) = case.memory();
    assert!(
        matches!(
            mem.events[..],
            [tethermc::physics::recorder::Event {
                kind: EventKind::PhaseChange { .. },
                ..
            }]
        ),
        "{:?}",
        mem.events
    );
    roundtrip(&case, &mem, &metrics);
}

#[test]
fn unmatched_start_trace_reads_back_with_its_slack_events() {
    let case = Case::unmatched_start();
    let (mem, metrics) = case.memory();
    let onsets: Vec<f64> = mem
        .events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::SlackOnset { .. }))
        .map(|e| e.t_s)
        .collect();
    assert!(
        !onsets.is_empty() && onsets.iter().all(|t| (80.0..110.0).contains(t)),
        "{onsets:?}"
    );
    roundtrip(&case, &mem, &metrics);
}

#[test]
fn crawl_trace_reads_back_with_the_crawler_s_state_and_every_reading() {
    let case = Case::crawl_start();
    let (mem, metrics) = case.memory();
    // One reading every 10 s (0.1 Hz) from the start, with the errors of the case: the
    // along-axis reading is the truth plus the 2e-9 g bias plus noise, so not the truth.
    assert_eq!(mem.readings.len(), 301);
    assert_eq!(mem.samples.len(), 301);
    let mean_error = mem
        .samples
        .iter()
        .zip(&mem.readings)
        .map(|(s, r)| {
            assert_eq!(s.t_s, r.t_s);
            r.along_g - s.accel_along_across_g[0]
        })
        .sum::<f64>()
        / 301.0;
    assert!((mean_error - 2e-9).abs() < 1e-9, "{mean_error}");
    // The crawler heads for 1e-3 g from 2,000 s: the target changes then and the lab moves.
    let target_at = |t_s: f64| mem.readings.iter().find(|r| r.t_s == t_s).unwrap().target_g;
    assert_eq!((target_at(1990.0), target_at(3000.0)), (0.0, 1e-3));
    let last = mem.samples.last().unwrap();
    assert_eq!(last.g_target_g, 1e-3);
    assert!(
        last.crawl_m.abs() > 100.0 && last.crawl_speed_m_s != 0.0,
        "{last:?}"
    );
    assert!(metrics.crawl.is_some());
    roundtrip(&case, &mem, &metrics);
}

#[test]
fn state_field_list_is_the_required_one() {
    let mut names: Vec<&str> = state_field_names().to_vec();
    names.push("phase");
    names.sort_unstable();
    let mut required = REQUIRED_STATE_FIELDS.to_vec();
    required.sort_unstable();
    assert_eq!(names, required);
}
