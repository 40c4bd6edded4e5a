//! Probability distributions of the dispersed inputs, drawn two ways: [`Distribution::sample`]
//! for Monte Carlo and [`Distribution::quantile`] (the inverse CDF) for Latin hypercube.
//!
//! A [`Dispersion`] applies a distribution to one parameter, either absolutely (the draw is the
//! value) or relative to the nominal value (the draw is a factor: value = nominal x draw).
//! The normal inverse CDF is Acklam's rational approximation refined by one Halley step against
//! `libm::erfc`, accurate to a few units in the last place (tested against known quantiles).

pub use crate::uq::normal::{normal_cdf, normal_pdf, normal_quantile, normal_sf};
use rand::Rng;
use rand_distr::Distribution as _;
use std::fmt;

/// A truncated normal whose window holds less probability than this is an error: it excludes
/// (practically) everything.
pub const MIN_TRUNCATION_MASS: f64 = 1e-12;

/// Below this acceptance probability the truncated normal is drawn by inverse CDF instead of
/// rejection (at most 1/0.01 = 100 normal draws per sample on average).
const REJECTION_MIN_ACCEPTANCE: f64 = 0.01;

/// Rejection gives up after this many tries and falls back to the inverse CDF (with an
/// acceptance probability of at least 1 %, the chance of getting here is below 1e-40).
const REJECTION_MAX_TRIES: usize = 10_000;

/// The distributions a campaign file can name (`dist = "..."`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distribution {
    /// Always `value`.
    Fixed { value: f64 },
    /// Uniform on [low, high).
    Uniform { low: f64, high: f64 },
    /// Normal with mean and standard deviation `sd`.
    Normal { mean: f64, sd: f64 },
    /// A normal(mean, sd) conditioned on low < X < high: true truncation, never clipping.
    TruncatedNormal {
        mean: f64,
        sd: f64,
        low: f64,
        high: f64,
    },
    /// exp(N(ln median, sigma^2)): `sigma` is the standard deviation of ln X.
    LogNormal { median: f64, sigma: f64 },
}

/// An impossible distribution: which field is at fault (if one is) and why.
#[derive(Debug, Clone, PartialEq)]
pub struct DistError {
    /// The campaign-file key at fault (`sd`, `low`, ...), `None` for the distribution as a whole.
    pub field: Option<&'static str>,
    pub message: String,
}

impl fmt::Display for DistError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for DistError {}

