//! Per-run figures, accumulated while integrating (no stored history). Field names are the
//! column names of the campaign tables.

use super::gcontrol::CrawlReport;
use super::microg::{Bands, Spectrum};
use super::recorder::{Event, EventKind};

/// What a mission engineer reads off one run; it serialises as its columns, counts as whole
/// numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics {
    /// End of phase I (t_E), deployment only.
    pub decel_start_s: Option<f64>,
    /// Eq. 42 trigger (t_T).
    pub transition_start_s: Option<f64>,
    /// t_T + Delta T.
    pub transition_end_s: Option<f64>,
    pub slack_events_1: u32,
    pub slack_events_2: u32,
    pub slack_time_1_s: f64,
    pub slack_time_2_s: f64,
    pub first_slack_s: Option<f64>,
    pub max_slack_duration_s: f64,
    /// The longest slack episode of either tether that began at or after the campaign's
    /// `slack_grace_s` (0 without one).
    pub max_slack_after_grace_s: f64,
    pub tension_min_1_n: f64,
    pub tension_max_1_n: f64,
    pub tension_min_2_n: f64,
    pub tension_max_2_n: f64,
    /// Least stretch l_ti of each tether (MODEL.md, "Stretch"; negative while slack) from the
    /// campaign's `slack_grace_s` on, leaving out a slack episode that began before it (until
    /// it ends); `None` when the run ends before the grace does.
    pub stretch_min_1_m: Option<f64>,
    pub stretch_min_2_m: Option<f64>,
    /// Last time any of |theta|, |eps|, |l_1 - l_1eq|/l_1eq exceeded its tolerance; `None` when
    /// it still exceeds at the end.
    pub settling_time_s: Option<f64>,
    /// The last point (a step end, or the start) at which the run was within its settling
    /// tolerances before the excursion it ends in; `None` when it settled. The start when it
    /// never was.
    pub unsettled_since_s: Option<f64>,
    /// max and RMS of |a_lab| over the last `accel_window_s` of the run.
    pub residual_accel_peak_g: f64,
    pub residual_accel_rms_g: f64,
    /// The same window in frequency (MODEL.md, "Micro-g in frequency bands"): |mean a_lab|,
    /// the quasi-steady part below 0.01 Hz (mean included), the vibratory part from 0.01 Hz
    /// to Nyquist, and the decades [1e-4, 1e-3), [1e-3, 1e-2), [1e-2, 1e-1) Hz and
    /// [0.1 Hz, Nyquist] without the mean; a band no frequency bin lies in is `None`.
    pub residual_accel_mean_g: f64,
    pub residual_accel_qs_rms_g: Option<f64>,
    pub residual_accel_vib_rms_g: Option<f64>,
    pub residual_accel_rms_e4_g: Option<f64>,
    pub residual_accel_rms_e3_g: Option<f64>,
    pub residual_accel_rms_e2_g: Option<f64>,
    pub residual_accel_rms_e1_g: Option<f64>,
    pub final_theta_deg: f64,
    pub final_eps_m: f64,
    /// max |theta| after the end of the transition (whole run for station-keeping); `None`
    /// when the run ends before the transition does.
    pub max_theta_after_transition_deg: Option<f64>,
    /// Right-hand-side evaluations of the steps (dense output, which depends on what is
    /// recorded, is not counted), so that a traced re-run reports the same figure.
    pub rhs_evals: u64,
    pub steps: u64,
    pub rejected_steps: u64,
    /// Least stretch of either tether while the crawler moves, leaving out a slack episode
    /// that began while it did not (until it ends); `None` when it never moved.
    pub crawl_stretch_min_m: Option<f64>,
    /// What the crawler's g-control did (MODEL.md, "The crawler"); `None` without it.
    pub crawl: Option<CrawlReport>,
}

