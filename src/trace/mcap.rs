//! An MCAP trace that Foxglove opens and plots without configuration: JSON messages described
//! by `jsonschema` schemas, zstd-compressed chunks, a summary section, and metadata records
//! with everything needed to re-run the case.

use super::error::TraceError;
use super::state::{state_field_names, state_fields};
use crate::physics::metrics::Metrics;
use crate::physics::microg::{Spectrum, DECADES, MEAN_COLUMN, QUASI_STEADY, VIBRATORY};
use crate::physics::params::{Params, Scenario};
use crate::physics::recorder::{Event, EventKind, Reading, Recorder, Sample};
use crate::physics::sim::SimOptions;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions, Writer};
use serde::ser::{SerializeMap, Serializer};
use serde_json::json;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

/// Channel of the sampled states.
pub const STATE_TOPIC: &str = "/state";
/// Channel of the discrete events (phase changes, slack onset and end).
pub const EVENTS_TOPIC: &str = "/events";
/// Channel of the residual micro-g window's spectrum and band RMS, one message at the end.
pub const MICROG_TOPIC: &str = "/microg";
/// Channel of the lab's accelerometer, one message per sample it takes (none without the
/// crawler's g-control).
pub const ACCELEROMETER_TOPIC: &str = "/accelerometer";
/// Name of the metadata record with the parameters, scenario, options and tool version.
pub const RUN_METADATA: &str = "run";
/// Name of the metadata record with the final metrics, written by [`McapRecorder::finish`].
pub const METRICS_METADATA: &str = "metrics";
/// Name of the metadata record of a campaign's trace: which campaign and case, its sampled
/// inputs, the sensor errors it ran with, and how it ended (written by the campaign runner).
pub const CASE_METADATA: &str = "case";

/// What a trace records about the run it comes from.
#[derive(Debug, Clone, Copy)]
pub struct RunInfo<'a> {
    pub scenario: Scenario,
    pub params: &'a Params,
    pub options: &'a SimOptions,
}

impl RunInfo<'_> {
    /// Every parameter of [`Params::table`] (name -> value), the scenario, the sim options
    /// and `tethermc_version`, all as strings (`{}` formatting, which round-trips f64).
    pub fn metadata(&self) -> BTreeMap<String, String> {
        let mut m: BTreeMap<String, String> = Params::table()
            .iter()
            .map(|spec| (spec.name.to_string(), (spec.get)(self.params).to_string()))
            .collect();
        // Destructured so that a new option cannot be forgotten here.
        let SimOptions {
            duration_s,
            rtol,
            max_step_s,
            max_rhs_evals,
            tolerance_scale,
            method,
        } = *self.options;
        m.extend(
            [
                ("scenario", self.scenario.name().to_string()),
                ("tethermc_version", env!("CARGO_PKG_VERSION").to_string()),
                ("duration_s", duration_s.to_string()),
                ("rtol", rtol.to_string()),
                ("max_step_s", max_step_s.to_string()),
                ("max_rhs_evals", max_rhs_evals.to_string()),
                ("tolerance_scale", tolerance_scale.name().to_string()),
                ("method", method.name().to_string()),
            ]
            .map(|(k, v)| (k.to_string(), v)),
        );
        m
    }
}

/// Writes a run as MCAP: `/state` at the sample interval, `/events`, `/accelerometer` at the
/// accelerometer's samples, `/microg` at the end, and the metadata records
/// [`RUN_METADATA`] (at the start) and [`METRICS_METADATA`] (at [`McapRecorder::finish`]).
/// Log and publish times are simulation time in nanoseconds.
pub struct McapRecorder<W: Write + Seek = BufWriter<File>> {
    writer: Writer<W>,
    interval_s: f64,
    state_channel: u16,
    events_channel: u16,
    microg_channel: u16,
    accelerometer_channel: u16,
    state_sequence: u32,
    events_sequence: u32,
    microg_sequence: u32,
    accelerometer_sequence: u32,
    /// The JSON of the message being written, reused from one message to the next.
    json: Vec<u8>,
    /// The first write error; later writes are skipped.
    error: Option<TraceError>,
}

