//! Forces the Station exerts on itself: a reboost burn, an impulse (a docking) and
//! band-limited random forcing (crew activity) (MODEL.md, "Station disturbances").
//!
//! All act on m1 only. The burn and the impulse start and stop at set times, which the run
//! treats as events; the random forcing is smooth, a sum of sinusoids drawn from its power
//! spectral density by the spectral representation method (Shinozuka & Deodatis 1991).

use super::params::Params;
use rand::{Rng, RngExt};
use std::f64::consts::TAU;

/// A constant thrust on the Station over [start, start + duration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Burn {
    pub start_s: f64,
    pub duration_s: f64,
    pub thrust_n: f64,
    /// In the orbital plane, from the flight direction (0) toward nadir (90).
    pub direction_deg: f64,
}

impl Burn {
    /// The burn `p` asks for, if any.
    pub fn of(p: &Params) -> Option<Self> {
        (p.reboost_thrust_n > 0.0).then_some(Burn {
            start_s: p.reboost_start_s,
            duration_s: p.reboost_duration_s,
            thrust_n: p.reboost_thrust_n,
            direction_deg: p.reboost_direction_deg,
        })
    }

    /// When the burn ends.
    pub fn end_s(&self) -> f64 {
        self.start_s + self.duration_s
    }

    /// Whether the burn is on at `t_s`: from its start to just before its end.
    pub fn is_on(&self, t_s: f64) -> bool {
        self.start_s <= t_s && t_s < self.end_s()
    }

    /// The force while it is on, (x, z), N.
    pub fn force_n(&self) -> [f64; 2] {
        along(self.thrust_n, self.direction_deg)
    }
}

/// An impulse on the Station at one instant: its velocity jumps by J/m1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Impulse {
    pub time_s: f64,
    pub impulse_n_s: f64,
    /// As [`Burn::direction_deg`].
    pub direction_deg: f64,
}

impl Impulse {
    /// The impulse `p` asks for, if any.
    pub fn of(p: &Params) -> Option<Self> {
        (p.docking_impulse_n_s > 0.0).then_some(Impulse {
            time_s: p.docking_time_s,
            impulse_n_s: p.docking_impulse_n_s,
            direction_deg: p.docking_direction_deg,
        })
    }

    /// The impulse, (x, z), N s.
    pub fn impulse_n_s(&self) -> [f64; 2] {
        along(self.impulse_n_s, self.direction_deg)
    }
}

/// `size` along the in-plane direction `direction_deg` from the flight direction to nadir.
fn along(size: f64, direction_deg: f64) -> [f64; 2] {
    let (sin, cos) = direction_deg.to_radians().sin_cos();
    [size * cos, size * sin]
}

/// A flat one-sided power spectral density S on [f_lo, f_hi] for each in-plane component of
/// the force, N^2/Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatPsd {
    pub level_n2_per_hz: f64,
    pub f_lo_hz: f64,
    pub f_hi_hz: f64,
}

impl FlatPsd {
    /// The autocorrelation R(tau) = integral of S cos(2 pi f tau) over the band, N^2: the
    /// closed form a sampled forcing is checked against. R(0) is the variance S (f_hi - f_lo).
    pub fn autocorrelation_n2(&self, tau_s: f64) -> f64 {
        if tau_s == 0.0 {
            return self.level_n2_per_hz * (self.f_hi_hz - self.f_lo_hz);
        }
        let w = TAU * tau_s;
        self.level_n2_per_hz * ((w * self.f_hi_hz).sin() - (w * self.f_lo_hz).sin()) / w
    }
}

/// One sinusoid of the sum: amplitude, angular frequency and phase.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sinusoid {
    amplitude_n: f64,
    omega_rad_s: f64,
    phase_rad: f64,
}

/// A sample of band-limited random forcing: for each component, the sum over K bands of
/// sqrt(2 S df) cos(2 pi f_k t + phi_k), f_k drawn uniformly in its band, phi_k in [0, 2 pi).
///
/// Its variance is S (f_hi - f_lo) exactly and its autocorrelation tends to that of the PSD as
/// K grows. The jittered frequencies keep it from repeating with the period 1/df.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomForcing {
    components: [Vec<Sinusoid>; 2],
}

impl RandomForcing {
    /// Draws a forcing of `psd` with `bands` sinusoids per component from `rng`.
    pub fn draw(psd: &FlatPsd, bands: usize, rng: &mut impl Rng) -> Self {
        let df = (psd.f_hi_hz - psd.f_lo_hz) / bands as f64;
        let amplitude_n = (2.0 * psd.level_n2_per_hz * df).sqrt();
        let mut component = || -> Vec<Sinusoid> {
            (0..bands)
                .map(|k| {
                    let f_hz = psd.f_lo_hz + (k as f64 + rng.random::<f64>()) * df;
                    Sinusoid {
                        amplitude_n,
                        omega_rad_s: TAU * f_hz,
                        phase_rad: TAU * rng.random::<f64>(),
                    }
                })
                .collect()
        };
        let x = component();
        let z = component();
        RandomForcing { components: [x, z] }
    }

