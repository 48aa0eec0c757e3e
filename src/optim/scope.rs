//! Population scope: how an [`Engine`] (DE, MDE, PSO, GA, or one of
//! yours) meets the particle set, and the one driver all of them share,
//! both as a filter stage ([`run_scoped`]) and on a plain function
//! ([`Searcher`], what [`super::minimize`] runs).
//!
//! An optimiser configuration is an engine and its [`RunSettings`]: its
//! [`WeightOptimizer`](super::WeightOptimizer) impl checks them ([`RunSettings::check`]), runs a
//! filter step with [`run_scoped`] and hands out a [`Searcher`], and it
//! gets both scopes, the bounds, the early stop, the evaluation count,
//! the random streams and [`super::minimize`]. For a
//! configuration that is its own engine the [`crate::population_optimizer`]
//! macro writes that impl. See [`super::walker`] for a worked example.

use super::engine::{self, EarlyStop, Engine, Limits, SearchStats};
use super::search::{Evaluator, OneParticleObjective, ParticleSetObjective, SearchPopulation};
use super::{GenomeProblem, OptimReport, Population, StepContext};
use crate::error::{Error, Result};
use crate::par::prelude::*;
use crate::rng::{Rng, purpose, stream};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// Which genomes form a population.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scope {
    /// Each particle `i` runs a population of its own, `NP` genomes: the
    /// particle itself plus `NP − 1` drawn uniformly within
    /// `problem.bounds(i)` (eq. 9), all evaluated in particle `i`'s context;
    /// the best becomes the particle's genome. Particles run in parallel,
    /// particle `i` drawing from `stream(seed, [OPTIMISE, step, i])`, so the
    /// result does not depend on the thread count. The paper's setting
    /// (`NP = 10` for 10, 30 and 50 particles) and the presets' default.
    #[default]
    PerParticle,
    /// The `M` particles are the population (`NP = M`, the configured `NP`
    /// is ignored); row `i` is evaluated in particle `i`'s context and
    /// repaired into particle `i`'s box. One random stream,
    /// `stream(seed, [OPTIMISE, step])`; each generation's trials are
    /// evaluated in parallel.
    ParticleSet,
}

/// The settings every population optimiser has: where its populations
/// live and when a search stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSettings {
    /// Where the populations live.
    pub scope: Scope,
    /// When one search stops.
    pub limits: Limits,
}

impl RunSettings {
    /// The settings of a configuration with these fields; no evaluation
    /// budget (a filter step runs `G_max` generations or stops early).
    pub fn new(scope: Scope, g_max: usize, early_stop: Option<EarlyStop>) -> Self {
        Self {
            scope,
            limits: Limits {
                g_max,
                max_evaluations: None,
                early_stop,
            },
        }
    }

    /// Checks the limits every population optimiser has: `g_max >= 1`
    /// and the early stop; errors name `g_max` and `early_stop.*`. `NP` is
    /// the engine's to check ([`Engine::check_np`]).
    pub fn validate(&self) -> Result<()> {
        if self.limits.g_max == 0 {
            return Err(Error::config(
                "g_max",
                "must be at least 1 generation, got 0",
            ));
        }
        if let Some(e) = &self.limits.early_stop {
            e.validate("early_stop")?;
        }
        Ok(())
    }

    /// Checks a configuration run by `engine` with these settings: the
    /// settings ([`RunSettings::validate`]), the engine's own parameters
    /// ([`Engine::validate`]) and its `NP` ([`Engine::check_np`]).
    pub fn check<E: Engine + ?Sized>(&self, engine: &E) -> Result<()> {
        self.validate()?;
        engine.validate()?;
        engine.check_np(engine.population_size(), "np")
    }
}

/// What one engine run on a population reports: the search's
/// [`SearchStats`] and, for DE and MDE, the strategy in use at the end.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SearchSummary {
    /// The search's statistics.
    pub stats: SearchStats,
    /// The strategy in use at the end (DE: the strategy; MDE: the winner).
    pub strategy: Option<String>,
    /// When an MDE winner was chosen (generation count).
    pub selected_at: Option<usize>,
}

/// A population method with its limits, ready to minimise one population:
/// what [`super::minimize`] runs. An optimiser hands one out from
/// [`WeightOptimizer::searcher`](super::WeightOptimizer::searcher) when it is a population method (DE, MDE,
/// PSO, GA, and any [`Engine`] of yours).
pub struct Searcher<'a> {
    inner: Box<dyn Search + 'a>,
    limits: Limits,
}

impl std::fmt::Debug for Searcher<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Searcher")
            .field("np", &self.population_size())
            .field("limits", &self.limits)
            .finish()
    }
}

