//! Multi-strategy DE (section IV.B, Algorithm 1), type tag `mde`.

use super::selection::{PhaseUnit, SelectionScore, StrategyPlan, StrategyUsage};
use super::strategy::{Best1, Best1Ldif, MeanHdifLdif};
use super::{DeEngine, StrategyEntry};
use crate::error::Result;
use crate::optim::engine::{EarlyStop, Engine};
use crate::optim::param::Param;
use crate::optim::scope::{RunSettings, Scope, Searcher, run_scoped};
use crate::optim::{GenomeProblem, OptimReport, Population, StepContext, WeightOptimizer};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// Multi-strategy DE: a set of strategies, each with its own `F`/`CR`
/// pools; a selection phase in which every strategy is in play and scored,
/// after which only the winner runs (MDE-FastSLAM 2.0 with the strategies
/// 18a–18c).
///
/// - During the selection phase (`selection_phase` units, default 50) each
///   target vector draws one strategy uniformly; each strategy is scored by
///   `score` (default: total objective improvement of its winning trials
///   per use). After the phase only the winner runs (ties: lowest index).
/// - `phase_unit = "generations"` (default, as Algorithm 1 reads): the
///   phase counts DE generations of one optimisation, so each population
///   selects afresh at every filter step. `"filter-steps"`: the phase
///   counts optimiser calls; scores are summed over those calls and all
///   populations, and the winner is kept for the rest of the run (state in
///   `#[serde(skip)]` fields, cleared by [`WeightOptimizer::reset`]).
/// - `selection_phase = 0` switches selection off: strategies are drawn
///   uniformly at random for every target, forever. With
///   `G_max <= selection_phase` (unit `generations`) every generation lies
///   in the phase and no winner is reported.
///
/// The report's `strategy` / `selected_at` give the winner and the
/// generation (or filter step) at the end of which it was chosen; with
/// per-particle populations under `generations`, each population chooses
/// its own winner and the report names the one most populations chose
/// (ties: lowest index). [`MdeConfig::last_selection`] has every
/// population's record.
///
/// Defaults (what `#[serde(default)]` fills in) are the paper's
/// MDE-FastSLAM 2.0: see [`crate::optim::presets::mde_fastslam2`].
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MdeConfig {
    /// The strategy set, each with its `F` / `CR`.
    pub strategies: Vec<StrategyEntry>,
    /// Population size `NP` per particle (per-particle scope).
    pub np: usize,
    /// `G_max`, generations per optimisation.
    pub g_max: usize,
    /// Optional early stop.
    pub early_stop: Option<EarlyStop>,
    /// Population scope.
    pub scope: Scope,
    /// Length of the selection phase (0: selection off).
    pub selection_phase: usize,
    /// What the selection phase counts.
    pub phase_unit: PhaseUnit,
    /// How strategies are scored.
    pub score: SelectionScore,
    /// Stop computing a population's generations once it has reached a
    /// bitwise fixed point after the selection phase (same result, see
    /// [`DeEngine`]); `false` computes every generation. Default `true`.
    pub exact_exit: bool,
    /// Run state (not configuration, never serialised): the
    /// `filter-steps` selection record and the last optimisation's
    /// diagnostics. Cleared by [`WeightOptimizer::reset`].
    #[serde(skip)]
    pub state: MdeState,
}

/// What an [`MdeConfig`] carries across filter steps; opaque, see
/// [`MdeConfig::last_selection`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MdeState {
    calls: usize,
    accumulated: Option<StrategyUsage>,
    last: Option<SelectionReport>,
}

/// How the strategies were used in the last optimisation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SelectionReport {
    /// Strategy names, indexed like the strategy set.
    pub names: Vec<String>,
    /// One record per population of the last optimisation (per particle,
    /// or one for the particle set).
    pub populations: Vec<StrategyUsage>,
    /// Phase unit `filter-steps`: the record summed over the run so far,
    /// with the locked winner once chosen.
    pub accumulated: Option<StrategyUsage>,
}

impl Default for MdeConfig {
    fn default() -> Self {
        Self {
            strategies: vec![
                StrategyEntry::new(Best1 {}, Param::f1(), Param::cr1()),
                StrategyEntry::new(Best1Ldif::default(), Param::f1(), Param::cr1()),
                StrategyEntry::new(MeanHdifLdif {}, Param::f2(), Param::cr2()),
            ],
            np: 10,
            g_max: 1000,
            early_stop: None,
            scope: Scope::PerParticle,
            selection_phase: 50,
            phase_unit: PhaseUnit::Generations,
            score: SelectionScore::Improvement,
            exact_exit: true,
            state: MdeState::default(),
        }
    }
}

impl MdeConfig {
    /// How strategies were used in the last optimisation (`None` before
    /// the first).
    pub fn last_selection(&self) -> Option<&SelectionReport> {
        self.state.last.as_ref()
    }

    fn de_engine(&self, plan: StrategyPlan) -> DeEngine {
        DeEngine::unchecked(self.strategies.clone(), self.np, plan).with_exact_exit(self.exact_exit)
    }

    fn generation_plan(&self) -> StrategyPlan {
        if self.selection_phase == 0 {
            StrategyPlan::Uniform
        } else {
            StrategyPlan::Phase {
                generations: self.selection_phase,
                score: self.score,
            }
        }
    }