impl Distribution {
    /// The name used in campaign files (`dist = "truncated_normal"`).
    pub fn kind(&self) -> &'static str {
        match self {
            Distribution::Fixed { .. } => "fixed",
            Distribution::Uniform { .. } => "uniform",
            Distribution::Normal { .. } => "normal",
            Distribution::TruncatedNormal { .. } => "truncated_normal",
            Distribution::LogNormal { .. } => "lognormal",
        }
    }

    /// The distribution's numbers as (campaign-file key, value), in a fixed order.
    pub fn fields(&self) -> Vec<(&'static str, f64)> {
        match *self {
            Distribution::Fixed { value } => vec![("value", value)],
            Distribution::Uniform { low, high } => vec![("low", low), ("high", high)],
            Distribution::Normal { mean, sd } => vec![("mean", mean), ("sd", sd)],
            Distribution::TruncatedNormal {
                mean,
                sd,
                low,
                high,
            } => vec![("mean", mean), ("sd", sd), ("low", low), ("high", high)],
            Distribution::LogNormal { median, sigma } => {
                vec![("median", median), ("sigma", sigma)]
            }
        }
    }

    /// The smallest interval [lo, hi] that holds every draw (infinite ends for the normal's
    /// tails, 0 for the log-normal's lower end).
    pub fn support(&self) -> (f64, f64) {
        match *self {
            Distribution::Fixed { value } => (value, value),
            Distribution::Uniform { low, high }
            | Distribution::TruncatedNormal { low, high, .. } => (low, high),
            Distribution::Normal { mean, sd: 0.0 } => (mean, mean),
            Distribution::Normal { .. } => (f64::NEG_INFINITY, f64::INFINITY),
            Distribution::LogNormal { median, sigma: 0.0 } => (median, median),
            Distribution::LogNormal { .. } => (0.0, f64::INFINITY),
        }
    }

    /// Where the draws centre (the value, mid-range, mean or median) and how far they spread
    /// (0, half the range, sd, or sigma times the median).
    pub fn center_and_spread(&self) -> (f64, f64) {
        match *self {
            Distribution::Fixed { value } => (value, 0.0),
            Distribution::Uniform { low, high } => ((low + high) / 2.0, (high - low) / 2.0),
            Distribution::Normal { mean, sd } | Distribution::TruncatedNormal { mean, sd, .. } => {
                (mean, sd)
            }
            Distribution::LogNormal { median, sigma } => (median, sigma * median),
        }
    }

    /// Checks that the distribution can be drawn from: finite numbers, sd >= 0, sigma >= 0,
    /// low < high, a positive median, a truncation window that holds at least
    /// [`MIN_TRUNCATION_MASS`] of the probability.
    pub fn validate(&self) -> Result<(), DistError> {
        let err = |field: Option<&'static str>, message: String| Err(DistError { field, message });
        for (key, v) in self.fields() {
            if !v.is_finite() {
                return err(Some(key), format!("{key} must be a finite number, got {v}"));
            }
        }
        match *self {
            Distribution::Fixed { .. } => Ok(()),
            Distribution::Uniform { low, high } => {
                if low >= high {
                    return err(
                        Some("high"),
                        format!("low must be < high, got low = {low}, high = {high}"),
                    );
                }
                // The sampler needs the width as a number (rand's Uniform refuses an infinite one).
                if !(high - low).is_finite() {
                    return err(
                        Some("high"),
                        format!("the width high - low must be a finite number, got low = {low}, high = {high}"),
                    );
                }
                Ok(())
            }
            Distribution::Normal { sd, .. } => {
                if sd < 0.0 {
                    return err(Some("sd"), format!("sd must be >= 0, got {sd}"));
                }
                Ok(())
            }
            Distribution::TruncatedNormal {
                mean,
                sd,
                low,
                high,
            } => {
                if sd < 0.0 {
                    return err(Some("sd"), format!("sd must be >= 0, got {sd}"));
                }
                if low >= high {
                    return err(
                        Some("high"),
                        format!("low must be < high, got low = {low}, high = {high}"),
                    );
                }
                let mass = Truncation::new(mean, sd, low, high).mass;
                if mass.is_nan() || mass < MIN_TRUNCATION_MASS {
                    let mass = if mass == 0.0 {
                        "0".to_string()
                    } else {
                        format!("{mass:.1e}")
                    };
                    return err(
                        None,
                        format!(
                            "the window ({low}, {high}) holds P = {mass} of normal(mean = {mean}, sd = {sd}): it excludes practically everything (P must be >= {MIN_TRUNCATION_MASS:e})"
                        ),
                    );
                }
                Ok(())
            }
            Distribution::LogNormal { median, sigma } => {
                if median <= 0.0 {
                    return err(Some("median"), format!("median must be > 0, got {median}"));
                }
                if sigma < 0.0 {
                    return err(
                        Some("sigma"),
                        format!("sigma (sd of ln) must be >= 0, got {sigma}"),
                    );
                }
                Ok(())
            }
        }
    }

    /// One Monte Carlo draw. The distribution must be valid ([`Distribution::validate`]).
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        match *self {
            Distribution::Fixed { value } => value,
            Distribution::Uniform { low, high } => rand_distr::Uniform::new(low, high)
                .expect("validated uniform")
                .sample(rng),
            Distribution::Normal { mean, sd } => rand_distr::Normal::new(mean, sd)
                .expect("validated normal")
                .sample(rng),
            Distribution::TruncatedNormal {
                mean,
                sd,
                low,
                high,
            } => {
                let tr = Truncation::new(mean, sd, low, high);
                if sd == 0.0 {
                    return mean;
                }
                if tr.mass >= REJECTION_MIN_ACCEPTANCE {
                    let normal = rand_distr::Normal::new(mean, sd).expect("validated normal");
                    for _ in 0..REJECTION_MAX_TRIES {
                        let x = normal.sample(rng);
                        if x > low && x < high {
                            return x;
                        }
                    }
                }
                let u: f64 = rand::distr::Open01.sample(rng);
                tr.quantile(u)
            }
            Distribution::LogNormal { median, sigma } => {
                rand_distr::LogNormal::new(median.ln(), sigma)
                    .expect("validated lognormal")
                    .sample(rng)
            }
        }
    }

    /// The inverse CDF at `u` (Latin hypercube). `u` is clamped to [2^-53, 1 - 2^-53], so that
    /// u = 0 or 1 gives a finite value (about 8.1 sd out for a normal).
    pub fn quantile(&self, u: f64) -> f64 {
        let u = clamp_unit(u);
        match *self {
            Distribution::Fixed { value } => value,
            Distribution::Uniform { low, high } => (low + u * (high - low)).min(high.next_down()),
            Distribution::Normal { mean, sd } => mean + sd * normal_quantile(u),
            Distribution::TruncatedNormal {
                mean,
                sd,
                low,
                high,
            } => {
                if sd == 0.0 {
                    return mean;
                }
                Truncation::new(mean, sd, low, high).quantile(u)
            }
            Distribution::LogNormal { median, sigma } => {
                median * (sigma * normal_quantile(u)).exp()
            }
        }
    }

    /// The value at standard normal `z`: F^-1(Phi(z)), the exact isoprobabilistic map of
    /// subset simulation.
    ///
    /// Worked in closed form where one exists (normal, log-normal) and on the side of the
    /// nearer tail otherwise, so that z = 8 is not rounded to the top of the support.
    pub fn from_standard_normal(&self, z: f64) -> f64 {
        match *self {
            Distribution::Normal { mean, sd } => mean + sd * z,
            Distribution::LogNormal { median, sigma } => median * (sigma * z).exp(),
            Distribution::Uniform { low, high } if z > 0.0 => {
                (high - (high - low) * normal_sf(z)).min(high.next_down())
            }
            _ if z > 0.0 => self.quantile_upper(normal_sf(z)),
            _ => self.quantile(normal_cdf(z)),
        }
    }

    /// The inverse CDF at 1 - `q`, from the upper tail's side.
    fn quantile_upper(&self, q: f64) -> f64 {
        match *self {
            Distribution::TruncatedNormal {
                mean,
                sd,
                low,
                high,
            } if sd > 0.0 => Truncation::new(mean, sd, low, high).quantile_upper(q),
            _ => self.quantile(1.0 - q),
        }
    }

    /// The mean, in closed form.
    pub fn mean(&self) -> f64 {
        match *self {
            Distribution::Fixed { value } => value,
            Distribution::Uniform { low, high } => 0.5 * (low + high),
            Distribution::Normal { mean, .. } => mean,
            Distribution::TruncatedNormal {
                mean,
                sd,
                low,
                high,
            } => {
                if sd == 0.0 {
                    return mean;
                }
                let tr = Truncation::new(mean, sd, low, high);
                mean + sd * (normal_pdf(tr.a) - normal_pdf(tr.b)) / tr.mass
            }
            Distribution::LogNormal { median, sigma } => median * (0.5 * sigma * sigma).exp(),
        }
    }

    /// The standard deviation, in closed form.
    pub fn sd(&self) -> f64 {
        match *self {
            Distribution::Fixed { .. } => 0.0,
            Distribution::Uniform { low, high } => (high - low) / 12f64.sqrt(),
            Distribution::Normal { sd, .. } => sd,
            Distribution::TruncatedNormal {
                mean,
                sd,
                low,
                high,
            } => {
                if sd == 0.0 {
                    return 0.0;
                }
                let tr = Truncation::new(mean, sd, low, high);
                let (pa, pb) = (normal_pdf(tr.a), normal_pdf(tr.b));
                let m = (pa - pb) / tr.mass;
                sd * (1.0 + (tr.a * pa - tr.b * pb) / tr.mass - m * m).sqrt()
            }
            Distribution::LogNormal { median, sigma } => {
                let s2 = sigma * sigma;
                median * (0.5 * s2).exp() * (s2.exp_m1()).sqrt()
            }
        }
    }
}

