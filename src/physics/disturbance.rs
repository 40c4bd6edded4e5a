//! Forces the Station exerts on itself: a reboost burn, an impulse (a docking) and
//! band-limited random forcing (crew activity) (MODEL.md, "Station disturbances").
//!
//! All act on m1 only. The burn and the impulse start and stop at set times, which the run
//! treats as events; the random forcing is smooth, a sum of sinusoids drawn from its power
//! spectral density by the spectral representation method (Shinozuka & Deodatis 1991),
//! seeded per case.

use super::params::Params;
use rand::rngs::ChaCha8Rng;
use rand::{Rng, RngExt, SeedableRng};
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

/// XORed into the campaign seed for the random forcing's streams ("forcing" in ASCII), so that
/// it differs from the parameters' and the sensor noise's streams of the same case.
pub const FORCING_SEED_SALT: u64 = 0x0066_6f72_6369_6e67;

/// Sinusoids in the sum. 128 lines over the band make the sample Gaussian to the eye and its
/// spectrum resolved to 1/128 of the band; each costs one sin_cos per evaluation.
pub const FORCING_LINES: usize = 128;

/// One line of the sum: its angular frequency and, for x and z, a cos(phi) and a sin(phi).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Line {
    omega_rad_s: f64,
    cos_part_n: [f64; 2],
    sin_part_n: [f64; 2],
}

/// A sample of band-limited random forcing: for each in-plane component, the sum over K bands
/// of width df of sqrt(2 S df) cos(2 pi f_k t + phi_k), f_k drawn uniformly in its band, phi_k
/// uniform in [0, 2 pi), independently for x and z (the spectral representation, Shinozuka &
/// Deodatis 1991).
///
/// Its mean square is S (f_hi - f_lo) exactly and its autocorrelation tends to that of the
/// PSD as K grows. The jittered frequencies keep it from repeating with the period 1/df. A
/// sum of sinusoids is smooth: the integrator's error control sees no kinks (a sampled series
/// interpolated by cubics, tried first, had a third of its steps rejected at the knots).
#[derive(Debug, Clone, PartialEq)]
pub struct RandomForcing {
    lines: Vec<Line>,
}

impl RandomForcing {
    /// The forcing `p` asks for, if any, with [`FORCING_LINES`] lines: drawn from the stream
    /// of case `case_id` of a campaign seeded `seed`, so that a case gives the same forcing at
    /// any thread count, on any shard and when replayed.
    pub fn of(p: &Params, seed: u64, case_id: u64) -> Option<Self> {
        if p.station_psd_n2_per_hz <= 0.0 {
            return None;
        }
        let psd = FlatPsd {
            level_n2_per_hz: p.station_psd_n2_per_hz,
            f_lo_hz: p.station_psd_f_lo_hz,
            f_hi_hz: p.station_psd_f_hi_hz,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ FORCING_SEED_SALT);
        rng.set_stream(case_id);
        Some(Self::draw(&psd, FORCING_LINES, &mut rng))
    }

    /// Draws a forcing of `psd` with `bands` lines from `rng`: for each band in turn, its
    /// frequency, then the phase of x, then that of z.
    pub fn draw(psd: &FlatPsd, bands: usize, rng: &mut impl Rng) -> Self {
        let df = (psd.f_hi_hz - psd.f_lo_hz) / bands as f64;
        let amplitude_n = (2.0 * psd.level_n2_per_hz * df).sqrt();
        let lines = (0..bands)
            .map(|k| {
                let f_hz = psd.f_lo_hz + (k as f64 + rng.random::<f64>()) * df;
                let phase_rad = [0, 1].map(|_| TAU * rng.random::<f64>());
                Line {
                    omega_rad_s: TAU * f_hz,
                    cos_part_n: phase_rad.map(|phi| amplitude_n * phi.cos()),
                    sin_part_n: phase_rad.map(|phi| amplitude_n * phi.sin()),
                }
            })
            .collect();
        RandomForcing { lines }
    }

    /// The mean square of each component, N^2: the sum of the lines' A^2/2.
    pub fn mean_square_n2(&self) -> f64 {
        self.lines
            .iter()
            .map(|l| 0.5 * (l.cos_part_n[0].powi(2) + l.sin_part_n[0].powi(2)))
            .sum()
    }

