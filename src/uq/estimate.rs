//! A probability estimate with its uncertainty: Monte Carlo proportions, the levels of subset
//! simulation, and the bound that replaces an estimate when no failure was seen.

/// z of the two-sided 95 % normal interval, Phi^-1(0.975).
pub const WILSON_Z_95: f64 = 1.959963984540054;

/// What a run says about a failure probability.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Estimate {
    /// An estimate, its coefficient of variation and a 95 % interval.
    Value {
        probability: f64,
        cov: f64,
        low: f64,
        high: f64,
    },
    /// No failure seen: the probability is below `upper` (a one-sided 95 % bound for Monte
    /// Carlo, p0^levels for subset simulation).
    Below { upper: f64 },
}

impl Estimate {
    /// `probability` with a log-normal 95 % interval of coefficient of variation `cov`:
    /// exp(ln p +- 1.96 s), s^2 = ln(1 + cov^2).
    ///
    /// Subset simulation's estimate is a product of level estimates, skewed to the right: the
    /// log-normal interval keeps the low end positive and covers better than p +- 1.96 cov p.
    pub fn lognormal(probability: f64, cov: f64) -> Estimate {
        let s = (1.0 + cov * cov).ln().sqrt();
        Estimate::Value {
            probability,
            cov,
            low: probability * (-WILSON_Z_95 * s).exp(),
            high: probability * (WILSON_Z_95 * s).exp(),
        }
    }

    /// The bound `upper` on a probability no run has shown.
    pub fn bound(upper: f64) -> Estimate {
        Estimate::Below { upper }
    }

    /// Plain Monte Carlo: k failures in n runs, with the Wilson interval; with none, the
    /// one-sided 95 % (Clopper-Pearson) bound 1 - 0.05^(1/n), about 3/n.
    pub fn monte_carlo(failures: u64, trials: u64) -> Option<Estimate> {
        let (low, high) = wilson_interval(failures, trials)?;
        let n = trials as f64;
        Some(if failures == 0 {
            Estimate::Below {
                upper: 1.0 - 0.05f64.powf(1.0 / n),
            }
        } else {
            let p = failures as f64 / n;
            Estimate::Value {
                probability: p,
                cov: ((1.0 - p) / (n * p)).sqrt(),
                low,
                high,
            }
        })
    }

    /// The estimate, or the bound.
    pub fn probability(&self) -> f64 {
        match *self {
            Estimate::Value { probability, .. } => probability,
            Estimate::Below { upper } => upper,
        }
    }

    /// Whether the 95 % interval (or [0, bound]) holds `p`.
    pub fn covers(&self, p: f64) -> bool {
        match *self {
            Estimate::Value { low, high, .. } => low <= p && p <= high,
            Estimate::Below { upper } => p <= upper,
        }
    }
}

/// Au & Beck's (2001, Eqs. 27-29) correlation factor gamma and coefficient of variation of a
/// level's estimate p from the indicator of each chain's states.
///
/// R(tau) = sum_j sum_t I_{j,t} I_{j,t+tau} / (N - tau Nc) - p^2, rho = R(tau)/R(0) with
/// R(0) = p (1 - p), gamma = 2 sum_{tau=1}^{Ns-1} (1 - tau/Ns) rho(tau), and
/// cov^2 = (1 - p)/(N p) (1 + gamma). Independent samples (`conditional` false, level 0) have
/// gamma = 0. The formula assumes chains of equal length Ns.
pub fn level_cov(indicator: &[Vec<bool>], p: f64, conditional: bool) -> (f64, f64) {
    let n: usize = indicator.iter().map(Vec::len).sum();
    if p <= 0.0 || p >= 1.0 || n == 0 {
        return (0.0, if p >= 1.0 { 0.0 } else { f64::INFINITY });
    }
    let gamma = if conditional {
        chain_gamma(indicator, p)
    } else {
        0.0
    };
    let cov = ((1.0 - p) / (n as f64 * p) * (1.0 + gamma)).sqrt();
    (gamma, cov)
}

fn chain_gamma(indicator: &[Vec<bool>], p: f64) -> f64 {
    let nc = indicator.len();
    let ns = indicator.iter().map(Vec::len).min().unwrap_or(0);
    let r0 = p * (1.0 - p);
    (1..ns)
        .map(|tau| {
            let pairs: usize = indicator
                .iter()
                .map(|c| (0..ns - tau).filter(|&t| c[t] && c[t + tau]).count())
                .sum();
            let r = pairs as f64 / ((ns - tau) * nc) as f64 - p * p;
            2.0 * (1.0 - tau as f64 / ns as f64) * r / r0
        })
        .sum()
}

/// The 95 % Wilson score interval of a proportion, `None` without trials.
pub fn wilson_interval(successes: u64, trials: u64) -> Option<(f64, f64)> {
    if trials == 0 {
        return None;
    }
    let n = trials as f64;
    let p = successes as f64 / n;
    let z2 = WILSON_Z_95 * WILSON_Z_95;
    let denominator = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denominator;
    let half = WILSON_Z_95 / denominator * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    // Exact at the ends, where rounding would leave 1e-17 from 0 or 1.
    let low = if successes == 0 { 0.0 } else { centre - half };
    let high = if successes == trials {
        1.0
    } else {
        centre + half
    };
    Some((low, high))
}
