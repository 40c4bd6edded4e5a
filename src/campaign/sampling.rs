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
//! Sobol' sampling takes the quantiles at scrambled Sobol' point i ([`crate::uq::sobol`],
//! scrambled from `seed ^ SOBOL_SEED_SALT`). The sensor noise has a stream of its own
//! ([`super::noise`]).
//!
//! Under `[sensitivity]` case i is run i of a Saltelli design ([`SaltelliDesign`]): base row
//! j = i / (d + 2) draws 2d unit coordinates, scrambled Sobol' point j (Sobol' sampling) or 2d
//! uniforms of stream j of `seed ^ SALTELLI_SEED_SALT` (Monte Carlo); the d varied inputs
//! take the quantiles of A's, B's or AB_k's coordinates, a fixed input its value. The runs of
//! a base row share their random streams (sensor noise, Station forcing, accelerometer):
//! [`CaseInputs::noise_id`] is j, so that f_A - f_ABk differs by input k alone.

use super::dist::Distribution;
use super::noise::{NoisySensor, SensorBiases};
use super::spec::{Campaign, Sampling, SensorSpec, SkLengths};
use crate::physics::params::{ParamSpec, Params};
use crate::uq::sensitivity::SaltelliDesign;
use crate::uq::sobol::ScrambledSobol;
use rand::distr::Open01;
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use std::collections::HashMap;
use std::fmt;

/// The `case_id` of [`nominal_inputs`]: not a case of the campaign.
pub const NOMINAL_CASE_ID: u64 = u64::MAX;

/// XORed into the seed for the Latin hypercube permutations ("lhs_perm" in ASCII); stream d is
/// dimension d.
pub const LHS_SEED_SALT: u64 = 0x6c68_735f_7065_726d;

/// XORed into the seed for the Sobol' scramble ("sobol_pt" in ASCII).
pub const SOBOL_SEED_SALT: u64 = 0x736f_626f_6c5f_7074;

