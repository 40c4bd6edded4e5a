//! Where the cases a run simulates go: the writer thread's channel and the progress bar.

use crate::campaign::case::CaseRow;
use crate::physics::recorder::Sample;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::SyncSender;
use std::time::Instant;

/// Where the cases a run simulates go: the writer thread, and the progress bar.
pub(crate) struct Output<'a> {
    send: SyncSender<Vec<(CaseRow, Vec<Sample>)>>,
    progress: &'a indicatif::ProgressBar,
    failures: AtomicU64,
    /// Seconds spent waiting for the writer to take a chunk.
    pub(super) waited_s: f64,
}

impl<'a> Output<'a> {
    pub(super) fn new(
        send: SyncSender<Vec<(CaseRow, Vec<Sample>)>>,
        progress: &'a indicatif::ProgressBar,
    ) -> Output<'a> {
        Output {
            send,
            progress,
            failures: AtomicU64::new(0),
            waited_s: 0.0,
        }
    }

    /// Counts a finished case on the progress bar (from any thread).
    pub(crate) fn ran(&self, row: &CaseRow) {
        if row.failed() {
            self.failures.fetch_add(1, Ordering::Relaxed);
        }
        self.progress.inc(1);
    }

    /// Hands a chunk of rows to the writer; false when it stopped (on an error it reports).
    pub(crate) fn send(&mut self, rows: Vec<(CaseRow, Vec<Sample>)>) -> bool {
        let failing = self.failures.load(Ordering::Relaxed);
        self.progress.set_message(format!("{failing} failing"));
        let t = Instant::now();
        let sent = self.send.send(rows).is_ok();
        self.waited_s += t.elapsed().as_secs_f64();
        sent
    }
}
