//! Dormand-Prince 8(5,3) ("DOP853", Hairer, Norsett & Wanner, Solving ODEs I) with its 7th-order
//! dense output, on a fixed-size state with no allocation. Coefficients as in Hairer's
//! `dop853.f`; step control and error norm as in SciPy's `DOP853`.
//!
//! The dense output costs three extra right-hand-side evaluations per step, so it is built
//! lazily: only for steps in which an event or a sample needs it.
//!
//! The stage sums are fused multiply-adds (`mul_add`, exactly rounded). Where the CPU has AVX2
//! and FMA, the step and the right-hand side inlined into it are compiled for them (chosen at
//! run time, so the binary still runs anywhere); elsewhere the same arithmetic runs on the
//! portable path, slower (a software `fma` on x86-64 without FMA). On one machine both paths
//! give the same numbers bit for bit; across machines the C library may pick other builds of
//! `exp`, `atan` and `cos`, as it always could.

use super::step_control::{initial_step, Control, Track, Tracked};
pub use super::step_control::{IntegratorError, Stats, Tolerances};
use super::tableau::{C, D, E3, E5, STAGES};

/// The largest |h lambda| to which a step is held for the fastest mode of the system, inside
/// the stability region of this tableau with a margin for every mode from undamped (lambda on
/// the imaginary axis, where the region ends at |h lambda| = 5.96) to overdamped (6.39 on the
/// negative real axis): |R(h lambda)| is at most 0.83 there (tested below).
pub const STABLE_H_LAMBDA: f64 = 5.0;

/// Step control of Hairer's `dop853.f` (its defaults: no Lund stabilisation, which measured
/// 25 % more steps on the nominal deployment): the step may shrink to 1/3 or grow sixfold.
const CONTROL: Control = Control {
    root: eighth_root,
    min_factor: 0.333,
    max_factor: 6.0,
};

/// The integrator: current point, last step (for dense output) and step-size proposal.
#[derive(Debug, Clone)]
pub struct Dop853<const N: usize> {
    track: Track<N>,
    /// f(t, y) at the current point.
    f_now: [f64; N],
    /// Stages of the last attempt: k[0] = f(t_old, y_old), k[1..12] inner stages, k[12] = f(t, y), k[13..16] the
    /// extra stages of the dense output.
    k: [[f64; N]; 16],
    dense_ready: bool,
    dense: [[f64; N]; 7],
    /// Step on the AVX2+FMA copy of the code (the CPU has both).
    fused: bool,
}

impl<const N: usize> Tracked<N> for Dop853<N> {
    fn track(&self) -> &Track<N> {
        &self.track
    }
    fn track_mut(&mut self) -> &mut Track<N> {
        &mut self.track
    }
}

