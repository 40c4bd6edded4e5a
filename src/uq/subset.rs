//! Subset simulation: a small failure probability as a product of conditional ones.
//!
//! Au & Beck (2001): P(F) = P(F_1) prod_k P(F_{k+1} | F_k), with F_k = {g <= b_k} and each
//! threshold b_k the p0-quantile of the previous level's limit-state values, so that every
//! factor is about p0 until a level reaches g <= 0. Level 0 is plain Monte Carlo in standard
//! normal space; each later level runs Nc = p0 N Markov chains of Ns = 1/p0 states, started
//! at the previous level's Nc samples beyond the threshold (the seeds, not run again).
//!
//! The chains use the conditional sampling of Papaioannou et al. (2015): the candidate is
//! v_i = rho_i u_i + sqrt(1 - rho_i^2) z_i, z_i standard normal, which leaves the standard
//! normal invariant component by component, and it is accepted when g(v) <= b_k (else the
//! chain stays). sigma_i = sqrt(1 - rho_i^2) = min(1, lambda s_i), with s_i the sample
//! standard deviation of the seeds' component i; lambda starts at 0.6 and is adapted after
//! each step of the chains towards an acceptance rate of 0.44, and a level starts with the
//! lambda the last one ended with. Adapting on whole steps keeps the result independent of
//! how the chains are spread over threads.
//!
//! Case ids ([`Layout`]): level 0 runs 0..N; level k >= 1 runs N - Nc ids from
//! [`Layout::start`], step-major: id = start(k) + (t - 1) Nc + j for step t = 1..Ns-1 of chain
//! j, so that a step of all chains is one contiguous batch. Every random number comes from
//! (seed, id) alone, and the results of the runs decide the rest: the same numbers at any
//! thread count and after a resume.

use super::estimate::{level_cov, Estimate};
use rand::rngs::ChaCha8Rng;
use rand::SeedableRng;
use rand_distr::{Distribution as _, StandardNormal};

/// XORed into the seed for the standard normals of subset simulation ("subset" in ASCII).
pub const SUBSET_SEED_SALT: u64 = 0x7375_6273_6574;

/// The proposal scale factor of the first conditional level (Papaioannou et al. 2015).
pub const LAMBDA_START: f64 = 0.6;
/// The range lambda is kept in: sigma_i = min(1, lambda s_i) reaches 1 (independent
/// proposals) for seeds spread as little as s_i = 0.1.
pub const LAMBDA_MIN: f64 = 0.05;
pub const LAMBDA_MAX: f64 = 10.0;
/// The acceptance rate the proposal scale is adapted towards (Papaioannou et al. 2015).
pub const TARGET_ACCEPTANCE: f64 = 0.44;

/// The settings of one subset simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// The conditional probability of each intermediate level, with 1/p0 and p0 N integers.
    pub p0: f64,
    /// N: the samples of each level.
    pub per_level: u64,
    /// The most levels, level 0 included.
    pub max_levels: u32,
    pub seed: u64,
}

/// Where the runs of each level are in the case ids.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// N.
    pub per_level: u64,
    /// Nc = p0 N.
    pub chains: u64,
    /// Ns = 1/p0: states per chain, the seed included.
    pub steps: u64,
    pub max_levels: u32,
}

/// Where a case id sits in a subset simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Position {
    pub level: u32,
    /// `None` on level 0 (independent draws).
    pub chain: Option<u64>,
    /// 0 on level 0; 1..Ns-1 on the chains (step 0 is the seed, a run of the level before).
    pub step: u64,
}

impl Layout {
    /// The layout of `s`; `None` when 1/p0 or p0 N is not a whole number >= 1.
    pub fn of(s: &Settings) -> Option<Layout> {
        let steps = (1.0 / s.p0).round();
        let chains = s.p0 * s.per_level as f64;
        let whole = |x: f64, exact: f64| (x - exact).abs() <= 1e-9 * exact && x >= 1.0;
        let fits = s.p0 > 0.0
            && s.p0 < 1.0
            && whole(steps, 1.0 / s.p0)
            && whole(chains.round(), chains)
            && steps >= 2.0
            && s.max_levels > 0;
        if !fits {
            return None;
        }
        Some(Layout {
            per_level: s.per_level,
            chains: chains.round() as u64,
            steps: steps as u64,
            max_levels: s.max_levels,
        })
    }

    /// The first id of `level`.
    pub fn start(&self, level: u32) -> u64 {
        match level {
            0 => 0,
            k => self.per_level + u64::from(k - 1) * self.new_runs(),
        }
    }

    /// Runs of a conditional level: every state but the seeds.
    pub fn new_runs(&self) -> u64 {
        self.per_level - self.chains
    }

