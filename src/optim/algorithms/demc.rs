//! A posterior-preserving move: differential-evolution Markov chain
//! (ter Braak 2006), type tag `de-mc`.
//!
//! For each particle `i`, with `r1 ≠ r2` drawn uniformly among the other
//! particles, the proposal is
//! `x' = x_i + γ·(x_r1 − x_r2) + ε`, `γ = 2.38/√(2d)` by default,
//! `ε ~ N(0, diag(σ_ε²))` small (absolute, or relative to the population's
//! spread per dimension), accepted with probability
//! `min(1, π_i(x')/π_i(x_i))` where
//! `log π_i(x) = problem.log_prior(i, x) − problem.objective(i, x)`, i.e.
//! prior × likelihood in particle `i`'s context. Differences of angles are
//! wrapped and angles wrap; bounds are not used (the target is unbounded).
//!
//! Why the weights are kept (the move declares
//! [`WeightOptimizer::leaves_target_invariant`], so the stage keeps them and
//! refuses the `fitness` rule, see [`WeightUpdate::for_stage`](crate::optim::WeightUpdate::for_stage)): given the
//! other particles the proposal is symmetric in `x_i ↔ x'`, so each update
//! is a Metropolis step reversible with respect to `π_i`. A
//! `π_i`-invariant kernel applied after weighting leaves the weighted
//! particle system properly weighted: `E[w_i h(K x_i)] = E[w_i (Kh)(x_i)]`
//! and `∫ π_i K h = ∫ π_i h`. It restores diversity without biasing the
//! filter, unlike moving particles toward the likelihood's mode and
//! re-weighting by fitness. Each sweep proposes for all particles from a
//! snapshot of the previous sweep (in parallel, particle `i` drawing from
//! `stream(seed, [OPTIMISE, step, i])`), so results do not depend on the
//! thread count.

use crate::error::{Error, Result};
use crate::num::wrap_angle;
use crate::optim::scope::check_shapes;
use crate::optim::search::diff;
use crate::optim::{
    GenomeProblem, OptimReport, Population, StepContext, Termination, WeightOptimizer,
};
use crate::par::prelude::*;
use crate::rng::{purpose, stream};
use rand::RngExt;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// The jitter `ε` of the DE-MC proposal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum Epsilon {
    /// `σ_ε,j = value × (standard deviation of dimension j over the
    /// particles)`, recomputed each sweep.
    Relative(f64),
    /// `σ_ε,j = value` for every dimension.
    Absolute(f64),
}

impl Default for Epsilon {
    fn default() -> Self {
        Epsilon::Relative(1e-2)
    }
}

/// DE-MC configuration. Defaults: one sweep, `γ = 2.38/√(2d)`,
/// `ε` relative 0.01.
///
/// In a config: `type = "de-mc"`, `sweeps = 3`, `gamma = 1.0`,
/// `epsilon = { absolute = 1e-3 }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeMcConfig {
    /// Metropolis sweeps over all particles (≥ 1).
    pub sweeps: usize,
    /// `γ`; `None` is `2.38/√(2d)`.
    pub gamma: Option<f64>,
    /// The jitter `ε`.
    pub epsilon: Epsilon,
}

impl Default for DeMcConfig {
    fn default() -> Self {
        Self {
            sweeps: 1,
            gamma: None,
            epsilon: Epsilon::default(),
        }
    }
}

fn prior(problem: &dyn GenomeProblem, i: usize, g: &[f64]) -> Result<f64> {
    problem.log_prior(i, g).ok_or_else(|| {
        Error::input(
            "GenomeProblem::log_prior",
            format!(
                "returned None for particle {i}: the de-mc move targets prior × likelihood and needs the prior density \
                 (for a filter model: StateModel::transition_log_density and initial_log_density)"
            ),
        )
    })
}

#[inline]
fn log_target(lp: f64, f: f64) -> f64 {
    let v = lp - f;
    if v.is_nan() { f64::NEG_INFINITY } else { v }
}

