//! Each case's inputs: the dispersed parameters, the sensor biases and noise stream, the trimmed
//! station-keeping lengths.
//!
//! Case i's sampled inputs and noise come from (seed, i) alone (Latin hypercube: from seed,
//! cases and i), so the same file gives the same numbers at any thread count and any case can
//! be re-run alone. The case's parameter stream is `ChaCha8Rng::seed_from_u64(seed)` on stream
//! i; it draws, in order, the dispersions (by name), the sensor biases (theta, eps, length) and
//! the mass estimate errors (m1, m3). Monte Carlo draws each input from that stream; Latin
//! hypercube takes u = (perm_d[i] + jitter) / cases with perm_d a permutation of 0..cases from
//! (seed, d) alone and the jitter from the case's stream, and the input is the quantile at u.
//! The sensor noise has a stream of its own ([`super::noise`]).

use super::dist::Distribution;
use super::noise::{NoisySensor, SensorBiases};
use super::spec::{Campaign, Sampling, SensorSpec, SkLengths};
use crate::physics::params::{ParamSpec, Params};
use rand::distr::Open01;
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use std::fmt;

/// The `case_id` of [`nominal_inputs`]: not a case of the campaign.
pub const NOMINAL_CASE_ID: u64 = u64::MAX;

/// XORed into the seed for the Latin hypercube permutations ("lhs_perm" in ASCII); stream d is
/// dimension d.
pub const LHS_SEED_SALT: u64 = 0x6c68_735f_7065_726d;

/// Everything one case needs to run.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseInputs {
    pub case_id: u64,
    /// The campaign's base parameters with this case's draws applied.
    pub params: Params,
    /// One value per `Campaign::input_names()`, in that order (parameters in their own units,
    /// relative dispersions already multiplied by the nominal value).
    pub values: Vec<f64>,
    /// `None` without a `[sensor]` (perfect measurements).
    pub sensor: Option<NoisySensor>,
}

/// Where a sampled number goes.
#[derive(Clone, Copy)]
enum Target {
    Param {
        spec: &'static ParamSpec,
        relative: bool,
        nominal: f64,
    },
    /// 0: theta, 1: eps, 2: length.
    SensorBias(usize),
    /// 0: m1, 1: m3.
    MassError(usize),
}

#[derive(Clone, Copy)]
struct Input {
    dist: Distribution,
    target: Target,
}

/// The campaign's sampling plan, built once per campaign (it holds the Latin hypercube
/// permutations) and shared by all cases; `Send + Sync`.
pub struct Sampler {
    seed: u64,
    cases: u64,
    sampling: Sampling,
    base: Params,
    inputs: Vec<Input>,
    /// The column name of each value of a draw ([`Campaign::input_names`]).
    names: Vec<String>,
    sensor: Option<SensorSpec>,
    trimmed: bool,
    /// Latin hypercube: one permutation of 0..cases per input.
    perms: Vec<Vec<u32>>,
}

impl fmt::Debug for Sampler {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Sampler")
            .field("seed", &self.seed)
            .field("cases", &self.cases)
            .field("sampling", &self.sampling)
            .field("inputs", &self.inputs.len())
            .finish_non_exhaustive()
    }
}

/// Why a case has no inputs to run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CaseError {
    /// A Latin hypercube has exactly `cases` strata.
    #[error("case {case_id} is outside the Latin hypercube of {cases} cases")]
    OutsideHypercube { case_id: u64, cases: u64 },
    /// A subset simulation's case comes from its chain's standard normals
    /// ([`Sampler::case_at`]), not from its id alone.
    #[error(
        "case {case_id} of a subset simulation depends on its chain: it has no inputs of its own"
    )]
    Chained { case_id: u64 },
    /// The sampled inputs are physically impossible: the reason is the row's `error`.
    #[error("{0}")]
    Rejected(String),
}

