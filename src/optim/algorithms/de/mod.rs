//! Differential evolution (section IV of the paper): single-strategy DE
//! ([`DeConfig`], type `de`) and multi-strategy DE ([`MdeConfig`], type
//! `mde`), both run by the one [`DeEngine`].
//!
//! The algorithm, as fixed by the paper and docs/design.md:
//! - initialisation, eq. 9: uniform in `[x^L, x^U]`; a per-particle
//!   population starts from the particle itself plus `NP − 1` such draws, a
//!   particle-set population is the particles themselves;
//! - mutation, eqs. 10–14 and 18 ([`strategy`]); `r1 … r5` distinct, `≠ i`,
//!   drawn once per target vector, only as many as the strategy needs;
//!   `x_best` the best of the current generation;
//! - binomial crossover with `j_rand`, eq. 15;
//! - bound repair, eq. 16, on every gene: an angle gene is repaired
//!   relative to its box centre and stored wrapped to (-π, π];
//! - greedy selection, eq. 17: the trial replaces the target when
//!   `f(u) <= f(x)`;
//! - termination after `G_max` generations or on an optional early stop.

mod engine;
mod mde;
mod selection;
pub mod strategy;

pub use engine::{DeEngine, DeState};
pub use mde::{MdeConfig, SelectionReport};
pub use selection::{PhaseUnit, SelectionScore, StrategyPlan, StrategyUsage};

use crate::error::{Error, Result};
use crate::optim::engine::{EarlyStop, Engine};
use crate::optim::param::Param;
use crate::optim::scope::{RunSettings, Scope, Searcher, run_scoped};
use crate::optim::{GenomeProblem, OptimReport, Population, StepContext, WeightOptimizer};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use strategy::{MutationStrategy, Rand1};

/// A mutation strategy with its own `F` and `CR` (fixed or pools).
///
/// In a config: `{ strategy = { type = "best/1" }, f = [0.1, 0.2], cr = 0.9 }`;
/// left-out `f` / `cr` default to 0.5 / 0.9.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StrategyEntry {
    /// The mutation strategy (default `rand/1`).
    pub strategy: Box<dyn MutationStrategy>,
    /// Scale factor `F ∈ [0, 2]`, drawn per mutant vector from a pool.
    pub f: Param,
    /// Crossover rate `CR ∈ [0, 1]`, drawn per mutant vector from a pool.
    pub cr: Param,
}

impl Default for StrategyEntry {
    fn default() -> Self {
        Self {
            strategy: Box::new(Rand1 {}),
            f: Param::Fixed(0.5),
            cr: Param::Fixed(0.9),
        }
    }
}

impl StrategyEntry {
    /// An entry from a strategy and its `F`, `CR` (values or pools).
    pub fn new(
        strategy: impl MutationStrategy + 'static,
        f: impl Into<Param>,
        cr: impl Into<Param>,
    ) -> Self {
        Self {
            strategy: Box::new(strategy),
            f: f.into(),
            cr: cr.into(),
        }
    }

    /// Checks `F ∈ [0, 2]` and `CR ∈ [0, 1]` (and non-empty pools); errors
    /// name `prefix.f` / `prefix.cr` (or `f` / `cr` for an empty prefix).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let name = |f: &str| {
            if prefix.is_empty() {
                f.to_string()
            } else {
                format!("{prefix}.{f}")
            }
        };
        self.f.validate(&name("f"), 0.0, 2.0)?;
        self.cr.validate(&name("cr"), 0.0, 1.0)?;
        self.strategy.validate().map_err(|e| match e {
            Error::InvalidConfig { field, reason } => {
                Error::config(format!("{}{field}", name("strategy.")), reason)
            }
            other => other,
        })
    }
}

/// Single-strategy DE as a filter stage (type tag `de`), e.g. DE-FastSLAM.
///
/// Defaults (what `#[serde(default)]` fills in) are the paper's
/// DE-FastSLAM: `rand/1`, `F = 0.4`, `CR = 0.8`, `NP = 10`,
/// `G_max = 1000`, per-particle scope.
///
/// ```
/// use metapf::optim::config::from_toml_str;
/// let de = from_toml_str(r#"
///     type = "de"
///     f = 0.5
///     cr = [0.8, 0.9]
///     g_max = 200
///     strategy = { type = "best/1" }
/// "#)?;
/// assert_eq!(de.name(), "DE/best/1");
/// assert!(from_toml_str("type = \"de\"\nnp = 3\nstrategy = { type = \"rand/1\" }").is_err()); // rand/1 needs NP >= 4
/// # Ok::<(), metapf::Error>(())
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeConfig {
    /// The mutation strategy.
    pub strategy: Box<dyn MutationStrategy>,
    /// Scale factor `F ∈ [0, 2]` (value or pool).
    pub f: Param,
    /// Crossover rate `CR ∈ [0, 1]` (value or pool).
    pub cr: Param,
    /// Population size `NP` per particle (per-particle scope).
    pub np: usize,
    /// `G_max`, generations per optimisation.
    pub g_max: usize,
    /// Optional early stop.
    pub early_stop: Option<EarlyStop>,
    /// Population scope.
    pub scope: Scope,
    /// Stop computing a population's generations once it has reached a
    /// bitwise fixed point (same result, see [`DeEngine`]); `false` computes
    /// every generation. Default `true`.
    pub exact_exit: bool,
}

impl Default for DeConfig {
    fn default() -> Self {
        Self {
            strategy: Box::new(Rand1 {}),
            f: Param::Fixed(0.4),
            cr: Param::Fixed(0.8),
            np: 10,
            g_max: 1000,
            early_stop: None,
            scope: Scope::PerParticle,
            exact_exit: true,
        }
    }
}

impl DeConfig {
    /// The strategy with its `F` and `CR` as an entry list of one.
    pub fn entries(&self) -> Vec<StrategyEntry> {
        vec![StrategyEntry {
            strategy: self.strategy.clone(),
            f: self.f.clone(),
            cr: self.cr.clone(),
        }]
    }
}

impl DeConfig {
    /// The engine: an MDE engine with this one entry.
    pub fn engine(&self) -> DeEngine {
        DeEngine::unchecked(self.entries(), self.np, StrategyPlan::Fixed(0))
            .with_exact_exit(self.exact_exit)
    }

    /// Scope and limits.
    pub fn settings(&self) -> RunSettings {
        RunSettings::new(self.scope, self.g_max, self.early_stop)
    }
}

#[typetag::serde(name = "de")]
impl WeightOptimizer for DeConfig {
    fn name(&self) -> String {
        self.strategy.name()
    }
    fn validate(&self) -> Result<()> {
        self.settings().validate()?;
        self.entries()[0].validate("")?;
        self.engine().check_np(self.np, "np")
    }
    fn optimize(
        &mut self,
        problem: &dyn GenomeProblem,
        pop: Population<'_>,
        ctx: StepContext,
    ) -> Result<OptimReport> {
        let (mut report, _) = run_scoped(&self.engine(), self.settings(), problem, pop, ctx)?;
        report.strategy = Some(self.strategy.name());
        Ok(report)
    }
    fn searcher(&self) -> Option<Searcher<'_>> {
        let name = self.strategy.name();
        Some(Searcher::with_report(
            Cow::<DeEngine>::Owned(self.engine()),
            self.settings().limits,
            move |_: &StrategyUsage| (Some(name.clone()), None),
        ))
    }
}
