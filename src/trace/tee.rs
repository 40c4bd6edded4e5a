//! A recorder that sends one run to several.

use crate::physics::microg::Spectrum;
use crate::physics::recorder::{Event, Reading, Recorder, Sample};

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
    fn microg(&mut self, t_s: f64, spectrum: &Spectrum) {
        for r in &mut self.sinks {
            r.microg(t_s, spectrum);
        }
    }
    fn accelerometer(&mut self, reading: &Reading) {
        for r in &mut self.sinks {
            r.accelerometer(reading);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::recorder::MemoryRecorder;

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

    #[test]
    fn tee_passes_the_spectrum_to_everyone() {
        let (mut a, mut b) = (MemoryRecorder::every(1.0), MemoryRecorder::events_only());
        let spectrum = Spectrum::of(0.0, 2.0, vec![[1.0, 2.0]; 16]);
        Tee::new(vec![&mut a, &mut b]).microg(30.0, &spectrum);
        assert_eq!(a.spectrum.as_ref(), Some(&spectrum));
        assert_eq!(b.spectrum, Some(spectrum));
    }

    #[test]
    fn tee_passes_every_reading_to_everyone() {
        let (mut a, mut b) = (MemoryRecorder::every(1.0), MemoryRecorder::events_only());
        let reading = Reading {
            t_s: 10.0,
            along_g: 1e-9,
            across_g: -2e-9,
            target_g: 0.0,
        };
        Tee::new(vec![&mut a, &mut b]).accelerometer(&reading);
        assert_eq!((a.readings, b.readings), (vec![reading], vec![reading]));
    }
}
