//! `OptimReport`: the termination reason of every search (G_max, the
//! evaluation budget, the early stop, DE's exact exit, fixed moves) and the
//! optimisers' own key–values.

mod optim_common;

use metapf::optim::algorithms::de::DeConfig;
use metapf::optim::algorithms::demc::DeMcConfig;
use metapf::optim::algorithms::pso::PsoConfig;
use metapf::optim::{
    EarlyStop, Evaluator, Limits, OptimReport, SearchPopulation, Termination, WeightOptimizer,
    presets,
};
use metapf::rng::stream;
use optim_common::{Bowls, WithPrior, run_once};

#[test]
fn g_max_early_stop_and_fixed_point_are_told_apart() {
    let problem = Bowls::new(7, 3, 6);
    let start = problem.starts.clone();
    let mut pso = PsoConfig {
        np: 6,
        g_max: 33,
        ..Default::default()
    };
    let out = run_once(&mut pso, &problem, &start, 1, 0);
    assert_eq!(out.report.termination, [(Termination::MaxGenerations, 7)]);
    assert_eq!(
        out.report.single_termination(),
        Some(Termination::MaxGenerations)
    );
    // each of the 7 swarms lowered its best at least once, at most at G_max
    assert!((7..=7 * 33).contains(&out.report.improving_generations));

    // no generation can improve the best by more than 1e9: every
    // population stops after its first generation
    let mut de = DeConfig {
        g_max: 50,
        early_stop: Some(EarlyStop {
            tolerance: 1e9,
            patience: 1,
        }),
        exact_exit: false,
        ..presets::de_fastslam()
    };
    let out = run_once(&mut de, &problem, &start, 1, 0);
    assert_eq!(out.report.termination, [(Termination::EarlyStop, 7)]);
    assert_eq!(out.report.generations, 1);

    // a box of width 0: every row is the start, no generation changes
    // anything, and the exact exit counts the rest without computing it
    let mut flat = Bowls::new(7, 3, 6);
    flat.half = 0.0;
    let mut de = DeConfig {
        g_max: 50,
        ..presets::de_fastslam()
    };
    let out = run_once(&mut de, &flat, &start, 1, 0);
    assert_eq!(out.report.termination, [(Termination::FixedPoint, 7)]);
    assert_eq!(out.report.generations, 50);
    assert!(out.report.skipped_generations > 0);
    assert_eq!(out.report.improving_generations, 0);
    // without the exit: the same population runs all 50 generations
    de.exact_exit = false;
    let out = run_once(&mut de, &flat, &start, 1, 0);
    assert_eq!(out.report.termination, [(Termination::MaxGenerations, 7)]);
}

#[test]
fn an_evaluation_budget_is_a_termination_of_its_own() {
    let de = presets::de_fastslam(); // NP = 10
    let d = 2;
    let mut rng = stream(3, &[1]);
    let mut pop =
        SearchPopulation::from_genomes(vec![0.5; 10 * d], vec![-1.0; d], vec![1.0; d], &[false; 2])
            .unwrap();
    for r in 1..10 {
        pop.randomize_row(r, &mut rng);
    }
    let mut sphere = |_: usize, g: &[f64]| g.iter().map(|v| v * v).sum::<f64>();
    pop.evaluate_all(&mut Evaluator::new(&mut sphere));
    let limits = Limits {
        g_max: 100,
        max_evaluations: Some(35), // room for 3 generations of 10 trials
        early_stop: None,
    };
    let s = de
        .searcher()
        .unwrap()
        .search(
            &mut pop,
            &mut Evaluator::new(&mut sphere),
            &mut rng,
            limits,
            None,
        )
        .unwrap();
    assert_eq!((s.stats.generations, s.stats.evaluations), (3, 30));
    assert_eq!(s.stats.termination, Termination::MaxEvaluations);
}

#[test]
fn metropolis_moves_report_their_acceptance_rate_as_a_value() {
    let problem = WithPrior(Bowls::new(9, 1, 2), |_| 0.0);
    let start = problem.0.starts.clone();
    let mut demc = DeMcConfig::default();
    let out = run_once(&mut demc, &problem, &start, 1, 0);
    assert_eq!(out.report.termination, [(Termination::Moves, 9)]);
    let rate = out.report.acceptance_rate().unwrap();
    assert!((0.0..=1.0).contains(&rate));
    assert_eq!(out.report.values.len(), 1);
    assert_eq!(out.report.value("acceptance_rate"), Some(rate));
    assert_eq!(out.report.selected_at(), None);
}

