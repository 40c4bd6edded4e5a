//! The lab's residual acceleration as engineers report it: the one-sided power spectral density
//! of the residual window's samples and the RMS in frequency bands (MODEL.md, "Micro-g in
//! frequency bands").
//!
//! The window holds N samples a_n = (x, z) every dt; its spectrum has bins k = 0..=N/2 at
//! f_k = k/T, T = N dt (a rectangular window, no taper). The one-sided power of bin k is
//! w_k |A_k|^2 / N^2 summed over x and z, A_k the discrete Fourier transform, w_k = 1 for the
//! mean (k = 0) and for the Nyquist bin of an even N, 2 otherwise: by Parseval's theorem the
//! powers of all bins add up to the mean square of |a| over the window, exactly (to rounding).
//! A band [f_lo, f_hi) holds the bins whose f_k lies in it; its RMS is the square root of their
//! power, `None` when no bin lies in it.

use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

/// Upper edge of the quasi-steady band [0, 0.01 Hz), mean included; the vibratory band runs
/// from it to the Nyquist frequency.
pub const QUASI_STEADY_LIMIT_HZ: f64 = 0.01;

/// A frequency band [lo, hi) of the residual acceleration and the column of its RMS.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    pub column: &'static str,
    pub lo_hz: f64,
    /// Infinite for a band that runs to the Nyquist frequency, which it then includes.
    pub hi_hz: f64,
}

/// The quasi-steady band, the mean included.
pub const QUASI_STEADY: Band = Band {
    column: "residual_accel_qs_rms_g",
    lo_hz: 0.0,
    hi_hz: QUASI_STEADY_LIMIT_HZ,
};

/// The vibratory band, to the Nyquist frequency.
pub const VIBRATORY: Band = Band {
    column: "residual_accel_vib_rms_g",
    lo_hz: QUASI_STEADY_LIMIT_HZ,
    hi_hz: f64::INFINITY,
};

/// The decade bands, named by the exponent of their lower edge; none holds the mean.
pub const DECADES: [Band; 4] = [
    Band {
        column: "residual_accel_rms_e4_g",
        lo_hz: 1e-4,
        hi_hz: 1e-3,
    },
    Band {
        column: "residual_accel_rms_e3_g",
        lo_hz: 1e-3,
        hi_hz: 1e-2,
    },
    Band {
        column: "residual_accel_rms_e2_g",
        lo_hz: 1e-2,
        hi_hz: 1e-1,
    },
    Band {
        column: "residual_accel_rms_e1_g",
        lo_hz: 1e-1,
        hi_hz: f64::INFINITY,
    },
];

/// Column of the magnitude of the window's mean acceleration vector.
pub const MEAN_COLUMN: &str = "residual_accel_mean_g";

/// The one-sided spectrum of a window of acceleration samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// Time of the first sample.
    pub t0_s: f64,
    /// Sample spacing.
    pub dt_s: f64,
    /// The N samples a_n, x and z in g0.
    pub samples_g: Vec<[f64; 2]>,
    /// One-sided power of bins k = 0..=N/2, x and z, in g^2: they add up to the mean square.
    pub power_g2: Vec<[f64; 2]>,
}

/// The periodic Hann window 1/2 - 1/2 cos(2 pi i/n) at sample `i` of `n`.
pub fn hann(i: usize, n: usize) -> f64 {
    0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / n as f64).cos()
}

/// The transforms X_k and Z_k of bins 0..=N/2 of x and z of `samples`, each sample weighted
/// by `taper(n)`, from one complex transform C of x + i z:
/// X_k = (C_k + C*_{N-k})/2, Z_k = (C_k - C*_{N-k})/(2i).
pub fn tapered_transforms(
    samples: &[[f64; 2]],
    taper: impl Fn(usize) -> f64,
) -> Vec<[Complex<f64>; 2]> {
    let n = samples.len();
    if n == 0 {
        return Vec::new();
    }
    let mut c: Vec<Complex<f64>> = samples
        .iter()
        .enumerate()
        .map(|(i, a)| Complex::new(a[0], a[1]) * taper(i))
        .collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut c);
    (0..=n / 2)
        .map(|k| {
            let (ck, cm) = (c[k], c[(n - k) % n].conj());
            [0.5 * (ck + cm), Complex::new(0.0, -0.5) * (ck - cm)]
        })
        .collect()
}

