//! Shared helpers of the optimiser tests: a toy GenomeProblem with one
//! quadratic bowl per particle, and a runner.
#![allow(dead_code)]

use metapf::optim::{
    GenomeProblem, OptimReport, Population, StepContext, WeightOptimizer, WeightUpdate, diff,
};
use metapf::rng::stream;
use rand::RngExt;

/// Particle `i`'s objective is `½ Σ_j (g_j − c_ij)² / σ²` (angle dims use
/// the wrapped difference); its box is `start_i ± half`.
pub struct Bowls {
    pub d: usize,
    pub centres: Vec<f64>,
    pub starts: Vec<f64>,
    pub half: f64,
    pub sigma: f64,
    pub angles: Vec<bool>,
}

impl Bowls {
    /// `n` particles of dimension `d`: centres uniform in [-2, 2], starts at
    /// the centre plus an offset uniform in [-1, 1].
    pub fn new(n: usize, d: usize, seed: u64) -> Self {
        let mut rng = stream(seed, &[99]);
        let centres: Vec<f64> = (0..n * d)
            .map(|_| rng.random::<f64>() * 4.0 - 2.0)
            .collect();
        let starts = centres
            .iter()
            .map(|c| c + rng.random::<f64>() * 2.0 - 1.0)
            .collect();
        Self {
            d,
            centres,
            starts,
            half: 1.5,
            sigma: 0.5,
            angles: vec![false; d],
        }
    }
    pub fn n(&self) -> usize {
        self.centres.len() / self.d
    }
}

impl GenomeProblem for Bowls {
    fn dim(&self) -> usize {
        self.d
    }
    fn len(&self) -> usize {
        self.n()
    }
    fn objective(&self, i: usize, g: &[f64]) -> f64 {
        let c = &self.centres[i * self.d..(i + 1) * self.d];
        0.5 * g
            .iter()
            .zip(c)
            .enumerate()
            .map(|(j, (a, b))| diff(*a, *b, self.angles[j]).powi(2))
            .sum::<f64>()
            / (self.sigma * self.sigma)
    }
    fn is_angle(&self, j: usize) -> bool {
        self.angles[j]
    }
    fn bounds(&self, i: usize, lower: &mut [f64], upper: &mut [f64]) {
        for j in 0..self.d {
            lower[j] = self.starts[i * self.d + j] - self.half;
            upper[j] = self.starts[i * self.d + j] + self.half;
        }
    }
}

/// The result of one optimiser call.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub genomes: Vec<f64>,
    /// The log-weights the stage set from `objectives`.
    pub log_weights: Vec<f64>,
    /// The objective reported with each final genome.
    pub objectives: Vec<f64>,
    pub report: OptimReport,
}

impl Outcome {
    /// Bitwise equality of genomes and weights (NaN-safe).
    pub fn bits(&self) -> (Vec<u64>, Vec<u64>) {
        (
            self.genomes.iter().map(|v| v.to_bits()).collect(),
            self.log_weights.iter().map(|v| v.to_bits()).collect(),
        )
    }
}

/// Runs `opt` once on `problem` from `start` genomes, and sets the weights
/// as a filter stage does by the optimiser's default rule
/// ([`run_once_with`]).
pub fn run_once(
    opt: &mut dyn WeightOptimizer,
    problem: &dyn GenomeProblem,
    start: &[f64],
    seed: u64,
    step: u64,
) -> Outcome {
    run_once_with(opt, None, problem, start, seed, step)
}

/// Runs `opt` once on `problem` from `start` genomes; then, as the stage
/// does, base log-weights 0 and proposal log-weights `-objective(start)`
/// are set by `rule` (`None`: the optimiser's default,
/// `WeightUpdate::for_stage`).
pub fn run_once_with(
    opt: &mut dyn WeightOptimizer,
    rule: Option<WeightUpdate>,
    problem: &dyn GenomeProblem,
    start: &[f64],
    seed: u64,
    step: u64,
) -> Outcome {
    let (n, d) = (problem.len(), problem.dim());
    let mut genomes = start.to_vec();
    let base = vec![0.0; n];
    let mut lw: Vec<f64> = (0..n)
        .map(|i| -problem.objective(i, &start[i * d..(i + 1) * d]))
        .collect();
    let mut objectives = vec![f64::NAN; n];
    let report = opt
        .optimize(
            problem,
            Population {
                genomes: &mut genomes,
                objectives: &mut objectives,
            },
            StepContext { seed, step },
        )
        .expect("optimize");
    let rule = WeightUpdate::for_stage(rule, &*opt).expect("a weight rule for the stage");
    rule.apply(&mut lw, &base, &objectives)
        .expect("an objective for every particle");
    Outcome {
        genomes,
        log_weights: lw,
        objectives,
        report,
    }
}

/// [`Bowls`] with a log prior (what the DE-MC move needs): `log_prior(g)`
/// for every particle.
pub struct WithPrior(pub Bowls, pub fn(&[f64]) -> f64);

impl GenomeProblem for WithPrior {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn len(&self) -> usize {
        self.0.len()
    }
    fn objective(&self, i: usize, g: &[f64]) -> f64 {
        self.0.objective(i, g)
    }
    fn bounds(&self, i: usize, lower: &mut [f64], upper: &mut [f64]) {
        self.0.bounds(i, lower, upper)
    }
    fn log_prior(&self, _: usize, g: &[f64]) -> Option<f64> {
        Some((self.1)(g))
    }
}
