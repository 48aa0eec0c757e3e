//! MDE (section IV.B) against strategies of known quality, and the LDIF
//! ranking wiring (eq. 19) on a population whose difference pairs have
//! known objectives.
//!
//! Strategies of known quality are built from the library's own strategies
//! with `F = 0`, `CR = 1` (so the trial is exactly one population member):
//! `current-to-best/1` returns the target (a no-op: improvement 0),
//! `rand/1` returns a random other member (improves on about half the
//! targets, by little), `best/1` returns the generation's best (improves on
//! every target but the best, by the most). Whatever the engine looks like,
//! the right winner is known in advance.

mod optim_common;

use metapf::optim::algorithms::de::strategy::{
    Best1, Best1Ldif, CurrentToBest1, DifferenceRanking, Rand1,
};
use metapf::optim::algorithms::de::{
    DeEngine, MdeConfig, PhaseUnit, SelectionScore, StrategyEntry, StrategyPlan,
};
use metapf::optim::{Evaluator, Param, SearchPopulation, minimize};
use optim_common::{Bowls, run_once};

fn copy_of(s: StrategyEntry) -> StrategyEntry {
    StrategyEntry {
        f: Param::Fixed(0.0),
        cr: Param::Fixed(1.0),
        ..s
    }
}

fn no_op() -> StrategyEntry {
    copy_of(StrategyEntry::new(CurrentToBest1 {}, 0.0, 1.0))
}
fn random_member() -> StrategyEntry {
    copy_of(StrategyEntry::new(Rand1 {}, 0.0, 1.0))
}
fn best_member() -> StrategyEntry {
    copy_of(StrategyEntry::new(Best1 {}, 0.0, 1.0))
}

/// `Σ x_j` over `[0, 1]³`: the initial population's objectives are spread
/// (sd 0.5), so the three strategies' scores are far apart.
fn sum(x: &[f64]) -> f64 {
    x.iter().sum()
}

fn mde(strategies: Vec<StrategyEntry>, score: SelectionScore) -> MdeConfig {
    MdeConfig {
        strategies,
        np: 120,
        g_max: 2,
        selection_phase: 1,
        score,
        ..MdeConfig::default()
    }
}

#[test]
fn improvement_score_selects_the_strategy_that_improves_most() {
    // One selection generation of NP = 120, ~40 uses each. Per use,
    // best/1 scores mean(f_i − f_best) ≈ 1.4, rand/1 E[max(0, f_i − f_r)]
    // ≈ 0.28, the no-op exactly 0; the standard errors of those means are
    // ≈ 0.08 and 0.06, so the order is > 10 sd clear. The best strategy is
    // listed last, so "lowest index" or "lowest score" bugs pick another.
    for seed in 0..3 {
        let cfg = mde(
            vec![no_op(), random_member(), best_member()],
            SelectionScore::Improvement,
        );
        let m = minimize(&cfg, &sum, &[(0.0, 1.0); 3], seed, 1_000).unwrap();
        assert_eq!(m.selected_at, Some(1));
        assert_eq!(m.strategy.as_deref(), Some("DE/best/1"), "seed {seed}");
        // without the best strategy, the one that improves at all wins
        let cfg = mde(vec![no_op(), random_member()], SelectionScore::Improvement);
        let m = minimize(&cfg, &sum, &[(0.0, 1.0); 3], seed, 1_000).unwrap();
        assert_eq!(m.strategy.as_deref(), Some("DE/rand/1"), "seed {seed}");
    }
}

#[test]
fn success_rate_score_selects_the_strategy_that_wins_most_often() {
    // best/1 wins on every target (f_best <= f_i): rate exactly 1; rand/1
    // wins when the random member is no worse: rate ≈ 1/2 (sd ≈ 0.08 over
    // ~60 uses). Best listed last again.
    for seed in 0..3 {
        let cfg = mde(
            vec![random_member(), best_member()],
            SelectionScore::SuccessRate,
        );
        let m = minimize(&cfg, &sum, &[(0.0, 1.0); 3], seed, 1_000).unwrap();
        assert_eq!(m.strategy.as_deref(), Some("DE/best/1"), "seed {seed}");
    }
}

