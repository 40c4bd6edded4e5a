//! The crossing search: state events located on the dense output of the step just taken.
//!
//! A slack onset or end is a sign change of a tether's stretch; the transition trigger is a sign
//! change of the law's trigger function (Eq. 42). Each is located by Illinois on the dense output
//! so that the integration can restart at it.

use super::extremes::hermite_extrema;
use super::options::EVENT_TIME_TOL_S;
use crate::physics::constants::STATE_LEN;
use crate::physics::control::Phase;
use crate::physics::dynamics::{Mode, Model, TetherState};
use crate::physics::geometry::{theta1_rate_rad_s, State};
use crate::physics::step_control::Tracked;
use crate::physics::stepping::Integrator;

/// A discrete change found inside a step.
#[derive(Debug, Clone, Copy)]
pub(super) enum Crossing {
    Slack(usize),
    Trigger,
}

/// Illinois (modified regula falsi) on the dense output: the first time in (ta, tb] where
/// `g` changes sign, returned on the far side of the root.
pub(super) fn locate<F, G>(ig: &mut Integrator<STATE_LEN>, f: &mut F, g: G, ta: f64, tb: f64) -> f64
where
    F: FnMut(f64, &State, &mut State) -> TetherState,
    G: Fn(f64, &State) -> f64,
{
    let (mut a, mut b) = (ta, tb);
    let ya = *ig.y_prev();
    // The bracket ends at the step's end, or inside the step (a sign change and back).
    let yb = ig.dense(f, tb);
    let (mut ga, mut gb) = (g(a, &ya), g(b, &yb));
    // The located instant is the first one on b's side. When b's value is not zero, a zero
    // counts on a's side: a step that starts on the root of the event that began it (where
    // g is exactly zero over a few ulps) then finds the next crossing, not its own start, and
    // the state it returns lies strictly past the root.
    let (a_negative, b_negative, b_strict) = (ga < 0.0, gb < 0.0, gb != 0.0);
    let reached = |g: f64| {
        if b_strict {
            g != 0.0 && (g < 0.0) == b_negative
        } else {
            g == 0.0 || (g < 0.0) != a_negative
        }
    };
    let mut side = 0;
    for _ in 0..200 {
        if b - a <= EVENT_TIME_TOL_S {
            break;
        }
        let mut t = (a * gb - b * ga) / (gb - ga);
        if !(t > a && t < b) {
            t = 0.5 * (a + b);
        }
        let gt = g(t, &ig.dense(f, t));
        if reached(gt) {
            b = t;
            gb = gt;
            if side == 1 {
                ga *= 0.5;
            }
            side = 1;
        } else {
            a = t;
            ga = gt;
            if side == -1 {
                gb *= 0.5;
            }
            side = -1;
        }
    }
    b
}

/// The stretch of tether i as the slack events see it: a value within rounding of zero (8 ulps
/// of the tether's length) is zero, so that the noise of the stretch around a root located a
/// moment ago is not taken for a new crossing (an onset and an end nanoseconds apart).
fn event_stretch(ts: &TetherState, i: usize) -> f64 {
    let s = ts.stretch_m[i];
    if s.abs() <= 8.0 * f64::EPSILON * ts.l_m[i] {
        0.0
    } else {
        s
    }
}

/// Whether a step may hide a sign change of a stretch and back: cheap tests on the stretches
/// at the step's ends, before the rates that [`interior_crossing`] needs are computed.
#[derive(Debug, Clone, Copy)]
pub(super) struct DipWatch {
    /// |stretch| at the start of the step to come; `None` after a restart.
    pub(super) start_m: Option<[f64; 2]>,
    /// A slowly forgotten maximum of |stretch| at the step ends since the tether last changed
    /// mode (x0.9 per step).
    reference_m: [f64; 2],
    /// The tether changed mode (or the run began) before this step: no reference yet.
    changed: [bool; 2],
}

impl DipWatch {
    pub(super) fn new() -> Self {
        DipWatch {
            start_m: None,
            reference_m: [0.0; 2],
            changed: [true; 2],
        }
    }

    /// For each tether, whether the step (|stretch| `a` at its start, `b` at its end) must be
    /// examined: the first step after the tether changed mode, and every step whose ends come
    /// below half the reference. An oscillation deep enough to reach zero inside a step shows
    /// ends that low in the steps around it (DOP853 takes several steps per period), so the
    /// steps whose ends stay near the recent maximum need no more.
    fn suspect(&mut self, a: [f64; 2], b: [f64; 2]) -> [bool; 2] {
        self.start_m = Some(b);
        [0, 1].map(|i| {
            let low = a[i].min(b[i]);
            let suspect = self.changed[i] || low < 0.5 * self.reference_m[i];
            self.reference_m[i] = b[i].max(0.9 * self.reference_m[i]);
            self.changed[i] = false;
            suspect
        })
    }