impl<'a> Searcher<'a> {
    /// `engine` stopped by `limits`; it reports no strategy.
    pub fn new<E: Engine + Clone + 'a>(engine: Cow<'a, E>, limits: Limits) -> Self {
        Self::with_report(engine, limits, |_: &E::Extra| (None, None))
    }

    /// `engine` stopped by `limits`; `report` names the strategy in use at
    /// the end of a search and when it was selected (DE, MDE), from the
    /// engine's [`Engine::Extra`].
    pub fn with_report<E, R>(engine: Cow<'a, E>, limits: Limits, report: R) -> Self
    where
        E: Engine + Clone + 'a,
        R: Fn(&E::Extra) -> (Option<String>, Option<usize>) + Sync + 'a,
    {
        Self {
            inner: Box::new(Bound { engine, report }),
            limits,
        }
    }

    /// `NP` of a population.
    pub fn population_size(&self) -> usize {
        self.inner.population_size()
    }

    /// The configured `G_max` and early stop.
    pub fn limits(&self) -> Limits {
        self.limits
    }

    /// Runs the engine on `pop` (already evaluated) until `limits`; with
    /// `trace`, pushes the best objective after each generation.
    pub fn search(
        &self,
        pop: &mut SearchPopulation,
        obj: &mut Evaluator<'_>,
        rng: &mut Rng,
        limits: Limits,
        trace: Option<&mut Vec<f64>>,
    ) -> Result<SearchSummary> {
        self.inner.search(pop, obj, rng, limits, trace)
    }
}

/// The engine behind a [`Searcher`], its type erased.
trait Search: Sync {
    fn population_size(&self) -> usize;
    fn search(
        &self,
        pop: &mut SearchPopulation,
        obj: &mut Evaluator<'_>,
        rng: &mut Rng,
        limits: Limits,
        trace: Option<&mut Vec<f64>>,
    ) -> Result<SearchSummary>;
}

struct Bound<'a, E: Engine + Clone, R> {
    engine: Cow<'a, E>,
    report: R,
}

impl<E, R> Search for Bound<'_, E, R>
where
    E: Engine + Clone,
    R: Fn(&E::Extra) -> (Option<String>, Option<usize>) + Sync,
{
    fn population_size(&self) -> usize {
        self.engine.population_size()
    }
    fn search(
        &self,
        pop: &mut SearchPopulation,
        obj: &mut Evaluator<'_>,
        rng: &mut Rng,
        limits: Limits,
        trace: Option<&mut Vec<f64>>,
    ) -> Result<SearchSummary> {
        let r = engine::search(&*self.engine, pop, obj, rng, limits, trace)?;
        let (strategy, selected_at) = (self.report)(&r.extra);
        Ok(SearchSummary {
            stats: r.stats,
            strategy,
            selected_at,
        })
    }
}

/// Checks that `pop` has `problem.len()` genomes of `problem.dim()`;
/// returns `(len, dim)`.
pub fn check_shapes(problem: &dyn GenomeProblem, pop: &Population<'_>) -> Result<(usize, usize)> {
    let (n, d) = (problem.len(), problem.dim());
    if d == 0 {
        return Err(Error::input("GenomeProblem::dim", "genome dimension is 0"));
    }
    if pop.genomes.len() != n * d || pop.objectives.len() != n {
        return Err(Error::input(
            "population",
            format!(
                "{} genome values and {} objective slots for {n} particles of dimension {d}",
                pop.genomes.len(),
                pop.objectives.len(),
            ),
        ));
    }
    Ok((n, d))
}