#[test]
fn filter_steps_selection_locks_the_strategy_that_improves_most() {
    // the same strategies through the filter stage: scores summed over all
    // per-particle populations of the first filter step
    let problem = Bowls::new(8, 3, 61);
    let starts = problem.starts.clone();
    for score in [SelectionScore::Improvement, SelectionScore::SuccessRate] {
        let strategies = match score {
            SelectionScore::Improvement => vec![no_op(), random_member(), best_member()],
            SelectionScore::SuccessRate => vec![random_member(), best_member()],
        };
        let mut cfg = MdeConfig {
            strategies,
            np: 30,
            g_max: 1,
            selection_phase: 1,
            phase_unit: PhaseUnit::FilterSteps,
            score,
            ..MdeConfig::default()
        };
        let out = run_once(&mut cfg, &problem, &starts, 5, 0);
        assert_eq!(
            out.report.strategy.as_deref(),
            Some("DE/best/1"),
            "{score:?}"
        );
    }
}

/// Member genomes (1-D) whose pairwise differences are all distinct, with
/// their sign, so a trial `x_best + 1·LDIF` names its pair; and their
/// objectives.
const GENOMES: [f64; 5] = [0.0, 1.0, 3.0, 7.0, 15.0];
const FITNESS: [f64; 5] = [2.0, 0.0, 1.0, 10.0, 0.5];
const BEST: usize = 1;

/// The objective during the generations (trials, and the difference
/// vectors of the `literal` ranking): `100 + (x − 4)²`, worse than every
/// member's, so no trial is ever accepted and the population stays as
/// built, generation after generation.
fn trial_objective(x: f64) -> f64 {
    100.0 + (x - 4.0).powi(2)
}

/// The ordered pair `(a, b)` with `GENOMES[a] − GENOMES[b] = d`.
fn pair_of(d: f64) -> (usize, usize) {
    (0..5)
        .flat_map(|a| (0..5).map(move |b| (a, b)))
        .find(|&(a, b)| a != b && GENOMES[a] - GENOMES[b] == d)
        .unwrap_or_else(|| panic!("{d} is no difference of two members"))
}

/// Runs `generations` generations of `best/1-ldif` (`F = CR = 1`, NP = 5,
/// so each target's four vectors are the four other members) and returns,
/// per trial, `(target, LDIF pair, the other pair, the two literal scores
/// when evaluated)`.
#[allow(clippy::type_complexity)]
fn ldif_choices(
    ranking: DifferenceRanking,
    generations: usize,
) -> Vec<(
    usize,
    (usize, usize),
    [usize; 2],
    Option<(f64, f64, f64, f64)>,
)> {
    let entries = [StrategyEntry::new(Best1Ldif { ranking }, 1.0, 1.0)];
    let mut pop =
        SearchPopulation::from_genomes(GENOMES.to_vec(), vec![-1e3], vec![1e3], &[false]).unwrap();
    pop.evaluate_all(&mut Evaluator::new(&mut |r: usize, _: &[f64]| FITNESS[r]));
    let eng = DeEngine::new(entries.to_vec(), 5, StrategyPlan::Fixed(0)).unwrap();

    let mut ev = eng.state(5, 1).unwrap();
    let mut rng = metapf::rng::stream(71, &[ranking as u64]);
    let mut out = Vec::new();
    for _ in 0..generations {
        let mut seen: Vec<f64> = Vec::new();
        eng.generation(
            &mut ev,
            &mut pop,
            &mut Evaluator::new(&mut |_: usize, g: &[f64]| {
                seen.push(g[0]);
                trial_objective(g[0])
            }),
            &mut rng,
        );
        assert_eq!(pop.genomes, GENOMES.to_vec(), "a trial was accepted");
        let literal = ranking == DifferenceRanking::Literal;
        let trials = &seen[seen.len() - 5..];
        for (i, &u) in trials.iter().enumerate() {
            let (a, b) = pair_of(u - GENOMES[BEST]);
            let rest: Vec<usize> = (0..5).filter(|&k| k != i && k != a && k != b).collect();
            assert_eq!(
                rest.len(),
                2,
                "target {i}: LDIF pair ({a}, {b}) uses the target"
            );
            let scores = literal.then(|| {
                let (da, db) = (seen[2 * i], seen[2 * i + 1]);
                (da, db, trial_objective(da), trial_objective(db))
            });
            out.push((i, (a, b), [rest[0], rest[1]], scores));
        }
    }
    out
}