impl McapRecorder {
    /// Creates (or truncates) the file at `path`.
    pub fn create(path: &Path, interval_s: f64, run: &RunInfo) -> Result<Self, TraceError> {
        Self::new(BufWriter::new(File::create(path)?), interval_s, run)
    }
}

impl<W: Write + Seek> McapRecorder<W> {
    /// Starts a trace on `w`, sampled every `interval_s` seconds, and writes the run metadata.
    pub fn new(w: W, interval_s: f64, run: &RunInfo) -> Result<Self, TraceError> {
        let mut writer = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            // Level 1: a 20,000-s trace at 1 Hz in 65 ms and 4.4 MB, against 97 ms and
            // 5.0 MB at the default level 3 (release build, this machine).
            .compression_level(1)
            .compression_threads(0)
            .create(w)?;
        // Before the schemas, so that the first chunk does not hold only them.
        writer.write_metadata(&Metadata {
            name: RUN_METADATA.to_string(),
            metadata: run.metadata(),
        })?;
        let state_channel =
            json_channel(&mut writer, "tethermc.State", &state_schema(), STATE_TOPIC)?;
        let events_channel = json_channel(
            &mut writer,
            "tethermc.Event",
            &events_schema(),
            EVENTS_TOPIC,
        )?;
        let microg_channel = json_channel(
            &mut writer,
            "tethermc.Microg",
            &microg_schema(),
            MICROG_TOPIC,
        )?;
        let accelerometer_channel = json_channel(
            &mut writer,
            "tethermc.Accelerometer",
            &accelerometer_schema(),
            ACCELEROMETER_TOPIC,
        )?;
        Ok(McapRecorder {
            writer,
            interval_s,
            state_channel,
            events_channel,
            microg_channel,
            accelerometer_channel,
            state_sequence: 0,
            events_sequence: 0,
            microg_sequence: 0,
            accelerometer_sequence: 0,
            json: Vec::new(),
            error: None,
        })
    }

    /// Writes a metadata record `name` unless an earlier write failed; keeps the first error.
    pub fn add_metadata(&mut self, name: &str, metadata: BTreeMap<String, String>) {
        if self.error.is_none() {
            let record = Metadata {
                name: name.to_string(),
                metadata,
            };
            self.error = self.writer.write_metadata(&record).err().map(Into::into);
        }
    }

    /// Writes the metrics (when the run produced them) and the summary section, and returns
    /// the flushed writer, or the first error met while recording.
    pub fn finish(mut self, metrics: Option<&Metrics>) -> Result<W, TraceError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        if let Some(m) = metrics {
            let metadata = m
                .columns()
                .map(|(name, v)| (name.to_string(), v.map_or("null".into(), |v| v.to_string())))
                .collect();
            self.writer.write_metadata(&Metadata {
                name: METRICS_METADATA.to_string(),
                metadata,
            })?;
        }
        self.writer.finish()?;
        let mut w = self.writer.into_inner();
        w.flush()?;
        Ok(w)
    }

    /// Writes one JSON message unless an earlier write failed; keeps the first error.
    fn write(&mut self, topic: Topic, t_s: f64, message: &impl serde::Serialize) {
        if self.error.is_none() {
            self.error = self.try_write(topic, t_s, message).err();
        }
    }

    fn try_write(
        &mut self,
        topic: Topic,
        t_s: f64,
        message: &impl serde::Serialize,
    ) -> Result<(), TraceError> {
        self.json.clear();
        serde_json::to_writer(&mut self.json, message)?;
        let (channel_id, sequence) = match topic {
            Topic::State => (self.state_channel, &mut self.state_sequence),
            Topic::Events => (self.events_channel, &mut self.events_sequence),
            Topic::Microg => (self.microg_channel, &mut self.microg_sequence),
            Topic::Accelerometer => (self.accelerometer_channel, &mut self.accelerometer_sequence),
        };
        let time_ns = (t_s * 1e9).round() as u64;
        let header = MessageHeader {
            channel_id,
            sequence: *sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        *sequence += 1;
        self.writer.write_to_known_channel(&header, &self.json)?;
        Ok(())
    }
}