/// Runs `engine` over `pop` in `settings.scope` until `settings.limits`,
/// writes the final genomes back with their objectives (`pop.objectives`;
/// the stage sets the weights from them) and reports. `OptimReport::generations` is the
/// maximum over the populations, `evaluations`, `skipped_generations` and
/// `improving_generations` their sums (initial evaluations included). The engine's extras come back one per
/// population, in particle order.
///
/// Per-particle populations run in parallel, each from its own stream
/// `stream(seed, [OPTIMISE, step, i])`; the particle-set population draws
/// from `stream(seed, [OPTIMISE, step])`: the result is the same for any
/// number of threads.
pub fn run_scoped<S: Engine>(
    engine: &S,
    settings: RunSettings,
    problem: &dyn GenomeProblem,
    pop: Population<'_>,
    ctx: StepContext,
) -> Result<(OptimReport, Vec<S::Extra>)> {
    let RunSettings { scope, limits } = settings;
    let (n, d) = check_shapes(problem, &pop)?;
    let angles: Vec<bool> = (0..d).map(|j| problem.is_angle(j)).collect();
    let mut report = OptimReport::default();
    let extras = match scope {
        Scope::PerParticle => {
            let np = engine.population_size();
            engine.check_np(np, "np")?;
            let outcomes = pop
                .genomes
                .par_chunks_mut(d)
                .enumerate()
                .map(|(i, g)| {
                    let mut rng = stream(ctx.seed, &[purpose::OPTIMISE, ctx.step, i as u64]);
                    let (mut lo, mut hi) = (vec![0.0; d], vec![0.0; d]);
                    problem.bounds(i, &mut lo, &mut hi);
                    let mut genomes = vec![0.0; np * d];
                    genomes[..d].copy_from_slice(g);
                    let mut sp = SearchPopulation::from_genomes(genomes, lo, hi, &angles)
                        .map_err(|e| with_particle(e, i))?;
                    for r in 1..np {
                        sp.randomize_row(r, &mut rng);
                    }
                    let mut one = OneParticleObjective {
                        problem,
                        particle: i,
                    };
                    let mut obj = one.evaluator();
                    let initial = sp.evaluate_all(&mut obj);
                    let res = engine::search(engine, &mut sp, &mut obj, &mut rng, limits, None)?;
                    let b = sp.best();
                    let moved = !same(sp.row(b), g);
                    g.copy_from_slice(sp.row(b));
                    Ok((sp.objectives[b], moved, initial, res.stats, res.extra))
                })
                .collect::<Result<Vec<_>>>()?;
            let mut extras = Vec::with_capacity(n);
            for ((f, moved, initial, stats, extra), o) in outcomes.into_iter().zip(pop.objectives) {
                *o = f;
                report.moved += usize::from(moved);
                report.add_search(initial, &stats);
                extras.push(extra);
            }
            extras
        }
        Scope::ParticleSet => {
            engine.check_np(n, "scope")?;
            let (mut lo, mut hi) = (vec![0.0; n * d], vec![0.0; n * d]);
            for i in 0..n {
                problem.bounds(i, &mut lo[i * d..(i + 1) * d], &mut hi[i * d..(i + 1) * d]);
            }
            let mut sp = SearchPopulation::from_genomes(pop.genomes.to_vec(), lo, hi, &angles)?;
            let mut set = ParticleSetObjective { problem };
            let mut obj = set.evaluator();
            let initial = sp.evaluate_all(&mut obj);
            let mut rng = stream(ctx.seed, &[purpose::OPTIMISE, ctx.step]);
            let res = engine::search(engine, &mut sp, &mut obj, &mut rng, limits, None)?;
            report.moved = pop
                .genomes
                .chunks(d)
                .zip(sp.genomes.chunks(d))
                .filter(|(a, b)| !same(a, b))
                .count();
            pop.genomes.copy_from_slice(&sp.genomes);
            pop.objectives.copy_from_slice(&sp.objectives);
            report.add_search(initial, &res.stats);
            vec![res.extra]
        }
    };
    Ok((report, extras))
}

/// Bitwise equality of two genomes.
fn same(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn with_particle(e: Error, i: usize) -> Error {
    match e {
        Error::InvalidInput { what, reason } => {
            Error::input(format!("{what} of particle {i}"), reason)
        }
        other => other,
    }
}

/// Makes a configuration that is its own [`Engine`] a filter stage:
/// `population_optimizer!(Type, "tag", "display name")` writes its
/// `#[typetag::serde(name = "tag")]` [`WeightOptimizer`](super::WeightOptimizer) impl, with the
/// settings taken from its fields `scope`, `g_max` and `early_stop`:
/// validation by [`RunSettings::check`], the filter step
/// by [`run_scoped`], and a [`Searcher`] for [`super::minimize`]. PSO and
/// GA are written this way; so is a user's population method (the macro
/// needs `typetag` and `serde` in scope, as `metapf::optim::prelude::*`
/// brings them).
#[macro_export]
macro_rules! population_optimizer {
    ($ty:ty, $tag:literal, $name:literal) => {
        #[typetag::serde(name = $tag)]
        impl $crate::optim::WeightOptimizer for $ty {
            fn name(&self) -> ::std::string::String {
                $name.into()
            }
            fn validate(&self) -> $crate::Result<()> {
                $crate::optim::RunSettings::new(self.scope, self.g_max, self.early_stop).check(self)
            }
            fn optimize(
                &mut self,
                problem: &dyn $crate::optim::GenomeProblem,
                pop: $crate::optim::Population<'_>,
                ctx: $crate::optim::StepContext,
            ) -> $crate::Result<$crate::optim::OptimReport> {
                let settings =
                    $crate::optim::RunSettings::new(self.scope, self.g_max, self.early_stop);
                Ok($crate::optim::scope::run_scoped(&*self, settings, problem, pop, ctx)?.0)
            }
            fn searcher(&self) -> ::std::option::Option<$crate::optim::Searcher<'_>> {
                let settings =
                    $crate::optim::RunSettings::new(self.scope, self.g_max, self.early_stop);
                Some($crate::optim::Searcher::new(
                    ::std::borrow::Cow::Borrowed(self),
                    settings.limits,
                ))
            }
        }
    };
}