impl Sampler {
    /// The plan of `c`; for Latin hypercube this shuffles one permutation per input (O(cases)
    /// each).
    pub fn new(c: &Campaign) -> Self {
        let mut inputs: Vec<Input> = c
            .dispersions
            .iter()
            .map(|d| {
                let spec = Params::table()
                    .iter()
                    .find(|s| s.name == d.name)
                    .expect("a validated campaign names known parameters");
                Input {
                    dist: d.dist,
                    target: Target::Param {
                        spec,
                        relative: d.relative,
                        nominal: (spec.get)(&c.base),
                    },
                }
            })
            .collect();
        if let Some(s) = &c.sensor {
            for (i, (_, dist)) in s.biases().into_iter().enumerate() {
                inputs.push(Input {
                    dist: *dist,
                    target: Target::SensorBias(i),
                });
            }
        }
        let trimmed = match c.sk_lengths {
            SkLengths::Design => false,
            SkLengths::Trimmed { mass_error } => {
                for i in 0..2 {
                    inputs.push(Input {
                        dist: mass_error,
                        target: Target::MassError(i),
                    });
                }
                true
            }
        };
        let perms = match c.sampling {
            Sampling::MonteCarlo | Sampling::Subset => Vec::new(),
            Sampling::LatinHypercube => (0..inputs.len() as u64)
                .map(|d| lhs_permutation(c.seed, c.cases, d))
                .collect(),
        };
        Sampler {
            seed: c.seed,
            cases: c.cases,
            sampling: c.sampling,
            base: c.base.clone(),
            inputs,
            names: c.input_names(),
            sensor: c.sensor.clone(),
            trimmed,
            perms,
        }
    }

    /// The inputs of case `case_id`, or why they are physically impossible (a sampled value
    /// outside its parameter's range, inconsistent parameters, a non-positive estimated mass).
    pub fn case(&self, case_id: u64) -> Result<CaseInputs, CaseError> {
        let draw = self.draw(case_id)?;
        self.inputs_of(case_id, draw)
    }

    fn inputs_of(&self, case_id: u64, draw: Draw) -> Result<CaseInputs, CaseError> {
        if let Some(reason) = draw.rejection {
            return Err(CaseError::Rejected(reason));
        }
        let sensor = self
            .sensor
            .as_ref()
            .map(|s| NoisySensor::new(s, draw.biases, self.seed, case_id));
        Ok(CaseInputs {
            case_id,
            params: draw.params,
            values: draw.values,
            sensor,
        })
    }

    /// The inputs of case `case_id` at the standard normal point `z` (one value per input):
    /// each input is F^-1(Phi(z_i)) of its distribution (subset simulation).
    pub fn case_at(&self, case_id: u64, z: &[f64]) -> Result<CaseInputs, CaseError> {
        let x = self.from_standard_normals(z);
        self.inputs_of(case_id, self.draw_from(x))
    }

    /// The input values at `z` ([`Sampler::case_at`]), also when they are rejected.
    pub fn values_at(&self, z: &[f64]) -> Vec<f64> {
        self.draw_from(self.from_standard_normals(z)).values
    }

    /// The number of sampled inputs: the dimension of a subset simulation's standard normal
    /// space.
    pub fn dimension(&self) -> usize {
        self.inputs.len()
    }

    fn from_standard_normals(&self, z: &[f64]) -> Vec<f64> {
        assert_eq!(z.len(), self.inputs.len(), "one standard normal per input");
        self.inputs
            .iter()
            .zip(z)
            .map(|(i, &z)| i.dist.from_standard_normal(z))
            .collect()
    }

    /// The sampled input values of case `case_id` (order of `Campaign::input_names()`), also
    /// when the case is rejected: for the input columns of its error row.
    pub fn values(&self, case_id: u64) -> Result<Vec<f64>, CaseError> {
        self.draw(case_id).map(|d| d.values)
    }

