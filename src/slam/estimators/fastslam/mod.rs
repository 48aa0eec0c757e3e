//! FastSLAM 2.0 (the flagship) and FastSLAM 1.0: one Rao-Blackwellised
//! particle filter, generic over the landmark storage and monomorphised.
//!
//! Per observation epoch:
//!
//! 1. every particle associates the measurements with its map
//!    ([`crate::slam::association`]);
//! 2. **FastSLAM 2.0** refines its predicted pose Gaussian with each
//!    re-observed feature, samples its pose from the result and multiplies its
//!    weight by `p(z | x) · prior / proposal` ([`fs2`]); an epoch with only
//!    new features just samples the pose from the predicted Gaussian.
//!    **FastSLAM 1.0** (whose pose was sampled at every control step)
//!    multiplies its weight by `p(z | x)` ([`fs1`]);
//! 3. the optional optimiser stage moves the poses (genome `[x, y, φ]`) with
//!    the eq. 21 objective and sets the weights ([`problem`]);
//! 4. every particle EKF-updates its re-observed features with its final
//!    pose and initialises its new ones ([`feature`]); unknown association
//!    prunes tentative landmarks;
//! 5. on epochs that re-observed a feature, the set is resampled when
//!    `N_eff < ess_threshold · N`.
//!
//! Weights are log-weights throughout. Particles are processed in parallel
//! with rayon, in blocks of [`estimate::BLOCK`], one pass per observation
//! epoch ([`FastSlam::process_segment`]: the controls since the last
//! observation, then steps 1–4); particle `i`'s draws at event `k` come from
//! `stream(seed, &[purpose::PROPOSE, k, i])` and resampling at event `k`
//! from `stream(seed, &[purpose::RESAMPLE, k])`, and the pose estimate is
//! summed per block and combined in block order ([`estimate::Moments`]), so
//! the result is bit-identical for any number of threads.
//!
//! ```
//! use metapf::slam::config::Algorithm;
//! use metapf::slam::estimators::fastslam::FastSlam;
//! use metapf::slam::log::Event;
//! use metapf::slam::maps::map::Map;
//! use metapf::slam::config::SlamConfig;
//! use metapf::slam::simulation::sim::{simulate, SimConfig};
//! use metapf::slam::maps::store::TreeStore;
//!
//! let log = simulate(&Map::builtin(), &SimConfig::paper(), 7)?;
//! let cfg = SlamConfig { particles: 5, ..SlamConfig::default() };
//! let mut f = FastSlam::<TreeStore>::new(Algorithm::FastSlam2, &log, &cfg)?;
//! for e in log.events.iter().take(400) {
//!     f.process(e)?;
//! }
//! let est = f.pose_estimate();
//! let fix = log.truth.iter().filter(|t| t.after_event < 400).last().unwrap();
//! assert!((est.mean.xy() - fix.xy).norm() < 2.0);
//! # Ok::<(), metapf::Error>(())
//! ```

mod builder;
pub mod estimate;
pub mod feature;
pub mod fs1;
pub mod fs2;
pub mod gauss;
pub mod lag;
pub mod particle;
pub mod problem;
pub mod proposal;

/// The reading switches (moved to [`crate::slam::readings`]).
pub use crate::slam::readings;
pub use builder::FastSlamBuilder;
pub use estimate::PoseEstimate;
pub use particle::Particle;
pub use proposal::{MotionProposal, PoseProposal, RefinedProposal};

use crate::error::{Error, Result};
use crate::num::wrap_angle;
pub use crate::observe::{History, Observer, StepReport};

use crate::observe::Observers;
use crate::optim::{OptimReport, Population, StepContext, WeightOptimizer, WeightUpdate};
use crate::par::prelude::*;
use crate::particles::ParticleSet;
use crate::resample::{ResamplerKind, resample_step};
use crate::slam::association::{
    Associated, Association, AssociationCounts, associate_known, associate_nearest,
};
use crate::slam::config::{Algorithm, SlamConfig};
use crate::slam::estimators::spd::{CHECK_EVERY, check_spd};
use crate::slam::log::{Event, Measurement, SlamLog};
use crate::slam::maps::store::{Landmark, LandmarkStore};
use crate::slam::readings::{
    FitnessCovariance, OptimizerOrder, ResampleRule, ScoredEstimate, SearchBox,
};
use crate::slam::simulation::vehicle::{ControlStep, Pose, VehicleModel};
use estimate::{BLOCK, Moments};
use fs2::ProposalGaussians;
use nalgebra::{Matrix2, Vector2};
use proposal::{ControlContext, ObservationContext, Proposed};
use std::sync::Arc;

