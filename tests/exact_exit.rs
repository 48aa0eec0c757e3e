//! The exact exit of the DE generation loop: once a population is a bitwise
//! fixed point its remaining generations are counted but not computed, and
//! everything comes out bit-identical to computing them.

mod slam_common;

use metapf::Result;
use metapf::optim::Engine;
use metapf::optim::algorithms::de::strategy::{Best1Ldif, DifferenceRanking, Rand1};
use metapf::optim::algorithms::de::{DeConfig, DeEngine, MdeConfig, StrategyEntry, StrategyPlan};
use metapf::optim::engine::search;
use metapf::optim::presets::{de_fastslam, mde_fastslam2};
use metapf::optim::{
    Evaluator, GenomeProblem, Limits, OptimReport, Population, SearchPopulation, StepContext,
    Termination, WeightOptimizer,
};
use metapf::rng::stream;
use metapf::slam::config::{Algorithm, SlamConfig};
use metapf::slam::run::{RunResult, run};
use metapf::slam::simulation::sim::SimConfig;
use serde::{Deserialize, Serialize};
use slam_common::{cfg, truncated};
use std::sync::{Arc, Mutex};

/// Everything a step reported, with the skipped count and the fixed-point
/// terminations taken out (what may differ, see [`as_if_computed`]), and
/// the skipped count.
type Calls = Arc<Mutex<Vec<(String, usize)>>>;

/// DE or MDE, recording each step's report (and MDE's per-population
/// strategy records) so that two runs can be compared step by step.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Spy {
    de: Option<DeConfig>,
    mde: Option<MdeConfig>,
    #[serde(skip)]
    calls: Calls,
}

#[typetag::serde(name = "test-spy")]
impl WeightOptimizer for Spy {
    fn name(&self) -> String {
        "spy".into()
    }
    fn validate(&self) -> Result<()> {
        Ok(())
    }
    fn reset(&mut self) {
        if let Some(m) = &mut self.mde {
            m.reset();
        }
    }
    fn optimize(
        &mut self,
        p: &dyn GenomeProblem,
        pop: Population<'_>,
        ctx: StepContext,
    ) -> Result<OptimReport> {
        let (r, selection) = match (&mut self.de, &mut self.mde) {
            (Some(de), _) => (de.optimize(p, pop, ctx)?, String::new()),
            (_, Some(mde)) => {
                let r = mde.optimize(p, pop, ctx)?;
                (r, format!("{:?}", mde.last_selection()))
            }
            _ => unreachable!(),
        };
        let mut shown = r.clone();
        as_if_computed(&mut shown);
        self.calls
            .lock()
            .unwrap()
            .push((format!("{shown:?} {selection}"), r.skipped_generations));
        Ok(r)
    }
}

/// What a report says with the exit off: nothing skipped, and a search
/// that stopped at a fixed point ran its `G_max` generations (the runs
/// here have no early stop, so that is how every search ends).
fn as_if_computed(r: &mut OptimReport) {
    r.skipped_generations = 0;
    let counts = std::mem::take(&mut r.termination);
    for (t, n) in counts {
        assert!(
            matches!(t, Termination::FixedPoint | Termination::MaxGenerations),
            "{t:?}"
        );
        r.count_termination(Termination::MaxGenerations, n);
    }
}

fn untimed(mut r: RunResult) -> String {
    r.wall_time_s = 0.0;
    r.optimizer.iter_mut().for_each(as_if_computed);
    serde_json::to_string(&r).unwrap()
}

/// One FastSLAM 2.0 run with the spy; the result as JSON and the calls.
fn fastslam(spy: Spy) -> (String, Vec<(String, usize)>) {
    let calls = spy.calls.clone();
    let log = truncated(&SimConfig::paper(), 4, 120);
    let c = SlamConfig {
        optimizer: Some(Box::new(spy)),
        ..cfg(10, 4)
    };
    let r = untimed(run(&Algorithm::FastSlam2, &log, &c).unwrap());
    let calls = calls.lock().unwrap().clone();
    (r, calls)
}

fn compare(with: Spy, without: Spy) {
    let (r_with, c_with) = fastslam(with);
    let (r_without, c_without) = fastslam(without);
    assert_eq!(r_with, r_without);
    assert_eq!(c_with.len(), c_without.len());
    assert!(!c_with.is_empty());
    for ((a, _), (b, s)) in c_with.iter().zip(&c_without) {
        assert_eq!(a, b);
        assert_eq!(*s, 0, "nothing skipped with the exit off");
    }
    // the exit must actually have fired, or the comparison shows nothing
    let skipped: usize = c_with.iter().map(|c| c.1).sum();
    assert!(skipped > 0, "no generation skipped");
}

#[test]
fn de_fastslam_at_g_max_1000_is_bit_identical_with_the_exit() {
    let spy = |exit| Spy {
        de: Some(DeConfig {
            exact_exit: exit,
            ..de_fastslam()
        }),
        mde: None,
        calls: Calls::default(),
    };
    compare(spy(true), spy(false));
}

