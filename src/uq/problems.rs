//! Reliability problems whose failure probability is known exactly, to check the estimators
//! (the list): each is a limit state in standard normal space.

use super::estimate::Estimate;
use super::normal::normal_sf;
use super::subset::{run, Layout, LimitState, Settings, SubsetResult};
use std::convert::Infallible;

/// A limit-state function of the standard normal point, evaluated point by point.
pub struct Func<F>(pub F);

impl<F: Fn(&[f64]) -> f64> LimitState for Func<F> {
    type Error = Infallible;
    fn evaluate(&mut self, _first_id: u64, points: &[Vec<f64>]) -> Result<Vec<f64>, Infallible> {
        Ok(points.iter().map(|u| (self.0)(u)).collect())
    }
}

/// A problem: its name, dimension, limit state and exact failure probability.
pub struct Problem {
    pub name: &'static str,
    pub dim: usize,
    pub g: fn(&[f64]) -> f64,
    pub exact: f64,
}

/// g = beta - sum(u_i)/sqrt(d), beta = 4.7534: P = Phi(-beta) = 1.000e-6 in any dimension.
fn linear(u: &[f64]) -> f64 {
    LINEAR_BETA - u.iter().sum::<f64>() / (u.len() as f64).sqrt()
}

/// g = r^2 - sum(u_i^2), r^2 = 46.863, d = 10: P = P(chi^2_10 > 46.863) = 1.000e-6.
fn hypersphere(u: &[f64]) -> f64 {
    SPHERE_R2 - u.iter().map(|v| v * v).sum::<f64>()
}

/// X_i = -ln Phi(-u_i) ~ Exp(1), g = c - sum(X_i), c = 32.710, d = 10: P = P(Gamma(10, 1) > c)
/// = 1.000e-6. The upper tail is computed from Phi(-u) so that it keeps its precision.
fn exponential(u: &[f64]) -> f64 {
    EXP_C - u.iter().map(|&v| -normal_sf(v).ln()).sum::<f64>()
}

pub const LINEAR_BETA: f64 = 4.7534;
pub const SPHERE_R2: f64 = 46.863;
pub const EXP_C: f64 = 32.710;

/// The problems of the checks, each at p close to 1e-6.
pub fn problems() -> [Problem; 4] {
    [
        Problem {
            name: "linear, d = 10",
            dim: 10,
            g: linear,
            exact: normal_sf(LINEAR_BETA),
        },
        Problem {
            name: "linear, d = 100",
            dim: 100,
            g: linear,
            exact: normal_sf(LINEAR_BETA),
        },
        Problem {
            name: "hypersphere, d = 10",
            dim: 10,
            g: hypersphere,
            exact: chi2_sf_even(10, SPHERE_R2),
        },
        Problem {
            name: "exponential inputs, d = 10",
            dim: 10,
            g: exponential,
            exact: gamma_sf_integer(10, EXP_C),
        },
    ]
}

/// P(chi^2_d > x) for even d, in closed form: exp(-x/2) sum_{k<d/2} (x/2)^k / k!.
pub fn chi2_sf_even(d: u32, x: f64) -> f64 {
    gamma_sf_integer(d / 2, x / 2.0)
}

/// P(Gamma(k, 1) > x) for integer k: exp(-x) sum_{j<k} x^j / j! (the Poisson sum).
pub fn gamma_sf_integer(k: u32, x: f64) -> f64 {
    let mut term = 1.0;
    let mut sum = 0.0;
    for j in 0..k {
        if j > 0 {
            term *= x / f64::from(j);
        }
        sum += term;
    }
    (-x).exp() * sum
}

/// What repeated subset simulations of a problem give, against its exact probability.
#[derive(Debug, Clone, PartialEq)]
pub struct Repeats {
    pub repeats: usize,
    /// The mean estimate over the exact value, minus 1.
    pub bias: f64,
    /// The coefficient of variation of the estimates over the repeats.
    pub cov_measured: f64,
    /// The mean of the coefficients of variation each run reports.
    pub cov_reported: f64,
    /// The fraction of runs whose 95 % interval holds the exact value.
    pub coverage: f64,
    /// The mean and the most model runs of one repeat.
    pub runs_mean: f64,
    pub runs_max: u64,
}

/// Runs subset simulation of `problem` with `settings` at seeds `seed0..seed0 + repeats`.
pub fn repeat(problem: &Problem, settings: &Settings, seed0: u64, repeats: usize) -> Repeats {
    let layout = Layout::of(settings).expect("valid subset settings");
    let results: Vec<SubsetResult> = (0..repeats as u64)
        .map(|k| {
            let s = Settings {
                seed: seed0 + k,
                ..*settings
            };
            run(&s, &layout, problem.dim, &mut Func(problem.g))
                .expect("a continuous limit state has no ties")
        })
        .collect();
    let p: Vec<f64> = results.iter().map(|r| r.estimate.probability()).collect();
    let n = repeats as f64;
    let mean = p.iter().sum::<f64>() / n;
    let var = p.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    let reported = |r: &SubsetResult| match r.estimate {
        Estimate::Value { cov, .. } => cov,
        Estimate::Below { .. } => f64::INFINITY,
    };
    Repeats {
        repeats,
        bias: mean / problem.exact - 1.0,
        cov_measured: var.sqrt() / mean,
        cov_reported: results.iter().map(reported).sum::<f64>() / n,
        coverage: results
            .iter()
            .filter(|r| r.estimate.covers(problem.exact))
            .count() as f64
            / n,
        runs_mean: results.iter().map(|r| r.runs as f64).sum::<f64>() / n,
        runs_max: results.iter().map(|r| r.runs).max().unwrap_or(0),
    }
}
