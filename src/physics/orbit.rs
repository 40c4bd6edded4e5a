//! The Keplerian reference orbit that carries the frame of exact gravity, and the in-frame
//! gravity field (MODEL.md, "Exact gravity and the reference orbit").
//!
//! Kepler's equation is solved by Newton's method at each instant asked for, never
//! integrated, so the frame cannot drift with the integrator's error. A circular orbit takes
//! a fast path: constant radius, constant rate, and no Kepler solve at all.

use super::constants::MU_EARTH_M3_S2;
use std::f64::consts::{PI, TAU};

/// Most Newton passes on Kepler's equation; e < 0.1 needs 1 to 3.
const KEPLER_MAX_PASSES: usize = 50;

/// A Keplerian orbit: semi-major axis a, eccentricity e, true anomaly nu_0 at t = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    pub a_m: f64,
    pub e: f64,
    /// Mean motion n = sqrt(mu/a^3): Omega of MODEL.md on a circular orbit.
    pub n_rad_s: f64,
    /// Mean anomaly at t = 0.
    m0_rad: f64,
    /// sqrt(1 - e^2).
    b: f64,
    /// sqrt(mu a), so that h = sqrt(mu a) b and r' = sqrt(mu a) e sin E / r.
    sqrt_mu_a: f64,
}

/// Where the reference orbit is at one instant, and the rates the frame's equations need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitPoint {
    /// Radius r0.
    pub r_m: f64,
    /// r0'.
    pub r_rate_m_s: f64,
    /// nu' = h / r0^2, the frame's rotation rate.
    pub nu_rate_rad_s: f64,
    /// nu'' = -2 r0' nu' / r0 (h is constant).
    pub nu_accel_rad_s2: f64,
    /// mu / r0^3.
    pub tidal_per_s2: f64,
    /// nu'^2 - mu/r0^3 = (mu/r0^3) e cos nu: zero on a circular orbit, exactly.
    pub excess_per_s2: f64,
}

impl Orbit {
    /// The orbit of semi-major axis `a_m`, eccentricity `e` (0 <= e < 1), true anomaly
    /// `nu0_rad` at t = 0.
    pub fn new(a_m: f64, e: f64, nu0_rad: f64) -> Self {
        let b = (1.0 - e * e).sqrt();
        let (sin_nu, cos_nu) = nu0_rad.sin_cos();
        let e0 = (b * sin_nu).atan2(e + cos_nu);
        Orbit {
            a_m,
            e,
            n_rad_s: (MU_EARTH_M3_S2 / (a_m * a_m * a_m)).sqrt(),
            m0_rad: e0 - e * e0.sin(),
            b,
            sqrt_mu_a: (MU_EARTH_M3_S2 * a_m).sqrt(),
        }
    }

    /// The eccentric anomaly E at time `t_s`: E - e sin E = M0 + n t, by Newton's method.
    pub fn eccentric_anomaly_rad(&self, t_s: f64) -> f64 {
        self.kepler(t_s).0
    }

    /// E, sin E and cos E at time `t_s`.
    ///
    /// Newton's method from the series E = M + e sin M + (e^2/2) sin 2M + (e^3/8) (3 sin 3M -
    /// sin M), within ~e^4 of the root. The error after a step of size d is about e d^2 / 2, so
    /// the solve stops when that is below rounding: after one step for e < 0.005, two or three
    /// for e < 0.1. A change of E below 0.01 turns sin E and cos E by its Taylor series instead
    /// of calling sin_cos, so that for e < 0.0099 a solve calls sin_cos once, for M.
    #[inline]
    fn kepler(&self, t_s: f64) -> (f64, f64, f64) {
        let m = self.m0_rad + self.n_rad_s * t_s;
        let m = m - TAU * ((m + PI) / TAU).floor();
        let (sin_m, cos_m) = m.sin_cos();
        let (e, s2) = (self.e, 2.0 * sin_m * cos_m);
        let s3 = sin_m * (3.0 - 4.0 * sin_m * sin_m);
        let start = e * (sin_m + e * (0.5 * s2 + e * 0.125 * (3.0 * s3 - sin_m)));
        let (mut ecc, mut s, mut c) = turned(m + start, sin_m, cos_m, -start);
        for _ in 0..KEPLER_MAX_PASSES {
            let step = (ecc - e * s - m) / (1.0 - e * c);
            ecc -= step;
            (ecc, s, c) = turned(ecc, s, c, step);
            if e * step * step <= 1e-17 {
                break;
            }
        }
        (ecc, s, c)
    }

