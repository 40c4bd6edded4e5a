//! Signed margins of the failure flags: how far a case is from raising each flag, in the
//! flag's own units, negative when it is raised. The flags are derived from them
//! (`flags::evaluate`), so the two cannot disagree.
//!
//! A margin is `None` (null in the table) where its flag cannot be judged and is not raised:
//! libration in a run that ended before its transition did, the crawler's margins without
//! the crawler (or before it first moved). A margin whose figure cannot be computed (a NaN
//! residual, a trim that never checked) is -inf: what cannot be shown to pass fails, by no
//! known distance.

use super::spec::Criteria;
use crate::physics::metrics::Metrics;

/// The margins of one case (see the columns' documentation in `columns.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Margins {
    /// The least stretch of either tether after the grace time (m); with
    /// `slack_max_duration_s` D > 0 and a slack episode after the grace, that depth times
    /// (D - longest such episode) / D.
    pub margin_slack_m: Option<f64>,
    /// `overtension_n` - the peak tension of either tether (N).
    pub margin_overtension_n: Option<f64>,
    /// `libration_deg` - max |theta| after the transition (deg).
    pub margin_libration_deg: Option<f64>,
    /// The run's end - the settling time; unsettled: -(how long it has been outside its
    /// tolerances at the end) (s).
    pub margin_unsettled_s: Option<f64>,
    /// log10(`microg_g` / residual RMS micro-g) (decades).
    pub margin_microg_dex: Option<f64>,
    /// The least stretch of either tether while the crawler moves (m).
    pub margin_crawl_slack_m: Option<f64>,
    /// The trim's dead band - |averaged reading - target| at its last check (g).
    pub margin_trim_g: Option<f64>,
}

impl Margins {
    /// Column names, in order.
    pub const NAMES: [&'static str; 7] = [
        "margin_slack_m",
        "margin_overtension_n",
        "margin_libration_deg",
        "margin_unsettled_s",
        "margin_microg_dex",
        "margin_crawl_slack_m",
        "margin_trim_g",
    ];

    /// The margins that vary continuously with the inputs, which a rare-event method can
    /// follow toward their flag's boundary. Not `margin_unsettled_s`: a run that never
    /// settles from its start has the whole run as its margin, the same for all such runs
    /// (ties), and the settling time jumps when a late excursion crosses a tolerance. Not
    /// `margin_trim_g` either: the trim's last check jumps where it makes one move more or
    /// less. The flag `flag_g_target` (a count of changes of target never reached) has no
    /// margin.
    pub const CONTINUOUS: [&'static str; 5] = [
        "margin_slack_m",
        "margin_overtension_n",
        "margin_libration_deg",
        "margin_microg_dex",
        "margin_crawl_slack_m",
    ];

    /// The margin of the flag `flag` (`flag_slack` -> `margin_slack_m`); `None` for a flag
    /// without one.
    pub fn of_flag(flag: &str) -> Option<&'static str> {
        let stem = flag.strip_prefix("flag_")?;
        Self::NAMES.into_iter().find(|n| {
            let rest = n.strip_prefix("margin_");
            rest.and_then(|r| r.rsplit_once('_')).map(|(s, _unit)| s) == Some(stem)
        })
    }

    /// Whether the margin `name` is continuous (see [`Margins::CONTINUOUS`]).
    pub fn is_continuous(name: &str) -> bool {
        Self::CONTINUOUS.contains(&name)
    }

    /// The margins of a run with metrics `m` judged by `c`, ended at `t_end_s`.
    pub fn of(c: &Criteria, m: &Metrics, t_end_s: f64) -> Margins {
        let least = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        let crawl = m.crawl.as_ref();
        Margins {
            margin_slack_m: least(m.stretch_min_1_m, m.stretch_min_2_m)
                .map(|s| slack_margin_m(s, m.max_slack_after_grace_s, c.slack_max_duration_s)),
            margin_overtension_n: Some(c.overtension_n - m.tension_max_1_n.max(m.tension_max_2_n)),
            margin_libration_deg: m
                .max_theta_after_transition_deg
                .map(|t| c.libration_deg - t),
            margin_unsettled_s: Some(match (m.settling_time_s, m.unsettled_since_s) {
                (Some(settled_s), _) => t_end_s - settled_s,
                (None, Some(since_s)) => since_s - t_end_s,
                (None, None) => f64::NAN,
            }),
            margin_microg_dex: Some((c.microg_g / m.residual_accel_rms_g).log10()),
            margin_crawl_slack_m: crawl.and(m.crawl_stretch_min_m),
            margin_trim_g: crawl.map(|r| {
                r.trim_residual_g
                    .map_or(f64::NAN, |e| r.trim_dead_band_g - e)
            }),
        }
        .failing_nan()
    }

    /// Every NaN margin made -inf.
    fn failing_nan(self) -> Margins {
        let v = self
            .values()
            .map(|m| m.map(|v| if v.is_nan() { f64::NEG_INFINITY } else { v }));
        Margins {
            margin_slack_m: v[0],
            margin_overtension_n: v[1],
            margin_libration_deg: v[2],
            margin_unsettled_s: v[3],
            margin_microg_dex: v[4],
            margin_crawl_slack_m: v[5],
            margin_trim_g: v[6],
        }
    }

    /// The margins in the order of [`Margins::NAMES`].
    pub fn values(&self) -> [Option<f64>; 7] {
        [
            self.margin_slack_m,
            self.margin_overtension_n,
            self.margin_libration_deg,
            self.margin_unsettled_s,
            self.margin_microg_dex,
            self.margin_crawl_slack_m,
            self.margin_trim_g,
        ]
    }

    /// The margin called `name` (a column name); `None` for an unknown name or a null margin.
    pub fn get(&self, name: &str) -> Option<f64> {
        let k = Self::NAMES.iter().position(|n| *n == name)?;
        self.values()[k]
    }
}