#[test]
fn mde_fastslam2_at_g_max_1000_is_bit_identical_with_the_exit() {
    let spy = |exit| Spy {
        de: None,
        mde: Some(MdeConfig {
            exact_exit: exit,
            ..mde_fastslam2()
        }),
        calls: Calls::default(),
    };
    compare(spy(true), spy(false));
}

#[test]
fn the_engine_counts_skipped_generations_as_run() {
    // DE collapses onto the representable point nearest the minimum: the
    // population becomes bitwise one genome; population, usage, trace and
    // counts must match
    // rand/1, and best/1 with the literal LDIF ranking, which spends two
    // more evaluations a target (the skipped generations must count them)
    // (8 and 8 · 3 evaluations a generation)
    for (entry, per) in [
        (StrategyEntry::new(Rand1 {}, 0.4, 0.8), 8),
        (
            StrategyEntry::new(
                Best1Ldif {
                    ranking: DifferenceRanking::Literal,
                },
                0.4,
                0.8,
            ),
            24,
        ),
    ] {
        engine_counts_skipped_generations_as_run(entry, per);
    }
}

fn engine_counts_skipped_generations_as_run(entry: StrategyEntry, per: usize) {
    let entries = [entry];
    let limits = Limits {
        g_max: 3000,
        max_evaluations: Some(20_000),
        early_stop: None,
    };
    let go = |exit| {
        let mut rng = stream(3, &[1]);
        let mut pop =
            SearchPopulation::uniform(&[-1.0; 2], &[1.0; 2], 8, &[false, true], &mut rng).unwrap();
        let mut bowl = |_: usize, x: &[f64]| x.iter().map(|v| (v - 0.3).powi(2)).sum::<f64>();
        pop.evaluate_all(&mut Evaluator::new(&mut bowl));
        let de = DeEngine::new(entries.to_vec(), 8, StrategyPlan::Fixed(0))
            .unwrap()
            .with_exact_exit(exit);
        let mut trace = Vec::new();
        let r = search(
            &de,
            &mut pop,
            &mut Evaluator::new(&mut bowl),
            &mut rng,
            limits,
            Some(&mut trace),
        )
        .unwrap();
        (pop, r.extra, trace, r.stats)
    };
    let (a, b) = (go(true), go(false));
    assert_eq!(a.0, b.0);
    assert_eq!((&a.1, &a.2), (&b.1, &b.2));
    assert_eq!(
        (a.3.generations, a.3.evaluations),
        (b.3.generations, b.3.evaluations)
    );
    // the evaluation budget stops both at the same generation
    let de = DeEngine::new(entries.to_vec(), 8, StrategyPlan::Fixed(0)).unwrap();
    assert_eq!(de.evaluations_per_generation(8), per);
    assert_eq!(
        b.3.generations,
        20_000 / per,
        "{per} evaluations a generation"
    );
    assert!(a.3.skipped > 0 && b.3.skipped == 0);
}

/// A population that starts as one genome is a fixed point at once, also
/// when it has fewer rows than genes (NP = 4 < D = 6): the exit skips
/// every generation, and the result is the one computed without it.
#[test]
fn a_population_of_one_genome_exits_at_once_whatever_its_shape() {
    let entries = [StrategyEntry::new(Rand1 {}, 0.5, 0.9)];
    let limits = Limits {
        g_max: 50,
        max_evaluations: None,
        early_stop: None,
    };
    let go = |exit| {
        let genome = [0.1, -0.2, 0.3, 0.0, 0.5, -0.4];
        let genomes = genome.repeat(4);
        let mut pop =
            SearchPopulation::from_genomes(genomes, vec![-1.0; 6], vec![1.0; 6], &[false; 6])
                .unwrap();
        let mut bowl = |_: usize, x: &[f64]| x.iter().map(|v| v * v).sum::<f64>();
        pop.evaluate_all(&mut Evaluator::new(&mut bowl));
        let de = DeEngine::new(entries.to_vec(), 4, StrategyPlan::Fixed(0))
            .unwrap()
            .with_exact_exit(exit);
        let mut rng = stream(4, &[2]);
        let r = search(
            &de,
            &mut pop,
            &mut Evaluator::new(&mut bowl),
            &mut rng,
            limits,
            None,
        )
        .unwrap();
        (pop, r.extra, r.stats)
    };
    let (a, b) = (go(true), go(false));
    assert_eq!((&a.0, &a.1), (&b.0, &b.1));
    assert_eq!(
        (a.2.generations, a.2.evaluations),
        (b.2.generations, b.2.evaluations)
    );
    assert_eq!(b.2.generations, 50);
    assert!(
        a.2.skipped > 0 && b.2.skipped == 0,
        "{} skipped",
        a.2.skipped
    );
}
