//! Dormand-Prince 5(4) ("DOPRI5", Hairer, Norsett & Wanner, Solving ODEs I, II.5) with its
//! 4th-order dense output, on a fixed-size state with no allocation. Coefficients, step
//! control and dense output as in Hairer's `dopri5.f`.
//!
//! It is the method for runs whose steps are bounded by something else than accuracy, the
//! samples of a noisy sensor: each held error is a kink, so every step ends on a sample, and
//! there six evaluations a step (first same as last) do what DOP853 does with twelve. The
//! dense output needs no extra evaluation.

// The tableau keeps every digit Hairer publishes.
#![allow(clippy::excessive_precision)]

use super::step_control::{initial_step, Control, IntegratorError, Tolerances, Track, Tracked};

/// The nodes c_s.
const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];

/// Row s of the Butcher matrix (columns 0..s); row 6 is the weights b (first same as last).
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];

/// The error estimate: b - b_hat of the embedded 4th-order solution.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// Dense output coefficients d_s of `dopri5.f`'s `contd5`.
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// The largest |h lambda| to which a step is held for the fastest mode of the system: inside
/// the region for every mode from damping ratio 0.035 (92 deg from the positive real axis,
/// where the region ends at 2.27) to overdamped (3.31 on the negative real axis), |R| at most
/// 0.97 there (tested below). The region leaves out most of the imaginary axis (|R(2i)| =
/// 1.03): an undamped mode grows by a few per cent a step, so the method is for runs whose
/// steps the sensor's samples keep far shorter (0.125 for the fastest tether mode at 1 Hz).
pub const STABLE_H_LAMBDA: f64 = 2.0;

/// Step control of `dopri5.f` without Lund stabilisation: shrink to 1/5 at most, grow 10-fold.
const CONTROL: Control = Control {
    root: |err| err.powf(0.2),
    min_factor: 0.2,
    max_factor: 10.0,
};

/// The integrator: current point, last step (for dense output) and step-size proposal.
#[derive(Debug, Clone)]
pub struct Dopri5<const N: usize> {
    track: Track<N>,
    /// Stages of the last attempt; k[6] = f(t, y) at the current point.
    k: [[f64; N]; 7],
}

impl<const N: usize> Tracked<N> for Dopri5<N> {
    fn track(&self) -> &Track<N> {
        &self.track
    }
    fn track_mut(&mut self) -> &mut Track<N> {
        &mut self.track
    }
}

