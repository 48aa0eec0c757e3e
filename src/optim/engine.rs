//! The one engine every population method runs on: the [`Engine`] trait
//! (one generation `G → G+1`), the generation loop [`search`] with its
//! limits, early stop, termination reasons, last improving generation,
//! exact exit and evaluation count, and the one statistics record
//! [`SearchStats`] that travels from a search to the filter's report.
//!
//! DE with every strategy, MDE, PSO and GA implement [`Engine`] in this
//! crate exactly as a user's crate does; nothing they use is private. See
//! [`super::walker`] for the other way to write an optimiser (a
//! single-solution move per particle).
//!
//! ```
//! use metapf::optim::engine::{self, Engine, Generation, SearchStats};
//! use metapf::optim::{Evaluator, Limits, SearchPopulation, repair_eq16};
//! use metapf::rand::RngExt;
//! use metapf::rng::{Rng, stream};
//!
//! /// (1+1)-ES per row: a Gaussian step of `sigma`·box width, kept if no worse.
//! struct OnePlusOne { sigma: f64 }
//!
//! impl Engine for OnePlusOne {
//!     type State = Vec<f64>; // the candidate, allocated once per population
//!     type Extra = ();
//!     fn population_size(&self) -> usize { 4 }
//!     fn start(&self, pop: &SearchPopulation) -> metapf::Result<Vec<f64>> { Ok(vec![0.0; pop.d]) }
//!     fn step(
//!         &self, u: &mut Vec<f64>, pop: &mut SearchPopulation, obj: &mut Evaluator<'_>, rng: &mut Rng,
//!     ) -> Generation {
//!         for i in 0..pop.np {
//!             let (lo, hi) = pop.bounds(i);
//!             for j in 0..pop.d {
//!                 let x = pop.row(i)[j];
//!                 let step = self.sigma * (hi[j] - lo[j]) * (2.0 * rng.random::<f64>() - 1.0);
//!                 u[j] = repair_eq16(x + step, x, lo[j], hi[j], rng);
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
//! let mut rng = stream(3, &[0]);
//! let mut pop = SearchPopulation::uniform(&[-1.0; 2], &[1.0; 2], 4, &[false; 2], &mut rng)?;
//! let mut f = |_: usize, x: &[f64]| x.iter().map(|v| v * v).sum::<f64>();
//! let mut sphere = Evaluator::new(&mut f);
//! pop.evaluate_all(&mut sphere);
//! let limits = Limits { g_max: 200, max_evaluations: None, early_stop: None };
//! let r = engine::search(&OnePlusOne { sigma: 0.1 }, &mut pop, &mut sphere, &mut rng, limits, None)?;
//! assert_eq!((r.stats.generations, r.stats.evaluations), (200, 800));
//! assert!(pop.objectives[pop.best()] < 1e-3);
//! # Ok::<(), metapf::Error>(())
//! ```

use super::Termination;
use super::search::{Evaluator, SearchPopulation};
use crate::error::{Error, Result};
use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// What one computed generation spent, and whether it left the population
/// at a fixed point of the engine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct Generation {
    /// Objective evaluations the generation spent.
    pub evaluations: usize,
    /// `Some(e)`: the population is now a fixed point of the engine: every
    /// later generation would leave genomes and objective values bitwise as
    /// they are, spend `e` evaluations and make random draws used nowhere
    /// else. [`search`] then counts the remaining generations without
    /// computing them (the exact exit).
    pub fixed_point: Option<usize>,
}

impl Generation {
    /// A generation that spent `evaluations` and claims no fixed point.
    #[inline]
    pub fn spent(evaluations: usize) -> Self {
        Self {
            evaluations,
            fixed_point: None,
        }
    }

    /// A generation that spent `evaluations` and left a fixed point at
    /// which each later generation would spend `later` evaluations.
    #[inline]
    pub fn then_fixed(evaluations: usize, later: usize) -> Self {
        Self {
            evaluations,
            fixed_point: Some(later),
        }
    }
}

