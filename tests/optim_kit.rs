//! The conformance kit (`optim::testing`) on deliberately broken
//! optimisers, written as a user would write them (an `Engine` and its
//! configuration): each is caught, with a message that names its fault,
//! and the same optimiser with the fault fixed passes.
//!
//! 1. wrong evaluation count (two candidates per row, one counted);
//! 2. no repair at all;
//! 3. clamping instead of eq. 16 repair;
//! 4. real genes left unrepaired while the angle is repaired;
//! 5. a genome stored with a stale objective;
//! 6. (besides) an angle repaired into its box but not wrapped.

use metapf::optim::prelude::*;
use metapf::optim::testing::{BoxRule, KitOptions, check_optimizer, check_optimizer_with};
use metapf::optim::{below, presets, repair_eq16, store_gene, unwrap_to_box};
use metapf::rand::RngExt;
use std::borrow::Cow;
use std::cell::Cell;
use std::panic::{self, AssertUnwindSafe};
use std::sync::Once;

/// What the kit says about `opt`: `Err(message)` when it panics, `Ok`
/// when it passes. The panic is not printed.
fn kit(opt: &dyn WeightOptimizer, options: &KitOptions<'_>) -> std::result::Result<(), String> {
    thread_local!(static QUIET: Cell<bool> = const { Cell::new(false) });
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if !QUIET.with(Cell::get) {
                previous(info);
            }
        }));
    });
    QUIET.with(|q| q.set(true));
    let r = panic::catch_unwind(AssertUnwindSafe(|| check_optimizer_with(opt, options)));
    QUIET.with(|q| q.set(false));
    r.map_err(|e| {
        e.downcast_ref::<String>()
            .cloned()
            .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default()
    })
}

fn kit_default(opt: &dyn WeightOptimizer) -> std::result::Result<(), String> {
    kit(opt, &KitOptions::default())
}

/// The kit's message for `opt`, which must fail it.
fn failure(opt: &dyn WeightOptimizer) -> String {
    match kit_default(opt) {
        Ok(()) => panic!("{} passed the kit", opt.name()),
        Err(m) => {
            if std::env::var_os("KIT_SHOW").is_some() {
                eprintln!("----\n{m}");
            }
            m
        }
    }
}

/// The configuration every engine below shares: `NP`, `G_max` and
/// whether the deliberate fault is in.
macro_rules! optimiser {
    ($t:ident, $tag:literal) => {
        #[derive(Debug, Clone, Serialize, Deserialize)]
        struct $t {
            np: usize,
            g_max: usize,
            bug: bool,
        }

        impl $t {
            fn new(bug: bool) -> Self {
                Self {
                    np: 8,
                    g_max: 10,
                    bug,
                }
            }
        }

        impl $t {
            fn settings(&self) -> RunSettings {
                RunSettings::new(Scope::PerParticle, self.g_max, None)
            }
        }

        #[typetag::serde(name = $tag)]
        impl WeightOptimizer for $t {
            fn name(&self) -> String {
                format!("{}{}", $tag, if self.bug { " (broken)" } else { "" })
            }
            fn validate(&self) -> Result<()> {
                self.settings().check(self)
            }
            fn optimize(
                &mut self,
                p: &dyn GenomeProblem,
                pop: Population<'_>,
                ctx: StepContext,
            ) -> Result<OptimReport> {
                Ok(run_scoped(&*self, self.settings(), p, pop, ctx)?.0)
            }
            fn searcher(&self) -> Option<Searcher<'_>> {
                Some(Searcher::new(Cow::Borrowed(self), self.settings().limits))
            }
        }
    };
}

/// A (1+1)-ES step for row `i`: every gene `x + σ·width·U(−1, 1)`, then
/// `repair(u, x, lo, hi, angle, rng)`, into `u`.
fn es_trial(
    pop: &SearchPopulation,
    i: usize,
    u: &mut [f64],
    rng: &mut Rng,
    repair: impl Fn(f64, f64, f64, f64, bool, &mut Rng) -> f64,
) {
    let (lo, hi) = pop.bounds(i);
    for j in 0..pop.d {
        let x = pop.row(i)[j];
        let step = 0.3 * (hi[j] - lo[j]) * (2.0 * rng.random::<f64>() - 1.0);
        u[j] = repair(x + step, x, lo[j], hi[j], pop.angles[j], rng);
    }
}

