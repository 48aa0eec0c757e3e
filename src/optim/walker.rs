//! # Writing an optimiser
//!
//! An optimiser is a [`WeightOptimizer`](super::WeightOptimizer): a
//! serde-able configuration with a `type` tag. There are two ways to write
//! one; both get the box of each particle, eq. 16 repair (angles
//! included), evaluation counting, one seeded random stream per particle
//! (same result for any thread count), the final objectives from which the
//! filter stage sets the weights, and config files.
//!
//! **A population method** (like DE, PSO, GA) is an
//! [`Engine`](super::engine::Engine): how one generation `G → G+1` changes
//! a [`SearchPopulation`](super::SearchPopulation) (genomes, their
//! objective values, each row's box). A configuration that is its own
//! engine and has the fields `scope`, `g_max` and `early_stop` gets its `WeightOptimizer` impl from one line,
//! [`population_optimizer!`](crate::population_optimizer) (a configuration
//! that builds a separate engine, as DE does, writes the same three
//! methods by hand: [`RunSettings::check`](super::RunSettings::check),
//! [`run_scoped`](super::run_scoped) and a
//! [`Searcher`](super::Searcher)). It then also gets both
//! population scopes ([`Scope`](super::Scope): one population per
//! particle, or the particle set as the population), the initialisation of
//! eq. 9 inside each particle's box, `G_max`, the evaluation budget and
//! the early stop, the exact exit, the last improving generation, and
//! [`super::minimize`] on a plain function:
//!
//! ```
//! use metapf::filter::FilterBuilder;
//! use metapf::model::library::Ungm;
//! use metapf::optim::prelude::*;
//! use metapf::rand::RngExt;
//!
//! /// Each member jumps a random fraction of the way to the best, plus
//! /// uniform noise of `±jitter`·box width; it keeps the jump if no worse.
//! #[derive(Debug, Clone, Serialize, Deserialize)]
//! #[serde(default, deny_unknown_fields)]
//! struct Jump {
//!     jitter: f64,
//!     np: usize,
//!     g_max: usize,
//!     early_stop: Option<EarlyStop>,
//!     scope: Scope,
//! }
//!
//! impl Default for Jump {
//!     fn default() -> Self {
//!         Jump { jitter: 0.05, np: 10, g_max: 50, early_stop: None, scope: Scope::PerParticle }
//!     }
//! }
//!
//! impl Engine for Jump {
//!     type State = Vec<f64>; // the trial genome, allocated once per population
//!     type Extra = ();
//!     fn population_size(&self) -> usize {
//!         self.np
//!     }
//!     fn start(&self, pop: &SearchPopulation) -> Result<Vec<f64>> {
//!         Ok(vec![0.0; pop.d])
//!     }
//!     fn step(&self, u: &mut Vec<f64>, pop: &mut SearchPopulation, obj: &mut Evaluator<'_>, rng: &mut Rng) -> Generation {
//!         let best = pop.best();
//!         for i in 0..pop.np {
//!             let (lo, hi) = pop.bounds(i);
//!             let t: f64 = rng.random();
//!             for j in 0..pop.d {
//!                 let (x, b) = (pop.row(i)[j], pop.row(best)[j]);
//!                 let noise = self.jitter * (hi[j] - lo[j]) * (2.0 * rng.random::<f64>() - 1.0);
//!                 u[j] = repair_gene(x + t * (b - x) + noise, x, lo[j], hi[j], pop.angles[j], rng);
//!             }
//!             let fu = obj.evaluate(i, u);
//!             if fu <= pop.objectives[i] {
//!                 pop.set_row(i, u, fu);
//!             }
//!         }
//!         Generation::spent(pop.np)
//!     }
//!     fn finish(&self, _: Vec<f64>, _: &SearchStats) {}
//! }
//!
//! metapf::population_optimizer!(Jump, "doc-jump", "jump");
//!
//! // a plain function ...
//! let m = minimize(&Jump::default(), &Sphere, &[(-5.0, 5.0); 3], 1, 1000)?;
//! assert!(m.value < 1.0 && m.evaluations <= 1000);
//! // ... or a config file, in any filter (here the UNGM bootstrap filter)
//! let opt = metapf::optim::config::from_toml_str("type = \"doc-jump\"\ng_max = 5")?;
//! let (model, ys) = (Ungm::default(), vec![0.5, 1.0, -2.0]);
//! let mut pf = FilterBuilder::new(model).particles(50).seed(3).optimizer(opt).build()?;
//! let (steps, _) = pf.run(&ys, |x| *x)?;
//! let report = steps[0].optimizer.as_ref().unwrap();
//! assert_eq!(report.evaluations, 50 * (10 + 5 * 10)); // initial + G_max·NP per particle
//! assert_eq!(report.termination, [(Termination::MaxGenerations, 50)]); // all 50 populations ran G_max
//! # Ok::<(), metapf::Error>(())
//! ```
//!
//! **A single-solution method** (simulated annealing, hill climbing) moves
//! each particle's genome on its own: [`per_particle`] runs a closure on a
//! [`Walker`] for every particle, in parallel, with the particle's box,
//! its random stream, proposals repaired into the box (eq. 16, angles
//! included), evaluation counting and the weight update:
//!
//! ```
//! use metapf::optim::prelude::*;
//! use metapf::rand::RngExt;
//!
//! let climb = |w: &mut Walker<'_>| {
//!     for _ in 0..20 {
//!         let f = w.propose(|_, x, width, rng| x + 0.1 * width * (rng.random::<f64>() - 0.5));
//!         if f <= w.fx() {
//!             w.accept();
//!         }
//!     }
//! };
//! # let _ = climb; // used inside a WeightOptimizer::optimize:
//! // per_particle(problem, pop, ctx, climb)
//! ```
//!
//! **What you get back.** Every call returns an
//! [`OptimReport`]: generations, evaluations, the
//! particles moved, why each search stopped
//! ([`Termination`]: `G_max`, the evaluation budget,
//! the early stop, a fixed point, or a fixed number of moves for
//! [`per_particle`]) and the optimiser's own values
//! ([`OptimReport::set_value`](super::OptimReport::set_value), e.g. an
//! acceptance rate). Both filters hand it on in their
//! [`StepReport`](crate::observe::StepReport), to their observers too, and
//! [`RunResult::optimizer`](crate::slam::run::RunResult::optimizer) keeps
//! FastSLAM's report of every observation epoch. In FastSLAM 2.0 the
//! optimiser goes in the same way as in the generic filter:
//! `FastSlamBuilder::new(&log).optimizer(opt).build::<TreeStore>()?`
//! ([`crate::slam::estimators::fastslam::FastSlamBuilder`]).
//!
//! A mutation strategy for the DE engine is smaller still: see
//! [`super::algorithms::de::strategy`].

