//! The generic particle filter:
//! `propose → optimise (optional) → update → resample if ESS < threshold`.
//!
//! Weights accumulate between resamplings and are reset to uniform after
//! one. Each step returns its [`StepReport`]; [`Observer`]s see every
//! step without the filter knowing what they collect (the same report and
//! observers as FastSLAM's, see [`crate::observe`]).

mod genome;
mod lag;
mod propose;
pub(crate) mod settings;

pub use crate::observe::{History, Observer, StepReport};
pub use settings::FilterSettings;

use crate::error::{Error, Result};
use crate::model::{Bootstrap, GenomeModel, Observation, Proposal, StateModel, WholeSet};
use crate::observe::Observers;
use crate::optim::{WeightOptimizer, WeightUpdate};
use crate::particles::ParticleSet;
use crate::resample::{ResamplerKind, resample_step};
use crate::rng::{derive_key, purpose};
use genome::GenomeStage;
use propose::StepInput;

/// Builds a [`ParticleFilter`], validating every argument.
///
/// ```
/// use metapf::filter::FilterBuilder;
/// # use metapf::{model::StateModel, rng::Rng};
/// # struct M;
/// # impl StateModel for M { type State = f64; type Obs = f64;
/// #   fn initial(&self, _: &mut Rng) -> f64 { 0.0 }
/// #   fn transition(&self, _: usize, x: &f64, _: &mut Rng) -> f64 { *x }
/// #   fn log_likelihood(&self, _: usize, x: &f64, y: &f64) -> f64 { -(x - y).powi(2) } }
/// let pf = FilterBuilder::new(M).particles(100).seed(1).build().unwrap();
/// assert_eq!(pf.n(), 100);
/// assert!(FilterBuilder::new(M).particles(0).build().is_err());
/// assert!(FilterBuilder::new(M).ess_threshold(1.5).build().is_err());
/// ```
pub struct FilterBuilder<M: StateModel, P = Bootstrap> {
    model: M,
    proposal: P,
    settings: FilterSettings,
    /// How the optimiser of `settings` meets the model (set by
    /// [`FilterBuilder::optimizer`], where the model is a [`GenomeModel`]).
    stage: Option<MakeStage<M>>,
    /// The block move after resampling ([`FilterBuilder::block_move`]).
    moves: Option<lag::BlockStage<M>>,
}

/// How a builder turns its optimiser into the stage of model `M`.
type MakeStage<M> = fn(Box<dyn WeightOptimizer>) -> GenomeStage<M>;

impl<M: StateModel> FilterBuilder<M, Bootstrap> {
    /// A bootstrap filter for `model` with 1000 particles, seed 0, ESS
    /// threshold 0.75·N and systematic resampling.
    pub fn new(model: M) -> Self {
        Self {
            model,
            proposal: Bootstrap,
            settings: FilterSettings::new(1000),
            stage: None,
            moves: None,
        }
    }
}

impl<M: StateModel, P: Proposal<M>> FilterBuilder<M, P> {
    /// Number of particles (≥ 1).
    pub fn particles(mut self, n: usize) -> Self {
        self.settings.particles = n;
        self
    }
    /// Seed of the filter's random streams.
    pub fn seed(mut self, seed: u64) -> Self {
        self.settings.seed = seed;
        self
    }
    /// Resample when ESS < `fraction`·N; `fraction` in [0, 1] (0: never,
    /// 1: every step).
    pub fn ess_threshold(mut self, fraction: f64) -> Self {
        self.settings.ess_threshold = fraction;
        self
    }
    /// The resampler.
    pub fn resampler(mut self, kind: ResamplerKind) -> Self {
        self.settings.resampler = kind;
        self
    }
    /// Replaces the proposal.
    pub fn proposal<Q: Proposal<M>>(self, proposal: Q) -> FilterBuilder<M, Q> {
        FilterBuilder {
            model: self.model,
            proposal,
            settings: self.settings,
            stage: self.stage,
            moves: self.moves,
        }
    }

