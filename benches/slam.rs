//! FastSLAM benchmarks (one thread, inside a 1-thread rayon pool):
//!
//! - `fastslam2_loop/M`: FastSLAM 2.0 over one loop of the paper preset on
//!   the built-in map, M = 10, 50, 100 particles, one thread; the same on
//!   process CPU time as `cpu/fastslam2_loop/M` (see `common/cpu_time.rs`);
//! - `fastslam2_observation_step/M`: one observation epoch half-way round
//!   the loop (divide by M for the time per particle per observation step);
//! - `store_step/{tree,flat}/N`: one observation step (FastSLAM 2.0, M = 100
//!   particles, resampling at every step) in the corridor scenario with N
//!   landmarks already mapped and about six in view (issue 6);
//! - `de_epoch/{none,de}`: one observation epoch half-way round the loop,
//!   M = 10 particles, without optimiser and with DE-FastSLAM at the
//!   paper's setting (`G_max = 1000`, no early stop, the exact exit off so
//!   every generation is computed). Both report time per DE trial vector
//!   (`M·NP·G_max` = 100 000 per epoch): `de − none` is the cost of one trial
//!   vector inside the filter, fitness included (issue 13);
//! - `threads/T`: FastSLAM 2.0 over one loop of the paper preset with
//!   M = 1000 particles in a T-thread pool, T = 1, 2 (issue 6: the speed-up
//!   from parallel particles; the results are bit-identical).
//!
//! `cargo bench --bench slam -- --warm-up-time 1 --measurement-time 3`

mod common {
    pub mod corridor;
    // Several groups here: the `main` is written below.
    #[allow(unused_macros, unused_imports)]
    pub mod cpu_time;
}

use common::cpu_time::CpuTime;
use criterion::measurement::Measurement;
use criterion::{BatchSize, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use metapf::optim::algorithms::de::DeConfig;
use metapf::optim::{WeightOptimizer, presets};
use metapf::slam::config::{Algorithm, SlamConfig};
use metapf::slam::estimators::fastslam::FastSlam;
use metapf::slam::log::{Event, SlamLog};
use metapf::slam::maps::map::Map;
use metapf::slam::maps::store::{FlatStore, LandmarkStore, TreeStore};
use metapf::slam::run::run;
use metapf::slam::simulation::sim::{SimConfig, simulate};
use std::hint::black_box;

fn one_thread<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    threads(1, f)
}

fn threads<R: Send>(n: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .expect("rayon pool")
        .install(f)
}

fn loop_bench(c: &mut Criterion) {
    loop_group(c, "fastslam2_loop");
}

/// `fastslam2_loop` on process CPU time (`cpu/fastslam2_loop/M`).
fn loop_bench_cpu(c: &mut Criterion<CpuTime>) {
    loop_group(c, "cpu/fastslam2_loop");
}

fn loop_group<T: Measurement + Sync>(c: &mut Criterion<T>, name: &str)
where
    T::Value: Send,
{
    let log = simulate(&Map::builtin(), &SimConfig::paper(), 1).expect("simulate");
    let mut g = c.benchmark_group(name);
    g.sample_size(10);
    for m in [10, 50, 100] {
        let cfg = SlamConfig {
            particles: m,
            seed: 1,
            ..SlamConfig::default()
        };
        g.bench_with_input(BenchmarkId::from_parameter(m), &m, |b, _| {
            one_thread(|| {
                b.iter(|| black_box(run(&Algorithm::FastSlam2, &log, &cfg).expect("run")))
            })
        });
    }
    g.finish();
}

/// The filter after the first half of `log`, and the index of the next
/// observation event.
fn halfway<S: LandmarkStore>(log: &SlamLog, cfg: &SlamConfig) -> (FastSlam<S>, usize) {
    let mut f = FastSlam::<S>::new(Algorithm::FastSlam2, log, cfg).expect("filter");
    let half = log.events.len() / 2;
    let mut k = 0;
    while k < half || !matches!(log.events[k], Event::Observe { ref z } if !z.is_empty()) {
        f.process(&log.events[k]).expect("process");
        k += 1;
    }
    (f, k)
}