/// A population method: how one generation `G → G+1` changes a
/// [`SearchPopulation`], in the spirit of argmin's `Solver::next_iter` and
/// pagmo's `algorithm::evolve`. [`search`] runs it; the filter stage
/// ([`super::scope`]) runs it per particle or over the particle set, and
/// [`super::minimize`] on a plain function.
///
/// The engine is the configuration (read-only, shared by the populations
/// that run in parallel); what changes during one search lives in its
/// [`Engine::State`].
pub trait Engine: Sync {
    /// What the method keeps between the generations of one population
    /// (velocities, buffers, DE's strategy record …).
    type State: Send;
    /// What one search reports besides its [`SearchStats`] (MDE's strategy
    /// usage); `()` if nothing.
    type Extra: Send;
    /// `NP` of a per-particle population.
    fn population_size(&self) -> usize;
    /// Checks that a population of `np` rows can be evolved; `field` names
    /// what set `np` (`np`, or `scope` for the particle set). Default:
    /// `np >= 2`. This is the one place an engine checks `NP`.
    fn check_np(&self, np: usize, field: &str) -> Result<()> {
        if np < 2 {
            return Err(Error::config(
                field,
                format!("a population needs at least 2 genomes, got {np}"),
            ));
        }
        Ok(())
    }
    /// Checks the engine's own parameters (not `NP`, see
    /// [`Engine::check_np`]); an error names the parameter. `Ok` by
    /// default.
    fn validate(&self) -> Result<()> {
        Ok(())
    }
    /// Most evaluations one generation of `np` rows spends (used to stay
    /// within an evaluation budget). Default `np`.
    fn evaluations_per_generation(&self, np: usize) -> usize {
        np
    }
    /// The state for a fresh population (called once per search, after the
    /// initial evaluation).
    fn start(&self, pop: &SearchPopulation) -> Result<Self::State>;
    /// Generation `G → G+1` on `pop`. Keep every genome inside its row's
    /// box ([`SearchPopulation::bounds`], [`super::repair_gene`]) and
    /// `objectives[i]` equal to the objective of row `i`.
    fn step(
        &self,
        state: &mut Self::State,
        pop: &mut SearchPopulation,
        objective: &mut Evaluator<'_>,
        rng: &mut Rng,
    ) -> Generation;
    /// Ends a search: the engine's own record of it. `stats.skipped`
    /// generations were counted but not computed (the exact exit): an
    /// engine that keeps per-generation bookkeeping adds theirs here.
    fn finish(&self, state: Self::State, stats: &SearchStats) -> Self::Extra;
}

/// The statistics of one search, the one record that goes from the
/// generation loop to [`super::OptimReport`] and `runs.jsonl`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct SearchStats {
    /// Generations run, those skipped by the exact exit included.
    pub generations: usize,
    /// Objective evaluations spent by the generations (a skipped generation
    /// counts those it would have spent); the initial evaluation of the
    /// population is not included.
    pub evaluations: usize,
    /// Of `generations`, those counted but not computed (the exact exit).
    pub skipped: usize,
    /// Why the search stopped.
    pub termination: Termination,
    /// The last generation (counted from 1) that lowered the population's
    /// best objective; 0 when none did. After it the best objective value
    /// stayed as it was (genomes may still change: ties, or rows that are
    /// not the best improving).
    pub last_improvement: usize,
}

/// What [`search`] returns: the statistics and the engine's own record.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct SearchResult<X> {
    /// The search's statistics.
    pub stats: SearchStats,
    /// The engine's [`Engine::Extra`].
    pub extra: X,
}

/// Early stop: the run ends when the best objective has not improved by
/// more than `tolerance` for `patience` consecutive generations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EarlyStop {
    /// Smallest decrease of the best objective that counts as improvement.
    pub tolerance: f64,
    /// Generations without improvement before stopping (≥ 1).
    pub patience: usize,
}

impl EarlyStop {
    /// Checks `tolerance >= 0` and `patience >= 1`; errors name `field.*`.
    pub fn validate(&self, field: &str) -> Result<()> {
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(Error::config(
                format!("{field}.tolerance"),
                format!("must be finite and >= 0, got {}", self.tolerance),
            ));
        }
        if self.patience == 0 {
            return Err(Error::config(
                format!("{field}.patience"),
                "must be at least 1 generation, got 0",
            ));
        }
        Ok(())
    }
}