    /// Half-width `k` of the optimiser stage's search box: each particle's
    /// proposed genome ± `k` population standard deviations per dimension
    /// (eqs. 9 and 16); default 3 ([`crate::optim::DEFAULT_BOX_SIGMAS`]).
    pub fn box_sigmas(mut self, k: f64) -> Self {
        self.settings.box_sigmas = k;
        self
    }

    /// How the optimiser stage sets the weights
    /// ([`FilterSettings::weight_update`]); by default the optimiser's own
    /// default (`fitness` after a search, `keep` after DE-MC).
    pub fn weight_update(mut self, rule: WeightUpdate) -> Self {
        self.settings.weight_update = Some(rule);
        self
    }

    /// Validates and builds the filter ([`FilterSettings::validate`]).
    pub fn build(self) -> Result<ParticleFilter<M, P>> {
        self.settings.validate()?;
        let FilterSettings {
            particles,
            seed,
            ess_threshold,
            resampler,
            box_sigmas,
            optimizer,
            weight_update,
        } = self.settings;
        if let Some(m) = &self.moves {
            m.cfg().validate()?;
            if particles < 3 {
                return Err(Error::config(
                    "particles",
                    format!("the block move needs at least 3 particles, got {particles}"),
                ));
            }
        }
        let stage = match (optimizer, self.stage) {
            (Some(o), Some(make)) => {
                let rule = WeightUpdate::for_stage(weight_update, o.as_ref())?;
                let mut stage = make(o);
                stage.box_sigmas = box_sigmas;
                stage.rule = rule;
                Some(stage)
            }
            (None, _) => None,
            (Some(_), None) => {
                return Err(Error::config(
                    "optimizer",
                    "the model exposes no genome: an optimiser stage needs a GenomeModel",
                ));
            }
        };
        Ok(ParticleFilter {
            model: self.model,
            proposal: self.proposal,
            n: particles,
            seed,
            ess_threshold,
            resampler,
            stage,
            moves: self.moves,
            particles: None,
            t: 0,
            log_likelihood: 0.0,
            observers: Observers::default(),
            ancestors: Vec::new(),
            weights: Vec::new(),
            spare_states: Vec::new(),
            spare_log_weights: Vec::new(),
            resample_buf: Vec::new(),
        })
    }
}

impl<M: GenomeModel, P: Proposal<M>> FilterBuilder<M, P> {
    /// Adds an optimiser stage between proposal and update; the model
    /// exposes its genome through [`GenomeModel`].
    pub fn optimizer(mut self, optimizer: Box<dyn WeightOptimizer>) -> Self {
        self.settings.optimizer = Some(optimizer);
        self.stage = Some(GenomeStage::new);
        self
    }

    /// Adds the block move after resampling ([`crate::moves`]): each
    /// particle re-proposes the genomes of its last `move_.lag` states,
    /// accepted by Metropolis–Hastings on their smoothing target given the
    /// state before them, the weights kept. The model must give
    /// [`StateModel::transition_log_density`] and
    /// [`StateModel::initial_log_density`]; it has no prior covariance, so
    /// `prior_jitter` must be 0 (use `jitter`).
    ///
    /// ```
    /// use metapf::filter::FilterBuilder;
    /// use metapf::model::library::Ungm;
    /// use metapf::moves::BlockMove;
    ///
    /// let m = BlockMove { lag: 3, jitter: vec![0.5], ..BlockMove::default() };
    /// let mut pf = FilterBuilder::new(Ungm::default()).particles(200).seed(1).block_move(m).build()?;
    /// pf.run(&[0.4, 2.1, 5.0, 1.3], |x| *x)?;
    /// let s = pf.move_stats().unwrap();
    /// assert!(s.accepted > 0 && s.accepted < s.proposed);
    /// # Ok::<(), metapf::Error>(())
    /// ```
    pub fn block_move(mut self, move_: crate::moves::BlockMove) -> Self
    where
        M::Obs: Clone,
    {
        self.moves = Some(lag::BlockStage::new(
            move_,
            genome::Ops::of(),
            <M::Obs as Clone>::clone,
        ));
        self
    }

