//! What DOP853 and DOPRI5 share: the current point and the last step, the step-size proposal
//! and its control (Hairer's, without Lund stabilisation), the counters, the tolerances and
//! the errors; the first step as Hairer's `hinit` chooses it.

/// Counters of the work done, for metrics and benchmarks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stats {
    /// Evaluations made to step (and restart): the same whatever is sampled.
    pub rhs_evals: u64,
    /// Evaluations made for dense output (events, samples, traces).
    pub dense_evals: u64,
    pub accepted_steps: u64,
    pub rejected_steps: u64,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntegratorError {
    #[error(
        "step size {h_s:.3e} s fell below the minimum at t = {t_s:.3} s (stiff or singular \
         dynamics)"
    )]
    StepTooSmall { t_s: f64, h_s: f64 },
    #[error(
        "{count} successive rejected steps at t = {t_s:.3} s (state not finite or error \
         uncontrollable)"
    )]
    TooManyRejections { t_s: f64, count: u32 },
    #[error("state is not finite at t = {t_s:.3} s")]
    NotFinite { t_s: f64 },
}

/// Error tolerances: relative, and absolute per component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances<const N: usize> {
    pub rtol: f64,
    pub atol: [f64; N],
}

/// The step-size controller's safety factor (Hairer's 0.9).
const SAFETY: f64 = 0.9;
/// Successive rejected attempts after which a step gives up.
const MAX_REJECTIONS: u32 = 60;

/// A method's step-size control: the error's root (1/order) and how far a step may shrink
/// (`min_factor`) or grow (`max_factor`) at once.
pub(super) struct Control {
    pub root: fn(f64) -> f64,
    pub min_factor: f64,
    pub max_factor: f64,
}

/// The state every method carries between steps.
#[derive(Debug, Clone)]
pub struct Track<const N: usize> {
    pub(super) t: f64,
    pub(super) y: [f64; N],
    pub(super) tol: Tolerances<N>,
    pub(super) h_max: f64,
    /// Proposed size of the next step.
    pub(super) h: f64,
    pub(super) t_old: f64,
    pub(super) h_last: f64,
    pub(super) y_old: [f64; N],
    pub(super) last_rejected: bool,
    pub(super) stats: Stats,
}

impl<const N: usize> Track<N> {
    /// At (t0, y0), no step taken and none proposed yet.
    pub(super) fn new(t0: f64, y0: [f64; N], tol: Tolerances<N>, h_max: f64) -> Self {
        Track {
            t: t0,
            y: y0,
            tol,
            h_max,
            h: 0.0,
            t_old: t0,
            h_last: 0.0,
            y_old: y0,
            last_rejected: false,
            stats: Stats::default(),
        }
    }

    /// atol_i + rtol max(|a|, |b|).
    #[inline(always)]
    pub(super) fn scale(&self, i: usize, a: f64, b: f64) -> f64 {
        self.tol.atol[i] + self.tol.rtol * a.abs().max(b.abs())
    }

    /// The size of the next attempt and the time it ends at: the proposal, or what lands on
    /// `t_limit` exactly when the proposal would pass it.
    #[inline(always)]
    pub(super) fn attempt(&self, t_limit: f64) -> Result<(f64, f64), IntegratorError> {
        let remaining = t_limit - self.t;
        let mut h = self.h.min(self.h_max);
        let lands = h >= remaining * (1.0 - 1e-12);
        if lands {
            h = remaining;
        }
        if h < 1e-12 * self.t.abs().max(1.0) {
            return Err(IntegratorError::StepTooSmall {
                t_s: self.t,
                h_s: h,
            });
        }
        Ok((h, if lands { t_limit } else { self.t + h }))
    }

    /// Takes the step of size `h` to (t_new, y_new), whose error norm `err` is at most 1, and
    /// proposes the next.
    #[inline(always)]
    pub(super) fn accept(&mut self, c: &Control, err: f64, h: f64, t_new: f64, y_new: [f64; N]) {
        // dop853.f's fac = err^(1/order) / safety, the step divided by it.
        let fac = ((c.root)(err) / SAFETY).clamp(1.0 / c.max_factor, 1.0 / c.min_factor);
        let mut h_new = h / fac;
        if self.last_rejected {
            h_new = h_new.min(h);
        }
        self.t_old = self.t;
        self.y_old = self.y;
        self.h_last = h;
        self.t = t_new;
        self.y = y_new;
        self.h = h_new;
        self.last_rejected = false;
        self.stats.accepted_steps += 1;
    }