/// Per-particle scratch of an observation epoch (buffers reused).
#[derive(Debug, Clone, Default)]
pub(crate) struct Work {
    pub(crate) assoc: Associated,
    /// What the proposal left: the weight increment, the Gaussians, the
    /// linearisations at `lin_pose` (reused by the map update when the
    /// optimiser left the pose there), whether a covariance failed.
    pub(crate) out: Proposed,
    /// The matched landmarks, before the update, for the proposal.
    pub(crate) landmarks: Vec<Landmark>,
    pub(crate) keys: Vec<(usize, bool)>,
    /// What the association of this slot's particles did over the run.
    pub(crate) counts: AssociationCounts,
}

/// What [`FastSlam::process_segment`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Segment {
    /// Events consumed: the controls up to and including the first
    /// observation, or every event when there is none.
    pub len: usize,
    /// The pose estimate after each consumed event (what
    /// [`FastSlam::pose_estimate`] gives after it).
    pub estimates: Vec<PoseEstimate>,
    /// The observation epoch's report (`None` when there was no
    /// observation).
    pub report: Option<StepReport>,
}

/// The reading switches of [`readings`], as configured.
#[derive(Debug, Clone, Copy)]
struct Readings {
    order: OptimizerOrder,
    fitness: FitnessCovariance,
    resample: ResampleRule,
    estimate: ScoredEstimate,
    search_box: SearchBox,
}

/// The constants every particle needs in one pass.
struct Ctx<'a> {
    proposal: &'a dyn PoseProposal,
    vehicle: &'a dyn VehicleModel,
    q: Matrix2<f64>,
    q_sqrt: Matrix2<f64>,
    r: Matrix2<f64>,
    association: Association,
    sensor_range: f64,
    seed: u64,
    /// The event index of the pass's first event.
    event: u64,
    epoch: u32,
}

/// The FastSLAM filter (1.0 or 2.0) over landmark storage `S`. Cloning it
/// clones every particle's map (O(1) each with a tree store).
#[derive(Debug, Clone)]
pub struct FastSlam<S: LandmarkStore> {
    algorithm: Algorithm,
    proposal: Arc<dyn PoseProposal>,
    vehicle: Arc<dyn VehicleModel>,
    q: Matrix2<f64>,
    q_sqrt: Matrix2<f64>,
    r: Matrix2<f64>,
    r_inv: Matrix2<f64>,
    seed: u64,
    ess_threshold: f64,
    resampler: ResamplerKind,
    association: Association,
    sensor_range: f64,
    optimizer: Option<Box<dyn WeightOptimizer>>,
    box_sigmas: f64,
    /// How the weights are set after the optimiser.
    weight_rule: WeightUpdate,
    /// Each particle's objective at its optimised pose.
    objectives: Vec<f64>,
    readings: Readings,
    set: ParticleSet<Particle<S>>,
    works: Vec<Work>,
    event: u64,
    epoch: u32,
    base: Vec<f64>,
    genomes: Vec<f64>,
    ancestors: Vec<usize>,
    /// Normalised weights (refreshed after every observation epoch), or
    /// `1/M` each when the scored estimate is the plain mean: the weights of
    /// every estimate.
    norm_w: Vec<f64>,
    /// Per block of particles, the moments after each control of a pass.
    moments: Vec<Moments>,
    /// Room for the particles of a resampling.
    spare: Vec<Particle<S>>,
    /// ESS of the current weights.
    ess: f64,
    observers: Observers<Particle<S>>,
    /// The fixed-lag block move, when configured.
    lag: Option<lag::Lag<S>>,
}

