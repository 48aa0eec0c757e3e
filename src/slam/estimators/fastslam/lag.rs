//! The fixed-lag block move of FastSLAM 2.0 (`block_move` in
//! [`crate::slam::config::SlamConfig`]): after the resampling of an epoch
//! that re-observed a landmark, every particle re-proposes the poses it
//! sampled at its last `L` scans with the kernel of [`crate::moves`], and
//! accepts by Metropolis–Hastings on the Rao-Blackwellised target over the
//! lag. The move keeps each particle's target, so the weights are kept.
//!
//! The target of particle `i`'s block `b = (x_{k+1}, …, x_{k+L})` given its
//! pose `x_k` and map `m_k` at the scan before the block (its *anchor*) is
//!
//! `log π_i(b) = Σ_j [ log N(x_j; f(x_{j−1}, u), P_j) + Σ_f log N(ν_f; 0, Sf_f) ]`
//!
//! over the block's scans `j`: the motion prior FastSLAM 2.0 weighs with
//! (the controls since the previous scan propagated from `x_{j−1}` with
//! `Pv ← Gv Pv Gvᵀ + Gu Q Guᵀ` from 0, [`super::fs2::predict`]) times the
//! innovation likelihood of each re-observed feature with the map as the
//! block itself built it (paper eq. 5's `p(z | x)`, landmark covariances
//! before their update). The map is recomputed along the block from `m_k`
//! (cheap with the copy-on-write tree store: the anchor's map is shared,
//! not copied). A new landmark's first sighting contributes a constant, as
//! in FastSLAM 2.0's weight. This is the path posterior
//! `p(x_{k+1:k+L} | x_{0:k}, z_{1:k+L})` under FastSLAM 2.0's own model,
//! which the weighted particle set targets; a kernel that keeps it keeps
//! the set properly weighted.
//!
//! Under unknown association the target is conditional on the particle's
//! own decisions at each scan of the block (`Decisions`: which landmark
//! each measurement re-observed, which ones it created, which tentative
//! landmarks it pruned), held fixed while the poses move — the quantity
//! FastSLAM 2.0's weight is computed from, since each particle's weight
//! is the likelihood under its own associations. The move does not
//! revisit the associations themselves (that would need a target summing
//! or sampling over them).
//!
//! Scope: a proposal that samples the pose at every scan with features
//! ([`super::proposal::PoseProposal::gaussian`], FastSLAM 2.0), checked
//! when the filter is built.

use super::gauss::{JITTERS, PoseGaussian, cholesky3, symmetrize3};
use super::particle::Particle;
use crate::error::{Error, Result};
use crate::moves::{BlockMove, BlockTarget, MoveStats, finite_or_neg_inf};
use crate::par::prelude::*;
use crate::slam::association::{Associated, associate_known};
use crate::slam::log::Measurement;
use crate::slam::maps::store::LandmarkStore;
use crate::slam::simulation::vehicle::{ControlStep, Pose, VehicleModel};
use nalgebra::{Matrix2, Matrix3, Vector3};
use rand::RngExt;
use rand_distr::StandardNormal;
use std::collections::VecDeque;
use std::sync::Arc;

/// The data of one scan of the lag, the same for every particle.
#[derive(Debug, Clone)]
pub(crate) struct LagScan {
    /// The controls since the previous sampled scan (prepared).
    controls: Vec<ControlStep>,
    /// The scan's measurements.
    z: Vec<Measurement>,
    /// The epoch index new landmarks are stamped with.
    epoch: u32,
}

/// What one particle decided at one scan under unknown association, as
/// its map update applied it; the block move replays these decisions.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Decisions {
    /// Re-observed features: `(measurement index, landmark key)`.
    pub(crate) matched: Vec<(usize, usize)>,
    /// The measurements that created landmarks, in the order they were
    /// created: the `m`-th got key `first_key + m`.
    pub(crate) new: Vec<usize>,
    /// The key of the first landmark created.
    pub(crate) first_key: usize,
    /// Pruning: `(key, removed)`, the landmark removed or given one more
    /// miss ([`Particle::prune`]).
    pub(crate) pruned: Vec<(usize, bool)>,
}

