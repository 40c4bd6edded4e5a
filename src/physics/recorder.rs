//! How a run reports what happened: sampled states and discrete events go to a [`Recorder`]
//! the caller passes in. The MCAP and CSV writers, the in-memory buffer used by tests and the
//! null recorder of fast campaigns all implement it.

use super::control::Phase;
use super::microg::Spectrum;

/// One sampled instant, with every quantity a trace or plot needs.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Sample {
    pub t_s: f64,
    pub phase: Phase,
    pub theta_deg: f64,
    pub eps_m: f64,
    /// Tether lengths l_1, l_2.
    pub l_m: [f64; 2],
    /// Their rates l_1', l_2'.
    pub l_rate_m_s: [f64; 2],
    /// Commanded lengths l_c1, l_c2.
    pub lc_m: [f64; 2],
    /// Damper lengths l_d1, l_d2.
    pub ld_m: [f64; 2],
    pub tension_n: [f64; 2],
    /// Accelerometer of the g-laboratory, x and z, in g0.
    pub accel_lab_g: [f64; 2],
    /// |a_lab| in g0.
    pub accel_lab_abs_g: f64,
    /// (x, z) of m1, m2, m3 in the orbiting frame.
    pub position_m: [[f64; 2]; 3],
    /// a_lab along the tether (toward the Station) and across it, in g0.
    pub accel_along_across_g: [f64; 2],
    /// The crawler's displacement s and speed, and the g-control's target.
    pub crawl_m: f64,
    pub crawl_speed_m_s: f64,
    pub g_target_g: f64,
}

impl Sample {
    /// An all-zero sample (field names, tests).
    pub const fn zero() -> Self {
        Sample {
            t_s: 0.0,
            phase: Phase::Fixed,
            theta_deg: 0.0,
            eps_m: 0.0,
            l_m: [0.0; 2],
            l_rate_m_s: [0.0; 2],
            lc_m: [0.0; 2],
            ld_m: [0.0; 2],
            tension_n: [0.0; 2],
            accel_lab_g: [0.0; 2],
            accel_lab_abs_g: 0.0,
            position_m: [[0.0; 2]; 3],
            accel_along_across_g: [0.0; 2],
            crawl_m: 0.0,
            crawl_speed_m_s: 0.0,
            g_target_g: 0.0,
        }
    }
}

/// What can happen at an instant.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EventKind {
    PhaseChange {
        from: Phase,
        to: Phase,
    },
    /// Tether `tether` (1 or 2) went slack: its stretch fell through zero.
    SlackOnset {
        tether: u8,
    },
    /// Tether `tether` became taut again.
    SlackEnd {
        tether: u8,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Event {
    pub t_s: f64,
    #[serde(flatten)]
    pub kind: EventKind,
}

/// Receives what a run reports. Every method has a do-nothing default.
pub trait Recorder {
    /// Interval at which the run should sample its state, or `None` for no samples.
    fn sample_interval_s(&self) -> Option<f64> {
        None
    }
    fn sample(&mut self, _sample: &Sample) {}
    fn event(&mut self, _event: &Event) {}
    /// At the end of a run (`t_s`), the spectrum of its residual micro-g window.
    fn microg(&mut self, _t_s: f64, _spectrum: &Spectrum) {}
    /// A sample of the lab's accelerometer: what it read, in the tether's axes.
    fn accelerometer(&mut self, _reading: &Reading) {}
}

/// One accelerometer sample (MODEL.md, "The crawler").
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Reading {
    pub t_s: f64,
    /// Along the tether (toward the Station) and across it, in g0, errors included.
    pub along_g: f64,
    pub across_g: f64,
    /// The g-control's target then.
    pub target_g: f64,
}

/// Records nothing: the fast path of campaigns.
#[derive(Debug, Clone, Copy, Default)]
pub struct NullRecorder;

impl Recorder for NullRecorder {}

/// Keeps everything in memory (tests, plots, small runs).
#[derive(Debug, Clone, Default)]
pub struct MemoryRecorder {
    pub interval_s: Option<f64>,
    pub samples: Vec<Sample>,
    pub events: Vec<Event>,
    /// The residual window's spectrum, once the run has ended.
    pub spectrum: Option<Spectrum>,
    pub readings: Vec<Reading>,
}

impl MemoryRecorder {
    /// Samples every `interval_s` seconds.
    pub fn every(interval_s: f64) -> Self {
        MemoryRecorder {
            interval_s: Some(interval_s),
            ..Default::default()
        }
    }

    /// Events only.
    pub fn events_only() -> Self {
        Self::default()
    }
}

impl Recorder for MemoryRecorder {
    fn sample_interval_s(&self) -> Option<f64> {
        self.interval_s
    }
    fn sample(&mut self, sample: &Sample) {
        self.samples.push(*sample);
    }
    fn event(&mut self, event: &Event) {
        self.events.push(*event);
    }
    fn accelerometer(&mut self, reading: &Reading) {
        self.readings.push(*reading);
    }
    fn microg(&mut self, _t_s: f64, spectrum: &Spectrum) {
        self.spectrum = Some(spectrum.clone());
    }
}
