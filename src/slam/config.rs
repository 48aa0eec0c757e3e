//! The settings of a SLAM run: which estimator ([`Algorithm`]) and how it is
//! configured ([`SlamConfig`]). The FastSLAM engine
//! ([`crate::slam::estimators::fastslam`]) and the runner ([`crate::slam::run`]) both
//! read them; neither depends on the other for its configuration.

use super::association::Association;
use super::readings::{FitnessCovariance, OptimizerOrder, ResampleRule, ScoredEstimate, SearchBox};
use crate::error::{Error, Result};
use crate::filter::FilterSettings;
use crate::moves::BlockMove;
use crate::optim::{WeightOptimizer, WeightUpdate};
use crate::resample::ResamplerKind;
use crate::slam::estimators::fastslam::proposal::PoseProposal;
use crate::slam::maps::store::StoreKind;
use serde::{Deserialize, Serialize};

/// The SLAM estimators [`crate::slam::run::run`] knows (serde: `fastslam1`, `fastslam2`,
/// `ekf-slam`, `smoother`).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Algorithm {
    /// FastSLAM 1.0.
    #[serde(rename = "fastslam1")]
    FastSlam1,
    /// FastSLAM 2.0 (the flagship; the optimiser stage plugs in here).
    #[serde(rename = "fastslam2")]
    FastSlam2,
    /// EKF-SLAM.
    #[serde(rename = "ekf-slam")]
    EkfSlam,
    /// The full-SLAM batch smoother ([`crate::slam::estimators::smoother`]): not a
    /// filter, it uses all the data for every pose (the hindsight floor).
    #[serde(rename = "smoother")]
    Smoother,
    /// The smoother re-solved on each prefix of the data
    /// ([`crate::slam::estimators::smoother::causal`]): at every time the best estimate
    /// from the data so far (the filtering floor).
    #[serde(rename = "causal-smoother")]
    CausalSmoother,
}

impl Algorithm {
    /// All names, for error messages.
    pub const NAMES: [&'static str; 5] = [
        "fastslam1",
        "fastslam2",
        "ekf-slam",
        "smoother",
        "causal-smoother",
    ];

    /// Parses a name.
    ///
    /// ```
    /// use metapf::slam::config::Algorithm;
    /// assert_eq!(Algorithm::from_name("fastslam2")?, Algorithm::FastSlam2);
    /// assert!(Algorithm::from_name("fastslam3").unwrap_err().to_string().contains("ekf-slam"));
    /// # Ok::<(), metapf::Error>(())
    /// ```
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "fastslam1" => Ok(Self::FastSlam1),
            "fastslam2" => Ok(Self::FastSlam2),
            "ekf-slam" => Ok(Self::EkfSlam),
            "smoother" => Ok(Self::Smoother),
            "causal-smoother" => Ok(Self::CausalSmoother),
            _ => Err(Error::config(
                "algorithm",
                format!(
                    "unknown algorithm `{name}`; known: {}",
                    Self::NAMES.join(", ")
                ),
            )),
        }
    }

    /// The serde name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::FastSlam1 => "fastslam1",
            Self::FastSlam2 => "fastslam2",
            Self::EkfSlam => "ekf-slam",
            Self::Smoother => "smoother",
            Self::CausalSmoother => "causal-smoother",
        }
    }
}

