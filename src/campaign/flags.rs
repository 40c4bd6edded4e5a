//! Failure flags of one case, from its metrics and its event list, with the thresholds of the
//! campaign's `[criteria]`.

use super::case::Flags;
use super::spec::Criteria;
use crate::physics::gcontrol::CrawlReport;
use crate::physics::metrics::Metrics;
use crate::physics::recorder::{Event, EventKind};

/// Slack episodes (onset, end) of both tethers; an episode still open at `t_end_s` ends there.
pub fn slack_episodes(events: &[Event], t_end_s: f64) -> Vec<(f64, f64)> {
    let mut open: [Option<f64>; 2] = [None; 2];
    let mut out = Vec::new();
    for e in events {
        match e.kind {
            EventKind::SlackOnset { tether } => open[tether as usize - 1] = Some(e.t_s),
            EventKind::SlackEnd { tether } => {
                if let Some(t0) = open[tether as usize - 1].take() {
                    out.push((t0, e.t_s));
                }
            }
            EventKind::PhaseChange { .. } => {}
        }
    }
    out.extend(open.into_iter().flatten().map(|t0| (t0, t_end_s)));
    out
}

/// Evaluates every flag. A NaN figure raises its flag: what cannot be shown to pass fails. The
/// crawler's flags are false in a run without the g-control (`m.crawl` is `None`).
pub fn evaluate(c: &Criteria, m: &Metrics, events: &[Event], t_end_s: f64) -> Flags {
    let flag_slack = slack_episodes(events, t_end_s).iter().any(|&(on, off)| {
        on >= c.slack_grace_s
            && (c.slack_max_duration_s == 0.0 || off - on > c.slack_max_duration_s)
    });
    let exceeds = |v: f64, limit: f64| v.is_nan() || v > limit;
    let crawled = |raised: fn(&CrawlReport) -> bool| m.crawl.as_ref().is_some_and(raised);
    Flags {
        flag_slack,
        flag_overtension: exceeds(m.tension_max_1_n.max(m.tension_max_2_n), c.overtension_n),
        // A run that ends before its transition does has no libration to judge (and is
        // unsettled).
        flag_libration: m
            .max_theta_after_transition_deg
            .is_some_and(|theta| exceeds(theta, c.libration_deg)),
        flag_unsettled: m.settling_time_s.is_none(),
        flag_microg: exceeds(m.residual_accel_rms_g, c.microg_g),
        flag_g_target: crawled(|r| r.targets_missed > 0),
        flag_crawl_slack: crawled(|r| r.slack_events > 0),
        // Also raised when the trim never made a check (a deployment that ended before its
        // transition did): it cannot be shown to have converged.
        flag_trim: crawled(|r| !r.trim_converged),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(t_s: f64, kind: EventKind) -> Event {
        Event { t_s, kind }
    }

    #[test]
    fn episodes_pair_onsets_with_ends_per_tether_and_close_at_the_end() {
        let events = [
            ev(1.0, EventKind::SlackOnset { tether: 1 }),
            ev(2.0, EventKind::SlackOnset { tether: 2 }),
            ev(4.0, EventKind::SlackEnd { tether: 1 }),
            ev(9.0, EventKind::SlackOnset { tether: 1 }),
        ];
        let mut ep = slack_episodes(&events, 10.0);
        ep.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert_eq!(ep, vec![(1.0, 4.0), (2.0, 10.0), (9.0, 10.0)]);
    }

    #[test]
    fn libration_is_judged_only_after_a_transition_that_ended() {
        use crate::physics::metrics::MetricsAccumulator;
        let c = Criteria::default();
        let limit = c.libration_deg;
        // Counting from t = 100 s: a run that ends at 50 s never starts counting.
        let run = |t_end_s: f64| {
            let mut acc = MetricsAccumulator::new(100.0, 0.0);
            for t in [0.0, 50.0, t_end_s] {
                acc.observe(t, [1.0, 1.0], [1.0, 1.0], || 2.0 * limit);
            }
            acc.finish(t_end_s, 0.0, 0.0, Default::default())
        };
        let short = run(50.0);
        assert_eq!(short.max_theta_after_transition_deg, None);
        assert!(!evaluate(&c, &short, &[], 50.0).flag_libration);
        let long = run(200.0);
        assert_eq!(long.max_theta_after_transition_deg, Some(2.0 * limit));
        assert!(evaluate(&c, &long, &[], 200.0).flag_libration);
    }

    /// The metrics of a quiet run (no other flag raised) with the crawler's report `crawl`.
    fn crawl_run(crawl: Option<CrawlReport>) -> Metrics {
        use crate::physics::metrics::MetricsAccumulator;
        let mut acc = MetricsAccumulator::new(0.0, 0.0);
        for t in [0.0, 100.0] {
            acc.observe(t, [1.0, 1.0], [1.0, 1.0], || 0.0);
        }
        let mut m = acc.finish(100.0, 0.0, 0.0, Default::default());
        m.settling_time_s = Some(0.0);
        m.residual_accel_rms_g = 0.0;
        m.crawl = crawl;
        m
    }

    #[test]
    fn the_crawler_s_flags_follow_its_report_and_are_false_without_it() {
        let c = Criteria::default();
        let flags = |crawl| evaluate(&c, &crawl_run(crawl), &[], 100.0);
        assert_eq!(flags(None), Flags::default());
        let good = CrawlReport {
            trim_converged: true,
            trim_residual_g: Some(1e-12),
            ..CrawlReport::default()
        };
        assert_eq!(flags(Some(good)), Flags::default());
        let missed = CrawlReport {
            targets_missed: 1,
            ..good
        };
        let slack = CrawlReport {
            slack_events: 2,
            ..good
        };
        let unconverged = CrawlReport {
            trim_converged: false,
            ..good
        };
        assert_eq!(flags(Some(missed)).raised(), "g_target");
        assert_eq!(flags(Some(slack)).raised(), "crawl_slack");
        assert_eq!(flags(Some(unconverged)).raised(), "trim");
        // A trim that never checked (no residual) has not converged either.
        let never = CrawlReport {
            trim_residual_g: None,
            ..unconverged
        };
        assert!(flags(Some(never)).flag_trim);
    }
}
