//! The built-in algorithms: each a [`WeightOptimizer`](super::WeightOptimizer)
//! with a `type` tag for config files. DE, MDE, PSO and GA are population
//! methods on the public [`Engine`](super::engine::Engine), as an outside
//! crate's optimiser is; DE-MC is a Metropolis move on the particle set.
//!
//! | module | type tags | what |
//! |---|---|---|
//! | [`de`] | `de`, `mde` | differential evolution, one strategy or several (MDE), and the mutation strategies |
//! | [`pso`] | `pso` | particle swarm optimisation |
//! | [`ga`] | `ga` | real-coded genetic algorithm |
//! | [`demc`] | `de-mc` | the DE-MC Metropolis move (ter Braak 2006), target-invariant |

pub mod de;
pub mod demc;
pub mod ga;
pub mod pso;
