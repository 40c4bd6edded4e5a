//! Saltelli designs and Sobol' indices: first order (Saltelli et al. 2010), total (Jansen
//! 1999), bootstrap 95 % intervals.
//!
//! A design of N base rows over d inputs has N (d + 2) runs. Base row j draws a point of 2d
//! unit coordinates; its first d are the row of matrix A, its last d the row of B, and AB_i is
//! A's row with coordinate i taken from B. The runs of row j are contiguous: run
//! j (d + 2) is A, j (d + 2) + 1 is B, j (d + 2) + 2 + i is AB_i ([`SaltelliDesign`]).
//!
//! With m and V the mean and variance of the outputs of A and B together, the estimators are
//! S_i = mean((f_B - m) (f_ABi - f_A)) / V and ST_i = mean((f_A - f_ABi)^2) / (2 V), each mean
//! over the complete base rows (every run of the row gave an output). Centring on m, as SALib
//! does, matters: at finite N the first-order estimator moves by c mean(f_ABi - f_A) when the
//! outputs move by c, and a large mean (a tension of 300 N varying by 1 N) would swamp it. The 95 % intervals are the
//! 2.5 and 97.5 % percentiles of [`BOOTSTRAP_RESAMPLES`] estimates from base rows resampled
//! with replacement, seeded.

use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};

/// Resamples of the base rows behind each bootstrap interval.
pub const BOOTSTRAP_RESAMPLES: usize = 1000;

/// The confidence of the bootstrap intervals.
pub const CONFIDENCE: f64 = 0.95;

/// Which matrix of the design a run belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    A,
    B,
    /// A with input `i` from B.
    AB(usize),
}

/// The layout of a Saltelli design: N base rows of d + 2 runs each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SaltelliDesign {
    pub base_samples: u64,
    pub inputs: usize,
}

impl SaltelliDesign {
    /// Runs per base row, d + 2.
    pub fn runs_per_row(&self) -> u64 {
        self.inputs as u64 + 2
    }

    /// All runs, N (d + 2).
    pub fn runs(&self) -> u64 {
        self.base_samples * self.runs_per_row()
    }

    /// The base row and role of run `run`, `None` past the design.
    pub fn locate(&self, run: u64) -> Option<(u64, Role)> {
        if run >= self.runs() {
            return None;
        }
        let (row, k) = (run / self.runs_per_row(), run % self.runs_per_row());
        let role = match k {
            0 => Role::A,
            1 => Role::B,
            k => Role::AB(k as usize - 2),
        };
        Some((row, role))
    }

    /// The d unit coordinates of a run of `role` from its base row's 2d coordinates.
    pub fn unit_point(&self, role: Role, row: &[f64]) -> Vec<f64> {
        let d = self.inputs;
        assert_eq!(row.len(), 2 * d, "a base row has 2d coordinates");
        let (a, b) = row.split_at(d);
        match role {
            Role::A => a.to_vec(),
            Role::B => b.to_vec(),
            Role::AB(i) => {
                let mut x = a.to_vec();
                x[i] = b[i];
                x
            }
        }
    }

    /// Groups the outputs of the runs by base row: the complete rows and how many base rows
    /// lack at least one output. A non-finite output counts as missing; runs past the design
    /// are ignored.
    pub fn complete_rows(&self, outputs: impl IntoIterator<Item = (u64, Option<f64>)>) -> Rows {
        let per_row = self.runs_per_row() as usize;
        let mut table: Vec<Option<f64>> = vec![None; self.runs() as usize];
        for (run, y) in outputs {
            if run < self.runs() {
                table[run as usize] = y.filter(|y| y.is_finite());
            }
        }
        let mut rows = Vec::new();
        for chunk in table.chunks(per_row) {
            if let Some(ys) = chunk.iter().copied().collect::<Option<Vec<f64>>>() {
                rows.push(RowOutputs {
                    a: ys[0],
                    b: ys[1],
                    ab: ys[2..].to_vec(),
                });
            }
        }
        let incomplete = self.base_samples - rows.len() as u64;
        Rows { rows, incomplete }
    }
}

/// The outputs of one complete base row.
#[derive(Debug, Clone, PartialEq)]
pub struct RowOutputs {
    pub a: f64,
    pub b: f64,
    /// One per input.
    pub ab: Vec<f64>,
}

