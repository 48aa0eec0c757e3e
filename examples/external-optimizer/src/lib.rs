//! An optimiser crate outside metapf: [`Annealing`] (simulated annealing,
//! type tag `sa`, a single-solution walker), [`OnePlusLambda`] (the (1+λ)
//! evolution strategy, type tag `one-plus-lambda`, a population method on
//! metapf's engine), [`RandToBest2`] (the mutation strategy
//! DE/rand-to-best/2, type tag `rand-to-best/2`) and [`IteratedProposal`]
//! (a FastSLAM pose proposal: FastSLAM 2.0 with an iterated linearisation,
//! type tag `iterated`). Linking this crate registers all four with typetag,
//! so any metapf config, example or paper-repro experiment can name them.

mod es;
mod iterated;
mod rand_to_best2;
mod sa;

pub use es::OnePlusLambda;
pub use iterated::IteratedProposal;
pub use rand_to_best2::RandToBest2;
pub use sa::Annealing;
