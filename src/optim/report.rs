//! What one optimisation reports: [`OptimReport`], with why its searches
//! stopped ([`Termination`]) and the optimiser's own key–values.

use super::engine::SearchStats;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// Why one search (one population, or one particle's moves) stopped.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Termination {
    /// It ran its `G_max` generations (the default).
    #[default]
    MaxGenerations,
    /// The evaluation budget ([`crate::optim::Limits::max_evaluations`])
    /// left no room for another generation.
    MaxEvaluations,
    /// The early stop ([`crate::optim::EarlyStop`]) fired.
    EarlyStop,
    /// It reached a bitwise fixed point (DE's exact exit): the generations
    /// after it were counted as run (up to `G_max` or the early stop) but
    /// not computed, with the same result.
    FixedPoint,
    /// It made a fixed number of moves (a single-solution move per
    /// particle, Metropolis sweeps): no stopping rule applies.
    Moves,
}

/// What one optimisation did.
///
/// ```
/// use metapf::optim::{OptimReport, Termination};
/// let mut r = OptimReport::default();
/// r.count_termination(Termination::EarlyStop, 3);
/// r.count_termination(Termination::MaxGenerations, 7);
/// r.set_value("acceptance_rate", 0.25);
/// assert_eq!(r.termination, [(Termination::MaxGenerations, 7), (Termination::EarlyStop, 3)]);
/// assert_eq!(r.single_termination(), None); // the populations stopped for different reasons
/// assert_eq!(r.value("acceptance_rate"), Some(0.25));
/// ```
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct OptimReport {
    /// Generations (iterations) run, the maximum over independent
    /// populations; generations skipped by DE's exact exit count as run.
    pub generations: usize,
    /// Objective evaluations (a skipped generation counts the evaluations
    /// it would have spent).
    pub evaluations: usize,
    /// Generations counted in the runs but not computed, summed over the
    /// populations: a population that reached a bitwise fixed point skips
    /// the rest of its generations, with the same result (DE's exact exit,
    /// see [`crate::optim::engine::search`]).
    #[serde(default)]
    pub skipped_generations: usize,
    /// Summed over the populations, the last generation that lowered a
    /// population's best objective ([`crate::optim::engine::SearchStats::last_improvement`]);
    /// divided by the number of searches (the counts in `termination`),
    /// how far into `G_max` the searches still improved.
    #[serde(default)]
    pub improving_generations: usize,
    /// Particles whose genome changed.
    pub moved: usize,
    /// Why the searches stopped: `(reason, how many searches)` in
    /// [`Termination`] order, reasons no search had left out; empty when
    /// nothing ran (no optimiser, or one that reports none).
    #[serde(default)]
    pub termination: Vec<(Termination, usize)>,
    /// Strategy in use at the end (DE: its strategy; MDE: the winner once
    /// selected), if any.
    pub strategy: Option<String>,
    /// The optimiser's own values, in the order it set them (see
    /// [`OptimReport::value`]): the built-in ones set `selected_at` (MDE:
    /// the generation or filter step at which the winner was selected) and
    /// `acceptance_rate` (DE-MC: accepted moves / proposals).
    #[serde(default)]
    pub values: Vec<(Cow<'static, str>, f64)>,
}

impl OptimReport {
    /// The value set under `key`, if any.
    pub fn value(&self, key: &str) -> Option<f64> {
        self.values.iter().find(|(k, _)| k == key).map(|(_, v)| *v)
    }

    /// Sets `key` to `value` (replacing an earlier value of `key`).
    pub fn set_value(&mut self, key: impl Into<Cow<'static, str>>, value: f64) {
        let key = key.into();
        match self.values.iter_mut().find(|(k, _)| *k == key) {
            Some(slot) => slot.1 = value,
            None => self.values.push((key, value)),
        }
    }

    /// Adds one search to the report: its generations (the maximum over
    /// searches), its evaluations plus `initial` (the evaluation of its
    /// initial population), skipped and improving generations (sums) and
    /// its termination.
    pub fn add_search(&mut self, initial: usize, stats: &SearchStats) {
        self.generations = self.generations.max(stats.generations);
        self.evaluations += initial + stats.evaluations;
        self.skipped_generations += stats.skipped;
        self.improving_generations += stats.last_improvement;
        self.count_termination(stats.termination, 1);
    }

    /// Counts `searches` more searches that stopped for `reason`.
    pub fn count_termination(&mut self, reason: Termination, searches: usize) {
        if searches == 0 {
            return;
        }
        match self.termination.binary_search_by(|(t, _)| t.cmp(&reason)) {
            Ok(k) => self.termination[k].1 += searches,
            Err(k) => self.termination.insert(k, (reason, searches)),
        }
    }

    /// The reason every search stopped for, when they all stopped for the
    /// same one.
    pub fn single_termination(&self) -> Option<Termination> {
        match self.termination[..] {
            [(t, _)] => Some(t),
            _ => None,
        }
    }

    /// MDE's `selected_at` value (see [`OptimReport::values`]).
    pub fn selected_at(&self) -> Option<usize> {
        self.value("selected_at").map(|v| v as usize)
    }

    /// DE-MC's `acceptance_rate` value (see [`OptimReport::values`]).
    pub fn acceptance_rate(&self) -> Option<f64> {
        self.value("acceptance_rate")
    }
}
