//! How a FastSLAM particle's pose is proposed: the [`PoseProposal`] trait,
//! and FastSLAM 1.0 ([`MotionProposal`]) and 2.0 ([`RefinedProposal`]) as
//! its two built-in implementations. The filter around them (association,
//! map update, weights, the optimiser stage, resampling) is the same for
//! every proposal.
//!
//! A proposal moves one particle's pose at each control step
//! ([`PoseProposal::predict`]) and at each observation
//! ([`PoseProposal::observe`]), where it returns the log-weight increment
//! `log p(z | x) + log p(x | x_{t−1}, u) − log q(x)` and leaves the
//! linearisations of the re-observed features at the final pose for the map
//! update. It sees plain data (pose, pose covariance, the matched landmarks
//! as they were before the update), never the particle's map type, so a
//! proposal is written once for every landmark store, in a user's crate as
//! here: an implementation is `Clone`, serde-able and registered with
//! `#[typetag::serde(name = "...")]`, and a config selects it with
//! `proposal = { type = "..." }` in its `[slam]` table.
//!
//! Random numbers: particle `i`'s draws at event `k` come from
//! [`ControlContext::rng`] / [`ObservationContext::rng`],
//! `stream(seed, [PROPOSE, k, i])`, so results do not depend on the thread
//! count and every proposal of a run shares the particle's stream.

use super::feature::{Linearised, log_likelihood_keep};
use super::fs1;
use super::fs2::{self, ProposalGaussians};
use crate::error::Result;
use crate::rng::{Rng, purpose, stream};
use crate::slam::log::Measurement;
use crate::slam::maps::store::Landmark;
use crate::slam::simulation::vehicle::{ControlStep, Pose, VehicleModel};
use nalgebra::{Matrix2, Matrix3};
use serde::{Deserialize, Serialize};

/// One particle's control step, as a proposal sees it.
#[derive(Debug, Clone, Copy)]
pub struct ControlContext<'a> {
    /// The motion model.
    pub vehicle: &'a dyn VehicleModel,
    /// The control, prepared by [`VehicleModel::prepare`].
    pub control: &'a ControlStep,
    /// The control noise covariance `Q` (speed, steering).
    pub q: &'a Matrix2<f64>,
    /// A lower-triangular square root of `Q`.
    pub q_sqrt: &'a Matrix2<f64>,
    /// The filter's seed.
    pub seed: u64,
    /// The event's index in the log.
    pub event: u64,
    /// The particle's index.
    pub particle: usize,
}

impl ControlContext<'_> {
    /// The particle's random stream at this event.
    pub fn rng(&self) -> Rng {
        stream(
            self.seed,
            &[purpose::PROPOSE, self.event, self.particle as u64],
        )
    }
}

/// One particle's observation, as a proposal sees it (a test of a proposal
/// builds one from its fields).
#[derive(Debug, Clone, Copy)]
pub struct ObservationContext<'a> {
    /// The scan's measurements.
    pub z: &'a [Measurement],
    /// The re-observed features: `(measurement index, landmark key)`.
    pub matched: &'a [(usize, usize)],
    /// The matched landmarks in the order of `matched`, before this scan's
    /// update (shorter than `matched` when a key was missing from the map).
    pub landmarks: &'a [Landmark],
    /// How many measurements start new landmarks.
    pub new_features: usize,
    /// The measurement noise covariance `R` (range, bearing).
    pub r: &'a Matrix2<f64>,
    /// The filter's seed.
    pub seed: u64,
    /// The event's index in the log.
    pub event: u64,
    /// The particle's index.
    pub particle: usize,
}

impl ObservationContext<'_> {
    /// The particle's random stream at this event.
    pub fn rng(&self) -> Rng {
        stream(
            self.seed,
            &[purpose::PROPOSE, self.event, self.particle as u64],
        )
    }

    /// A scan without re-observed features, as FastSLAM 2.0 treats it:
    /// nothing seen leaves the pose Gaussian to accumulate; only new
    /// features draw the pose from the predicted Gaussian (`Pv ← 0`, no
    /// weight change; [`fs2::sample_predicted`]). True when the scan had no
    /// re-observed feature and is done.
    pub fn without_matches(
        &self,
        pose: &mut Pose,
        pv: &mut Matrix3<f64>,
        out: &mut Proposed,
    ) -> bool {
        if !self.matched.is_empty() {
            return false;
        }
        if self.new_features > 0 {
            out.failed = fs2::sample_predicted(pose, pv, &mut self.rng()).is_none();
        }
        true
    }

    /// Draws the pose from the proposal Gaussian `proposal` and weighs it as
    /// FastSLAM 2.0 does ([`fs2::draw`]: likelihood × predicted density /
    /// proposal density at the draw), filling `out`; a proposal that
    /// computes its own Gaussian ends its [`PoseProposal::observe`] here.
    pub fn draw(
        &self,
        pose: &mut Pose,
        pv: &mut Matrix3<f64>,
        proposal: (Pose, Matrix3<f64>),
        out: &mut Proposed,
    ) {
        let (z, matched, landmarks, r) = (self.z, self.matched, self.landmarks, self.r);
        let (gaussians, lin) = (&mut out.gaussians, &mut out.lin);
        match fs2::draw(
            pose,
            pv,
            proposal,
            z,
            matched,
            landmarks,
            r,
            &mut self.rng(),
            gaussians,
            lin,
        ) {
            Some(dlw) => out.log_weight = dlw,
            None => out.failed = true,
        }
        out.lin_pose = *pose;
    }

    /// `Σ log N(νₖ; 0, Sfₖ)` of the re-observed features at `pose`, the
    /// linearisations kept in `lin` ([`log_likelihood_keep`]).
    pub fn log_likelihood(&self, pose: &Pose, lin: &mut Vec<Linearised>) -> f64 {
        log_likelihood_keep(pose, self.z, self.matched, self.landmarks, self.r, lin)
    }
}

