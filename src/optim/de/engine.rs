//! The DE generation (section IV.A): mutation (eqs. 10–14, 18), binomial
//! crossover (eq. 15), bound repair (eq. 16) and greedy selection (eq. 17),
//! with the multi-strategy bookkeeping of section IV.B.
//!
//! One [`Evolver`] serves single-strategy DE, multi-strategy DE, the filter
//! stage (both population scopes) and plain function minimisation: there is
//! no second copy of the DE loop. Its buffers are allocated once per
//! population; a generation allocates nothing.

use super::StrategyEntry;
use super::selection::{StrategyPlan, StrategyUsage};
use super::strategy::{Builtin, MutationContext};
use crate::error::{Error, Result};
use crate::optim::search::{
    Limits, PopulationObjective, SearchPopulation, Spent, below, repair_gene, repair_keeps,
    run_generations, sanitize,
};
use crate::rng::Rng;
use rand::RngExt;

/// What a run of generations did.
///
/// The exact exit: when a generation leaves every genome of the population
/// bitwise identical (and the target inside every row's box, and the
/// strategy in use maps identical vectors to themselves for every `F` of its
/// pool), no later generation can change the population: every mutant
/// equals the target, so every trial does, it evaluates to the target's own
/// objective value and eq. 17 keeps it. The remaining generations are then
/// counted but not computed, which gives the same population and the same
/// [`StrategyUsage`] as computing them. It applies only once no generation
/// can be scored any more (a single strategy, or an MDE winner already
/// locked): during a selection phase the skipped random strategy draws
/// would change the scores. It assumes the objective is a function of
/// (row, genome), as everywhere in this crate.
///
/// `generations` and `evaluations` describe the run as defined by
/// [`Limits`] (a literal `G_max = 1000` run reports 1000), `skipped` how
/// many of those generations were not computed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RunStats {
    /// Generations run, the skipped ones included.
    pub generations: usize,
    /// Objective evaluations spent by the generations (trial vectors, plus
    /// the difference vectors of a `literal` LDIF ranking), a skipped
    /// generation counting those it would have spent; the initial
    /// evaluation of the population is not included.
    pub evaluations: usize,
    /// Of `generations`, those skipped by the exact exit.
    pub skipped: usize,
    /// Why the run stopped.
    pub termination: crate::optim::Termination,
    /// The last generation (counted from 1) that lowered the best
    /// objective; 0 when none did.
    pub last_improvement: usize,
}

/// Per-strategy facts the generation loop needs, read once.
#[derive(Debug, Clone, Copy)]
struct EntryMeta {
    /// Random vectors drawn (`k`).
    vectors: usize,
    /// Slots below the first one (`first_vector − 1`).
    skip: usize,
    /// Evaluations a mutant costs besides its trial.
    extra: usize,
    /// The strategy by value when it is a built-in one (called statically).
    builtin: Option<Builtin>,
}

/// The DE engine for one population of `NP` genomes of length `D`.
///
/// ```
/// use metapf::optim::de::{Evolver, StrategyEntry, StrategyPlan};
/// use metapf::optim::{Limits, SearchPopulation};
/// use metapf::optim::de::strategy::Rand1;
/// use metapf::rng::stream;
///
/// let entries = [StrategyEntry::new(Rand1 {}, 0.5, 0.9)];
/// let mut rng = stream(1, &[0]);
/// let mut pop = SearchPopulation::uniform(&[-5.0; 3], &[5.0; 3], 20, &[false; 3], &mut rng)?;
/// let mut sphere = |_: usize, x: &[f64]| x.iter().map(|v| v * v).sum::<f64>();
/// pop.evaluate_all(&mut sphere);
/// let mut de = Evolver::new(&entries, 20, 3, StrategyPlan::Fixed(0))?;
/// let limits = Limits { g_max: 300, max_evaluations: None, early_stop: None };
/// let stats = de.run(&mut pop, &mut sphere, &mut rng, limits, None);
/// assert_eq!(stats.generations, 300);
/// assert!(pop.fitness[pop.best()] < 1e-8);
/// # Ok::<(), metapf::Error>(())
/// ```
#[derive(Debug)]
pub struct Evolver<'a> {
    entries: &'a [StrategyEntry],
    meta: Vec<EntryMeta>,
    plan: StrategyPlan,
    np: usize,
    d: usize,
    trials: Vec<f64>,
    trial_fit: Vec<f64>,
    used: Vec<usize>,
    scratch: Vec<f64>,
    usage: StrategyUsage,
    generation: usize,
    r: Vec<usize>,
    extra_evaluations: usize,
    exact_exit: bool,
}