    /// The force at time `t_s`, (x, z), N.
    pub fn force_n(&self, t_s: f64) -> [f64; 2] {
        let mut f = [0.0; 2];
        for l in &self.lines {
            let (sin, cos) = (l.omega_rad_s * t_s).sin_cos();
            for (c, f_c) in f.iter_mut().enumerate() {
                *f_c += l.cos_part_n[c] * cos - l.sin_part_n[c] * sin;
            }
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    const PSD: FlatPsd = FlatPsd {
        level_n2_per_hz: 4.0,
        f_lo_hz: 0.01,
        f_hi_hz: 0.5,
    };

    #[test]
    fn the_mean_square_is_the_integral_of_the_psd() {
        let forcing = RandomForcing::draw(&PSD, 200, &mut ChaCha8Rng::seed_from_u64(7));
        let want = PSD.autocorrelation_n2(0.0);
        assert!((forcing.mean_square_n2() / want - 1.0).abs() < 1e-12);
        // And the series has it: over 20,000 s, to the lines' beating (1/(T df) = 2.5 %).
        let n = 200_000;
        let ms = (0..n)
            .map(|j| forcing.force_n(j as f64 * 0.1)[1].powi(2))
            .sum::<f64>()
            / n as f64;
        assert!((ms / want - 1.0).abs() < 0.05, "{ms} vs {want}");
    }

    /// The power of `x` (sampled every `dt_s`) in [f_lo, f_hi), from its periodogram (the
    /// micro-g window's, [`crate::physics::microg::Spectrum`], on x alone).
    fn band_power(x: &[f64], dt_s: f64, f_lo_hz: f64, f_hi_hz: f64) -> f64 {
        let s =
            crate::physics::microg::Spectrum::of(0.0, dt_s, x.iter().map(|&v| [v, 0.0]).collect());
        (1..x.len() / 2)
            .filter(|&k| (f_lo_hz..f_hi_hz).contains(&s.freq_hz(k)))
            .map(|k| s.psd_g2_per_hz(k)[0] * s.df_hz())
            .sum()
    }

    #[test]
    fn over_many_seeds_each_part_of_the_band_holds_its_share() {
        // The periodogram of 20 forcings, 8,192 s each: each part of the band holds S times
        // its width on average, within 4 standard errors of the spread; outside, only the
        // leakage of a record that is not a whole number of periods (below 1 %).
        let (n, dt_s) = (16_384, 0.5);
        let parts = [(0.01, 0.1), (0.1, 0.3), (0.3, 0.5)];
        let mut share = vec![Vec::new(); parts.len()];
        for seed in 0..20 {
            let forcing = RandomForcing::draw(&PSD, 128, &mut ChaCha8Rng::seed_from_u64(seed));
            let x: Vec<f64> = (0..n)
                .map(|j| forcing.force_n(j as f64 * dt_s)[0])
                .collect();
            for (i, &(lo, hi)) in parts.iter().enumerate() {
                share[i].push(band_power(&x, dt_s, lo, hi) / (PSD.level_n2_per_hz * (hi - lo)));
            }
            let outside = band_power(&x, dt_s, 0.0, 0.008) + band_power(&x, dt_s, 0.52, 1.0);
            assert!(
                outside < 0.01 * forcing.mean_square_n2(),
                "seed {seed}: {outside}"
            );
        }
        for (i, s) in share.iter().enumerate() {
            let mean = s.iter().sum::<f64>() / s.len() as f64;
            let var = s.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (s.len() - 1) as f64;
            let se = (var / s.len() as f64).sqrt();
            eprintln!("{:?}: {mean:.4} +- {se:.4} of S df", parts[i]);
            assert!(
                (mean - 1.0).abs() < 4.0 * se + 0.01,
                "{:?}: {mean} (se {se})",
                parts[i]
            );
        }
    }

    /// The sample autocorrelation of `series` at lag `k` samples, over its first `n`.
    fn sample_autocorrelation(series: &[f64], n: usize, k: usize) -> f64 {
        (0..n).map(|i| series[i] * series[i + k]).sum::<f64>() / n as f64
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
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                let forcing = RandomForcing::draw(&psd, 100, &mut rng);
                (0..n + 5)
                    .map(|i| forcing.force_n(i as f64 * dt_s)[1])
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
        let draw = |seed| RandomForcing::draw(&PSD, 16, &mut ChaCha8Rng::seed_from_u64(seed));
        assert_eq!(draw(3), draw(3));
        assert_ne!(draw(3).force_n(10.0), draw(4).force_n(10.0));
        // A case's stream is its own: the same (seed, case) gives the same forcing.
        let mut p = Params::nominal(crate::physics::params::Scenario::Stationkeeping);
        assert_eq!(RandomForcing::of(&p, 1, 2), None);
        p.station_psd_n2_per_hz = 1.0;
        assert_eq!(RandomForcing::of(&p, 1, 2), RandomForcing::of(&p, 1, 2));
        assert_ne!(RandomForcing::of(&p, 1, 2), RandomForcing::of(&p, 1, 3));
        assert_ne!(RandomForcing::of(&p, 1, 2), RandomForcing::of(&p, 2, 2));
    }
}
