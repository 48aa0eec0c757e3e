//! Mutation strategies (section IV.A.2 and eq. 18): one type per strategy
//! behind the [`MutationStrategy`] trait, one file each, so a new strategy
//! is one new file.
//!
//! A strategy builds the mutant `v` from what a [`MutationContext`] shows
//! it: the target `x_i`, the generation's best `x_best`, the distinct
//! random vectors `x_r1, x_r2, …` (numbered as the paper does, as many as
//! [`MutationStrategy::vectors`] asks for), the population's objective
//! values, the scale factor `F` and a random stream. Differences along
//! angle dimensions are wrapped to (-π, π] ([`MutationContext::sub`]); a
//! mean of two angles is the midpoint along the shorter arc. The engine
//! draws the indices and `F`; a test can build a context from any vectors
//! it likes.
//!
//! | type tag | equation | mutant |
//! |---|---|---|
//! | `rand/1` | 10 | `x_r1 + F·(x_r2 − x_r3)` |
//! | `best/1` | 11 (18a) | `x_best + F·(x_r1 − x_r2)` |
//! | `rand/2` | 12 | `x_r1 + F·(x_r2 − x_r3) + F·(x_r4 − x_r5)` |
//! | `best/2` | 13 | `x_best + F·(x_r1 − x_r2) + F·(x_r3 − x_r4)` |
//! | `current-to-best/1` | 14 | `x_i + F·(x_best − x_i) + F·(x_r1 − x_r2)` |
//! | `best/1-ldif` | 18b | `x_best + F·LDIF` |
//! | `mean/hdif-ldif` | 18c | `mean(x_r1, x_best) + F·mean(HDIF, LDIF)` |
//!
//! [`builtin`] lists one of each; tests, examples and benches iterate over
//! it, so a strategy added there is covered by all of them.
//!
//! # Writing a strategy
//!
//! A struct that is `Clone + Serialize + Deserialize`, and an
//! `impl MutationStrategy` marked `#[typetag::serde(name = "…")]`; a config
//! then names it as `strategy = { type = "…" }`. It works from another
//! crate too (typetag registers it when that crate is linked):
//!
//! ```
//! use metapf::optim::algorithms::de::strategy::{MutationContext, MutationStrategy};
//! use serde::{Deserialize, Serialize};
//!
//! /// DE/rand-to-best/1: `v = x_r1 + F·(x_best − x_r1) + F·(x_r2 − x_r3)`.
//! #[derive(Debug, Clone, Serialize, Deserialize)]
//! struct RandToBest1 {}
//!
//! #[typetag::serde(name = "doc/rand-to-best/1")]
//! impl MutationStrategy for RandToBest1 {
//!     fn name(&self) -> String {
//!         "DE/rand-to-best/1".into()
//!     }
//!     fn vectors(&self) -> usize {
//!         3
//!     }
//!     fn mutate(&self, c: &mut MutationContext<'_>, v: &mut [f64]) {
//!         let (r1, r2, r3, best) = (c.x_r(1), c.x_r(2), c.x_r(3), c.x_best());
//!         for j in 0..v.len() {
//!             v[j] = r1[j] + c.f * c.sub(best[j], r1[j], j) + c.f * c.sub(r2[j], r3[j], j);
//!         }
//!     }
//! }
//!
//! let de = metapf::optim::config::from_toml_str(
//!     "type = \"de\"\nstrategy = { type = \"doc/rand-to-best/1\" }",
//! )?;
//! assert_eq!(de.name(), "DE/rand-to-best/1");
//! # Ok::<(), metapf::Error>(())
//! ```

mod best1;
mod best1_ldif;
mod best2;
mod context;
mod current_to_best1;
mod ldif;
mod mean_hdif_ldif;
mod rand1;
mod rand2;

pub use best1::Best1;
pub use best1_ldif::Best1Ldif;
pub use best2::Best2;
pub use context::{GenerationContext, MutationContext, TargetObjective};
pub use current_to_best1::CurrentToBest1;
pub use ldif::DifferenceRanking;
pub use mean_hdif_ldif::MeanHdifLdif;
pub use rand1::Rand1;
pub use rand2::Rand2;

/// One of each built-in strategy, with its default settings, in the order
/// of the table above (eqs. 10–14, 18b, 18c).
pub fn builtin() -> Vec<Box<dyn MutationStrategy>> {
    vec![
        Box::new(Rand1 {}),
        Box::new(Best1 {}),
        Box::new(Rand2 {}),
        Box::new(Best2 {}),
        Box::new(CurrentToBest1 {}),
        Box::new(Best1Ldif::default()),
        Box::new(MeanHdifLdif {}),
    ]
}

/// The `type` tag a strategy is written with in a config (e.g. `rand/1`).
///
/// ```
/// use metapf::optim::algorithms::de::strategy::{Best1Ldif, tag};
/// assert_eq!(tag(&Best1Ldif::default()), "best/1-ldif");
/// ```
pub fn tag(strategy: &dyn MutationStrategy) -> String {
    serde_json::to_value(strategy)
        .ok()
        .and_then(|v| v.get("type")?.as_str().map(str::to_owned))
        .unwrap_or_default()
}