impl<'a> Evolver<'a> {
    /// An engine for `NP = np` genomes of length `d` using `entries`
    /// according to `plan`. Errors when a strategy needs more distinct
    /// vectors than the population has (`NP >= k + 1`), when `entries` is
    /// empty, or when the plan names a strategy that does not exist.
    pub fn new(
        entries: &'a [StrategyEntry],
        np: usize,
        d: usize,
        plan: StrategyPlan,
    ) -> Result<Self> {
        if entries.is_empty() {
            return Err(Error::config(
                "strategies",
                "at least one mutation strategy is needed",
            ));
        }
        if d == 0 {
            return Err(Error::input("genome", "genome dimension D is 0"));
        }
        if let StrategyPlan::Fixed(s) = plan
            && s >= entries.len()
        {
            return Err(Error::config(
                "strategies",
                format!("strategy {s} does not exist ({} given)", entries.len()),
            ));
        }
        check_population(entries, np, "np")?;
        let meta = entries
            .iter()
            .map(|e| EntryMeta {
                vectors: e.strategy.vectors(),
                skip: e.strategy.first_vector().saturating_sub(1),
                extra: e.strategy.evaluations_per_mutant(),
                builtin: e.strategy.builtin(),
            })
            .collect::<Vec<_>>();
        let slots = meta.iter().map(|m| m.skip + m.vectors).max().unwrap_or(0);
        let extra_evaluations = meta.iter().map(|m| m.extra).max().unwrap_or(0);
        Ok(Self {
            entries,
            meta,
            plan,
            np,
            d,
            trials: vec![0.0; np * d],
            trial_fit: vec![0.0; np],
            used: vec![0; np],
            scratch: vec![0.0; 2 * d],
            usage: StrategyUsage::new(entries.len()),
            generation: 0,
            r: vec![0; slots],
            extra_evaluations,
            exact_exit: true,
        })
    }

    /// With `false`, every generation is computed even after the
    /// population has reached a fixed point (see [`RunStats`]); the result
    /// is the same, only slower. Default `true`.
    pub fn with_exact_exit(mut self, on: bool) -> Self {
        self.exact_exit = on;
        self
    }

    /// Generations run so far.
    pub fn generations(&self) -> usize {
        self.generation
    }

    /// How each strategy was used and scored so far.
    pub fn usage(&self) -> &StrategyUsage {
        &self.usage
    }

    /// Consumes the engine, returning its usage record.
    pub fn into_usage(self) -> StrategyUsage {
        self.usage
    }

    /// The strategy every target must use this generation, or `None` when
    /// each target draws one uniformly; and whether the generation lies in
    /// the selection phase (its results are scored).
    #[inline]
    fn active(&self) -> (Option<usize>, bool) {
        match self.plan {
            StrategyPlan::Fixed(s) => (Some(s), false),
            StrategyPlan::Uniform => (None, true),
            StrategyPlan::Phase { generations, .. } => match self.usage.winner {
                Some(w) => (Some(w), false),
                None if generations == 0 => (None, true),
                None => (None, self.generation < generations),
            },
        }
    }

    /// One generation `G → G+1` on `pop` (already evaluated); returns the
    /// number of targets replaced by their trial and the objective
    /// evaluations spent. Every target `x_i`:
    /// picks its strategy (during a selection phase, uniformly), draws the
    /// distinct indices its strategy needs (all `≠ i`), draws `F` and `CR`
    /// from their pools, ranks LDIF/HDIF if needed, builds the mutant, then
    /// the trial by eq. 15 and repairs it by eq. 16 (every gene, angles
    /// relative to their box centre, see [`repair_gene`]). The
    /// trials are evaluated together; each replaces its target when
    /// `f(u) <= f(x)` (eq. 17). `x_best` is the best of generation `G`.
    ///
    /// Eq. 16 is applied to the genes the trial takes from the mutant; a
    /// gene taken from the target is the target's own value (inside the
    /// box whenever the target is).
    ///
    /// # Panics
    /// When `pop` does not have this engine's `NP` and `D`.
    pub fn generation<O: PopulationObjective + ?Sized>(
        &mut self,
        pop: &mut SearchPopulation,
        obj: &mut O,
        rng: &mut Rng,
    ) -> (usize, usize) {
        assert!(
            pop.np == self.np && pop.d == self.d,
            "population is {}x{}, engine {}x{}",
            pop.np,
            pop.d,
            self.np,
            self.d
        );
        let (fixed, in_phase) = self.active();
        // The generator works on a local copy of the stream (not behind
        // the caller's reference, so it need not be reloaded after every
        // store) and, for the common genome lengths, on a constant `D`:
        // the same code specialised, the same draws in the same order.
        let mut local = rng.clone();
        let mut evaluations = match self.d {
            3 => self.make_trials(pop, obj, &mut local, fixed, 3),
            2 => self.make_trials(pop, obj, &mut local, fixed, 2),
            d => self.make_trials(pop, obj, &mut local, fixed, d),
        };
        *rng = local;
        let d = self.d;
        obj.evaluate_rows(&self.trials, d, &mut self.trial_fit);
        sanitize(&mut self.trial_fit);
        evaluations += self.np;
        // eq. 17: greedy selection, ties go to the trial
        let mut improved = 0;
        let usage = &mut self.usage;
        for (i, (&fu, &s)) in self.trial_fit.iter().zip(&self.used).enumerate() {
            let fx = pop.fitness[i];
            let wins = fu <= fx;
            if in_phase {
                usage.uses_in_phase[s] += 1;
                if wins {
                    usage.wins_in_phase[s] += 1;
                    usage.improvement_in_phase[s] += if fx == fu { 0.0 } else { fx - fu };
                }
            } else {
                usage.uses_after[s] += 1;
            }
            if wins {
                pop.genomes[i * d..i * d + d].copy_from_slice(&self.trials[i * d..i * d + d]);
                pop.fitness[i] = fu;
                improved += 1;
            }
        }
        self.generation += 1;
        if let StrategyPlan::Phase { generations, score } = self.plan
            && generations > 0
            && self.generation == generations
            && self.usage.winner.is_none()
        {
            self.usage.select_winner(score, generations);
        }
        (improved, evaluations)
    }