impl<S: LandmarkStore> FastSlam<S> {
    /// A filter for `log`'s vehicle model, `Q`, `R` and initial pose (its
    /// events are fed with [`FastSlam::process`]). Validates `cfg`; the
    /// optimiser stage needs FastSLAM 2.0 (it searches the proposal's box).
    pub fn new(algorithm: Algorithm, log: &SlamLog, cfg: &SlamConfig) -> Result<Self> {
        cfg.validate()?;
        if !matches!(algorithm, Algorithm::FastSlam1 | Algorithm::FastSlam2) {
            return Err(Error::config(
                "algorithm",
                format!(
                    "{} is not a FastSLAM (fastslam1 or fastslam2); run it with slam::run::run",
                    algorithm.name()
                ),
            ));
        }
        let proposal: Arc<dyn PoseProposal> = match (&cfg.proposal, algorithm) {
            (Some(p), Algorithm::FastSlam2) => Arc::from(p.clone()),
            (Some(_), _) => {
                return Err(Error::config(
                    "proposal",
                    "fastslam1 is FastSLAM with the motion-model proposal; a proposal of your choice runs with fastslam2",
                ));
            }
            (None, Algorithm::FastSlam1) => Arc::new(MotionProposal),
            (None, _) => Arc::new(RefinedProposal),
        };
        if cfg.optimizer.is_some() && !proposal.gaussian() {
            return Err(Error::config(
                "optimizer",
                format!(
                    "the optimiser stage searches the box of the proposal's pose Gaussian, and {} has none; use fastslam2",
                    proposal.name()
                ),
            ));
        }
        let r_inv = log
            .r
            .try_inverse()
            .filter(|_| log.r.iter().all(|v| v.is_finite()))
            .ok_or_else(|| Error::input("R (measurement noise)", "not invertible"))?;
        let sensor_range = match cfg.association {
            Association::Unknown {
                sensor_range: Some(r),
                ..
            } => r,
            _ => max_range(log),
        };
        let mut optimizer = cfg.optimizer.clone();
        let mut weight_rule = WeightUpdate::Fitness;
        if let Some(o) = &mut optimizer {
            o.reset();
            weight_rule = WeightUpdate::for_stage(cfg.weight_update, o.as_ref())?;
        }
        let n = cfg.particles;
        let mut first = Particle::<S>::new(log.initial_pose);
        // Only unknown association searches the maps by their bounds.
        first.map.keep_bounds(searched(&cfg.association));
        let set = ParticleSet::new(vec![first; n])?;
        let lag = match &cfg.block_move {
            None => None,
            Some(m) => {
                if !proposal.gaussian() {
                    return Err(Error::config(
                        "block_move",
                        format!(
                            "moves the poses a Gaussian proposal samples at each scan (fastslam2); \
                             {} has none",
                            proposal.name()
                        ),
                    ));
                }
                Some(lag::Lag::new(m.clone(), set.states())?)
            }
        };
        Ok(Self {
            algorithm,
            proposal,
            vehicle: log.vehicle.clone(),
            q: log.q,
            q_sqrt: fs1::sqrt_psd2(&log.q),
            r: log.r,
            r_inv,
            seed: cfg.seed,
            ess_threshold: cfg.ess_threshold,
            resampler: cfg.resampler,
            association: cfg.association,
            sensor_range,
            optimizer,
            box_sigmas: cfg.box_sigmas,
            weight_rule,
            objectives: Vec::new(),
            readings: Readings {
                order: cfg.optimizer_order,
                fitness: cfg.fitness_covariance,
                resample: cfg.resample,
                estimate: cfg.estimate,
                search_box: cfg.search_box,
            },
            set,
            works: vec![Work::default(); n],
            event: 0,
            epoch: 0,
            base: Vec::with_capacity(n),
            genomes: Vec::new(),
            ancestors: Vec::with_capacity(n),
            norm_w: vec![1.0 / n as f64; n],
            moments: Vec::new(),
            spare: Vec::with_capacity(n),
            ess: n as f64,
            observers: Observers::default(),
            lag,
        })
    }