/// The slack margin from the least stretch after the grace time `least_m`, the longest slack
/// episode begun after it `longest_s` and the allowed duration `allowed_s` (0: none allowed).
/// With an allowed duration, a slack run's margin is its depth scaled by how much of the
/// allowed duration its longest episode left: positive while every episode is shorter,
/// negative once one is longer, zero on both boundaries (no slack; exactly the allowed
/// duration).
fn slack_margin_m(least_m: f64, longest_s: f64, allowed_s: f64) -> f64 {
    if allowed_s > 0.0 && least_m < 0.0 {
        -least_m * (allowed_s - longest_s) / allowed_s
    } else {
        least_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::metrics::MetricsAccumulator;

    /// A quiet run of 100 s whose least stretches are `stretch_m` (after a 0 s grace), with
    /// longest slack episode `longest_s`.
    fn run(stretch_m: [f64; 2], longest_s: f64) -> Metrics {
        let mut acc = MetricsAccumulator::new(0.0, 0.0);
        acc.settle(0.0, false, None);
        for t in [0.0, 100.0] {
            acc.observe(t, [1.0, 1.0], stretch_m, || 0.5);
        }
        let mut m = acc.finish(100.0, 0.0, 0.0, Default::default());
        m.residual_accel_rms_g = 1e-10;
        m.max_slack_after_grace_s = longest_s;
        m
    }

    #[test]
    fn each_margin_reads_its_figure_against_its_limit() {
        let c = Criteria::default();
        let m = run([0.3, 0.2], 0.0);
        let g = Margins::of(&c, &m, 100.0);
        assert_eq!(g.get("margin_slack_m"), Some(0.2));
        assert_eq!(g.get("margin_overtension_n"), Some(c.overtension_n - 1.0));
        assert_eq!(g.get("margin_libration_deg"), Some(c.libration_deg - 0.5));
        assert_eq!(g.get("margin_unsettled_s"), Some(100.0));
        assert_eq!(
            g.get("margin_microg_dex"),
            Some((c.microg_g / 1e-10).log10())
        );
        assert_eq!(g.get("margin_trim_g"), None);
        assert_eq!(g.get("no_such_margin"), None);
        assert!(g.values().iter().flatten().all(|v| *v > 0.0), "{g:?}");
        let names: Vec<_> = Margins::NAMES
            .iter()
            .filter(|n| Margins::is_continuous(n))
            .collect();
        assert_eq!(names.len(), Margins::CONTINUOUS.len());
        assert!(!Margins::is_continuous("margin_unsettled_s"));
        assert!(!Margins::is_continuous("margin_trim_g"));
        assert_eq!(
            Margins::of_flag("flag_crawl_slack"),
            Some("margin_crawl_slack_m")
        );
        assert_eq!(Margins::of_flag("flag_slack"), Some("margin_slack_m"));
        assert_eq!(Margins::of_flag("flag_g_target"), None);
    }

    #[test]
    fn slack_is_its_depth_or_with_an_allowed_duration_the_share_of_it_left() {
        let mut c = Criteria::default();
        let slack = run([-0.4, 0.1], 3.0);
        let g = Margins::of(&c, &slack, 100.0);
        assert_eq!(g.margin_slack_m, Some(-0.4));
        c.slack_max_duration_s = 4.0;
        // 3 s of the 4 allowed: a quarter of the depth left.
        let g = Margins::of(&c, &slack, 100.0);
        assert_eq!(g.margin_slack_m, Some(0.1));
        let long = run([-0.4, 0.1], 6.0);
        let g = Margins::of(&c, &long, 100.0);
        assert_eq!(g.margin_slack_m, Some(-0.2));
        // Exactly the allowed duration passes (zero is not negative), as the flag always had
        // it: longer fails.
        let edge = run([-0.4, 0.1], 4.0);
        assert_eq!(Margins::of(&c, &edge, 100.0).margin_slack_m, Some(0.0));
        // Taut throughout: the least stretch, whatever is allowed.
        let taut = run([0.3, 0.2], 0.0);
        assert_eq!(Margins::of(&c, &taut, 100.0).margin_slack_m, Some(0.2));
    }

    #[test]
    fn an_unsettled_run_s_margin_is_minus_its_time_outside_and_a_nan_fails() {
        let c = Criteria::default();
        let mut acc = MetricsAccumulator::new(0.0, 0.0);
        for (t, exceeding) in [(0.0, true), (10.0, false), (60.0, false), (70.0, true)] {
            acc.settle(t, exceeding, None);
        }
        let mut m = acc.finish(100.0, 0.0, 0.0, Default::default());
        assert_eq!((m.settling_time_s, m.unsettled_since_s), (None, Some(60.0)));
        let g = Margins::of(&c, &m, 100.0);
        assert_eq!(g.margin_unsettled_s, Some(-40.0));
        // Exceeding from the start and never within: the whole run.
        let mut acc = MetricsAccumulator::new(0.0, 0.0);
        acc.settle(5.0, true, None);
        let m_start = acc.finish(100.0, 0.0, 0.0, Default::default());
        assert_eq!(
            Margins::of(&c, &m_start, 100.0).margin_unsettled_s,
            Some(-95.0)
        );
        m.residual_accel_rms_g = f64::NAN;
        let g = Margins::of(&c, &m, 100.0);
        assert_eq!(g.margin_microg_dex, Some(f64::NEG_INFINITY));
    }
}
