//! The block move of the generic filter ([`super::FilterBuilder::block_move`]):
//! after resampling, each particle re-proposes the genomes of its last `L`
//! states with the kernel of [`crate::moves`], accepted by
//! Metropolis–Hastings on
//!
//! `log π_i(b) = Σ_j [ log p(x_j | x_{j−1}) + log p(y_j | x_j) ]`
//!
//! over the block's times `j`, given the particle's state just before the
//! block (its anchor; before `L` steps there is none and the first term is
//! the initial density `log p(x_0)`). The model must give
//! [`StateModel::transition_log_density`] (and, for the first `L` steps,
//! [`StateModel::initial_log_density`]). A state's parts outside its genome
//! stay as they are. The move keeps each particle's target, so the weights
//! are kept.

use super::genome::Ops;
use crate::error::{Error, Result};
use crate::model::StateModel;
use crate::moves::{BlockMove, BlockTarget, MoveStats};
use crate::particles::ParticleSet;
use std::collections::VecDeque;

/// The block move's state in a filter.
pub(super) struct BlockStage<M: StateModel> {
    cfg: BlockMove,
    ops: Ops<M>,
    clone_obs: fn(&M::Obs) -> M::Obs,
    /// Per particle: its states at times `first..=t` (the anchor first once
    /// there is one).
    trails: Vec<VecDeque<M::State>>,
    /// The observations of the block's times.
    ys: VecDeque<M::Obs>,
    /// The time of each trail's first state.
    first: usize,
    stats: MoveStats,
}

impl<M: StateModel> BlockStage<M> {
    pub(super) fn new(cfg: BlockMove, ops: Ops<M>, clone_obs: fn(&M::Obs) -> M::Obs) -> Self {
        Self {
            cfg,
            ops,
            clone_obs,
            trails: Vec::new(),
            ys: VecDeque::new(),
            first: 0,
            stats: MoveStats::default(),
        }
    }

    pub(super) fn cfg(&self) -> &BlockMove {
        &self.cfg
    }

    pub(super) fn stats(&self) -> MoveStats {
        self.stats
    }

    /// After step `t` (observation `y`, the set resampled by `ancestors` when
    /// it was): extends the trails and moves the blocks, writing the moved
    /// genomes into `set`. On error nothing is changed.
    pub(super) fn after_step(
        &mut self,
        model: &M,
        t: usize,
        y: &M::Obs,
        set: &mut ParticleSet<M::State>,
        ancestors: Option<&[usize]>,
        seed: u64,
    ) -> Result<()> {
        let n = set.len();
        let mut trails: Vec<VecDeque<M::State>> = match ancestors {
            Some(a) if t > 0 => a.iter().map(|&k| self.trails[k].clone()).collect(),
            // a copy, so that an error leaves the stage as it was (the move
            // itself clones every state of every block it evaluates)
            _ if t > 0 => self.trails.clone(),
            _ => vec![VecDeque::new(); n],
        };
        let mut ys: VecDeque<M::Obs> = self.ys.iter().map(self.clone_obs).collect();
        let mut first = self.first;
        for (tr, x) in trails.iter_mut().zip(set.states()) {
            tr.push_back(x.clone());
        }
        ys.push_back((self.clone_obs)(y));
        let l = self.cfg.lag;
        if trails[0].len() > l + 1 {
            for tr in &mut trails {
                tr.pop_front();
            }
            first += 1;
        }
        if ys.len() > l {
            ys.pop_front();
        }
        let anchored = trails[0].len() > ys.len();
        let d = (self.ops.dim)(model);
        let mut origins = Vec::new();
        if anchored {
            origins.resize(n * d, 0.0);
            for (tr, g) in trails.iter().zip(origins.chunks_mut(d)) {
                (self.ops.get)(model, &tr[0], g);
            }
        }
        let target = Target {
            model,
            ops: self.ops,
            trails: &trails,
            ys: ys.make_contiguous(),
            t0: first + anchored as usize,
            anchored,
            d,
            origins,
        };
        let len = target.ys.len();
        let mut blocks = vec![0.0; n * len * d];
        for (tr, b) in trails.iter().zip(blocks.chunks_mut(len * d)) {
            for (x, g) in tr.iter().skip(anchored as usize).zip(b.chunks_mut(d)) {
                (self.ops.get)(model, x, g);
            }
        }
        let mut log_pi = Vec::with_capacity(n);
        for (i, b) in blocks.chunks(len * d).enumerate() {
            log_pi.push(target.density(i, b).ok_or_else(|| {
                Error::input(
                    "block move",
                    "the model gives no transition_log_density (or, before the first L steps, \
                     initial_log_density): the move's target needs them",
                )
            })?);
        }
        let before = blocks.clone();
        let stats = self
            .cfg
            .apply(&target, d, &mut blocks, &mut log_pi, seed, t as u64)?;
        // commit
        let skip = anchored as usize;
        for (i, (b, old)) in blocks
            .chunks(len * d)
            .zip(before.chunks(len * d))
            .enumerate()
        {
            if b == old {
                continue;
            }
            for (x, g) in trails[i].iter_mut().skip(skip).zip(b.chunks(d)) {
                (self.ops.set)(model, x, g);
            }
            let last = trails[i].back().expect("the trail holds x_t").clone();
            set.states_mut()[i] = last;
        }
        self.trails = trails;
        self.ys = ys;
        self.first = first;
        self.stats = self.stats.plus(stats);
        Ok(())
    }
}

/// Every particle's block target.
struct Target<'a, M: StateModel> {
    model: &'a M,
    ops: Ops<M>,
    trails: &'a [VecDeque<M::State>],
    ys: &'a [M::Obs],
    /// The time of the block's first state.
    t0: usize,
    anchored: bool,
    d: usize,
    /// Per particle, the anchor's genome (empty without anchors).
    origins: Vec<f64>,
}

impl<M: StateModel> Target<'_, M> {
    /// `log π_i(block)`, `None` when the model gives no density.
    fn density(&self, i: usize, block: &[f64]) -> Option<f64> {
        let tr = &self.trails[i];
        let skip = self.anchored as usize;
        let mut prev: Option<M::State> = self.anchored.then(|| tr[0].clone());
        let mut lp = 0.0;
        for (k, (g, y)) in block.chunks(self.d).zip(self.ys).enumerate() {
            let t = self.t0 + k;
            let mut x = tr[skip + k].clone();
            (self.ops.set)(self.model, &mut x, g);
            lp += match &prev {
                Some(p) => self.model.transition_log_density(t, p, &x)?,
                None => self.model.initial_log_density(&x)?,
            };
            lp += self.model.log_likelihood(t, &x, y);
            prev = Some(x);
        }
        Some(lp)
    }
}

impl<M: StateModel> BlockTarget for Target<'_, M> {
    fn len(&self) -> usize {
        self.trails.len()
    }
    fn dim(&self) -> usize {
        self.ys.len() * self.d
    }
    fn is_angle(&self, j: usize) -> bool {
        (self.ops.angle)(self.model, j % self.d)
    }
    fn origin(&self, i: usize, j: usize) -> f64 {
        match self.anchored {
            true => self.origins[i * self.d + j % self.d],
            false => 0.0,
        }
    }
    fn log_target(&self, i: usize, block: &[f64]) -> f64 {
        self.density(i, block).unwrap_or(f64::NEG_INFINITY)
    }
}