/// Filter settings. Every field has a default (serde fills missing ones):
/// 100 particles, seed 0, resample below `0.75 · N`, systematic resampling,
/// known association, no optimiser, copy-on-write tree store, search box
/// ± 3σ, and the default reading of each switch of
/// [`crate::slam::readings`].
#[derive(Serialize, Deserialize, Clone, Debug)]
#[serde(default, deny_unknown_fields)]
pub struct SlamConfig {
    /// Number of particles `M` (FastSLAM).
    pub particles: usize,
    /// Seed of the filter's random streams (the data have their own).
    pub seed: u64,
    /// Resample when `N_eff < ess_threshold · M` (a fraction in [0, 1]).
    pub ess_threshold: f64,
    /// The resampling scheme.
    pub resampler: ResamplerKind,
    /// Data association.
    pub association: Association,
    /// FastSLAM's pose proposal with `fastslam2` (`proposal = { type = "..." }`,
    /// any registered [`PoseProposal`], e.g. one of your crate); unset, the
    /// algorithm's own (FastSLAM 2.0's refined Gaussian; `fastslam1` is
    /// always the motion model).
    pub proposal: Option<Box<dyn PoseProposal>>,
    /// The optimiser stage (FastSLAM 2.0): `None` is the plain filter.
    pub optimizer: Option<Box<dyn WeightOptimizer>>,
    /// Landmark storage.
    pub store: StoreKind,
    /// Half-width `k` of the optimiser's search box, "proposal mean ± k·σ"
    /// per genome dimension (eqs. 9 and 16), σ from the refined proposal
    /// covariance; default 3 ([`crate::optim::DEFAULT_BOX_SIGMAS`]).
    pub box_sigmas: f64,
    /// Reading: how the stage sets the weights after the optimiser, from
    /// the fitness at the final pose (`fitness`) or the proposal's weight
    /// kept (`keep`); unset, the optimiser's default (`fitness` after a
    /// search, `keep` after DE-MC; [`WeightUpdate::for_stage`]).
    pub weight_update: Option<WeightUpdate>,
    /// Reading: where the optimiser runs, before the map update (default)
    /// or after it (Algorithm 1's order).
    pub optimizer_order: OptimizerOrder,
    /// Reading: the covariance of the optimiser's objective, `R` as eq. 21
    /// prints it (default), `Sf`, or `Sf` plus the motion prior (MAP).
    pub fitness_covariance: FitnessCovariance,
    /// Reading: resample when `N_eff < ess_threshold · M` (default) or after
    /// every optimisation (every epoch that re-observed a landmark).
    pub resample: ResampleRule,
    /// Reading: the scored estimate, the weighted particle mean (default)
    /// or the plain mean of eq. 22.
    pub estimate: ScoredEstimate,
    /// Reading: the optimiser's search box, around each particle's proposal
    /// (default, `box_sigmas` wide) or around the whole particle cloud.
    pub search_box: SearchBox,
    /// FastSLAM 2.0's fixed-lag block move after resampling
    /// ([`crate::slam::estimators::fastslam::lag`]): `None` is no move.
    pub block_move: Option<BlockMove>,
    /// The causal smoother re-solves its prefix after every `causal_every`-th
    /// scan (≥ 1; [`crate::slam::estimators::smoother::causal::CausalOptions::every`]).
    /// Ignored by the other algorithms.
    pub causal_every: usize,
}

impl Default for SlamConfig {
    fn default() -> Self {
        Self {
            particles: 100,
            seed: 0,
            ess_threshold: 0.75,
            resampler: ResamplerKind::Systematic,
            association: Association::Known,
            proposal: None,
            optimizer: None,
            store: StoreKind::Tree,
            box_sigmas: crate::optim::DEFAULT_BOX_SIGMAS,
            weight_update: None,
            optimizer_order: OptimizerOrder::default(),
            fitness_covariance: FitnessCovariance::default(),
            resample: ResampleRule::default(),
            estimate: ScoredEstimate::default(),
            search_box: SearchBox::default(),
            causal_every: crate::slam::estimators::smoother::causal::CausalOptions::default().every,
            block_move: None,
        }
    }
}

impl SlamConfig {
    /// Checks every field (errors name it), including the optimiser's.
    ///
    /// ```
    /// use metapf::slam::config::SlamConfig;
    /// let bad = SlamConfig { particles: 0, ..SlamConfig::default() };
    /// assert!(bad.validate().unwrap_err().to_string().contains("particles"));
    /// ```
    pub fn validate(&self) -> Result<()> {
        crate::filter::settings::validate(
            self.particles,
            self.ess_threshold,
            self.box_sigmas,
            self.optimizer.as_deref(),
            self.weight_update,
        )?;
        if let Some(p) = &self.proposal {
            p.validate()?;
        }
        if let Some(m) = &self.block_move {
            m.validate()?;
        }
        if self.causal_every == 0 {
            return Err(Error::config("causal_every", "must be at least 1 scan"));
        }
        self.association.validate()
    }

    /// The settings every particle filter shares, as a [`FilterSettings`].
    pub fn filter_settings(&self) -> FilterSettings {
        FilterSettings {
            particles: self.particles,
            seed: self.seed,
            ess_threshold: self.ess_threshold,
            resampler: self.resampler,
            box_sigmas: self.box_sigmas,
            optimizer: self.optimizer.clone(),
            weight_update: self.weight_update,
        }
    }

    /// Replaces the shared settings by `settings`' (the fields of a
    /// [`FilterSettings`] are fields of this config too).
    pub fn set_filter_settings(&mut self, settings: FilterSettings) {
        let FilterSettings {
            particles,
            seed,
            ess_threshold,
            resampler,
            box_sigmas,
            optimizer,
            weight_update,
        } = settings;
        (self.particles, self.seed, self.ess_threshold) = (particles, seed, ess_threshold);
        (self.resampler, self.box_sigmas, self.optimizer) = (resampler, box_sigmas, optimizer);
        self.weight_update = weight_update;
    }
}