impl<const N: usize> Dop853<N> {
    /// Starts at (t0, y0) with an initial step chosen as in Hairer's `hinit`.
    pub fn new<F, R>(f: &mut F, t0: f64, y0: [f64; N], tol: Tolerances<N>, h_max: f64) -> Self
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        let mut me = Dop853 {
            track: Track::new(t0, y0, tol, h_max),
            f_now: [0.0; N],
            k: [[0.0; N]; 16],
            dense_ready: false,
            dense: [[0.0; N]; 7],
            fused: fused_available(),
        };
        f(t0, &y0, &mut me.f_now);
        me.track.stats.rhs_evals += 1;
        me.track.h = me.first_step(f);
        me
    }

    /// f at the start and at the end of the last accepted step (its first and last stages).
    pub fn slopes(&self) -> (&[f64; N], &[f64; N]) {
        (&self.k[0], &self.f_now)
    }

    /// Steps on the portable copy of the code even where AVX2 and FMA are present (for checking
    /// that both give the same numbers).
    pub fn portable(mut self) -> Self {
        self.fused = false;
        self
    }

    /// The step `hinit` chooses at the current point (one evaluation).
    pub(super) fn first_step<F, R>(&mut self, f: &mut F) -> f64
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        let tr = &mut self.track;
        let start = (tr.t, &tr.y, &self.f_now);
        initial_step(f, start, &tr.tol, tr.h_max, 8, &mut tr.stats)
    }

    /// y + h sum_j a_j k_j over the listed nonzero coefficients.
    #[inline(always)]
    fn combine(base: &[f64; N], h: f64, k: &[[f64; N]; 16], terms: &[(usize, f64)]) -> [f64; N] {
        let mut out = *base;
        for &(j, a) in terms {
            let ha = h * a;
            for i in 0..N {
                out[i] = ha.mul_add(k[j][i], out[i]);
            }
        }
        out
    }

    /// Takes one accepted step, never beyond `t_limit` (it lands on `t_limit` exactly when the
    /// proposal would pass it). Rejected attempts are retried with a smaller step. Returns what
    /// `f` returned at the step's end, f(t, y) of the new point (first same as last), so that the
    /// caller need not evaluate it again.
    pub fn step<F, R>(&mut self, f: &mut F, t_limit: f64) -> Result<R, IntegratorError>
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        #[cfg(target_arch = "x86_64")]
        if self.fused {
            // SAFETY: `fused` is set only when the CPU reports AVX2 and FMA.
            return unsafe { self.step_fused(f, t_limit) };
        }
        self.step_any(f, t_limit)
    }

    /// [`Self::step_any`] compiled for AVX2 and FMA, with `f` inlined into it.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn step_fused<F, R>(&mut self, f: &mut F, t_limit: f64) -> Result<R, IntegratorError>
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        self.step_any(f, t_limit)
    }

    /// The step itself, inlined into each copy.
    #[inline(always)]
    fn step_any<F, R>(&mut self, f: &mut F, t_limit: f64) -> Result<R, IntegratorError>
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        let mut rejections = 0;
        loop {
            let (h, t_new) = self.track.attempt(t_limit)?;
            // Stages are built in place; k[0] = f(t, y) is the last stage of the previous step
            // (first same as last).
            self.k[0] = self.f_now;
            // Unrolled so that every row of the tableau is a constant the compiler folds in.
            macro_rules! stages {
                ($($s:literal)*) => {$(
                    let ys = Self::combine(&self.track.y, h, &self.k, STAGES[$s]);
                    f(self.track.t + C[$s] * h, &ys, &mut self.k[$s]);
                )*};
            }
            stages!(1 2 3 4 5 6 7 8 9 10 11);
            let y_new = Self::combine(&self.track.y, h, &self.k, STAGES[12]);
            // The last stage is f at the step's end as it is stored (first same as last).
            let last = f(t_new, &y_new, &mut self.k[12]);
            self.track.stats.rhs_evals += 12;

            let err = self.error_norm(h, &y_new);
            if err <= 1.0 {
                self.track.accept(&CONTROL, err, h, t_new, y_new);
                self.f_now = self.k[12];
                self.dense_ready = false;
                return Ok(last);
            }
            self.track.reject(&CONTROL, err, h, &mut rejections)?;
        }
    }

    /// SciPy's DOP853 norm: combines the 5th- and 3rd-order estimates (Hairer's `err`).
    #[inline(always)]
    fn error_norm(&self, h: f64, y_new: &[f64; N]) -> f64 {
        let zero = [0.0; N];
        let a5 = Self::combine(&zero, 1.0, &self.k, E5);
        let a3 = Self::combine(&zero, 1.0, &self.k, E3);
        // The divisions in a loop of their own, which the compiler vectorises; the sums
        // keep their order.
        let mut inv = [0.0; N];
        for (i, v) in inv.iter_mut().enumerate() {
            *v = 1.0 / self.track.scale(i, self.track.y[i], y_new[i]);
        }
        let (mut e5, mut e3) = (0.0, 0.0);
        for i in 0..N {
            e5 += (a5[i] * inv[i]) * (a5[i] * inv[i]);
            e3 += (a3[i] * inv[i]) * (a3[i] * inv[i]);
        }
        if e5 == 0.0 && e3 == 0.0 {
            return 0.0;
        }
        let denom = e5 + 0.01 * e3;
        h.abs() * e5 / (denom * N as f64).sqrt()
    }

    /// Builds the interpolant of the last accepted step (three extra RHS evaluations).
    fn prepare_dense<F, R>(&mut self, f: &mut F)
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        #[cfg(target_arch = "x86_64")]
        if self.fused {
            // SAFETY: `fused` is set only when the CPU reports AVX2 and FMA.
            return unsafe { self.prepare_dense_fused(f) };
        }
        self.prepare_dense_any(f)
    }

    /// [`Self::prepare_dense_any`] compiled for AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn prepare_dense_fused<F, R>(&mut self, f: &mut F)
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        self.prepare_dense_any(f)
    }

    /// The interpolant itself, inlined into each copy.
    #[inline(always)]
    fn prepare_dense_any<F, R>(&mut self, f: &mut F)
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        if self.dense_ready {
            return;
        }
        let h = self.track.h_last;
        for s in 13..16 {
            let ys = Self::combine(&self.track.y_old, h, &self.k, STAGES[s]);
            let mut out = [0.0; N];
            f(self.track.t_old + C[s] * h, &ys, &mut out);
            self.k[s] = out;
        }
        self.track.stats.dense_evals += 3;
        for i in 0..N {
            let dy = self.track.y[i] - self.track.y_old[i];
            self.dense[0][i] = dy;
            self.dense[1][i] = h * self.k[0][i] - dy;
            self.dense[2][i] = 2.0 * dy - h * (self.k[12][i] + self.k[0][i]);
        }
        for (r, row) in D.iter().enumerate() {
            let v = Self::combine(&[0.0; N], h, &self.k, row);
            self.dense[3 + r] = v;
        }
        self.dense_ready = true;
    }

    /// The state at `t` inside the last accepted step, from the 7th-order interpolant.
    pub fn dense<F, R>(&mut self, f: &mut F, t: f64) -> [f64; N]
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        if t == self.track.t {
            return self.track.y;
        }
        self.prepare_dense(f);
        let x = (t - self.track.t_old) / self.track.h_last;
        let x1 = 1.0 - x;
        let d = &self.dense;
        let mut out = [0.0; N];
        for i in 0..N {
            let v = d[5][i] + x * d[6][i];
            let v = d[4][i] + x1 * v;
            let v = d[3][i] + x * v;
            let v = d[2][i] + x1 * v;
            let v = d[1][i] + x * v;
            let v = d[0][i] + x1 * v;
            out[i] = self.track.y_old[i] + x * v;
        }
        out
    }

    /// Moves the integrator to (t, y), typically an event, and re-evaluates f there. The step
    /// proposal is kept; the last step is forgotten (no dense output across a restart).
    pub fn restart<F, R>(&mut self, f: &mut F, t: f64, y: [f64; N])
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        self.track.move_to(t, y);
        f(t, &y, &mut self.f_now);
        self.track.stats.rhs_evals += 1;
        self.dense_ready = false;
    }
}