use super::scope::check_shapes;
use super::search::repair_gene;
use super::{GenomeProblem, OptimReport, Population, StepContext, Termination};
use crate::error::Result;
use crate::par::prelude::*;
use crate::rng::{Rng, purpose, stream};

/// One particle's genome under a single-solution move (see
/// [`per_particle`]): the current point `x` with its objective, the
/// particle's box and random stream, and one candidate at a time.
pub struct Walker<'a> {
    /// The particle.
    pub particle: usize,
    /// The particle's random stream, `stream(seed, [OPTIMISE, step, i])`.
    pub rng: Rng,
    problem: &'a dyn GenomeProblem,
    angles: &'a [bool],
    lower: Vec<f64>,
    upper: Vec<f64>,
    x: Vec<f64>,
    fx: f64,
    candidate: Vec<f64>,
    f_candidate: f64,
    evaluations: usize,
    proposals: usize,
}

impl std::fmt::Debug for Walker<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Walker")
            .field("particle", &self.particle)
            .field("x", &self.x)
            .field("fx", &self.fx)
            .field("evaluations", &self.evaluations)
            .finish_non_exhaustive()
    }
}

impl Walker<'_> {
    /// The current genome.
    pub fn x(&self) -> &[f64] {
        &self.x
    }
    /// Its objective (lower is better).
    pub fn fx(&self) -> f64 {
        self.fx
    }
    /// The particle's box, `(lower, upper)`.
    pub fn bounds(&self) -> (&[f64], &[f64]) {
        (&self.lower, &self.upper)
    }
    /// Objective evaluations so far (the initial one included).
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }
    /// Proposes a candidate: gene `j` is `gene(j, x_j, width_j, rng)` with
    /// `width_j = upper_j − lower_j`, repaired into the box toward `x_j`
    /// (eq. 16; an angle relative to its box centre and wrapped when
    /// stored, see [`super::repair_gene`]). Evaluates it
    /// and returns its objective (NaN as `+inf`); [`Walker::accept`] makes
    /// it the current genome.
    pub fn propose(&mut self, mut gene: impl FnMut(usize, f64, f64, &mut Rng) -> f64) -> f64 {
        for j in 0..self.x.len() {
            let (x, lo, hi) = (self.x[j], self.lower[j], self.upper[j]);
            let v = gene(j, x, hi - lo, &mut self.rng);
            self.candidate[j] = repair_gene(v, x, lo, hi, self.angles[j], &mut self.rng);
        }
        self.proposals += 1;
        self.f_candidate = self.evaluate_candidate();
        self.f_candidate
    }
    /// Makes the last proposal the current genome.
    pub fn accept(&mut self) {
        std::mem::swap(&mut self.x, &mut self.candidate);
        self.fx = self.f_candidate;
        // the old point is no longer a candidate
        self.f_candidate = f64::INFINITY;
    }
    fn evaluate_candidate(&mut self) -> f64 {
        self.evaluations += 1;
        let v = self.problem.objective(self.particle, &self.candidate);
        if v.is_nan() { f64::INFINITY } else { v }
    }
}