/// When a run stops: after `g_max` generations, when the next generation
/// would exceed `max_evaluations`, or on an [`EarlyStop`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// `G_max`, the number of generations (paper: 1000).
    pub g_max: usize,
    /// Objective-evaluation budget for the whole run (the initial
    /// evaluation included), if any.
    pub max_evaluations: Option<usize>,
    /// Optional early stop.
    pub early_stop: Option<EarlyStop>,
}

impl Limits {
    /// Whether one more generation, costing `cost` evaluations, may run
    /// after `generations` generations and `evaluations` evaluations.
    #[inline]
    fn allow(&self, generations: usize, evaluations: usize, cost: usize) -> bool {
        generations < self.g_max && self.max_evaluations.is_none_or(|m| evaluations + cost <= m)
    }
}

/// Runs `engine` on `pop` (already evaluated) while `limits` allow another
/// generation; after each, the best objective goes to `trace` (when given)
/// and the early stop is checked. Returns the statistics and the engine's
/// [`Engine::finish`] record.
///
/// The exact exit: once a generation reports [`Generation::fixed_point`],
/// no later generation can change `pop`, so the remaining ones are counted
/// (generations, evaluations, trace, early stop, exactly as if run) but not
/// computed. The result is bit-identical to computing them, provided the
/// random draws they would have made are used nowhere else (each
/// population has a stream of its own, see [`crate::optim::Scope`]).
pub fn search<E: Engine + ?Sized>(
    engine: &E,
    pop: &mut SearchPopulation,
    objective: &mut Evaluator<'_>,
    rng: &mut Rng,
    limits: Limits,
    mut trace: Option<&mut Vec<f64>>,
) -> Result<SearchResult<E::Extra>> {
    let mut state = engine.start(pop)?;
    let cost = engine.evaluations_per_generation(pop.np);
    let mut previous = pop.objectives[pop.best()];
    let mut stop = StopTracker::new(limits.early_stop, previous);
    let mut stats = SearchStats::default();
    let mut fixed = None;
    let mut early = false;
    while limits.allow(stats.generations, stats.evaluations, cost) {
        match fixed {
            Some(e) => {
                stats.evaluations += e;
                stats.skipped += 1;
            }
            None => {
                let g = engine.step(&mut state, pop, objective, rng);
                stats.evaluations += g.evaluations;
                fixed = g.fixed_point;
            }
        }
        stats.generations += 1;
        let best = pop.objectives[pop.best()];
        if best < previous {
            stats.last_improvement = stats.generations;
        }
        previous = best;
        if let Some(t) = trace.as_deref_mut() {
            t.push(best);
        }
        if stop.should_stop(best) {
            early = true;
            break;
        }
    }
    stats.termination = if stats.skipped > 0 {
        Termination::FixedPoint
    } else if early {
        Termination::EarlyStop
    } else if stats.generations < limits.g_max {
        Termination::MaxEvaluations
    } else {
        Termination::MaxGenerations
    };
    let extra = engine.finish(state, &stats);
    Ok(SearchResult { stats, extra })
}

/// Tracks the early-stop rule over generations.
#[derive(Debug, Clone, Copy)]
struct StopTracker {
    rule: Option<EarlyStop>,
    reference: f64,
    stale: usize,
}

impl StopTracker {
    fn new(rule: Option<EarlyStop>, best: f64) -> Self {
        Self {
            rule,
            reference: best,
            stale: 0,
        }
    }
    /// Records the best after a generation; true when the run should stop.
    #[inline]
    fn should_stop(&mut self, best: f64) -> bool {
        let Some(r) = self.rule else { return false };
        if self.reference - best > r.tolerance || (self.reference.is_infinite() && best.is_finite())
        {
            self.reference = best;
            self.stale = 0;
            false
        } else {
            self.stale += 1;
            self.stale >= r.patience
        }
    }
}