    /// Gives every particle the map `map` (e.g. one built earlier); with
    /// [`crate::slam::maps::store::TreeStore`] the particles share it until they
    /// write to it. `next_key` is set past the largest key. Under unknown
    /// association a prior landmark seen fewer than `min_observations` times
    /// counts as tentative and may be pruned.
    pub fn set_prior_map(&mut self, map: &S) {
        let mut next = 0;
        map.for_each(|k, _| next = next.max(k + 1));
        let mut map = map.clone();
        map.keep_bounds(searched(&self.association));
        for p in self.set.states_mut() {
            p.map = map.clone();
            p.next_key = next;
        }
        if let Some(lag) = &mut self.lag {
            lag.reset(self.set.states());
        }
    }

    /// The particles and their log-weights.
    pub fn particles(&self) -> &ParticleSet<Particle<S>> {
        &self.set
    }

    /// Which FastSLAM this is ([`Algorithm::FastSlam1`] or
    /// [`Algorithm::FastSlam2`]).
    pub fn algorithm(&self) -> Algorithm {
        self.algorithm
    }

    /// Observation epochs processed so far.
    pub fn epochs(&self) -> u32 {
        self.epoch
    }

    /// Adds an observer, called after every observation epoch with its
    /// report and the weighted particles (before resampling).
    pub fn observe(&mut self, observer: Box<dyn Observer<Particle<S>>>) {
        self.observers.list().push(observer);
    }

    /// The ancestors drawn by the last resampling (empty before the first).
    pub fn ancestors(&self) -> &[usize] {
        &self.ancestors
    }

    /// Processes one event of the log; an observation returns its epoch's
    /// report, a control `None`.
    pub fn process(&mut self, event: &Event) -> Result<Option<StepReport>> {
        let (_, report) = self.advance(std::slice::from_ref(event), None)?;
        Ok(report)
    }

    /// Processes the events of `events` up to and including the first
    /// observation (all of them when there is none) and returns the pose
    /// estimate after each: the same filter, bit for bit, as calling
    /// [`FastSlam::process`] on each event and [`FastSlam::pose_estimate`]
    /// after it, but with one parallel pass over the particles per
    /// observation epoch instead of one per event (each block of particles
    /// sums its share of the estimates after the controls as it goes).
    ///
    /// ```
    /// use metapf::slam::config::Algorithm;
    /// use metapf::slam::estimators::fastslam::FastSlam;
    /// use metapf::slam::maps::map::Map;
    /// use metapf::slam::config::SlamConfig;
    /// use metapf::slam::simulation::sim::{simulate, SimConfig};
    /// use metapf::slam::maps::store::TreeStore;
    ///
    /// let log = simulate(&Map::builtin(), &SimConfig::paper(), 7)?;
    /// let cfg = SlamConfig { particles: 40, ..SlamConfig::default() };
    /// let (mut a, mut b) = (
    ///     FastSlam::<TreeStore>::new(Algorithm::FastSlam2, &log, &cfg)?,
    ///     FastSlam::<TreeStore>::new(Algorithm::FastSlam2, &log, &cfg)?,
    /// );
    /// let seg = a.process_segment(&log.events)?;
    /// assert!(seg.report.unwrap().t == 0 && seg.estimates.len() == seg.len);
    /// for (e, est) in log.events[..seg.len].iter().zip(&seg.estimates) {
    ///     b.process(e)?;
    ///     assert_eq!(b.pose_estimate(), *est);
    /// }
    /// # Ok::<(), metapf::Error>(())
    /// ```
    pub fn process_segment(&mut self, events: &[Event]) -> Result<Segment> {
        let mut estimates = Vec::new();
        let (len, report) = self.advance(events, Some(&mut estimates))?;
        if report.is_some() {
            estimates.push(self.pose_estimate());
        }
        Ok(Segment {
            len,
            estimates,
            report,
        })
    }