    /// The trial vectors of one generation into `self.trials` (their
    /// strategies into `self.used`), every target using strategy `fixed`
    /// or drawing one; returns the evaluations the strategies spent.
    /// `d == self.d`, passed so that an inlined call with a constant
    /// specialises the loops.
    #[inline(always)]
    fn make_trials<O: PopulationObjective + ?Sized>(
        &mut self,
        pop: &SearchPopulation,
        obj: &mut O,
        rng: &mut Rng,
        fixed: Option<usize>,
        d: usize,
    ) -> usize {
        let np = self.np;
        let n_strategies = self.entries.len();
        let best = pop.best();
        let mut evaluations = 0;
        let has_angles = pop.angles.iter().any(|&a| a);
        let angles: &[bool] = if has_angles { &pop.angles } else { &[] };
        let ang = &pop.angles[..d];
        let g = &pop.genomes[..np * d];
        let fit = &pop.fitness[..np];
        let used = &mut self.used[..np];
        let trials = &mut self.trials[..np * d];
        let (entries, metas) = (self.entries, &self.meta[..]);
        let (slots, scratch) = (&mut self.r[..], &mut self.scratch[..d]);
        let shared_box = pop.shared_bounds();
        for i in 0..np {
            let s = match fixed {
                Some(s) => s,
                None if n_strategies == 1 => 0,
                None => below(rng, n_strategies),
            };
            used[i] = s;
            let entry = &entries[s];
            let meta = metas[s];
            // x_r{first}.., distinct, != i, once per target; the slots
            // before the strategy's first vector are unused (the target)
            let r = &mut slots[..meta.skip + meta.vectors];
            let (below_first, drawn) = r.split_at_mut(meta.skip);
            below_first.fill(i);
            for n in 0..drawn.len() {
                drawn[n] = loop {
                    let c = below(rng, np);
                    if c != i && drawn[..n].iter().all(|&q| q != c) {
                        break c;
                    }
                };
            }
            let f = entry.f.draw(rng);
            let cr = entry.cr.draw(rng);
            let u = &mut trials[i * d..i * d + d];
            let mut objective = |g: &[f64]| obj.evaluate(i, g);
            let mut ctx = MutationContext {
                genomes: g,
                fitness: fit,
                d,
                angles,
                target: i,
                best,
                r,
                f,
                rng,
                objective: Some(&mut objective),
                scratch,
                evaluations: 0,
            };
            match &meta.builtin {
                Some(b) => b.mutate(&mut ctx, u),
                None => entry.strategy.mutate(&mut ctx, u),
            }
            evaluations += ctx.evaluations;
            let x = &g[i * d..i * d + d];
            // eq. 15: binomial crossover, gene j_rand always from the mutant
            // (CR >= 1: every gene from the mutant, no draws); then eq. 16:
            // bound repair of the mutant genes toward the target (a gene
            // taken from the target is the target's own value), the heading
            // included: relative to its box centre, wrapped when stored
            let j_rand = if d > 1 { below(rng, d) } else { 0 };
            let all = cr >= 1.0;
            let (lo, hi) = shared_box.unwrap_or_else(|| pop.bounds(i));
            let (lo, hi) = (&lo[..d], &hi[..d]);
            for j in 0..d {
                if !all && j != j_rand && rng.random::<f64>() > cr {
                    u[j] = x[j];
                } else {
                    u[j] = repair_gene(u[j], x[j], lo[j], hi[j], has_angles && ang[j], rng);
                }
            }
        }
        evaluations
    }

