//! The standard normal distribution: density, CDF, tail and inverse CDF to full precision.

use std::f64::consts::{FRAC_1_SQRT_2, PI, SQRT_2};

/// Standard normal density.
pub fn normal_pdf(x: f64) -> f64 {
    if x.is_infinite() {
        return 0.0;
    }
    (-0.5 * x * x).exp() / (2.0 * PI).sqrt()
}

/// Standard normal CDF Phi(x), accurate in the lower tail.
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x * FRAC_1_SQRT_2)
}

/// Standard normal survival function 1 - Phi(x), accurate in the upper tail.
pub fn normal_sf(x: f64) -> f64 {
    0.5 * libm::erfc(x * FRAC_1_SQRT_2)
}

/// Standard normal inverse CDF Phi^-1(p) for p in (0, 1): Acklam's approximation (relative error
/// 1.15e-9) refined by one Halley step against `libm::erfc`. The lower half is computed
/// directly and the upper half by symmetry (1 - p is exact for p >= 0.5), so both tails keep
/// full precision. p <= 0 gives -inf, p >= 1 gives +inf.
pub fn normal_quantile(p: f64) -> f64 {
    if p.is_nan() {
        return f64::NAN;
    }
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    if p > 0.5 {
        return -lower_normal_quantile(1.0 - p);
    }
    lower_normal_quantile(p)
}

/// Phi^-1(p) for p in (0, 0.5].
fn lower_normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e+01,
        2.209460984245205e+02,
        -2.759285104469687e+02,
        1.38357751867269e+02,
        -3.066479806614716e+01,
        2.506628277459239e+00,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e+01,
        1.615858368580409e+02,
        -1.556989798598866e+02,
        6.680131188771972e+01,
        -1.328068155288572e+01,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-03,
        -3.223964580411365e-01,
        -2.400758277161838e+00,
        -2.549732539343734e+00,
        4.374664141464968e+00,
        2.938163982698783e+00,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-03,
        3.224671290700398e-01,
        2.445134137142996e+00,
        3.754408661907416e+00,
    ];
    const P_LOW: f64 = 0.02425;
    let x = if p < P_LOW {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    // Halley: e = Phi(x) - p, u = e / phi(x), x -= u / (1 + x u / 2).
    let e = 0.5 * libm::erfc(-x / SQRT_2) - p;
    let u = e * (2.0 * PI).sqrt() * (0.5 * x * x).exp();
    if u.is_finite() {
        x - u / (1.0 + 0.5 * x * u)
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference quantiles at the exact f64 values of p, computed with mpmath at 60 digits (root of ln Phi(x) = ln p).
    const KNOWN: [(f64, f64); 14] = [
        (0.5, 0.0),
        (0.6, 0.2533471031357997),
        (0.75, 0.6744897501960817),
        (0.9, 1.2815515655446006),
        (0.975, 1.9599639845400538),
        (0.999, 3.090232306167813),
        (0.999999, 4.753424308817087),
        (0.3, -0.5244005127080408),
        (0.02425, -1.972961051311885),
        (1e-5, -4.264890793922825),
        (1e-10, -6.361340902404057),
        (1e-20, -9.262340089798407),
        (1e-100, -21.273453560965326),
        (1e-300, -37.0470962993612),
    ];

    #[test]
    fn normal_quantile_matches_known_values_to_1e_12() {
        for (p, x) in KNOWN {
            let got = normal_quantile(p);
            assert!(
                (got - x).abs() <= 1e-12 * x.abs().max(1.0),
                "Phi^-1({p}) = {got}, expected {x}"
            );
        }
    }

    #[test]
    fn normal_quantile_inverts_the_cdf_and_is_antisymmetric() {
        for k in 1..1000 {
            let p = k as f64 / 1000.0;
            let x = normal_quantile(p);
            assert!((normal_cdf(x) - p).abs() < 4e-16, "p = {p}");
            // 1 - p rounds by up to 2^-54, which moves the quantile by that over phi(x).
            let slack = 1e-15 + f64::EPSILON / normal_pdf(x);
            assert!((normal_quantile(1.0 - p) + x).abs() < slack, "p = {p}");
        }
        assert_eq!(normal_quantile(0.0), f64::NEG_INFINITY);
        assert_eq!(normal_quantile(1.0), f64::INFINITY);
    }
}