impl Metrics {
    /// Every metric name, in column order (the field names).
    pub const NAMES: [&'static str; 46] = [
        "decel_start_s",
        "transition_start_s",
        "transition_end_s",
        "slack_events_1",
        "slack_events_2",
        "slack_time_1_s",
        "slack_time_2_s",
        "first_slack_s",
        "max_slack_duration_s",
        "max_slack_after_grace_s",
        "tension_min_1_n",
        "tension_max_1_n",
        "tension_min_2_n",
        "tension_max_2_n",
        "stretch_min_1_m",
        "stretch_min_2_m",
        "settling_time_s",
        "unsettled_since_s",
        "residual_accel_peak_g",
        "residual_accel_rms_g",
        "residual_accel_mean_g",
        "residual_accel_qs_rms_g",
        "residual_accel_vib_rms_g",
        "residual_accel_rms_e4_g",
        "residual_accel_rms_e3_g",
        "residual_accel_rms_e2_g",
        "residual_accel_rms_e1_g",
        "final_theta_deg",
        "final_eps_m",
        "max_theta_after_transition_deg",
        "rhs_evals",
        "steps",
        "rejected_steps",
        "crawl_travel_m",
        "crawl_theta_max_deg",
        "crawl_tension_min_n",
        "crawl_stretch_min_m",
        "crawl_slack_events",
        "g_reach_1pct_s",
        "g_reach_5pct_s",
        "g_overshoot_frac",
        "g_targets_missed",
        "g_level_error_g",
        "trim_moves",
        "trim_residual_g",
        "trim_converged",
    ];

    /// The metrics that count (events, evaluations, steps): whole numbers, integer columns.
    pub const COUNTS: [&'static str; 5] = [
        "slack_events_1",
        "slack_events_2",
        "rhs_evals",
        "steps",
        "rejected_steps",
    ];

    /// The values in the order of [`Metrics::NAMES`], nulls as `None`.
    pub fn values(&self) -> [Option<f64>; 46] {
        let c = self.crawl.as_ref();
        let crawl = |f: fn(&CrawlReport) -> Option<f64>| c.and_then(f);
        [
            self.decel_start_s,
            self.transition_start_s,
            self.transition_end_s,
            Some(self.slack_events_1 as f64),
            Some(self.slack_events_2 as f64),
            Some(self.slack_time_1_s),
            Some(self.slack_time_2_s),
            self.first_slack_s,
            Some(self.max_slack_duration_s),
            Some(self.max_slack_after_grace_s),
            Some(self.tension_min_1_n),
            Some(self.tension_max_1_n),
            Some(self.tension_min_2_n),
            Some(self.tension_max_2_n),
            self.stretch_min_1_m,
            self.stretch_min_2_m,
            self.settling_time_s,
            self.unsettled_since_s,
            Some(self.residual_accel_peak_g),
            Some(self.residual_accel_rms_g),
            Some(self.residual_accel_mean_g),
            self.residual_accel_qs_rms_g,
            self.residual_accel_vib_rms_g,
            self.residual_accel_rms_e4_g,
            self.residual_accel_rms_e3_g,
            self.residual_accel_rms_e2_g,
            self.residual_accel_rms_e1_g,
            Some(self.final_theta_deg),
            Some(self.final_eps_m),
            self.max_theta_after_transition_deg,
            Some(self.rhs_evals as f64),
            Some(self.steps as f64),
            Some(self.rejected_steps as f64),
            crawl(|r| Some(r.travel_m)),
            crawl(|r| r.theta_max_deg),
            crawl(|r| r.tension_min_n),
            self.crawl_stretch_min_m,
            crawl(|r| Some(r.slack_events as f64)),
            crawl(|r| r.reach_1pct_s),
            crawl(|r| r.reach_5pct_s),
            crawl(|r| r.overshoot_frac),
            crawl(|r| Some(r.targets_missed as f64)),
            crawl(|r| r.level_error_g),
            crawl(|r| Some(r.trim_moves as f64)),
            crawl(|r| r.trim_residual_g),
            crawl(|r| Some(if r.trim_converged { 1.0 } else { 0.0 })),
        ]
    }

    /// (name, value) of every metric, in column order.
    pub fn columns(&self) -> impl Iterator<Item = (&'static str, Option<f64>)> {
        Self::NAMES.into_iter().zip(self.values())
    }
}

impl serde::Serialize for Metrics {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = serializer.serialize_map(Some(Self::NAMES.len()))?;
        for (name, value) in self.columns() {
            match value {
                Some(v) if Self::COUNTS.contains(&name) => {
                    map.serialize_entry(name, &(v as u64))?
                }
                _ => map.serialize_entry(name, &value)?,
            }
        }
        map.end()
    }
}

