//! The optimiser stage: the [`WeightOptimizer`] trait, what it sees
//! ([`GenomeProblem`], [`Population`]) and what it reports ([`OptimReport`]).
//!
//! An optimiser knows genomes and an objective, never the model behind them:
//! the filter (or FastSLAM) adapts its particles to a [`GenomeProblem`]. The
//! objective is to be *minimised*; in a filter it is `-log fitness`, e.g.
//! `½ Σ νᵀ R⁻¹ ν` for the paper's eq. 21.
//!
//! The optimisers (each a `WeightOptimizer` with a `type` tag for config
//! files, see [`config`]):
//!
//! | type | config type | what |
//! |---|---|---|
//! | `none` | [`NoOptimizer`] | the plain filter |
//! | `de` | [`algorithms::de::DeConfig`] | single-strategy DE (DE-FastSLAM) |
//! | `mde` | [`algorithms::de::MdeConfig`] | multi-strategy DE (MDE-FastSLAM 2.0) |
//! | `pso` | [`algorithms::pso::PsoConfig`] | particle swarm (PSO-FastSLAM) |
//! | `ga` | [`algorithms::ga::GaConfig`] | real-coded GA (GA-FastSLAM) |
//! | `de-mc` | [`algorithms::demc::DeMcConfig`] | DE-MC Metropolis move (ter Braak 2006) |
//!
//! [`presets`] builds the paper's configurations; [`minimize`] runs the same
//! engines on a plain function ([`objective`]).
//!
//! To write your own optimiser (in your own crate), see [`walker`] (both
//! ways: an [`engine::Engine`] or a single-solution [`Walker`]); to check
//! it, [`testing`]; `use metapf::optim::prelude::*` brings what both need.
//!
//! | module | what |
//! |---|---|
//! | [`engine`] | the [`engine::Engine`] trait, the generation loop, limits, statistics |
//! | [`scope`] | how an engine meets the particle set ([`Scope`], [`run_scoped`], [`Searcher`]) |
//! | [`walker`] | writing an optimiser; single-solution moves ([`per_particle`]) |
//! | [`algorithms`] | the built-in algorithms: [`algorithms::de`], [`algorithms::pso`], [`algorithms::ga`], [`algorithms::demc`] |
//! | [`config`], [`presets`] | config files; the paper's configurations |
//! | [`objective`] | plain-function minimisation and test functions |
//! | [`testing`] | the conformance kit |

pub mod algorithms;
pub mod config;
pub mod engine;
pub mod objective;
mod param;
pub mod presets;
mod report;
pub mod scope;
mod search;
pub mod testing;
pub mod walker;

pub use engine::{EarlyStop, Engine, Generation, Limits, SearchResult, SearchStats};
pub use objective::{Minimum, minimize, minimize_batch};
pub use param::Param;
pub use report::{OptimReport, Termination};
pub use scope::{RunSettings, Scope, SearchSummary, Searcher, run_scoped};
pub use search::{
    Batch, Evaluator, SearchPopulation, below, clamp_gene, diff, repair_eq16, repair_gene,
    repair_keeps, sanitize, store_gene, unwrap_to_box,
};
pub use walker::{Walker, per_particle};

/// What writing an optimiser or a mutation strategy needs, in one `use`:
/// `use metapf::optim::prelude::*;` (see [`walker`]). It re-exports
/// nothing from the filter or model layers.
pub mod prelude {
    pub use super::algorithms::de::strategy::{MutationContext, MutationStrategy};
    pub use super::algorithms::de::{DeConfig, MdeConfig, StrategyEntry};
    pub use super::objective::{Objective, Sphere};
    pub use super::{
        EarlyStop, Engine, Evaluator, Generation, GenomeProblem, Limits, OptimReport, Param,
        Population, RunSettings, Scope, SearchPopulation, SearchResult, SearchStats, Searcher,
        StepContext, Termination, Walker, WeightOptimizer, WeightUpdate, clamp_gene, diff,
        minimize, per_particle, repair_eq16, repair_gene, run_scoped,
    };
    pub use crate::rng::{Rng, stream};
    pub use crate::{Error, Result};
    pub use serde::{Deserialize, Serialize};
    pub use typetag;
}

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Default half-width of a filter's search box in proposal standard
/// deviations (`k` in "proposal mean ± k·σ"): the box of eq. 9 and eq. 16.
/// `SlamConfig::box_sigmas` and `FilterBuilder::box_sigmas` set it.
pub const DEFAULT_BOX_SIGMAS: f64 = 3.0;

