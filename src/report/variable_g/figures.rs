//! The crawl's time histories as figures, from the samples of one run: the lab's along-tether
//! acceleration against the g-control's target and its distance from it, the crawler's
//! position, the libration and the tensions. The campaign report's crawl panel draws the
//! acceleration and the position of its nominal case.

use crate::physics::recorder::Sample;
use crate::report::number;
use crate::report::plot::{Axis, Figure, Scale, Shape, BLUE, DARK, ORANGE, RED};

/// `f` of every sample against its time.
fn history(samples: &[Sample], f: impl Fn(&Sample) -> f64) -> Shape {
    Shape::Line(samples.iter().map(|s| (s.t_s, f(s))).collect())
}

fn against_time(title: &str, label: &str) -> Figure {
    Figure::new(
        title,
        Axis::linear("time (s)"),
        Axis::new(label, Scale::Linear),
    )
}

/// The true along-tether acceleration at the lab (toward the Station) and the target.
pub fn acceleration_figure(samples: &[Sample], who: &str) -> Figure {
    against_time(
        "Along-tether acceleration at the g-laboratory against the target",
        "along-tether acceleration a_along (g)",
    )
    .layer(
        history(samples, |s| s.g_target_g),
        ORANGE,
        "target of the g-control",
    )
    .layer(history(samples, |s| s.accel_along_across_g[0]), BLUE, who)
}

/// How far the lab's true along-tether acceleration is from the target, on a log scale: what
/// the trim leaves, against its dead band.
pub fn error_figure(samples: &[Sample], dead_band_g: f64) -> Figure {
    Figure::new(
        "Along-tether acceleration at the g-laboratory: distance from the target",
        Axis::linear("time (s)"),
        Axis::new("|a_along - target| (g)", Scale::Log),
    )
    .layer(
        history(samples, |s| {
            (s.accel_along_across_g[0] - s.g_target_g).abs()
        }),
        BLUE,
        "true along-tether a_lab",
    )
    .layer(
        Shape::HLine(dead_band_g),
        RED,
        &format!("the trim's dead band, {} g", number(dead_band_g)),
    )
}

/// The crawler's displacement s along the tether (toward the end platform) from where the
/// run started.
pub fn position_figure(samples: &[Sample], who: &str) -> Figure {
    against_time(
        "Crawler position along the tether",
        "crawler displacement s toward the end platform (m)",
    )
    .layer(history(samples, |s| s.crawl_m), BLUE, who)
}

/// The libration angle.
pub fn libration_figure(samples: &[Sample]) -> Figure {
    against_time("Libration angle", "libration angle θ (deg)").layer(
        history(samples, |s| s.theta_deg),
        BLUE,
        "",
    )
}

/// The tensions in both tethers.
pub fn tensions_figure(samples: &[Sample]) -> Figure {
    against_time("Tensions in the tethers", "tension (N)")
        .layer(history(samples, |s| s.tension_n[0]), BLUE, "tether 1 T1")
        .layer(history(samples, |s| s.tension_n[1]), DARK, "tether 2 T2")
}