    /// Replaces every shared setting by `settings`' (particles, seed,
    /// resampling, box, optimiser): the same [`FilterSettings`] sets up
    /// FastSLAM ([`crate::slam::estimators::fastslam::FastSlamBuilder::settings`]).
    pub fn settings(mut self, settings: FilterSettings) -> Self {
        self.stage = settings.optimizer.as_ref().map(|_| GenomeStage::new as _);
        self.settings = settings;
        self
    }
}

/// A particle filter over a [`StateModel`]; see the module docs.
pub struct ParticleFilter<M: StateModel, P = Bootstrap> {
    model: M,
    proposal: P,
    n: usize,
    seed: u64,
    ess_threshold: f64,
    resampler: ResamplerKind,
    stage: Option<GenomeStage<M>>,
    moves: Option<lag::BlockStage<M>>,
    particles: Option<ParticleSet<M::State>>,
    t: usize,
    log_likelihood: f64,
    observers: Observers<M::State>,
    /// Ancestor indices of the last resampling.
    ancestors: Vec<usize>,
    /// Normalised weights of the last update.
    weights: Vec<f64>,
    /// Buffers reused across steps (see [`ParticleFilter::step`]); the
    /// spare states are the (valid) particles of two steps ago, overwritten
    /// by the next proposal.
    spare_states: Vec<M::State>,
    spare_log_weights: Vec<f64>,
    resample_buf: Vec<M::State>,
}

impl<M: StateModel, P: Proposal<M>> ParticleFilter<M, P> {
    /// Number of particles.
    pub fn n(&self) -> usize {
        self.n
    }
    /// The model.
    pub fn model(&self) -> &M {
        &self.model
    }
    /// Number of observations processed.
    pub fn steps(&self) -> usize {
        self.t
    }
    /// The particles after the last step (`None` before the first).
    pub fn particles(&self) -> Option<&ParticleSet<M::State>> {
        self.particles.as_ref()
    }
    /// `log p̂(y_{0:t})`, the running marginal-likelihood estimate.
    pub fn log_likelihood(&self) -> f64 {
        self.log_likelihood
    }
    /// What the block move did so far (`None` without one).
    pub fn move_stats(&self) -> Option<crate::moves::MoveStats> {
        self.moves.as_ref().map(|m| m.stats())
    }

    /// Adds an observer, called after every step.
    pub fn observe(&mut self, observer: Box<dyn Observer<M::State>>) {
        self.observers.list().push(observer);
    }

    /// Weighted mean of `f(x)` over the current particles; `None` before the
    /// first step. When the last step resampled these are the resampled,
    /// equally weighted particles; an [`Observer`] sees the weighted set
    /// before resampling (the lower-variance estimate).
    pub fn mean<F: Fn(&M::State) -> f64>(&self, f: F) -> Option<f64> {
        self.particles.as_ref().map(|p| p.weighted_mean(f))
    }