    /// The most runs: every level run.
    pub fn max_runs(&self) -> u64 {
        self.start(self.max_levels)
    }

    /// Where `id` sits; `None` beyond the last level.
    pub fn locate(&self, id: u64) -> Option<Position> {
        if id >= self.max_runs() {
            return None;
        }
        if id < self.per_level {
            return Some(Position {
                level: 0,
                chain: None,
                step: 0,
            });
        }
        let after = id - self.per_level;
        let k = after / self.new_runs();
        let within = after % self.new_runs();
        Some(Position {
            level: k as u32 + 1,
            chain: Some(within % self.chains),
            step: within / self.chains + 1,
        })
    }
}

/// The model: the limit-state value g at each point of a batch (g <= 0 fails; NaN for a run
/// that could not finish, which counts as failing).
pub trait LimitState {
    type Error;
    /// g at `points[i]`, the input of case `first_id + i`.
    fn evaluate(&mut self, first_id: u64, points: &[Vec<f64>]) -> Result<Vec<f64>, Self::Error>;
}

/// Why a subset simulation stopped without an estimate.
#[derive(Debug, thiserror::Error)]
pub enum SubsetError<E> {
    #[error(transparent)]
    Model(E),
    /// The p0 N-th smallest value ties with the next: the threshold cannot split them, so the
    /// level's probability is not p0 (a margin with steps, or a flag without a margin).
    #[error(
        "level {level} is degenerate: its {rank}th and {next}th smallest limit-state values are both {value}, so no threshold leaves p0 of the samples beyond it (a margin with plateaus, or a flag without a continuous margin)",
        next = rank + 1
    )]
    Degenerate { level: u32, rank: u64, value: f64 },
}

/// One level of the result.
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    pub level: u32,
    /// The threshold that defines the next level (0 on the last level: failure itself).
    pub threshold: f64,
    /// The fraction of this level's samples at or below `threshold`.
    pub p_conditional: f64,
    /// Au & Beck's correlation factor gamma of the chains (0 on level 0).
    pub gamma: f64,
    /// The level's coefficient of variation, sqrt((1 - p)/(N p) (1 + gamma)).
    pub cov: f64,
    /// Accepted candidates over runs (`None` on level 0).
    pub acceptance: Option<f64>,
    /// The proposal scale factor (`None` on level 0).
    pub lambda: Option<f64>,
    pub runs: u64,
}

/// The outcome of a subset simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct SubsetResult {
    pub estimate: Estimate,
    pub levels: Vec<Level>,
    /// Every run of every level.
    pub runs: u64,
    /// Runs that gave NaN (counted as failing).
    pub errored: u64,
    /// The failing sample closest to the origin of standard normal space (the most probable
    /// failing inputs), or the lowest g when none failed: its id, point and g.
    pub design_point: Option<(u64, Vec<f64>, f64)>,
}

/// A sample of a level: its case id, point and limit-state value.
#[derive(Debug, Clone)]
struct Sample {
    id: u64,
    u: Vec<f64>,
    g: f64,
}

/// g with NaN (an errored run) as failing: below every number.
fn key(g: f64) -> f64 {
    if g.is_nan() {
        f64::NEG_INFINITY
    } else {
        g
    }
}

/// `dim` standard normals from (seed, id).
pub fn standard_normals(seed: u64, id: u64, dim: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ SUBSET_SEED_SALT);
    rng.set_stream(id);
    (0..dim).map(|_| StandardNormal.sample(&mut rng)).collect()
}

/// Runs subset simulation of `model` in `dim` standard normal dimensions.
pub fn run<L: LimitState>(
    s: &Settings,
    layout: &Layout,
    dim: usize,
    model: &mut L,
) -> Result<SubsetResult, SubsetError<L::Error>> {
    let points: Vec<Vec<f64>> = (0..layout.per_level)
        .map(|id| standard_normals(s.seed, id, dim))
        .collect();
    let g = model.evaluate(0, &points).map_err(SubsetError::Model)?;
    let mut samples: Vec<Vec<Sample>> = vec![points
        .into_iter()
        .zip(g)
        .enumerate()
        .map(|(id, (u, g))| Sample {
            id: id as u64,
            u,
            g,
        })
        .collect()];
    let mut out = Tally::default();
    let mut lambda = LAMBDA_START;
    for level in 0..layout.max_levels {
        let states: Vec<&[Sample]> = samples.iter().map(Vec::as_slice).collect();
        let conditional = level > 0;
        let failed = states
            .iter()
            .flat_map(|c| c.iter())
            .filter(|x| key(x.g) <= 0.0)
            .count() as u64;
        out.note(&states, conditional);
        let last = level + 1 == layout.max_levels;
        if failed >= layout.chains || last {
            let indicator = states
                .iter()
                .map(|c| c.iter().map(|x| key(x.g) <= 0.0).collect())
                .collect();
            out.close(level, indicator, 0.0, s.per_level);
            return Ok(out.finish(s.p0));
        }
        let split = split(level, &states, layout.chains)?;
        out.close(level, split.indicator, split.threshold, s.per_level);
        let threshold = split.threshold;
        let walked = walk(s, layout, level + 1, split.seeds, threshold, lambda, model)?;
        out.walk = Some((walked.acceptance, lambda));
        lambda = walked.lambda;
        samples = walked.chains;
    }
    unreachable!("the last level returns")
}

