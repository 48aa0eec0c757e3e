//! Bootstrap filter cost per particle-step on the linear-Gaussian model
//! (issue 2 goal: <= 25 ns per particle-step on one thread at N = 10^4).
//! Each benchmark runs once on the wall clock (`bootstrap_lg_1thread`) and
//! once on process CPU time (`cpu/bootstrap_lg_1thread`, see
//! `common/cpu_time.rs`).
//!
//! Run: `cargo bench --bench filter -- --warm-up-time 1 --measurement-time 3`

mod common {
    pub mod cpu_time;
}

use criterion::measurement::Measurement;
use criterion::{BatchSize, BenchmarkId, Criterion, SamplingMode, Throughput};
use metapf::filter::FilterBuilder;
use metapf::model::library::LinearGaussian;
use metapf::rng::{purpose, stream};
use std::hint::black_box;

/// Observations per filter run.
const T: usize = 100;

fn bootstrap_linear_gaussian<W: Measurement>(c: &mut Criterion<W>, name: &str) {
    let model = LinearGaussian::default();
    let (_, ys) = model.simulate(T, &mut stream(1, &[purpose::DATA]));
    // one thread: the goal is per-core cost
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("1-thread rayon pool");
    let mut group = c.benchmark_group(name);
    // one run is 10^5..10^6 particle-steps: equal-size samples, fewer of them
    group.sampling_mode(SamplingMode::Flat).sample_size(30);
    for n in [1_000usize, 10_000] {
        group.throughput(Throughput::Elements((n * T) as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, &n| {
            b.iter_batched(
                || {
                    FilterBuilder::new(model)
                        .particles(n)
                        .seed(7)
                        .build()
                        .expect("valid filter")
                },
                |mut pf| {
                    pool.install(|| {
                        for y in &ys {
                            black_box(pf.step(y).expect("finite data"));
                        }
                    });
                    pf
                },
                BatchSize::LargeInput,
            );
        });
    }
    group.finish();
}

common::cpu_time::wall_and_cpu_main!(bootstrap_linear_gaussian, "bootstrap_lg_1thread");