/// Runs a single-solution move on every particle: `walk` gets a
/// [`Walker`] at the particle's genome (evaluated once), proposes and
/// accepts; the walker's final genome becomes the particle's, its
/// objective goes to `pop.objectives` (the stage sets the weights). Particles run in
/// parallel, each from its own random stream, so the result does not
/// depend on the thread count. The report's `generations` is the most
/// proposals one particle made, `evaluations` their total (initial
/// evaluations included), `moved` the particles whose genome changed, and
/// every particle's termination is [`Termination::Moves`].
pub fn per_particle<F>(
    problem: &dyn GenomeProblem,
    pop: Population<'_>,
    ctx: StepContext,
    walk: F,
) -> Result<OptimReport>
where
    F: Fn(&mut Walker<'_>) + Sync,
{
    let (_, d) = check_shapes(problem, &pop)?;
    let angles: Vec<bool> = (0..d).map(|j| problem.is_angle(j)).collect();
    let outcomes: Vec<(f64, bool, usize, usize)> = pop
        .genomes
        .par_chunks_mut(d)
        .enumerate()
        .map(|(i, g)| {
            let (mut lower, mut upper) = (vec![0.0; d], vec![0.0; d]);
            problem.bounds(i, &mut lower, &mut upper);
            let mut w = Walker {
                particle: i,
                rng: stream(ctx.seed, &[purpose::OPTIMISE, ctx.step, i as u64]),
                problem,
                angles: &angles,
                lower,
                upper,
                x: g.to_vec(),
                fx: f64::INFINITY,
                candidate: g.to_vec(),
                f_candidate: f64::INFINITY,
                evaluations: 0,
                proposals: 0,
            };
            w.fx = w.evaluate_candidate();
            walk(&mut w);
            let moved =
                w.x.iter()
                    .zip(g.iter())
                    .any(|(a, b)| a.to_bits() != b.to_bits());
            g.copy_from_slice(&w.x);
            (w.fx, moved, w.proposals, w.evaluations)
        })
        .collect();
    let mut report = OptimReport::default();
    for (o, &(f, moved, proposals, evaluations)) in pop.objectives.iter_mut().zip(&outcomes) {
        *o = f;
        report.moved += usize::from(moved);
        report.generations = report.generations.max(proposals);
        report.evaluations += evaluations;
    }
    report.count_termination(Termination::Moves, outcomes.len());
    Ok(report)
}