/// A level cut at its p0-quantile.
struct Split {
    /// Halfway between the Nc-th and the next smallest g (that value if both are one sample
    /// repeated by a chain).
    threshold: f64,
    /// Per chain and state: whether it is one of the Nc smallest.
    indicator: Vec<Vec<bool>>,
    /// The Nc smallest, repeats included, in id order: the next level's seeds.
    seeds: Vec<Sample>,
}

/// Cuts the level's states at rank Nc, ties broken by id; refuses a tie of two different
/// samples across the cut.
///
/// A chain repeats a state when it rejects a candidate, so equal values of one sample are
/// normal; equal values of two samples at the cut mean a plateau of g.
fn split<E>(level: u32, states: &[&[Sample]], nc: u64) -> Result<Split, SubsetError<E>> {
    let mut ranked: Vec<(usize, usize)> = states
        .iter()
        .enumerate()
        .flat_map(|(j, c)| (0..c.len()).map(move |t| (j, t)))
        .collect();
    let at = |&(j, t): &(usize, usize)| &states[j][t];
    ranked.sort_by(|a, b| {
        key(at(a).g)
            .total_cmp(&key(at(b).g))
            .then(at(a).id.cmp(&at(b).id))
    });
    let nc = nc as usize;
    let (a, b) = (at(&ranked[nc - 1]), at(&ranked[nc]));
    let (ga, gb) = (key(a.g), key(b.g));
    if ga == gb && a.id != b.id {
        return Err(SubsetError::Degenerate {
            level,
            rank: nc as u64,
            value: ga,
        });
    }
    let mut indicator: Vec<Vec<bool>> = states.iter().map(|c| vec![false; c.len()]).collect();
    let mut seeds = Vec::with_capacity(nc);
    for &(j, t) in &ranked[..nc] {
        indicator[j][t] = true;
        seeds.push(states[j][t].clone());
    }
    seeds.sort_by_key(|x| x.id);
    Ok(Split {
        threshold: 0.5 * (ga + gb),
        indicator,
        seeds,
    })
}

/// What the chains of a level did.
struct Walk {
    /// Each chain's states, its seed first.
    chains: Vec<Vec<Sample>>,
    /// Accepted candidates over runs.
    acceptance: f64,
    /// The proposal scale factor after the level's last step: the next level's first.
    lambda: f64,
}

/// Runs the chains of `level` from `seeds`, starting with the proposal scale factor
/// `lambda` and adapting it after each step: lambda exp((a - 0.44) / sqrt(step)), a the
/// step's acceptance rate (the adaptation of Papaioannou et al. 2015, with each step of all
/// chains as one of their groups of chains).
fn walk<L: LimitState>(
    s: &Settings,
    layout: &Layout,
    level: u32,
    seeds: Vec<Sample>,
    threshold: f64,
    lambda: f64,
    model: &mut L,
) -> Result<Walk, SubsetError<L::Error>> {
    let mut lambda = lambda;
    let spread = seed_spread(&seeds);
    let mut sigma = proposal_sd(&spread, lambda);
    let mut chains: Vec<Vec<Sample>> = seeds.into_iter().map(|x| vec![x]).collect();
    let mut accepted = 0u64;
    for step in 1..layout.steps {
        let first = layout.start(level) + (step - 1) * layout.chains;
        let candidates: Vec<Vec<f64>> = chains
            .iter()
            .enumerate()
            .map(|(j, c)| {
                let z = standard_normals(s.seed, first + j as u64, sigma.len());
                let u = &c.last().expect("a chain has its seed").u;
                propose(u, &z, &sigma)
            })
            .collect();
        let g = model
            .evaluate(first, &candidates)
            .map_err(SubsetError::Model)?;
        let before = accepted;
        for (j, (v, g)) in candidates.into_iter().zip(g).enumerate() {
            let chain = &mut chains[j];
            let next = if key(g) <= threshold {
                accepted += 1;
                Sample {
                    id: first + j as u64,
                    u: v,
                    g,
                }
            } else {
                chain.last().expect("a chain has its seed").clone()
            };
            chain.push(next);
        }
        let rate = (accepted - before) as f64 / layout.chains as f64;
        lambda = (lambda * ((rate - TARGET_ACCEPTANCE) / (step as f64).sqrt()).exp())
            .clamp(LAMBDA_MIN, LAMBDA_MAX);
        sigma = proposal_sd(&spread, lambda);
    }
    Ok(Walk {
        chains,
        acceptance: accepted as f64 / layout.new_runs() as f64,
        lambda,
    })
}