/// What an observation step leaves (the filter resets it before each call:
/// weight 0, both Gaussians the predicted `(pose, pv)`, no linearisation).
#[derive(Debug, Clone, Default)]
pub struct Proposed {
    /// The log-weight increment of this scan.
    pub log_weight: f64,
    /// The predicted and the proposal pose Gaussians: the optimiser stage's
    /// box and prior (a proposal with [`PoseProposal::gaussian`]).
    pub gaussians: ProposalGaussians,
    /// Linearisations of the re-observed features at `lin_pose`, in the
    /// order of `matched` (the map update reuses them when the pose is still
    /// there); empty if none.
    pub lin: Vec<Linearised>,
    /// The pose `lin` was computed at.
    pub lin_pose: Pose,
    /// A covariance was not usable (the filter reports it as degenerate).
    pub failed: bool,
}

/// A FastSLAM pose proposal: how one particle's pose moves at a control
/// step and at an observation, and the weight that makes the particle set
/// properly weighted. See the [module docs](self).
#[typetag::serde(tag = "type")]
pub trait PoseProposal: dyn_clone::DynClone + Send + Sync + std::fmt::Debug {
    /// A short display name.
    fn name(&self) -> String;
    /// Checks the configuration; every error names its field.
    fn validate(&self) -> Result<()> {
        Ok(())
    }
    /// Whether the pose carries the Gaussian `(pose, pv)` between
    /// observations and [`PoseProposal::observe`] leaves the predicted and
    /// proposal Gaussians in [`Proposed::gaussians`] (FastSLAM 2.0): only
    /// then has the optimiser stage a box to search.
    fn gaussian(&self) -> bool;
    /// One control step of one particle.
    fn predict(&self, pose: &mut Pose, pv: &mut Matrix3<f64>, step: &ControlContext<'_>);
    /// One observation of one particle: moves `(pose, pv)` and fills `out`.
    fn observe(
        &self,
        pose: &mut Pose,
        pv: &mut Matrix3<f64>,
        obs: &ObservationContext<'_>,
        out: &mut Proposed,
    );
}

dyn_clone::clone_trait_object!(PoseProposal);

/// FastSLAM 1.0 (Montemerlo et al. 2002): the pose is sampled from the
/// motion model at every control ([`fs1::predict`]); an observation leaves
/// it and weighs it by the feature likelihood. Type tag `motion`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MotionProposal;

#[typetag::serde(name = "motion")]
impl PoseProposal for MotionProposal {
    fn name(&self) -> String {
        "FastSLAM 1.0 (motion model)".into()
    }
    fn gaussian(&self) -> bool {
        false
    }
    #[inline]
    fn predict(&self, pose: &mut Pose, _: &mut Matrix3<f64>, step: &ControlContext<'_>) {
        let mut rng = step.rng();
        let c = step.control;
        fs1::predict(pose, step.vehicle, &c.u, c.dt, step.q_sqrt, &mut rng)
    }
    fn observe(
        &self,
        pose: &mut Pose,
        _: &mut Matrix3<f64>,
        obs: &ObservationContext<'_>,
        out: &mut Proposed,
    ) {
        if !obs.matched.is_empty() {
            out.log_weight = obs.log_likelihood(pose, &mut out.lin);
            out.lin_pose = *pose;
        }
    }
}

/// FastSLAM 2.0 (Montemerlo et al. 2003), paper eqs. 6–7: the predicted
/// pose Gaussian is refined with each re-observed feature and the pose is
/// sampled from the result ([`fs2::refine`], [`ObservationContext::draw`]); a scan with only new
/// features samples from the predicted Gaussian. Type tag `refined`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RefinedProposal;

#[typetag::serde(name = "refined")]
impl PoseProposal for RefinedProposal {
    fn name(&self) -> String {
        "FastSLAM 2.0 (refined Gaussian)".into()
    }
    fn gaussian(&self) -> bool {
        true
    }
    #[inline]
    fn predict(&self, pose: &mut Pose, pv: &mut Matrix3<f64>, step: &ControlContext<'_>) {
        fs2::predict(pose, pv, step.vehicle, step.control, step.q)
    }
    fn observe(
        &self,
        pose: &mut Pose,
        pv: &mut Matrix3<f64>,
        obs: &ObservationContext<'_>,
        out: &mut Proposed,
    ) {
        if obs.without_matches(pose, pv, out) {
            return;
        }
        match fs2::refine((*pose, *pv), obs.z, obs.matched, obs.landmarks, obs.r) {
            Some(refined) => obs.draw(pose, pv, refined, out),
            None => {
                out.failed = true;
                out.lin_pose = *pose;
            }
        }
    }
}