/// Slack bookkeeping of one tether.
#[derive(Debug, Clone, Copy, Default)]
struct SlackLog {
    events: u32,
    total_s: f64,
    longest_s: f64,
    /// The longest of the episodes that began at or after the grace time.
    longest_after_grace_s: f64,
    onset_s: Option<f64>,
}

impl SlackLog {
    fn close(&mut self, t_s: f64, grace_s: f64) {
        if let Some(t0) = self.onset_s.take() {
            let d = t_s - t0;
            self.total_s += d;
            self.longest_s = self.longest_s.max(d);
            if t0 >= grace_s {
                self.longest_after_grace_s = self.longest_after_grace_s.max(d);
            }
        }
    }
}

/// The figures of the residual window.
#[derive(Debug, Clone, Copy)]
struct Residual {
    peak_g: f64,
    rms_g: f64,
    bands: Bands,
}

impl Residual {
    /// A run that never reached its window.
    const EMPTY: Residual = Residual {
        peak_g: 0.0,
        rms_g: f64::NAN,
        bands: Bands::EMPTY,
    };
}

/// How many quantities the extremes search watches: the two tensions, the two stretches and
/// theta (deg), in that order.
pub const WATCHED: usize = 5;

/// What a point inside a step must beat to move a record, per watched quantity: above
/// `high`, below `low`; `None` where no record is kept of that side now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bars {
    pub high: [Option<f64>; WATCHED],
    pub low: [Option<f64>; WATCHED],
}

/// The least stretch of each tether over a span of the run, counting only the instants that
/// can belong to a slack episode the span's flag judges: a taut tether, or one whose slack
/// began inside the span (slack that began before it is left out until it ends).
#[derive(Debug, Clone, Copy)]
struct StretchLow {
    min_m: [f64; 2],
    ignored: [bool; 2],
}

impl StretchLow {
    const EMPTY: StretchLow = StretchLow {
        min_m: [f64::INFINITY; 2],
        ignored: [false; 2],
    };

    fn observe(&mut self, counting: bool, stretch_m: [f64; 2]) {
        for (i, s) in stretch_m.into_iter().enumerate() {
            if counting && !self.ignored[i] {
                self.min_m[i] = self.min_m[i].min(s);
            }
        }
    }

    /// The record a point of tether i must come below to move it; `None` when it would not
    /// count.
    fn bar(&self, counting: bool, i: usize) -> Option<f64> {
        (counting && !self.ignored[i]).then_some(self.min_m[i])
    }

    fn least(&self, i: usize) -> Option<f64> {
        Some(self.min_m[i]).filter(|m| *m < f64::INFINITY)
    }
}

/// Accumulates [`Metrics`] from the points and events the simulation feeds it.
#[derive(Debug, Clone)]
pub struct MetricsAccumulator {
    slack: [SlackLog; 2],
    first_slack_s: Option<f64>,
    tension_min_n: [f64; 2],
    tension_max_n: [f64; 2],
    /// The stretch from `grace_s` on, and while the crawler moves (`crawling`).
    after_grace: StretchLow,
    grace_s: f64,
    while_crawling: StretchLow,
    crawling: bool,
    /// Last instant the settling criteria were exceeded, and whether they are now.
    last_exceed_s: f64,
    exceeding: bool,
    /// The last point within the tolerances before the excursion in progress, and the
    /// point of the last call.
    exceed_since_s: f64,
    settle_t_s: Option<f64>,
    /// The residual window's figures, once it is complete.
    residual: Residual,
    theta_limit_from_s: f64,
    max_theta_deg: Option<f64>,
    pub decel_start_s: Option<f64>,
    pub transition_start_s: Option<f64>,
    pub transition_end_s: Option<f64>,
}