    /// The force at time `t_s`, (x, z), N.
    pub fn force_n(&self, t_s: f64) -> [f64; 2] {
        self.components.each_ref().map(|sum| {
            sum.iter()
                .map(|s| s.amplitude_n * (s.omega_rad_s * t_s + s.phase_rad).cos())
                .sum()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::ChaCha8Rng;
    use rand::SeedableRng;

    #[test]
    fn a_burn_pushes_only_while_it_lasts_and_where_it_points() {
        let burn = Burn {
            start_s: 100.0,
            duration_s: 50.0,
            thrust_n: 400.0,
            direction_deg: 0.0,
        };
        assert!(!burn.is_on(99.999) && burn.is_on(100.0) && !burn.is_on(150.0));
        assert_eq!(burn.force_n(), [400.0, 0.0]);
        let down = Burn {
            direction_deg: 90.0,
            ..burn
        }
        .force_n();
        assert!(down[0].abs() < 1e-12 && (down[1] - 400.0).abs() < 1e-12);
        // No thrust, no burn.
        assert_eq!(
            Burn::of(&Params::nominal(
                crate::physics::params::Scenario::Deployment
            )),
            None
        );
    }

    /// The sample autocorrelation of `series` at lag `k` samples, over its first `n`.
    fn sample_autocorrelation(series: &[f64], n: usize, k: usize) -> f64 {
        (0..n).map(|i| series[i] * series[i + k]).sum::<f64>() / n as f64
    }

    #[test]
    fn the_variance_is_the_integral_of_the_psd() {
        let psd = FlatPsd {
            level_n2_per_hz: 4.0,
            f_lo_hz: 0.01,
            f_hi_hz: 1.0,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let forcing = RandomForcing::draw(&psd, 200, &mut rng);
        // Each sinusoid has mean square A^2/2 = S df: exactly S (f_hi - f_lo) in all.
        let total: f64 = forcing.components[0]
            .iter()
            .map(|s| 0.5 * s.amplitude_n * s.amplitude_n)
            .sum();
        assert!((total / psd.autocorrelation_n2(0.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_autocorrelation_is_that_of_the_psd_over_many_seeds() {
        // R(tau) = S (sin 2 pi f_hi tau - sin 2 pi f_lo tau) / (2 pi tau): at each lag the
        // sample autocorrelation of 40 forcings, 4,000 s each, averages to it within 4
        // standard errors of their spread.
        let psd = FlatPsd {
            level_n2_per_hz: 1.0,
            f_lo_hz: 0.02,
            f_hi_hz: 0.5,
        };
        let (n, dt_s) = (4_000, 1.0);
        let lags = [0, 1, 2, 5];
        let series: Vec<Vec<f64>> = (0..40)
            .map(|seed| {
                let forcing = RandomForcing::draw(&psd, 100, &mut ChaCha8Rng::seed_from_u64(seed));
                (0..n + 5)
                    .map(|i| forcing.force_n(i as f64 * dt_s)[0])
                    .collect()
            })
            .collect();
        for lag in lags {
            let estimates: Vec<f64> = series
                .iter()
                .map(|f| sample_autocorrelation(f, n, lag))
                .collect();
            let mean = estimates.iter().sum::<f64>() / estimates.len() as f64;
            let var = estimates.iter().map(|e| (e - mean).powi(2)).sum::<f64>()
                / (estimates.len() - 1) as f64;
            let se = (var / estimates.len() as f64).sqrt();
            let want = psd.autocorrelation_n2(lag as f64 * dt_s);
            assert!(
                (mean - want).abs() < 4.0 * se + 1e-3 * psd.autocorrelation_n2(0.0),
                "lag {lag}: {mean} vs {want} (se {se})"
            );
        }
    }

    #[test]
    fn the_same_stream_gives_the_same_forcing() {
        let psd = FlatPsd {
            level_n2_per_hz: 1.0,
            f_lo_hz: 0.01,
            f_hi_hz: 0.1,
        };
        let draw = |seed| RandomForcing::draw(&psd, 16, &mut ChaCha8Rng::seed_from_u64(seed));
        assert_eq!(draw(3), draw(3));
        assert_ne!(draw(3).force_n(10.0), draw(4).force_n(10.0));
    }
}