#[test]
fn pair_mean_ranking_takes_the_pair_with_the_lower_mean_objective() {
    // design check: no two disjoint pairs have the same objective sum
    for i in 0..5 {
        for (a, b, c, d) in partitions(i) {
            assert_ne!(FITNESS[a] + FITNESS[b], FITNESS[c] + FITNESS[d]);
        }
    }
    for (i, (a, b), [c, d], _) in ldif_choices(DifferenceRanking::PairMean, 200) {
        let (la, lo) = (FITNESS[a] + FITNESS[b], FITNESS[c] + FITNESS[d]);
        assert!(
            la < lo,
            "target {i}: LDIF ({a},{b}) mean {la}/2 > ({c},{d}) {lo}/2"
        );
    }
}

/// The three ways to split the four members other than `i` into two pairs.
fn partitions(i: usize) -> Vec<(usize, usize, usize, usize)> {
    let o: Vec<usize> = (0..5).filter(|&k| k != i).collect();
    vec![
        (o[0], o[1], o[2], o[3]),
        (o[0], o[2], o[1], o[3]),
        (o[0], o[3], o[1], o[2]),
    ]
}

#[test]
fn leading_ranking_compares_the_first_endpoints() {
    // LDIF's first endpoint must be no worse than the other pair's first
    // endpoint, so never worse than both of the other pair; and unlike
    // pair-mean it picks pairs with the higher mean objective sometimes
    let choices = ldif_choices(DifferenceRanking::Leading, 200);
    let mut higher_mean = 0;
    for &(i, (a, b), [c, d], _) in &choices {
        assert!(
            FITNESS[a] <= FITNESS[c].max(FITNESS[d]),
            "target {i}: LDIF leads with {a} (f = {}), worse than {c} and {d}",
            FITNESS[a]
        );
        if FITNESS[a] + FITNESS[b] > FITNESS[c] + FITNESS[d] {
            higher_mean += 1;
        }
    }
    assert!(higher_mean > 50, "{higher_mean} of {}", choices.len());
}

#[test]
fn literal_ranking_takes_the_difference_with_the_lower_objective() {
    for (i, (a, b), _, scores) in ldif_choices(DifferenceRanking::Literal, 200) {
        let (da, db, fa, fb) = scores.unwrap();
        let ldif = GENOMES[a] - GENOMES[b];
        let expect = if fa > fb { db } else { da };
        assert_eq!(
            ldif, expect,
            "target {i}: f(d_a = {da}) = {fa}, f(d_b = {db}) = {fb}"
        );
        assert!([da, db].contains(&ldif));
    }
}

/// `Σ (x_j − 0.3)²` over `[−5, 5]⁴`.
fn shifted_sphere(x: &[f64]) -> f64 {
    x.iter().map(|v| (v - 0.3) * (v - 0.3)).sum()
}

/// A random population of `np` rows over `[−5, 5]⁴`, evaluated.
fn sphere_population(np: usize, seed: u64) -> SearchPopulation {
    use rand::RngExt;
    let mut rng = metapf::rng::stream(seed, &[7]);
    let genomes = (0..np * 4).map(|_| rng.random_range(-5.0..5.0)).collect();
    let mut pop =
        SearchPopulation::from_genomes(genomes, vec![-5.0; 4], vec![5.0; 4], &[false; 4]).unwrap();
    pop.evaluate_all(&mut Evaluator::new(&mut |_: usize, g: &[f64]| {
        shifted_sphere(g)
    }));
    pop
}

