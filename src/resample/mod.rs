//! Resamplers: multinomial, systematic, stratified, residual — all O(N).
//!
//! A resampler maps normalised weights to ancestor indices; the particle set
//! then clones the chosen particles ([`crate::particles::ParticleSet::select`]).
//! Choose one by name with [`ResamplerKind`].

mod multinomial;
mod residual;
mod stratified;
mod systematic;

pub use multinomial::Multinomial;
pub use residual::Residual;
pub use stratified::Stratified;
pub use systematic::Systematic;

use crate::error::{Error, Result};
use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// Draws `n` ancestor indices from normalised weights `w` (summing to one).
///
/// Implementations are unbiased: the expected number of offspring of
/// particle `i` is `n * w[i]`.
pub trait Resampler: Send + Sync + std::fmt::Debug {
    /// Writes `n` indices into `out` (cleared first), in ascending order.
    fn resample(&self, w: &[f64], n: usize, rng: &mut Rng, out: &mut Vec<usize>);
}

/// Walks the cumulative sum of `w` with `n` sorted points `u_k` in [0, 1)
/// given by `point(k)`, pushing the index whose interval holds each point.
/// The last index absorbs any rounding of the cumulative sum below 1, so the
/// result never indexes past the end.
pub(crate) fn invert_sorted(
    w: &[f64],
    n: usize,
    mut point: impl FnMut(usize) -> f64,
    out: &mut Vec<usize>,
) {
    out.clear();
    out.reserve(n);
    let last = w.len() - 1;
    let mut i = 0;
    let mut cum = w[0];
    for k in 0..n {
        let u = point(k);
        while u >= cum && i < last {
            i += 1;
            cum += w[i];
        }
        out.push(i);
    }
}

/// A resampler chosen by name (`multinomial`, `systematic`, `stratified`,
/// `residual`); systematic is the default.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ResamplerKind {
    /// [`Multinomial`].
    Multinomial,
    /// [`Systematic`].
    #[default]
    Systematic,
    /// [`Stratified`].
    Stratified,
    /// [`Residual`].
    Residual,
}

impl ResamplerKind {
    /// All names, for error messages.
    pub const NAMES: [&'static str; 4] = ["multinomial", "systematic", "stratified", "residual"];

    /// Parses a name.
    ///
    /// ```
    /// use metapf::resample::ResamplerKind;
    /// assert_eq!(ResamplerKind::from_name("residual").unwrap(), ResamplerKind::Residual);
    /// assert!(ResamplerKind::from_name("bogus").unwrap_err().to_string().contains("systematic"));
    /// ```
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "multinomial" => Ok(Self::Multinomial),
            "systematic" => Ok(Self::Systematic),
            "stratified" => Ok(Self::Stratified),
            "residual" => Ok(Self::Residual),
            _ => Err(Error::config(
                "resampler",
                format!(
                    "unknown resampler `{name}`; known: {}",
                    Self::NAMES.join(", ")
                ),
            )),
        }
    }

    /// The resampler itself.
    pub fn resampler(self) -> &'static dyn Resampler {
        match self {
            Self::Multinomial => &Multinomial,
            Self::Systematic => &Systematic,
            Self::Stratified => &Stratified,
            Self::Residual => &Residual,
        }
    }
}

impl Resampler for ResamplerKind {
    fn resample(&self, w: &[f64], n: usize, rng: &mut Rng, out: &mut Vec<usize>) {
        self.resampler().resample(w, n, rng, out)
    }
}

/// The resampling step both particle filters share: when `resample` holds
/// (the filter's rule: `N_eff < ess_threshold · M`, or every epoch), draws
/// `weights.len()` ancestors from the normalised `weights` by `scheme` with
/// the random stream `stream(seed, [RESAMPLE, step])` into `ancestors`, and
/// returns the number of distinct ancestors; `None` when it does not
/// resample.
pub fn resample_step(
    resample: bool,
    scheme: ResamplerKind,
    weights: &[f64],
    seed: u64,
    step: u64,
    ancestors: &mut Vec<usize>,
) -> Option<usize> {
    if !resample {
        return None;
    }
    let n = weights.len();
    let mut rng = crate::rng::stream(seed, &[crate::rng::purpose::RESAMPLE, step]);
    scheme.resample(weights, n, &mut rng, ancestors);
    Some(crate::particles::unique_count(ancestors, n))
}