/// A distribution applied to one named input, absolutely or relative to its nominal value.
#[derive(Debug, Clone, PartialEq)]
pub struct Dispersion {
    /// A `Params::table()` name.
    pub name: String,
    pub dist: Distribution,
    /// The draw is a factor on the nominal value (value = nominal x draw).
    pub relative: bool,
}

impl Dispersion {
    /// The input's value for a draw `x` of `dist`.
    pub fn value(&self, nominal: f64, x: f64) -> f64 {
        if self.relative {
            nominal * x
        } else {
            x
        }
    }

    /// The smallest interval [lo, hi] that holds every value of the input.
    pub fn values_within(&self, nominal: f64) -> (f64, f64) {
        let (a, b) = self.dist.support();
        let (a, b) = (self.value(nominal, a), self.value(nominal, b));
        // 0 x infinity: a relative dispersion of a zero nominal, which the parser refuses.
        let (a, b) = (zero_if_nan(a), zero_if_nan(b));
        (a.min(b), a.max(b))
    }
}

fn zero_if_nan(v: f64) -> f64 {
    if v.is_nan() {
        0.0
    } else {
        v
    }
}

/// Keeps `u` inside the open unit interval: [2^-53, 1 - 2^-53].
fn clamp_unit(u: f64) -> f64 {
    const LO: f64 = f64::EPSILON / 2.0;
    if u.is_nan() {
        return 0.5;
    }
    u.clamp(LO, 1.0 - LO)
}

/// Standardized truncation window a = (low - mean)/sd, b = (high - mean)/sd and its probability.
struct Truncation {
    mean: f64,
    sd: f64,
    low: f64,
    high: f64,
    a: f64,
    b: f64,
    mass: f64,
}