/// One-sided power of bins 0..=N/2 of x and z of `samples_g`, each weighted by `taper(n)`:
/// w_k |X_k|^2 / N^2 ([`tapered_transforms`]).
fn one_sided_power(samples_g: &[[f64; 2]], taper: impl Fn(usize) -> f64) -> Vec<[f64; 2]> {
    let n = samples_g.len();
    let scale = 1.0 / (n as f64 * n as f64);
    let transforms = tapered_transforms(samples_g, taper);
    transforms
        .iter()
        .enumerate()
        .map(|(k, xz)| {
            let w = if k == 0 || 2 * k == n { 1.0 } else { 2.0 };
            xz.map(|c| w * scale * c.norm_sqr())
        })
        .collect()
}

/// The band figures of one window, in g0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bands {
    /// |mean vector|; NaN for an empty window.
    pub mean_g: f64,
    pub qs_rms_g: Option<f64>,
    pub vib_rms_g: Option<f64>,
    /// RMS in each of [`DECADES`].
    pub decade_rms_g: [Option<f64>; 4],
}

impl Bands {
    /// The figures of an empty window (a run that never reached it).
    pub const EMPTY: Bands = Bands {
        mean_g: f64::NAN,
        qs_rms_g: None,
        vib_rms_g: None,
        decade_rms_g: [None; 4],
    };

    /// (column, value) of every figure: the mean, quasi-steady, vibratory, then the decades.
    pub fn columns(&self) -> [(&'static str, Option<f64>); 7] {
        let [e4, e3, e2, e1] = self.decade_rms_g;
        [
            (MEAN_COLUMN, Some(self.mean_g)),
            (QUASI_STEADY.column, self.qs_rms_g),
            (VIBRATORY.column, self.vib_rms_g),
            (DECADES[0].column, e4),
            (DECADES[1].column, e3),
            (DECADES[2].column, e2),
            (DECADES[3].column, e1),
        ]
    }
}

impl Spectrum {
    /// The spectrum of `samples_g` (x, z in g0), taken every `dt_s` from `t0_s`.
    pub fn of(t0_s: f64, dt_s: f64, samples_g: Vec<[f64; 2]>) -> Self {
        let power_g2 = one_sided_power(&samples_g, |_| 1.0);
        Spectrum {
            t0_s,
            dt_s,
            samples_g,
            power_g2,
        }
    }

    /// Number of samples N.
    pub fn samples(&self) -> usize {
        self.samples_g.len()
    }

    /// One-sided PSD of every bin, x and z, in g^2/Hz, through a periodic Hann window
    /// 1/2 - 1/2 cos(2 pi n/N) over its mean square 3/8, for plots: it leaks far less than the
    /// rectangular window of [`Spectrum::power_g2`] (sidelobes falling as f^-6 against f^-2 in
    /// power), but its bins add up to the mean square only for broadband signals.
    pub fn hann_psd_g2_per_hz(&self) -> Vec<[f64; 2]> {
        let n = self.samples();
        let per_hz = 1.0 / (0.375 * self.df_hz());
        one_sided_power(&self.samples_g, |i| hann(i, n))
            .into_iter()
            .map(|p| p.map(|v| v * per_hz))
            .collect()
    }

    /// Bin spacing 1/T, T = N dt.
    pub fn df_hz(&self) -> f64 {
        1.0 / (self.samples() as f64 * self.dt_s)
    }

    /// The Nyquist frequency 1/(2 dt).
    pub fn nyquist_hz(&self) -> f64 {
        0.5 / self.dt_s
    }

    /// Frequency of bin k, k/T.
    pub fn freq_hz(&self, k: usize) -> f64 {
        k as f64 * self.df_hz()
    }

