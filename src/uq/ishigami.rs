//! The Ishigami function, whose Sobol' indices are known exactly: a check of the Saltelli
//! design and estimators of [`super::sensitivity`] on scrambled Sobol' points.
//!
//! f(x) = sin x1 + a sin^2 x2 + b x3^4 sin x1 with x_i uniform on (-pi, pi), a = 7, b = 0.1
//! (Ishigami & Homma 1990). With V1 = (1 + b pi^4 / 5)^2 / 2, V2 = a^2 / 8,
//! V13 = 8 b^2 pi^8 / 225 and V = V1 + V2 + V13: S = (V1, V2, 0) / V and
//! ST = (V1 + V13, V2, V13) / V, that is S = (0.3139, 0.4424, 0), ST = (0.5576, 0.4424, 0.2437).

use super::sensitivity::{indices, Indices, SaltelliDesign};
use super::sobol::ScrambledSobol;
use std::f64::consts::PI;

pub const A: f64 = 7.0;
pub const B: f64 = 0.1;

/// The Ishigami function at `x` in (-pi, pi)^3.
pub fn ishigami(x: &[f64]) -> f64 {
    x[0].sin() + A * x[1].sin().powi(2) + B * x[2].powi(4) * x[0].sin()
}

/// The exact (first-order, total) indices of the three inputs.
pub fn exact_indices() -> ([f64; 3], [f64; 3]) {
    let v1 = 0.5 * (1.0 + B * PI.powi(4) / 5.0).powi(2);
    let v2 = A * A / 8.0;
    let v13 = 8.0 * B * B * PI.powi(8) / 225.0;
    let v = v1 + v2 + v13;
    ([v1 / v, v2 / v, 0.0], [(v1 + v13) / v, v2 / v, v13 / v])
}

/// One run of the check: the estimates and their intervals against the exact values.
#[derive(Debug, Clone, PartialEq)]
pub struct IshigamiCheck {
    pub base_samples: u64,
    pub seed: u64,
    pub indices: Indices,
    pub exact_first_order: [f64; 3],
    pub exact_total: [f64; 3],
}

impl IshigamiCheck {
    /// The largest |estimate - exact| over the six indices.
    pub fn max_error(&self) -> f64 {
        self.pairs()
            .map(|(interval, exact)| (interval.estimate - exact).abs())
            .fold(0.0, f64::max)
    }

    /// How many of the six bootstrap intervals contain the exact value.
    pub fn covered(&self) -> usize {
        self.pairs()
            .filter(|(interval, exact)| interval.contains(*exact))
            .count()
    }

    fn pairs(&self) -> impl Iterator<Item = (super::sensitivity::Interval, f64)> + '_ {
        self.indices.inputs.iter().enumerate().flat_map(|(i, ix)| {
            [
                (ix.first_order, self.exact_first_order[i]),
                (ix.total, self.exact_total[i]),
            ]
        })
    }
}

/// The Sobol' indices of Ishigami from a Saltelli design of `base_samples` rows on the
/// Sobol' points scrambled by `seed` (its bootstrap seeded by `seed` too).
pub fn ishigami_check(seed: u64, base_samples: u64) -> IshigamiCheck {
    let design = SaltelliDesign {
        base_samples,
        inputs: 3,
    };
    let points = ScrambledSobol::new(6, seed).expect("6 dimensions are available");
    let outputs = (0..design.runs()).map(|run| {
        let (row, role) = design.locate(run).expect("run inside the design");
        let index = u32::try_from(row).expect("at most 2^32 base rows");
        let u = design.unit_point(role, &points.point(index));
        let x: Vec<f64> = u.iter().map(|u| PI * (2.0 * u - 1.0)).collect();
        (run, Some(ishigami(&x)))
    });
    let rows = design.complete_rows(outputs);
    let (exact_first_order, exact_total) = exact_indices();
    IshigamiCheck {
        base_samples,
        seed,
        indices: indices(&rows.rows, seed).expect("Ishigami's outputs vary"),
        exact_first_order,
        exact_total,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_indices_are_the_published_ones() {
        let (s, st) = exact_indices();
        let published = ([0.3139, 0.4424, 0.0], [0.5576, 0.4424, 0.2437]);
        for i in 0..3 {
            assert!((s[i] - published.0[i]).abs() < 5e-5, "S{i} = {}", s[i]);
            assert!((st[i] - published.1[i]).abs() < 5e-5, "ST{i} = {}", st[i]);
        }
    }

    #[test]
    fn val_ishigami_indices_within_0_02_at_2_to_the_13() {
        let check = ishigami_check(2026, 1 << 13);
        assert_eq!(check.indices.rows, 1 << 13);
        assert!(check.max_error() < 0.02, "{check:#?}");
    }

    /// Over 20 seeds at N = 2^10 the bootstrap intervals cover the exact values at least about
    /// 95 % of the time: at least 80 % of the 120 intervals (a binomial(120, 0.95) falls under
    /// 96 with probability below 1e-6). Measured: 600 of 600 over 100 seeds; resampling rows
    /// as if independent ignores how much better than random Sobol' points are, so the
    /// intervals are wide.
    #[test]
    fn bootstrap_intervals_cover_the_exact_indices() {
        let covered: usize = (0..20)
            .map(|seed| ishigami_check(seed, 1 << 10).covered())
            .sum();
        assert!(
            covered >= 96,
            "{covered} of 120 intervals cover the exact value"
        );
    }
}
