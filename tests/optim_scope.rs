//! Population scopes, reproducibility across thread counts, the weight
//! update, PSO and GA, and the optimisers inside the generic filter.
#![allow(clippy::needless_range_loop)]

mod optim_common;

use metapf::filter::FilterBuilder;
use metapf::model::library::Ungm;
use metapf::optim::algorithms::de::{DeConfig, MdeConfig};
use metapf::optim::algorithms::demc::DeMcConfig;
use metapf::optim::algorithms::ga::{Crossover, GaConfig};
use metapf::optim::algorithms::pso::PsoConfig;
use metapf::optim::{
    GenomeProblem, Scope, WeightOptimizer, WeightUpdate, minimize, minimize_batch,
    objective::{Objective, Rastrigin, Sphere},
    presets,
};
use metapf::rng::stream;
use optim_common::{Bowls, Outcome, run_once, run_once_with};

fn small(mut o: Box<dyn WeightOptimizer>) -> Box<dyn WeightOptimizer> {
    // shorten the paper's G_max = 1000 for test time; keep everything else
    let mut v: serde_json::Value =
        serde_json::from_str(&metapf::optim::config::to_json_string(o.as_ref()).unwrap()).unwrap();
    if v.get("g_max").is_some() {
        v["g_max"] = 60.into();
        o = metapf::optim::config::from_json_str(&v.to_string()).unwrap();
    }
    o
}