impl Decisions {
    /// The decisions of a map update that applied `assoc` and the pruning
    /// `pruned`, leaving the particle's next free key at `next_key`.
    pub(crate) fn after(assoc: &Associated, pruned: &[(usize, bool)], next_key: usize) -> Self {
        Self {
            matched: assoc.matched.clone(),
            new: assoc.new.clone(),
            first_key: next_key - assoc.new.len(),
            pruned: pruned.to_vec(),
        }
    }
}

/// One state of a particle's trail: its pose at a scan, its map after that
/// scan's update, and under unknown association the decisions that update
/// applied (`None` under known association, where the ids decide).
type State<S> = (Pose, S, Option<Arc<Decisions>>);

/// The block move's state in a filter: its settings, the last `L` scans,
/// every particle's trail of `L + 1` states, and what it did so far.
#[derive(Debug, Clone)]
pub(crate) struct Lag<S> {
    cfg: BlockMove,
    /// Controls since the last sampled scan.
    pending: Vec<ControlStep>,
    scans: VecDeque<LagScan>,
    /// Per particle: the anchor, then the states of the scans in `scans`.
    trails: Vec<VecDeque<State<S>>>,
    /// Whether the trails restart at the next scan all particles sample.
    restart: bool,
    stats: MoveStats,
}

/// The filter's constants the target needs.
pub(crate) struct Model<'a> {
    pub vehicle: &'a dyn VehicleModel,
    pub q: &'a Matrix2<f64>,
    pub r: &'a Matrix2<f64>,
}

impl<S: LandmarkStore> Lag<S> {
    /// A move with settings `cfg` for particles that all start as `states`.
    pub(crate) fn new(cfg: BlockMove, states: &[Particle<S>]) -> Result<Self> {
        cfg.check_state_dim(3, "FastSLAM's pose (x, y, heading)")?;
        let mut lag = Self {
            cfg,
            pending: Vec::new(),
            scans: VecDeque::new(),
            trails: Vec::new(),
            restart: false,
            stats: MoveStats::default(),
        };
        lag.reset(states);
        Ok(lag)
    }

    /// Starts every trail afresh at the particles' current states.
    pub(crate) fn reset(&mut self, states: &[Particle<S>]) {
        self.pending.clear();
        self.scans.clear();
        self.restart = false;
        self.trails = states
            .iter()
            .map(|p| VecDeque::from([(p.pose, p.map.clone(), None)]))
            .collect();
    }

    /// What the move did so far.
    pub(crate) fn stats(&self) -> MoveStats {
        self.stats
    }

    /// A control step of every particle.
    pub(crate) fn control(&mut self, c: ControlStep) {
        self.pending.push(c);
    }

    /// Records a scan after its map update (and any resampling, whose
    /// `ancestors` the trails follow): when every particle sampled its pose
    /// at it (`Pv = 0`), the scan joins the lag and every particle's state
    /// its trail; otherwise (a scan without features) its controls wait for
    /// the next sampled scan. A scan at which only some particles sampled
    /// (unknown association) cannot join the lag: the trails restart at
    /// the next scan where all do. Returns whether the scan was recorded.
    /// `decisions` (unknown association) are the particles' decisions at
    /// this scan, indexed as before the resampling.
    pub(crate) fn record(
        &mut self,
        z: &[Measurement],
        epoch: u32,
        ancestors: Option<&[usize]>,
        states: &[Particle<S>],
        decisions: Option<&[Arc<Decisions>]>,
    ) -> bool {
        if let Some(a) = ancestors {
            self.trails = a.iter().map(|&k| self.trails[k].clone()).collect();
        }
        let decided = |i: usize| {
            let k = ancestors.map_or(i, |a| a[i]);
            decisions.map(|d| d[k].clone())
        };
        if z.is_empty() {
            return false;
        }
        if states.iter().any(|p| p.pv != Matrix3::zeros()) {
            // some particle did not sample here (unknown association: all
            // its measurements ambiguous) while others updated their maps:
            // the trails restart at the next scan where all sample
            self.restart = true;
            return false;
        }
        if self.restart {
            self.reset(states);
            return false;
        }
        self.scans.push_back(LagScan {
            controls: std::mem::take(&mut self.pending),
            z: z.to_vec(),
            epoch,
        });
        if self.scans.len() > self.cfg.lag {
            self.scans.pop_front();
        }
        for (i, (t, p)) in self.trails.iter_mut().zip(states).enumerate() {
            t.push_back((p.pose, p.map.clone(), decided(i)));
            if t.len() > self.cfg.lag + 1 {
                t.pop_front();
            }
        }
        true
    }

