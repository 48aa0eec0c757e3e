//! Multi-strategy bookkeeping (section IV.B): which strategy each target
//! uses, how strategies are scored during the selection phase and how the
//! winner is chosen.

use serde::{Deserialize, Serialize};

/// How strategies are scored during the selection phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SelectionScore {
    /// Total objective improvement `Σ (f(x) − f(u))` of the strategy's
    /// winning trials, divided by the number of times it was used.
    #[default]
    Improvement,
    /// Winning trials (`f(u) <= f(x)`) divided by uses.
    SuccessRate,
}

/// What the selection phase counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PhaseUnit {
    /// DE generations within one optimisation, as Algorithm 1 reads: every
    /// optimisation (every filter step, every population) selects afresh.
    #[default]
    Generations,
    /// Filter steps (optimiser calls): during the first `selection_phase`
    /// calls every strategy is in play in every generation; their scores,
    /// summed over those calls and all populations, pick the winner, which
    /// is then kept for the rest of the run (until `reset`).
    FilterSteps,
}

/// Which strategy a [`crate::optim::algorithms::de::DeEngine`] lets each target use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StrategyPlan {
    /// Always strategy `s` (single-strategy DE, or a locked winner).
    Fixed(usize),
    /// Each target draws a strategy uniformly, every generation; results
    /// are scored but no winner is chosen.
    Uniform,
    /// For the first `generations` generations each target draws one
    /// uniformly and results are scored; then only the winner runs.
    /// `generations = 0` switches selection off: uniform draws forever.
    Phase {
        /// Length of the selection phase (paper: 50).
        generations: usize,
        /// The score that picks the winner.
        score: SelectionScore,
    },
}

/// How each strategy was used and how it did, indexed like the strategy
/// set.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StrategyUsage {
    /// Trial vectors built during the selection phase.
    pub uses_in_phase: Vec<usize>,
    /// Of those, trials that replaced their target (`f(u) <= f(x)`).
    pub wins_in_phase: Vec<usize>,
    /// Summed improvement `f(x) − f(u)` of those winning trials.
    pub improvement_in_phase: Vec<f64>,
    /// Trial vectors built after the selection phase.
    pub uses_after: Vec<usize>,
    /// The selected strategy, once chosen.
    pub winner: Option<usize>,
    /// When it was chosen: the generation count (or, for
    /// [`PhaseUnit::FilterSteps`], the filter step) at the end of which
    /// the selection phase closed.
    pub selected_at: Option<usize>,
}

impl StrategyUsage {
    /// Zeroed counters for `n` strategies.
    pub fn new(n: usize) -> Self {
        Self {
            uses_in_phase: vec![0; n],
            wins_in_phase: vec![0; n],
            improvement_in_phase: vec![0.0; n],
            uses_after: vec![0; n],
            winner: None,
            selected_at: None,
        }
    }

    /// Each strategy's score under `rule` from its selection-phase record;
    /// a strategy never used scores `-inf`.
    pub fn scores(&self, rule: SelectionScore) -> Vec<f64> {
        (0..self.uses_in_phase.len())
            .map(|s| {
                let uses = self.uses_in_phase[s];
                if uses == 0 {
                    return f64::NEG_INFINITY;
                }
                match rule {
                    SelectionScore::Improvement => self.improvement_in_phase[s] / uses as f64,
                    SelectionScore::SuccessRate => self.wins_in_phase[s] as f64 / uses as f64,
                }
            })
            .collect()
    }

    /// Chooses the winner: the highest score, ties to the lowest index.
    pub fn select_winner(&mut self, rule: SelectionScore, at: usize) -> usize {
        let scores = self.scores(rule);
        let mut w = 0;
        for (s, &v) in scores.iter().enumerate() {
            if v > scores[w] {
                w = s;
            }
        }
        self.winner = Some(w);
        self.selected_at = Some(at);
        w
    }

    /// Adds another record's counters to this one (winner untouched).
    pub fn add_counts(&mut self, other: &StrategyUsage) {
        for s in 0..self.uses_in_phase.len().min(other.uses_in_phase.len()) {
            self.uses_in_phase[s] += other.uses_in_phase[s];
            self.wins_in_phase[s] += other.wins_in_phase[s];
            self.improvement_in_phase[s] += other.improvement_in_phase[s];
            self.uses_after[s] += other.uses_after[s];
        }
    }
}