    /// Processes `events` up to and including the first observation in one
    /// parallel pass over blocks of particles (two around an optimiser
    /// stage): each particle applies the controls, then associates,
    /// proposes and (without an optimiser) updates its map. With `record`,
    /// each block sums the [`estimate::Moments`] of its particles after each
    /// control, and the estimates after the controls go to `record` before
    /// the observation changes the weights. Returns the number of events
    /// consumed and the observation's report.
    fn advance(
        &mut self,
        events: &[Event],
        record: Option<&mut Vec<PoseEstimate>>,
    ) -> Result<(usize, Option<StepReport>)> {
        let obs = events
            .iter()
            .position(|e| matches!(e, Event::Observe { .. }));
        let (controls, z) = match obs {
            Some(j) => match &events[j] {
                Event::Observe { z } => (&events[..j], Some(&z[..])),
                Event::Control { .. } => unreachable!("position found an observation"),
            },
            None => (events, None),
        };
        let obs_event = self.event + controls.len() as u64;
        if let (Some(z), Association::Known) = (z, self.association)
            && let Some(j) = z.iter().position(|m| m.id.is_none())
        {
            return Err(Error::input(
                format!("measurement {j} at event {obs_event}"),
                "known data association needs a landmark id on every measurement; use unknown association",
            ));
        }
        let vehicle = self.vehicle.clone();
        let proposal = self.proposal.clone();
        if let Some(lag) = &mut self.lag {
            for e in controls {
                if let Event::Control { dt, u } = e {
                    lag.control(vehicle.prepare(u, *dt));
                }
            }
        }
        let ctx = Ctx {
            proposal: &*proposal,
            vehicle: &*vehicle,
            q: self.q,
            q_sqrt: self.q_sqrt,
            r: self.r,
            association: self.association,
            sensor_range: self.sensor_range,
            seed: self.seed,
            event: self.event,
            epoch: self.epoch,
        };
        // Without an optimiser, or with the optimiser after the map update,
        // the map update needs nothing from the other particles: it joins
        // the same pass.
        let fused = z.is_some()
            && (self.optimizer.is_none() || self.readings.order == OptimizerOrder::AfterMapUpdate);
        let recorded = if record.is_some() { controls.len() } else { 0 };
        let weights = &self.norm_w;
        for_each_block(
            self.set.states_mut(),
            &mut self.works,
            &mut self.moments,
            recorded,
            |first, ps, ws, acc| {
                // Control by control over the block (each particle's own
                // sequence of operations whatever the order), then the
                // observation particle by particle.
                for (k, e) in controls.iter().enumerate() {
                    if let Event::Control { dt, u } = e {
                        let mut a = Moments::default();
                        let recorded = k < acc.len();
                        let c = ctx.vehicle.prepare(u, *dt);
                        for (j, p) in ps.iter_mut().enumerate() {
                            let i = first + j;
                            ctx.predict(i, p, &c, ctx.event + k as u64);
                            if recorded {
                                a.add(&p.pose, &p.pv, weights[i]);
                            }
                        }
                        if recorded {
                            acc[k] = a;
                        }
                    }
                }
                if let Some(z) = z {
                    for (j, (p, w)) in ps.iter_mut().zip(ws.iter_mut()).enumerate() {
                        ctx.propose(first + j, p, w, z, obs_event);
                        if fused && !w.out.failed {
                            ctx.update_map(p, w, z);
                        }
                    }
                }
            },
        );
        if let Some(out) = record {
            let stride = recorded.max(1);
            out.extend(
                (0..recorded).map(|k| {
                    Moments::combine(self.moments.iter().skip(k).step_by(stride).copied())
                }),
            );
        }
        self.event = obs_event;
        let Some(z) = z else {
            return Ok((events.len(), None));
        };
        let report = self.observe_epoch(&ctx, z, fused)?;
        self.event += 1;
        if self.epoch.is_multiple_of(CHECK_EVERY) {
            self.check_covariances()?;
        }
        Ok((controls.len() + 1, Some(report)))
    }