/// Whether this CPU runs the AVX2+FMA copy of the step.
pub fn fused_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// x^(1/8) by three square roots (cheaper than `powf`).
fn eighth_root(x: f64) -> f64 {
    x.sqrt().sqrt().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::step_control::Tracked;

    /// Harmonic oscillator x'' = -w^2 x: test problem with its closed-form solution.
    fn oscillator(w: f64) -> impl FnMut(f64, &[f64; 2], &mut [f64; 2]) {
        move |_t, y, dy| {
            dy[0] = y[1];
            dy[1] = -w * w * y[0];
        }
    }

    fn run_oscillator(rtol: f64) -> (f64, Stats) {
        let w = 2.0;
        let mut f = oscillator(w);
        let tol = Tolerances {
            rtol,
            atol: [rtol; 2],
        };
        let mut ig = Dop853::new(&mut f, 0.0, [1.0, 0.0], tol, f64::INFINITY);
        let t_end = 20.0;
        while ig.t() < t_end {
            ig.step(&mut f, t_end).unwrap();
        }
        assert_eq!(ig.t(), t_end);
        ((ig.y()[0] - (w * t_end).cos()).abs(), ig.stats())
    }

    #[test]
    fn val_oscillator_global_error_follows_the_tolerance() {
        let (e6, s6) = run_oscillator(1e-6);
        let (e10, s10) = run_oscillator(1e-10);
        assert!(e6 < 1e-4, "{e6}");
        assert!(e10 < 1e-8, "{e10}");
        assert!(
            e10 < e6 / 100.0,
            "error must shrink with the tolerance: {e6} {e10}"
        );
        // 8th-order method: ten thousand times tighter costs about 10^(4/8) = 3.2 times the steps.
        let ratio = s10.accepted_steps as f64 / s6.accepted_steps as f64;
        assert!((2.0..5.0).contains(&ratio), "step ratio {ratio}");
    }

    #[test]
    fn val_dense_output_is_accurate_inside_steps() {
        let w = 1.0;
        let mut f = oscillator(w);
        let tol = Tolerances {
            rtol: 1e-10,
            atol: [1e-10; 2],
        };
        let mut ig = Dop853::new(&mut f, 0.0, [1.0, 0.0], tol, f64::INFINITY);
        let mut worst: f64 = 0.0;
        while ig.t() < 10.0 {
            ig.step(&mut f, 10.0).unwrap();
            let (a, b) = (ig.t_prev(), ig.t());
            for j in 1..10 {
                let t = a + (b - a) * j as f64 / 10.0;
                let y = ig.dense(&mut f, t);
                worst = worst
                    .max((y[0] - t.cos()).abs())
                    .max((y[1] + t.sin()).abs());
            }
        }
        assert!(worst < 1e-8, "dense error {worst}");
    }

    #[test]
    fn val_exponential_decay_and_growth() {
        for lambda in [-0.7, 0.3] {
            let mut f = move |_t: f64, y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = lambda * y[0];
            let tol = Tolerances {
                rtol: 1e-11,
                atol: [1e-14],
            };
            let mut ig = Dop853::new(&mut f, 0.0, [2.0], tol, 0.5);
            while ig.t() < 10.0 {
                ig.step(&mut f, 10.0).unwrap();
            }
            let exact = 2.0 * (lambda * 10.0_f64).exp();
            assert!(
                (ig.y()[0] / exact - 1.0).abs() < 1e-9,
                "{lambda}: {}",
                ig.y()[0]
            );
            // The maximum step is honoured.
            assert!(ig.stats().accepted_steps >= 20);
        }
    }

    /// R(z) = y1/y0 of one step on y' = lambda y, z = h lambda, from the tableau (complex
    /// numbers as pairs).
    fn stability_function(z: (f64, f64)) -> (f64, f64) {
        let mul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
        // Y_s = 1 + z sum_j a_sj Y_j; the row of weights (12) gives y1.
        let mut stage = [(0.0, 0.0); 13];
        for s in 0..13 {
            let mut sum = (0.0, 0.0);
            for &(j, a) in STAGES[s] {
                sum = (sum.0 + a * stage[j].0, sum.1 + a * stage[j].1);
            }
            let zs = mul(z, sum);
            stage[s] = (1.0 + zs.0, zs.1);
        }
        stage[12]
    }

    #[test]
    fn val_stability_boundary_of_the_tableau() {
        let at = |r: f64, deg: f64| {
            let phi = deg.to_radians();
            let (re, im) = stability_function((r * phi.cos(), r * phi.sin()));
            re.hypot(im)
        };
        // An 8th-order method: R(z) = e^z + O(z^9).
        assert!((at(0.1, 180.0) - (-0.1_f64).exp()).abs() < 1e-15);
        // Every mode from undamped (90 deg from the positive real axis) to overdamped (180
        // deg) is inside the region at |h lambda| = STABLE_H_LAMBDA, with |R| at most 0.84; the
        // region ends at 5.96 on the imaginary axis, 6.15 at 92 deg, 6.39 on the real axis.
        for deg in [90.0, 91.0, 92.0, 95.0, 100.0, 120.0, 150.0, 180.0] {
            let r = at(STABLE_H_LAMBDA, deg);
            assert!(r < 0.84, "{deg} deg: |R({STABLE_H_LAMBDA})| = {r}");
        }
        for (deg, inside, outside) in [(90.0, 5.95, 5.97), (92.0, 6.14, 6.16), (180.0, 6.38, 6.40)]
        {
            assert!(at(inside, deg) < 1.0 && at(outside, deg) > 1.0, "{deg} deg");
        }
    }

    #[test]
    fn the_fused_and_the_portable_step_give_the_same_numbers() {
        // A nonlinear problem (a pendulum with a time-dependent forcing) so that every stage
        // differs; both copies must agree to the last bit, dense output included.
        let pendulum = |t: f64, y: &[f64; 2], dy: &mut [f64; 2]| {
            dy[0] = y[1];
            dy[1] = -y[0].sin() + 0.1 * (0.3 * t).cos();
        };
        let tol = Tolerances {
            rtol: 1e-9,
            atol: [1e-9; 2],
        };
        let run = |portable: bool| {
            let mut f = pendulum;
            let ig = Dop853::new(&mut f, 0.0, [1.0, 0.0], tol, f64::INFINITY);
            let mut ig = if portable { ig.portable() } else { ig };
            let mut trail = Vec::new();
            while ig.t() < 50.0 {
                ig.step(&mut f, 50.0).unwrap();
                let mid = 0.5 * (ig.t_prev() + ig.t());
                trail.push((ig.t(), *ig.y(), ig.dense(&mut f, mid)));
            }
            (trail, ig.stats())
        };
        if !fused_available() {
            eprintln!("no AVX2+FMA on this CPU: only the portable path runs, nothing to compare");
            return;
        }
        let (fused, fused_stats) = run(false);
        let (portable, portable_stats) = run(true);
        assert_eq!(fused_stats, portable_stats);
        assert_eq!(fused.len(), portable.len());
        for (a, b) in fused.iter().zip(&portable) {
            assert_eq!(a.0.to_bits(), b.0.to_bits());
            for i in 0..2 {
                assert_eq!(a.1[i].to_bits(), b.1[i].to_bits(), "state at t = {}", a.0);
                assert_eq!(a.2[i].to_bits(), b.2[i].to_bits(), "dense at t = {}", a.0);
            }
        }
    }

    #[test]
    fn nan_right_hand_side_is_an_error_not_a_hang() {
        let mut f =
            |t: f64, _y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = if t > 1.0 { f64::NAN } else { 1.0 };
        let tol = Tolerances {
            rtol: 1e-8,
            atol: [1e-8],
        };
        let mut ig = Dop853::new(&mut f, 0.0, [0.0], tol, 0.1);
        let mut result = Ok(());
        while ig.t() < 5.0 && result.is_ok() {
            result = ig.step(&mut f, 5.0);
        }
        assert!(
            result.is_err(),
            "a NaN derivative must end the run with an error"
        );
        assert!(ig.t() <= 1.0 + 1e-9);
    }
}