/// The sample standard deviation of the seeds' components.
fn seed_spread(seeds: &[Sample]) -> Vec<f64> {
    let n = seeds.len() as f64;
    let dim = seeds.first().map_or(0, |x| x.u.len());
    (0..dim)
        .map(|i| {
            let mean = seeds.iter().map(|x| x.u[i]).sum::<f64>() / n;
            let var = seeds.iter().map(|x| (x.u[i] - mean).powi(2)).sum::<f64>() / (n - 1.0);
            var.sqrt()
        })
        .collect()
}

/// sigma_i = min(1, lambda s_i), s_i the seeds' spread in component i.
fn proposal_sd(spread: &[f64], lambda: f64) -> Vec<f64> {
    spread.iter().map(|s| (lambda * s).min(1.0)).collect()
}

/// The conditional-sampling candidate from `u`: rho u + sigma z per component.
fn propose(u: &[f64], z: &[f64], sigma: &[f64]) -> Vec<f64> {
    u.iter()
        .zip(z)
        .zip(sigma)
        .map(|((&u, &z), &sd)| (1.0 - sd * sd).sqrt() * u + sd * z)
        .collect()
}

/// What the levels add up to as they close.
#[derive(Default)]
struct Tally {
    levels: Vec<Level>,
    errored: u64,
    design: Option<(u64, Vec<f64>, f64)>,
    /// The acceptance rate and lambda of the walk that made the level being run.
    walk: Option<(f64, f64)>,
}

impl Tally {
    /// Counts the level's errored runs and keeps its best candidate for the design point.
    ///
    /// Rejected candidates need no look: an errored run (NaN) or a failing one is always
    /// accepted, and a rejected one lies above every seed.
    fn note(&mut self, states: &[&[Sample]], conditional: bool) {
        let mut seen = std::collections::HashSet::new();
        let skip = usize::from(conditional);
        for x in states.iter().flat_map(|c| c[skip..].iter()) {
            if seen.insert(x.id) {
                self.errored += u64::from(x.g.is_nan());
                self.consider(x);
            }
        }
    }

    /// Keeps `x` as the design point if it fails closer to the origin, or, while nothing
    /// failed, if it comes closer to failing.
    fn consider(&mut self, x: &Sample) {
        let norm2 = |u: &[f64]| u.iter().map(|v| v * v).sum::<f64>();
        let better = match &self.design {
            None => true,
            Some((_, u, g)) => match (key(x.g) <= 0.0, key(*g) <= 0.0) {
                (true, true) => norm2(&x.u) < norm2(u),
                (fails, failed) if fails != failed => fails,
                _ => key(x.g) < key(*g),
            },
        };
        if better {
            self.design = Some((x.id, x.u.clone(), x.g));
        }
    }

    /// Closes `level`: `indicator` marks its samples in the next level (or failed), by chain.
    fn close(&mut self, level: u32, indicator: Vec<Vec<bool>>, threshold: f64, n: u64) {
        let below = indicator.iter().flatten().filter(|&&i| i).count();
        let p = below as f64 / n as f64;
        let chains = indicator.len() as u64;
        let walk = self.walk.take();
        let (gamma, cov) = level_cov(&indicator, p, walk.is_some());
        self.levels.push(Level {
            level,
            threshold,
            p_conditional: p,
            gamma,
            cov,
            acceptance: walk.map(|w| w.0),
            lambda: walk.map(|w| w.1),
            runs: n - if walk.is_some() { chains } else { 0 },
        });
    }

    /// The product of the levels' probabilities, or the bound p0^levels when the last level
    /// saw no failure.
    fn finish(self, p0: f64) -> SubsetResult {
        let p: f64 = self.levels.iter().map(|l| l.p_conditional).product();
        let estimate = if p > 0.0 {
            let cov2: f64 = self.levels.iter().map(|l| l.cov * l.cov).sum();
            Estimate::lognormal(p, cov2.sqrt())
        } else {
            Estimate::bound(p0.powi(self.levels.len() as i32))
        };
        SubsetResult {
            estimate,
            runs: self.levels.iter().map(|l| l.runs).sum(),
            levels: self.levels,
            errored: self.errored,
            design_point: self.design,
        }
    }
}
