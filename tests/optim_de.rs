//! The DE engine against the paper's equations (section IV), the
//! strategies on the sphere, and the MDE selection phase.
#![allow(clippy::needless_range_loop)]

mod optim_common;

use metapf::num::wrap_angle;
use metapf::optim::algorithms::de::strategy::*;
use metapf::optim::algorithms::de::{
    DeEngine, MdeConfig, PhaseUnit, SelectionScore, StrategyEntry, StrategyPlan,
};
use metapf::optim::objective::Sphere;
use metapf::optim::{
    Evaluator, Limits, Param, SearchPopulation, WeightOptimizer, minimize, presets, repair_eq16,
};
use metapf::rng::stream;
use optim_common::{Bowls, run_once};
use rand::RngExt;
use std::f64::consts::PI;

fn sphere(_: usize, x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

fn population(np: usize, d: usize, lo: f64, hi: f64, seed: u64) -> SearchPopulation {
    let mut rng = stream(seed, &[1]);
    let mut p =
        SearchPopulation::uniform(&vec![lo; d], &vec![hi; d], np, &vec![false; d], &mut rng)
            .unwrap();
    p.evaluate_all(&mut Evaluator::new(&mut sphere));
    p
}

/// Runs one generation, returning every trial vector evaluated.
fn trials_of_one_generation(
    entries: &[StrategyEntry],
    pop: &mut SearchPopulation,
    seed: u64,
) -> Vec<Vec<f64>> {
    let mut seen = Vec::new();
    let mut obj = |_: usize, g: &[f64]| {
        seen.push(g.to_vec());
        sphere(0, g)
    };
    let eng = DeEngine::new(entries.to_vec(), pop.np, StrategyPlan::Fixed(0)).unwrap();

    let mut ev = eng.state(pop.np, pop.d).unwrap();
    eng.generation(
        &mut ev,
        pop,
        &mut Evaluator::new(&mut obj),
        &mut stream(seed, &[2]),
    );
    seen
}

/// Wilson–Hilferty approximation of the χ²(k) quantile for the standard
/// normal quantile `zp` (relative error < 1 % for k ≥ 10 in the tail used
/// here).
fn chi2_quantile(k: f64, zp: f64) -> f64 {
    let a = 2.0 / (9.0 * k);
    k * (1.0 - a + zp * a.sqrt()).powi(3)
}

/// Pearson's χ² of `counts` against equal expected counts.
fn pearson(counts: &[usize], total: usize) -> f64 {
    let e = total as f64 / counts.len() as f64;
    counts.iter().map(|&c| (c as f64 - e).powi(2) / e).sum()
}

#[test]
fn eq9_initialisation_is_uniform_in_the_box() {
    // Goodness of fit: each coordinate in 20 equal bins of its own box
    // (χ²(19)), and each pair of coordinates in a 5×5 grid (χ²(24):
    // independence as well as uniformity). The threshold is the χ² quantile
    // at 1 − 10⁻⁶ (z = 4.753), so over the 6 statistics a correct sampler
    // fails for fewer than 10⁻⁵ of seeds; the seed is fixed. A sampler
    // that is uniform only on average (e.g. squares its uniform, or uses
    // one box for every coordinate) fails by far.
    let (np, lo, hi) = (20_000, [-2.0, 10.0, -0.5], [6.0, 11.0, 0.5]);
    let mut rng = stream(1, &[1]);
    let p = SearchPopulation::uniform(&lo, &hi, np, &[false; 3], &mut rng).unwrap();
    let bin = |v: f64, j: usize, k: usize| (((v - lo[j]) / (hi[j] - lo[j])) * k as f64) as usize;
    for j in 0..3 {
        let col: Vec<f64> = (0..np).map(|i| p.row(i)[j]).collect();
        assert!(col.iter().all(|v| (lo[j]..hi[j]).contains(v)));
        let mut counts = vec![0; 20];
        col.iter().for_each(|&v| counts[bin(v, j, 20)] += 1);
        let chi2 = pearson(&counts, np);
        assert!(chi2 < chi2_quantile(19.0, 4.753), "dim {j}: χ² = {chi2}");
    }
    for (a, b) in [(0, 1), (0, 2), (1, 2)] {
        let mut counts = vec![0; 25];
        (0..np).for_each(|i| counts[5 * bin(p.row(i)[a], a, 5) + bin(p.row(i)[b], b, 5)] += 1);
        let chi2 = pearson(&counts, np);
        assert!(
            chi2 < chi2_quantile(24.0, 4.753),
            "dims {a},{b}: χ² = {chi2}"
        );
    }
}

#[test]
fn eq15_crossover_keeps_j_rand_even_with_cr_zero() {
    let entries = [StrategyEntry::new(Rand1 {}, 0.5, 0.0)];
    let mut pop = population(10, 5, -100.0, 100.0, 2);
    let before = pop.clone();
    let trials = trials_of_one_generation(&entries, &mut pop, 3);
    assert_eq!(trials.len(), 10);
    for (i, u) in trials.iter().enumerate() {
        let differing = u.iter().zip(before.row(i)).filter(|(a, b)| a != b).count();
        assert_eq!(
            differing, 1,
            "trial {i} must take exactly the j_rand gene from the mutant: {u:?}"
        );
    }
}

#[test]
fn eq10_trials_with_cr_one_are_mutants_from_distinct_indices() {
    // CR = 1 and a huge box: the trial is the eq. 10 mutant itself; find
    // the (r1, r2, r3) it came from: they must be distinct and != i.
    let f = 0.6;
    let entries = [StrategyEntry::new(Rand1 {}, f, 1.0)];
    let mut pop = population(8, 3, -1.0, 1.0, 4);
    // widen the box so that no repair happens
    let mut pop2 = SearchPopulation::from_genomes(
        pop.genomes.clone(),
        vec![-1e9; 3],
        vec![1e9; 3],
        &[false; 3],
    )
    .unwrap();
    pop2.evaluate_all(&mut Evaluator::new(&mut sphere));
    let before = pop2.clone();
    let trials = trials_of_one_generation(&entries, &mut pop2, 5);
    for (i, u) in trials.iter().enumerate() {
        let mut found = Vec::new();
        for r1 in 0..8 {
            for r2 in 0..8 {
                for r3 in 0..8 {
                    let m: Vec<f64> = (0..3)
                        .map(|j| before.row(r1)[j] + f * (before.row(r2)[j] - before.row(r3)[j]))
                        .collect();
                    if m == *u {
                        found.push((r1, r2, r3));
                    }
                }
            }
        }
        assert!(!found.is_empty(), "trial {i} is no eq. 10 mutant");
        assert!(
            found
                .iter()
                .any(|&(a, b, c)| a != b && b != c && a != c && a != i && b != i && c != i),
            "trial {i} from {found:?}"
        );
    }
    let _ = &mut pop;
}

#[test]
fn eq16_repair_is_exact_and_lands_inside() {
    let mut rng = stream(6, &[0]);
    for _ in 0..10_000 {
        let lo = rng.random::<f64>() * 10.0 - 5.0;
        let hi = lo + rng.random::<f64>() * 5.0;
        let x = lo + rng.random::<f64>() * (hi - lo);
        let u = rng.random::<f64>() * 40.0 - 20.0;
        let mut twin = rng.clone();
        let r = repair_eq16(u, x, lo, hi, &mut rng);
        assert!((lo..=hi).contains(&r), "{r} outside [{lo}, {hi}]");
        if u > hi {
            assert_eq!(r, hi + twin.random::<f64>() * (x - hi));
        } else if u < lo {
            assert_eq!(r, lo + twin.random::<f64>() * (x - lo));
        } else {
            assert_eq!(r, u);
            assert_eq!(
                rng.random::<u64>(),
                twin.random::<u64>(),
                "no random draw when inside"
            );
        }
    }
}

#[test]
fn eq16_repairs_the_angle_gene_too_across_the_seam() {
    // dimension 1 is an angle whose box [2.9, 3.4] straddles +π; the
    // objective pulls it toward 3.0 − 1.5 rad, far outside the box. Every
    // trial stays inside both boxes (the angle taken relative to the box
    // centre), is stored wrapped, and some cross the seam.
    let mut rng = stream(7, &[0]);
    let n = 30;
    let (lo, hi) = (2.9, 3.4);
    let genomes: Vec<f64> = (0..n)
        .flat_map(|_| {
            [
                rng.random::<f64>() * 2.0 - 1.0,
                wrap_angle(lo + rng.random::<f64>() * (hi - lo)),
            ]
        })
        .collect();
    let angles = [false, true];
    let mut pop =
        SearchPopulation::from_genomes(genomes, vec![-1.0, lo], vec![1.0, hi], &angles).unwrap();
    let target = 3.0 - 1.5;
    let mut f = |_: usize, g: &[f64]| (g[0] - 5.0).powi(2) + wrap_angle(g[1] - target).powi(2);
    pop.evaluate_all(&mut Evaluator::new(&mut f));
    let entries = [StrategyEntry::new(Rand1 {}, 2.0, 1.0)];
    let eng = DeEngine::new(entries.to_vec(), n, StrategyPlan::Fixed(0)).unwrap();

    let mut ev = eng.state(n, 2).unwrap();
    let mut all = Vec::new();
    let mut obj = |r: usize, g: &[f64]| {
        all.push([g[0], g[1]]);
        f(r, g)
    };
    for _ in 0..20 {
        eng.generation(&mut ev, &mut pop, &mut Evaluator::new(&mut obj), &mut rng);
    }
    let c = 0.5 * (lo + hi);
    assert!(all.iter().all(|g| (-1.0..=1.0).contains(&g[0])));
    assert!(all.iter().all(|g| g[1] > -PI && g[1] <= PI));
    assert!(
        all.iter()
            .all(|g| (lo..=hi).contains(&(c + wrap_angle(g[1] - c)))),
        "an angle trial left its box"
    );
    assert!(
        all.iter().any(|g| g[1] < 0.0),
        "some trials cross the seam and are stored as negative angles"
    );
    // the pull toward 1.5 rad drives the population to the box's lower edge
    let best = pop.row(pop.best())[1];
    assert!((best - lo).abs() < 0.02, "best heading {best}");
}

#[test]
fn eq17_selection_accepts_a_trial_no_worse_and_keeps_a_worse_one() {
    // Each target is replaced by its trial exactly when f(u) <= f(x)
    // (eq. 17), so a target never gets worse; checked against the trials
    // the engine evaluated. Both outcomes must occur (a selection that
    // never or always accepts fails).
    let f = |g: &[f64]| sphere(0, g) + (g[0] * 7.0).sin();
    for (k, s) in all_strategies().into_iter().enumerate() {
        let entries = [StrategyEntry {
            strategy: s,
            f: Param::Fixed(0.8),
            cr: Param::Fixed(0.9),
        }];
        let mut pop = population(12, 4, -5.0, 5.0, 10 + k as u64);
        pop.evaluate_all(&mut Evaluator::new(&mut |_: usize, g: &[f64]| f(g)));
        let eng = DeEngine::new(entries.to_vec(), 12, StrategyPlan::Fixed(0)).unwrap();

        let mut ev = eng.state(12, 4).unwrap();
        let mut rng = stream(11, &[k as u64]);
        let (mut accepted, mut kept) = (0, 0);
        for _ in 0..100 {
            let before = pop.clone();
            let mut seen: Vec<Vec<f64>> = Vec::new();
            let (improved, _) = eng.generation(
                &mut ev,
                &mut pop,
                &mut Evaluator::new(&mut |_: usize, g: &[f64]| {
                    seen.push(g.to_vec());
                    f(g)
                }),
                &mut rng,
            );
            let trials = &seen[seen.len() - 12..];
            let mut n = 0;
            for (i, u) in trials.iter().enumerate() {
                let (fu, fx) = (f(u), before.objectives[i]);
                if fu <= fx {
                    assert_eq!(pop.row(i), &u[..], "trial {i} no worse but not taken");
                    assert_eq!(pop.objectives[i], fu);
                    accepted += 1;
                    n += 1;
                } else {
                    assert_eq!(pop.row(i), before.row(i), "worse trial {i} taken");
                    assert_eq!(pop.objectives[i], fx);
                    kept += 1;
                }
            }
            assert_eq!(improved, n);
        }
        assert!(
            accepted > 50 && kept > 50,
            "strategy {k}: {accepted} accepted, {kept} kept"
        );
    }
}

fn all_strategies() -> Vec<Box<dyn MutationStrategy>> {
    builtin()
}

/// Budget for `f < 1e-6` on the 10-D sphere in [-5, 5]^10 with NP = 30,
/// F = 0.7, CR = 0.5: 20 000 evaluations for every strategy but rand/2,
/// which gets 30 000. (With F = 0.5, CR = 0.9 the greedy strategies —
/// best/1, current-to-best/1, the LDIF ones — converge prematurely at
/// NP = 30; that is DE, not a bug: see the `strategies` example.)
#[test]
fn every_strategy_solves_the_10d_sphere_within_its_budget() {
    for s in all_strategies() {
        let budget = if s.name() == "DE/rand/2" {
            30_000
        } else {
            20_000
        };
        let de = metapf::optim::algorithms::de::DeConfig {
            strategy: s.clone(),
            f: Param::Fixed(0.7),
            cr: Param::Fixed(0.5),
            np: 30,
            g_max: usize::MAX,
            ..Default::default()
        };
        for seed in 0..3 {
            let m = minimize(&de, &Sphere, &[(-5.0, 5.0); 10], seed, budget).unwrap();
            assert!(
                m.value < 1e-6,
                "{} seed {seed}: f = {} after {} evaluations",
                s.name(),
                m.value,
                m.evaluations
            );
            assert!(m.evaluations <= budget);
            assert!(
                m.trace.windows(2).all(|w| w[1] <= w[0]),
                "best-so-far is monotone"
            );
        }
    }
}

#[test]
fn mde_of_all_strategies_solves_the_sphere_in_f64_and_f32() {
    let mde = MdeConfig {
        strategies: all_strategies()
            .into_iter()
            .map(|strategy| StrategyEntry {
                strategy,
                f: 0.7.into(),
                cr: 0.5.into(),
            })
            .collect(),
        np: 30,
        g_max: usize::MAX,
        ..presets::mde_fastslam2()
    };
    let m = minimize(&mde, &Sphere, &[(-5.0, 5.0); 10], 1, 20_000).unwrap();
    assert!(m.value < 1e-6, "{}", m.value);
    assert_eq!(m.selected_at, Some(50));
    assert!(m.strategy.is_some());
    let m32 = minimize(&mde, &Sphere, &[(-5.0f32, 5.0f32); 10], 1, 20_000).unwrap();
    assert!(m32.value < 1e-6, "{}", m32.value);
}

/// The phase's bookkeeping only: that the winner is the right strategy is
/// checked in `tests/oracle_mde.rs`, with strategies of known quality.
#[test]
fn mde_selection_phase_uses_all_then_only_the_winner() {
    let entries = presets::mde_fastslam2().strategies;
    let np = 10;
    let mut pop = population(np, 3, -5.0, 5.0, 20);
    let plan = StrategyPlan::Phase {
        generations: 50,
        score: SelectionScore::Improvement,
    };
    let eng = DeEngine::new(entries.to_vec(), np, plan).unwrap();

    let mut ev = eng.state(np, 3).unwrap();
    let mut rng = stream(21, &[0]);
    for g in 0..120 {
        eng.generation(
            &mut ev,
            &mut pop,
            &mut Evaluator::new(&mut sphere),
            &mut rng,
        );
        let u = ev.usage();
        if g < 49 {
            assert!(u.winner.is_none());
        }
        if g == 49 {
            // the phase closes: every strategy was used and scored
            assert_eq!(u.uses_in_phase.iter().sum::<usize>(), 50 * np);
            assert!(
                u.uses_in_phase.iter().all(|&n| n > 0),
                "{:?}",
                u.uses_in_phase
            );
            let scores = u.scores(SelectionScore::Improvement);
            let w = u.winner.expect("winner chosen after 50 generations");
            assert!(scores.iter().all(|&s| s <= scores[w]));
            assert_eq!(u.selected_at, Some(50));
        }
    }
    let u = ev.usage();
    let w = u.winner.unwrap();
    assert_eq!(u.uses_after[w], 70 * np);
    assert!(
        u.uses_after
            .iter()
            .enumerate()
            .all(|(s, &n)| s == w || n == 0),
        "{:?}",
        u.uses_after
    );
}

#[test]
fn selection_phase_zero_draws_uniformly_forever() {
    let entries = presets::mde_fastslam2().strategies;
    let mut pop = population(10, 3, -5.0, 5.0, 22);
    let plan = StrategyPlan::Phase {
        generations: 0,
        score: SelectionScore::Improvement,
    };
    let eng = DeEngine::new(entries.to_vec(), 10, plan).unwrap();

    let mut ev = eng.state(10, 3).unwrap();
    let mut rng = stream(23, &[0]);
    for _ in 0..300 {
        eng.generation(
            &mut ev,
            &mut pop,
            &mut Evaluator::new(&mut sphere),
            &mut rng,
        );
    }
    let u = ev.usage();
    assert!(u.winner.is_none());
    assert_eq!(u.uses_after, vec![0, 0, 0]);
    // 3000 uniform draws over 3: each 1000 ± 26 (sd); 6 sd margin
    assert!(
        u.uses_in_phase.iter().all(|&n| (840..=1160).contains(&n)),
        "{:?}",
        u.uses_in_phase
    );
}

#[test]
fn success_rate_score_is_wins_per_use() {
    let entries = presets::mde_fastslam2().strategies;
    let mut pop = population(10, 3, -5.0, 5.0, 24);
    let plan = StrategyPlan::Phase {
        generations: 30,
        score: SelectionScore::SuccessRate,
    };
    let eng = DeEngine::new(entries.to_vec(), 10, plan).unwrap();

    let mut ev = eng.state(10, 3).unwrap();
    let mut rng = stream(25, &[0]);
    for _ in 0..30 {
        eng.generation(
            &mut ev,
            &mut pop,
            &mut Evaluator::new(&mut sphere),
            &mut rng,
        );
    }
    let u = ev.usage();
    let s = u.scores(SelectionScore::SuccessRate);
    for k in 0..3 {
        assert_eq!(s[k], u.wins_in_phase[k] as f64 / u.uses_in_phase[k] as f64);
    }
    let w = u.winner.unwrap();
    assert!(
        (0..3).all(|k| s[k] < s[w] || (s[k] == s[w] && k >= w)),
        "ties go to the lowest index"
    );
}

#[test]
fn mde_in_the_filter_reports_winner_and_per_population_usage() {
    let problem = Bowls::new(6, 3, 30);
    let mut mde = presets::mde_fastslam2();
    mde.g_max = 80;
    let out = run_once(&mut mde, &problem, &problem.starts.clone(), 1, 0);
    let sel = mde.last_selection().unwrap();
    assert_eq!(sel.populations.len(), 6);
    for u in &sel.populations {
        assert!(u.uses_in_phase.iter().all(|&n| n > 0));
        assert_eq!(u.uses_in_phase.iter().sum::<usize>(), 50 * 10);
        let w = u.winner.unwrap();
        assert_eq!(u.uses_after[w], 30 * 10);
        assert_eq!(u.uses_after.iter().sum::<usize>(), 30 * 10);
    }
    assert_eq!(out.report.generations, 80);
    assert_eq!(out.report.evaluations, 6 * (10 + 80 * 10));
    assert_eq!(out.report.selected_at(), Some(50));
    assert!(sel.names.contains(out.report.strategy.as_ref().unwrap()));
}

#[test]
fn mde_filter_steps_phase_locks_the_winner_until_reset() {
    let problem = Bowls::new(4, 3, 31);
    let mut mde = MdeConfig {
        phase_unit: PhaseUnit::FilterSteps,
        selection_phase: 3,
        g_max: 20,
        ..presets::mde_fastslam2()
    };
    let start = problem.starts.clone();
    let mut winner = None;
    for step in 0..6u64 {
        let out = run_once(&mut mde, &problem, &start, 2, step);
        let sel = mde.last_selection().unwrap();
        let acc = sel.accumulated.as_ref().unwrap();
        if step < 2 {
            assert_eq!(out.report.strategy, None);
            assert!(
                sel.populations
                    .iter()
                    .all(|u| u.uses_after.iter().all(|&n| n == 0))
            );
        } else {
            let w = acc.winner.unwrap();
            assert_eq!(
                acc.selected_at,
                Some(2),
                "selected at the end of filter step 2"
            );
            assert_eq!(out.report.selected_at(), Some(2));
            assert_eq!(out.report.strategy.as_deref(), Some(sel.names[w].as_str()));
            if let Some(prev) = winner {
                assert_eq!(prev, w, "the winner is kept");
            }
            winner = Some(w);
            if step > 2 {
                for u in &sel.populations {
                    assert_eq!(u.uses_in_phase.iter().sum::<usize>(), 0);
                    assert_eq!(u.uses_after[w], 20 * 10);
                }
            }
        }
        // accumulated uses during the phase cover 3 steps × 4 particles × 20 × 10
        if step >= 2 {
            assert_eq!(acc.uses_in_phase.iter().sum::<usize>(), 3 * 4 * 20 * 10);
        }
    }
    mde.reset();
    assert!(mde.last_selection().is_none());
    let out = run_once(&mut mde, &problem, &start, 2, 0);
    assert_eq!(
        out.report.strategy, None,
        "reset starts a new selection phase"
    );
}

#[test]
fn early_stop_reports_the_generations_used() {
    let mut de = presets::de_fastslam();
    de.g_max = 1000;
    de.early_stop = Some(metapf::optim::EarlyStop {
        tolerance: 1e-9,
        patience: 15,
    });
    let problem = Bowls::new(5, 3, 40);
    let out = run_once(&mut de, &problem, &problem.starts.clone(), 3, 0);
    assert!(
        out.report.generations < 1000 && out.report.generations >= 15,
        "{}",
        out.report.generations
    );
    // without early stop every population runs G_max
    de.early_stop = None;
    de.g_max = 40;
    let out = run_once(&mut de, &problem, &problem.starts.clone(), 3, 0);
    assert_eq!(out.report.generations, 40);
    assert_eq!(out.report.evaluations, 5 * (10 + 40 * 10));
    // minimize under a budget stops at the budget
    let mut de = presets::de_fastslam();
    de.g_max = usize::MAX;
    de.early_stop = Some(metapf::optim::EarlyStop {
        tolerance: 0.0,
        patience: 5,
    });
    let flat = |_: &[f64]| 1.0f64;
    let m = minimize(&de, &flat, &[(0.0, 1.0); 3], 0, 10_000).unwrap();
    assert_eq!(m.generations, 5, "a flat objective never improves");
    let _ = Limits {
        g_max: 1,
        max_evaluations: None,
        early_stop: None,
    };
}

#[test]
fn literal_ranking_costs_two_evaluations_per_mutant() {
    let mk = |r| MdeConfig {
        strategies: vec![StrategyEntry::new(
            Best1Ldif { ranking: r },
            Param::f1(),
            Param::cr1(),
        )],
        g_max: 7,
        ..presets::mde_fastslam2()
    };
    let problem = Bowls::new(3, 3, 41);
    let start = problem.starts.clone();
    let lit = run_once(&mut mk(DifferenceRanking::Literal), &problem, &start, 4, 0);
    assert_eq!(lit.report.evaluations, 3 * (10 + 7 * 10 * 3));
    for r in [DifferenceRanking::PairMean, DifferenceRanking::Leading] {
        let o = run_once(&mut mk(r), &problem, &start, 4, 0);
        assert_eq!(o.report.evaluations, 3 * (10 + 7 * 10));
    }
    // rankings change the search (different LDIF choices)
    let a = run_once(&mut mk(DifferenceRanking::PairMean), &problem, &start, 4, 0);
    let b = run_once(&mut mk(DifferenceRanking::Leading), &problem, &start, 4, 0);
    assert_ne!(a.genomes, b.genomes);
}

#[test]
fn np_too_small_for_a_strategy_is_an_error_not_a_panic() {
    let entries = [StrategyEntry::new(Rand2 {}, 0.5, 0.9)];
    let e = DeEngine::new(entries.to_vec(), 5, StrategyPlan::Fixed(0)).unwrap_err();
    assert!(e.to_string().contains("NP >= 6"), "{e}");
    let de = DeEngine::new(entries.to_vec(), 6, StrategyPlan::Fixed(0)).unwrap();
    assert!(de.state(5, 3).is_err() && de.state(6, 3).is_ok());
    // particle-set scope with too few particles
    let mut de = presets::de_fastslam();
    de.scope = metapf::optim::Scope::ParticleSet;
    let problem = Bowls::new(3, 2, 42);
    let mut g = problem.starts.clone();
    let mut objectives = vec![0.0; 3];
    let r = de.optimize(
        &problem,
        metapf::optim::Population {
            genomes: &mut g,
            objectives: &mut objectives,
        },
        metapf::optim::StepContext { seed: 0, step: 0 },
    );
    match r {
        Err(metapf::Error::InvalidConfig { field, .. }) => assert_eq!(field, "scope"),
        other => panic!("{other:?}"),
    }
}

/// A built-in strategy behind a wrapper that hides [`MutationStrategy::builtin`],
/// so the engine calls it through the trait object (as it calls a strategy
/// of another crate).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct Opaque(Box<dyn MutationStrategy>);

#[typetag::serde(name = "test/opaque")]
impl MutationStrategy for Opaque {
    fn name(&self) -> String {
        self.0.name()
    }
    fn vectors(&self) -> usize {
        self.0.vectors()
    }
    fn first_vector(&self) -> usize {
        self.0.first_vector()
    }
    fn evaluations_per_mutant(&self) -> usize {
        self.0.evaluations_per_mutant()
    }
    fn mutate(&self, ctx: &mut MutationContext<'_>, out: &mut [f64]) {
        self.0.mutate(ctx, out)
    }
}

/// Runs `generations` generations of `entries` under `plan` on a population
/// of `d` genes (the last one an angle), returning genomes, objectives, the
/// usage record and the state of the stream afterwards.
fn run_plan(
    entries: &[StrategyEntry],
    plan: StrategyPlan,
    d: usize,
    generations: usize,
) -> (Vec<u64>, Vec<u64>, String, u64) {
    let mut angles = vec![false; d];
    angles[d - 1] = true;
    let mut rng = stream(5, &[d as u64]);
    let (lo, hi) = (vec![-2.0; d], vec![3.0; d]);
    let mut pop = SearchPopulation::uniform(&lo, &hi, 12, &angles, &mut rng).unwrap();
    let mut obj = |_: usize, g: &[f64]| g.iter().map(|v| (v - 0.5).powi(2)).sum::<f64>();
    pop.evaluate_all(&mut Evaluator::new(&mut obj));
    let eng = DeEngine::new(entries.to_vec(), 12, plan).unwrap();

    let mut ev = eng.state(12, d).unwrap();
    for _ in 0..generations {
        eng.generation(&mut ev, &mut pop, &mut Evaluator::new(&mut obj), &mut rng);
    }
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    (
        bits(&pop.genomes),
        bits(&pop.objectives),
        format!("{:?}", ev.usage()),
        rng.random::<u64>(),
    )
}

#[test]
fn builtin_strategies_called_statically_equal_the_trait_object_path() {
    let pools = (
        Param::Pool(vec![0.3, 0.7, 1.1]),
        Param::Pool(vec![0.2, 0.9]),
    );
    for d in 1..=4 {
        for s in builtin() {
            assert!(s.builtin().is_some(), "{} is built in", s.name());
            let direct = [StrategyEntry {
                strategy: s.clone(),
                f: pools.0.clone(),
                cr: pools.1.clone(),
            }];
            let opaque = [StrategyEntry {
                strategy: Box::new(Opaque(s.clone())),
                f: pools.0.clone(),
                cr: pools.1.clone(),
            }];
            assert!(opaque[0].strategy.builtin().is_none());
            assert_eq!(
                run_plan(&direct, StrategyPlan::Fixed(0), d, 30),
                run_plan(&opaque, StrategyPlan::Fixed(0), d, 30),
                "{} at D = {d}",
                s.name()
            );
        }
        // the selection phase: every target draws one of several strategies
        let mix = |wrap: bool| -> Vec<StrategyEntry> {
            presets::mde_fastslam2()
                .strategies
                .into_iter()
                .map(|mut e| {
                    if wrap {
                        e.strategy = Box::new(Opaque(e.strategy));
                    }
                    e
                })
                .collect()
        };
        let plan = StrategyPlan::Phase {
            generations: 10,
            score: SelectionScore::default(),
        };
        assert_eq!(
            run_plan(&mix(false), plan, d, 30),
            run_plan(&mix(true), plan, d, 30),
            "MDE at D = {d}"
        );
    }
}

/// A strategy behind a wrapper that asks for whole generations
/// ([`MutationStrategy::by_generation`]) and mutates through the default
/// [`MutationStrategy::mutate_generation`], recording what it was handed.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct WholeGeneration(Box<dyn MutationStrategy>);

#[typetag::serde(name = "test/whole-generation")]
impl MutationStrategy for WholeGeneration {
    fn name(&self) -> String {
        self.0.name()
    }
    fn vectors(&self) -> usize {
        self.0.vectors()
    }
    fn first_vector(&self) -> usize {
        self.0.first_vector()
    }
    fn mutate(&self, ctx: &mut MutationContext<'_>, out: &mut [f64]) {
        self.0.mutate(ctx, out)
    }
    fn by_generation(&self) -> bool {
        true
    }
    fn mutate_generation(&self, ctx: &mut GenerationContext<'_>, out: &mut [f64]) {
        let np = ctx.objectives.len();
        assert!(
            ctx.targets.windows(2).all(|w| w[0] < w[1]),
            "targets ascending"
        );
        let first = self.first_vector() - 1;
        for (q, &i) in ctx.targets.iter().enumerate() {
            let r = &ctx.r[q * ctx.width + first..q * ctx.width + first + self.vectors()];
            assert!(r.iter().all(|&k| k != i && k < np), "{r:?} for target {i}");
            for a in 0..r.len() {
                assert!(r[a + 1..].iter().all(|&b| b != r[a]), "{r:?} distinct");
            }
        }
        let d = ctx.d;
        let mut scratch = vec![0.0; 2 * d];
        for q in 0..ctx.targets.len() {
            let mut c = ctx.target(q, &mut scratch);
            self.0.mutate(&mut c, &mut out[q * d..q * d + d]);
        }
    }
}

/// With `D = 1`, `CR = 1` and mutants that never leave the box, the trial
/// makes no draw after the mutant, so a by-generation strategy's run must
/// equal the per-target run to the bit: the engine handed every target its
/// own indices and `F`, and put every mutant in its own row.
#[test]
fn a_by_generation_strategy_gets_each_targets_indices_and_f() {
    for s in builtin() {
        let run = |strategy: Box<dyn MutationStrategy>| {
            let mut rng = stream(8, &[1]);
            let genomes: Vec<f64> = (0..12).map(|k| (k as f64 - 5.5) * 0.01).collect();
            let mut pop =
                SearchPopulation::from_genomes(genomes, vec![-100.0], vec![100.0], &[false])
                    .unwrap();
            let mut obj = |_: usize, g: &[f64]| (g[0] - 0.3).powi(2);
            pop.evaluate_all(&mut Evaluator::new(&mut obj));
            let entry = StrategyEntry {
                strategy,
                f: Param::Pool(vec![0.2, 0.5, 0.8]),
                cr: Param::Fixed(1.0),
            };
            let eng = DeEngine::new(vec![entry], 12, StrategyPlan::Fixed(0)).unwrap();
            let mut st = eng.state(12, 1).unwrap();
            for _ in 0..20 {
                eng.generation(&mut st, &mut pop, &mut Evaluator::new(&mut obj), &mut rng);
            }
            let bits: Vec<u64> = pop.genomes.iter().map(|v| v.to_bits()).collect();
            (bits, rng.random::<u64>())
        };
        if s.evaluations_per_mutant() > 0 {
            continue;
        }
        let direct = run(s.clone());
        let whole = run(Box::new(WholeGeneration(s.clone())));
        assert_eq!(direct, whole, "{}", s.name());
    }
}

/// In MDE's uniform phase a by-generation strategy beside per-target ones
/// gets exactly the targets that drew it; the run is reproducible and
/// every trial stays in its box.
#[test]
fn a_by_generation_strategy_beside_per_target_ones() {
    let run = || {
        let entries = vec![
            StrategyEntry::new(Rand1 {}, 0.5, 0.9),
            StrategyEntry::new(WholeGeneration(Box::new(Best2 {})), 0.5, 0.9),
            StrategyEntry::new(CurrentToBest1 {}, 0.5, 0.9),
        ];
        run_plan(&entries, StrategyPlan::Uniform, 3, 30)
    };
    let (g, f, usage, next) = run();
    assert_eq!((g.clone(), f.clone(), usage.clone(), next), run());
    assert!(g.iter().all(|&b| {
        let v = f64::from_bits(b);
        (-PI..=PI).contains(&v) || (-2.0..=3.0).contains(&v)
    }));
    assert!(f.iter().all(|&b| f64::from_bits(b).is_finite()));
}

/// The by-generation path crosses each mutant with its own target: at
/// `CR = 0` and `D = 4` every trial differs from its target's row in at
/// most one gene, eq. 15's `j_rand` (at `D = 1` or `CR = 1`, as above, the
/// target's row is never read).
#[test]
fn a_by_generation_strategy_crosses_with_its_own_target() {
    for s in builtin() {
        if s.evaluations_per_mutant() > 0 {
            continue;
        }
        let entry = StrategyEntry {
            strategy: Box::new(WholeGeneration(s.clone())),
            f: Param::Fixed(0.5),
            cr: Param::Fixed(0.0),
        };
        let eng = DeEngine::new(vec![entry], 12, StrategyPlan::Fixed(0)).unwrap();
        let mut rng = stream(9, &[4]);
        let (lo, hi) = (vec![-2.0; 4], vec![3.0; 4]);
        let mut pop = SearchPopulation::uniform(&lo, &hi, 12, &[false; 4], &mut rng).unwrap();
        let mut obj = |_: usize, g: &[f64]| g.iter().map(|v| (v - 0.5).powi(2)).sum::<f64>();
        pop.evaluate_all(&mut Evaluator::new(&mut obj));
        let mut st = eng.state(12, 4).unwrap();
        let mut moved = 0;
        for _ in 0..5 {
            let rows = pop.genomes.clone();
            let mut trials = Vec::new();
            let mut f = |r: usize, g: &[f64]| {
                trials.push((r, g.to_vec()));
                obj(r, g)
            };
            eng.generation(&mut st, &mut pop, &mut Evaluator::new(&mut f), &mut rng);
            assert_eq!(trials.len(), 12);
            for (r, g) in &trials {
                let x = &rows[r * 4..r * 4 + 4];
                let differ = g.iter().zip(x).filter(|(a, b)| a != b).count();
                assert!(differ <= 1, "{}: trial {r} {g:?} vs {x:?}", s.name());
                moved += differ;
            }
        }
        assert!(moved > 0, "{}: no trial moved", s.name());
    }
}
