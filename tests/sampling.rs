//! Sampling is checked statistically (sample means and sds within their confidence bounds,
//! truncated normals never outside their bounds, Latin hypercube one sample per stratum), for
//! reproducibility (a case from (seed, i) alone, in any order), and pinned by golden hashes.
//! The sensor noise: zero sd is exactly zero, a known sd shows, the sequence is reproducible.

use rand::rngs::ChaCha8Rng;
use rand::SeedableRng;
use tethermc::campaign::dist::{normal_cdf, Distribution};
use tethermc::campaign::noise::{NoisySensor, SensorBiases};
use tethermc::campaign::sampling::{
    case_inputs, nominal_inputs, CaseError, Sampler, NOMINAL_CASE_ID,
};
use tethermc::campaign::spec::{Campaign, SensorSpec};
use tethermc::physics::control::MeasurementError;
use tethermc::physics::sim::Sensor;

fn campaign(body: &str) -> Campaign {
    Campaign::parse(body, "test.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn header(cases: u64, sampling: &str) -> String {
    format!(
        "name = \"t\"\nscenario = \"deployment\"\ncases = {cases}\nseed = 99\nsampling = \"{sampling}\"\n"
    )
}

/// Column `name` of cases 0..cases.
fn column(c: &Campaign, name: &str) -> Vec<f64> {
    let k = c.input_names().iter().position(|n| n == name).unwrap();
    let s = Sampler::new(c);
    (0..c.cases)
        .map(|i| s.case(i).unwrap_or_else(|e| panic!("case {i}: {e}")).values[k])
        .collect()
}

fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0);
    (m, v.sqrt())
}

/// The sample mean is within 4 standard errors of `mean`, and the sample sd within the 4-sigma
/// bounds of the chi-square (normal) approximation, sd_hat/sd = 1 +- 4/sqrt(2(n-1)).
fn assert_moments(x: &[f64], mean: f64, sd: f64, what: &str) {
    let n = x.len() as f64;
    let (m, s) = mean_sd(x);
    let se = sd / n.sqrt();
    assert!(
        (m - mean).abs() < 4.0 * se,
        "{what}: mean {m}, expected {mean} +- {}",
        4.0 * se
    );
    let band = 4.0 / (2.0 * (n - 1.0)).sqrt();
    assert!(
        (s / sd - 1.0).abs() < band,
        "{what}: sd {s}, expected {sd} (ratio within 1 +- {band})"
    );
}

const N_MC: u64 = 4000;