/// XORed into the seed for a Monte Carlo Saltelli design's base rows ("saltelli" in ASCII);
/// stream j is base row j.
pub const SALTELLI_SEED_SALT: u64 = 0x7361_6c74_656c_6c69;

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
    /// The id the case's random streams are drawn from (sensor noise, Station forcing,
    /// accelerometer): `case_id`, or under a Saltelli design the case's base row.
    pub noise_id: u64,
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
    /// Subset simulation: the standard normal point of each case run ([`Sampler::with_points`]).
    points: HashMap<u64, Vec<f64>>,
    /// Sobol' sampling: the scrambled points (2d dimensions under a Saltelli design).
    sobol: Option<ScrambledSobol>,
    /// `[sensitivity]`: the design and the positions in `inputs` of its varied inputs.
    design: Option<(SaltelliDesign, Vec<usize>)>,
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
    /// A Saltelli design has exactly `cases` runs; Sobol' points, at most 2^32.
    #[error("case {case_id} is outside the design of {cases} cases")]
    OutsideDesign { case_id: u64, cases: u64 },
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
            Sampling::MonteCarlo | Sampling::Subset | Sampling::Sobol => Vec::new(),
            Sampling::LatinHypercube => (0..inputs.len() as u64)
                .map(|d| lhs_permutation(c.seed, c.cases, d))
                .collect(),
        };
        let names = c.input_names();
        let design = c.saltelli_design().map(|d| {
            let varied = c.sensitivity_inputs();
            let at = varied
                .iter()
                .map(|v| names.iter().position(|n| n == v).expect("an input name"))
                .collect();
            (d, at)
        });
        let dimensions = design.as_ref().map_or(inputs.len(), |(d, _)| 2 * d.inputs);
        let sobol = (c.sampling == Sampling::Sobol).then(|| {
            ScrambledSobol::new(dimensions, c.seed ^ SOBOL_SEED_SALT).expect(
                "the direction numbers cover 2 dimensions per parameter (tests/sensitivity.rs)",
            )
        });
        Sampler {
            seed: c.seed,
            cases: c.cases,
            sampling: c.sampling,
            base: c.base.clone(),
            inputs,
            names,
            sensor: c.sensor.clone(),
            trimmed,
            perms,
            points: HashMap::new(),
            sobol,
            design,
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
        let noise_id = match &self.design {
            Some((d, _)) => case_id / d.runs_per_row(),
            None => case_id,
        };
        let sensor = self
            .sensor
            .as_ref()
            .map(|s| NoisySensor::new(s, draw.biases, self.seed, noise_id));
        Ok(CaseInputs {
            case_id,
            params: draw.params,
            values: draw.values,
            sensor,
            noise_id,
        })
    }

    /// The sampler of a subset simulation whose cases were run at `points` (by case id), so
    /// that [`Sampler::case`] gives them again (a trace, a replay).
    pub fn with_points(mut self, points: HashMap<u64, Vec<f64>>) -> Sampler {
        self.points = points;
        self
    }

    /// The inputs of case `case_id` at the standard normal point `z` (one value per input):
    /// each input is F^-1(Phi(z_i)) of its distribution (subset simulation).
    pub fn case_at(&self, case_id: u64, z: &[f64]) -> Result<CaseInputs, CaseError> {
        let x = self.raw_at(z);
        self.inputs_of(case_id, self.draw_from(x))
    }

    /// The input values at `z` ([`Sampler::case_at`]), also when they are rejected.
    pub fn values_at(&self, z: &[f64]) -> Vec<f64> {
        self.draw_from(self.raw_at(z)).values
    }

    /// The number of sampled inputs: the dimension of a subset simulation's standard normal
    /// space.
    pub fn dimension(&self) -> usize {
        self.inputs.len()
    }

    /// The raw draws at the standard normal point `z`: F^-1(Phi(z_i)) per input.
    fn raw_at(&self, z: &[f64]) -> Vec<f64> {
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
        if let Some((design, varied)) = &self.design {
            return self.saltelli_draws(design, varied, case_id);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(case_id);
        match self.sampling {
            Sampling::MonteCarlo => Ok(self
                .inputs
                .iter()
                .map(|i| i.dist.sample(&mut rng))
                .collect()),
            Sampling::Subset => self
                .points
                .get(&case_id)
                .map(|z| self.raw_at(z))
                .ok_or(CaseError::Chained { case_id }),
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
            Sampling::Sobol => {
                let point = self.sobol_point(case_id, case_id)?;
                Ok(self
                    .inputs
                    .iter()
                    .zip(point)
                    .map(|(input, u)| input.dist.quantile(u))
                    .collect())
            }
        }
    }

    /// Scrambled Sobol' point `index`, for case `case_id`.
    fn sobol_point(&self, case_id: u64, index: u64) -> Result<Vec<f64>, CaseError> {
        let sobol = self.sobol.as_ref().expect("Sobol' sampling has its points");
        let index = u32::try_from(index).map_err(|_| CaseError::OutsideDesign {
            case_id,
            cases: self.cases,
        })?;
        Ok(sobol.point(index))
    }

    /// Run `case_id` of the Saltelli `design`: its varied inputs (at positions `varied`) from
    /// its base row's coordinates, the others at their fixed values.
    fn saltelli_draws(
        &self,
        design: &SaltelliDesign,
        varied: &[usize],
        case_id: u64,
    ) -> Result<Vec<f64>, CaseError> {
        let (row, role) = design.locate(case_id).ok_or(CaseError::OutsideDesign {
            case_id,
            cases: self.cases,
        })?;
        let coordinates = match self.sampling {
            Sampling::Sobol => self.sobol_point(case_id, row)?,
            _ => {
                let mut rng = ChaCha8Rng::seed_from_u64(self.seed ^ SALTELLI_SEED_SALT);
                rng.set_stream(row);
                (0..2 * design.inputs).map(|_| rng.sample(Open01)).collect()
            }
        };
        let u = design.unit_point(role, &coordinates);
        // A fixed distribution's quantile is its value at any u.
        let mut x: Vec<f64> = self.inputs.iter().map(|i| i.dist.quantile(0.5)).collect();
        for (&at, u) in varied.iter().zip(u) {
            x[at] = self.inputs[at].dist.quantile(u);
        }
        Ok(x)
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
        noise_id: NOMINAL_CASE_ID,
    }
}