    /// Rejects the attempt of size `h` with error norm `err` (more than 1, or not finite: a
    /// NaN state shrinks the step as much as allowed), and gives up after too many in a row.
    pub(super) fn reject(
        &mut self,
        c: &Control,
        err: f64,
        h: f64,
        rejections: &mut u32,
    ) -> Result<(), IntegratorError> {
        let shrink = if err.is_finite() {
            ((c.root)(err) / SAFETY).min(1.0 / c.min_factor)
        } else {
            1.0 / c.min_factor
        };
        self.h = h / shrink;
        self.last_rejected = true;
        self.stats.rejected_steps += 1;
        *rejections += 1;
        if *rejections >= MAX_REJECTIONS {
            return Err(IntegratorError::TooManyRejections {
                t_s: self.t,
                count: *rejections,
            });
        }
        Ok(())
    }

    /// Moves to (t, y), forgetting the last step (no dense output across a restart); the
    /// proposal is kept.
    pub(super) fn move_to(&mut self, t: f64, y: [f64; N]) {
        self.t = t;
        self.y = y;
        self.t_old = t;
        self.y_old = y;
        self.h_last = 0.0;
    }
}

/// The accessors every method has, through its [`Track`].
pub trait Tracked<const N: usize> {
    fn track(&self) -> &Track<N>;
    fn track_mut(&mut self) -> &mut Track<N>;

    fn t(&self) -> f64 {
        self.track().t
    }
    fn y(&self) -> &[f64; N] {
        &self.track().y
    }
    /// Start of the last accepted step.
    fn t_prev(&self) -> f64 {
        self.track().t_old
    }
    fn y_prev(&self) -> &[f64; N] {
        &self.track().y_old
    }
    fn stats(&self) -> Stats {
        self.track().stats
    }
    /// Changes the tolerances from the next step on.
    fn set_tolerances(&mut self, tol: Tolerances<N>) {
        self.track_mut().tol = tol;
    }
    /// Changes the largest step allowed from the next step on.
    fn set_max_step(&mut self, h_max: f64) {
        self.track_mut().h_max = h_max;
    }
}

/// The RMS norm of `v` scaled by the tolerances at `y`.
fn rms<const N: usize>(tol: &Tolerances<N>, v: &[f64; N], y: &[f64; N]) -> f64 {
    let s: f64 = (0..N)
        .map(|i| (v[i] / (tol.atol[i] + tol.rtol * y[i].abs())).powi(2))
        .sum();
    (s / N as f64).sqrt()
}

/// The first step of a method of order `order` from (t, y) where f = `f0`, as Hairer's `hinit`
/// chooses it (one evaluation, counted in `stats`), at most `h_max`.
pub(super) fn initial_step<F, R, const N: usize>(
    f: &mut F,
    (t, y, f0): (f64, &[f64; N], &[f64; N]),
    tol: &Tolerances<N>,
    h_max: f64,
    order: i32,
    stats: &mut Stats,
) -> f64
where
    F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
{
    let d0 = rms(tol, y, y);
    let d1 = rms(tol, f0, y);
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    let h0 = h0.min(h_max);
    let mut y1 = [0.0; N];
    for i in 0..N {
        y1[i] = y[i] + h0 * f0[i];
    }
    let mut f1 = [0.0; N];
    f(t + h0, &y1, &mut f1);
    stats.rhs_evals += 1;
    let mut df = [0.0; N];
    for i in 0..N {
        df[i] = f1[i] - f0[i];
    }
    let d2 = rms(tol, &df, y) / h0;
    let h1 = if d1 <= 1e-15 && d2 <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / d1.max(d2)).powf(1.0 / f64::from(order))
    };
    (100.0 * h0).min(h1).min(h_max)
}