impl Truncation {
    fn new(mean: f64, sd: f64, low: f64, high: f64) -> Self {
        let (a, b) = if sd == 0.0 {
            // A point mass: inside the window or not at all.
            let side = |x: f64| {
                if mean > x {
                    f64::NEG_INFINITY
                } else if mean < x {
                    f64::INFINITY
                } else {
                    0.0
                }
            };
            (side(low), side(high))
        } else {
            ((low - mean) / sd, (high - mean) / sd)
        };
        // Computed on the side of the tails, so that a far window keeps its relative precision.
        let mass = if a >= 0.0 {
            normal_sf(a) - normal_sf(b)
        } else if b <= 0.0 {
            normal_cdf(b) - normal_cdf(a)
        } else {
            1.0 - normal_cdf(a) - normal_sf(b)
        };
        Truncation {
            mean,
            sd,
            low,
            high,
            a,
            b,
            mass: mass.max(0.0),
        }
    }

    /// Inverse CDF of the truncated normal at 1 - q: sf(z) = sf(b) + q P.
    fn quantile_upper(&self, q: f64) -> f64 {
        if self.b <= 0.0 {
            return self.quantile(1.0 - q);
        }
        let z = -normal_quantile(normal_sf(self.b) + q * self.mass);
        self.inside(self.mean + self.sd * z)
    }

    /// Inverse CDF of the truncated normal at u in (0, 1), working in whichever tail keeps
    /// precision.
    fn quantile(&self, u: f64) -> f64 {
        let z = if self.a >= 0.0 {
            // Upper tail: sf(z) = sf(a) - u P.
            -normal_quantile(normal_sf(self.a) - u * self.mass)
        } else if self.b <= 0.0 {
            normal_quantile(normal_cdf(self.a) + u * self.mass)
        } else {
            let t = normal_cdf(self.a) + u * self.mass;
            if t <= 0.5 {
                normal_quantile(t)
            } else {
                -normal_quantile(normal_sf(self.b) + (1.0 - u) * self.mass)
            }
        };
        self.inside(self.mean + self.sd * z)
    }

    /// `x` kept strictly inside the window: rounding can land a hair outside it, the draw
    /// itself never does.
    fn inside(&self, x: f64) -> f64 {
        let (lo, hi) = (self.low.next_up(), self.high.next_down());
        if lo <= hi {
            x.clamp(lo, hi)
        } else {
            0.5 * (self.low + self.high)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truncated_quantile_stays_inside_and_covers_the_window() {
        let d = Distribution::TruncatedNormal {
            mean: 0.0,
            sd: 1.0,
            low: 5.0,
            high: 6.0,
        };
        d.validate().unwrap();
        assert!((d.quantile(1e-9) - 5.0).abs() < 1e-6);
        assert!((d.quantile(1.0 - 1e-9) - 6.0).abs() < 1e-3);
        let mut prev = 5.0;
        for k in 1..100 {
            let x = d.quantile(k as f64 / 100.0);
            assert!(x > prev && x < 6.0, "{x}");
            prev = x;
        }
    }

    /// Regression: low = -1e308, high = 1e308 validated, then `sample` panicked ("validated
    /// uniform"): rand's Uniform refuses a width that overflows to inf.
    #[test]
    fn regress_uniform_wider_than_f64_max_is_invalid_not_a_sampling_panic() {
        let wide = Distribution::Uniform {
            low: -1e308,
            high: 1e308,
        };
        assert_eq!(wide.validate().unwrap_err().field, Some("high"));
        let widest = Distribution::Uniform {
            low: -f64::MAX / 2.0,
            high: f64::MAX / 2.0,
        };
        widest.validate().unwrap();
        let mut rng = <rand::rngs::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(1);
        for _ in 0..100 {
            let x = widest.sample(&mut rng);
            assert!(x.abs() <= f64::MAX / 2.0, "{x}");
        }
    }

    #[test]
    fn impossible_distributions_are_errors() {
        let bad = [
            (
                Distribution::Normal {
                    mean: 0.0,
                    sd: -1.0,
                },
                Some("sd"),
            ),
            (
                Distribution::Uniform {
                    low: 1.0,
                    high: 1.0,
                },
                Some("high"),
            ),
            (
                Distribution::TruncatedNormal {
                    mean: 0.0,
                    sd: 1.0,
                    low: 40.0,
                    high: 41.0,
                },
                None,
            ),
            (
                Distribution::LogNormal {
                    median: 1.0,
                    sigma: -0.1,
                },
                Some("sigma"),
            ),
            (
                Distribution::LogNormal {
                    median: 0.0,
                    sigma: 0.1,
                },
                Some("median"),
            ),
            (Distribution::Fixed { value: f64::NAN }, Some("value")),
            (
                Distribution::Normal {
                    mean: f64::INFINITY,
                    sd: 1.0,
                },
                Some("mean"),
            ),
        ];
        for (d, field) in bad {
            let e = d.validate().unwrap_err();
            assert_eq!(e.field, field, "{d:?}: {e}");
        }
    }
}
