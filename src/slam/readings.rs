//! The readings of the paper that FastSLAM itself decides (`docs/design.md`,
//! "Readings of the paper"): each a [`crate::slam::config::SlamConfig`] field
//! whose default is the reading the reproduction chose. The optimiser's own
//! readings (generations, early stop, population scope, weight rule) live in
//! its configuration, the scenario's (loops) in the simulator's.

use serde::{Deserialize, Serialize};

/// Where the optimiser stage runs within an observation epoch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OptimizerOrder {
    /// Sample the pose, optimise, then EKF-update the map with the final
    /// pose, so each map stays conditioned on its particle's final pose
    /// (the default).
    #[default]
    BeforeMapUpdate,
    /// Algorithm 1's literal order: sample the pose, update the landmarks
    /// with the sampled pose, weight, optimise against the updated map, set
    /// the weights from the optimiser, resample. The map is not updated
    /// again with the moved pose.
    AfterMapUpdate,
}

/// The covariance of the optimiser's objective `½ Σₖ νₖᵀ C⁻¹ νₖ`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FitnessCovariance {
    /// `C = R`, as eq. 21 prints it (the default).
    #[default]
    R,
    /// `C = Sf = Hf Pf Hfᵀ + R` per feature, linearised at the sampled pose
    /// with `Pf` before its update (the covariance of FastSLAM 2.0's own
    /// weight), so uncertain landmarks pull less; the objective is the full
    /// `−log Πₖ N(νₖ; 0, Sfₖ)` (normalisation included), so the `fitness`
    /// rule sets `w = w_{t−1} · p(z | g)` at the final pose `g`.
    Sf,
    /// `Sf` plus the motion prior: `−log Πₖ N(νₖ; 0, Sfₖ) − log N(g; x̂⁻,
    /// Pv⁻)` with the predicted pose Gaussian, a maximum-a-posteriori
    /// objective; the `fitness` rule then sets
    /// `w = w_{t−1} · p(z | g) · p(g | x_{t−1})`, both factors at the final
    /// pose `g` (the numerator of FastSLAM 2.0's weight; no proposal density
    /// divides it, the moved pose having no tractable proposal density).
    SfPrior,
}

/// When the particle set is resampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ResampleRule {
    /// When `N_eff < ess_threshold · N`, on epochs that re-observed a
    /// landmark (the default).
    #[default]
    Ess,
    /// On every epoch that re-observed a landmark, i.e. after every
    /// optimisation (Algorithm 1 step 21), whatever `N_eff`; for the plain
    /// filter the same epochs.
    Always,
}

/// The estimate that is scored (pose path, NEES and the map).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ScoredEstimate {
    /// The weighted particle mean (the default; the posterior mean).
    #[default]
    Weighted,
    /// The plain mean of the particles, as eq. 22 writes `x̄ = (1/M) Σ xᵢ`.
    Plain,
}

/// The optimiser's search box (eqs. 9 and 16 need one; the paper gives
/// none).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SearchBox {
    /// Each particle's proposal mean ± k·σ of its refined proposal
    /// (`k` = `SlamConfig::box_sigmas`; the default).
    #[default]
    Proposal,
    /// One box for every particle: the bounding box of the sampled poses of
    /// the whole set (headings relative to the first particle's, wrapped),
    /// at least `2 · SIGMA_FLOOR` wide; `box_sigmas` is not used.
    Cloud,
}