    /// The true anomaly nu at time `t_s`, in (-pi, pi].
    pub fn true_anomaly_rad(&self, t_s: f64) -> f64 {
        if self.e == 0.0 {
            let nu = self.m0_rad + self.n_rad_s * t_s;
            return nu - TAU * ((nu + PI) / TAU).floor();
        }
        let (_, s, c) = self.kepler(t_s);
        (self.b * s).atan2(c - self.e)
    }

    /// The reference orbit at time `t_s`.
    #[inline]
    pub fn at(&self, t_s: f64) -> OrbitPoint {
        if self.e == 0.0 {
            return self.circular();
        }
        let (_, s, c) = self.kepler(t_s);
        let r = self.a_m * (1.0 - self.e * c);
        // One division: every rate is a power of 1/r times constants.
        let inv_r = 1.0 / r;
        let r_rate = self.sqrt_mu_a * self.e * s * inv_r;
        let nu_rate = self.sqrt_mu_a * self.b * inv_r * inv_r;
        let tidal = MU_EARTH_M3_S2 * inv_r * inv_r * inv_r;
        OrbitPoint {
            r_m: r,
            r_rate_m_s: r_rate,
            nu_rate_rad_s: nu_rate,
            nu_accel_rad_s2: -2.0 * r_rate * nu_rate * inv_r,
            tidal_per_s2: tidal,
            // e cos nu = e (cos E - e) / (1 - e cos E) = (a/r) e (cos E - e).
            excess_per_s2: tidal * self.a_m * inv_r * self.e * (c - self.e),
        }
    }

    /// The circular orbit of radius a: what [`Orbit::at`] gives for e = 0, at any time.
    pub fn circular(&self) -> OrbitPoint {
        let n = self.n_rad_s;
        OrbitPoint {
            r_m: self.a_m,
            r_rate_m_s: 0.0,
            nu_rate_rad_s: n,
            nu_accel_rad_s2: 0.0,
            tidal_per_s2: n * n,
            excess_per_s2: 0.0,
        }
    }

    /// The orbital period 2 pi / n.
    pub fn period_s(&self) -> f64 {
        TAU / self.n_rad_s
    }
}

/// E with its sine and cosine, given those of E + d: turned by -d when d is small (to first
/// order below 1e-8, where d^2/2 is below half an ulp of 1), else computed anew.
#[inline(always)]
fn turned(ecc: f64, s: f64, c: f64, d: f64) -> (f64, f64, f64) {
    if d.abs() < 1e-8 {
        (ecc, s - c * d, c + s * d)
    } else if d.abs() < 1e-2 {
        let (sin_d, cos_d) = small_sin_cos(d);
        (ecc, s * cos_d - c * sin_d, c * cos_d + s * sin_d)
    } else {
        let (s, c) = ecc.sin_cos();
        (ecc, s, c)
    }
}

/// sin d and cos d for |d| < 0.01 by their Taylor series: the first terms left out, d^9/9!
/// and d^8/8!, are below 3e-21 of the result.
#[inline(always)]
fn small_sin_cos(d: f64) -> (f64, f64) {
    const S3: f64 = 1.0 / 6.0;
    const S5: f64 = 1.0 / 120.0;
    const S7: f64 = 1.0 / 5040.0;
    const C4: f64 = 1.0 / 24.0;
    const C6: f64 = 1.0 / 720.0;
    // Multiplications by the reciprocals: a division by a constant is not one.
    let d2 = d * d;
    let sin = d * (1.0 - d2 * (S3 - d2 * (S5 - d2 * S7)));
    let cos = 1.0 - d2 * (0.5 - d2 * (C4 - d2 * C6));
    (sin, cos)
}