impl MetricsAccumulator {
    /// `theta_limit_from_s`: when max |theta| starts counting (end of transition, or 0);
    /// `grace_s`: when the least stretch does.
    pub fn new(theta_limit_from_s: f64, grace_s: f64) -> Self {
        MetricsAccumulator {
            slack: [SlackLog::default(); 2],
            first_slack_s: None,
            tension_min_n: [f64::INFINITY; 2],
            tension_max_n: [f64::NEG_INFINITY; 2],
            after_grace: StretchLow::EMPTY,
            grace_s,
            while_crawling: StretchLow::EMPTY,
            crawling: false,
            last_exceed_s: 0.0,
            exceeding: false,
            exceed_since_s: 0.0,
            settle_t_s: None,
            residual: Residual::EMPTY,
            theta_limit_from_s,
            max_theta_deg: None,
            decel_start_s: None,
            transition_start_s: None,
            transition_end_s: None,
        }
    }

    /// A state the run passed through (step ends, events, samples, points inside steps).
    /// `theta_deg` is asked for only when max |theta| is being counted.
    pub fn observe(
        &mut self,
        t_s: f64,
        tension_n: [f64; 2],
        stretch_m: [f64; 2],
        theta_deg: impl FnOnce() -> f64,
    ) {
        for (i, t) in tension_n.into_iter().enumerate() {
            self.tension_min_n[i] = self.tension_min_n[i].min(t);
            self.tension_max_n[i] = self.tension_max_n[i].max(t);
        }
        self.after_grace.observe(t_s >= self.grace_s, stretch_m);
        self.while_crawling.observe(self.crawling, stretch_m);
        if t_s >= self.theta_limit_from_s {
            let theta = theta_deg().abs();
            self.max_theta_deg = Some(self.max_theta_deg.map_or(theta, |m| m.max(theta)));
        }
    }

    /// Whether the crawler moves at the points observed from now on (and at the slack onsets).
    pub fn set_crawling(&mut self, moving: bool) {
        self.crawling = moving;
    }

    /// The records a point observed at or before `t_s` must beat (see [`Bars`]).
    pub fn bars(&self, t_s: f64) -> Bars {
        let theta = (t_s >= self.theta_limit_from_s).then(|| {
            let m = self.max_theta_deg.unwrap_or(f64::NEG_INFINITY);
            (m, -m)
        });
        let stretch = |i: usize| {
            let g = self.after_grace.bar(t_s >= self.grace_s, i);
            let c = self.while_crawling.bar(self.crawling, i);
            // The laxer of the two: a point that beats either counts.
            match (g, c) {
                (Some(g), Some(c)) => Some(g.max(c)),
                (g, c) => g.or(c),
            }
        };
        let t = self.tension_max_n;
        let l = self.tension_min_n;
        Bars {
            high: [Some(t[0]), Some(t[1]), None, None, theta.map(|b| b.0)],
            low: [
                Some(l[0]),
                Some(l[1]),
                stretch(0),
                stretch(1),
                theta.map(|b| b.1),
            ],
        }
    }

    /// Moves the start of max-|theta| counting (known only once the transition is triggered).
    pub fn count_theta_from(&mut self, t_s: f64) {
        self.theta_limit_from_s = t_s;
        self.max_theta_deg = None;
    }

    /// The settling criterion at `t_s`: `exceeding` when some tolerance is exceeded.
    /// `crossing_s` is where it fell back below, when it did since the last call.
    pub fn settle(&mut self, t_s: f64, exceeding: bool, crossing_s: Option<f64>) {
        if let Some(tc) = crossing_s {
            self.last_exceed_s = tc;
        }
        if exceeding && !self.exceeding {
            self.exceed_since_s = self.settle_t_s.unwrap_or(t_s);
        }
        self.settle_t_s = Some(t_s);
        self.exceeding = exceeding;
        if self.exceeding {
            self.last_exceed_s = t_s;
        }
    }

    pub fn is_exceeding(&self) -> bool {
        self.exceeding
    }

    /// The residual window, once it is complete: the max and RMS of |a_lab| over its samples
    /// (NaN RMS for an empty window) and its bands.
    pub fn residual(&mut self, window: &Spectrum) {
        let abs_g = window
            .samples_g
            .iter()
            .map(|a| (a[0] * a[0] + a[1] * a[1]).sqrt());
        let (peak_g, sq_sum) = abs_g.fold((0.0_f64, 0.0), |(p, s), v| (p.max(v), s + v * v));
        let n = window.samples();
        self.residual = Residual {
            peak_g,
            rms_g: if n > 0 {
                (sq_sum / n as f64).sqrt()
            } else {
                f64::NAN
            },
            bands: window.bands(),
        };
    }