    /// Runs the move on `states` (their trails end at their current
    /// states): the sweeps of [`BlockMove::apply`] on the blocks, then every
    /// particle whose block changed takes the block's poses and the maps it
    /// built. `step` keys the random streams.
    pub(crate) fn apply(
        &mut self,
        states: &mut [Particle<S>],
        model: &Model<'_>,
        seed: u64,
        step: u64,
    ) -> Result<()> {
        let n = states.len();
        let l = self.scans.len();
        if l == 0 || n < 3 {
            return Ok(());
        }
        let scans = self.scans.make_contiguous();
        let shapes = match self.cfg.prior_jitter > 0.0 {
            true => self
                .trails
                .par_iter()
                .map(|t| prior_shape(&t[0].0, scans, model))
                .collect(),
            false => Vec::new(),
        };
        let target = LagTarget {
            trails: &self.trails,
            scans,
            model,
            shapes,
        };
        let d = 3 * l;
        let mut blocks = Vec::with_capacity(n * d);
        for t in &self.trails {
            for (x, _, _) in t.iter().skip(1) {
                blocks.extend_from_slice(&[x.x, x.y, x.z]);
            }
        }
        let mut log_pi: Vec<f64> = blocks
            .par_chunks(d)
            .enumerate()
            .map(|(i, b)| target.log_target(i, b))
            .collect();
        let before = blocks.clone();
        let stats = self
            .cfg
            .apply(&target, 3, &mut blocks, &mut log_pi, seed, step)?;
        self.stats = self.stats.plus(stats);
        let trails = &mut self.trails;
        states
            .par_iter_mut()
            .zip(trails.par_iter_mut())
            .zip(blocks.par_chunks(d).zip(before.par_chunks(d)))
            .map(|((p, t), (b, old))| -> Result<()> {
                if b == old {
                    return Ok(());
                }
                let mut built = Vec::with_capacity(l);
                replay(t, scans, Block::Given(b), model, false, Some(&mut built));
                if built.len() != l {
                    return Err(Error::Degenerate {
                        step: step as usize,
                        reason: "block move: an accepted block could not be replayed".into(),
                    });
                }
                t.truncate(1);
                t.extend(built);
                let (pose, map, _) = t.back().expect("the block is not empty");
                p.pose = *pose;
                p.map = map.clone();
                Ok(())
            })
            .collect::<Result<Vec<()>>>()?;
        Ok(())
    }
}

/// The targets of every particle's block, for the kernel.
struct LagTarget<'a, S> {
    trails: &'a [VecDeque<State<S>>],
    scans: &'a [LagScan],
    model: &'a Model<'a>,
    /// Per particle, [`prior_shape`] (empty without a prior jitter).
    shapes: Vec<Vec<(Matrix3<f64>, Matrix3<f64>)>>,
}