/// q = (x^2 + z^2 - 2 r0 z)/r0^2, so that R^2 = r0^2 (1 + q), and s = sqrt(1 + q) = R/r0.
#[inline(always)]
fn q_and_s(r0_m: f64, x_m: f64, z_m: f64) -> (f64, f64) {
    let q = (x_m * x_m + z_m * (z_m - 2.0 * r0_m)) / (r0_m * r0_m);
    (q, (1.0 + q).sqrt())
}

/// g = (1 + q)^(-3/2) - 1, without the cancellation of its two terms when q is 1e-3.
///
/// With s = sqrt(1 + q): s - 1 = q/(1 + s), so u = (1 + q)^(3/2) - 1 = q s + (s - 1) =
/// q (s + 2 + q)/(1 + s), using s^2 = 1 + q; and 1 + u = s (1 + q), so
/// g = -u/(1 + u) = -q (2 + q + s) / (s (1 + s) (1 + q)): a sum of positive terms over a
/// product, to a few ulps. It equals expm1(-1.5 ln_1p(q)) for one square root and one
/// division.
#[inline(always)]
fn inverse_cube_excess(q: f64, s: f64) -> f64 {
    -q * (2.0 + q + s) / (s * (1.0 + s) * (1.0 + q))
}

impl OrbitPoint {
    /// The acceleration in the frame of a mass at (x, z) moving at (x', z'), before tensions:
    ///   x'' = 2 nu' z' + nu'' z + (nu'^2 - mu/r0^3) x - (mu/r0^3) g x,
    ///   z'' = -2 nu' x' - nu'' x + (nu'^2 - mu/r0^3) z + (mu/r0^3) g (r0 - z),
    /// g = (1 + q)^(-3/2) - 1. This is nu'^2 x - mu x/R^3 and nu'^2 z + mu (r0 - z)/R^3 - mu/r0^2
    /// without the cancellation of the two large terms.
    #[inline(always)]
    pub fn accel(&self, x_m: f64, z_m: f64, vx_m_s: f64, vz_m_s: f64) -> [f64; 2] {
        let (q, s) = q_and_s(self.r_m, x_m, z_m);
        let g = self.tidal_per_s2 * inverse_cube_excess(q, s);
        let (w, dw, ex) = (self.nu_rate_rad_s, self.nu_accel_rad_s2, self.excess_per_s2);
        [
            2.0 * w * vz_m_s + dw * z_m + ex * x_m - g * x_m,
            -2.0 * w * vx_m_s - dw * x_m + ex * z_m + g * (self.r_m - z_m),
        ]
    }

    /// d/dz of the z acceleration of a mass at rest at (0, z) on a circular orbit:
    /// W^2 (2 (r0/(r0 - z))^3 + 1) (Newton's derivative for the equilibrium's offset).
    pub fn radial_stiffness_per_s2(&self, z_m: f64) -> f64 {
        let k = self.r_m / (self.r_m - z_m);
        self.tidal_per_s2 * (2.0 * k * k * k + 1.0)
    }

