//! The transmissibility from the Station to the lab, measured: station-keeping runs under
//! broadband random forcing of the Station, the lab's acceleration against the force that
//! drove it, frequency by frequency, next to the chain's closed form
//! ([`crate::physics::transmissibility`]). It checks the paper's claim that the tethers
//! isolate the lab from the Station above 0.1 Hz.
//!
//! The estimate is H1 = sum conj(F) A / sum |F|^2 over the FFT bins of a band (Hann window,
//! the transient of the first 1,000 s left out): the force's x and z are independent draws,
//! so each component's H1 keeps only the lab's response to that component.

use crate::physics::constants::G0_M_S2;
use crate::physics::disturbance::RandomForcing;
use crate::physics::microg::{hann, tapered_transforms};
use crate::physics::params::{Params, Scenario};
use crate::physics::recorder::MemoryRecorder;
use crate::physics::sim::{simulate, SimOptions};
use crate::physics::transmissibility::radial_transmissibility;
use crate::report::reference::PageError;
use rustfft::num_complex::Complex;

/// Sampling of the measured runs: Nyquist at 2 Hz, twice the forcing's top.
const SAMPLE_S: f64 = 0.25;
/// The start-up transient left out of the record.
const SETTLE_S: f64 = 1_000.0;
/// Length of each measured run.
const DURATION_S: f64 = 9_192.0;
/// The forcing's bands, one run each: 128 lines per band resolve the chain's modes.
pub const BANDS_HZ: [(f64, f64); 2] = [(0.003, 0.1), (0.1, 1.0)];
/// Analysis bands per decade of frequency.
const PER_DECADE: f64 = 10.0;

/// The transmissibility at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Geometric centre of the analysis band, Hz.
    pub f_hz: f64,
    /// |a_lab / (F / m1)| measured, along the flight (x) and along the tethers (z).
    pub along: f64,
    pub radial: f64,
    /// The chain's closed form along the tethers.
    pub radial_closed_form: f64,
}

/// Runs the forced cases and estimates the transmissibility over each forcing band.
pub fn measure() -> Result<Vec<Point>, PageError> {
    let mut points = Vec::new();
    for (lo, hi) in BANDS_HZ {
        let mut p = Params::nominal(Scenario::Stationkeeping);
        p.station_psd_n2_per_hz = 1.0;
        p.station_psd_f_lo_hz = lo;
        p.station_psd_f_hi_hz = hi;
        points.extend(measure_band(&p)?);
    }
    Ok(points)
}

/// The transmissibility over `p`'s forcing band, from one run.
fn measure_band(p: &Params) -> Result<Vec<Point>, PageError> {
    let scenario = Scenario::Stationkeeping;
    let opts = SimOptions {
        duration_s: DURATION_S,
        ..SimOptions::for_scenario(scenario)
    };
    let mut rec = MemoryRecorder::every(SAMPLE_S);
    simulate(p, scenario, &opts, &mut rec).map_err(|source| PageError::Sim {
        what: "a forced station-keeping run".into(),
        source,
    })?;
    // A run outside a campaign is case 0 of seed 0: this is the force it felt.
    let forcing = RandomForcing::of(p, 0, 0).expect("the forcing is on");
    let record: Vec<_> = rec.samples.iter().filter(|s| s.t_s >= SETTLE_S).collect();
    let force_n: Vec<[f64; 2]> = record.iter().map(|s| forcing.force_n(s.t_s)).collect();
    let accel_m_s2: Vec<[f64; 2]> = record
        .iter()
        .map(|s| s.accel_lab_g.map(|a| a * G0_M_S2))
        .collect();
    let n = record.len();
    let [force, accel] = [force_n, accel_m_s2].map(|x| tapered_transforms(&x, |i| hann(i, n)));
    let df_hz = 1.0 / (n as f64 * SAMPLE_S);
    let (lo, hi) = (p.station_psd_f_lo_hz, p.station_psd_f_hi_hz);
    let edges = log_edges(lo, hi);
    Ok(edges
        .windows(2)
        .map(|e| {
            let bins = (1..n / 2).filter(|&k| (e[0]..e[1]).contains(&(k as f64 * df_hz)));
            let h = [0, 1].map(|c| p.m1_kg * h1(&force, &accel, c, bins.clone()));
            let f_hz = (e[0] * e[1]).sqrt();
            Point {
                f_hz,
                along: h[0],
                radial: h[1],
                radial_closed_form: radial_transmissibility(p, f_hz),
            }
        })
        .collect())
}

/// Band edges from `lo` to `hi`, [`PER_DECADE`] to a decade, on round multiples of it.
fn log_edges(lo: f64, hi: f64) -> Vec<f64> {
    let (a, b) = (
        (lo.log10() * PER_DECADE).ceil(),
        (hi.log10() * PER_DECADE).floor(),
    );
    let inner = (a as i64..=b as i64).map(|k| 10f64.powf(k as f64 / PER_DECADE));
    let mut edges: Vec<f64> = std::iter::once(lo)
        .chain(inner)
        .chain(std::iter::once(hi))
        .collect();
    edges.dedup_by(|x, y| (*x / *y - 1.0).abs() < 1e-9);
    edges
}

/// |sum conj(F) A / sum |F|^2| of component `c` over `bins`.
fn h1(
    force: &[[Complex<f64>; 2]],
    accel: &[[Complex<f64>; 2]],
    c: usize,
    bins: impl Iterator<Item = usize>,
) -> f64 {
    let (cross, power) = bins.fold((Complex::new(0.0, 0.0), 0.0), |(x, p), k| {
        (
            x + force[k][c].conj() * accel[k][c],
            p + force[k][c].norm_sqr(),
        )
    });
    (cross / power).norm()
}