#[derive(Clone, Copy)]
enum Topic {
    State,
    Events,
    Microg,
    Accelerometer,
}

/// Adds a channel of JSON messages on `topic` with its JSON schema, named `name`.
fn json_channel<W: Write + Seek>(
    writer: &mut Writer<W>,
    name: &str,
    schema: &serde_json::Value,
    topic: &str,
) -> Result<u16, TraceError> {
    let schema_id = writer.add_schema(name, "jsonschema", &serde_json::to_vec(schema)?)?;
    Ok(writer.add_channel(schema_id, topic, "json", &BTreeMap::new())?)
}

impl<W: Write + Seek> Recorder for McapRecorder<W> {
    fn sample_interval_s(&self) -> Option<f64> {
        Some(self.interval_s)
    }
    fn sample(&mut self, sample: &Sample) {
        self.write(Topic::State, sample.t_s, &StateMessage(sample));
    }
    fn event(&mut self, event: &Event) {
        self.write(Topic::Events, event.t_s, &event_message(event));
    }
    fn microg(&mut self, t_s: f64, spectrum: &Spectrum) {
        self.write(Topic::Microg, t_s, &microg_message(t_s, spectrum));
    }
    fn accelerometer(&mut self, reading: &Reading) {
        self.write(Topic::Accelerometer, reading.t_s, reading);
    }
}

/// A `/state` message: the phase name and [`state_fields`], in that order.
struct StateMessage<'a>(&'a Sample);

impl serde::Serialize for StateMessage<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let fields = state_fields(self.0);
        let mut map = s.serialize_map(Some(fields.len() + 1))?;
        map.serialize_entry("phase", self.0.phase.name())?;
        for (name, value) in fields {
            map.serialize_entry(name, &value)?;
        }
        map.end()
    }
}

/// An `/events` message. Phases are named as in `/state` ([`Phase::name`](crate::physics::control::Phase::name)).
fn event_message(e: &Event) -> serde_json::Value {
    match e.kind {
        EventKind::PhaseChange { from, to } => json!({
            "t_s": e.t_s, "kind": "phase_change", "from": from.name(), "to": to.name(),
        }),
        EventKind::SlackOnset { tether } => json!({
            "t_s": e.t_s, "kind": "slack_onset", "tether": tether,
        }),
        EventKind::SlackEnd { tether } => json!({
            "t_s": e.t_s, "kind": "slack_end", "tether": tether,
        }),
    }
}

/// The `/microg` message: the window, the one-sided PSD per bin (rectangular and Hann windows)
/// and the band RMS under their column names (null where no bin lies in the band), with the
/// bands' edges.
fn microg_message(t_s: f64, s: &Spectrum) -> serde_json::Value {
    let bins = 0..s.power_g2.len();
    let psd: Vec<[f64; 2]> = bins.clone().map(|k| s.psd_g2_per_hz(k)).collect();
    let hann = s.hann_psd_g2_per_hz();
    let part = |psd: &[[f64; 2]], c: usize| psd.iter().map(|p| p[c]).collect::<Vec<_>>();
    let mut m = json!({
        "t_s": t_s,
        "window_start_s": s.t0_s,
        "sample_dt_s": s.dt_s,
        "samples": s.samples(),
        "df_hz": s.df_hz(),
        "nyquist_hz": s.nyquist_hz(),
        "f_hz": bins.map(|k| s.freq_hz(k)).collect::<Vec<_>>(),
        "psd_x_g2_hz": part(&psd, 0),
        "psd_z_g2_hz": part(&psd, 1),
        "psd_hann_x_g2_hz": part(&hann, 0),
        "psd_hann_z_g2_hz": part(&hann, 1),
    });
    for (column, value) in s.bands().columns() {
        m[column] = json!(value);
    }
    let edge = |hz: f64| if hz.is_finite() { hz } else { s.nyquist_hz() };
    let bands: Vec<_> = [QUASI_STEADY, VIBRATORY]
        .iter()
        .chain(&DECADES)
        .map(|b| json!({ "column": b.column, "f_lo_hz": b.lo_hz, "f_hi_hz": edge(b.hi_hz) }))
        .collect();
    m["bands"] = json!(bands);
    m
}