#[typetag::serde(name = "de-mc")]
impl WeightOptimizer for DeMcConfig {
    fn name(&self) -> String {
        "DE-MC".into()
    }
    fn validate(&self) -> Result<()> {
        if self.sweeps == 0 {
            return Err(Error::config("sweeps", "must be at least 1, got 0"));
        }
        if let Some(g) = self.gamma
            && !(g.is_finite() && g > 0.0)
        {
            return Err(Error::config(
                "gamma",
                format!("must be finite and > 0, got {g}"),
            ));
        }
        let (name, e) = match self.epsilon {
            Epsilon::Relative(e) => ("epsilon.relative", e),
            Epsilon::Absolute(e) => ("epsilon.absolute", e),
        };
        if !(e.is_finite() && e >= 0.0) {
            return Err(Error::config(
                name,
                format!("must be finite and >= 0, got {e}"),
            ));
        }
        Ok(())
    }
    /// A Metropolis–Hastings move reversible with respect to each
    /// particle's target: the weights are kept (see the module docs).
    fn leaves_target_invariant(&self) -> bool {
        true
    }
    fn optimize(
        &mut self,
        problem: &dyn GenomeProblem,
        pop: Population<'_>,
        ctx: StepContext,
    ) -> Result<OptimReport> {
        let (n, d) = check_shapes(problem, &pop)?;
        if n < 3 {
            return Err(Error::input(
                "population",
                format!("the de-mc move needs at least 3 particles, got {n}"),
            ));
        }
        let gamma = self.gamma.unwrap_or(2.38 / (2.0 * d as f64).sqrt());
        let angles: Vec<bool> = (0..d).map(|j| problem.is_angle(j)).collect();
        let initial = pop.genomes.to_vec();
        // current log prior and objective of every particle
        let mut state: Vec<(f64, f64)> = pop
            .genomes
            .par_chunks(d)
            .enumerate()
            .map(|(i, g)| Ok((prior(problem, i, g)?, problem.objective(i, g))))
            .collect::<Result<_>>()?;
        let mut rngs: Vec<_> = (0..n)
            .map(|i| stream(ctx.seed, &[purpose::OPTIMISE, ctx.step, i as u64]))
            .collect();
        let mut snapshot = vec![0.0; n * d];
        let mut sd = vec![0.0; d];
        let mut accepted = 0usize;
        for _ in 0..self.sweeps {
            snapshot.copy_from_slice(pop.genomes);
            for (j, s) in sd.iter_mut().enumerate() {
                *s = match self.epsilon {
                    Epsilon::Absolute(e) => e,
                    Epsilon::Relative(e) => e * spread(&snapshot, d, j),
                };
            }
            let snap = &snapshot;
            let (sd, angles) = (&sd, &angles);
            accepted += pop
                .genomes
                .par_chunks_mut(d)
                .zip(rngs.par_iter_mut())
                .zip(state.par_iter_mut())
                .enumerate()
                .map_init(
                    || vec![0.0; d],
                    |prop, (i, ((g, rng), st))| -> Result<usize> {
                        let (r1, r2) = two_others(rng, i, n);
                        for j in 0..d {
                            let step = gamma * diff(snap[r1 * d + j], snap[r2 * d + j], angles[j])
                                + sd[j] * rng.sample::<f64, _>(StandardNormal);
                            let v = g[j] + step;
                            prop[j] = if angles[j] { wrap_angle(v) } else { v };
                        }
                        let (lp, f) = (prior(problem, i, prop)?, problem.objective(i, prop));
                        let log_alpha = log_target(lp, f) - log_target(st.0, st.1);
                        if accept(rng.random(), log_alpha) {
                            g.copy_from_slice(prop);
                            *st = (lp, f);
                            Ok(1)
                        } else {
                            Ok(0)
                        }
                    },
                )
                .sum::<Result<usize>>()?;
        }
        for (o, s) in pop.objectives.iter_mut().zip(&state) {
            *o = if s.1.is_nan() { f64::INFINITY } else { s.1 };
        }
        let moved = initial
            .chunks(d)
            .zip(pop.genomes.chunks(d))
            .filter(|(a, b)| a != b)
            .count();
        let mut report = OptimReport {
            generations: self.sweeps,
            evaluations: n * (self.sweeps + 1),
            moved,
            ..OptimReport::default()
        };
        report.count_termination(Termination::Moves, n);
        report.set_value(
            "acceptance_rate",
            accepted as f64 / (n * self.sweeps) as f64,
        );
        Ok(report)
    }
}

/// The Metropolis–Hastings test for a uniform draw `u` on `[0, 1)`:
/// accept when `ln u < log α`. Strict, so that a proposal where the target
/// is zero (`log α = −∞`) is refused even at `u = 0`, which the draw can
/// give (`ln 0 = −∞`); a NaN `log α` is refused too. Shared by the de-mc
/// stage and the block move ([`crate::moves`]).
#[inline]
pub(crate) fn accept(u: f64, log_alpha: f64) -> bool {
    u.ln() < log_alpha
}

/// Two distinct indices in `0..n`, both different from `i`, uniformly
/// (two draws from `rng`); `n ≥ 3`.
pub(crate) fn two_others(rng: &mut crate::rng::Rng, i: usize, n: usize) -> (usize, usize) {
    let mut r1 = rng.random_range(0..n - 1);
    if r1 >= i {
        r1 += 1;
    }
    let mut r2 = rng.random_range(0..n - 2);
    for k in [i.min(r1), i.max(r1)] {
        if r2 >= k {
            r2 += 1;
        }
    }
    (r1, r2)
}

/// Standard deviation of dimension `j` over the rows of `g`.
fn spread(g: &[f64], d: usize, j: usize) -> f64 {
    let n = (g.len() / d) as f64;
    let mean = g.iter().skip(j).step_by(d).sum::<f64>() / n;
    (g.iter()
        .skip(j)
        .step_by(d)
        .map(|v| (v - mean).powi(2))
        .sum::<f64>()
        / n)
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::accept;

    #[test]
    fn the_metropolis_test_is_strict() {
        let ln = f64::ln;
        assert!(
            !accept(0.0, f64::NEG_INFINITY),
            "a zero target is refused even at u = 0"
        );
        assert!(accept(0.0, -1e300));
        assert!(!accept(0.5, ln(0.5)), "a tie is refused");
        assert!(accept(0.5, ln(0.5000001)));
        assert!(!accept(0.6, ln(0.5)));
        assert!(accept(0.999, 0.0) && accept(0.999, f64::INFINITY));
        assert!(!accept(0.0, f64::NAN) && !accept(0.3, f64::NAN));
    }
}