/// A DE/rand/1/bin trial for row `i` (`F = 0.6`, `CR = 0.9`), each mutant
/// gene through `repair(v, x, lo, hi, angle, rng)`, into `u`.
fn de_trial(
    pop: &SearchPopulation,
    i: usize,
    u: &mut [f64],
    rng: &mut Rng,
    repair: impl Fn(f64, f64, f64, f64, bool, &mut Rng) -> f64,
) {
    let (np, d) = (pop.np, pop.d);
    let mut r = [0usize; 3];
    for k in 0..3 {
        r[k] = loop {
            let c = below(rng, np);
            if c != i && !r[..k].contains(&c) {
                break c;
            }
        };
    }
    let j_rand = below(rng, d);
    let (lo, hi) = pop.bounds(i);
    for j in 0..d {
        let a = pop.angles[j];
        let x = pop.row(i)[j];
        if j != j_rand && rng.random::<f64>() > 0.9 {
            u[j] = x;
            continue;
        }
        let v = pop.row(r[0])[j] + 0.6 * diff(pop.row(r[1])[j], pop.row(r[2])[j], a);
        u[j] = repair(v, x, lo[j], hi[j], a, rng);
    }
}

/// Greedy replacement of row `i` by the trial `u` of objective `fu`.
fn keep_if_no_worse(pop: &mut SearchPopulation, i: usize, u: &[f64], fu: f64) {
    if fu <= pop.objectives[i] {
        pop.set_row(i, u, fu);
    }
}

/// The `Engine` of an optimiser with one trial per row: for each row `i`,
/// `$trial` writes the trial into `u` (with `$s` the configuration), and
/// `$keep` decides with its objective `fu` what the row keeps (by default
/// the trial when it is no worse). Engines 2 to 6 differ only there; 1 is
/// written out in full.
macro_rules! one_trial_engine {
    ($t:ident, |$s:ident, $pop:ident, $i:ident, $u:ident, $rng:ident| $trial:block) => {
        one_trial_engine!(
            $t,
            |$s, $pop, $i, $u, $rng| $trial,
            keep | _this,
            pop,
            i,
            u,
            fu | {
                keep_if_no_worse(pop, i, u, fu);
            }
        );
    };
    ($t:ident, |$s:ident, $pop:ident, $i:ident, $u:ident, $rng:ident| $trial:block,
     keep |$ks:ident, $kp:ident, $ki:ident, $ku:ident, $kf:ident| $keep:block) => {
        impl Engine for $t {
            type State = Vec<f64>;
            type Extra = ();
            fn population_size(&self) -> usize {
                self.np
            }
            fn start(&self, pop: &SearchPopulation) -> Result<Vec<f64>> {
                Ok(vec![0.0; pop.d])
            }
            fn step(
                &self,
                u: &mut Vec<f64>,
                pop: &mut SearchPopulation,
                obj: &mut Evaluator<'_>,
                rng: &mut Rng,
            ) -> Generation {
                for i in 0..pop.np {
                    {
                        let ($s, $pop, $i, $u, $rng) = (self, &*pop, i, &mut u[..], &mut *rng);
                        $trial
                    }
                    let fu = obj.evaluate(i, u);
                    let ($ks, $kp, $ki, $ku, $kf) = (self, &mut *pop, i, &u[..], fu);
                    $keep
                }
                Generation::spent(pop.np)
            }
            fn finish(&self, _: Vec<f64>, _: &SearchStats) {}
        }
    };
}

// 1. Two (1+1)-ES candidates per row, the better one kept; broken: the
//    generation reports NP evaluations instead of 2·NP.
optimiser!(TwoCandidates, "kit-two-candidates");

impl Engine for TwoCandidates {
    type State = [Vec<f64>; 2];
    type Extra = ();
    fn population_size(&self) -> usize {
        self.np
    }
    fn evaluations_per_generation(&self, np: usize) -> usize {
        2 * np
    }
    fn start(&self, pop: &SearchPopulation) -> Result<[Vec<f64>; 2]> {
        Ok([vec![0.0; pop.d], vec![0.0; pop.d]])
    }
    fn step(
        &self,
        [u, w]: &mut [Vec<f64>; 2],
        pop: &mut SearchPopulation,
        obj: &mut Evaluator<'_>,
        rng: &mut Rng,
    ) -> Generation {
        for i in 0..pop.np {
            es_trial(pop, i, u, rng, repair_gene);
            es_trial(pop, i, w, rng, repair_gene);
            let (fu, fw) = (obj.evaluate(i, u), obj.evaluate(i, w));
            if fu <= fw {
                keep_if_no_worse(pop, i, u, fu);
            } else {
                keep_if_no_worse(pop, i, w, fw);
            }
        }
        Generation::spent(if self.bug { pop.np } else { 2 * pop.np })
    }
    fn finish(&self, _: [Vec<f64>; 2], _: &SearchStats) {}
}