    /// Processes observation `y_t`. On error (a non-finite observation, all
    /// weights zero) the filter is left exactly as it was: particles,
    /// log-likelihood and step count (an optimiser's own state may have
    /// advanced if the error came after it ran).
    ///
    /// The hot path allocates nothing in steady state: the new particles are
    /// written into spare buffers that are swapped in only on success.
    pub fn step(&mut self, y: &M::Obs) -> Result<StepReport> {
        let t = self.t;
        if !y.all_finite() {
            return Err(Error::input(
                format!("observation at step {t}"),
                "contains NaN or an infinite value",
            ));
        }
        let (model, n) = (&self.model, self.n);
        // propose and weigh: log w_t = log w_{t-1} + correction + log p(y_t | x_t)
        let input = StepInput {
            model,
            proposal: &self.proposal,
            t,
            y,
            key: derive_key(self.seed, &[purpose::PROPOSE, t as u64]),
        };
        let mut states = std::mem::take(&mut self.spare_states);
        let mut lw = std::mem::take(&mut self.spare_log_weights);
        let prev = self
            .particles
            .as_ref()
            .map(|p| (p.states(), p.log_weights()));
        let set = WholeSet {
            t,
            n,
            prev,
            y,
            key: input.key,
        };
        match self.proposal.propose_set(model, set, &mut states, &mut lw) {
            Some(done) => {
                done?;
                if states.len() != n || lw.len() != n {
                    return Err(Error::input(
                        format!("the proposal at step {t}"),
                        format!(
                            "returned {} states and {} log-weights for {n} particles",
                            states.len(),
                            lw.len()
                        ),
                    ));
                }
            }
            None => match &self.particles {
                None => input.initial(n, &mut states, &mut lw),
                Some(p) => input.propose(p.states(), p.log_weights(), &mut states, &mut lw),
            },
        }
        let mut set = ParticleSet::with_log_weights(states, lw)?;
        // optimise
        let report = match &mut self.stage {
            Some(stage) => {
                let first;
                let base = match &self.particles {
                    Some(p) => p.log_weights(),
                    None => {
                        first = vec![-(n as f64).ln(); n];
                        &first
                    }
                };
                let prev = self.particles.as_ref().map(|p| p.states());
                Some(stage.run(model, t, y, &mut set, prev, base, self.seed)?)
            }
            None => None,
        };
        // update: the stored log-weights are normalised (log-sum-exp 0), so
        // log p̂(y_t | y_{0:t-1}) = log Σ_i exp(log w_t^i)
        // (a NaN, +inf or all -inf log-weight makes it non-finite and leaves
        // the weights untouched; check_weights then names the culprit)
        let (incr_ll, ess) = set.normalize_into(&mut self.weights);
        if !incr_ll.is_finite() {
            set.check_weights(t)?;
            return Err(Error::Degenerate {
                step: t,
                reason: format!("log-likelihood increment is {incr_ll}"),
            });
        }
        // resample
        let drawn = resample_step(
            ess < self.ess_threshold * n as f64,
            self.resampler,
            &self.weights,
            self.seed,
            t as u64,
            &mut self.ancestors,
        );
        let (resampled, unique) = (drawn.is_some(), drawn.unwrap_or(n));
        let diag = StepReport {
            t,
            reweighted: true,
            ess,
            resampled,
            unique_ancestors: unique,
            log_likelihood_increment: incr_ll,
            optimizer: report,
        };
        // observers see the weighted set before resampling
        self.observers.notify(&diag, &set);
        if resampled {
            set.select_reusing(&self.ancestors, &mut self.resample_buf);
        }
        if let Some(m) = &mut self.moves {
            let ancestors = resampled.then_some(&self.ancestors[..]);
            m.after_step(model, t, y, &mut set, ancestors, self.seed)?;
        }
        // commit; the previous set's buffers become the spares
        if let Some(old) = self.particles.replace(set) {
            (self.spare_states, self.spare_log_weights) = old.into_parts();
        }
        self.log_likelihood += incr_ll;
        self.t += 1;
        Ok(diag)
    }

    /// Runs over all observations, returning each step's diagnostics and
    /// the weighted mean of `f` after each update.
    pub fn run<F: Fn(&M::State) -> f64 + Send + 'static>(
        &mut self,
        ys: &[M::Obs],
        f: F,
    ) -> Result<(Vec<StepReport>, Vec<f64>)>
    where
        M::State: 'static,
    {
        let means = std::sync::Arc::new(std::sync::Mutex::new(Vec::with_capacity(ys.len())));
        let sink = means.clone();
        self.observers.list().push(Box::new(
            move |_: &StepReport, p: &ParticleSet<M::State>| {
                sink.lock()
                    .expect("observer lock")
                    .push(p.weighted_mean(&f));
            },
        ));
        let mut diags = Vec::with_capacity(ys.len());
        let mut result = Ok(());
        for y in ys {
            match self.step(y) {
                Ok(d) => diags.push(d),
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        self.observers.list().pop();
        result?;
        let means = std::mem::take(&mut *means.lock().expect("observer lock"));
        Ok((diags, means))
    }
}
