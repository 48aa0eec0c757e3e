//! An optimiser crate outside metapf: [`Annealing`] (simulated annealing,
//! type tag `sa`, a single-solution walker), [`OnePlusLambda`] (the (1+λ)
//! evolution strategy, type tag `one-plus-lambda`, a population method on
//! metapf's engine) and [`RandToBest2`] (the mutation strategy
//! DE/rand-to-best/2, type tag `rand-to-best/2`). Linking this crate
//! registers all three with typetag, so any metapf config, example or
//! paper-repro experiment can name them.

mod es;
mod rand_to_best2;
mod sa;

pub use es::OnePlusLambda;
pub use rand_to_best2::RandToBest2;
pub use sa::Annealing;