    /// Tether i changed mode: its reference starts again.
    pub(super) fn restart_tether(&mut self, i: usize) {
        self.reference_m[i] = 0.0;
        self.changed[i] = true;
    }
}

/// Where tether i's stretch may change sign and back inside the last step (ta, tb], whose
/// ends have the same sign: the cubic Hermite of the stretch through the values and rates at
/// the ends places its extremum; when that comes within a quarter of the ends' margin of zero
/// (or past it), the dense output is read at the extremum and beside it. Returns the first
/// instant found past zero, which ends the bracket of the crossing.
fn interior_crossing<F>(
    ig: &mut Integrator<STATE_LEN>,
    f: &mut F,
    (model, mode): (&Model, &Mode),
    ts_b: &TetherState,
    i: usize,
) -> Option<f64>
where
    F: FnMut(f64, &State, &mut State) -> TetherState,
{
    let (ta, tb) = (ig.t_prev(), ig.t());
    let (ya, yb) = (*ig.y_prev(), *ig.y());
    let ts_a = model.tethers(mode, ta, &ya);
    let rate_a = model.stretch_rates_m_s(mode, ta, &ya, &ts_a)[i];
    let rate_b = model.stretch_rates_m_s(mode, tb, &yb, ts_b)[i];
    let h = tb - ta;
    // Work with sign * stretch, positive at both ends (the start may sit on the root of the
    // event that began the step).
    let sign = if mode.slack[i] { -1.0 } else { 1.0 };
    let (s0, s1) = (sign * ts_a.stretch_m[i], sign * ts_b.stretch_m[i]);
    let (m0, m1) = (sign * h * rate_a, sign * h * rate_b);
    if !(s0 >= 0.0 && s1 > 0.0 && m0.is_finite() && m1.is_finite()) {
        return None;
    }
    let (x_min, least) = hermite_extrema(s0, m0, s1, m1)
        .map(|(x, value, _)| (x, value))
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    if least > 0.25 * s0.min(s1) {
        return None;
    }
    [x_min - 0.2, x_min, x_min + 0.2]
        .into_iter()
        .filter(|x| *x > 0.0 && *x < 1.0)
        .map(|x| ta + x * h)
        .find(|&t| sign * event_stretch(&model.tethers(mode, t, &ig.dense(f, t)), i) < 0.0)
}

/// The earliest state event inside the last step of `ig`, whose end state is `ts_b`: a slack
/// onset or end of either tether, or the transition trigger in deceleration.
///
/// Inlined into the step: as a call of its own, a nominal deployment took 2.8 % more
/// instructions than before the split (callgrind); inlined, 0.6 %.
#[inline]
pub(super) fn first_crossing<F>(
    ig: &mut Integrator<STATE_LEN>,
    f: &mut F,
    (model, mode): (&Model, &Mode),
    ts_b: &TetherState,
    dips: &mut DipWatch,
) -> Option<(f64, Crossing)>
where
    F: FnMut(f64, &State, &mut State) -> TetherState,
{
    let (ta, tb) = (ig.t_prev(), ig.t());
    let mut first: Option<(f64, Crossing)> = None;
    let abs_b = ts_b.stretch_m.map(f64::abs);
    let abs_a = dips
        .start_m
        .unwrap_or_else(|| model.tethers(mode, ta, ig.y_prev()).stretch_m.map(f64::abs));
    let suspect = dips.suspect(abs_a, abs_b);
    let stretch = |i: usize| move |t: f64, y: &State| event_stretch(&model.tethers(mode, t, y), i);
    for (i, suspect) in suspect.into_iter().enumerate() {
        let g = event_stretch(ts_b, i);
        let crossed = if mode.slack[i] { g > 0.0 } else { g < 0.0 };
        let bracket_end = if crossed {
            Some(tb)
        } else if suspect {
            interior_crossing(ig, f, (model, mode), ts_b, i)
        } else {
            None
        };
        if let Some(end) = bracket_end {
            let t = locate(ig, f, stretch(i), ta, end);
            if first.is_none_or(|(t0, _)| t < t0) {
                first = Some((t, Crossing::Slack(i)));
            }
        }
    }
    let law = &model.law;
    if mode.control.phase == Phase::Deceleration
        && law.trigger(tb, theta1_rate_rad_s(ig.y())) <= 0.0
    {
        let g = |t: f64, y: &State| law.trigger(t, theta1_rate_rad_s(y));
        let t = locate(ig, f, g, ta, tb);
        if first.is_none_or(|(t0, _)| t < t0) {
            first = Some((t, Crossing::Trigger));
        }
    }
    first
}
