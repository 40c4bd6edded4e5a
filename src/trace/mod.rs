//! Writers for the history of one run: an MCAP trace for Foxglove ([`McapRecorder`]) and a CSV
//! table ([`CsvRecorder`]). Both implement [`Recorder`]; [`Tee`] sends one run to several.

mod csv;
mod mcap;

pub use self::csv::{history_fields, CsvRecorder, CSV_HEADER, HISTORY_FIELD_COUNT};
pub use self::mcap::{
    McapRecorder, RunInfo, CASE_METADATA, EVENTS_TOPIC, RUN_METADATA, STATE_TOPIC,
};

use crate::physics::recorder::{Event, Recorder, Sample};

/// Why a trace could not be written. Recorder methods return nothing, so a recorder keeps the
/// first error and its `finish` returns it.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    #[error(transparent)]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Mcap(#[from] ::mcap::McapError),
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

/// Number of numeric fields of a flat state record.
pub const STATE_FIELD_COUNT: usize = 22;

/// The numeric fields of a sample, flat and named with their units, in trace order. With the
/// phase name (a string) this is one message of the `/state` channel.
pub fn state_fields(s: &Sample) -> [(&'static str, f64); STATE_FIELD_COUNT] {
    let [m1, m2, m3] = s.position_m;
    [
        ("t_s", s.t_s),
        ("theta_deg", s.theta_deg),
        ("eps_m", s.eps_m),
        ("l1_m", s.l_m[0]),
        ("l2_m", s.l_m[1]),
        ("l1_rate_m_s", s.l_rate_m_s[0]),
        ("l2_rate_m_s", s.l_rate_m_s[1]),
        ("lc1_m", s.lc_m[0]),
        ("lc2_m", s.lc_m[1]),
        ("ld1_m", s.ld_m[0]),
        ("ld2_m", s.ld_m[1]),
        ("tension1_n", s.tension_n[0]),
        ("tension2_n", s.tension_n[1]),
        ("accel_lab_x_g", s.accel_lab_g[0]),
        ("accel_lab_z_g", s.accel_lab_g[1]),
        ("accel_lab_g", s.accel_lab_abs_g),
        ("m1_x_m", m1[0]),
        ("m1_z_m", m1[1]),
        ("m2_x_m", m2[0]),
        ("m2_z_m", m2[1]),
        ("m3_x_m", m3[0]),
        ("m3_z_m", m3[1]),
    ]
}

/// The names of [`state_fields`], in the same order.
pub fn state_field_names() -> [&'static str; STATE_FIELD_COUNT] {
    state_fields(&Sample::zero()).map(|(name, _)| name)
}

/// Sends every sample and event of a run to several recorders. The run samples at the shortest
/// of their intervals and every recorder gets every sample, so give them one interval.
pub struct Tee<'a> {
    sinks: Vec<&'a mut dyn Recorder>,
}

impl<'a> Tee<'a> {
    pub fn new(sinks: Vec<&'a mut dyn Recorder>) -> Self {
        Tee { sinks }
    }
}

impl Recorder for Tee<'_> {
    fn sample_interval_s(&self) -> Option<f64> {
        self.sinks
            .iter()
            .filter_map(|r| r.sample_interval_s())
            .reduce(f64::min)
    }
    fn sample(&mut self, sample: &Sample) {
        for r in &mut self.sinks {
            r.sample(sample);
        }
    }
    fn event(&mut self, event: &Event) {
        for r in &mut self.sinks {
            r.event(event);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::recorder::MemoryRecorder;

    #[test]
    fn state_field_names_are_unique() {
        let mut names = state_field_names().to_vec();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), STATE_FIELD_COUNT);
    }

    #[test]
    fn tee_samples_at_the_shortest_interval_and_feeds_everyone() {
        let (mut a, mut b, mut c) = (
            MemoryRecorder::every(2.0),
            MemoryRecorder::every(0.5),
            MemoryRecorder::events_only(),
        );
        let mut tee = Tee::new(vec![&mut a, &mut b, &mut c]);
        assert_eq!(tee.sample_interval_s(), Some(0.5));
        let e = Event {
            t_s: 1.0,
            kind: crate::physics::recorder::EventKind::SlackOnset { tether: 1 },
        };
        tee.event(&e);
        assert_eq!((a.events.len(), b.events.len(), c.events.len()), (1, 1, 1));
        assert_eq!(Tee::new(vec![]).sample_interval_s(), None);
    }
}