    /// Steps 2 (weights) to 5 of an observation epoch whose proposal (and,
    /// when `fused`, map update) the particles have done.
    fn observe_epoch(&mut self, ctx: &Ctx, z: &[Measurement], fused: bool) -> Result<StepReport> {
        let epoch = self.epoch;
        self.epoch += 1;
        if let Some(i) = self.works.iter().position(|w| w.out.failed) {
            return Err(Error::Degenerate {
                step: self.event as usize,
                reason: format!("particle {i}: a pose or innovation covariance is not finite"),
            });
        }
        let reobserved = self.works.iter().any(|w| !w.assoc.matched.is_empty());
        self.base.clear();
        self.base.extend_from_slice(self.set.log_weights());
        for (lw, w) in self.set.log_weights_mut().iter_mut().zip(&self.works) {
            *lw += w.out.log_weight;
        }

        // 3: the optimiser stage.
        let optimizer = match reobserved && self.optimizer.is_some() {
            true => Some(self.optimise(z, epoch)?),
            false => None,
        };

        // 4: map update, new landmarks, pruning.
        if !fused {
            for_each_block(
                self.set.states_mut(),
                &mut self.works,
                &mut self.moments,
                0,
                |_, ps, ws, _| {
                    for (p, w) in ps.iter_mut().zip(ws.iter_mut()) {
                        ctx.update_map(p, w, z);
                    }
                },
            );
        }
        self.set.check_weights(self.event as usize)?;

        // 5: resample.
        let n = self.set.len();
        let mut report = StepReport {
            t: epoch as usize,
            reweighted: reobserved,
            ess: self.ess,
            resampled: false,
            unique_ancestors: n,
            log_likelihood_increment: 0.0,
            optimizer,
        };
        if reobserved {
            report.log_likelihood_increment = self.set.normalize();
            self.set.normalized_weights_into(&mut self.norm_w);
            // N_eff = 1 / Σ wᵢ² of the normalised weights.
            report.ess = 1.0 / self.norm_w.iter().map(|w| w * w).sum::<f64>();
            let rule = report.ess < self.ess_threshold * n as f64
                || self.readings.resample == ResampleRule::Always;
            let drawn = resample_step(
                rule,
                self.resampler,
                &self.norm_w,
                self.seed,
                self.event,
                &mut self.ancestors,
            );
            if let Some(unique) = drawn {
                report.resampled = true;
                report.unique_ancestors = unique;
            }
        }
        // the block move replays each particle's decisions (unknown association)
        let decisions = match (&self.lag, self.association) {
            (Some(_), Association::Unknown { .. }) => Some(
                self.works
                    .iter()
                    .zip(self.set.states())
                    .map(|(w, p)| Arc::new(lag::Decisions::after(&w.assoc, &w.keys, p.next_key)))
                    .collect::<Vec<_>>(),
            ),
            _ => None,
        };
        // observers see the weighted set before resampling
        self.observers.notify(&report, &self.set);
        if report.resampled {
            self.set.select_reusing(&self.ancestors, &mut self.spare);
            self.norm_w.fill(1.0 / n as f64);
        }
        // the block move: after resampling, keeping the weights
        if let Some(lag) = &mut self.lag {
            let ancestors = report.resampled.then_some(&self.ancestors[..]);
            if lag.record(z, epoch, ancestors, self.set.states(), decisions.as_deref())
                && reobserved
            {
                let model = lag::Model {
                    vehicle: &*self.vehicle,
                    q: &self.q,
                    r: &self.r,
                };
                lag.apply(self.set.states_mut(), &model, self.seed, epoch as u64)?;
            }
        }
        if reobserved && self.readings.estimate == ScoredEstimate::Plain {
            self.norm_w.fill(1.0 / n as f64);
        }
        self.ess = if report.resampled {
            n as f64
        } else {
            report.ess
        };
        Ok(report)
    }

    fn optimise(&mut self, z: &[Measurement], epoch: u32) -> Result<OptimReport> {
        let Some(opt) = self.optimizer.as_mut() else {
            return Ok(OptimReport::default());
        };
        self.genomes.clear();
        for p in self.set.states() {
            self.genomes
                .extend_from_slice(&[p.pose.x, p.pose.y, p.pose.z]);
        }
        let (states, lw) = self.set.parts_mut();
        let report = {
            let problem = problem::PoseProblem::new(
                states,
                &self.works,
                z,
                &self.r_inv,
                self.box_sigmas,
                self.readings.search_box,
                self.readings.fitness,
            );
            self.objectives.clear();
            self.objectives.resize(states.len(), f64::NAN);
            let pop = Population {
                genomes: &mut self.genomes,
                objectives: &mut self.objectives,
            };
            opt.optimize(
                &problem,
                pop,
                StepContext {
                    seed: self.seed,
                    step: epoch as u64,
                },
            )?
        };
        self.weight_rule.apply(lw, &self.base, &self.objectives)?;
        for (p, g) in states.iter_mut().zip(self.genomes.chunks_exact(3)) {
            p.pose = nalgebra::Vector3::new(g[0], g[1], wrap_angle(g[2]));
        }
        Ok(report)
    }