fn optimisers() -> Vec<Box<dyn WeightOptimizer>> {
    let mut v: Vec<Box<dyn WeightOptimizer>> = ["de-fastslam", "mde-fastslam2", "pso", "ga"]
        .iter()
        .map(|n| small(presets::by_name(n).unwrap()))
        .collect();
    v.push(Box::new(DeConfig {
        g_max: 40,
        scope: Scope::ParticleSet,
        ..presets::de_fastslam()
    }));
    v.push(Box::new(MdeConfig {
        g_max: 40,
        scope: Scope::ParticleSet,
        ..presets::mde_fastslam2()
    }));
    v.push(Box::new(PsoConfig {
        g_max: 40,
        scope: Scope::ParticleSet,
        ..Default::default()
    }));
    v.push(Box::new(GaConfig {
        g_max: 40,
        scope: Scope::ParticleSet,
        crossover: Crossover::Sbx { eta: 15.0 },
        ..Default::default()
    }));
    v
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn every_optimiser_keeps_the_heading_in_its_box_also_across_the_seam() {
    // genome [x, φ]; φ starts near 0, near +π and near −π (boxes straddling
    // ±π), the optimum heading lies 1.5 rad away, far outside the ±0.05 box
    // (eq. 16 on every gene: no final genome may leave its box).
    let n = 12;
    let mut problem = Bowls::new(n, 2, 3);
    problem.angles = vec![false, true];
    problem.half = 0.05;
    for i in 0..n {
        let phi = [
            0.01,
            std::f64::consts::PI - 0.01,
            -std::f64::consts::PI + 0.02,
        ][i % 3];
        problem.starts[2 * i + 1] = phi;
        problem.centres[2 * i + 1] = metapf::num::wrap_angle(phi + 1.5);
    }
    let start = problem.starts.clone();
    for opt in optimisers() {
        let mut o = opt.clone();
        let out = run_once(o.as_mut(), &problem, &start, 4, 0);
        for i in 0..n {
            let (x, phi) = (out.genomes[2 * i], out.genomes[2 * i + 1]);
            let (sx, sphi) = (start[2 * i], start[2 * i + 1]);
            assert!(
                (x - sx).abs() <= problem.half + 1e-12,
                "{}: x left its box",
                opt.name()
            );
            assert!(phi > -std::f64::consts::PI && phi <= std::f64::consts::PI);
            let off = metapf::num::wrap_angle(phi - sphi);
            assert!(
                off.abs() <= problem.half + 1e-12,
                "{}: particle {i} heading {phi} is {off} rad from its box centre {sphi}",
                opt.name()
            );
        }
    }
}

#[test]
fn same_seed_same_bits_with_one_and_two_threads() {
    let problem = Bowls::new(48, 3, 1);
    let start = problem.starts.clone();
    for opt in optimisers() {
        let run = || -> Vec<Outcome> {
            let mut o = opt.clone();
            (0..3)
                .map(|step| run_once(o.as_mut(), &problem, &start, 9, step))
                .collect()
        };
        let one = in_pool(1, run);
        let two = in_pool(2, run);
        for (a, b) in one.iter().zip(&two) {
            assert_eq!(a.bits(), b.bits(), "{}", opt.name());
            assert_eq!(a.report, b.report);
        }
        // a different seed gives a different result
        let mut o = opt.clone();
        let other = run_once(o.as_mut(), &problem, &start, 10, 0);
        assert_ne!(other.genomes, one[0].genomes, "{}", opt.name());
    }
}

#[test]
fn optimisers_improve_every_particle_and_set_fitness_weights() {
    let problem = Bowls::new(20, 3, 2);
    let start = problem.starts.clone();
    for mut opt in optimisers() {
        let out = run_once(opt.as_mut(), &problem, &start, 3, 0);
        let (n, d) = (problem.len(), problem.dim());
        // per-particle populations contain the particle and keep their best;
        // DE and PSO are greedy per row in the particle set too. A GA over
        // the particle set is generational (children of other particles'
        // genomes replace non-elite rows), so it may worsen a particle.
        let ga_over_set = opt.name() == "GA" && out.report.evaluations == n + 40 * n;
        let mut improved = 0;
        for i in 0..n {
            let f0 = problem.objective(i, &start[i * d..(i + 1) * d]);
            let f1 = problem.objective(i, &out.genomes[i * d..(i + 1) * d]);
            // WeightUpdate::Fitness: log w = base (0) − f(final genome)
            assert_eq!(out.log_weights[i], -f1, "{}", opt.name());
            if !ga_over_set {
                assert!(
                    f1 <= f0,
                    "{}: particle {i} got worse {f0} -> {f1}",
                    opt.name()
                );
            }
            improved += usize::from(f1 < f0);
        }
        if !ga_over_set {
            assert!(
                improved >= n / 2,
                "{}: only {improved} improved",
                opt.name()
            );
        }
        assert!(out.report.moved >= improved);
        // every genome stays inside its particle's box
        for i in 0..n {
            let (mut lo, mut hi) = (vec![0.0; d], vec![0.0; d]);
            problem.bounds(i, &mut lo, &mut hi);
            for j in 0..d {
                let g = out.genomes[i * d + j];
                assert!(
                    g >= lo[j] && g <= hi[j],
                    "{}: {g} outside [{}, {}]",
                    opt.name(),
                    lo[j],
                    hi[j]
                );
            }
        }
    }
}

#[test]
fn weight_update_rules() {
    let problem = Bowls::new(10, 2, 4);
    let start = problem.starts.clone();
    let d = 2;
    let proposal: Vec<f64> = (0..10)
        .map(|i| -problem.objective(i, &start[i * d..(i + 1) * d]))
        .collect();
    for rule in [WeightUpdate::Fitness, WeightUpdate::Keep] {
        let mut de = DeConfig {
            g_max: 30,
            ..presets::de_fastslam()
        };
        let out = run_once_with(&mut de, Some(rule), &problem, &start, 5, 0);
        for i in 0..10 {
            let f = problem.objective(i, &out.genomes[i * d..(i + 1) * d]);
            let expect = match rule {
                WeightUpdate::Fitness => -f,
                WeightUpdate::Keep => proposal[i],
            };
            assert_eq!(out.log_weights[i], expect, "{rule:?}");
        }
    }
}

#[test]
fn per_particle_reports_max_generations_and_summed_evaluations() {
    let problem = Bowls::new(7, 3, 6);
    let start = problem.starts.clone();
    let mut pso = PsoConfig {
        np: 6,
        g_max: 33,
        ..Default::default()
    };
    let out = run_once(&mut pso, &problem, &start, 1, 0);
    assert_eq!(out.report.generations, 33);
    assert_eq!(out.report.evaluations, 7 * (6 + 33 * 6));
    let mut ga = GaConfig {
        np: 6,
        g_max: 33,
        ..Default::default()
    };
    let out = run_once(&mut ga, &problem, &start, 1, 0);
    assert_eq!(out.report.evaluations, 7 * (6 + 33 * 6));
    // particle set: one population of all 7
    let mut de = DeConfig {
        g_max: 12,
        scope: Scope::ParticleSet,
        ..presets::de_fastslam()
    };
    let out = run_once(&mut de, &problem, &start, 1, 0);
    assert_eq!(out.report.evaluations, 7 + 12 * 7);
}

#[test]
fn pso_and_ga_minimise_plain_functions() {
    let pso = PsoConfig {
        np: 30,
        g_max: usize::MAX,
        ..Default::default()
    };
    let m = minimize(&pso, &Sphere, &[(-5.0, 5.0); 5], 1, 30_000).unwrap();
    assert!(m.value < 1e-6, "PSO {}", m.value);
    assert!(m.trace.windows(2).all(|w| w[1] <= w[0]));
    let ga = GaConfig {
        np: 40,
        g_max: usize::MAX,
        elitism: 2,
        ..Default::default()
    };
    let m = minimize(&ga, &Sphere, &[(-5.0, 5.0); 5], 1, 40_000).unwrap();
    // with 2 elites the best never gets worse; Gaussian mutation of sd 0.1·width limits precision
    assert!(m.trace.windows(2).all(|w| w[1] <= w[0]));
    assert!(m.value < 1e-2, "GA {}", m.value);
    let sbx = GaConfig {
        crossover: Crossover::Sbx { eta: 15.0 },
        ..ga
    };
    let m = minimize(&sbx, &Sphere, &[(-5.0, 5.0); 5], 1, 40_000).unwrap();
    assert!(m.value < 1e-2, "GA/SBX {}", m.value);
}

#[test]
fn a_batch_objective_gives_the_same_search_with_one_call_per_generation() {
    for o in optimisers() {
        let bounds = [(-5.12, 5.12); 4];
        let one = minimize(o.as_ref(), &Rastrigin, &bounds, 11, 3_000).unwrap();
        let (mut calls, mut rows) = (0, 0);
        let batch = |g: &[f64], d: usize, out: &mut [f64]| {
            assert_eq!(g.len(), out.len() * d);
            calls += 1;
            rows += out.len();
            for (x, v) in g.chunks_exact(d).zip(out.iter_mut()) {
                *v = Objective::<f64>::value(&Rastrigin, x);
            }
        };
        let many = minimize_batch(o.as_ref(), batch, &bounds, 11, 3_000).unwrap();
        assert_eq!(one, many, "{}", o.name());
        // every evaluation passed through the batch function, and a
        // generation (the initial population too) is one call
        assert_eq!(rows, many.evaluations, "{}", o.name());
        assert_eq!(calls, many.generations + 1, "{}", o.name());
    }
}

#[test]
fn optimisers_run_inside_the_ungm_filter() {
    let model = Ungm::default();
    let (_, ys) = model.simulate(15, &mut stream(3, &[metapf::rng::purpose::DATA]));
    let mut opts = optimisers();
    opts.push(Box::new(DeMcConfig {
        sweeps: 2,
        ..Default::default()
    }));
    for opt in opts {
        let name = opt.name();
        let mut pf = FilterBuilder::new(Ungm::default())
            .particles(60)
            .seed(4)
            .optimizer(opt)
            .build()
            .unwrap();
        let (diags, means) = pf.run(&ys, |x| *x).unwrap();
        assert_eq!(means.len(), 15);
        assert!(means.iter().all(|m| m.is_finite()), "{name}");
        for d in &diags {
            let r = d.optimizer.as_ref().expect("the stage ran");
            assert!(r.evaluations > 0);
            if name == "DE-MC" {
                let a = r.acceptance_rate().unwrap();
                assert!(a > 0.0 && a <= 1.0, "{a}");
            }
        }
    }
}

#[test]
fn a_bad_optimizer_config_fails_the_filter_build() {
    let bad = DeConfig {
        np: 3,
        ..presets::de_fastslam()
    };
    let r = FilterBuilder::new(Ungm::default())
        .optimizer(Box::new(bad))
        .build();
    assert!(matches!(r, Err(metapf::Error::InvalidConfig { field, .. }) if field == "np"));
}

/// The weight rule belongs to the stage: with `keep` the DE filter's weights
/// after a step are, bit for bit, the plain filter's (the same proposal
/// streams; the optimiser draws from streams of its own), while its
/// particles moved; with `fitness` they differ.
#[test]
fn the_stage_sets_the_weights_by_its_rule() {
    let ys = [0.5, 1.0, -2.0];
    let de = || {
        Box::new(DeConfig {
            g_max: 20,
            ..presets::de_fastslam()
        }) as Box<dyn WeightOptimizer>
    };
    let one_step = |opt: Option<Box<dyn WeightOptimizer>>, rule: Option<WeightUpdate>| {
        let mut b = FilterBuilder::new(Ungm::default()).particles(40).seed(9);
        if let Some(o) = opt {
            b = b.optimizer(o);
        }
        if let Some(r) = rule {
            b = b.weight_update(r);
        }
        let mut pf = b.build().unwrap();
        pf.step(&ys[0]).unwrap();
        let p = pf.particles().unwrap();
        (p.states().to_vec(), p.log_weights().to_vec())
    };
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let (plain_x, plain_w) = one_step(None, None);
    let (kept_x, kept_w) = one_step(Some(de()), Some(WeightUpdate::Keep));
    let (fit_x, fit_w) = one_step(Some(de()), None);
    assert_eq!(
        bits(&kept_w),
        bits(&plain_w),
        "keep: the proposal's weights"
    );
    assert_ne!(bits(&kept_x), bits(&plain_x), "DE moved the particles");
    assert_eq!(
        bits(&kept_x),
        bits(&fit_x),
        "the rule does not change the move"
    );
    assert_ne!(
        bits(&fit_w),
        bits(&plain_w),
        "fitness: weights from the moved particles"
    );
}

/// A move that leaves the target invariant declares it; the stage then keeps
/// the weights by default and refuses `fitness`, naming the field, in both
/// filters.
#[test]
fn an_invariant_move_refuses_the_fitness_rule() {
    let demc: Box<dyn WeightOptimizer> = Box::new(DeMcConfig::default());
    assert!(demc.leaves_target_invariant());
    assert!(
        !presets::by_name("de-fastslam")
            .unwrap()
            .leaves_target_invariant()
    );
    assert_eq!(
        WeightUpdate::for_stage(None, demc.as_ref()).unwrap(),
        WeightUpdate::Keep
    );
    let e = FilterBuilder::new(Ungm::default())
        .optimizer(demc.clone())
        .weight_update(WeightUpdate::Fitness)
        .build()
        .err()
        .expect("refused");
    match e {
        metapf::Error::InvalidConfig { field, reason } => {
            assert_eq!(field, "weight_update");
            assert!(reason.contains("invariant"), "{reason}");
        }
        other => panic!("{other}"),
    }
    let slam = metapf::slam::config::SlamConfig {
        optimizer: Some(demc),
        weight_update: Some(WeightUpdate::Fitness),
        ..Default::default()
    };
    let e = slam.validate().unwrap_err();
    assert!(
        matches!(e, metapf::Error::InvalidConfig { ref field, .. } if field == "weight_update"),
        "{e}"
    );
}

/// `weight_update` in an optimiser table is refused with a pointer to where
/// the setting lives now.
#[test]
fn weight_update_in_an_optimiser_table_says_where_it_moved() {
    let e = metapf::optim::config::from_toml_str("type = \"de\"\nweight_update = \"keep\"")
        .unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("weight_update") && text.contains("filter stage"),
        "{text}"
    );
}

/// An optimiser that moves particles but reports no objective is an error
/// under the `fitness` rule, naming the slot and the particle.
#[test]
fn a_missing_objective_is_an_error_not_a_weight() {
    let mut lw = vec![0.0; 3];
    let before = lw.clone();
    let e = WeightUpdate::Fitness
        .apply(&mut lw, &[0.0; 3], &[1.0, f64::NAN, 2.0])
        .unwrap_err();
    assert!(e.to_string().contains("particle 1"), "{e}");
    assert_eq!(lw, before, "the weights are untouched");
    WeightUpdate::Keep
        .apply(&mut lw, &[0.0; 3], &[f64::NAN; 3])
        .unwrap();
    assert_eq!(lw, before);
}