    pub fn event(&mut self, e: &Event) {
        match e.kind {
            EventKind::SlackOnset { tether } => {
                let i = tether as usize - 1;
                let log = &mut self.slack[i];
                log.events += 1;
                log.onset_s = Some(e.t_s);
                self.first_slack_s.get_or_insert(e.t_s);
                self.after_grace.ignored[i] = e.t_s < self.grace_s;
                self.while_crawling.ignored[i] = !self.crawling;
            }
            EventKind::SlackEnd { tether } => {
                let i = tether as usize - 1;
                self.slack[i].close(e.t_s, self.grace_s);
                self.after_grace.ignored[i] = false;
                self.while_crawling.ignored[i] = false;
            }
            EventKind::PhaseChange { .. } => {}
        }
    }

    /// Closes open slack episodes and writes the figures.
    pub fn finish(
        mut self,
        t_end_s: f64,
        final_theta_deg: f64,
        final_eps_m: f64,
        stats: super::integrator::Stats,
    ) -> Metrics {
        for log in &mut self.slack {
            log.close(t_end_s, self.grace_s);
        }
        let Residual {
            peak_g,
            rms_g,
            bands:
                Bands {
                    mean_g,
                    qs_rms_g,
                    vib_rms_g,
                    decade_rms_g: [e4, e3, e2, e1],
                },
        } = self.residual;
        Metrics {
            decel_start_s: self.decel_start_s,
            transition_start_s: self.transition_start_s,
            transition_end_s: self.transition_end_s,
            slack_events_1: self.slack[0].events,
            slack_events_2: self.slack[1].events,
            slack_time_1_s: self.slack[0].total_s,
            slack_time_2_s: self.slack[1].total_s,
            first_slack_s: self.first_slack_s,
            max_slack_duration_s: self.slack[0].longest_s.max(self.slack[1].longest_s),
            max_slack_after_grace_s: self.slack[0]
                .longest_after_grace_s
                .max(self.slack[1].longest_after_grace_s),
            tension_min_1_n: self.tension_min_n[0],
            tension_max_1_n: self.tension_max_n[0],
            tension_min_2_n: self.tension_min_n[1],
            tension_max_2_n: self.tension_max_n[1],
            stretch_min_1_m: self.after_grace.least(0),
            stretch_min_2_m: self.after_grace.least(1),
            settling_time_s: (!self.exceeding).then_some(self.last_exceed_s),
            unsettled_since_s: self.exceeding.then_some(self.exceed_since_s),
            residual_accel_peak_g: peak_g,
            residual_accel_rms_g: rms_g,
            residual_accel_mean_g: mean_g,
            residual_accel_qs_rms_g: qs_rms_g,
            residual_accel_vib_rms_g: vib_rms_g,
            residual_accel_rms_e4_g: e4,
            residual_accel_rms_e3_g: e3,
            residual_accel_rms_e2_g: e2,
            residual_accel_rms_e1_g: e1,
            final_theta_deg,
            final_eps_m,
            max_theta_after_transition_deg: self.max_theta_deg,
            rhs_evals: stats.rhs_evals,
            steps: stats.accepted_steps,
            rejected_steps: stats.rejected_steps,
            crawl_stretch_min_m: self
                .while_crawling
                .least(0)
                .into_iter()
                .chain(self.while_crawling.least(1))
                .reduce(f64::min),
            crawl: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_band_figures_are_metrics_under_their_columns_in_order() {
        // 5,000 s at 1 s: every band has bins, the 1e-4 decade too.
        let samples = (0..5_000)
            .map(|i| {
                [
                    1e-9 + 1e-10 * (i as f64 * 0.3).sin(),
                    1e-10 * (i as f64 * 0.01).cos(),
                ]
            })
            .collect();
        let window = Spectrum::of(0.0, 1.0, samples);
        let bands = window.bands();
        let mut acc = MetricsAccumulator::new(0.0, 0.0);
        acc.residual(&window);
        let m = acc.finish(1.0, 0.0, 0.0, Default::default());
        let names = bands.columns().map(|(name, _)| name);
        let found: Vec<_> = m.columns().filter(|(n, _)| names.contains(n)).collect();
        assert_eq!(found, bands.columns());
    }

    #[test]
    fn names_are_the_serialised_field_names_in_order() {
        let m = MetricsAccumulator::new(0.0, 0.0).finish(1.0, 0.0, 0.0, Default::default());
        let json = serde_json::to_value(&m).unwrap();
        let keys: Vec<&str> = json
            .as_object()
            .unwrap()
            .keys()
            .map(|k| k.as_str())
            .collect();
        let mut sorted_names = Metrics::NAMES.to_vec();
        sorted_names.sort_unstable();
        assert_eq!(keys, sorted_names, "serde_json sorts keys");
        for (name, value) in m.columns() {
            let j = &json[name];
            match value {
                Some(v) if v.is_finite() => assert_eq!(j.as_f64(), Some(v), "{name}"),
                _ => assert!(j.is_null(), "{name}"),
            }
        }
    }

    /// A point at `t` with unit tensions, stretches `s` and theta 0.
    fn at(acc: &mut MetricsAccumulator, t: f64, s: [f64; 2]) {
        acc.observe(t, [1.0, 1.0], s, || 0.0)
    }

    fn slack(t_s: f64, tether: u8, onset: bool) -> Event {
        let kind = if onset {
            EventKind::SlackOnset { tether }
        } else {
            EventKind::SlackEnd { tether }
        };
        Event { t_s, kind }
    }

    #[test]
    fn the_least_stretch_leaves_out_slack_that_began_before_the_grace_time() {
        let mut acc = MetricsAccumulator::new(0.0, 10.0);
        // Tether 1 slack from 5 s (before the grace) to 20 s, again from 30 s (after it).
        at(&mut acc, 4.0, [-0.9, 0.5]);
        acc.event(&slack(5.0, 1, true));
        at(&mut acc, 15.0, [-0.7, 0.6]);
        acc.event(&slack(20.0, 1, false));
        at(&mut acc, 25.0, [0.2, 0.7]);
        at(&mut acc, 30.0, [-0.001, 0.8]);
        acc.event(&slack(30.0, 1, true));
        at(&mut acc, 33.0, [-0.05, 0.8]);
        let m = acc.finish(36.0, 0.0, 0.0, Default::default());
        assert_eq!(m.stretch_min_1_m, Some(-0.05));
        assert_eq!(m.stretch_min_2_m, Some(0.6));
        // The episode after the grace, closed at the end: 6 s; the longest of all is 15 s.
        assert_eq!(m.max_slack_after_grace_s, 6.0);
        assert_eq!(m.max_slack_duration_s, 15.0);
        // Before the grace nothing counts.
        let short = MetricsAccumulator::new(0.0, 10.0).finish(5.0, 0.0, 0.0, Default::default());
        assert_eq!(short.stretch_min_1_m, None);
    }

    #[test]
    fn the_stretch_while_crawling_counts_only_slack_that_began_while_it_moved() {
        let mut acc = MetricsAccumulator::new(0.0, 0.0);
        at(&mut acc, 0.0, [-0.5, 0.5]);
        acc.event(&slack(1.0, 2, true));
        acc.set_crawling(true);
        // Tether 2 went slack before the move: its slack is left out until it ends.
        at(&mut acc, 2.0, [0.4, -0.3]);
        acc.event(&slack(3.0, 2, false));
        at(&mut acc, 4.0, [0.3, 0.2]);
        acc.event(&slack(5.0, 1, true));
        at(&mut acc, 6.0, [-0.01, 0.2]);
        acc.set_crawling(false);
        at(&mut acc, 7.0, [-0.6, 0.2]);
        let bars = acc.bars(7.0);
        assert_eq!(bars.low[2], Some(-0.6), "after the grace, not crawling");
        let m = acc.finish(8.0, 0.0, 0.0, Default::default());
        assert_eq!(m.crawl_stretch_min_m, Some(-0.01));
        let idle = MetricsAccumulator::new(0.0, 0.0).finish(1.0, 0.0, 0.0, Default::default());
        assert_eq!(idle.crawl_stretch_min_m, None);
    }
}
