//! Seeded random streams.
//!
//! Every random draw in metapf comes from a [`Rng`] derived from a seed and a
//! short list of integer tags (step, particle index, purpose…). Deriving one
//! stream per particle and step, instead of sharing one generator, is what
//! makes results bit-identical whatever the number of rayon threads.

use rand::SeedableRng;

/// The generator used everywhere: small, fast, `Clone` and serde-able.
pub type Rng = rand::rngs::Xoshiro256PlusPlus;

/// SplitMix64 finaliser: a bijective avalanche mix of one 64-bit word.
#[inline]
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Derives a 64-bit key from a seed and tags; distinct tag lists give
/// (with overwhelming probability) unrelated keys.
#[inline]
pub fn derive_key(seed: u64, tags: &[u64]) -> u64 {
    extend_key(mix64(seed ^ 0x9e37_79b9_7f4a_7c15), tags)
}

/// Appends `tags` to a key from [`derive_key`]:
/// `extend_key(derive_key(seed, a), b) == derive_key(seed, a ++ b)`.
///
/// Lets a parallel loop derive the shared prefix (seed, purpose, step) once
/// and only the particle index per particle.
///
/// ```
/// use metapf::rng::{derive_key, extend_key};
/// assert_eq!(extend_key(derive_key(3, &[2, 7]), &[11]), derive_key(3, &[2, 7, 11]));
/// ```
#[inline]
pub fn extend_key(key: u64, tags: &[u64]) -> u64 {
    let mut h = key;
    for &t in tags {
        h = mix64(h ^ mix64(t.wrapping_add(0x632b_e59b_d9b4_e019)));
    }
    h
}

/// The generator for a key: `stream(seed, tags) == from_key(derive_key(seed, tags))`.
#[inline]
pub fn from_key(key: u64) -> Rng {
    Rng::seed_from_u64(key)
}

/// A generator for the stream named by `seed` and `tags`.
///
/// ```
/// use metapf::rng::stream;
/// use rand::RngExt;
/// let a: f64 = stream(7, &[1, 2]).random();
/// let b: f64 = stream(7, &[1, 2]).random();
/// let c: f64 = stream(7, &[2, 1]).random();
/// assert_eq!(a, b);
/// assert_ne!(a, c);
/// ```
#[inline]
pub fn stream(seed: u64, tags: &[u64]) -> Rng {
    from_key(derive_key(seed, tags))
}

/// Tags that name what a stream is for, so two uses never share a stream.
pub mod purpose {
    /// Particle initialisation.
    pub const INIT: u64 = 1;
    /// Proposal / transition sampling.
    pub const PROPOSE: u64 = 2;
    /// Resampling.
    pub const RESAMPLE: u64 = 3;
    /// Optimiser stage.
    pub const OPTIMISE: u64 = 4;
    /// Simulated data (truth, control and sensor noise).
    pub const DATA: u64 = 5;
    /// Block moves after resampling ([`crate::moves`]).
    pub const MOVE: u64 = 6;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `mix64` is SplitMix64's output function: from state 0 SplitMix64 adds
    /// the golden gamma `0x9e3779b97f4a7c15` and mixes, and its first three
    /// outputs are the published reference values (Steele, Lea & Flood 2014;
    /// Vigna's `splitmix64.c`).
    #[test]
    fn mix64_is_splitmix64() {
        let gamma = 0x9e37_79b9_7f4a_7c15_u64;
        let outputs = [
            0xe220_a839_7b1d_cdaf,
            0x6e78_9e6a_a1b9_65f4,
            0x06c4_5d18_8009_454f,
        ];
        for (k, want) in (1..=3u64).zip(outputs) {
            assert_eq!(mix64(gamma.wrapping_mul(k)), want, "output {k}");
        }
    }

    /// Keys are injective in the seed and in each tag: `mix64` and XOR with a
    /// fixed word are bijections, so two seeds (or two values of one tag)
    /// never name the same stream. 2^18 values of one tag: a combination
    /// that kept only about 32 of the 64 bits (an OR or AND in place of the
    /// XOR) would collide here with probability 1 − e^−8.
    #[test]
    fn distinct_seeds_and_tags_give_distinct_keys() {
        let distinct = |keys: Vec<u64>| {
            let n = keys.len();
            let set: std::collections::HashSet<u64> = keys.into_iter().collect();
            set.len() == n
        };
        assert!(distinct((0..4096).map(|s| derive_key(s, &[])).collect()));
        assert!(distinct(
            (0..1 << 18).map(|t| derive_key(7, &[t])).collect()
        ));
        assert!(distinct(
            (0..4096).map(|t| derive_key(7, &[3, t])).collect()
        ));
        assert!(distinct(
            (0..4096).map(|t| derive_key(7, &[t, 3])).collect()
        ));
    }
}
