//! Sensor noise: what the control law measures is the truth plus white noise plus a constant
//! bias, sampled at a fixed rate and held between samples (zero-order hold).
//!
//! The noise changes what the reels are commanded, never the true state. A case's noise
//! sequence depends only on (campaign seed, case id), through its own ChaCha8 stream (distinct
//! from the stream of the sampled parameters); samples are drawn in update order, so the
//! sequence never depends on the integrator's steps.
//!
//! Timing: sample k is taken at t = k / rate_hz, the first one at t = 0, so
//! [`Sensor::next_update_s`] returns 0.0 until the first [`Sensor::update`]. The simulation loop
//! applies every update due at or before its start time before integrating (or the caller
//! calls [`NoisySensor::initial`] and puts the result in the initial controller state: the
//! same sample, drawn once). When every standard deviation is zero the held error never
//! changes after the first sample, and `next_update_s` is then infinite: a constant bias adds no
//! restarts, and zero sd with zero bias gives exactly the noiseless run.

use super::spec::SensorSpec;
use crate::physics::control::MeasurementError;
use crate::physics::sim::Sensor;
use rand::rngs::ChaCha8Rng;
use rand::SeedableRng;
use rand_distr::{Distribution as _, StandardNormal};

/// XORed into the campaign seed for the noise streams ("noise" in ASCII), so that a case's
/// noise stream differs from its parameter stream (same stream number, different key).
pub const NOISE_SEED_SALT: u64 = 0x006e_6f69_7365;

/// The per-case constant offsets, in the units of the campaign file (and of the input columns
/// `sensor_theta_bias_deg`, `sensor_eps_bias_m`, `sensor_length_bias_m`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorBiases {
    pub theta_deg: f64,
    pub eps_m: f64,
    /// Common to both tether lengths.
    pub length_m: f64,
}

/// A sensor with white noise and constant biases, zero-order hold at `rate_hz`.
#[derive(Debug, PartialEq)]
pub struct NoisySensor {
    period_s: f64,
    /// Standard deviations per sample of (theta rad, eps m, l1 m, l2 m).
    sd: [f64; 4],
    /// Biases of (theta rad, eps m, l1 m, l2 m).
    bias: [f64; 4],
    /// The stream is `seed_from_u64(seed ^ NOISE_SEED_SALT)`, stream `case_id`.
    seed: u64,
    case_id: u64,
    rng: ChaCha8Rng,
    taken: u64,
    held: MeasurementError,
    /// [`SensorSpec::is_noisy`].
    noisy: bool,
}

impl NoisySensor {
    /// The sensor of case `case_id` of a campaign with seed `seed`.
    pub fn new(spec: &SensorSpec, biases: SensorBiases, seed: u64, case_id: u64) -> Self {
        NoisySensor {
            period_s: 1.0 / spec.rate_hz,
            sd: [
                spec.theta_sd_deg.to_radians(),
                spec.eps_sd_m,
                spec.length_sd_m,
                spec.length_sd_m,
            ],
            bias: [
                biases.theta_deg.to_radians(),
                biases.eps_m,
                biases.length_m,
                biases.length_m,
            ],
            seed,
            case_id,
            rng: noise_stream(seed, case_id),
            taken: 0,
            held: MeasurementError::default(),
            noisy: spec.is_noisy(),
        }
    }

    /// Time between samples.
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// The first sample (t = 0), for the initial controller state. Drawn on the first call
    /// (then [`Sensor::next_update_s`] moves on to the second sample); later calls return the
    /// error held now without drawing.
    pub fn initial(&mut self) -> MeasurementError {
        if self.taken == 0 {
            self.update()
        } else {
            self.held
        }
    }

    /// The error held now (all zeros before the first sample).
    pub fn held(&self) -> MeasurementError {
        self.held
    }

    /// Number of samples taken so far.
    pub fn samples_taken(&self) -> u64 {
        self.taken
    }

    /// The k-th held error (k = 0 at t = 0), replayed from the start of the stream: O(k).
    pub fn held_error(&self, k: u64) -> MeasurementError {
        let mut rng = noise_stream(self.seed, self.case_id);
        let mut e = self.draw(&mut rng);
        if self.is_constant() {
            return e;
        }
        for _ in 0..k {
            e = self.draw(&mut rng);
        }
        e
    }

    /// The first `n` held errors, in order.
    pub fn sequence(&self, n: usize) -> Vec<MeasurementError> {
        let mut rng = noise_stream(self.seed, self.case_id);
        let first = self.draw(&mut rng);
        if self.is_constant() {
            return vec![first; n];
        }
        let mut out = Vec::with_capacity(n);
        if n > 0 {
            out.push(first);
        }
        while out.len() < n {
            out.push(self.draw(&mut rng));
        }
        out
    }

    /// No noise: the first sample is held for ever.
    fn is_constant(&self) -> bool {
        !self.noisy
    }

    fn draw(&self, rng: &mut ChaCha8Rng) -> MeasurementError {
        draw(&self.sd, &self.bias, rng)
    }
}

/// One sample: four standard normals in a fixed order (theta, eps, l1, l2).
fn draw(sd: &[f64; 4], bias: &[f64; 4], rng: &mut ChaCha8Rng) -> MeasurementError {
    let mut e = [0.0; 4];
    for (i, e) in e.iter_mut().enumerate() {
        let z: f64 = StandardNormal.sample(rng);
        *e = bias[i] + sd[i] * z;
    }
    MeasurementError {
        theta_rad: e[0],
        eps_m: e[1],
        l1_m: e[2],
        l2_m: e[3],
    }
}

impl Clone for NoisySensor {
    /// The clone continues the same sequence from the same point.
    fn clone(&self) -> Self {
        NoisySensor {
            period_s: self.period_s,
            sd: self.sd,
            bias: self.bias,
            seed: self.seed,
            case_id: self.case_id,
            rng: ChaCha8Rng::deserialize_state(&self.rng.serialize_state()),
            taken: self.taken,
            held: self.held,
            noisy: self.noisy,
        }
    }
}

/// The noise stream of case `case_id`: a ChaCha8 key from the seed (salted, so it differs from
/// the parameter stream's), stream `case_id`.
fn noise_stream(seed: u64, case_id: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ NOISE_SEED_SALT);
    rng.set_stream(case_id);
    rng
}

impl Sensor for NoisySensor {
    fn next_update_s(&self) -> f64 {
        if self.taken > 0 && self.is_constant() {
            return f64::INFINITY;
        }
        self.taken as f64 * self.period_s
    }

    fn update(&mut self) -> MeasurementError {
        self.held = draw(&self.sd, &self.bias, &mut self.rng);
        self.taken += 1;
        self.held
    }
}