impl<S: LandmarkStore> BlockTarget for LagTarget<'_, S> {
    fn len(&self) -> usize {
        self.trails.len()
    }
    fn dim(&self) -> usize {
        3 * self.scans.len()
    }
    fn is_angle(&self, j: usize) -> bool {
        j % 3 == 2
    }
    /// The anchor's pose: the blocks differ by their paths from their
    /// anchors.
    fn origin(&self, i: usize, j: usize) -> f64 {
        self.trails[i][0].0[j % 3]
    }
    fn log_target(&self, i: usize, block: &[f64]) -> f64 {
        replay(
            &self.trails[i],
            self.scans,
            Block::Given(block),
            self.model,
            false,
            None,
        )
        .0
    }
    /// The block redrawn from FastSLAM 2.0's proposal, scan by scan from the
    /// anchor (Beevers & Huang 2007's block proposal).
    fn has_prior_jitter(&self) -> bool {
        true
    }
    fn has_independent_proposal(&self) -> bool {
        true
    }
    fn propose_independent(
        &self,
        i: usize,
        rng: &mut crate::rng::Rng,
        out: &mut [f64],
    ) -> Option<(f64, f64)> {
        Some(replay(
            &self.trails[i],
            self.scans,
            Block::Draw(rng, out),
            self.model,
            true,
            None,
        ))
    }
    fn independent_log_density(&self, i: usize, block: &[f64]) -> f64 {
        replay(
            &self.trails[i],
            self.scans,
            Block::Given(block),
            self.model,
            true,
            None,
        )
        .1
    }
    /// `η_j = F_j η_{j−1} + C_j ξ_j` along the anchor's noise-free path
    /// ([`prior_shape`]): a draw from the linearised prior of the block.
    fn prior_jitter(&self, i: usize, rng: &mut crate::rng::Rng, out: &mut [f64]) -> bool {
        let Some(shape) = self.shapes.get(i) else {
            return false;
        };
        let mut e = Vector3::zeros();
        for ((f, c), o) in shape.iter().zip(out.chunks_exact_mut(3)) {
            let xi = Vector3::from_fn(|_, _| rng.sample::<f64, _>(StandardNormal));
            e = f * e + c * xi;
            o.copy_from_slice(e.as_slice());
        }
        true
    }
}

/// Along the noise-free path from `anchor` over `scans`: per scan, the
/// transition `F_j = Π Gv` of its controls and a Cholesky factor `C_j` of
/// their accumulated noise `P_j` (`Pv ← Gv Pv Gvᵀ + Gu Q Guᵀ` from 0, with
/// the smallest diagonal jitter of [`JITTERS`] that makes it positive
/// definite; 0 when none does). Depends on the anchor only, so a jitter
/// drawn from it keeps the proposal symmetric.
fn prior_shape(
    anchor: &Pose,
    scans: &[LagScan],
    model: &Model<'_>,
) -> Vec<(Matrix3<f64>, Matrix3<f64>)> {
    let mut x = *anchor;
    scans
        .iter()
        .map(|s| {
            let (mut f, mut p) = (Matrix3::identity(), Matrix3::zeros());
            for c in &s.controls {
                let (next, gv, gu) = model.vehicle.step(&x, c);
                f = gv * f;
                p = symmetrize3(&(gv * p * gv.transpose() + gu * model.q * gu.transpose()));
                x = next;
            }
            let scale = p.trace().max(f64::MIN_POSITIVE);
            let c = cholesky3(&p)
                .or_else(|| {
                    JITTERS
                        .iter()
                        .find_map(|j| cholesky3(&(p + Matrix3::identity() * (j * scale))))
                })
                .unwrap_or_else(Matrix3::zeros);
            (f, c)
        })
        .collect()
}

/// The block a [`replay`] evaluates, or draws from FastSLAM 2.0's proposal.
pub(crate) enum Block<'b> {
    /// Evaluate this block.
    Given(&'b [f64]),
    /// Draw each pose from the refined Gaussian of its scan, writing the
    /// block here.
    Draw(&'b mut crate::rng::Rng, &'b mut [f64]),
}

