//! The sampled history as a CSV table, one row per sample, floats at full precision.

use super::error::TraceError;
use super::state::crawl_fields;
use crate::physics::recorder::{Recorder, Sample};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// The header line: the columns of the paper's figures first, then the rest, the crawler's
/// ([`crawl_fields`]) and the phase last.
pub const CSV_HEADER: &str = "t_s,theta_deg,eps_m,l1_m,l2_m,lc1_m,lc2_m,T1_N,T2_N,a_lab_g,\
ld1_m,ld2_m,l1_rate_m_s,l2_rate_m_s,accel_lab_x_g,accel_lab_z_g,\
accel_along_g,accel_across_g,crawl_m,crawl_speed_m_s,g_target_g,phase";

/// Number of numeric columns of a history row.
pub const HISTORY_FIELD_COUNT: usize = 16;

/// The numeric columns of a history row, in [`CSV_HEADER`] order (the CSV adds the crawler's
/// and `phase`; the campaign's `series.parquet` adds `case_id`).
pub fn history_fields(s: &Sample) -> [(&'static str, f64); HISTORY_FIELD_COUNT] {
    [
        ("t_s", s.t_s),
        ("theta_deg", s.theta_deg),
        ("eps_m", s.eps_m),
        ("l1_m", s.l_m[0]),
        ("l2_m", s.l_m[1]),
        ("lc1_m", s.lc_m[0]),
        ("lc2_m", s.lc_m[1]),
        ("T1_N", s.tension_n[0]),
        ("T2_N", s.tension_n[1]),
        ("a_lab_g", s.accel_lab_abs_g),
        ("ld1_m", s.ld_m[0]),
        ("ld2_m", s.ld_m[1]),
        ("l1_rate_m_s", s.l_rate_m_s[0]),
        ("l2_rate_m_s", s.l_rate_m_s[1]),
        ("accel_lab_x_g", s.accel_lab_g[0]),
        ("accel_lab_z_g", s.accel_lab_g[1]),
    ]
}

/// Writes samples as rows of [`CSV_HEADER`]; events are not recorded. `{:?}` formatting of
/// f64 round-trips, so the values are exactly those of the run, and writes a micro-g as
/// 1.5e-10 rather than with ten zeros (or three hundred).
pub struct CsvRecorder<W: Write = BufWriter<File>> {
    w: W,
    interval_s: f64,
    /// The first write error; later rows are skipped.
    error: Option<TraceError>,
}

impl CsvRecorder {
    /// Creates (or truncates) the file at `path`.
    pub fn create(path: &Path, interval_s: f64) -> Result<Self, TraceError> {
        Self::new(BufWriter::new(File::create(path)?), interval_s)
    }
}

impl<W: Write> CsvRecorder<W> {
    /// Writes the header to `w`; rows follow every `interval_s` seconds of the run.
    pub fn new(mut w: W, interval_s: f64) -> Result<Self, TraceError> {
        writeln!(w, "{CSV_HEADER}")?;
        Ok(CsvRecorder {
            w,
            interval_s,
            error: None,
        })
    }

    /// Flushes and returns the writer, or the first error met while recording.
    pub fn finish(mut self) -> Result<W, TraceError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        self.w.flush()?;
        Ok(self.w)
    }
}

impl<W: Write> Recorder for CsvRecorder<W> {
    fn sample_interval_s(&self) -> Option<f64> {
        Some(self.interval_s)
    }

    fn sample(&mut self, s: &Sample) {
        if self.error.is_some() {
            return;
        }
        let mut line = String::with_capacity(320);
        for (_, v) in history_fields(s).into_iter().chain(crawl_fields(s)) {
            line.push_str(&format!("{v:?}"));
            line.push(',');
        }
        line.push_str(s.phase.name());
        let row = writeln!(self.w, "{line}");
        self.error = row.err().map(TraceError::from);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::params::{Params, Scenario};
    use crate::physics::recorder::MemoryRecorder;
    use crate::physics::sim::{simulate, SimOptions};

    fn samples() -> Vec<Sample> {
        let sc = Scenario::Stationkeeping;
        let mut opts = SimOptions::for_scenario(sc);
        opts.duration_s = 3.0;
        let mut mem = MemoryRecorder::every(1.0);
        simulate(&Params::nominal(sc), sc, &opts, &mut mem).unwrap();
        mem.samples
    }

    #[test]
    fn rows_hold_the_exact_values() {
        let samples = samples();
        let mut rec = CsvRecorder::new(Vec::new(), 1.0).unwrap();
        for s in &samples {
            rec.sample(s);
        }
        let text = String::from_utf8(rec.finish().unwrap()).unwrap();
        let rows: Vec<&str> = text.lines().skip(1).collect();
        assert_eq!(rows.len(), samples.len());
        for (row, s) in rows.iter().zip(&samples) {
            let cells: Vec<&str> = row.split(',').collect();
            assert_eq!(cells.len(), CSV_HEADER.split(',').count());
            assert_eq!(cells[1].parse::<f64>().unwrap(), s.theta_deg);
            assert_eq!(cells[7].parse::<f64>().unwrap(), s.tension_n[0]);
            assert_eq!(cells[21], s.phase.name());
        }
    }

    /// Accepts `room` bytes, then fails.
    struct Full {
        room: usize,
    }

    impl Write for Full {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if buf.len() > self.room {
                return Err(std::io::Error::other("disk full"));
            }
            self.room -= buf.len();
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn the_first_write_error_comes_back_from_finish() {
        let mut rec = CsvRecorder::new(Full { room: 200 }, 1.0).unwrap();
        for s in &samples() {
            rec.sample(s);
        }
        let err = rec.finish().err().expect("an error");
        assert!(err.to_string().contains("disk full"), "{err}");
    }

    #[test]
    fn header_lists_the_history_fields_then_the_crawler_s_then_phase() {
        let s = Sample::zero();
        let names: Vec<&str> = history_fields(&s)
            .into_iter()
            .chain(crawl_fields(&s))
            .map(|f| f.0)
            .collect();
        assert_eq!(format!("{},phase", names.join(",")), CSV_HEADER);
    }

    #[test]
    fn a_crawl_run_s_rows_hold_the_crawler_s_values() {
        let sc = Scenario::Crawl;
        let mut opts = SimOptions::for_scenario(sc);
        opts.duration_s = 3_000.0;
        let mut mem = MemoryRecorder::every(100.0);
        simulate(&Params::nominal(sc), sc, &opts, &mut mem).unwrap();
        let mut rec = CsvRecorder::new(Vec::new(), 100.0).unwrap();
        for s in &mem.samples {
            rec.sample(s);
        }
        let text = String::from_utf8(rec.finish().unwrap()).unwrap();
        let column = |name: &str| CSV_HEADER.split(',').position(|c| c == name).unwrap();
        let (crawl, target) = (column("crawl_m"), column("g_target_g"));
        let rows: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').filter_map(|c| c.parse().ok()).collect())
            .collect();
        // From 2,000 s the crawler heads for 1e-3 g: the target is set, the lab moves.
        let last = rows.last().unwrap();
        assert_eq!(last[target], 1e-3);
        assert!(last[crawl] > 10.0, "{last:?}");
        for (row, s) in rows.iter().zip(&mem.samples) {
            assert_eq!((row[crawl], row[target]), (s.crawl_m, s.g_target_g));
        }
    }
}
