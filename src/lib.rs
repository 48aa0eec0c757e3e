//! # metapf
//!
//! Particle filters whose particles can be moved and re-weighted by a
//! metaheuristic optimiser (differential evolution, PSO, GA, …), with
//! FastSLAM 2.0 as the flagship model.
//!
//! A model is three methods; the filter is built, validated, and stepped:
//!
//! ```
//! use metapf::filter::FilterBuilder;
//! use metapf::model::StateModel;
//! use metapf::rng::Rng;
//! use rand::RngExt;
//! use rand_distr::StandardNormal;
//!
//! /// x_t = 0.9 x_{t-1} + N(0, 1),  y_t = x_t + N(0, 0.2²)
//! struct Ar1;
//! impl StateModel for Ar1 {
//!     type State = f64;
//!     type Obs = f64;
//!     fn initial(&self, rng: &mut Rng) -> f64 {
//!         rng.sample::<f64, _>(StandardNormal)
//!     }
//!     fn transition(&self, _t: usize, x: &f64, rng: &mut Rng) -> f64 {
//!         0.9 * x + rng.sample::<f64, _>(StandardNormal)
//!     }
//!     fn log_likelihood(&self, _t: usize, x: &f64, y: &f64) -> f64 {
//!         let z = (y - x) / 0.2;
//!         -0.5 * z * z - (0.2 * (2.0 * std::f64::consts::PI).sqrt()).ln()
//!     }
//! }
//!
//! let ys = [0.3, 0.1, -0.4, 0.2];
//! let mut pf = FilterBuilder::new(Ar1).particles(2000).seed(42).build()?;
//! let (diags, means) = pf.run(&ys, |x| *x)?;
//! assert_eq!(means.len(), 4);
//! assert!((means[3] - 0.2).abs() < 0.2); // the filter follows the data
//! assert!(diags.iter().all(|d| d.ess > 0.0));
//! # Ok::<(), metapf::Error>(())
//! ```
//!
//! # Module map
//!
//! From the bottom of the house up; a module uses only those above it in
//! this list (and `error`, `num`, `rng` everywhere).
//!
//! | module | what |
//! |---|---|
//! | [`rng`], [`num`], [`error`] | seeded random streams, angle and float helpers, the error type |
//! | [`memory`] | sizes checked against the machine's memory before they are allocated |
//! | [`particles`], [`resample`] | the weighted particle set (log-sum-exp weights, ESS) and four resamplers |
//! | [`optim`] | the optimiser stage: [`optim::GenomeProblem`], [`optim::WeightOptimizer`], the one engine ([`optim::engine`]), the built-in DE/MDE, PSO, GA, DE-MC ([`optim::algorithms`]), configs, the conformance kit |
//! | [`moves`] | target-invariant block moves after resampling: a DE-MC Metropolis kernel on each particle's latest states ([`moves::BlockMove`]) |
//! | [`model`] | state models ([`model::StateModel`]: three methods), proposals, a model library |
//! | [`observe`] | what a filter step reports to its observers |
//! | [`filter`] | the generic particle filter ([`filter::FilterBuilder`]) |
//! | [`kalman`] | the exact Kalman filter (a reference for tests) |
//! | [`slam`] | SLAM, grouped by role: [`slam::run`] and its settings, [`slam::simulation`], [`slam::maps`] (the true map, landmark storage), [`slam::association`], [`slam::estimators`] (FastSLAM 1.0/2.0, EKF-SLAM, the smoothers) |
//! | [`metrics`] | PE (eq. 22), RMSE, NEES, rigid alignment |
//! | [`dataset`] | recorded data sets (Victoria Park) |
//!
//! `use metapf::prelude::*` brings the names most programs need; writing
//! an optimiser needs only [`optim::prelude`]. The design of the whole
//! (architecture, the paper's equations, its readings and the floors) is
//! in the repository's `docs/design.md`.
#![warn(missing_docs)]

pub mod dataset;
pub mod error;
pub mod filter;
pub mod kalman;
pub mod memory;
pub mod metrics;
pub mod model;
pub mod moves;
pub mod num;
pub mod observe;
pub mod optim;
mod par;
pub mod particles;
pub mod resample;
pub mod rng;
mod simd;
pub mod slam;

pub use error::{Error, Result};

/// The names most programs need, in one `use`: the filter and its model
/// traits, the model library, and everything of [`optim::prelude`].
pub mod prelude {
    pub use crate::filter::{FilterBuilder, ParticleFilter};
    pub use crate::model::library::{BearingsOnly, LinearGaussian, Ungm};
    pub use crate::model::{Proposal, StateModel};
    pub use crate::optim::prelude::*;
}

// The crates metapf's public interface is made of, re-exported so that a
// user crate uses the very versions metapf was built with.
pub use nalgebra;
pub use rand;
pub use rand_distr;
pub use serde;
pub use typetag;

/// The README's code, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