/// The complete base rows of a design's outputs.
#[derive(Debug, Clone, PartialEq)]
pub struct Rows {
    pub rows: Vec<RowOutputs>,
    /// Base rows with a missing (errored, non-finite) output, left out of the estimates.
    pub incomplete: u64,
}

/// An estimate and its bootstrap interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub estimate: f64,
    pub low: f64,
    pub high: f64,
}

impl Interval {
    pub fn contains(&self, x: f64) -> bool {
        self.low <= x && x <= self.high
    }
}

/// The indices of one input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputIndices {
    pub first_order: Interval,
    pub total: Interval,
}

/// The Sobol' indices of one output over the inputs of a design.
#[derive(Debug, Clone, PartialEq)]
pub struct Indices {
    /// Complete base rows the estimates use.
    pub rows: usize,
    /// Variance of the A and B outputs together (population variance).
    pub variance: f64,
    /// One per input, in the design's order.
    pub inputs: Vec<InputIndices>,
}

/// The population variance of the A and B outputs of `rows` taken at `picks`.
fn variance(rows: &[RowOutputs], picks: &[usize]) -> f64 {
    let n = (2 * picks.len()) as f64;
    let (mut sum, mut sum_sq) = (0.0, 0.0);
    for &p in picks {
        let r = &rows[p];
        sum += r.a + r.b;
        sum_sq += r.a * r.a + r.b * r.b;
    }
    let mean = sum / n;
    sum_sq / n - mean * mean
}

/// Point estimates (S_i, ST_i) per input from `rows` taken at `picks`; `None` at zero variance.
fn point_estimates(rows: &[RowOutputs], picks: &[usize]) -> Option<Vec<(f64, f64)>> {
    let n = picks.len() as f64;
    let d = rows[0].ab.len();
    let variance = variance(rows, picks);
    if variance.is_nan() || variance <= 0.0 {
        return None;
    }
    let mut first = vec![0.0; d];
    let mut total = vec![0.0; d];
    for &p in picks {
        let r = &rows[p];
        for i in 0..d {
            first[i] += r.b * (r.ab[i] - r.a);
            total[i] += (r.a - r.ab[i]).powi(2);
        }
    }
    Some(
        first
            .iter()
            .zip(&total)
            .map(|(f, t)| (f / n / variance, t / n / (2.0 * variance)))
            .collect(),
    )
}

/// The `q` quantile of sorted `xs`, linear between order statistics.
fn quantile(xs: &[f64], q: f64) -> f64 {
    let at = q * (xs.len() - 1) as f64;
    let (lo, frac) = (at.floor() as usize, at.fract());
    let hi = (lo + 1).min(xs.len() - 1);
    xs[lo] + frac * (xs[hi] - xs[lo])
}