    /// The potential per unit mass of a circular orbit's frame, less its value at the origin:
    /// -W^2 (x^2 + z^2)/2 + (mu/r0^2) z - (mu/R - mu/r0), with mu/R - mu/r0 = (mu/r0)
    /// (1/s - 1) = -(mu/r0) q/((1 + s) s). The Jacobi integral adds v^2/2 to it.
    pub fn potential_j_per_kg(&self, x_m: f64, z_m: f64) -> f64 {
        let r0 = self.r_m;
        let (q, s) = q_and_s(r0, x_m, z_m);
        let w2 = self.nu_rate_rad_s * self.nu_rate_rad_s;
        let mu_over_r0 = self.tidal_per_s2 * r0 * r0;
        -0.5 * w2 * (x_m * x_m + z_m * z_m) + mu_over_r0 * (z_m / r0 + q / ((1.0 + s) * s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A_M: f64 = 6_878_137.0;

    #[test]
    fn kepler_solution_matches_the_closed_forms() {
        let e = 0.05;
        let o = Orbit::new(A_M, e, 0.0);
        let period = TAU * (A_M.powi(3) / MU_EARTH_M3_S2).sqrt();
        assert!((o.period_s() - period).abs() < 1e-9 * period);
        // Perigee at t = 0 and after one period, apogee after half of one.
        for (t, r) in [(0.0, A_M * (1.0 - e)), (0.5 * period, A_M * (1.0 + e))] {
            let pt = o.at(t);
            assert!((pt.r_m - r).abs() < 1e-6, "{t}: {} vs {r}", pt.r_m);
            assert!(pt.r_rate_m_s.abs() < 1e-9);
        }
        assert!((o.at(period).r_m - A_M * (1.0 - e)).abs() < 1e-6);
        let h = (MU_EARTH_M3_S2 * A_M * (1.0 - e * e)).sqrt();
        let energy = -MU_EARTH_M3_S2 / (2.0 * A_M);
        for k in 0..40 {
            let t = 0.037 * k as f64 * period;
            let pt = o.at(t);
            // h = r^2 nu', energy v^2/2 - mu/r with v^2 = r'^2 + (r nu')^2.
            assert!((pt.r_m * pt.r_m * pt.nu_rate_rad_s / h - 1.0).abs() < 1e-14);
            let v2 = pt.r_rate_m_s.powi(2) + (pt.r_m * pt.nu_rate_rad_s).powi(2);
            let got = 0.5 * v2 - MU_EARTH_M3_S2 / pt.r_m;
            assert!((got / energy - 1.0).abs() < 1e-13, "{k}: {got} vs {energy}");
            // r = p / (1 + e cos nu), and the excess is (mu/r^3) e cos nu.
            let nu = o.true_anomaly_rad(t);
            let p = A_M * (1.0 - e * e);
            assert!((pt.r_m - p / (1.0 + e * nu.cos())).abs() < 1e-7);
            let excess = pt.tidal_per_s2 * e * nu.cos();
            assert!((pt.excess_per_s2 - excess).abs() < 1e-12 * pt.tidal_per_s2);
            let dw = pt.nu_rate_rad_s.powi(2) - pt.tidal_per_s2;
            assert!((pt.excess_per_s2 - dw).abs() < 1e-12 * pt.tidal_per_s2);
        }
    }

    #[test]
    fn small_angles_turn_as_sin_cos_does() {
        for d in [-9.9e-3, -1e-3, -3e-7, 0.0, 1e-9, 4e-4, 5e-3, 9.99e-3] {
            let (s, c) = small_sin_cos(d);
            assert!((s - d.sin()).abs() <= 2e-16 * d.abs() && (c - d.cos()).abs() <= 2e-16);
        }
    }

    #[test]
    fn kepler_equation_is_solved_to_rounding() {
        for e in [1e-6, 0.002, 0.05, 0.3, 0.9] {
            let o = Orbit::new(A_M, e, 0.4);
            for k in 0..500 {
                let t = 13.7 * k as f64;
                let (ecc, s, c) = o.kepler(t);
                let m = o.m0_rad + o.n_rad_s * t;
                let residual = (ecc - e * ecc.sin() - m + PI).rem_euclid(TAU) - PI;
                assert!(residual.abs() < 1e-14, "e {e}, t {t}: {residual:e}");
                assert!((s - ecc.sin()).abs() < 1e-15 && (c - ecc.cos()).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn the_rates_are_the_derivatives_of_the_orbit() {
        let o = Orbit::new(A_M, 0.05, 1.0);
        let h = 1e-2;
        for t in [0.0, 700.0, 3000.0, 11_000.0] {
            let (a, b, c) = (o.at(t - h), o.at(t), o.at(t + h));
            let dr = (c.r_m - a.r_m) / (2.0 * h);
            assert!((dr - b.r_rate_m_s).abs() < 1e-6, "{dr} vs {}", b.r_rate_m_s);
            let dw = (c.nu_rate_rad_s - a.nu_rate_rad_s) / (2.0 * h);
            assert!((dw - b.nu_accel_rad_s2).abs() < 1e-6 * b.nu_accel_rad_s2.abs().max(1e-12));
            let mut dnu = o.true_anomaly_rad(t + h) - o.true_anomaly_rad(t - h);
            dnu -= TAU * (dnu / TAU).round();
            assert!((dnu / (2.0 * h) / b.nu_rate_rad_s - 1.0).abs() < 1e-8);
        }
        // The initial true anomaly is nu_0.
        assert!((o.true_anomaly_rad(0.0) - 1.0).abs() < 1e-14);
    }

    #[test]
    fn a_circular_orbit_is_the_fast_path() {
        let o = Orbit::new(A_M, 0.0, 0.3);
        let pt = o.at(1234.5);
        assert_eq!(pt, o.circular());
        assert_eq!(pt.excess_per_s2, 0.0);
        let nu = o.true_anomaly_rad(1000.0);
        assert!((nu - (0.3 + o.n_rad_s * 1000.0)).abs() < 1e-14);
        // Near-circular orbits join the fast path continuously.
        let near = Orbit::new(A_M, 1e-12, 0.3).at(1234.5);
        assert!((near.r_m - pt.r_m).abs() < 1e-4);
        assert!((near.nu_rate_rad_s / pt.nu_rate_rad_s - 1.0).abs() < 1e-11);
    }

    #[test]
    fn the_algebraic_forms_equal_expm1_of_ln_1p() {
        // A few ulps: each side rounds.
        for q in [-1.9e-3_f64, -2.6e-4, -1e-9, 0.0, 3e-12, 1e-6, 2.7e-3, 0.05] {
            let s = (1.0 + q).sqrt();
            let g = (-1.5 * f64::ln_1p(q)).exp_m1();
            let got = inverse_cube_excess(q, s);
            assert!((got - g).abs() <= 1e-15 * g.abs(), "{q}: {got:e} vs {g:e}");
            let h = (-0.5 * f64::ln_1p(q)).exp_m1();
            let got = -q / ((1.0 + s) * s);
            assert!((got - h).abs() <= 1e-15 * h.abs(), "{q}: {got:e} vs {h:e}");
        }
    }

    #[test]
    fn the_field_is_inverse_square_gravity_in_the_frame() {
        // Against the direct difference mu (r0 - z)/R^3 - mu/r0^2, in extended arithmetic by
        // splitting: the direct form is good to ~1e-9 of its size here.
        let o = Orbit::new(A_M, 0.0, 0.0).circular();
        let mu = MU_EARTH_M3_S2;
        for (x, z) in [(0.0, 918.0), (30.0, -9000.0), (-2000.0, 500.0)] {
            let big_r = ((A_M - z).powi(2) + x * x).sqrt();
            let w2 = o.nu_rate_rad_s.powi(2);
            let direct = [
                w2 * x - mu * x / big_r.powi(3),
                w2 * z + mu * (A_M - z) / big_r.powi(3) - mu / (A_M * A_M),
            ];
            let got = o.accel(x, z, 0.0, 0.0);
            for c in 0..2 {
                assert!(
                    (got[c] - direct[c]).abs() < 1e-8 * direct[c].abs().max(1e-9),
                    "{x} {z} {c}: {} vs {}",
                    got[c],
                    direct[c]
                );
            }
            // To first order, Hill's: x'' = 0, z'' = 3 W^2 z.
            assert!((got[1] / (3.0 * w2 * z) - 1.0).abs() < 3e-3);
        }
    }
}
