//! Extremes inside a step: the peaks and troughs of the tensions, the stretches and theta
//! located on the dense output, not read off the step ends.
//!
//! A step's ends give each watched quantity q its value and, by a difference along the
//! state's rate, its slope; the cubic Hermite through them places q's extrema inside the step.
//! Only where that cubic puts an extremum past the record it would have to beat is the dense
//! output read: Brent's minimisation from the cubic's extremum, every point it evaluates
//! observed as a state the run passed through. A step whose ends show no such extremum costs
//! one tether state and one theta at a point beside its end.

use crate::physics::constants::STATE_LEN;
use crate::physics::dynamics::{Mode, Model, TetherState};
use crate::physics::geometry::{attitude, State};
use crate::physics::metrics::{Bars, WATCHED};
use crate::physics::stepping::Integrator;

/// The slope of a watched quantity is the difference over this fraction of the step, along
/// the state's rate at the point (an estimate for the cubic that decides where to look).
const SLOPE_DT_FRAC: f64 = 1e-3;

/// Brent's search stops when the bracket is this fraction of the step (the value is then
/// within about q'' (1e-6 h)^2 / 2 of the extremum's: 1e-12 of q's change over the step).
const SEARCH_X_TOL: f64 = 1e-6;

/// The watched quantities at a point, in the order of [`WATCHED`]: the tensions as the
/// model gives them (zero in a slack tether), the stretches and theta (deg; 0 unless
/// `with_theta`, when no record of it is kept, which saves its arctangent).
pub(super) fn watched(ts: &TetherState, y: &State, with_theta: bool) -> [f64; WATCHED] {
    [
        ts.tension_n[0],
        ts.tension_n[1],
        ts.stretch_m[0],
        ts.stretch_m[1],
        if with_theta {
            attitude(y).theta_rad.to_degrees()
        } else {
            0.0
        },
    ]
}

/// The model and mode of a step, and whether theta is watched in it.
pub(super) type Watch<'m> = (&'m Model, &'m Mode, bool);

/// A step end seen by the search: its time, the watched quantities and their rates.
#[derive(Debug, Clone, Copy)]
pub(super) struct Probe {
    pub(super) t_s: f64,
    pub(super) q: [f64; WATCHED],
    pub(super) rate: [f64; WATCHED],
}

impl Probe {
    /// The probe at (t, y) with tether state `ts`, from the quantities at a point beside it,
    /// (t2, y2); theta is probed `with_theta` only.
    pub(super) fn beside(
        (model, mode, with_theta): Watch<'_>,
        (t, y, ts): (f64, &State, &TetherState),
        (t2, y2): (f64, &State),
    ) -> Probe {
        let q = watched(ts, y, with_theta);
        let q2 = watched(&model.tethers(mode, t2, y2), y2, with_theta);
        let dt = t2 - t;
        Probe {
            t_s: t,
            q,
            rate: std::array::from_fn(|k| (q2[k] - q[k]) / dt),
        }
    }

    /// The probe at (t, y) from the state's rate `dy` there; `h` is the step's length.
    pub(super) fn along(
        at: Watch<'_>,
        (t, y, ts): (f64, &State, &TetherState),
        dy: &State,
        h: f64,
    ) -> Probe {
        let dt = SLOPE_DT_FRAC * h;
        let y2: State = std::array::from_fn(|i| y[i] + dt * dy[i]);
        Probe::beside(at, (t, y, ts), (t + dt, &y2))
    }
}

/// Where the cubic Hermite through (0, s0, m0) and (1, s1, m1) (slopes per unit x) has its
/// interior extrema: each x in (0, 1) with its value and whether it is a maximum. Also where
/// the slack search looks for a dip inside a step ([`super::events`]).
pub(super) fn hermite_extrema(
    s0: f64,
    m0: f64,
    s1: f64,
    m1: f64,
) -> impl Iterator<Item = (f64, f64, bool)> {
    let value = move |x: f64| {
        let (x2, x3) = (x * x, x * x * x);
        (2.0 * x3 - 3.0 * x2 + 1.0) * s0
            + (x3 - 2.0 * x2 + x) * m0
            + (3.0 * x2 - 2.0 * x3) * s1
            + (x3 - x2) * m1
    };
    // H'(x) = A x^2 + B x + C; H''(x) = 2 A x + B.
    let qa = 6.0 * (s0 - s1) + 3.0 * (m0 + m1);
    let qb = 6.0 * (s1 - s0) - 4.0 * m0 - 2.0 * m1;
    let qc = m0;
    // NaN stands for no root (a negative discriminant gives two); the filter drops it.
    let roots = if qa.abs() < 1e-300 {
        [-qc / qb, f64::NAN]
    } else {
        let r = (qb * qb - 4.0 * qa * qc).sqrt();
        [(-qb - r) / (2.0 * qa), (-qb + r) / (2.0 * qa)]
    };
    roots
        .into_iter()
        .filter(|x| *x > 0.0 && *x < 1.0)
        .map(move |x| (x, value(x), 2.0 * qa * x + qb < 0.0))
}

