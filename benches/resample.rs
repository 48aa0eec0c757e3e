//! Per-particle cost of each resampler at N = 10^4 (issue 2 goal:
//! systematic <= 5 ns per particle), on the wall clock (`resample_10k`) and
//! on process CPU time (`cpu/resample_10k`, see `common/cpu_time.rs`).
//!
//! Run: `cargo bench --bench resample -- --warm-up-time 1 --measurement-time 3`

mod common {
    pub mod cpu_time;
}

use criterion::measurement::Measurement;
use criterion::{BenchmarkId, Criterion, Throughput};
use metapf::resample::{Resampler, ResamplerKind};
use metapf::rng::{purpose, stream};
use rand::RngExt;
use std::hint::black_box;

fn resamplers<W: Measurement>(c: &mut Criterion<W>, name: &str) {
    let n = 10_000usize;
    // uneven weights, as after an informative observation
    let mut rng = stream(3, &[purpose::DATA]);
    let raw: Vec<f64> = (0..n).map(|_| rng.random::<f64>().powi(4)).collect();
    let total: f64 = raw.iter().sum();
    let w: Vec<f64> = raw.iter().map(|v| v / total).collect();
    let mut out = Vec::with_capacity(n + 1);
    let mut group = c.benchmark_group(name);
    group.throughput(Throughput::Elements(n as u64));
    for kind_name in ResamplerKind::NAMES {
        let kind = ResamplerKind::from_name(kind_name).expect("known name");
        let mut rng = stream(5, &[purpose::RESAMPLE]);
        group.bench_function(BenchmarkId::from_parameter(kind_name), |b| {
            b.iter(|| {
                kind.resample(black_box(&w), n, &mut rng, &mut out);
                black_box(out.len())
            });
        });
    }
    group.finish();
}

common::cpu_time::wall_and_cpu_main!(resamplers, "resample_10k");
