//! Moves that leave each particle's target invariant: a Metropolis–Hastings
//! kernel on a *block* of recent states (resample-move, Gilks & Berzuini
//! 2001), whose proposal is a differential-evolution Markov chain step
//! (ter Braak 2006) on the blocks of the other particles.
//!
//! A filter that offers the move describes each particle's block and its
//! target as a [`BlockTarget`]: `log π_i(b)`, the log density (up to a
//! constant) of particle `i`'s last `L` states `b` given everything before
//! them and the data so far. For FastSLAM this is the motion prior times the
//! landmark filters' innovation likelihoods over the lag, recomputed from
//! the map as it was `L` scans ago
//! ([`crate::slam::estimators::fastslam::lag`]). The kernel
//! ([`BlockMove::apply`]) writes only its proposal and shares one
//! accept/reject:
//!
//! - proposal: `b' = b_i + γ·((b_r1 − o_r1) − (b_r2 − o_r2)) + ε`, the
//!   differences taken from each block's origin `o` ([`BlockTarget::origin`],
//!   e.g. the state before the block), `r1 ≠ r2` drawn uniformly
//!   among the other particles, `γ = 2.38/√(2·dim)` by default,
//!   `ε = diag(σ)·ξ + κ·η`, `ξ ~ N(0, I)` with `σ` given per coordinate of
//!   one state (`jitter`, repeated over the block), and `η ~ N(0, Σ_i)` a
//!   draw from the prior covariance of particle `i`'s block given the
//!   states before it (`prior_jitter = κ`, for a target that has one,
//!   [`BlockTarget::prior_jitter`]: it carries the strong correlations of a
//!   path, which a diagonal jitter cannot); angle differences wrap;
//! - accept with probability `min(1, π_i(b')/π_i(b_i))`;
//! - or, with probability `independent`, the target's own independent
//!   proposal `b' ~ q_i` (FastSLAM: the block redrawn from FastSLAM 2.0's
//!   proposal, the block proposal of Beevers & Huang 2007), accepted with
//!   probability `min(1, π_i(b') q_i(b_i) / (π_i(b_i) q_i(b')))`.
//!
//! A mixture of kernels that each keep `π_i` keeps it.
//!
//! Given the other particles (and `Σ_i`, which depends only on the
//! states before the block) the proposal is symmetric in `b_i ↔ b'`, so
//! each update is reversible with respect to `π_i`, whatever the others
//! are: a particle distributed as `π_i` before the move is distributed as
//! `π_i` after it, and a properly weighted set stays properly weighted with
//! its weights unchanged (the move declares no weight change; the filter
//! keeps them). With `γ = 0` the kernel is a plain random-walk Metropolis
//! move with step `σ`. Each sweep proposes for every particle from a
//! snapshot of the blocks at its start, in parallel; particle `i` draws from
//! `stream(seed, [MOVE, step, i])`, so results do not depend on the thread
//! count.

use crate::error::{Error, Result};
use crate::num::wrap_angle;
use crate::optim::algorithms::demc::{accept, two_others};
use crate::par::prelude::*;
use crate::rng::{purpose, stream};
use rand::RngExt;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// The blocks of a particle set and their targets, as the kernel sees them.
pub trait BlockTarget: Sync {
    /// The number of particles (blocks).
    fn len(&self) -> usize;
    /// Whether there is no particle.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The number of coordinates of one block (`L` × the state's dimension).
    fn dim(&self) -> usize;
    /// Whether coordinate `j` of a block is an angle (its differences wrap,
    /// its values are kept in (−π, π]).
    fn is_angle(&self, _j: usize) -> bool {
        false
    }
    /// The origin of coordinate `j` of particle `i`'s block: the DE-MC
    /// step takes differences of the other particles' blocks relative to
    /// their origins (default 0). A block conditioned on an earlier state
    /// (its anchor) is best measured from it: blocks with different anchors
    /// then differ by their spread given the anchor, not by the anchors'
    /// distance. The origin must not depend on the block.
    fn origin(&self, _i: usize, _j: usize) -> f64 {
        0.0
    }
    /// `log π_i(block)` up to a constant that does not depend on `block`;
    /// `−∞` (or NaN, read as `−∞`) outside the support.
    fn log_target(&self, i: usize, block: &[f64]) -> f64;
    /// Writes into `out` (one block) a draw `η ~ N(0, Σ_i)` from the prior
    /// covariance of particle `i`'s block given the states before it, or a
    /// fixed approximation of it that does not depend on the block; `false`
    /// when the target has none (the default).
    fn prior_jitter(&self, _i: usize, _rng: &mut crate::rng::Rng, _out: &mut [f64]) -> bool {
        false
    }
    /// Whether [`BlockTarget::prior_jitter`] draws (checked once per move,
    /// before any draw); a target that implements it says `true`.
    fn has_prior_jitter(&self) -> bool {
        false
    }
    /// Whether [`BlockTarget::propose_independent`] proposes; a target that
    /// implements it says `true`.
    fn has_independent_proposal(&self) -> bool {
        false
    }
    /// An independent proposal of particle `i`'s block (given the states
    /// before it, not the block itself), when the target has one: writes a
    /// draw `b' ~ q_i` into `out` and returns `(log π_i(b'), log q_i(b'))`;
    /// `None` (the default) when there is none.
    fn propose_independent(
        &self,
        _i: usize,
        _rng: &mut crate::rng::Rng,
        _out: &mut [f64],
    ) -> Option<(f64, f64)> {
        None
    }
    /// `log q_i(block)` of [`BlockTarget::propose_independent`]'s proposal.
    fn independent_log_density(&self, _i: usize, _block: &[f64]) -> f64 {
        f64::NEG_INFINITY
    }
}

