use super::StateModel;
use crate::rng::Rng;

/// How a particle moves from `x_{t-1}` to `x_t`.
///
/// `propose` returns the new state and the log-weight correction
/// `log p(x_t | x_{t-1}) - log q(x_t | x_{t-1}, y_t)`; the filter adds
/// `log p(y_t | x_t)` itself. For the bootstrap proposal the correction is 0.
pub trait Proposal<M: StateModel>: Sync {
    /// Draws `x_0` (default: the model's initial distribution, correction 0).
    fn initial(&self, model: &M, _y: &M::Obs, rng: &mut Rng) -> (M::State, f64) {
        (model.initial(rng), 0.0)
    }

    /// Draws `x_t` and returns it with its log-weight correction.
    fn propose(
        &self,
        model: &M,
        t: usize,
        prev: &M::State,
        y: &M::Obs,
        rng: &mut Rng,
    ) -> (M::State, f64);

    /// Draws and weighs the whole particle set in one call, for a proposal
    /// backed by a vectorised model (e.g. numpy arrays behind a Python
    /// model): `Some(result)` replaces the per-particle calls of
    /// [`Proposal::initial`] and [`Proposal::propose`] for this step. The
    /// proposal fills `states` and `lw` with `set.n` particles and their
    /// log-weights `prev_lw_i + correction + log p(y_t | x_t^i)` (at the
    /// first step `-ln N + …`), drawing only from `set.key`, so that the
    /// step depends on the seed alone. An error leaves the filter as it was
    /// before the step. `None` (the default): the filter calls the
    /// per-particle methods, in parallel.
    fn propose_set(
        &self,
        _model: &M,
        _set: WholeSet<'_, M>,
        _states: &mut Vec<M::State>,
        _lw: &mut Vec<f64>,
    ) -> Option<crate::Result<()>> {
        None
    }
}

/// What [`Proposal::propose_set`] sees of one step.
#[derive(Debug)]
pub struct WholeSet<'a, M: StateModel> {
    /// The step (`0`: draw `x_0`).
    pub t: usize,
    /// Particles.
    pub n: usize,
    /// The previous states and their (normalised) log-weights; `None` at
    /// the first step.
    pub prev: Option<(&'a [M::State], &'a [f64])>,
    /// The observation `y_t`.
    pub y: &'a M::Obs,
    /// The step's key, `derive_key(seed, [PROPOSE, t])`: every draw of the
    /// step comes from it (e.g. `from_key(key)`, or a seed handed to
    /// another language's generator).
    pub key: u64,
}

/// The bootstrap proposal: `x_t` from the transition, correction 0.
#[derive(Debug, Clone, Copy, Default)]
pub struct Bootstrap;

impl<M: StateModel> Proposal<M> for Bootstrap {
    #[inline]
    fn propose(
        &self,
        model: &M,
        t: usize,
        prev: &M::State,
        _y: &M::Obs,
        rng: &mut Rng,
    ) -> (M::State, f64) {
        (model.transition(t, prev, rng), 0.0)
    }
}