fn microg_schema() -> serde_json::Value {
    let mut properties = serde_json::Map::new();
    for name in [
        "t_s",
        "window_start_s",
        "sample_dt_s",
        "df_hz",
        "nyquist_hz",
    ] {
        properties.insert(name.into(), json!({ "type": "number" }));
    }
    properties.insert("samples".into(), json!({ "type": "integer" }));
    for name in [
        "f_hz",
        "psd_x_g2_hz",
        "psd_z_g2_hz",
        "psd_hann_x_g2_hz",
        "psd_hann_z_g2_hz",
    ] {
        properties.insert(
            name.into(),
            json!({ "type": "array", "items": { "type": "number" } }),
        );
    }
    let columns = [MEAN_COLUMN, QUASI_STEADY.column, VIBRATORY.column];
    for name in columns.into_iter().chain(DECADES.map(|b| b.column)) {
        properties.insert(name.into(), json!({ "type": ["number", "null"] }));
    }
    properties.insert("bands".into(), json!({ "type": "array" }));
    let required: Vec<_> = properties.keys().cloned().collect();
    json!({
        "title": "tethermc.Microg",
        "description": "The lab's residual acceleration over the run's last accel_window_s: one-sided PSD per bin (f_hz = k/T, T = samples x sample_dt_s; psd in g0^2/Hz, x along the flight, z to nadir: psd_* with the rectangular window the band RMS come from, psd_hann_* through a Hann window, for plots) and RMS in bands [f_lo_hz, f_hi_hz), in g0",
        "type": "object",
        "properties": properties,
        "required": required,
    })
}

fn state_schema() -> serde_json::Value {
    let mut properties = serde_json::Map::new();
    properties.insert("phase".into(), json!({ "type": "string" }));
    for name in state_field_names() {
        properties.insert(name.into(), json!({ "type": "number" }));
    }
    let required: Vec<_> = properties.keys().cloned().collect();
    json!({
        "title": "tethermc.State",
        "description": "Sampled state of the three-mass tether system; SI units named in the fields, accelerations in g0",
        "type": "object",
        "properties": properties,
        "required": required,
    })
}

fn accelerometer_schema() -> serde_json::Value {
    let number = json!({ "type": "number" });
    json!({
        "title": "tethermc.Accelerometer",
        "description": "One sample of the lab's accelerometer, errors included (bias, scale error, noise): the specific force along the tether (toward the Station) and across it, and the g-control's target then, in g0",
        "type": "object",
        "properties": {
            "t_s": number, "along_g": number, "across_g": number, "target_g": number,
        },
        "required": ["t_s", "along_g", "across_g", "target_g"],
    })
}

fn events_schema() -> serde_json::Value {
    json!({
        "title": "tethermc.Event",
        "description": "A phase change (from, to) or a tether going slack or taut again (tether 1 or 2)",
        "type": "object",
        "properties": {
            "t_s": { "type": "number" },
            "kind": { "type": "string", "enum": ["phase_change", "slack_onset", "slack_end"] },
            "from": { "type": "string" },
            "to": { "type": "string" },
            "tether": { "type": "integer" },
        },
        "required": ["t_s", "kind"],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_metadata_has_every_parameter_and_no_collisions() {
        let sc = Scenario::Deployment;
        let p = Params::nominal(sc);
        let opts = SimOptions::for_scenario(sc);
        let m = RunInfo {
            scenario: sc,
            params: &p,
            options: &opts,
        }
        .metadata();
        assert_eq!(m.len(), Params::table().len() + 8);
        assert_eq!(m["method"], "auto");
        assert_eq!(m["tolerance_scale"], "current");
        assert_eq!(m["m1_kg"], "90600");
        assert_eq!(m["max_step_s"], "inf");
        assert_eq!(m["scenario"], "deployment");
    }
}