impl<const N: usize> Dopri5<N> {
    /// Starts at (t0, y0) with an initial step chosen as in Hairer's `hinit`.
    pub fn new<F, R>(f: &mut F, t0: f64, y0: [f64; N], tol: Tolerances<N>, h_max: f64) -> Self
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        let mut me = Dopri5 {
            track: Track::new(t0, y0, tol, h_max),
            k: [[0.0; N]; 7],
        };
        f(t0, &y0, &mut me.k[6]);
        me.track.stats.rhs_evals += 1;
        me.track.h = me.first_step(f);
        me
    }

    /// f at the start and at the end of the last accepted step.
    pub fn slopes(&self) -> (&[f64; N], &[f64; N]) {
        (&self.k[0], &self.k[6])
    }

    /// The step `hinit` chooses at the current point (one evaluation).
    pub(super) fn first_step<F, R>(&mut self, f: &mut F) -> f64
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        let tr = &mut self.track;
        let start = (tr.t, &tr.y, &self.k[6]);
        initial_step(f, start, &tr.tol, tr.h_max, 5, &mut tr.stats)
    }

    /// y + h sum_{j < s} a_sj k_j.
    fn stage_point(&self, s: usize, h: f64) -> [f64; N] {
        let mut out = self.track.y;
        for (a, kj) in A[s].iter().zip(&self.k).take(s) {
            for (o, k) in out.iter_mut().zip(kj) {
                *o += h * a * k;
            }
        }
        out
    }

    /// The scaled RMS of the error estimate of a step of size h ending at `y_new`.
    fn error_norm(&self, h: f64, y_new: &[f64; N]) -> f64 {
        let mut sum = 0.0;
        for (i, y1) in y_new.iter().enumerate() {
            let e: f64 = (0..7).map(|j| E[j] * self.k[j][i]).sum();
            let sk = self.track.scale(i, self.track.y[i], *y1);
            sum += (h * e / sk).powi(2);
        }
        (sum / N as f64).sqrt()
    }

    /// Takes one accepted step, never beyond `t_limit` (landing on it exactly when the proposal
    /// would pass it). Returns what `f` returned at the new point (first same as last).
    pub fn step<F, R>(&mut self, f: &mut F, t_limit: f64) -> Result<R, IntegratorError>
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        let mut rejections = 0;
        loop {
            let (h, t_new) = self.track.attempt(t_limit)?;
            let f_now = self.k[6];
            self.k[0] = f_now;
            for (s, c) in C.iter().enumerate().take(6).skip(1) {
                let ys = self.stage_point(s, h);
                f(self.track.t + c * h, &ys, &mut self.k[s]);
            }
            let y_new = self.stage_point(6, h);
            let last = f(t_new, &y_new, &mut self.k[6]);
            self.track.stats.rhs_evals += 6;
            let err = self.error_norm(h, &y_new);
            if err <= 1.0 {
                self.track.accept(&CONTROL, err, h, t_new, y_new);
                return Ok(last);
            }
            // The stage at the current point, which the failed attempt overwrote.
            self.k[6] = f_now;
            self.track.reject(&CONTROL, err, h, &mut rejections)?;
        }
    }

    /// The state at `t` inside the last accepted step, from the 4th-order interpolant (no
    /// evaluation: `f` is taken for the signature DOP853's dense output shares).
    pub fn dense<F, R>(&mut self, _f: &mut F, t: f64) -> [f64; N]
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        let tr = &self.track;
        if t == tr.t {
            return tr.y;
        }
        let h = tr.h_last;
        let x = (t - tr.t_old) / h;
        let x1 = 1.0 - x;
        let mut out = [0.0; N];
        for (i, o) in out.iter_mut().enumerate() {
            let dy = tr.y[i] - tr.y_old[i];
            let r3 = h * self.k[0][i] - dy;
            let r4 = dy - h * self.k[6][i] - r3;
            let r5: f64 = h * (0..7).map(|j| D[j] * self.k[j][i]).sum::<f64>();
            *o = tr.y_old[i] + x * (dy + x1 * (r3 + x * (r4 + x1 * r5)));
        }
        out
    }

    /// Moves the integrator to (t, y) and re-evaluates f there; the step proposal is kept.
    pub fn restart<F, R>(&mut self, f: &mut F, t: f64, y: [f64; N])
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        self.track.move_to(t, y);
        f(t, &y, &mut self.k[6]);
        self.track.stats.rhs_evals += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::step_control::Stats;

    fn oscillator(w: f64) -> impl FnMut(f64, &[f64; 2], &mut [f64; 2]) {
        move |_t, y, dy| {
            dy[0] = y[1];
            dy[1] = -w * w * y[0];
        }
    }

    fn run_oscillator(rtol: f64) -> (f64, f64, Stats) {
        let mut f = oscillator(1.0);
        let tol = Tolerances {
            rtol,
            atol: [rtol; 2],
        };
        let mut ig = Dopri5::new(&mut f, 0.0, [1.0, 0.0], tol, f64::INFINITY);
        let mut dense_worst: f64 = 0.0;
        while ig.t() < 20.0 {
            ig.step(&mut f, 20.0).unwrap();
            let (a, b) = (ig.t_prev(), ig.t());
            for j in 1..10 {
                let t = a + (b - a) * j as f64 / 10.0;
                let y = ig.dense(&mut f, t);
                dense_worst = dense_worst.max((y[0] - t.cos()).abs());
            }
        }
        assert_eq!(ig.t(), 20.0);
        ((ig.y()[0] - 20.0_f64.cos()).abs(), dense_worst, ig.stats())
    }

    #[test]
    fn val_oscillator_global_and_dense_errors_follow_the_tolerance() {
        let (e6, d6, s6) = run_oscillator(1e-6);
        let (e10, d10, s10) = run_oscillator(1e-10);
        assert!(e6 < 1e-4 && e10 < 1e-8, "{e6} {e10}");
        assert!(d6 < 1e-4 && d10 < 1e-8, "dense {d6} {d10}");
        // 5th-order method: ten thousand times tighter costs about 10^(4/5) = 6.3 times the steps.
        let ratio = s10.accepted_steps as f64 / s6.accepted_steps as f64;
        assert!((4.5..9.0).contains(&ratio), "step ratio {ratio}");
    }

    #[test]
    fn val_exponential_decay_lands_on_the_limit() {
        let mut f = |_t: f64, y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = -0.7 * y[0];
        let tol = Tolerances {
            rtol: 1e-10,
            atol: [1e-14],
        };
        let mut ig = Dopri5::new(&mut f, 0.0, [2.0], tol, 0.5);
        while ig.t() < 10.0 {
            ig.step(&mut f, 10.0).unwrap();
        }
        let exact = 2.0 * (-7.0_f64).exp();
        assert!((ig.y()[0] / exact - 1.0).abs() < 1e-8, "{}", ig.y()[0]);
        assert!(
            ig.stats().accepted_steps >= 20,
            "the maximum step is honoured"
        );
    }

    /// |R(z)| of one step on y' = lambda y at z = r e^(i phi), from the tableau.
    fn stability(r: f64, deg: f64) -> f64 {
        let z = (r * deg.to_radians().cos(), r * deg.to_radians().sin());
        let mul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
        let mut stage = [(0.0, 0.0); 7];
        for s in 0..7 {
            let mut sum = (0.0, 0.0);
            for j in 0..s {
                sum = (sum.0 + A[s][j] * stage[j].0, sum.1 + A[s][j] * stage[j].1);
            }
            let zs = mul(z, sum);
            stage[s] = (1.0 + zs.0, zs.1);
        }
        stage[6].0.hypot(stage[6].1)
    }

    #[test]
    fn val_stability_boundary_of_the_tableau() {
        // A 5th-order method: R(z) = e^z + O(z^6).
        assert!((stability(0.1, 180.0) - (-0.1_f64).exp()).abs() < 1e-9);
        for deg in [92.0, 95.0, 100.0, 120.0, 150.0, 180.0] {
            let r = stability(STABLE_H_LAMBDA, deg);
            assert!(r < 0.97, "{deg} deg: |R({STABLE_H_LAMBDA})| = {r}");
        }
        assert!(stability(2.0, 90.0) > 1.03, "undamped modes are outside");
        for (deg, inside, outside) in [(92.0, 2.26, 2.28), (180.0, 3.30, 3.32)] {
            let (a, b) = (stability(inside, deg), stability(outside, deg));
            assert!(a < 1.0 && b > 1.0, "{deg} deg: {a} {b}");
        }
    }
}