// 2. A (1+1)-ES; broken: the step is taken as it is, no repair, no wrap.
optimiser!(Unrepaired, "kit-unrepaired");

one_trial_engine!(Unrepaired, |this, pop, i, u, rng| {
    if this.bug {
        es_trial(pop, i, u, rng, |u, _, _, _, _, _| u);
    } else {
        es_trial(pop, i, u, rng, repair_gene);
    }
});

// 3. DE/rand/1/bin; broken: mutant genes are clamped into the box
//    (`clamp_gene`) instead of repaired by eq. 16.
optimiser!(Clamping, "kit-clamping");

one_trial_engine!(Clamping, |this, pop, i, u, rng| {
    if this.bug {
        de_trial(pop, i, u, rng, |v, _, lo, hi, a, _| {
            clamp_gene(v, lo, hi, a).0
        });
    } else {
        de_trial(pop, i, u, rng, repair_gene);
    }
});

// 4. DE/rand/1/bin; broken: only the angle (the heading) is repaired, the
//    real genes are taken as the mutant gives them.
optimiser!(HeadingOnly, "kit-heading-only");

one_trial_engine!(HeadingOnly, |this, pop, i, u, rng| {
    de_trial(pop, i, u, rng, |v, x, lo, hi, a, rng| {
        if this.bug && !a {
            v
        } else {
            repair_gene(v, x, lo, hi, a, rng)
        }
    });
});

// 5. A (1+1)-ES; broken: an accepted trial's genome is stored but its
//    objective is not (the row keeps the objective of the genome before).
optimiser!(StaleObjective, "kit-stale-objective");

one_trial_engine!(
    StaleObjective,
    |_this, pop, i, u, rng| {
        es_trial(pop, i, u, rng, repair_gene);
    },
    keep | this,
    pop,
    i,
    u,
    fu | {
        if fu <= pop.objectives[i] {
            if this.bug {
                let d = pop.d;
                pop.genomes[i * d..(i + 1) * d].copy_from_slice(u);
            } else {
                pop.set_row(i, u, fu);
            }
        }
    }
);

// 6. A (1+1)-ES repairing by eq. 16 relative to the box; broken: the
//    repaired angle is stored as it is, not wrapped to (-π, π].
optimiser!(Unwrapped, "kit-unwrapped");

one_trial_engine!(Unwrapped, |this, pop, i, u, rng| {
    es_trial(pop, i, u, rng, |u, x, lo, hi, a, rng| {
        let r = repair_eq16(
            unwrap_to_box(u, lo, hi, a),
            unwrap_to_box(x, lo, hi, a),
            lo,
            hi,
            rng,
        );
        if this.bug { r } else { store_gene(r, a) }
    });
});

/// Asserts that `msg` names a particle, a gene where `gene`, and none of
/// the other faults.
fn names_only(msg: &str, fault: &str, gene: bool) {
    assert!(msg.contains(fault), "expected {fault:?} in:\n{msg}");
    assert!(msg.contains("particle "), "no particle named in:\n{msg}");
    if gene {
        assert!(msg.contains("gene "), "no gene named in:\n{msg}");
    }
    for other in [
        "wrong evaluation count",
        "outside their particle's box",
        "clamped onto their bound",
        "not wrapped",
        "stale objective",
    ] {
        if !fault.contains(other) && !other.contains(fault) {
            assert!(
                !msg.contains(other),
                "{other:?} named besides {fault:?}:\n{msg}"
            );
        }
    }
}

#[test]
fn a_wrong_evaluation_count_is_caught() {
    assert_eq!(kit_default(&TwoCandidates::new(false)), Ok(()));
    let msg = failure(&TwoCandidates::new(true));
    // 6 particles × (NP = 8 initial + 10 generations × 16 candidates)
    assert!(
        msg.ends_with(
            "wrong evaluation count: the report says 528 evaluations, the objective was called 1008 times"
        ),
        "{msg}"
    );
}

