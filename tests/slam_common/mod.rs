//! Shared helpers of the FastSLAM tests: truncated simulated logs and the
//! default run configuration.

use metapf::slam::log::SlamLog;
use metapf::slam::map::Map;
use metapf::slam::run::SlamConfig;
use metapf::slam::sim::{SimConfig, simulate};

/// The first `events` events of run `seed` of `sim` on the built-in map,
/// with the truth cut to match.
pub fn truncated(sim: &SimConfig, seed: u64, events: usize) -> SlamLog {
    let mut log = simulate(&Map::builtin(), sim, seed).unwrap();
    log.events.truncate(events);
    log.truth.retain(|f| f.after_event < events);
    log
}

/// The default run configuration with `particles` particles and `seed`.
pub fn cfg(particles: usize, seed: u64) -> SlamConfig {
    SlamConfig {
        particles,
        seed,
        ..SlamConfig::default()
    }
}