/// Checks a search-box half-width `k` (finite, > 0); the error names `field`.
pub fn validate_box_sigmas(field: &str, k: f64) -> Result<()> {
    if k.is_finite() && k > 0.0 {
        Ok(())
    } else {
        Err(Error::config(
            field,
            format!(
                "the search box half-width in standard deviations must be finite and > 0, got {k}"
            ),
        ))
    }
}

/// The problem an optimiser sees at one filter step: `len()` particles, each
/// with a genome of `dim()` reals and its own context (e.g. its own map).
pub trait GenomeProblem: Sync {
    /// Genome length `D`.
    fn dim(&self) -> usize;
    /// Number of particles.
    fn len(&self) -> usize;
    /// True when there are no particles.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Objective (to minimise) of genome `g` evaluated in particle `i`'s
    /// context.
    fn objective(&self, i: usize, g: &[f64]) -> f64;
    /// The objectives of several genomes (`genomes` holds rows of
    /// [`GenomeProblem::dim`]), all in particle `i`'s context, into `out`
    /// (one value per row). By default [`GenomeProblem::objective`] row by
    /// row; a problem may override it to gather what depends only on `i`
    /// once per call (a per-particle population calls it once per
    /// generation). It must give exactly what `objective` gives.
    fn objectives(&self, i: usize, genomes: &[f64], out: &mut [f64]) {
        let d = self.dim();
        for (g, o) in genomes.chunks_exact(d).zip(out.iter_mut()) {
            *o = self.objective(i, g);
        }
    }
    /// Whether dimension `j` is an angle. An angle gene is bounded like any
    /// other (eq. 16 on every gene): it is taken as `c + wrap(g − c)`
    /// relative to its box centre `c`, repaired into the box and stored
    /// wrapped to (-π, π] (see [`repair_gene`]).
    fn is_angle(&self, _j: usize) -> bool {
        false
    }
    /// The search box `[lower, upper]` for particle `i` (eq. 9 initialisation
    /// and eq. 16 repair).
    fn bounds(&self, i: usize, lower: &mut [f64], upper: &mut [f64]);
    /// `log prior(g)` for particle `i` (up to a constant), where known: the
    /// DE-MC move needs it to target prior × likelihood.
    fn log_prior(&self, _i: usize, _g: &[f64]) -> Option<f64> {
        None
    }
}

/// The particle set as an optimiser sees it: the genomes to move, and where
/// to write each particle's objective at its final genome. How the weights
/// are then set is the filter stage's rule ([`WeightUpdate`]), not the
/// optimiser's.
#[derive(Debug)]
pub struct Population<'a> {
    /// Genomes, particle-major: particle `i` is `genomes[i*D..(i+1)*D]`.
    pub genomes: &'a mut [f64],
    /// Out: the objective of particle `i`'s final genome, evaluated in its
    /// context (`+inf` for a NaN), one per particle.
    pub objectives: &'a mut [f64],
}

/// Where in the run the optimiser is called: it derives its random streams
/// from these, so results do not depend on the number of threads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepContext {
    /// The filter's seed.
    pub seed: u64,
    /// The filter step (observation epoch).
    pub step: u64,
}

/// How the filter stage sets the particle weights after the optimiser has
/// moved the particles: a setting of the stage (`FilterSettings`,
/// `SlamConfig`), `weight_update` in a config file.
///
/// There is no "multiply" rule: the product of the proposal weight (a
/// density ratio at the sampled pose) and the fitness at the moved pose is
/// not the weight of anything. The `fitness` rule with
/// `fitness_covariance = "sf-prior"` (FastSLAM) is the well-defined product:
/// `p(z | g) · p(g | x_{t−1})` evaluated at the final pose `g` alone.
///
/// A move that leaves each particle's target invariant (DE-MC, the plain
/// filter's identity, [`WeightOptimizer::leaves_target_invariant`]) keeps the
/// weights: the `fitness` rule would weigh the particle twice by the same
/// data, and [`WeightUpdate::for_stage`] refuses it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WeightUpdate {
    /// `log w = base - f(final genome)`: the weight is the fitness at the
    /// final genome (the paper's "update weight of particles based on
    /// optimizer"); the default after a search.
    Fitness,
    /// Keep the proposal weight (computed at the sampled pose); the default
    /// after a target-invariant move.
    Keep,
}

