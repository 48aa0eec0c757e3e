//! The paper's optimiser configurations, and every built-in optimiser by
//! name.

use super::algorithms::de::{DeConfig, MdeConfig};
use super::algorithms::demc::DeMcConfig;
use super::algorithms::ga::GaConfig;
use super::algorithms::pso::PsoConfig;
use super::{NoOptimizer, WeightOptimizer};
use crate::error::{Error, Result};

/// The names [`by_name`] knows.
pub const NAMES: [&str; 6] = ["none", "de-fastslam", "mde-fastslam2", "pso", "ga", "de-mc"];

/// DE-FastSLAM as the paper runs it (section V, after its ref. 11):
/// DE/rand/1 (eq. 10), `F = 0.4`, `CR = 0.8`, `NP = 10`, `G_max = 1000`,
/// per-particle populations.
///
/// ```
/// let de = metapf::optim::presets::de_fastslam();
/// assert_eq!((de.np, de.g_max), (10, 1000));
/// ```
pub fn de_fastslam() -> DeConfig {
    DeConfig::default()
}

/// MDE-FastSLAM 2.0 (section IV.B): strategies 18a (`best/1`), 18b
/// (`best/1-ldif`) with `F1 = {0.1,…,0.5}`, `CR1 = {0.8, 0.85, 0.9, 0.95,
/// 1.0}` and 18c (`mean/hdif-ldif`) with `F2 = {0.3,…,0.7}`,
/// `CR2 = {0.4,…,0.8}`; `NP = 10`, `G_max = 1000`, selection over the first
/// 50 generations scored by improvement per use, LDIF ranking `pair-mean`,
/// per-particle populations.
///
/// ```
/// let mde = metapf::optim::presets::mde_fastslam2();
/// assert_eq!(mde.strategies.len(), 3);
/// assert_eq!(mde.selection_phase, 50);
/// ```
pub fn mde_fastslam2() -> MdeConfig {
    MdeConfig::default()
}

/// PSO with the defaults of [`PsoConfig`] (`NP = 10`, `G_max = 1000`).
pub fn pso() -> PsoConfig {
    PsoConfig::default()
}

/// The GA with the defaults of [`GaConfig`] (`NP = 10`, `G_max = 1000`).
pub fn ga() -> GaConfig {
    GaConfig::default()
}

/// The DE-MC move with the defaults of [`DeMcConfig`].
pub fn de_mc() -> DeMcConfig {
    DeMcConfig::default()
}

/// An optimiser by name: one of the presets [`NAMES`], or else any
/// optimiser `type` tag registered with typetag (the built-in ones such as
/// `pso` or `de`, and those of any linked crate), with its defaults.
///
/// ```
/// use metapf::optim::presets::by_name;
/// assert_eq!(by_name("de-fastslam")?.name(), "DE/rand/1");
/// assert_eq!(by_name("de")?.name(), "DE/rand/1"); // the `de` type's defaults
/// let e = by_name("sa").unwrap_err().to_string();
/// assert!(e.contains("mde-fastslam2") && e.contains("de-mc"), "{e}");
/// # Ok::<(), metapf::Error>(())
/// ```
pub fn by_name(name: &str) -> Result<Box<dyn WeightOptimizer>> {
    Ok(match name {
        "none" => Box::new(NoOptimizer),
        "de-fastslam" => Box::new(de_fastslam()),
        "mde-fastslam2" => Box::new(mde_fastslam2()),
        "pso" => Box::new(pso()),
        "ga" => Box::new(ga()),
        "de-mc" => Box::new(de_mc()),
        other => {
            let doc = serde_json::json!({ "type": other }).to_string();
            return super::config::from_json_str(&doc).map_err(|e| match e {
                Error::InvalidConfig { field, reason } if field == "type" => Error::config(
                    "optimizer",
                    format!(
                        "unknown optimiser `{other}`; presets: {}; or a type tag ({reason})",
                        NAMES.join(", ")
                    ),
                ),
                e => e,
            });
        }
    })
}
