//! Unknown data association in a large map (issue 13): the cost of one
//! observation step of FastSLAM 2.0 (M = 100 particles, unknown association
//! with the default gates, resampling at every step) in the corridor scenario
//! of `examples/common/largemap.rs` with N = 10^2 … 10^5 landmarks already
//! mapped and about six in view. Only the observation events are timed (the controls
//! between them are run untimed), on the wall clock (`assoc_step/N`) and on
//! process CPU time (`cpu/assoc_step/N`); one element = one observation step.
//!
//! `cargo bench --bench assoc -- --warm-up-time 1 --measurement-time 3`

mod common {
    // This bench writes its own `main` (it times only the observation events).
    pub mod corridor;
    #[allow(unused_macros, unused_imports)]
    pub mod cpu_time;
}

use common::cpu_time::CpuTime;
use criterion::measurement::{Measurement, WallTime};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use metapf::slam::association::Association;
use metapf::slam::config::{Algorithm, SlamConfig};
use metapf::slam::estimators::fastslam::FastSlam;
use metapf::slam::log::Event;

use metapf::slam::maps::store::{LandmarkStore, TreeStore};
use std::hint::black_box;

/// Observation steps per iteration.
const STEPS: usize = 5;

/// The filter with the corridor's `n` landmarks mapped (each seen twice, so
/// none is tentative) and the events up to its `STEPS`-th observation.
fn case(n: usize) -> (FastSlam<TreeStore>, Vec<Event>) {
    let (c, map, log) = common::corridor::corridor_log(n, STEPS);
    let cfg = SlamConfig {
        particles: 100,
        seed: 1,
        ess_threshold: 1.0,
        association: Association::unknown(),
        ..SlamConfig::default()
    };
    let mut f = FastSlam::<TreeStore>::new(Algorithm::FastSlam2, &log, &cfg).expect("filter");
    let mut prior: TreeStore = c.prior_map(&map, 0.01);
    prior.for_each_mut(|_, lm| lm.seen = 2);
    f.set_prior_map(&prior);
    (f, log.events)
}

fn assoc_step<W: Measurement + Sync>(c: &mut Criterion<W>, name: &str, meter: W)
where
    W::Value: Send,
{
    let mut g = c.benchmark_group(name);
    g.sample_size(10);
    g.throughput(Throughput::Elements(STEPS as u64));
    for n in [100, 1_000, 10_000, 100_000] {
        let (filter, events) = case(n);
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            one_thread(|| {
                b.iter_custom(|iters| {
                    let mut total = meter.zero();
                    for _ in 0..iters {
                        let mut f = filter.clone();
                        for e in &events {
                            if matches!(e, Event::Observe { .. }) {
                                let start = meter.start();
                                black_box(f.process(e).expect("process"));
                                total = meter.add(&total, &meter.end(start));
                            } else {
                                f.process(e).expect("process");
                            }
                        }
                        drop(black_box(f));
                    }
                    total
                })
            })
        });
    }
    g.finish();
}

/// Everything on one thread, as the figures are.
fn one_thread<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("rayon pool")
        .install(f)
}

fn wall(c: &mut Criterion) {
    assoc_step(c, "assoc_step", WallTime);
}

fn cpu(c: &mut Criterion<CpuTime>) {
    assoc_step(c, "cpu/assoc_step", CpuTime);
}

criterion_group!(wall_clock, wall);
criterion_group! {
    name = cpu_time;
    config = Criterion::default().with_measurement(CpuTime);
    targets = cpu
}
criterion_main!(wall_clock, cpu_time);