/// The block move's settings. Defaults: lag 5, one sweep,
/// `γ = 2.38/√(2·dim)`, no jitter (set `jitter`, or for FastSLAM
/// `prior_jitter`).
///
/// In a FastSLAM config: `block_move = { lag = 5, sweeps = 2, prior_jitter
/// = 0.3 }`, or with a diagonal jitter `jitter = [0.01, 0.01, 0.001]`
/// (metres, metres, radians).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BlockMove {
    /// `L`: how many of the latest states the move re-proposes (≥ 1; a
    /// filter with fewer states so far moves all it has).
    pub lag: usize,
    /// Metropolis sweeps over all particles per filter step (≥ 1).
    pub sweeps: usize,
    /// `γ` (≥ 0); `None` is `2.38/√(2·dim)`.
    pub gamma: Option<f64>,
    /// `σ` of the jitter for each coordinate of one state (one value is used
    /// for every coordinate); each ≥ 0.
    pub jitter: Vec<f64>,
    /// `κ` (≥ 0): the scale of the jitter drawn from the block's prior
    /// covariance ([`BlockTarget::prior_jitter`]); 0 for none.
    pub prior_jitter: f64,
    /// The probability (in [0, 1]) that a proposal is the target's own
    /// independent block proposal ([`BlockTarget::propose_independent`];
    /// FastSLAM: the block redrawn scan by scan from FastSLAM 2.0's proposal)
    /// instead of the DE-MC step; 0 for never.
    pub independent: f64,
}

impl Default for BlockMove {
    fn default() -> Self {
        Self {
            lag: 5,
            sweeps: 1,
            gamma: None,
            jitter: vec![0.0],
            prior_jitter: 0.0,
            independent: 0.0,
        }
    }
}

/// What one application of the move did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MoveStats {
    /// Proposals made (particles × sweeps).
    pub proposed: usize,
    /// Proposals accepted.
    pub accepted: usize,
    /// Particles whose block changed.
    pub moved: usize,
}

impl MoveStats {
    /// The sum of two records.
    pub fn plus(self, o: MoveStats) -> MoveStats {
        MoveStats {
            proposed: self.proposed + o.proposed,
            accepted: self.accepted + o.accepted,
            moved: self.moved + o.moved,
        }
    }

    /// `accepted / proposed` (NaN before any proposal).
    pub fn acceptance_rate(&self) -> f64 {
        self.accepted as f64 / self.proposed as f64
    }
}

impl BlockMove {
    /// Checks every field; errors name it (`block_move.…`).
    pub fn validate(&self) -> Result<()> {
        if self.lag == 0 {
            return Err(Error::config("block_move.lag", "must be at least 1, got 0"));
        }
        if self.sweeps == 0 {
            return Err(Error::config(
                "block_move.sweeps",
                "must be at least 1, got 0",
            ));
        }
        if let Some(g) = self.gamma
            && !(g.is_finite() && g >= 0.0)
        {
            return Err(Error::config(
                "block_move.gamma",
                format!("must be finite and >= 0, got {g}"),
            ));
        }
        if !(self.prior_jitter.is_finite() && self.prior_jitter >= 0.0) {
            return Err(Error::config(
                "block_move.prior_jitter",
                format!("must be finite and >= 0, got {}", self.prior_jitter),
            ));
        }
        if !(0.0..=1.0).contains(&self.independent) {
            return Err(Error::config(
                "block_move.independent",
                format!("must be a probability in [0, 1], got {}", self.independent),
            ));
        }
        if self.jitter.is_empty() {
            return Err(Error::config(
                "block_move.jitter",
                "needs one value per coordinate of a state (or one for all)",
            ));
        }
        if let Some((j, v)) = self
            .jitter
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
        {
            return Err(Error::config(
                format!("block_move.jitter[{j}]"),
                format!("must be finite and >= 0, got {v}"),
            ));
        }
        Ok(())
    }

