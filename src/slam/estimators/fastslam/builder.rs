//! [`FastSlamBuilder`]: builds a [`FastSlam`] the way
//! [`crate::filter::FilterBuilder`] builds the generic filter (the same
//! method names where the setting is the same), validating every setting.

use super::FastSlam;
use crate::error::Result;
use crate::filter::FilterSettings;
use crate::optim::WeightOptimizer;
use crate::resample::ResamplerKind;
use crate::slam::association::Association;
use crate::slam::config::{Algorithm, SlamConfig};
use crate::slam::log::SlamLog;
use crate::slam::maps::store::LandmarkStore;

/// Builds a [`FastSlam`] for a log, validating every setting at
/// [`FastSlamBuilder::build`]. Starts from FastSLAM 2.0 and
/// [`SlamConfig::default`].
///
/// ```
/// use metapf::optim::presets;
/// use metapf::slam::estimators::fastslam::{FastSlamBuilder, History, StepReport};
/// use metapf::slam::maps::map::Map;
/// use metapf::slam::simulation::sim::{simulate, SimConfig};
/// use metapf::slam::maps::store::TreeStore;
/// use std::sync::{Arc, Mutex};
///
/// let log = simulate(&Map::builtin(), &SimConfig::paper(), 7)?;
/// let mut f = FastSlamBuilder::new(&log)
///     .particles(10)
///     .seed(1)
///     .optimizer(presets::by_name("de-fastslam")?)
///     .build::<TreeStore>()?;
/// let history = Arc::new(Mutex::new(History::default()));
/// f.observe(Box::new(history.clone()));
/// for e in log.events.iter().take(300) {
///     f.process(e)?;
/// }
/// let steps: Vec<StepReport> = history.lock().unwrap().steps.clone();
/// assert_eq!(steps.len() as u32, f.epochs());
/// let ran = steps.iter().filter_map(|s| s.optimizer.as_ref());
/// assert!(ran.map(|o| o.evaluations).sum::<usize>() > 0);
/// assert!(FastSlamBuilder::new(&log).particles(0).build::<TreeStore>().is_err());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct FastSlamBuilder<'a> {
    log: &'a SlamLog,
    algorithm: Algorithm,
    config: SlamConfig,
}

impl<'a> FastSlamBuilder<'a> {
    /// FastSLAM 2.0 for `log` with [`SlamConfig::default`].
    pub fn new(log: &'a SlamLog) -> Self {
        Self {
            log,
            algorithm: Algorithm::FastSlam2,
            config: SlamConfig::default(),
        }
    }
    /// FastSLAM 1.0 or 2.0 (any other [`Algorithm`] fails at `build`).
    pub fn algorithm(mut self, algorithm: Algorithm) -> Self {
        self.algorithm = algorithm;
        self
    }
    /// Replaces every setting by `config`'s (the builder's other methods
    /// change single fields of it).
    pub fn config(mut self, config: SlamConfig) -> Self {
        self.config = config;
        self
    }
    /// Number of particles (≥ 1).
    pub fn particles(mut self, n: usize) -> Self {
        self.config.particles = n;
        self
    }
    /// Seed of the filter's random streams.
    pub fn seed(mut self, seed: u64) -> Self {
        self.config.seed = seed;
        self
    }
    /// Resample when ESS < `fraction`·N; `fraction` in [0, 1].
    pub fn ess_threshold(mut self, fraction: f64) -> Self {
        self.config.ess_threshold = fraction;
        self
    }
    /// The resampler.
    pub fn resampler(mut self, kind: ResamplerKind) -> Self {
        self.config.resampler = kind;
        self
    }
    /// Adds the optimiser stage (FastSLAM 2.0 only).
    pub fn optimizer(mut self, optimizer: Box<dyn WeightOptimizer>) -> Self {
        self.config.optimizer = Some(optimizer);
        self
    }
    /// Half-width `k` of the optimiser's search box in proposal standard
    /// deviations (eqs. 9 and 16); default 3.
    pub fn box_sigmas(mut self, k: f64) -> Self {
        self.config.box_sigmas = k;
        self
    }
    /// Replaces every shared setting by `settings`' (particles, seed,
    /// resampling, box, optimiser): the same [`FilterSettings`] that sets
    /// up the generic filter ([`crate::filter::FilterBuilder::settings`]).
    pub fn settings(mut self, settings: FilterSettings) -> Self {
        self.config.set_filter_settings(settings);
        self
    }
    /// Data association.
    pub fn association(mut self, association: Association) -> Self {
        self.config.association = association;
        self
    }
    /// Validates and builds the filter over landmark storage `S`.
    pub fn build<S: LandmarkStore>(self) -> Result<FastSlam<S>> {
        FastSlam::new(self.algorithm, self.log, &self.config)
    }
}