    /// One-sided PSD of bin k, x and z, in g^2/Hz: its power over the bin spacing.
    pub fn psd_g2_per_hz(&self, k: usize) -> [f64; 2] {
        let df = self.df_hz();
        self.power_g2[k].map(|p| p / df)
    }

    /// RMS of the bins in `band`; `None` when none lies in it.
    pub fn band_rms_g(&self, band: &Band) -> Option<f64> {
        let mut inside = (0..self.power_g2.len())
            .filter(|&k| (band.lo_hz..band.hi_hz).contains(&self.freq_hz(k)))
            .peekable();
        inside.peek()?;
        let ms: f64 = inside
            .map(|k| self.power_g2[k][0] + self.power_g2[k][1])
            .sum();
        Some(ms.sqrt())
    }

    /// The mean, the quasi-steady and vibratory parts and the decades.
    pub fn bands(&self) -> Bands {
        let mean_g = self
            .power_g2
            .first()
            .map_or(f64::NAN, |p0| (p0[0] + p0[1]).sqrt());
        Bands {
            mean_g,
            qs_rms_g: self.band_rms_g(&QUASI_STEADY),
            vib_rms_g: self.band_rms_g(&VIBRATORY),
            decade_rms_g: DECADES.map(|b| self.band_rms_g(&b)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::ChaCha8Rng;
    use rand::{RngExt, SeedableRng};
    use std::f64::consts::{SQRT_2, TAU};

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    /// 500 samples every 2 s (T = 1,000 s, bins every 1 mHz, Nyquist 0.25 Hz): a constant,
    /// and sinusoids on bins 3 (3 mHz), 40 (40 mHz) and 200 (0.2 Hz) in x and 7 (7 mHz) in z.
    #[test]
    fn val_sinusoids_on_bins_give_each_band_a_over_sqrt_2() {
        let (n, dt) = (500, 2.0);
        let t_hz = |k: f64| k / (n as f64 * dt);
        let mean = [3e-8, -4e-8];
        let x = [(2e-9, 3.0, 0.3), (5e-9, 40.0, 1.1), (7e-9, 200.0, -0.4)];
        let z = [(1e-9, 7.0, 2.0)];
        let wave = |parts: &[(f64, f64, f64)], t: f64| -> f64 {
            parts
                .iter()
                .map(|&(a, k, phi)| a * (TAU * t_hz(k) * t + phi).cos())
                .sum()
        };
        let samples: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let t = i as f64 * dt;
                [mean[0] + wave(&x, t), mean[1] + wave(&z, t)]
            })
            .collect();
        let s = Spectrum::of(0.0, dt, samples);
        assert_eq!(s.power_g2.len(), n / 2 + 1);
        let b = s.bands();
        let quad = |a: &[f64]| a.iter().map(|v| v * v).sum::<f64>().sqrt() / SQRT_2;
        let tol = 1e-12;
        assert!(rel(b.mean_g, 5e-8) < tol, "{}", b.mean_g);
        // 1 mHz is the first bin, which lies in [1e-3, 1e-2): nothing below it.
        assert_eq!(b.decade_rms_g[0], None);
        let e3 = quad(&[2e-9, 1e-9]);
        assert!(rel(b.decade_rms_g[1].unwrap(), e3) < tol);
        assert!(rel(b.decade_rms_g[2].unwrap(), 5e-9 / SQRT_2) < tol);
        assert!(rel(b.decade_rms_g[3].unwrap(), 7e-9 / SQRT_2) < tol);
        let qs = (5e-8f64.powi(2) + e3 * e3).sqrt();
        assert!(rel(b.qs_rms_g.unwrap(), qs) < tol);
        assert!(rel(b.vib_rms_g.unwrap(), quad(&[5e-9, 7e-9])) < tol);
        // The PSD of a bin is its power over 1/T.
        let p = s.psd_g2_per_hz(40);
        assert!(rel(p[0], 0.5 * 5e-9 * 5e-9 * n as f64 * dt) < tol);
        assert!(p[1] < 1e-20 * p[0]);
    }

    /// Random samples, odd and even N: the bins' powers add up to the mean square of |a|, and
    /// the quasi-steady and vibratory parts to the whole.
    #[test]
    fn parseval_holds_to_rounding() {
        let mut rng = ChaCha8Rng::seed_from_u64(20);
        for n in [1, 2, 501, 512, 1000] {
            let samples: Vec<[f64; 2]> = (0..n)
                .map(|_| [rng.random::<f64>() - 0.3, 2.0 * rng.random::<f64>()])
                .collect();
            let ms = samples
                .iter()
                .map(|a| a[0] * a[0] + a[1] * a[1])
                .sum::<f64>()
                / n as f64;
            let s = Spectrum::of(0.0, 2.0, samples.clone());
            let total: f64 = s.power_g2.iter().map(|p| p[0] + p[1]).sum();
            assert!(rel(total, ms) < 1e-12, "N = {n}: {total} against {ms}");
            let b = s.bands();
            let parts = b.qs_rms_g.unwrap().powi(2) + b.vib_rms_g.map_or(0.0, |v| v * v);
            assert!(rel(parts, ms) < 1e-12, "N = {n}");
            let mean = [0, 1].map(|c| samples.iter().map(|a| a[c]).sum::<f64>() / n as f64);
            assert!(rel(b.mean_g, mean[0].hypot(mean[1])) < 1e-12, "N = {n}");
        }
    }

    /// The Hann PSD of a tone on a bin integrates to A^2/2, as the rectangular one does; a
    /// tone between bins leaks into the vibratory bins 1,000 times less power through it.
    #[test]
    fn val_the_hann_psd_keeps_a_tone_and_stops_its_leakage() {
        let (n, dt) = (501, 2.0);
        let tone = |k: f64| -> Vec<[f64; 2]> {
            let f_hz = k / (n as f64 * dt);
            (0..n)
                .map(|i| [1e-7 * (TAU * f_hz * i as f64 * dt + 0.7).cos(), 0.0])
                .collect()
        };
        let s = Spectrum::of(0.0, dt, tone(3.0));
        let df = s.df_hz();
        let hann_ms: f64 = s.hann_psd_g2_per_hz().iter().map(|p| p[0] * df).sum();
        assert!(rel(hann_ms, 0.5e-14) < 1e-12, "{hann_ms:e}");
        let s = Spectrum::of(0.0, dt, tone(1.5));
        let vib = |psd: &[[f64; 2]]| -> f64 {
            let bins = 0..psd.len();
            bins.filter(|&k| s.freq_hz(k) >= QUASI_STEADY_LIMIT_HZ)
                .map(|k| psd[k][0] * df)
                .sum()
        };
        let rect: Vec<[f64; 2]> = (0..s.power_g2.len()).map(|k| s.psd_g2_per_hz(k)).collect();
        let (leak_rect, leak_hann) = (vib(&rect), vib(&s.hann_psd_g2_per_hz()));
        assert!(
            leak_hann < 1e-3 * leak_rect,
            "{leak_hann:e} against {leak_rect:e}"
        );
    }

    /// Bands no bin of the window lies in are null: below the resolution 1/T, above Nyquist,
    /// and everything of an empty window.
    #[test]
    fn a_band_without_bins_is_none() {
        // 500 s every 2 s: bins every 2 mHz, the first in [1e-3, 1e-2).
        let s = Spectrum::of(0.0, 2.0, vec![[1.0, 0.0]; 250]);
        assert_eq!(s.bands().decade_rms_g[0], None);
        assert!(s.bands().decade_rms_g[1].is_some());
        // Every 20 s: Nyquist 0.025 Hz, nothing in [0.1 Hz, Nyquist].
        let s = Spectrum::of(0.0, 20.0, vec![[1.0, 0.0]; 50]);
        assert_eq!(s.bands().decade_rms_g[3], None);
        assert!(s.bands().vib_rms_g.is_some());
        let empty = Spectrum::of(0.0, 2.0, Vec::new()).bands();
        assert!(empty.mean_g.is_nan());
        assert!(empty.columns()[1..].iter().all(|(_, v)| v.is_none()));
    }
}