    /// Checks that `jitter` fits a state of `state_dim` coordinates (one
    /// value, or one per coordinate).
    pub fn check_state_dim(&self, state_dim: usize, what: &str) -> Result<()> {
        self.validate()?;
        if self.jitter.len() != 1 && self.jitter.len() != state_dim {
            return Err(Error::config(
                "block_move.jitter",
                format!(
                    "{what} has {state_dim} coordinates per state; give one value or {state_dim}, got {}",
                    self.jitter.len()
                ),
            ));
        }
        Ok(())
    }

    /// `σ` of block coordinate `j` for states of `state_dim` coordinates.
    fn sigma(&self, j: usize, state_dim: usize) -> f64 {
        match self.jitter.len() {
            1 => self.jitter[0],
            _ => self.jitter[j % state_dim],
        }
    }

    /// Runs the sweeps on `blocks` (`target.len()` rows of `target.dim()`
    /// coordinates, row `i` particle `i`'s block), whose current log targets
    /// are `log_pi` (updated with the blocks). `state_dim` is the number of
    /// coordinates of one state (the jitter's period). Draws come from
    /// `stream(seed, [MOVE, step, i])`. Needs at least 3 particles.
    pub fn apply(
        &self,
        target: &dyn BlockTarget,
        state_dim: usize,
        blocks: &mut [f64],
        log_pi: &mut [f64],
        seed: u64,
        step: u64,
    ) -> Result<MoveStats> {
        let (n, d) = (target.len(), target.dim());
        if blocks.len() != n * d || log_pi.len() != n {
            return Err(Error::input(
                "block move",
                format!(
                    "{} block coordinates and {} log targets for {n} blocks of {d}",
                    blocks.len(),
                    log_pi.len()
                ),
            ));
        }
        if n < 3 {
            return Err(Error::input(
                "particles",
                format!("the block move needs at least 3 particles, got {n}"),
            ));
        }
        if d == 0 {
            return Ok(MoveStats::default());
        }
        let gamma = self.gamma.unwrap_or(2.38 / (2.0 * d as f64).sqrt());
        let angles: Vec<bool> = (0..d).map(|j| target.is_angle(j)).collect();
        let sigma: Vec<f64> = (0..d).map(|j| self.sigma(j, state_dim.max(1))).collect();
        let initial = blocks.to_vec();
        let mut rngs: Vec<_> = (0..n)
            .map(|i| stream(seed, &[purpose::MOVE, step, i as u64]))
            .collect();
        let mut snapshot = vec![0.0; n * d];
        let kappa = self.prior_jitter;
        if kappa > 0.0 && !target.has_prior_jitter() {
            return Err(Error::config(
                "block_move.prior_jitter",
                "this filter's target has no prior covariance to draw from; set prior_jitter = 0 and give a jitter",
            ));
        }
        let share = self.independent;
        if share > 0.0 && !target.has_independent_proposal() {
            return Err(Error::config(
                "block_move.independent",
                "this filter's target has no independent block proposal; set independent = 0",
            ));
        }
        let mut accepted = 0;
        for _ in 0..self.sweeps {
            snapshot.copy_from_slice(blocks);
            let (snap, angles, sigma) = (&snapshot, &angles, &sigma);
            accepted += blocks
                .par_chunks_mut(d)
                .zip(rngs.par_iter_mut())
                .zip(log_pi.par_iter_mut())
                .enumerate()
                .map_init(
                    || (vec![0.0; d], vec![0.0; d]),
                    |(prop, eta), (i, ((b, rng), lp))| {
                        if share > 0.0 && rng.random::<f64>() < share {
                            // the target's own independent proposal:
                            // α = π(b') q(b) / (π(b) q(b'))
                            let Some((new, q_new)) = target.propose_independent(i, rng, prop)
                            else {
                                return 0;
                            };
                            let q_old = target.independent_log_density(i, b);
                            let log_alpha = (finite_or_neg_inf(new) - q_new) - (*lp - q_old);
                            return if accept(rng.random(), log_alpha) && new > f64::NEG_INFINITY {
                                b.copy_from_slice(prop);
                                *lp = new;
                                1
                            } else {
                                0
                            };
                        }
                        let (r1, r2) = two_others(rng, i, n);
                        if kappa > 0.0 {
                            target.prior_jitter(i, rng, eta);
                        }
                        for j in 0..d {
                            let a = (snap[r1 * d + j] - target.origin(r1, j))
                                - (snap[r2 * d + j] - target.origin(r2, j));
                            let a = if angles[j] { wrap_angle(a) } else { a };
                            let v = b[j]
                                + gamma * a
                                + sigma[j] * rng.sample::<f64, _>(StandardNormal)
                                + kappa * eta[j];
                            prop[j] = if angles[j] { wrap_angle(v) } else { v };
                        }
                        let new = finite_or_neg_inf(target.log_target(i, prop));
                        if accept(rng.random(), new - *lp) {
                            b.copy_from_slice(prop);
                            *lp = new;
                            1
                        } else {
                            0
                        }
                    },
                )
                .sum::<usize>();
        }
        let moved = initial
            .chunks(d)
            .zip(blocks.chunks(d))
            .filter(|(a, b)| a != b)
            .count();
        Ok(MoveStats {
            proposed: n * self.sweeps,
            accepted,
            moved,
        })
    }
}