/// One mutation strategy: how the mutant vector `v_{i,G+1}` is formed.
///
/// Object-safe and `#[typetag::serde]` (tag `type`): a config names a
/// strategy as `strategy = { type = "best/1" }`. An implementation is
/// `Clone` (boxes are cloned through `dyn_clone`).
#[typetag::serde(tag = "type")]
pub trait MutationStrategy: dyn_clone::DynClone + Send + Sync + std::fmt::Debug {
    /// Display name, e.g. `DE/rand/1`.
    fn name(&self) -> String;
    /// How many distinct random vectors the strategy uses (any number
    /// `k`); the engine draws that many indices, all different from each
    /// other and from the target, so the population needs `NP >= k + 1`.
    fn vectors(&self) -> usize;
    /// The paper's number of the first random vector: the strategy reads
    /// `x_r{first} … x_r{first+k−1}` from [`MutationContext::x_r`]. `1` by
    /// default; eq. 18b, which names only `x_r2 … x_r5`, says `2`.
    fn first_vector(&self) -> usize {
        1
    }
    /// Objective evaluations one mutant may cost besides its trial (`0` by
    /// default; e.g. a `literal` LDIF ranking evaluates two difference
    /// vectors). The engine uses it to keep a run inside its evaluation
    /// budget; what is actually spent is counted by
    /// [`MutationContext::evaluate_with`].
    fn evaluations_per_mutant(&self) -> usize {
        0
    }
    /// Writes the mutant vector into `out` (`out.len() == D`).
    fn mutate(&self, ctx: &mut MutationContext<'_>, out: &mut [f64]);
    /// `true`: the engine hands the strategy all its targets of a
    /// generation in one [`MutationStrategy::mutate_generation`] call
    /// (e.g. a strategy written in numpy, for which one call per target
    /// would cost more than the mutation). The engine then draws every
    /// target's indices, `F` and `CR` first, calls the strategy once, and
    /// crosses and repairs afterwards (eqs. 15, 16), so the stream's draws
    /// come in that order. `false` by default.
    fn by_generation(&self) -> bool {
        false
    }
    /// All of one generation's mutants for this strategy (when
    /// [`MutationStrategy::by_generation`]): mutant `q`, of target
    /// `ctx.targets[q]`, into `out[q·D..(q+1)·D]`. The default calls
    /// [`MutationStrategy::mutate`] for each target in turn.
    fn mutate_generation(&self, ctx: &mut GenerationContext<'_>, out: &mut [f64]) {
        let d = ctx.d;
        let mut scratch = vec![0.0; 2 * d];
        for q in 0..ctx.targets.len() {
            let mut c = ctx.target(q, &mut scratch);
            self.mutate(&mut c, &mut out[q * d..q * d + d]);
        }
    }
    /// Checks the strategy's own parameters; DE and MDE call it when their
    /// configuration is validated and when a search starts. An error names
    /// the parameter (`Error::config("weight", …)`): in a config it is
    /// reported as `strategy.weight` (or `strategies[s].strategy.weight`).
    /// `Ok` by default.
    fn validate(&self) -> crate::Result<()> {
        Ok(())
    }
    /// A built-in strategy returns a copy of itself, so that the engine
    /// calls its [`MutationStrategy::mutate`] directly, inlined into the
    /// generation loop, instead of through the trait object (same code,
    /// same result). Any other strategy keeps the default `None`.
    fn builtin(&self) -> Option<Builtin> {
        None
    }
}

/// One of the built-in strategies, by value (see
/// [`MutationStrategy::builtin`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(missing_docs)]
pub enum Builtin {
    Rand1(Rand1),
    Best1(Best1),
    Rand2(Rand2),
    Best2(Best2),
    CurrentToBest1(CurrentToBest1),
    Best1Ldif(Best1Ldif),
    MeanHdifLdif(MeanHdifLdif),
}

impl Builtin {
    /// The strategy's [`MutationStrategy::mutate`], statically dispatched.
    #[inline(always)]
    pub fn mutate(&self, ctx: &mut MutationContext<'_>, out: &mut [f64]) {
        match self {
            Builtin::Rand1(s) => s.mutate(ctx, out),
            Builtin::Best1(s) => s.mutate(ctx, out),
            Builtin::Rand2(s) => s.mutate(ctx, out),
            Builtin::Best2(s) => s.mutate(ctx, out),
            Builtin::CurrentToBest1(s) => s.mutate(ctx, out),
            Builtin::Best1Ldif(s) => s.mutate(ctx, out),
            Builtin::MeanHdifLdif(s) => s.mutate(ctx, out),
        }
    }
}

dyn_clone::clone_trait_object!(MutationStrategy);

#[cfg(test)]
mod tests;
