//! The g-laboratory's accelerometer (MODEL.md, "The crawler").
//!
//! It reads the lab's non-gravitational specific force along the tether (toward the Station,
//! the body axis z_B) and across it (x_B), sampled every 1/rate seconds: (1 + scale error)
//! times the truth, plus a bias on the along axis that walks at random, plus white noise. Each
//! case has its own ChaCha8 stream, seeded like the Station's forcing, so that a case reads
//! the same at any thread count, on any shard and in `replay`.

use rand::rngs::ChaCha8Rng;
use rand::SeedableRng;
use rand_distr::{Distribution as _, StandardNormal};

use super::params::Params;

/// XORed into the campaign seed for the accelerometer's stream ("accel" in ASCII).
pub const ACCEL_SEED_SALT: u64 = 0x0061_6363_656c;

/// The accelerometer's errors and its sampling.
#[derive(Debug)]
pub struct Accelerometer {
    pub period_s: f64,
    scale_error: f64,
    /// White noise per sample on each axis: density N (one-sided, g/sqrt(Hz)) times
    /// sqrt(rate/2), so that an average over W seconds has N/sqrt(2 W) whatever the rate.
    white_g: f64,
    /// sigma of the bias's random walk, g/sqrt(s).
    walk_g_rt_s: f64,
    /// The along-axis bias now, and the sample it was last advanced to.
    bias_g: f64,
    last_sample: Option<u64>,
    rng: ChaCha8Rng,
}

impl Accelerometer {
    /// The accelerometer of `p` for case `case_id` of a campaign seeded `seed`.
    pub fn of(p: &Params, seed: u64, case_id: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ ACCEL_SEED_SALT);
        rng.set_stream(case_id);
        Accelerometer {
            period_s: 1.0 / p.crawler.accel_rate_hz,
            scale_error: p.crawler.accel_scale_error,
            white_g: p.crawler.accel_noise_g_rt_hz * (0.5 * p.crawler.accel_rate_hz).sqrt(),
            walk_g_rt_s: p.crawler.accel_bias_walk_g_rt_s,
            bias_g: p.crawler.accel_bias_g,
            last_sample: None,
            rng,
        }
    }

    /// The time of sample `n`.
    pub fn sample_time_s(&self, n: u64) -> f64 {
        n as f64 * self.period_s
    }

    /// The first sample at or after `t_s`.
    pub fn first_sample_from(&self, t_s: f64) -> u64 {
        (t_s / self.period_s).ceil().max(0.0) as u64
    }

    /// The reading (along, across) of sample `n`, whose true specific force is `truth_g`.
    /// Samples are read in increasing order; the bias walks over the samples skipped between
    /// two reads as a random walk does over that time (one draw).
    pub fn read(&mut self, n: u64, truth_g: [f64; 2]) -> [f64; 2] {
        let gap = self.last_sample.map_or(0, |last| n.saturating_sub(last));
        self.last_sample = Some(n);
        if self.walk_g_rt_s > 0.0 && gap > 0 {
            let dt_s = gap as f64 * self.period_s;
            self.bias_g += self.walk_g_rt_s * dt_s.sqrt() * self.normal();
        }
        let gain = 1.0 + self.scale_error;
        let mut noise = [0.0; 2];
        if self.white_g > 0.0 {
            noise = [self.normal(), self.normal()].map(|z| self.white_g * z);
        }
        [
            gain * truth_g[0] + self.bias_g + noise[0],
            gain * truth_g[1] + noise[1],
        ]
    }

    fn normal(&mut self) -> f64 {
        StandardNormal.sample(&mut self.rng)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::params::Scenario;

    fn params() -> Params {
        let mut p = Params::nominal(Scenario::Stationkeeping);
        p.crawler.accel_rate_hz = 0.5;
        p
    }

    #[test]
    fn a_perfect_accelerometer_reads_the_truth() {
        let mut a = Accelerometer::of(&params(), 1, 2);
        assert_eq!(a.read(0, [1e-9, -2e-9]), [1e-9, -2e-9]);
        assert_eq!(a.sample_time_s(3), 6.0);
        assert_eq!(a.first_sample_from(5.0), 3);
    }

    #[test]
    fn bias_and_scale_error_are_added_as_stated() {
        let mut p = params();
        p.crawler.accel_bias_g = 3e-9;
        p.crawler.accel_scale_error = 0.01;
        let mut a = Accelerometer::of(&p, 1, 2);
        let r = a.read(4, [1e-6, 2e-6]);
        assert!((r[0] - (1.01e-6 + 3e-9)).abs() < 1e-20);
        assert!((r[1] - 2.02e-6).abs() < 1e-20);
    }

    #[test]
    fn averaged_white_noise_has_the_density_s_variance_over_many_seeds() {
        // Density N: an average over W seconds has sd N/sqrt(2 W) at any rate.
        let mut p = params();
        p.crawler.accel_noise_g_rt_hz = 1e-7;
        let (w_s, seeds) = (200.0, 400);
        for rate_hz in [0.5, 2.0] {
            p.crawler.accel_rate_hz = rate_hz;
            let n = (w_s * rate_hz) as u64;
            let means: Vec<f64> = (0..seeds)
                .map(|seed| {
                    let mut a = Accelerometer::of(&p, seed, 0);
                    (0..n).map(|k| a.read(k, [0.0; 2])[0]).sum::<f64>() / n as f64
                })
                .collect();
            let var = means.iter().map(|m| m * m).sum::<f64>() / seeds as f64;
            let want = 1e-14 / (2.0 * w_s);
            // 400 squares of normals: the variance's estimate has sd sqrt(2/400) = 7 %.
            assert!(
                (var / want - 1.0).abs() < 0.25,
                "rate {rate_hz}: {var} vs {want}"
            );
        }
    }

    #[test]
    fn the_bias_walks_as_a_random_walk_whatever_samples_are_skipped() {
        // sigma^2 t after t seconds, read densely or with one gap.
        let mut p = params();
        p.crawler.accel_bias_walk_g_rt_s = 1e-9;
        let seeds = 400;
        for step in [1_u64, 50] {
            let var = (0..seeds)
                .map(|seed| {
                    let mut a = Accelerometer::of(&p, seed, 0);
                    let mut last = 0.0;
                    for k in (0..=100).step_by(step as usize) {
                        last = a.read(k, [0.0; 2])[0];
                    }
                    last * last
                })
                .sum::<f64>()
                / seeds as f64;
            // 100 samples of 2 s.
            let want = 1e-18 * 200.0;
            assert!(
                (var / want - 1.0).abs() < 0.25,
                "step {step}: {var} vs {want}"
            );
        }
    }

    #[test]
    fn a_case_reads_its_own_stream_and_the_same_one_every_time() {
        let mut p = params();
        p.crawler.accel_noise_g_rt_hz = 1e-7;
        let read = |case_id| Accelerometer::of(&p, 9, case_id).read(0, [0.0; 2]);
        assert_eq!(read(3), read(3));
        assert_ne!(read(3), read(4));
    }
}