/// `(log π(block), log q(block))` from the anchor `trail[0]` over `scans`
/// (see the module docs), with `q` FastSLAM 2.0's proposal of the block
/// scan by scan (each pose from its prior refined by the scan's re-observed
/// features, [`super::fs2::refine`], with the map the block built; computed
/// only with `with_q` or [`Block::Draw`], else 0). Scan `k` replays the
/// decisions of `trail[k + 1]` when it has them (unknown association), else
/// associates by the measurements' ids. With `out`, the state after each
/// scan is pushed to it. `log π = −∞` when a covariance cannot be
/// factorised, a pose is not finite or an id or key is missing.
pub(crate) fn replay<S: LandmarkStore>(
    trail: &VecDeque<State<S>>,
    scans: &[LagScan],
    mut block: Block<'_>,
    model: &Model<'_>,
    with_q: bool,
    mut out: Option<&mut Vec<State<S>>>,
) -> (f64, f64) {
    const FAIL: (f64, f64) = (f64::NEG_INFINITY, 0.0);
    let with_q = with_q || matches!(block, Block::Draw(..));
    let anchor = &trail[0];
    let mut p = Particle::<S>::new(anchor.0);
    p.map = anchor.1.clone();
    let mut assoc = Associated::default();
    let mut landmarks = Vec::new();
    let (mut log_pi, mut log_q) = (0.0, 0.0);
    for (k, s) in scans.iter().enumerate() {
        // the motion prior N(f(x_{j−1}, u), P_j), P from 0
        let mut pv = Matrix3::zeros();
        for c in &s.controls {
            super::fs2::predict(&mut p.pose, &mut pv, model.vehicle, c, model.q);
        }
        let decided = trail.get(k + 1).and_then(|t| t.2.as_deref());
        if decided.is_none() && associate_known(&s.z, &p.map, &mut assoc).is_err() {
            return FAIL;
        }
        let matched: &[(usize, usize)] = match decided {
            Some(d) => &d.matched,
            None => &assoc.matched,
        };
        let point = pv == Matrix3::zeros();
        let scale = pv.trace();
        let Some(prior) = PoseGaussian::new(p.pose, &pv, scale) else {
            return FAIL;
        };
        let proposal = match (with_q, matched.is_empty()) {
            (false, _) => None,
            (true, true) => Some(prior),
            (true, false) => {
                if !p.matched_landmarks(matched, &mut landmarks) {
                    return FAIL;
                }
                let refined = super::fs2::refine((p.pose, pv), &s.z, matched, &landmarks, model.r);
                match refined.and_then(|(m, c)| PoseGaussian::new(m, &c, scale)) {
                    Some(g) => Some(g),
                    None => return FAIL,
                }
            }
        };
        let x = match &mut block {
            Block::Given(b) => Pose::new(b[3 * k], b[3 * k + 1], b[3 * k + 2]),
            Block::Draw(rng, b) => {
                let x = proposal.expect("a draw computes the proposal").sample(rng);
                b[3 * k..3 * k + 3].copy_from_slice(x.as_slice());
                x
            }
        };
        if !x.iter().all(|v| v.is_finite()) || (point && x != p.pose) {
            // no control since the previous scan: the pose cannot move
            return FAIL;
        }
        log_pi += prior.log_density(&x);
        if let Some(q) = proposal {
            log_q += q.log_density(&x);
        }
        p.pose = x;
        log_pi += p.log_likelihood(&s.z, matched, model.r);
        p.update_features(&s.z, matched, model.r, None);
        match decided {
            None => p.add_features(&s.z, &assoc.new, model.r, s.epoch, |j| s.z[j].id),
            Some(d) => {
                // the keys the filter gave: the next free ones from first_key
                p.next_key = d.first_key;
                p.add_features(&s.z, &d.new, model.r, s.epoch, |_| None);
                p.apply_pruning(&d.pruned);
            }
        }
        if let Some(o) = out.as_deref_mut() {
            o.push((
                p.pose,
                p.map.clone(),
                trail.get(k + 1).and_then(|t| t.2.clone()),
            ));
        }
    }
    (finite_or_neg_inf(log_pi), log_q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;
    use crate::slam::estimators::fastslam::fs2::{self, ProposalGaussians};
    use crate::slam::estimators::fastslam::gauss::pose_delta;
    use crate::slam::log::Event;
    use crate::slam::maps::map::Map;
    use crate::slam::maps::store::{Landmark, TreeStore};
    use crate::slam::simulation::sensor::{innovation, observe, observe_jacobians};
    use crate::slam::simulation::sim::{SimConfig, simulate};
    use nalgebra::Vector2;

    /// An anchor with two landmarks, the first 8 controls of a simulated
    /// log, and a scan that re-observes both landmarks and sees a new one.
    fn setup() -> (crate::slam::log::SlamLog, State<TreeStore>, LagScan) {
        let log = simulate(&Map::builtin(), &SimConfig::paper(), 3).unwrap();
        let controls: Vec<ControlStep> = log
            .events
            .iter()
            .filter_map(|e| match e {
                Event::Control { dt, u } => Some(log.vehicle.prepare(u, *dt)),
                Event::Observe { .. } => None,
            })
            .take(8)
            .collect();
        let anchor = Pose::new(1.0, -0.5, 0.2);
        let mut map = TreeStore::default();
        let lms = [
            Landmark::new(
                Vector2::new(12.0, 4.0),
                Matrix2::new(0.04, 0.01, 0.01, 0.09),
                0,
            ),
            Landmark::new(
                Vector2::new(6.0, -9.0),
                Matrix2::new(0.02, 0.0, 0.0, 0.05),
                0,
            ),
        ];
        let truth = Pose::new(1.9, -0.4, 0.23);
        let mut z = Vec::new();
        for (key, lm) in lms.iter().enumerate() {
            map.insert(key, *lm);
            let zi = observe(&truth, &(lm.mean + Vector2::new(0.1, -0.05)));
            z.push(Measurement {
                range: zi[0],
                bearing: zi[1],
                id: Some(key),
            });
        }
        let zn = observe(&truth, &Vector2::new(3.0, 8.0));
        z.push(Measurement {
            range: zn[0],
            bearing: zn[1],
            id: Some(7),
        });
        (
            log,
            (anchor, map, None),
            LagScan {
                controls,
                z,
                epoch: 4,
            },
        )
    }

    #[test]
    fn one_scan_target_over_proposal_is_fastslam2s_weight() {
        // L = 1: log π(x) − log q(x) at the pose FastSLAM 2.0 samples is the
        // weight increment its proposal step computes (fs2::propose).
        let (log, anchor, scan) = setup();
        let model = Model {
            vehicle: &*log.vehicle,
            q: &log.q,
            r: &log.r,
        };
        for seed in 0..10 {
            let mut p = Particle::<TreeStore>::new(anchor.0);
            p.map = anchor.1.clone();
            for c in &scan.controls {
                fs2::predict(&mut p.pose, &mut p.pv, model.vehicle, c, model.q);
            }
            let matched = [(0, 0), (1, 1)];
            let mut lms = Vec::new();
            assert!(p.matched_landmarks(&matched, &mut lms));
            let dlw = fs2::propose(
                &mut p.pose,
                &mut p.pv,
                &scan.z,
                &matched,
                &lms,
                model.r,
                &mut stream(seed, &[]),
                &mut ProposalGaussians::default(),
                &mut Vec::new(),
            )
            .unwrap();
            let x = [p.pose.x, p.pose.y, p.pose.z];
            let (lp, lq) = replay(
                &VecDeque::from([anchor.clone()]),
                std::slice::from_ref(&scan),
                Block::Given(&x),
                &model,
                true,
                None,
            );
            assert!(
                (lp - lq - dlw).abs() < 1e-9,
                "seed {seed}: {} vs {dlw}",
                lp - lq
            );
        }
    }

    /// `log N(d; 0, P)` by the textbook formula.
    fn log_gauss(d: &Vector3<f64>, p: &Matrix3<f64>) -> f64 {
        -0.5 * (d.transpose() * p.try_inverse().unwrap() * d)[0]
            - 0.5 * p.determinant().ln()
            - 1.5 * (2.0 * std::f64::consts::PI).ln()
    }

    #[test]
    fn two_scan_target_by_hand() {
        // log π over two scans: the motion prior by the Jacobians (textbook
        // density), and each re-observed feature's N(ν; 0, Hf Pf Hfᵀ + R)
        // with the map as the block's first pose updated it.
        let (log, anchor, scan) = setup();
        let model = Model {
            vehicle: &*log.vehicle,
            q: &log.q,
            r: &log.r,
        };
        let mut second = scan.clone();
        second.epoch = 5;
        // poses near the noise-free path, off it by a few σ
        let mut block = [0.0; 6];
        let mut x = anchor.0;
        for (k, off) in [[2e-3, -2e-4, 1e-4], [-1e-3, 1e-4, -2e-4]]
            .iter()
            .enumerate()
        {
            for c in &scan.controls {
                x = model.vehicle.step(&x, c).0;
            }
            for j in 0..3 {
                x[j] += off[j];
                block[3 * k + j] = x[j];
            }
        }
        // each scan measured from its pose (landmarks a little off their means)
        let mut scan = scan;
        let truth = [
            Vector2::new(12.1, 3.95),
            Vector2::new(5.9, -9.1),
            Vector2::new(3.0, 8.0),
        ];
        for (k, sc) in [&mut scan, &mut second].into_iter().enumerate() {
            let x = Pose::new(block[3 * k], block[3 * k + 1], block[3 * k + 2]);
            for (m, t) in sc.z.iter_mut().zip(&truth) {
                let zi = observe(&x, t);
                (m.range, m.bearing) = (zi[0] + 0.02, zi[1] - 0.003);
            }
        }
        let (lp, _) = replay(
            &VecDeque::from([anchor.clone()]),
            &[scan.clone(), second.clone()],
            Block::Given(&block),
            &model,
            false,
            None,
        );
        let mut expect = 0.0;
        let mut prev = anchor.0;
        let mut map: Vec<Landmark> = (0..2).map(|k| *anchor.1.get(k).unwrap()).collect();
        let mut new_lm: Option<Landmark> = None;
        for (k, s) in [&scan, &second].iter().enumerate() {
            let (mut m, mut p) = (prev, Matrix3::zeros());
            for c in &s.controls {
                let (next, gv, gu) = model.vehicle.step(&m, c);
                p = gv * p * gv.transpose() + gu * model.q * gu.transpose();
                m = next;
            }
            let x = Pose::new(block[3 * k], block[3 * k + 1], block[3 * k + 2]);
            expect += log_gauss(&pose_delta(&x, &m), &p);
            let mut feats: Vec<(usize, &mut Landmark)> = map.iter_mut().enumerate().collect();
            if let Some(l) = new_lm.as_mut() {
                feats.push((2, l));
            }
            for (j, lm) in feats {
                let (_, hf) = observe_jacobians(&x, &lm.mean);
                let sf = hf * lm.cov * hf.transpose() + model.r;
                let nu = innovation(&s.z[j].z(), &observe(&x, &lm.mean));
                expect += -0.5 * (nu.transpose() * sf.try_inverse().unwrap() * nu)[0]
                    - 0.5 * sf.determinant().ln()
                    - (2.0 * std::f64::consts::PI).ln();
                // EKF update with this pose
                let k_gain = lm.cov * hf.transpose() * sf.try_inverse().unwrap();
                lm.mean += k_gain * nu;
                lm.cov = (Matrix2::identity() - k_gain * hf) * lm.cov;
            }
            if new_lm.is_none() {
                new_lm = Some(super::super::feature::init_landmark(
                    &x,
                    &s.z[2].z(),
                    model.r,
                    4,
                ));
            }
            prev = x;
        }
        assert!(
            (lp - expect).abs() < 1e-10 * expect.abs().max(1.0),
            "{lp} vs {expect}"
        );
    }

    /// Under unknown association a particle's trail and its recorded
    /// decisions determine its map: replaying every particle's current
    /// block from its anchor rebuilds its current map (the same keys,
    /// counters and, to rounding, the same estimates) and pose, at every
    /// scan of a run in which the move also runs, prunes and is accepted.
    #[test]
    fn unknown_association_trails_rebuild_the_maps() {
        use crate::slam::association::Association;
        use crate::slam::config::{Algorithm, SlamConfig};
        use crate::slam::estimators::fastslam::FastSlam;
        let log = simulate(&Map::builtin(), &SimConfig::paper(), 5).unwrap();
        let cfg = SlamConfig {
            particles: 12,
            seed: 2,
            association: Association::unknown(),
            block_move: Some(BlockMove {
                lag: 3,
                independent: 0.5,
                ..BlockMove::default()
            }),
            ..SlamConfig::default()
        };
        let mut f = FastSlam::<TreeStore>::new(Algorithm::FastSlam2, &log, &cfg).unwrap();
        let (mut checked, mut pruned, mut restarts) = (0, 0, 0);
        for e in log.events.iter().take(1500) {
            f.process(e).unwrap();
            // between scans the poses move on; the trails end at the last scan
            if !matches!(e, Event::Observe { z, .. } if !z.is_empty()) {
                continue;
            }
            let lag = f.lag.as_ref().unwrap();
            let model = Model {
                vehicle: &*f.vehicle,
                q: &f.q,
                r: &f.r,
            };
            let scans: Vec<LagScan> = lag.scans.iter().cloned().collect();
            // a scan some particle did not sample restarts the trails
            if scans.is_empty() || f.set.states().iter().any(|p| p.pv != Matrix3::zeros()) {
                restarts += usize::from(lag.restart);
                continue;
            }
            for (t, p) in lag.trails.iter().zip(f.set.states()) {
                let block: Vec<f64> = t
                    .iter()
                    .skip(1)
                    .flat_map(|s| [s.0.x, s.0.y, s.0.z])
                    .collect();
                let mut built = Vec::new();
                let (lp, _) = replay(
                    t,
                    &scans,
                    Block::Given(&block),
                    &model,
                    false,
                    Some(&mut built),
                );
                assert!(lp.is_finite());
                let (pose, map, _) = built.last().unwrap();
                assert_eq!(*pose, p.pose);
                let (mut a, mut b) = (Vec::new(), Vec::new());
                map.for_each(|k, lm| a.push((k, *lm)));
                p.map.for_each(|k, lm| b.push((k, *lm)));
                assert_eq!(a.len(), b.len());
                for ((ka, la), (kb, lb)) in a.iter().zip(&b) {
                    assert_eq!(
                        (ka, la.seen, la.misses, la.born),
                        (kb, lb.seen, lb.misses, lb.born)
                    );
                    assert!((la.mean - lb.mean).norm() < 1e-9, "{la:?} {lb:?}");
                    assert!((la.cov - lb.cov).norm() < 1e-9, "{la:?} {lb:?}");
                }
                pruned += t
                    .iter()
                    .filter_map(|s| s.2.as_ref())
                    .map(|d| d.pruned.len())
                    .sum::<usize>();
                checked += 1;
            }
        }
        let stats = f.move_stats().unwrap();
        assert!(
            checked > 1000 && pruned > 0 && restarts > 0 && stats.accepted > 0,
            "{checked} {pruned} {restarts} {stats:?}"
        );
    }
}