    /// What the block move did so far (`None` without one).
    pub fn move_stats(&self) -> Option<crate::moves::MoveStats> {
        self.lag.as_ref().map(|l| l.stats())
    }

    /// What the data association did so far, as the mean per particle of
    /// the sums over the particles' scans.
    pub fn association_counts(&self) -> AssociationCounts {
        self.works
            .iter()
            .fold(AssociationCounts::default(), |a, w| a.plus(&w.counts))
            .per_particle(self.works.len())
    }

    /// The weighted particle mean pose (circular mean heading) and the
    /// mixture covariance (see [`estimate::pose_estimate`]).
    pub fn pose_estimate(&self) -> PoseEstimate {
        estimate::pose_estimate(self.set.states(), &self.norm_w)
    }

    /// The mean of [`FastSlam::pose_estimate`].
    pub fn pose_mean(&self) -> Pose {
        estimate::pose_mean(self.set.states(), &self.norm_w)
    }

    /// `sqrt(trace)` of the weighted covariance of the particle positions.
    pub fn pose_spread(&self) -> f64 {
        estimate::pose_spread(self.set.states(), &self.norm_w)
    }

    /// Checks that every landmark covariance of every particle is still
    /// symmetric positive definite ([`crate::slam::estimators::spd`]); done every
    /// [`CHECK_EVERY`] observation epochs by the filter itself, and at the
    /// end of a run by [`crate::slam::run::run`]. The error names the event,
    /// particle and landmark.
    pub fn check_covariances(&self) -> Result<()> {
        for (i, p) in self.set.states().iter().enumerate() {
            let mut bad = None;
            p.map.for_each(|key, lm| {
                if bad.is_none()
                    && let Err(e) = check_spd(&lm.cov)
                {
                    bad = Some(format!(
                        "particle {i}, landmark {key}: covariance {:?}: {e}",
                        lm.cov
                    ));
                }
            });
            if let Some(reason) = bad {
                return Err(Error::Degenerate {
                    step: self.event.saturating_sub(1) as usize,
                    reason,
                });
            }
        }
        Ok(())
    }

    /// The map estimate as `(key, mean)` pairs in key order: under known
    /// association the weighted mean over the particles that hold each
    /// landmark; under unknown association (keys are per particle) the map
    /// of the highest-weight particle (lowest index on ties).
    pub fn map_estimate(&self) -> Vec<(usize, Vector2<f64>)> {
        match self.association {
            Association::Known => match self.readings.estimate {
                ScoredEstimate::Weighted => {
                    estimate::weighted_map(&self.set, &self.set.normalized_weights())
                }
                ScoredEstimate::Plain => estimate::weighted_map(&self.set, &self.norm_w),
            },
            Association::Unknown { .. } => estimate::best_particle_map(&self.set),
        }
    }
}

