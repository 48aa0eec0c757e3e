//! State models and proposals.
//!
//! A model is three small methods — [`StateModel::initial`],
//! [`StateModel::transition`] and [`StateModel::log_likelihood`] — enough for
//! a bootstrap filter. A [`Proposal`] says how a particle is moved given the
//! observation; the default, [`Bootstrap`], moves it with the transition.
//! A model that exposes part of its state to an optimiser implements
//! [`GenomeModel`].

pub mod library;
mod proposal;

pub use proposal::{Bootstrap, Proposal, WholeSet};

use crate::rng::Rng;

/// An observation the filter can check for NaN / infinite entries before it
/// touches any particle.
pub trait Observation {
    /// True when every entry is finite.
    fn all_finite(&self) -> bool;
}

impl Observation for f64 {
    fn all_finite(&self) -> bool {
        self.is_finite()
    }
}

impl Observation for f32 {
    fn all_finite(&self) -> bool {
        self.is_finite()
    }
}

impl<const N: usize> Observation for [f64; N] {
    fn all_finite(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }
}

impl Observation for Vec<f64> {
    fn all_finite(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }
}

impl<const R: usize> Observation for nalgebra::SVector<f64, R> {
    fn all_finite(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }
}

/// A hidden Markov model: `x_0 ~ initial`, `x_t ~ transition(x_{t-1})`,
/// `y_t ~ p(y | x_t)`.
///
/// Time `t` counts observations from 0; `transition` is called for `t ≥ 1`.
pub trait StateModel: Sync {
    /// The hidden state of one particle.
    type State: Clone + Send + Sync;
    /// One observation.
    type Obs: Observation + Sync;

    /// Draws `x_0`.
    fn initial(&self, rng: &mut Rng) -> Self::State;

    /// Draws `x_t` given `x_{t-1}`.
    fn transition(&self, t: usize, prev: &Self::State, rng: &mut Rng) -> Self::State;

    /// `log p(y_t | x_t)`.
    fn log_likelihood(&self, t: usize, x: &Self::State, y: &Self::Obs) -> f64;

    /// `log p(x_t | x_{t-1})`, where the density is known (needed by the
    /// DE-MC move and by non-bootstrap proposals). `None` by default.
    fn transition_log_density(
        &self,
        _t: usize,
        _prev: &Self::State,
        _x: &Self::State,
    ) -> Option<f64> {
        None
    }

    /// `log p(x_0)`, where the density is known (the DE-MC move's prior at
    /// the first step). `None` by default.
    fn initial_log_density(&self, _x: &Self::State) -> Option<f64> {
        None
    }
}

/// A model whose states expose a real vector (the *genome*) that a
/// [`crate::optim::WeightOptimizer`] may move: e.g. the whole state of a
/// scalar model, or the pose of a SLAM particle.
pub trait GenomeModel: StateModel {
    /// Length of the genome.
    fn genome_dim(&self) -> usize;
    /// Writes the genome of `x` into `out` (`out.len() == genome_dim()`).
    fn genome(&self, x: &Self::State, out: &mut [f64]);
    /// Overwrites the genome part of `x` with `g`.
    fn set_genome(&self, x: &mut Self::State, g: &[f64]);
    /// Whether genome dimension `j` is an angle (wraps to (-π, π] instead of
    /// being repaired into bounds, eq. 16).
    fn is_angle(&self, _j: usize) -> bool {
        false
    }
}