fn mc_campaign() -> Campaign {
    campaign(&format!(
        "{}[dispersions]
m1_kg = {{ dist = \"normal\", sd = 0.01, relative = true }}
m2_kg = {{ dist = \"lognormal\", median = 5000, sigma = 0.1 }}
m3_kg = {{ dist = \"uniform\", low = 0.9, high = 1.1, relative = true }}
eps_i_m = {{ dist = \"truncated_normal\", mean = 0, sd = 1, low = 1.5, high = 3 }}
theta_i_deg = {{ dist = \"truncated_normal\", mean = 30, sd = 1, low = 35, high = 36 }}
",
        header(N_MC, "monte_carlo")
    ))
}

#[test]
fn monte_carlo_relative_normal_has_its_mean_and_sd() {
    let c = mc_campaign();
    let m1 = column(&c, "m1_kg");
    // Relative: value = nominal x N(1, 0.01).
    assert_moments(&m1, 90_600.0, 906.0, "m1_kg");
}

#[test]
fn monte_carlo_lognormal_has_its_median_and_log_sd() {
    let c = mc_campaign();
    let m2 = column(&c, "m2_kg");
    let n = m2.len() as f64;
    let below = m2.iter().filter(|&&v| v < 5000.0).count() as f64 / n;
    assert!(
        (below - 0.5).abs() < 4.0 * (0.25 / n).sqrt(),
        "P(X < median) = {below}"
    );
    let logs: Vec<f64> = m2.iter().map(|v| v.ln()).collect();
    assert_moments(&logs, 5000f64.ln(), 0.1, "ln m2_kg");
    assert!(m2.iter().all(|&v| v > 0.0));
}

#[test]
fn monte_carlo_uniform_stays_in_its_bounds() {
    let c = mc_campaign();
    let m3 = column(&c, "m3_kg");
    let (lo, hi) = (9060.0 * 0.9, 9060.0 * 1.1);
    assert!(m3.iter().all(|&v| v >= lo && v < hi), "inside [{lo}, {hi})");
    assert_moments(&m3, 9060.0, (hi - lo) / 12f64.sqrt(), "m3_kg");
    // Both ends are reached.
    assert!(m3.iter().any(|&v| v < lo + 0.01 * (hi - lo)));
    assert!(m3.iter().any(|&v| v > hi - 0.01 * (hi - lo)));
}

#[test]
fn truncated_normal_never_leaves_its_window_and_has_the_closed_form_mean() {
    let c = mc_campaign();
    // The window (1.5, 3) of N(0, 1) holds P = 0.0655: drawn by rejection.
    let eps = column(&c, "eps_i_m");
    assert!(eps.iter().all(|&v| v > 1.5 && v < 3.0));
    // mpmath: mean 1.9109517359831113, sd 0.33635123443315789.
    let d = Distribution::TruncatedNormal {
        mean: 0.0,
        sd: 1.0,
        low: 1.5,
        high: 3.0,
    };
    assert!((d.mean() - 1.910_951_735_983_111_3).abs() < 1e-12);
    assert!((d.sd() - 0.336_351_234_433_157_9).abs() < 1e-12);
    assert_moments(&eps, d.mean(), d.sd(), "eps_i_m");
    // The window (35, 36) is 5 to 6 sd out (P = 2.9e-7): drawn by inverse CDF.
    let theta = column(&c, "theta_i_deg");
    assert!(theta.iter().all(|&v| v > 35.0 && v < 36.0));
    let far = Distribution::TruncatedNormal {
        mean: 30.0,
        sd: 1.0,
        low: 35.0,
        high: 36.0,
    };
    assert_moments(&theta, far.mean(), far.sd(), "theta_i_deg");
    // Not a clipped normal: nothing piles up at the bounds.
    assert!(theta.iter().all(|&v| v != 35.0 && v != 36.0));
}

#[test]
fn distribution_draws_match_their_closed_forms_directly() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let n = 4000;
    for d in [
        Distribution::Normal { mean: 2.0, sd: 3.0 },
        Distribution::Uniform {
            low: -1.0,
            high: 4.0,
        },
        Distribution::TruncatedNormal {
            mean: 0.0,
            sd: 2.0,
            low: -1.0,
            high: 5.0,
        },
        Distribution::LogNormal {
            median: 1.0,
            sigma: 0.2,
        },
    ] {
        let x: Vec<f64> = (0..n).map(|_| d.sample(&mut rng)).collect();
        assert_moments(&x, d.mean(), d.sd(), d.kind());
        // The quantiles of a uniform grid have the same moments (to the grid's resolution).
        let q: Vec<f64> = (0..n)
            .map(|k| d.quantile((k as f64 + 0.5) / n as f64))
            .collect();
        assert_moments(&q, d.mean(), d.sd(), d.kind());
    }
    let fixed = Distribution::Fixed { value: 3.5 };
    assert_eq!(fixed.sample(&mut rng), 3.5);
    assert_eq!(fixed.quantile(0.1), 3.5);
}

#[test]
fn latin_hypercube_puts_one_sample_in_each_stratum() {
    let n = 500;
    let c = campaign(&format!(
        "{}[dispersions]
eps_i_m = {{ dist = \"uniform\", low = 0, high = 1 }}
k_theta_per_rad = {{ dist = \"uniform\", low = 0, high = 1 }}
reel_speed_factor1 = {{ dist = \"uniform\", low = 0, high = 1 }}
theta_i_deg = {{ dist = \"normal\", mean = 30, sd = 2 }}
",
        header(n, "latin_hypercube")
    ));
    let mut columns = Vec::new();
    for name in ["eps_i_m", "k_theta_per_rad", "reel_speed_factor1"] {
        // uniform(0, 1): the value is u itself.
        let mut u = column(&c, name);
        columns.push(u.clone());
        u.sort_by(f64::total_cmp);
        for (k, &u) in u.iter().enumerate() {
            let (lo, hi) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
            assert!(u >= lo && u < hi, "{name}: sample {u} not in stratum {k}");
        }
    }
    // A normal dimension: one sample per stratum of its CDF (to rounding).
    let mut p: Vec<f64> = column(&c, "theta_i_deg")
        .iter()
        .map(|x| normal_cdf((x - 30.0) / 2.0))
        .collect();
    p.sort_by(f64::total_cmp);
    for (k, &p) in p.iter().enumerate() {
        let (lo, hi) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
        assert!(p >= lo - 1e-12 && p < hi + 1e-12, "stratum {k}: {p}");
    }
    // The dimensions are permuted independently: no strong correlation between them.
    let (a, b) = (&columns[0], &columns[1]);
    let (ma, sa) = mean_sd(a);
    let (mb, sb) = mean_sd(b);
    let r = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - ma) * (y - mb))
        .sum::<f64>()
        / ((n - 1) as f64 * sa * sb);
    assert!(r.abs() < 4.0 / (n as f64).sqrt(), "correlation {r}");
    // Outside the hypercube there is no case.
    assert!(matches!(
        Sampler::new(&c).case(n),
        Err(CaseError::OutsideHypercube { .. })
    ));
}

#[test]
fn a_case_depends_on_seed_and_index_alone() {
    let text = format!(
        "{}[dispersions]
m1_kg = {{ dist = \"normal\", sd = 0.01, relative = true }}
theta_i_deg = {{ dist = \"truncated_normal\", mean = 30, sd = 1, low = 28, high = 32 }}
[sensor]
theta_sd_deg = 0.01
eps_bias_m = {{ dist = \"normal\", sd = 0.01 }}
[stationkeeping_lengths]
mode = \"trimmed\"
mass_estimate_error = {{ dist = \"normal\", sd = 0.001 }}
",
        header(50, "monte_carlo")
    );
    for sampling in ["monte_carlo", "latin_hypercube"] {
        let c = campaign(&text.replace("monte_carlo", sampling));
        let forward = Sampler::new(&c);
        let backward = Sampler::new(&c);
        let a: Vec<_> = (0..c.cases).map(|i| forward.case(i).unwrap()).collect();
        let mut b: Vec<_> = (0..c.cases)
            .rev()
            .map(|i| backward.case(i).unwrap())
            .collect();
        b.reverse();
        assert_eq!(a, b, "{sampling}: order does not matter");
        for i in [0, 17, 49] {
            assert_eq!(
                case_inputs(&c, i).unwrap(),
                a[i as usize],
                "{sampling}: alone"
            );
            assert_eq!(forward.case(i).unwrap(), a[i as usize], "{sampling}: again");
            assert_eq!(a[i as usize].case_id, i);
            assert_eq!(forward.values(i).unwrap(), a[i as usize].values);
        }
        assert_ne!(a[0].values, a[1].values);
    }
    // Monte Carlo: the number of cases does not change case i.
    let small = campaign(&text);
    let large = campaign(&text.replace("cases = 50", "cases = 5000"));
    assert_eq!(
        Sampler::new(&small).case(7).unwrap(),
        Sampler::new(&large).case(7).unwrap()
    );
    // Another seed, other numbers.
    let other = campaign(&text.replace("seed = 99", "seed = 100"));
    assert_ne!(
        Sampler::new(&small).case(7).unwrap().values,
        Sampler::new(&other).case(7).unwrap().values
    );
}

#[test]
fn inputs_reach_the_parameters_and_trimmed_lengths_follow_the_estimates() {
    let c = campaign(&format!(
        "{}[dispersions]
m1_kg = {{ dist = \"normal\", sd = 0.01, relative = true }}
ea_n = {{ dist = \"uniform\", low = 0.95, high = 1.05, relative = true }}
[sensor]
theta_bias_deg = {{ dist = \"normal\", sd = 0.01 }}
eps_bias_m = 0.002
[stationkeeping_lengths]
mode = \"trimmed\"
mass_estimate_error = {{ dist = \"normal\", sd = 0.001 }}
",
        header(20, "monte_carlo")
    ));
    let names = c.input_names();
    let s = Sampler::new(&c);
    for i in 0..20 {
        let ci = s.case(i).unwrap();
        let v = |n: &str| ci.values[names.iter().position(|x| x == n).unwrap()];
        assert_eq!(ci.params.m1_kg, v("m1_kg"));
        assert_eq!((ci.params.ea1_n, ci.params.ea2_n), (v("ea_n"), v("ea_n")));
        assert_eq!(v("sensor_eps_bias_m"), 0.002);
        assert_eq!(v("sensor_length_bias_m"), 0.0);
        let m1_est = ci.params.m1_kg * (1.0 + v("m1_estimate_error"));
        let m3_est = ci.params.m3_kg * (1.0 + v("m3_estimate_error"));
        let expected = ci.params.l_sk1_m * m1_est / m3_est;
        assert_eq!(ci.params.l_sk2_m, expected);
        assert_eq!(v("l_sk2_m"), expected);
        assert!(ci.sensor.is_some());
        // The damper tuning stays at the design (the hardware was built for it).
        assert_eq!(ci.params.damper_k2_n_per_m, c.base.damper_k2_n_per_m);
    }
}

#[test]
fn physically_impossible_draws_reject_the_case_not_the_campaign() {
    let c = campaign(&format!(
        "{}[dispersions]\nm2_kg = {{ dist = \"normal\", mean = 10, sd = 100 }}\n",
        header(200, "monte_carlo")
    ));
    let s = Sampler::new(&c);
    let mut rejected = 0;
    for i in 0..c.cases {
        let v = s.values(i).unwrap()[0];
        match s.case(i) {
            Ok(ci) => assert!(v > 0.0 && ci.params.m2_kg == v),
            Err(CaseError::Rejected(reason)) => {
                rejected += 1;
                assert!(v <= 0.0, "{v}");
                assert!(
                    reason.contains("m2_kg") && reason.contains("not physical"),
                    "{reason}"
                );
            }
            Err(e) => panic!("case {i}: {e}"),
        }
    }
    assert!(rejected > 50 && rejected < 150, "{rejected} of 200");
    // Estimated masses below zero reject the case too.
    let c = campaign(&format!(
        "{}[stationkeeping_lengths]\nmode = \"trimmed\"\nmass_estimate_error = {{ dist = \"uniform\", low = -1.5, high = 0 }}\n",
        header(40, "monte_carlo")
    ));
    let s = Sampler::new(&c);
    let reasons: Vec<String> = (0..40)
        .filter_map(|i| s.case(i).err().map(|e| e.to_string()))
        .collect();
    assert!(!reasons.is_empty());
    assert!(
        reasons.iter().all(|r| r.contains("estimated masses")),
        "{reasons:?}"
    );
}

#[test]
fn nominal_inputs_are_the_undispersed_noiseless_design() {
    let c = campaign(&format!(
        "{}[set]\nm2_kg = 5100\n[dispersions]
m2_kg = {{ dist = \"normal\", sd = 0.01, relative = true }}
theta_i_deg = {{ dist = \"normal\", mean = 31, sd = 1 }}
[sensor]
theta_sd_deg = 0.1
theta_bias_deg = 0.5
[stationkeeping_lengths]
mode = \"trimmed\"
mass_estimate_error = 0.01
",
        header(5, "monte_carlo")
    ));
    let nom = nominal_inputs(&c);
    assert_eq!(nom.case_id, NOMINAL_CASE_ID);
    assert_eq!(nom.params, c.base);
    assert!(nom.sensor.is_none());
    assert_eq!(nom.values, [5100.0, 30.0, 0.0, 0.0, 0.0, 0.0, 0.0, 9090.0]);
    assert_eq!(nom.values.len(), c.input_names().len());
}

/// FNV-1a 64 over the bits of every sampled value of cases 0..20.
fn inputs_hash(c: &Campaign) -> String {
    let s = Sampler::new(c);
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for i in 0..20 {
        for v in s.values(i).unwrap() {
            for b in v.to_bits().to_le_bytes() {
                h ^= u64::from(b);
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
    }
    format!("{h:016x}")
}

fn golden_campaign(sampling: &str) -> Campaign {
    campaign(&format!(
        "{}[dispersions]
ea_n = {{ dist = \"uniform\", low = 0.95, high = 1.05, relative = true }}
eps_i_m = {{ dist = \"truncated_normal\", mean = 0, sd = 1, low = 1.5, high = 3 }}
m1_kg = {{ dist = \"normal\", sd = 0.01, relative = true }}
m2_kg = {{ dist = \"lognormal\", sigma = 0.1 }}
theta_i_deg = {{ dist = \"truncated_normal\", mean = 30, sd = 1, low = 35, high = 36 }}
[sensor]
theta_bias_deg = {{ dist = \"normal\", sd = 0.005 }}
eps_bias_m = {{ dist = \"lognormal\", median = 0.01, sigma = 0.3 }}
[stationkeeping_lengths]
mode = \"trimmed\"
mass_estimate_error = {{ dist = \"normal\", sd = 0.001 }}
",
        header(20, sampling)
    ))
}

/// Regression pin: the sampled inputs of the first 20 cases of a fixed campaign. A change means
/// the same campaign file now gives other cases (a dependency's sampler, rand_distr's math
/// backend (`std_math`, CRATES.md), the draw order or the stream layout changed); recompute the
/// value only for a deliberate change.
#[test]
fn regress_sampled_inputs_of_the_first_20_cases() {
    assert_eq!(
        inputs_hash(&golden_campaign("monte_carlo")),
        "791efe9f58f2c1f5",
        "Monte Carlo"
    );
    assert_eq!(
        inputs_hash(&golden_campaign("latin_hypercube")),
        "95598707348c2b21",
        "Latin hypercube"
    );
}

/// Regression pin of the noise sequence of one case.
#[test]
fn regress_noise_sequence_of_one_case() {
    let c = golden_campaign("monte_carlo");
    let mut spec = c.sensor.clone().unwrap();
    spec.theta_sd_deg = 0.01;
    spec.eps_sd_m = 0.005;
    spec.length_sd_m = 0.02;
    let sensor = NoisySensor::new(&spec, SensorBiases::default(), c.seed, 3);
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for e in sensor.sequence(100) {
        for v in [e.theta_rad, e.eps_m, e.l1_m, e.l2_m] {
            for b in v.to_bits().to_le_bytes() {
                h ^= u64::from(b);
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
    }
    assert_eq!(format!("{h:016x}"), "9617733daaace0b8");
}

// ---------------------------------------------------------------------------------------------
// Sensor noise.

fn sensor_spec(theta_sd_deg: f64, eps_sd_m: f64, length_sd_m: f64) -> SensorSpec {
    SensorSpec {
        rate_hz: 2.0,
        theta_sd_deg,
        theta_bias_deg: Distribution::Fixed { value: 0.0 },
        eps_sd_m,
        eps_bias_m: Distribution::Fixed { value: 0.0 },
        length_sd_m,
        length_bias_m: Distribution::Fixed { value: 0.0 },
    }
}

#[test]
fn the_sampler_is_shared_across_threads_and_sensors_move_to_them() {
    fn shared<T: Send + Sync>() {}
    fn sent<T: Send>() {}
    shared::<Sampler>();
    sent::<NoisySensor>();
    sent::<tethermc::campaign::sampling::CaseInputs>();
}

#[test]
fn zero_noise_and_zero_bias_give_exactly_zero_errors() {
    let mut s = NoisySensor::new(&sensor_spec(0.0, 0.0, 0.0), SensorBiases::default(), 1, 0);
    assert_eq!(s.next_update_s(), 0.0, "the first sample is at t = 0");
    let e = s.update();
    assert_eq!(e, MeasurementError::default());
    assert!(
        e.theta_rad.to_bits() == 0 && e.eps_m.to_bits() == 0,
        "+0.0, not -0.0"
    );
    // Nothing changes after the first sample: no restarts for the integrator.
    assert_eq!(s.next_update_s(), f64::INFINITY);
    assert!(s
        .sequence(50)
        .iter()
        .all(|e| *e == MeasurementError::default()));
    // The same through a campaign with a zero [sensor].
    let c = campaign(&format!(
        "{}[sensor]\nrate_hz = 1\n",
        header(3, "monte_carlo")
    ));
    for i in 0..3 {
        let mut s = case_inputs(&c, i).unwrap().sensor.unwrap();
        assert_eq!(s.initial(), MeasurementError::default());
        assert_eq!(s.next_update_s(), f64::INFINITY);
    }
}

#[test]
fn a_constant_bias_is_held_from_t0_without_further_updates() {
    let biases = SensorBiases {
        theta_deg: 0.5,
        eps_m: -0.01,
        length_m: 0.2,
    };
    let mut s = NoisySensor::new(&sensor_spec(0.0, 0.0, 0.0), biases, 1, 4);
    let e = s.initial();
    assert_eq!(e.theta_rad, 0.5f64.to_radians());
    assert_eq!((e.eps_m, e.l1_m, e.l2_m), (-0.01, 0.2, 0.2));
    assert_eq!(s.initial(), e, "initial() draws once");
    assert_eq!(s.samples_taken(), 1);
    assert_eq!(s.next_update_s(), f64::INFINITY);
}

#[test]
fn a_known_sd_shows_in_10000_held_samples() {
    let n = 10_000;
    let biases = SensorBiases {
        theta_deg: 0.002,
        eps_m: 0.0,
        length_m: -0.1,
    };
    let s = NoisySensor::new(&sensor_spec(0.01, 0.005, 0.02), biases, 11, 2);
    let seq = s.sequence(n);
    let theta: Vec<f64> = seq.iter().map(|e| e.theta_rad).collect();
    let eps: Vec<f64> = seq.iter().map(|e| e.eps_m).collect();
    let l1: Vec<f64> = seq.iter().map(|e| e.l1_m).collect();
    let l2: Vec<f64> = seq.iter().map(|e| e.l2_m).collect();
    // theta: the spec is in degrees, the error in radians.
    assert_moments(&theta, 0.002f64.to_radians(), 0.01f64.to_radians(), "theta");
    assert_moments(&eps, 0.0, 0.005, "eps");
    assert_moments(&l1, -0.1, 0.02, "l1");
    assert_moments(&l2, -0.1, 0.02, "l2");
    // The two length noises are independent, and successive samples are uncorrelated.
    let corr = |a: &[f64], b: &[f64]| {
        let (ma, sa) = mean_sd(a);
        let (mb, sb) = mean_sd(b);
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - ma) * (y - mb))
            .sum::<f64>()
            / ((a.len() - 1) as f64 * sa * sb)
    };
    let bound = 4.0 / (n as f64).sqrt();
    assert!(corr(&l1, &l2).abs() < bound);
    assert!(corr(&eps[1..], &eps[..n - 1]).abs() < bound);
}

#[test]
fn the_noise_sequence_is_reproducible_and_independent_of_queries() {
    let spec = sensor_spec(0.01, 0.005, 0.01);
    let make = || NoisySensor::new(&spec, SensorBiases::default(), 77, 5);
    let reference = make().sequence(200);
    // Re-created: identical. Queried 0, 1 or 3 times between updates: identical.
    for queries in [0, 1, 3] {
        let mut s = make();
        let mut got = Vec::new();
        for k in 0..200 {
            for _ in 0..queries {
                assert_eq!(s.next_update_s(), k as f64 * 0.5, "sample k at k / rate_hz");
            }
            got.push(s.update());
            assert_eq!(s.held(), got[k]);
        }
        assert_eq!(got, reference, "{queries} queries per update");
    }
    // The k-th held error, replayed.
    let s = make();
    for k in [0, 1, 57, 199] {
        assert_eq!(s.held_error(k), reference[k as usize]);
    }
    // A clone continues the same sequence.
    let mut a = make();
    for _ in 0..10 {
        a.update();
    }
    let mut b = a.clone();
    assert_eq!(a, b);
    assert_eq!(a.update(), b.update());
    assert_eq!(b.held(), reference[10]);
    // Other cases and other seeds have other sequences; the noise stream is not the
    // parameter stream.
    let other_case = NoisySensor::new(&spec, SensorBiases::default(), 77, 6).sequence(5);
    let other_seed = NoisySensor::new(&spec, SensorBiases::default(), 78, 5).sequence(5);
    assert_ne!(other_case, reference[..5]);
    assert_ne!(other_seed, reference[..5]);
    // Through the sampler: the case's sensor is the one built from (seed, case).
    let c = campaign(&format!(
        "{}[sensor]\nrate_hz = 2\ntheta_sd_deg = 0.01\neps_sd_m = 0.005\nlength_sd_m = 0.01\n",
        header(10, "monte_carlo").replace("seed = 99", "seed = 77")
    ));
    let from_case = case_inputs(&c, 5).unwrap().sensor.unwrap();
    assert_eq!(from_case.sequence(200), reference);
}

/// A draw that overflows (normal(1e308, 1e308) passes f64::MAX for z > 0.8) rejects its case
/// with the reason; no case runs with an infinite input.
#[test]
fn a_sampled_input_that_overflows_rejects_its_case() {
    let c = campaign(
        r#"
name = "overflow"
scenario = "stationkeeping"
cases = 60
seed = 2
[sensor]
theta_bias_deg = { dist = "normal", mean = 1e308, sd = 1e308 }
"#,
    );
    let sampler = Sampler::new(&c);
    let (mut rejected, mut ran) = (0, 0);
    for i in 0..c.cases {
        match sampler.case(i) {
            Ok(ci) => {
                assert!(ci.values.iter().all(|v| v.is_finite()), "{:?}", ci.values);
                ran += 1;
            }
            Err(CaseError::Rejected(reason)) => {
                assert!(reason.contains("not finite"), "{reason}");
                rejected += 1;
            }
            Err(e) => panic!("case {i}: {e}"),
        }
    }
    assert!(rejected > 0 && ran > 0, "{rejected} rejected, {ran} ran");
}

#[test]
fn latin_hypercube_size_is_bounded_at_load_time() {
    let text = |cases: u64| {
        format!(
            "name = \"big\"\nscenario = \"stationkeeping\"\ncases = {cases}\nseed = 1\n\
             sampling = \"latin_hypercube\"\n"
        )
    };
    let max = tethermc::campaign::spec::LHS_MAX_CASES;
    assert!(Campaign::parse(&text(max), "big.toml").is_ok());
    let err = Campaign::parse(&text(max + 1), "big.toml").unwrap_err();
    let message = err.to_string();
    assert!(
        message.starts_with("big.toml:3:9: cases:") && message.contains("monte_carlo"),
        "{message}"
    );
}

/// A rejected case keeps a value in every input column, the derived l_sk2_m of trimmed lengths
/// too, and its reason names the input at fault (not what was derived from it).
#[test]
fn rejected_draws_fill_every_column_and_name_the_input() {
    let trimmed = "[stationkeeping_lengths]\nmode = \"trimmed\"\n";
    // exp(2000 z) overflows for z > 0.355: about a third of the draws.
    let c = campaign(&format!(
        "{}{trimmed}[dispersions]\nk_theta_per_rad = {{ dist = \"lognormal\", sigma = 2000, relative = true }}\n",
        header(40, "monte_carlo")
    ));
    let s = Sampler::new(&c);
    let names = c.input_names();
    let (mut ok, mut rejected) = (0, 0);
    for i in 0..c.cases {
        assert_eq!(s.values(i).unwrap().len(), names.len(), "case {i}");
        match s.case(i) {
            Ok(_) => ok += 1,
            Err(CaseError::Rejected(e)) => {
                assert!(
                    e.starts_with("sampled k_theta_per_rad = inf is not finite"),
                    "{e}"
                );
                rejected += 1;
            }
            Err(e) => panic!("case {i}: {e}"),
        }
    }
    assert!(ok > 0 && rejected > 0, "{ok} ok, {rejected} rejected");

    // m1 mostly negative: the mass is at fault, not the masses estimated from it.
    let c = campaign(&format!(
        "{}{trimmed}[dispersions]\nm1_kg = {{ dist = \"uniform\", low = -1, high = 0.001, relative = true }}\n",
        header(20, "monte_carlo")
    ));
    let s = Sampler::new(&c);
    let reasons: Vec<String> = (0..c.cases)
        .filter_map(|i| s.case(i).err().map(|e| e.to_string()))
        .collect();
    assert!(reasons.len() > 15, "{reasons:?}");
    for e in &reasons {
        assert!(e.contains("m1_kg") && !e.contains("estimated"), "{e}");
    }
}