/// The selection phase's bookkeeping, exactly, on real strategies
/// (rand/1 and best/1, F = 0.5, CR = 0.9): over a phase of three
/// generations every target is counted once a generation, in the phase;
/// the summed improvement of the winning trials telescopes to
/// `Σ_i (f_i before − f_i after)`; the counter reads 3 and the winner is
/// chosen at the phase's end; then the winner alone runs, counted after the
/// phase. The engine hands back its strategy entries as given.
#[test]
fn selection_phase_counts_and_improvements_add_up() {
    let np = 24;
    let entries = vec![
        StrategyEntry::new(Rand1 {}, 0.5, 0.9),
        StrategyEntry::new(Best1 {}, 0.5, 0.9),
    ];
    let plan = StrategyPlan::Phase {
        generations: 3,
        score: SelectionScore::Improvement,
    };
    let eng = DeEngine::new(entries, np, plan).unwrap();
    let names: Vec<String> = eng.entries().iter().map(|e| e.strategy.name()).collect();
    assert_eq!(names, ["DE/rand/1", "DE/best/1"]);
    for seed in 0..3 {
        let mut pop = sphere_population(np, seed);
        let before = pop.objectives.clone();
        let mut st = eng.state(np, 4).unwrap();
        let mut rng = metapf::rng::stream(seed, &[8]);
        let mut f = |_: usize, g: &[f64]| shifted_sphere(g);
        for g in 1..=3 {
            eng.generation(&mut st, &mut pop, &mut Evaluator::new(&mut f), &mut rng);
            assert_eq!(st.generations(), g);
        }
        let u = st.usage().clone();
        assert_eq!(u.uses_in_phase.iter().sum::<usize>(), 3 * np);
        assert!(u.uses_in_phase.iter().all(|&n| n > 0), "{u:?}");
        assert_eq!(u.uses_after, [0, 0]);
        assert_eq!((u.winner.is_some(), u.selected_at), (true, Some(3)));
        let gain: f64 = before.iter().zip(&pop.objectives).map(|(a, b)| a - b).sum();
        let scored: f64 = u.improvement_in_phase.iter().sum();
        assert!(
            gain > 0.0 && (gain - scored).abs() <= 1e-12 * gain,
            "{gain} vs {scored}"
        );
        for g in 4..=5 {
            eng.generation(&mut st, &mut pop, &mut Evaluator::new(&mut f), &mut rng);
            assert_eq!(st.generations(), g);
        }
        let after = &st.usage().uses_after;
        assert_eq!(after[u.winner.unwrap()], 2 * np);
        assert_eq!(after.iter().sum::<usize>(), 2 * np);
        assert_eq!(st.usage().uses_in_phase, u.uses_in_phase);
    }
}

/// A set of one strategy draws no strategy index: under a uniform plan or
/// a selection phase it gives the same bits as that strategy fixed.
#[test]
fn one_strategy_under_any_plan_is_that_strategy_fixed() {
    let np = 16;
    let entry = || vec![StrategyEntry::new(Rand1 {}, 0.7, 0.8)];
    let run = |plan: StrategyPlan| {
        let eng = DeEngine::new(entry(), np, plan).unwrap();
        let mut pop = sphere_population(np, 3);
        let mut st = eng.state(np, 4).unwrap();
        let mut rng = metapf::rng::stream(3, &[9]);
        let mut f = |_: usize, g: &[f64]| shifted_sphere(g);
        for _ in 0..6 {
            eng.generation(&mut st, &mut pop, &mut Evaluator::new(&mut f), &mut rng);
        }
        (pop.genomes, pop.objectives)
    };
    let fixed = run(StrategyPlan::Fixed(0));
    assert_eq!(run(StrategyPlan::Uniform), fixed);
    let phase = StrategyPlan::Phase {
        generations: 2,
        score: SelectionScore::SuccessRate,
    };
    assert_eq!(run(phase), fixed);
}

/// Each LDIF mutant is crossed with its own target: at `CR = 0` every
/// trial differs from its target's row in at most one gene, eq. 15's
/// `j_rand`, for each ranking (the literal one evaluates its difference
/// vectors before the trials).
#[test]
fn ldif_trials_cross_with_their_own_target() {
    let np = 8;
    for ranking in [
        DifferenceRanking::PairMean,
        DifferenceRanking::Leading,
        DifferenceRanking::Literal,
    ] {
        let entries = vec![StrategyEntry::new(Best1Ldif { ranking }, 0.5, 0.0)];
        let eng = DeEngine::new(entries, np, StrategyPlan::Fixed(0)).unwrap();
        let mut pop = sphere_population(np, 5);
        let mut st = eng.state(np, 4).unwrap();
        let mut rng = metapf::rng::stream(5, &[ranking as u64]);
        let mut moved = 0;
        for _ in 0..4 {
            let rows = pop.genomes.clone();
            let mut trials = Vec::new();
            let mut f = |r: usize, g: &[f64]| {
                trials.push((r, g.to_vec()));
                shifted_sphere(g)
            };
            eng.generation(&mut st, &mut pop, &mut Evaluator::new(&mut f), &mut rng);
            // the literal ranking evaluates difference vectors first: the
            // trials are the last np evaluations
            for (r, g) in &trials[trials.len() - np..] {
                let x = &rows[r * 4..r * 4 + 4];
                let differ = g.iter().zip(x).filter(|(a, b)| a != b).count();
                assert!(differ <= 1, "{ranking:?}: trial {r} {g:?} vs {x:?}");
                moved += differ;
            }
        }
        assert!(moved > 0, "{ranking:?}: no trial moved");
    }
}
