//! Shared helpers of the FastSLAM tests: truncated simulated logs and the
//! default run configuration.
#![allow(dead_code)] // each test binary uses some of them

use metapf::slam::config::SlamConfig;
use metapf::slam::log::{Event, SlamLog};
use metapf::slam::maps::map::Map;
use metapf::slam::simulation::sim::{SimConfig, simulate};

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

/// The log with every landmark's re-observations removed (its first
/// sighting kept): a filter fed this initialises its map but never updates
/// it, nor corrects its pose — its observation update switched off.
pub fn update_switched_off(log: &SlamLog) -> SlamLog {
    let mut out = log.clone();
    let mut seen = std::collections::HashSet::new();
    for e in &mut out.events {
        if let Event::Observe { z } = e {
            z.retain(|m| seen.insert(m.id));
        }
    }
    out
}
