//! One step report and one observer interface for both filters, the
//! generic [`crate::filter::ParticleFilter`] and
//! [`crate::slam::estimators::fastslam::FastSlam`]: each step returns a [`StepReport`],
//! and every [`Observer`] added to the filter sees it with the weighted
//! particle set, without the filter knowing what it collects (argmin's
//! observer style).

use crate::optim::OptimReport;
use crate::particles::ParticleSet;

/// What happened at one filter step (an observation of the generic filter,
/// an observation epoch of FastSLAM).
#[derive(Debug, Clone, PartialEq)]
pub struct StepReport {
    /// The step: the time index of the observation just processed
    /// (0-based); FastSLAM: the observation epoch.
    pub t: usize,
    /// Whether the step changed the weights (always for the generic
    /// filter; FastSLAM: some particle re-observed a landmark, the only
    /// epochs that weigh, optimise and may resample).
    pub reweighted: bool,
    /// ESS `1 / Σ wᵢ²` after the weight update, before any resampling (when
    /// the step did not reweigh: of the weights it left unchanged).
    pub ess: f64,
    /// Whether the step resampled.
    pub resampled: bool,
    /// Distinct ancestors after resampling (`N` when it did not resample).
    pub unique_ancestors: usize,
    /// `log Σᵢ wᵢ` of the updated weights, the previous ones normalised: the
    /// increment `log p̂(y_t | y_{0:t-1})` of the marginal-likelihood
    /// estimate when the weights are importance weights (0 for a step that
    /// did not reweigh; with an optimiser's fitness weights, the log-mean
    /// fitness).
    pub log_likelihood_increment: f64,
    /// The optimiser's report, when an optimiser ran.
    pub optimizer: Option<OptimReport>,
}

/// Watches a filter run: called after each weight update with the step's
/// report and the weighted particle set (before resampling), without the
/// filter knowing what it collects.
pub trait Observer<S>: Send {
    /// Called once per step.
    fn observe(&mut self, report: &StepReport, particles: &ParticleSet<S>);
}

impl<S, F: FnMut(&StepReport, &ParticleSet<S>) + Send> Observer<S> for F {
    fn observe(&mut self, report: &StepReport, particles: &ParticleSet<S>) {
        self(report, particles)
    }
}

/// Collects every step's report.
#[derive(Debug, Clone, Default)]
pub struct History {
    /// One entry per step.
    pub steps: Vec<StepReport>,
}

impl<S> Observer<S> for std::sync::Arc<std::sync::Mutex<History>> {
    fn observe(&mut self, report: &StepReport, _: &ParticleSet<S>) {
        if let Ok(mut h) = self.lock() {
            h.steps.push(report.clone());
        }
    }
}

/// The observers a filter holds. Cloning a filter does not clone its
/// observers (each watches the run it was added to): the clone has none.
/// Behind a mutex (only ever reached through `&mut`, so never locked) so
/// that a filter stays `Sync` with observers that are only `Send`.
pub(crate) struct Observers<S>(std::sync::Mutex<Vec<Box<dyn Observer<S>>>>);

impl<S> Default for Observers<S> {
    fn default() -> Self {
        Self(std::sync::Mutex::new(Vec::new()))
    }
}

impl<S> Clone for Observers<S> {
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl<S> std::fmt::Debug for Observers<S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} observers", self.0.lock().map_or(0, |v| v.len()))
    }
}

impl<S> Observers<S> {
    /// The observers, in the order they were added.
    pub(crate) fn list(&mut self) -> &mut Vec<Box<dyn Observer<S>>> {
        // a poisoned lock: an observer panicked; its list is still whole
        match self.0.get_mut() {
            Ok(v) => v,
            Err(p) => p.into_inner(),
        }
    }
    /// Shows `report` and `particles` to every observer.
    pub(crate) fn notify(&mut self, report: &StepReport, particles: &ParticleSet<S>) {
        for o in self.list() {
            o.observe(report, particles);
        }
    }
}