#[test]
fn no_repair_at_all_is_caught() {
    assert_eq!(kit_default(&Unrepaired::new(false)), Ok(()));
    let msg = failure(&Unrepaired::new(true));
    // nothing is repaired, nor is the angle wrapped: both are named
    assert!(msg.contains("outside their particle's box"), "{msg}");
    assert!(
        msg.contains("no gene is kept in its box (no repair)"),
        "{msg}"
    );
    assert!(
        msg.contains("is an angle outside (-π, π]: not wrapped"),
        "{msg}"
    );
    for other in ["wrong evaluation count", "clamped", "stale"] {
        assert!(!msg.contains(other), "{other:?} named:\n{msg}");
    }
    for j in 0..3 {
        assert!(msg.contains(&format!("\n  gene {j} (")), "gene {j}: {msg}");
    }
}

#[test]
fn clamping_instead_of_eq16_is_caught() {
    assert_eq!(kit_default(&Clamping::new(false)), Ok(()));
    let msg = failure(&Clamping::new(true));
    names_only(
        &msg,
        "clamped onto their bound instead of repaired by eq. 16",
        true,
    );
    assert!(msg.contains("lies exactly on its"), "{msg}");
    // the same optimiser passes when it declares that it clamps
    let declared = KitOptions {
        box_rule: Some(BoxRule::Clamp),
        ..KitOptions::default()
    };
    assert_eq!(kit(&Clamping::new(true), &declared), Ok(()));
}

#[test]
fn real_genes_unrepaired_with_the_angle_repaired_is_caught() {
    assert_eq!(kit_default(&HeadingOnly::new(false)), Ok(()));
    let msg = failure(&HeadingOnly::new(true));
    names_only(&msg, "outside their particle's box", true);
    assert!(
        msg.contains("the real genes 0, 1 are not repaired (the angle gene 2 is)"),
        "{msg}"
    );
    assert!(!msg.contains("\n  gene 2 ("), "{msg}");
}

#[test]
fn a_stale_objective_stored_with_a_genome_is_caught() {
    assert_eq!(kit_default(&StaleObjective::new(false)), Ok(()));
    let msg = failure(&StaleObjective::new(true));
    names_only(&msg, "stale objective stored with the final genome", false);
    assert!(msg.contains("evaluates to"), "{msg}");
}

#[test]
fn an_unwrapped_angle_is_named_as_unwrapped_not_as_outside_its_box() {
    assert_eq!(kit_default(&Unwrapped::new(false)), Ok(()));
    let msg = failure(&Unwrapped::new(true));
    names_only(&msg, "is an angle outside (-π, π]: not wrapped", true);
    assert!(msg.contains("gene 2 = "), "{msg}");
    assert!(!msg.contains("outside its box"), "{msg}");
}

#[test]
fn the_builtins_pass_under_their_documented_rule_and_pso_is_told_from_eq16() {
    let mut pso = presets::pso();
    pso.g_max = 20;
    let mut ga = presets::ga();
    ga.g_max = 20;
    assert_eq!(kit_default(&pso), Ok(()));
    assert_eq!(kit_default(&ga), Ok(()));
    assert_eq!(kit_default(&presets::de_mc()), Ok(()));
    let mut de = presets::de_fastslam();
    de.g_max = 20;
    assert_eq!(kit_default(&de), Ok(()));
    // PSO clamps by design: checked as an eq. 16 optimiser it is named a clamp
    let eq16 = KitOptions {
        box_rule: Some(BoxRule::Repair),
        ..KitOptions::default()
    };
    let msg = kit(&pso, &eq16).unwrap_err();
    assert!(msg.contains("clamped onto their bound"), "{msg}");
    // DE-MC has no box: checked as a bounded move it leaves the box
    let msg = kit(&presets::de_mc(), &eq16).unwrap_err();
    assert!(msg.contains("outside their particle's box"), "{msg}");
    // the documented entry point is the same as the default options; the
    // paper's DE at its full G_max = 1000 (long enough to converge onto the
    // bounds where the optima lie outside the box) passes too
    check_optimizer(&de, &[]);
    check_optimizer(&presets::de_fastslam(), &[]);
    check_optimizer(&presets::mde_fastslam2(), &[]);
}