#[test]
fn reports_count_terminations_in_order_and_round_trip() {
    let mut r = OptimReport::default();
    assert_eq!(r.single_termination(), None);
    r.count_termination(Termination::FixedPoint, 2);
    r.count_termination(Termination::MaxGenerations, 3);
    r.count_termination(Termination::FixedPoint, 1);
    r.count_termination(Termination::EarlyStop, 0);
    assert_eq!(
        r.termination,
        [
            (Termination::MaxGenerations, 3),
            (Termination::FixedPoint, 3)
        ]
    );
    r.set_value("selected_at", 4.0);
    r.set_value("mine", 0.5);
    r.set_value("selected_at", 5.0);
    assert_eq!(r.values.len(), 2);
    assert_eq!(r.selected_at(), Some(5));
    let json = serde_json::to_string(&r).unwrap();
    assert!(json.contains("\"max-generations\""), "{json}");
    let back: OptimReport = serde_json::from_str(&json).unwrap();
    assert_eq!(back, r);
}

/// `SearchStats::last_improvement` of `engine` on a 3-D sphere from
/// `seed`, with the best-objective trace it pushed.
fn last_improvement_and_trace<E: metapf::optim::Engine>(
    engine: &E,
    half: f64,
    seed: u64,
) -> (usize, f64, Vec<f64>) {
    let np = engine.population_size();
    let mut rng = stream(seed, &[0]);
    let mut pop = SearchPopulation::uniform(
        &[0.3 - half; 3],
        &[0.3 + half; 3],
        np,
        &[false; 3],
        &mut rng,
    )
    .unwrap();
    let mut sphere = |_: usize, g: &[f64]| g.iter().map(|v| v * v).sum::<f64>();
    pop.evaluate_all(&mut Evaluator::new(&mut sphere));
    let start = pop.objectives[pop.best()];
    let mut trace = Vec::new();
    let limits = Limits {
        g_max: 200,
        max_evaluations: None,
        early_stop: None,
    };
    let r = metapf::optim::engine::search(
        engine,
        &mut pop,
        &mut Evaluator::new(&mut sphere),
        &mut rng,
        limits,
        Some(&mut trace),
    )
    .unwrap();
    (r.stats.last_improvement, start, trace)
}

/// The last generation whose best is below the generation before it
/// (counted from 1; 0 when none), read off a trace.
fn last_decrease(start: f64, trace: &[f64]) -> usize {
    let mut before = start;
    let mut last = 0;
    for (g, &b) in trace.iter().enumerate() {
        if b < before {
            last = g + 1;
        }
        before = b;
    }
    last
}

#[test]
fn last_improvement_is_the_last_generation_that_lowered_the_best() {
    use metapf::optim::algorithms::ga::GaConfig;
    let de = DeConfig {
        g_max: 200,
        ..presets::de_fastslam()
    };
    let mde = presets::mde_fastslam2();
    let pso = PsoConfig::default();
    let ga = GaConfig::default();
    for seed in 0..4 {
        let runs = [
            ("DE", last_improvement_and_trace(&de.engine(), 1.0, seed)),
            ("MDE", last_improvement_and_trace(&mde.engine(), 1.0, seed)),
            ("PSO", last_improvement_and_trace(&pso, 1.0, seed)),
            ("GA", last_improvement_and_trace(&ga, 1.0, seed)),
        ];
        for (name, (last, start, trace)) in runs {
            assert_eq!(trace.len(), 200, "{name}");
            assert_eq!(last, last_decrease(start, &trace), "{name}, seed {seed}");
            // a sphere from a box of width 2 improves at least once
            assert!(last > 0, "{name}, seed {seed}");
        }
    }
    // a box of width 0: no generation can improve; DE's exact exit skips
    // the rest, which improve nothing either
    let (last, start, trace) = last_improvement_and_trace(&de.engine(), 0.0, 1);
    assert_eq!((last, last_decrease(start, &trace)), (0, 0));
}
