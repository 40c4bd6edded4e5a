//! Failure flags of one case, from its metrics, with the thresholds of the campaign's
//! `[criteria]`: each flag is its margin's sign ([`Margins::flags`]).

use super::case::Flags;
use super::margins::Margins;
use super::spec::Criteria;
use crate::physics::metrics::Metrics;

/// Evaluates every margin and, from them, every flag, for a run that ended at `t_end_s`. A NaN
/// figure raises its flag: what cannot be shown to pass fails. The crawler's flags are false
/// in a run without the g-control (`m.crawl` is `None`).
pub fn evaluate(c: &Criteria, m: &Metrics, t_end_s: f64) -> (Flags, Margins) {
    let margins = Margins::of(c, m, t_end_s);
    (of_margins(&margins, m), margins)
}

/// The flags: each raised when its margin is negative (or NaN), not when it is null;
/// `flag_g_target` from the crawler's count of targets missed, which has no margin.
pub fn of_margins(g: &Margins, m: &Metrics) -> Flags {
    let raised = |margin: Option<f64>| margin.is_some_and(|v| v < 0.0 || v.is_nan());
    Flags {
        flag_slack: raised(g.margin_slack_m),
        flag_overtension: raised(g.margin_overtension_n),
        flag_libration: raised(g.margin_libration_deg),
        flag_unsettled: raised(g.margin_unsettled_s),
        flag_microg: raised(g.margin_microg_dex),
        flag_g_target: m.crawl.as_ref().is_some_and(|r| r.targets_missed > 0),
        flag_crawl_slack: raised(g.margin_crawl_slack_m),
        flag_trim: raised(g.margin_trim_g),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::gcontrol::CrawlReport;

    #[test]
    fn a_flag_is_raised_by_a_negative_or_nan_margin_and_not_by_zero_or_null() {
        let m = crawl_run(None, None);
        let with = |v: Option<f64>| Margins {
            margin_slack_m: v,
            margin_microg_dex: Some(1.0),
            ..Margins::default()
        };
        let slack = |v| of_margins(&with(v), &m).flag_slack;
        assert!(slack(Some(-1e-300)) && slack(Some(f64::NEG_INFINITY)) && slack(Some(f64::NAN)));
        assert!(!slack(Some(0.0)) && !slack(Some(-0.0)) && !slack(Some(2.0)) && !slack(None));
        assert_eq!(of_margins(&with(None), &m).raised(), "none");
    }

    #[test]
    fn every_flag_but_g_target_has_its_margin_in_order() {
        let names: Vec<_> = Flags::NAMES
            .iter()
            .filter_map(|f| Margins::of_flag(f))
            .collect();
        assert_eq!(names, Margins::NAMES);
        assert_eq!(Margins::of_flag("flag_g_target"), None);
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
        assert!(!evaluate(&c, &short, 50.0).0.flag_libration);
        let long = run(200.0);
        assert_eq!(long.max_theta_after_transition_deg, Some(2.0 * limit));
        assert!(evaluate(&c, &long, 200.0).0.flag_libration);
    }

    /// The metrics of a quiet run (no other flag raised) with the crawler's report `crawl`
    /// and the least stretch while it moved `crawl_stretch_m`.
    fn crawl_run(crawl: Option<CrawlReport>, crawl_stretch_m: Option<f64>) -> Metrics {
        use crate::physics::metrics::MetricsAccumulator;
        let mut acc = MetricsAccumulator::new(0.0, 0.0);
        for t in [0.0, 100.0] {
            acc.observe(t, [1.0, 1.0], [1.0, 1.0], || 0.0);
        }
        let mut m = acc.finish(100.0, 0.0, 0.0, Default::default());
        m.settling_time_s = Some(0.0);
        m.residual_accel_rms_g = 0.0;
        m.crawl = crawl;
        m.crawl_stretch_min_m = crawl_stretch_m;
        m
    }

    #[test]
    fn the_crawler_s_flags_follow_its_margins_and_are_false_without_it() {
        let c = Criteria::default();
        let judge = |crawl, stretch| evaluate(&c, &crawl_run(crawl, stretch), 100.0);
        let flags = |crawl, stretch| judge(crawl, stretch).0;
        assert_eq!(flags(None, None), Flags::default());
        assert_eq!(judge(None, None).1.margin_trim_g, None);
        let good = CrawlReport {
            trim_converged: true,
            trim_residual_g: Some(1e-12),
            trim_dead_band_g: 1e-9,
            ..CrawlReport::default()
        };
        assert_eq!(flags(Some(good), Some(0.5)), Flags::default());
        // Never moved: no stretch while crawling, no flag.
        assert_eq!(flags(Some(good), None), Flags::default());
        let missed = CrawlReport {
            targets_missed: 1,
            ..good
        };
        let unconverged = CrawlReport {
            trim_converged: false,
            trim_residual_g: Some(2e-9),
            ..good
        };
        assert_eq!(flags(Some(missed), Some(0.5)).raised(), "g_target");
        assert_eq!(flags(Some(good), Some(-0.01)).raised(), "crawl_slack");
        assert_eq!(
            judge(Some(good), Some(-0.01)).1.margin_crawl_slack_m,
            Some(-0.01)
        );
        assert_eq!(flags(Some(unconverged), Some(0.5)).raised(), "trim");
        let trim_margin = judge(Some(unconverged), Some(0.5)).1.margin_trim_g.unwrap();
        assert!((trim_margin + 1e-9).abs() < 1e-24, "{trim_margin}");
        // A trim that never checked (no residual) has not converged either.
        let never = CrawlReport {
            trim_residual_g: None,
            ..unconverged
        };
        assert!(flags(Some(never), Some(0.5)).flag_trim);
        assert_eq!(
            judge(Some(never), Some(0.5)).1.margin_trim_g,
            Some(f64::NEG_INFINITY)
        );
    }
}
