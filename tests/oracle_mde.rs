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