/// The Sobol' indices of complete `rows` with bootstrap intervals seeded by `seed`.
///
/// `None` when there are fewer than two rows or the outputs do not vary. The outputs are
/// centred on the mean of A and B first (see the module doc); each bootstrap resample uses
/// that same centre.
pub fn indices(rows: &[RowOutputs], seed: u64) -> Option<Indices> {
    if rows.len() < 2 {
        return None;
    }
    let n = rows.len();
    let mean = rows.iter().map(|r| r.a + r.b).sum::<f64>() / (2 * n) as f64;
    let centred: Vec<RowOutputs> = rows
        .iter()
        .map(|r| RowOutputs {
            a: r.a - mean,
            b: r.b - mean,
            ab: r.ab.iter().map(|y| y - mean).collect(),
        })
        .collect();
    let all: Vec<usize> = (0..n).collect();
    let point = point_estimates(&centred, &all)?;
    let d = point.len();
    let mut boot: Vec<Vec<(f64, f64)>> = vec![Vec::with_capacity(BOOTSTRAP_RESAMPLES); d];
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut picks = vec![0; n];
    for _ in 0..BOOTSTRAP_RESAMPLES {
        picks.fill_with(|| rng.random_range(0..n));
        // A resample of identical outputs has no variance: it gives no estimate.
        if let Some(est) = point_estimates(&centred, &picks) {
            for (b, e) in boot.iter_mut().zip(est) {
                b.push(e);
            }
        }
    }
    let interval = |estimate: f64, mut xs: Vec<f64>| {
        xs.sort_by(f64::total_cmp);
        let tail = (1.0 - CONFIDENCE) / 2.0;
        Interval {
            estimate,
            low: quantile(&xs, tail),
            high: quantile(&xs, 1.0 - tail),
        }
    };
    let inputs = point
        .iter()
        .zip(boot)
        .map(|(&(s, st), b)| {
            let (first, total): (Vec<f64>, Vec<f64>) = b.into_iter().unzip();
            InputIndices {
                first_order: interval(s, first),
                total: interval(st, total),
            }
        })
        .collect();
    Some(Indices {
        rows: n,
        variance: variance(&centred, &all),
        inputs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn design() -> SaltelliDesign {
        SaltelliDesign {
            base_samples: 4,
            inputs: 3,
        }
    }

    #[test]
    fn runs_are_laid_out_row_by_row() {
        let d = design();
        assert_eq!(d.runs(), 20);
        assert_eq!(d.locate(0), Some((0, Role::A)));
        assert_eq!(d.locate(1), Some((0, Role::B)));
        assert_eq!(d.locate(4), Some((0, Role::AB(2))));
        assert_eq!(d.locate(5), Some((1, Role::A)));
        assert_eq!(d.locate(19), Some((3, Role::AB(2))));
        assert_eq!(d.locate(20), None);
        let row = [0.1, 0.2, 0.3, 0.7, 0.8, 0.9];
        assert_eq!(d.unit_point(Role::A, &row), [0.1, 0.2, 0.3]);
        assert_eq!(d.unit_point(Role::B, &row), [0.7, 0.8, 0.9]);
        assert_eq!(d.unit_point(Role::AB(1), &row), [0.1, 0.8, 0.3]);
    }

    #[test]
    fn a_row_with_a_missing_or_non_finite_output_is_left_out() {
        let d = design();
        let outputs = (0..20u64).map(|run| {
            let y = match run {
                7 => None,
                13 => Some(f64::NAN),
                _ => Some(run as f64),
            };
            (run, y)
        });
        let rows = d.complete_rows(outputs.chain([(25, Some(1.0))]));
        assert_eq!(rows.incomplete, 2);
        assert_eq!(rows.rows.len(), 2);
        assert_eq!(
            rows.rows[1],
            RowOutputs {
                a: 15.0,
                b: 16.0,
                ab: vec![17.0, 18.0, 19.0]
            }
        );
    }

    /// Exact answers by hand: f = x0 over rows where every AB_1 equals A (input 1 cannot
    /// matter) and AB_0 equals B.
    #[test]
    fn an_input_the_output_ignores_gets_exactly_zero() {
        let rows: Vec<RowOutputs> = [(1.0, 3.0), (2.0, -1.0), (0.5, 4.0), (-2.0, 0.0)]
            .iter()
            .map(|&(a, b)| RowOutputs {
                a,
                b,
                ab: vec![b, a],
            })
            .collect();
        let ix = indices(&rows, 1).unwrap();
        let ignored = ix.inputs[1];
        assert_eq!(ignored.first_order.estimate, 0.0);
        assert_eq!(ignored.total.estimate, 0.0);
        assert_eq!((ignored.total.low, ignored.total.high), (0.0, 0.0));
        // By hand: V = var{1, 3, 2, -1, 0.5, 4, -2, 0} = 35.25 / 8 - 0.9375^2 = 3.52734375;
        // mean((f_A - f_AB0)^2) / 2V = (4 + 9 + 12.25 + 4) / 4 / 7.0546875.
        assert!((ix.variance - 3.52734375).abs() < 1e-12);
        let st0 = 29.25 / 4.0 / 7.0546875;
        assert!((ix.inputs[0].total.estimate - st0).abs() < 1e-12);
    }

    #[test]
    fn outputs_that_do_not_vary_give_no_indices() {
        let rows = vec![
            RowOutputs {
                a: 2.0,
                b: 2.0,
                ab: vec![2.0]
            };
            8
        ];
        assert_eq!(indices(&rows, 0), None);
        assert_eq!(indices(&rows[..1], 0), None);
    }
}