/// `log π` with NaN read as `−∞`.
#[inline]
pub fn finite_or_neg_inf(v: f64) -> f64 {
    if v.is_nan() { f64::NEG_INFINITY } else { v }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2-D standard normal per particle, as a target.
    struct Normal2(usize);
    impl BlockTarget for Normal2 {
        fn len(&self) -> usize {
            self.0
        }
        fn dim(&self) -> usize {
            2
        }
        fn log_target(&self, _: usize, b: &[f64]) -> f64 {
            -0.5 * (b[0] * b[0] + b[1] * b[1])
        }
    }

    #[test]
    fn two_others_are_distinct_and_uniform() {
        let mut rng = stream(3, &[]);
        let mut counts = [0usize; 5];
        for _ in 0..50_000 {
            let (a, b) = two_others(&mut rng, 2, 5);
            assert!(a != 2 && b != 2 && a != b);
            counts[a] += 1;
            counts[b] += 1;
        }
        assert_eq!(counts[2], 0);
        // each of the 4 others is in 1/2 of the pairs: 25 000 ± 5σ (σ ≈ 112)
        for c in [counts[0], counts[1], counts[3], counts[4]] {
            assert!((c as f64 - 25_000.0).abs() < 560.0, "{counts:?}");
        }
    }

    #[test]
    fn acceptance_follows_the_metropolis_ratio() {
        // γ = 0, so the proposal is b + σ·ξ; replaying particle 0's stream
        // gives ξ and u, and the decision must be u < π(b')/π(b).
        let t = Normal2(3);
        let m = BlockMove {
            lag: 1,
            sweeps: 1,
            gamma: Some(0.0),
            jitter: vec![0.7],
            prior_jitter: 0.0,
            independent: 0.0,
        };
        let mut decided = [0usize; 2];
        for step in 0..200 {
            let mut blocks = vec![0.3, -0.2, 1.0, 1.0, -1.0, 0.5];
            let mut lp: Vec<f64> = blocks.chunks(2).map(|b| t.log_target(0, b)).collect();
            let before = blocks.clone();
            m.apply(&t, 2, &mut blocks, &mut lp, 9, step).unwrap();
            let mut rng = stream(9, &[purpose::MOVE, step, 0]);
            let _ = two_others(&mut rng, 0, 3);
            let prop: Vec<f64> = (0..2)
                .map(|j| before[j] + 0.7 * rng.sample::<f64, _>(StandardNormal))
                .collect();
            let u: f64 = rng.random();
            let ratio = (t.log_target(0, &prop) - t.log_target(0, &before[..2])).exp();
            let accept = u < ratio;
            decided[accept as usize] += 1;
            let expect = if accept { &prop[..] } else { &before[..2] };
            assert_eq!(&blocks[..2], expect, "step {step}");
            assert_eq!(lp[0], t.log_target(0, expect));
        }
        assert!(decided[0] > 10 && decided[1] > 10, "{decided:?}");
    }

    #[test]
    fn refuses_bad_settings_by_name() {
        let bad = |m: BlockMove| m.validate().unwrap_err().to_string();
        let d = BlockMove::default();
        assert!(
            bad(BlockMove {
                lag: 0,
                ..d.clone()
            })
            .contains("block_move.lag")
        );
        assert!(
            bad(BlockMove {
                sweeps: 0,
                ..d.clone()
            })
            .contains("block_move.sweeps")
        );
        assert!(
            bad(BlockMove {
                gamma: Some(-1.0),
                ..d.clone()
            })
            .contains("block_move.gamma")
        );
        let e = bad(BlockMove {
            jitter: vec![0.1, f64::NAN],
            ..d.clone()
        });
        assert!(e.contains("block_move.jitter[1]"), "{e}");
        let e = BlockMove {
            jitter: vec![0.1, 0.1],
            ..d
        }
        .check_state_dim(3, "FastSLAM's pose")
        .unwrap_err()
        .to_string();
        assert!(e.contains("3 coordinates") && e.contains("got 2"), "{e}");
    }
}
