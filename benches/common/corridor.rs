//! The corridor scenario shared by the store and association benches: the
//! paper preset driven through [`Corridor`] (the fixture in
//! `examples/common/largemap.rs`) with `n` landmarks, cut after its
//! `steps`-th observation epoch.

#[path = "../../examples/common/largemap.rs"]
mod largemap;

pub use largemap::Corridor;
use metapf::slam::log::{Event, SlamLog};
use metapf::slam::maps::map::Map;
use metapf::slam::simulation::sim::{SimConfig, simulate};

/// The corridor with `n` landmarks, its map, and the simulated log (data
/// seed 1) up to and including its `steps`-th observation epoch.
pub fn corridor_log(n: usize, steps: usize) -> (Corridor, Map, SlamLog) {
    let c = Corridor::new(n).expect("corridor");
    let map = c.map().expect("map");
    let mut log = simulate(&map, &SimConfig::paper(), 1).expect("simulate");
    let mut seen = 0;
    let end = log
        .events
        .iter()
        .position(|e| {
            seen += matches!(e, Event::Observe { .. }) as usize;
            seen == steps
        })
        .expect("enough epochs");
    log.events.truncate(end + 1);
    (c, map, log)
}