    fn names(&self) -> Vec<String> {
        self.strategies.iter().map(|e| e.strategy.name()).collect()
    }
}

/// The winner most records chose (ties: lowest index) and when.
fn majority_winner(records: &[StrategyUsage], n: usize) -> Option<(usize, Option<usize>)> {
    let mut votes = vec![0usize; n];
    for r in records {
        if let Some(w) = r.winner {
            votes[w] += 1;
        }
    }
    let w = (0..n).fold(0, |b, s| if votes[s] > votes[b] { s } else { b });
    if votes[w] == 0 {
        return None;
    }
    let at = records
        .iter()
        .find(|r| r.winner == Some(w))
        .and_then(|r| r.selected_at);
    Some((w, at))
}

impl MdeConfig {
    /// The engine for one plain minimisation. As a plain minimiser there
    /// are no filter steps: the selection phase counts generations whatever
    /// `phase_unit` says.
    pub fn engine(&self) -> DeEngine {
        self.de_engine(self.generation_plan())
    }

    /// The engine for a filter step. Unit `filter-steps`: every strategy in
    /// play until the run's winner is locked, then the winner alone.
    fn step_engine(&self) -> DeEngine {
        self.de_engine(match self.phase_unit {
            PhaseUnit::Generations => self.generation_plan(),
            PhaseUnit::FilterSteps => {
                match self.state.accumulated.as_ref().and_then(|a| a.winner) {
                    Some(w) => StrategyPlan::Fixed(w),
                    None => StrategyPlan::Uniform,
                }
            }
        })
    }

    /// Scope and limits.
    pub fn settings(&self) -> RunSettings {
        RunSettings::new(self.scope, self.g_max, self.early_stop)
    }
}

#[typetag::serde(name = "mde")]
impl WeightOptimizer for MdeConfig {
    fn name(&self) -> String {
        format!("MDE{{{}}}", self.names().join(", "))
    }

    fn validate(&self) -> Result<()> {
        self.settings().validate()?;
        for (s, e) in self.strategies.iter().enumerate() {
            e.validate(&format!("strategies[{s}]"))?;
        }
        let engine = self.engine();
        engine.check_entries()?;
        engine.check_np(self.np, "np")
    }

    fn reset(&mut self) {
        self.state = MdeState::default();
    }

    fn optimize(
        &mut self,
        problem: &dyn GenomeProblem,
        pop: Population<'_>,
        ctx: StepContext,
    ) -> Result<OptimReport> {
        let n = self.strategies.len();
        let (mut report, usages) =
            run_scoped(&self.step_engine(), self.settings(), problem, pop, ctx)?;
        let names = self.names();
        let accumulated = match self.phase_unit {
            PhaseUnit::Generations => {
                if let Some((w, at)) = majority_winner(&usages, n) {
                    report.strategy = Some(names[w].clone());
                    if let Some(at) = at {
                        report.set_value("selected_at", at as f64);
                    }
                }
                None
            }
            PhaseUnit::FilterSteps => {
                let acc = self
                    .state
                    .accumulated
                    .get_or_insert_with(|| StrategyUsage::new(n));
                for u in &usages {
                    acc.add_counts(u);
                }
                self.state.calls += 1;
                if acc.winner.is_none()
                    && self.selection_phase > 0
                    && self.state.calls >= self.selection_phase
                {
                    acc.select_winner(self.score, ctx.step as usize);
                }
                if let Some(w) = acc.winner {
                    report.strategy = Some(names[w].clone());
                    if let Some(at) = acc.selected_at {
                        report.set_value("selected_at", at as f64);
                    }
                }
                Some(acc.clone())
            }
        };
        self.state.last = Some(SelectionReport {
            names,
            populations: usages,
            accumulated,
        });
        Ok(report)
    }

    fn searcher(&self) -> Option<Searcher<'_>> {
        let names = self.names();
        Some(Searcher::with_report(
            Cow::<DeEngine>::Owned(self.engine()),
            self.settings().limits,
            move |usage: &StrategyUsage| {
                (usage.winner.map(|w| names[w].clone()), usage.selected_at)
            },
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn voted(winners: &[Option<usize>]) -> Vec<StrategyUsage> {
        winners
            .iter()
            .enumerate()
            .map(|(k, &winner)| StrategyUsage {
                winner,
                selected_at: winner.map(|_| 10 + k),
                ..StrategyUsage::default()
            })
            .collect()
    }

    /// The majority of the records' winners, ties to the lowest index, with
    /// the generation at which the first record choosing it chose; `None`
    /// when no record chose.
    #[test]
    fn majority_winner_counts_votes_and_breaks_ties_low() {
        let r = voted(&[Some(2), Some(1), None, Some(2), Some(1), Some(0)]);
        assert_eq!(majority_winner(&r, 3), Some((1, Some(11))));
        let r = voted(&[Some(2), Some(0), Some(2), Some(0), Some(1)]);
        assert_eq!(majority_winner(&r, 3), Some((0, Some(11))));
        let r = voted(&[Some(1), Some(2), Some(2)]);
        assert_eq!(majority_winner(&r, 3), Some((2, Some(11))));
        assert_eq!(majority_winner(&voted(&[None, None]), 3), None);
        assert_eq!(majority_winner(&[], 2), None);
    }
}
