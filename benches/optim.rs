//! Optimiser benchmarks.
//!
//! - `de_generation/<strategy>`: one DE generation at D = 3, NP = 10
//!   (the SLAM pose setting), excluding fitness: the objective is the
//!   3-D sphere (three multiply-adds, near free). Throughput is NP trial
//!   vectors, so criterion reports time per trial vector. Each iteration
//!   starts from a fresh copy of the same random population (the copy is
//!   not timed). `mde-phase` draws one of the paper's three strategies per
//!   target and scores them (the selection phase).
//! - `ungm_filter/<optimiser>`: the UNGM particle filter, N = 100, T = 50,
//!   with a per-particle stage of NP = 10 and G_max = 50 (the presets
//!   otherwise), and the plain filter for reference.
//!
//! `cpu/de_generation/<strategy>` is the same on process CPU time (see
//! `common/cpu_time.rs`), the figure to quote on a shared machine.
//!
//! ```text
//! cargo bench --bench optim -- --warm-up-time 1 --measurement-time 3
//! ```

mod common {
    #[allow(unused_macros, unused_imports)]
    pub mod cpu_time;
}

use criterion::measurement::Measurement;
use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use metapf::filter::FilterBuilder;
use metapf::model::library::Ungm;
use metapf::optim::algorithms::de::strategy::*;
use metapf::optim::algorithms::de::{DeEngine, StrategyEntry, StrategyPlan};
use metapf::optim::{Evaluator, SearchPopulation, WeightOptimizer, presets};
use metapf::rng::{purpose, stream};
use std::hint::black_box;

const D: usize = 3;
const NP: usize = 10;

fn sphere(_: usize, x: &[f64]) -> f64 {
    x[0] * x[0] + x[1] * x[1] + x[2] * x[2]
}

fn de_generation(c: &mut Criterion) {
    de_generation_on(c, "de_generation");
}

fn cpu_de_generation(c: &mut Criterion<common::cpu_time::CpuTime>) {
    de_generation_on(c, "cpu/de_generation");
}

fn de_generation_on<W: Measurement>(c: &mut Criterion<W>, name: &str) {
    let mut group = c.benchmark_group(name);
    group.throughput(Throughput::Elements(NP as u64));
    let mut rng = stream(1, &[0]);
    let mut pop =
        SearchPopulation::uniform(&[-1.0; D], &[1.0; D], NP, &[false, false, true], &mut rng)
            .unwrap();
    pop.evaluate_all(&mut Evaluator::new(&mut sphere));
    for s in builtin() {
        let name = tag(s.as_ref()).replace('/', "-");
        let entries = [StrategyEntry {
            strategy: s,
            f: metapf::optim::Param::f1(),
            cr: metapf::optim::Param::cr1(),
        }];
        let eng = DeEngine::new(entries.to_vec(), NP, StrategyPlan::Fixed(0)).unwrap();

        let mut ev = eng.state(NP, D).unwrap();
        group.bench_function(&name, |b| {
            b.iter_batched_ref(
                || pop.clone(),
                |p| {
                    black_box(eng.generation(
                        &mut ev,
                        p,
                        &mut Evaluator::new(&mut sphere),
                        &mut rng,
                    ))
                },
                BatchSize::SmallInput,
            )
        });
    }
    let entries = presets::mde_fastslam2().strategies;
    let eng = DeEngine::new(entries.to_vec(), NP, StrategyPlan::Uniform).unwrap();

    let mut ev = eng.state(NP, D).unwrap();
    group.bench_function("mde-phase", |b| {
        b.iter_batched_ref(
            || pop.clone(),
            |p| black_box(eng.generation(&mut ev, p, &mut Evaluator::new(&mut sphere), &mut rng)),
            BatchSize::SmallInput,
        )
    });
    group.finish();
}

fn ungm_filter(c: &mut Criterion) {
    let mut group = c.benchmark_group("ungm_filter");
    group.sample_size(10);
    let model = Ungm::default();
    let (_, ys) = model.simulate(50, &mut stream(7, &[purpose::DATA]));
    let short = |mut v: serde_json::Value| {
        v["g_max"] = 50.into();
        metapf::optim::config::from_json_str(&v.to_string()).unwrap()
    };
    let json = |o: &dyn WeightOptimizer| {
        serde_json::from_str(&metapf::optim::config::to_json_string(o).unwrap()).unwrap()
    };
    let cases: Vec<(&str, Option<Box<dyn WeightOptimizer>>)> = vec![
        ("none", None),
        ("de", Some(short(json(&presets::de_fastslam())))),
        ("mde", Some(short(json(&presets::mde_fastslam2())))),
        ("pso", Some(short(json(&presets::pso())))),
        ("ga", Some(short(json(&presets::ga())))),
    ];
    for (name, opt) in cases {
        group.bench_function(name, |b| {
            b.iter(|| {
                let builder = FilterBuilder::new(Ungm::default()).particles(100).seed(3);
                let builder = match &opt {
                    Some(o) => builder.optimizer(o.clone()),
                    None => builder,
                };
                let mut pf = builder.build().unwrap();
                black_box(pf.run(&ys, |x| *x).unwrap().1)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, de_generation, ungm_filter);
criterion_group! {
    name = cpu_time;
    config = Criterion::default().with_measurement(common::cpu_time::CpuTime);
    targets = cpu_de_generation
}
criterion_main!(benches, cpu_time);