fn step_bench(c: &mut Criterion) {
    let log = simulate(&Map::builtin(), &SimConfig::paper(), 1).expect("simulate");
    let mut g = c.benchmark_group("fastslam2_observation_step");
    for m in [10, 50, 100] {
        let cfg = SlamConfig {
            particles: m,
            seed: 1,
            ..SlamConfig::default()
        };
        let (f, k) = one_thread(|| halfway::<TreeStore>(&log, &cfg));
        g.bench_with_input(BenchmarkId::from_parameter(m), &m, |b, _| {
            one_thread(|| {
                b.iter_batched(
                    || f.clone(),
                    |mut f| black_box(f.process(&log.events[k]).expect("process")),
                    BatchSize::SmallInput,
                )
            })
        });
    }
    g.finish();
}

/// Observation steps timed per iteration in the corridor.
const STORE_STEPS: usize = 5;

fn store_case<S: LandmarkStore>(n: usize) -> (FastSlam<S>, Vec<Event>) {
    // The first STORE_STEPS observation epochs and the controls before them.
    let (c, map, log) = common::corridor::corridor_log(n, STORE_STEPS);
    let cfg = SlamConfig {
        particles: 100,
        seed: 1,
        ess_threshold: 1.0,
        ..SlamConfig::default()
    };
    let mut f = FastSlam::<S>::new(Algorithm::FastSlam2, &log, &cfg).expect("filter");
    f.set_prior_map(&c.prior_map::<S>(&map, 0.01));
    (f, log.events)
}

fn store_bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("store_step");
    g.sample_size(10);
    for n in [100, 1_000, 10_000, 100_000] {
        let (tree, events) = store_case::<TreeStore>(n);
        g.bench_with_input(BenchmarkId::new("tree", n), &n, |b, _| {
            one_thread(|| {
                b.iter_batched(
                    || tree.clone(),
                    |mut f| {
                        for e in &events {
                            black_box(f.process(e).expect("process"));
                        }
                        f
                    },
                    BatchSize::PerIteration,
                )
            })
        });
        drop(tree);
        let (flat, events) = store_case::<FlatStore>(n);
        g.bench_with_input(BenchmarkId::new("flat", n), &n, |b, _| {
            one_thread(|| {
                b.iter_batched(
                    || flat.clone(),
                    |mut f| {
                        for e in &events {
                            black_box(f.process(e).expect("process"));
                        }
                        f
                    },
                    BatchSize::PerIteration,
                )
            })
        });
    }
    g.finish();
}

fn de_epoch_bench(c: &mut Criterion) {
    let log = simulate(&Map::builtin(), &SimConfig::paper(), 1).expect("simulate");
    let de = DeConfig {
        exact_exit: false,
        ..presets::de_fastslam()
    };
    let trials = 10 * de.np * de.g_max;
    let mut g = c.benchmark_group("de_epoch");
    g.sample_size(10);
    g.throughput(Throughput::Elements(trials as u64));
    let cases: [(&str, Option<Box<dyn WeightOptimizer>>); 2] =
        [("none", None), ("de", Some(Box::new(de)))];
    for (name, optimizer) in cases {
        let cfg = SlamConfig {
            particles: 10,
            seed: 1,
            optimizer,
            ..SlamConfig::default()
        };
        let (f, k) = one_thread(|| halfway::<TreeStore>(&log, &cfg));
        g.bench_function(name, |b| {
            one_thread(|| {
                b.iter_batched(
                    || f.clone(),
                    |mut f| black_box(f.process(&log.events[k]).expect("process")),
                    BatchSize::SmallInput,
                )
            })
        });
    }
    g.finish();
}

fn threads_bench(c: &mut Criterion) {
    let log = simulate(&Map::builtin(), &SimConfig::paper(), 1).expect("simulate");
    let cfg = SlamConfig {
        particles: 1000,
        seed: 1,
        ..SlamConfig::default()
    };
    let mut g = c.benchmark_group("threads");
    g.sample_size(10);
    for t in [1, 2] {
        g.bench_with_input(BenchmarkId::from_parameter(t), &t, |b, &t| {
            threads(t, || {
                b.iter(|| black_box(run(&Algorithm::FastSlam2, &log, &cfg).expect("run")))
            })
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    loop_bench,
    step_bench,
    store_bench,
    de_epoch_bench,
    threads_bench
);
criterion_group! {
    name = cpu_time;
    config = Criterion::default().with_measurement(CpuTime);
    targets = loop_bench_cpu
}
criterion_main!(benches, cpu_time);
