//! The settings both particle filters share, the generic one
//! ([`super::FilterBuilder`]) and FastSLAM
//! ([`crate::slam::estimators::fastslam::FastSlamBuilder`], [`crate::slam::config::SlamConfig`]),
//! with their one validation.

use crate::error::{Error, Result};
use crate::optim::{WeightOptimizer, WeightUpdate};
use crate::resample::ResamplerKind;

/// What every particle filter of this crate is set up with: the particle
/// count, the seed of its random streams, when and how it resamples, and
/// the optimiser stage with its search box and its weight rule.
///
/// ```
/// use metapf::filter::FilterSettings;
/// let s = FilterSettings { particles: 0, ..FilterSettings::new(100) };
/// assert_eq!(s.validate().unwrap_err().to_string(), "invalid config `particles`: need at least 1 particle, got 0");
/// ```
#[derive(Debug, Clone)]
pub struct FilterSettings {
    /// Number of particles `M` (≥ 1).
    pub particles: usize,
    /// Seed of the filter's random streams (the data have their own).
    pub seed: u64,
    /// Resample when `N_eff < ess_threshold · M`, a fraction in [0, 1]
    /// (0: never, 1: every step).
    pub ess_threshold: f64,
    /// The resampling scheme.
    pub resampler: ResamplerKind,
    /// Half-width `k` of the optimiser's search box in standard deviations
    /// per genome dimension (eqs. 9 and 16).
    pub box_sigmas: f64,
    /// The optimiser stage; `None` is the plain filter.
    pub optimizer: Option<Box<dyn WeightOptimizer>>,
    /// How the stage sets the weights after the optimiser; `None` is the
    /// optimiser's default (`fitness` after a search, `keep` after a move
    /// that leaves the target invariant, see [`WeightUpdate::for_stage`]).
    pub weight_update: Option<WeightUpdate>,
}

impl FilterSettings {
    /// `particles` particles, seed 0, resampling below `0.75 · M`,
    /// systematic resampling, a ±3σ box
    /// ([`crate::optim::DEFAULT_BOX_SIGMAS`]), no optimiser.
    pub fn new(particles: usize) -> Self {
        Self {
            particles,
            seed: 0,
            ess_threshold: 0.75,
            resampler: ResamplerKind::Systematic,
            box_sigmas: crate::optim::DEFAULT_BOX_SIGMAS,
            optimizer: None,
            weight_update: None,
        }
    }

    /// Checks every field; each error names it.
    pub fn validate(&self) -> Result<()> {
        validate(
            self.particles,
            self.ess_threshold,
            self.box_sigmas,
            self.optimizer.as_deref(),
            self.weight_update,
        )
    }
}

/// The one validation of the shared settings, for a filter that keeps them
/// in fields of its own ([`crate::slam::config::SlamConfig`] is read from
/// config files, field by field).
pub(crate) fn validate(
    particles: usize,
    ess_threshold: f64,
    box_sigmas: f64,
    optimizer: Option<&dyn WeightOptimizer>,
    weight_update: Option<WeightUpdate>,
) -> Result<()> {
    if particles == 0 {
        return Err(Error::config(
            "particles",
            "need at least 1 particle, got 0",
        ));
    }
    if !(0.0..=1.0).contains(&ess_threshold) {
        return Err(Error::config(
            "ess_threshold",
            format!("must be a fraction of the particle count in [0, 1], got {ess_threshold}"),
        ));
    }
    crate::optim::validate_box_sigmas("box_sigmas", box_sigmas)?;
    if let Some(o) = optimizer {
        o.validate()?;
        WeightUpdate::for_stage(weight_update, o)?;
    }
    Ok(())
}