impl Ctx<'_> {
    /// The control step `c` (event `event`) for particle `i`.
    fn predict<S: LandmarkStore>(
        &self,
        i: usize,
        p: &mut Particle<S>,
        c: &ControlStep,
        event: u64,
    ) {
        let step = ControlContext {
            vehicle: self.vehicle,
            control: c,
            q: &self.q,
            q_sqrt: &self.q_sqrt,
            seed: self.seed,
            event,
            particle: i,
        };
        self.proposal.predict(&mut p.pose, &mut p.pv, &step);
    }

    /// Steps 1–2 for particle `i` at observation event `event`.
    fn propose<S: LandmarkStore>(
        &self,
        i: usize,
        p: &mut Particle<S>,
        w: &mut Work,
        z: &[Measurement],
        event: u64,
    ) {
        w.out.log_weight = 0.0;
        w.out.failed = false;
        w.out.lin.clear();
        w.out.gaussians = ProposalGaussians {
            prior: (p.pose, p.pv),
            proposal: (p.pose, p.pv),
        };
        match self.association {
            Association::Known => {
                // ids were checked by the caller
                let _ = associate_known(z, &p.map, &mut w.assoc);
            }
            Association::Unknown {
                gate, new_landmark, ..
            } => associate_nearest(
                z,
                &p.map,
                &p.pose,
                &p.pv,
                &self.r,
                gate,
                new_landmark,
                &mut w.assoc,
            ),
        }
        p.matched_landmarks(&w.assoc.matched, &mut w.landmarks);
        let obs = ObservationContext {
            z,
            matched: &w.assoc.matched,
            landmarks: &w.landmarks,
            new_features: w.assoc.new.len(),
            r: &self.r,
            seed: self.seed,
            event,
            particle: i,
        };
        self.proposal
            .observe(&mut p.pose, &mut p.pv, &obs, &mut w.out);
    }

    /// Step 4 for one particle.
    fn update_map<S: LandmarkStore>(&self, p: &mut Particle<S>, w: &mut Work, z: &[Measurement]) {
        let reuse = p.pose == w.out.lin_pose
            && w.out.lin.len() == w.assoc.matched.len()
            && w.assoc.distinct_keys();
        p.update_features(
            z,
            &w.assoc.matched,
            &self.r,
            reuse.then_some(&w.out.lin[..]),
        );
        let known = matches!(self.association, Association::Known);
        p.add_features(z, &w.assoc.new, &self.r, self.epoch, |j| {
            if known { z[j].id } else { None }
        });
        let mut pruned = 0;
        if let Association::Unknown {
            min_observations,
            prune_after,
            max_misses,
            ..
        } = self.association
        {
            pruned = p.prune(
                &w.assoc.matched,
                self.epoch,
                self.sensor_range,
                min_observations,
                prune_after,
                max_misses,
                &mut w.keys,
            );
        }
        w.counts
            .add_scan(z.len(), w.assoc.matched.len(), w.assoc.new.len(), pruned);
    }
}

/// Runs `f(first, particles, works, moments)` for every block of
/// [`estimate::BLOCK`] particles (`first` the index of its first particle),
/// giving each block `per_block` entries of `moments` (resized to fit):
/// in rayon tasks, or in a plain loop with one block or one thread. Each call
/// touches only its own block, with its particles' own random streams, so
/// both paths give bit-identical results.
fn for_each_block<S, F>(
    states: &mut [Particle<S>],
    works: &mut [Work],
    moments: &mut Vec<Moments>,
    per_block: usize,
    f: F,
) where
    S: LandmarkStore,
    F: Fn(usize, &mut [Particle<S>], &mut [Work], &mut [Moments]) + Send + Sync,
{
    let stride = per_block.max(1);
    moments.resize(states.len().div_ceil(BLOCK) * stride, Moments::default());
    if states.len() <= BLOCK || crate::par::current_num_threads() == 1 {
        let blocks = states
            .chunks_mut(BLOCK)
            .zip(works.chunks_mut(BLOCK))
            .zip(moments.chunks_mut(stride));
        for (b, ((ps, ws), acc)) in blocks.enumerate() {
            f(b * BLOCK, ps, ws, &mut acc[..per_block]);
        }
    } else {
        states
            .par_chunks_mut(BLOCK)
            .zip(works.par_chunks_mut(BLOCK))
            .zip(moments.par_chunks_mut(stride))
            .enumerate()
            .for_each(|(b, ((ps, ws), acc))| f(b * BLOCK, ps, ws, &mut acc[..per_block]));
    }
}

/// Whether the association searches the maps by their bounds
/// ([`LandmarkStore::keep_bounds`]).
fn searched(a: &Association) -> bool {
    matches!(a, Association::Unknown { .. })
}

/// The largest range measured in `log` (`+∞` when it has no measurement).
fn max_range(log: &SlamLog) -> f64 {
    let m = log
        .events
        .iter()
        .filter_map(|e| match e {
            Event::Observe { z } => z.iter().map(|m| m.range).reduce(f64::max),
            Event::Control { .. } => None,
        })
        .fold(f64::NEG_INFINITY, f64::max);
    if m.is_finite() && m > 0.0 {
        m
    } else {
        f64::INFINITY
    }
}