impl WeightUpdate {
    /// The rule a stage applies after `optimizer`: `rule` when given, else
    /// the optimiser's default (`keep` for a move that leaves the target
    /// invariant, `fitness` for a search). `fitness` after an invariant
    /// move is refused, naming `weight_update`.
    pub fn for_stage(rule: Option<WeightUpdate>, optimizer: &dyn WeightOptimizer) -> Result<Self> {
        let invariant = optimizer.leaves_target_invariant();
        match (rule, invariant) {
            (Some(WeightUpdate::Fitness), true) => Err(Error::config(
                "weight_update",
                format!(
                    "`{}` leaves each particle's target invariant, so its weights must be kept \
                     (\"keep\"); \"fitness\" would weigh the particles by the data twice",
                    optimizer.name()
                ),
            )),
            (Some(r), _) => Ok(r),
            (None, true) => Ok(WeightUpdate::Keep),
            (None, false) => Ok(WeightUpdate::Fitness),
        }
    }

    /// Sets `log_weights` by the rule: `fitness` writes
    /// `base − objective` per particle (`base`, the log-weights before this
    /// step's increment; `objectives`, each particle's objective at its
    /// final genome); `keep` leaves the proposal's log-weights as they are.
    /// A NaN objective under `fitness` is an optimiser that reported none
    /// (the stages fill the slots with NaN before the call): an error naming
    /// the particle, the weights untouched.
    pub fn apply(self, log_weights: &mut [f64], base: &[f64], objectives: &[f64]) -> Result<()> {
        match self {
            WeightUpdate::Fitness => {
                if let Some(i) = objectives.iter().position(|f| f.is_nan()) {
                    return Err(Error::input(
                        "Population::objectives",
                        format!(
                            "particle {i} has no objective (NaN) after the optimiser: an optimiser \
                             reports the objective of every final genome (+inf for a NaN)"
                        ),
                    ));
                }
                for ((w, b), f) in log_weights.iter_mut().zip(base).zip(objectives) {
                    *w = b - f;
                }
            }
            WeightUpdate::Keep => {}
        }
        Ok(())
    }
}

/// An optional filter stage between proposal and weight update: it sees the
/// particles as a population of genomes with an objective, may move them,
/// and reports each particle's objective at its final genome; the stage
/// then sets the weights ([`WeightUpdate`]).
///
/// Object-safe and `#[typetag::serde]`: a config file names an optimiser by
/// its `type` tag and the filter holds a `Box<dyn WeightOptimizer>`. An
/// implementation is `Clone` (boxes are cloned through `dyn_clone`).
/// Implementations keep their configuration in serialised fields and any
/// state carried across filter steps in `#[serde(skip)]` fields, cleared by
/// [`WeightOptimizer::reset`].
#[typetag::serde(tag = "type")]
pub trait WeightOptimizer: dyn_clone::DynClone + Send + Sync + std::fmt::Debug {
    /// A short display name (e.g. `DE/rand/1`).
    fn name(&self) -> String;
    /// Checks the configuration; every error names its field.
    fn validate(&self) -> Result<()>;
    /// Clears state carried across filter steps (call at the start of a run).
    fn reset(&mut self) {}
    /// Runs the optimiser on `pop` for `problem`.
    fn optimize(
        &mut self,
        problem: &dyn GenomeProblem,
        pop: Population<'_>,
        ctx: StepContext,
    ) -> Result<OptimReport>;
    /// Whether the move leaves each particle's target distribution
    /// invariant (a Metropolis–Hastings move such as DE-MC): then the stage
    /// keeps the weights and refuses the `fitness` rule. `false` (a search)
    /// by default.
    fn leaves_target_invariant(&self) -> bool {
        false
    }
    /// The optimiser as a [`Searcher`] of one population, what
    /// [`minimize`] runs on a plain function, when it is a population
    /// method (DE, MDE, PSO, GA); `None` by default.
    fn searcher(&self) -> Option<Searcher<'_>> {
        None
    }
}

dyn_clone::clone_trait_object!(WeightOptimizer);

impl<'a> dyn WeightOptimizer + 'a {
    /// A boxed copy (configuration and state); what `Clone` on a
    /// `Box<dyn WeightOptimizer>` does.
    pub fn clone_box(&self) -> Box<dyn WeightOptimizer + 'a> {
        dyn_clone::clone_box(self)
    }
}

/// The plain filter: no optimisation; the particles stay where the proposal
/// put them (so their objectives are not evaluated) and the weights are kept.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct NoOptimizer;

#[typetag::serde(name = "none")]
impl WeightOptimizer for NoOptimizer {
    fn name(&self) -> String {
        "none".into()
    }
    fn validate(&self) -> Result<()> {
        Ok(())
    }
    fn optimize(
        &mut self,
        _: &dyn GenomeProblem,
        _: Population<'_>,
        _: StepContext,
    ) -> Result<OptimReport> {
        Ok(OptimReport::default())
    }
    /// The identity leaves every target invariant: the weights are kept.
    fn leaves_target_invariant(&self) -> bool {
        true
    }
}