/// Brent's minimisation (Brent 1973, "localmin") of `g` on [a, b] from the inner point x0,
/// to the bracket width `tol`; returns the least value found. Every evaluation is `g`'s to use.
fn brent_min(mut g: impl FnMut(f64) -> f64, (mut a, mut b): (f64, f64), x0: f64, tol: f64) -> f64 {
    const GOLD: f64 = 0.381_966_011_250_105_1;
    let (mut x, mut w, mut v) = (x0, x0, x0);
    let mut fx = g(x);
    let (mut fw, mut fv) = (fx, fx);
    let (mut d, mut e) = (0.0_f64, 0.0_f64);
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if (x - m).abs() <= 2.0 * tol - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol {
            // A parabola through x, w, v.
            let r = (x - w) * (fx - fv);
            let q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            let mut q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            if p.abs() < (0.5 * q * e).abs() && p > q * (a - x) && p < q * (b - x) {
                e = d;
                d = p / q;
                let u = x + d;
                if u - a < 2.0 * tol || b - u < 2.0 * tol {
                    d = if x < m { tol } else { -tol };
                }
                golden = false;
            }
        }
        if golden {
            e = if x < m { b - x } else { a - x };
            d = GOLD * e;
        }
        let u = if d.abs() >= tol {
            x + d
        } else {
            x + tol.copysign(d)
        };
        let fu = g(u);
        if fu <= fx {
            if u < x {
                b = x;
            } else {
                a = x;
            }
            (v, fv, w, fw, x, fx) = (w, fw, x, fx, u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv, w, fw) = (w, fw, u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    fx
}

/// Searches the last step of `ig`, from `a` to `b` (its start and the point it ends on), for
/// the extrema of the watched quantities that the cubic through the probes puts past `bars`,
/// and hands every point of the dense output it reads to `seen` (time, tether state, state).
pub(super) fn search_step<F>(
    ig: &mut Integrator<STATE_LEN>,
    f: &mut F,
    (model, mode, with_theta): Watch<'_>,
    (a, b): (&Probe, &Probe),
    bars: &Bars,
    seen: &mut dyn FnMut(f64, &TetherState, &State),
) where
    F: FnMut(f64, &State, &mut State) -> TetherState,
{
    let h = b.t_s - a.t_s;
    if h.is_nan() || h <= 0.0 {
        return;
    }
    for k in 0..WATCHED {
        let (m0, m1) = (h * a.rate[k], h * b.rate[k]);
        for (x, value, is_max) in hermite_extrema(a.q[k], m0, b.q[k], m1) {
            let bar = if is_max { bars.high[k] } else { bars.low[k] };
            let beats = match bar {
                Some(bar) if is_max => value > bar,
                Some(bar) => value < bar,
                None => false,
            };
            if !beats {
                continue;
            }
            let sign = if is_max { -1.0 } else { 1.0 };
            let g = |x: f64| {
                let t = a.t_s + x * h;
                let y = ig.dense(f, t);
                let ts = model.tethers(mode, t, &y);
                seen(t, &ts, &y);
                sign * watched(&ts, &y, with_theta)[k]
            };
            brent_min(g, (0.0, 1.0), x, SEARCH_X_TOL);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hermite_places_the_extremum_of_a_cubic_it_reproduces() {
        // q(x) = x (1 - x) (x + 1) = -x^3 + x: q(0) = 0, q'(0) = 1, q(1) = 0, q'(1) = -2; its
        // maximum is at x = 1/sqrt(3), 2 / (3 sqrt(3)).
        let e: Vec<_> = hermite_extrema(0.0, 1.0, 0.0, -2.0).collect();
        assert_eq!(e.len(), 1);
        let (x, v, is_max) = e[0];
        assert!((x - 3f64.sqrt().recip()).abs() < 1e-15 && is_max);
        assert!((v - 2.0 / (3.0 * 3f64.sqrt())).abs() < 1e-15);
        // A monotone step has none.
        assert_eq!(hermite_extrema(0.0, 1.0, 1.0, 1.0).count(), 0);
        // Flat (a slack tether's zero tension): none.
        assert_eq!(hermite_extrema(0.0, 0.0, 0.0, 0.0).count(), 0);
    }

    #[test]
    fn brent_finds_the_minimum_of_a_smooth_function_in_few_evaluations() {
        let mut evals = 0;
        let target = 0.3141592653589793;
        let g = |x: f64| {
            evals += 1;
            (x - target).powi(2) * (2.0 + x) + 1.0 - (3.0 * (x - target)).cos() * 0.1
        };
        let least = brent_min(g, (0.0, 1.0), 0.5, 1e-8);
        assert!((least - 0.9).abs() < 1e-14, "{least}");
        assert!(evals <= 20, "{evals} evaluations");
    }
}