    /// When `pop` is a fixed point of every later generation (see
    /// [`RunStats`]): the strategy they would all use, and the evaluations
    /// each would spend.
    fn fixed_point(&mut self, pop: &SearchPopulation) -> Option<(usize, usize)> {
        let s = match self.plan {
            StrategyPlan::Fixed(s) => s,
            StrategyPlan::Phase { .. } => self.usage.winner?,
            StrategyPlan::Uniform => return None,
        };
        let (np, d) = (self.np, self.d);
        let x = pop.row(0);
        if !pop.genomes[..np * d]
            .chunks_exact(d)
            .all(|row| same_bits(row, x))
        {
            return None;
        }
        // the trial genes taken from the mutant (= x) must survive eq. 16
        // repair (angles: relative to the box, then wrapped) unchanged, in
        // every row's box
        for i in 0..np {
            let (lo, hi) = pop.bounds(i);
            for j in 0..d {
                if !repair_keeps(x[j], lo[j], hi[j], pop.angles[j]) {
                    return None;
                }
            }
        }
        let angles: &[bool] = if pop.angles.iter().any(|&a| a) {
            &pop.angles
        } else {
            &[]
        };
        // every row is x, so any indices give x_r = x_best = x_i = x (and
        // an LDIF ranking picks between two zero differences)
        let entry = &self.entries[s];
        let meta = self.meta[s];
        let r = &mut self.r[..meta.skip + meta.vectors];
        r.fill(0);
        let (v, scratch) = self.scratch.split_at_mut(d);
        let mut rng = crate::rng::stream(0, &[]);
        let mut constant = |_: &[f64]| 0.0;
        for &f in entry.f.values() {
            let mut ctx = MutationContext {
                genomes: &pop.genomes[..np * d],
                fitness: &pop.fitness[..np],
                d,
                angles,
                target: 0,
                best: 0,
                r,
                f,
                rng: &mut rng,
                objective: Some(&mut constant),
                scratch,
                evaluations: 0,
            };
            entry.strategy.mutate(&mut ctx, v);
            if !same_bits(v, x) {
                return None;
            }
        }
        Some((s, np * (1 + meta.extra)))
    }

    /// Runs generations on `pop` (already evaluated) until `limits` stop
    /// it; with `trace`, pushes the best objective after each generation.
    /// Stops computing at a fixed point (the exact exit, see [`RunStats`]).
    pub fn run<O: PopulationObjective + ?Sized>(
        &mut self,
        pop: &mut SearchPopulation,
        obj: &mut O,
        rng: &mut Rng,
        limits: Limits,
        trace: Option<&mut Vec<f64>>,
    ) -> RunStats {
        let per_generation = self.np * (1 + self.extra_evaluations);
        let mut locked = None;
        let ran = run_generations(pop, limits, per_generation, trace, |pop| {
            let evaluations = self.generation(pop, obj, rng).1;
            let fixed = if self.exact_exit {
                self.fixed_point(pop)
            } else {
                None
            };
            locked = fixed.map(|(s, _)| s);
            Spent {
                evaluations,
                then_fixed: fixed.map(|(_, e)| e),
            }
        });
        // the skipped generations' bookkeeping, as `generation` would do it
        // (after the selection phase: every target uses the locked strategy)
        if let Some(s) = locked {
            self.generation += ran.skipped;
            self.usage.uses_after[s] += self.np * ran.skipped;
        }
        RunStats {
            generations: ran.generations,
            evaluations: ran.evaluations,
            skipped: ran.skipped,
            termination: ran.termination,
            last_improvement: ran.last_improvement,
        }
    }
}

/// Bitwise equality of two vectors.
#[inline]
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Checks `NP >= k + 1` for every entry; the error names
/// `strategies[s].strategy` (or `strategy` for a single one) and `field`.
pub(crate) fn check_population(entries: &[StrategyEntry], np: usize, field: &str) -> Result<()> {
    for (s, e) in entries.iter().enumerate() {
        let k = e.strategy.vectors();
        if np < k + 1 {
            let which = if entries.len() == 1 {
                String::new()
            } else {
                format!(" (strategies[{s}])")
            };
            return Err(Error::config(
                field,
                format!(
                    "{} needs {k} distinct vectors besides the target, so NP >= {}; got NP = {np}{which}",
                    e.strategy.name(),
                    k + 1
                ),
            ));
        }
    }
    Ok(())
}