    /// The raw draws of case `case_id`, one per input (factors for relative dispersions).
    fn unit_draws(&self, case_id: u64) -> Result<Vec<f64>, CaseError> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(case_id);
        match self.sampling {
            Sampling::MonteCarlo => Ok(self
                .inputs
                .iter()
                .map(|i| i.dist.sample(&mut rng))
                .collect()),
            Sampling::Subset => Err(CaseError::Chained { case_id }),
            Sampling::LatinHypercube => {
                if case_id >= self.cases {
                    return Err(CaseError::OutsideHypercube {
                        case_id,
                        cases: self.cases,
                    });
                }
                let n = self.cases as f64;
                Ok(self
                    .inputs
                    .iter()
                    .zip(&self.perms)
                    .map(|(input, perm)| {
                        let jitter: f64 = rng.sample(Open01);
                        let k = f64::from(perm[case_id as usize]);
                        // Stratum [k/n, (k+1)/n): guard the upper edge against rounding.
                        let u = ((k + jitter) / n).min(((k + 1.0) / n).next_down());
                        input.dist.quantile(u)
                    })
                    .collect())
            }
        }
    }

    fn draw(&self, case_id: u64) -> Result<Draw, CaseError> {
        Ok(self.draw_from(self.unit_draws(case_id)?))
    }

    /// The parameters and input values of the raw draws `x`, and why they are impossible if
    /// they are.
    fn draw_from(&self, x: Vec<f64>) -> Draw {
        let mut params = self.base.clone();
        let mut values = Vec::with_capacity(x.len() + 1);
        let mut biases = [0.0; 3];
        let mut mass_error = [0.0; 2];
        for (input, &x) in self.inputs.iter().zip(&x) {
            match input.target {
                Target::Param {
                    spec,
                    relative,
                    nominal,
                } => {
                    let v = if relative { nominal * x } else { x };
                    (spec.set)(&mut params, v);
                    values.push(v);
                }
                Target::SensorBias(i) => {
                    biases[i] = x;
                    values.push(x);
                }
                Target::MassError(i) => {
                    mass_error[i] = x;
                    values.push(x);
                }
            }
        }
        // The sampled values themselves first, then what is derived from them.
        let mut rejection = values
            .iter()
            .position(|v| !v.is_finite())
            .map(|i| format!("sampled {} = {} is not finite", self.names[i], values[i]))
            .or_else(|| params.validate().err().map(|e| e.to_string()));
        if self.trimmed {
            let m1_est = params.m1_kg * (1.0 + mass_error[0]);
            let m3_est = params.m3_kg * (1.0 + mass_error[1]);
            let l_sk2_m = params.l_sk1_m * m1_est / m3_est;
            // Every row has the column, a rejected one too.
            values.push(l_sk2_m);
            if rejection.is_none() {
                rejection = if m1_est > 0.0 && m3_est > 0.0 {
                    params.l_sk2_m = l_sk2_m;
                    params.validate().err().map(|e| e.to_string())
                } else {
                    Some(format!(
                        "estimated masses m1 = {m1_est} kg, m3 = {m3_est} kg (errors {}, {}) are not positive",
                        mass_error[0], mass_error[1]
                    ))
                };
            }
        }
        Draw {
            params,
            values,
            biases: SensorBiases {
                theta_deg: biases[0],
                eps_m: biases[1],
                length_m: biases[2],
            },
            rejection,
        }
    }
}

struct Draw {
    params: Params,
    values: Vec<f64>,
    biases: SensorBiases,
    rejection: Option<String>,
}

/// A permutation of 0..cases from (seed, dimension) alone: Fisher-Yates on its own stream.
fn lhs_permutation(seed: u64, cases: u64, dimension: u64) -> Vec<u32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ LHS_SEED_SALT);
    rng.set_stream(dimension);
    let n =
        u32::try_from(cases).expect("a validated Latin hypercube has at most LHS_MAX_CASES cases");
    let mut perm: Vec<u32> = (0..n).collect();
    for i in (1..perm.len()).rev() {
        let j = rng.random_range(0..=i as u64) as usize;
        perm.swap(i, j);
    }
    perm
}

/// The inputs of case `case_id` of `c` (builds a [`Sampler`]; build one yourself for many
/// cases).
pub fn case_inputs(c: &Campaign, case_id: u64) -> Result<CaseInputs, CaseError> {
    Sampler::new(c).case(case_id)
}

/// The nominal run: base parameters, no dispersion, no noise, design lengths. `values` holds
/// the nominal value of each input (the base parameter, zero biases and errors, the design
/// l_sk2).
pub fn nominal_inputs(c: &Campaign) -> CaseInputs {
    let mut values: Vec<f64> = c
        .dispersions
        .iter()
        .map(|d| {
            c.base
                .get(&d.name)
                .expect("a validated campaign names known parameters")
        })
        .collect();
    if c.sensor.is_some() {
        values.extend([0.0; 3]);
    }
    if matches!(c.sk_lengths, SkLengths::Trimmed { .. }) {
        values.extend([0.0, 0.0, c.base.l_sk2_m]);
    }
    CaseInputs {
        case_id: NOMINAL_CASE_ID,
        params: c.base.clone(),
        values,
        sensor: None,
    }
}
