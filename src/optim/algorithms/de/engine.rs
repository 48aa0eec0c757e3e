//! The DE generation (section IV.A): mutation (eqs. 10–14, 18), binomial
//! crossover (eq. 15), bound repair (eq. 16) and greedy selection (eq. 17),
//! with the multi-strategy bookkeeping of section IV.B.
//!
//! One [`DeEngine`] (an [`Engine`]) serves single-strategy DE,
//! multi-strategy DE, the filter stage (both population scopes) and plain
//! function minimisation: there is no second copy of the DE loop. Its
//! buffers ([`DeState`]) are allocated once per population; a generation
//! allocates nothing, unless a by-generation strategy takes part (its
//! targets' indices and `F` are gathered into vectors for its one call).
//!
//! The exact exit is described on [`DeEngine`].

use super::StrategyEntry;
use super::selection::{StrategyPlan, StrategyUsage};
use super::strategy::{Builtin, GenerationContext, MutationContext};
use crate::error::{Error, Result};
use crate::optim::engine::{Engine, Generation, SearchStats};
use crate::optim::search::{
    Evaluator, SearchPopulation, below, repair_gene, repair_keeps, sanitize,
};
use crate::rng::Rng;
use rand::RngExt;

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
    /// The strategy mutates a whole generation in one call.
    by_generation: bool,
}

/// The DE engine (an [`Engine`]): the strategy entries, the plan that says
/// which of them each target uses, `NP` of a per-particle population and
/// whether the exact exit is on.
///
/// The exact exit: when a generation leaves every genome of the population
/// bitwise identical (and the target inside every row's box, and the
/// strategy in use maps identical vectors to themselves for every `F` of its
/// pool), no later generation can change the population: every mutant
/// equals the target, so every trial does, it evaluates to the target's own
/// objective value and eq. 17 keeps it. [`DeEngine::step`] then reports a
/// fixed point and [`crate::optim::engine::search`] counts the remaining
/// generations without computing them, which gives the same population and
/// the same [`StrategyUsage`] as computing them. It applies only once no
/// generation can be scored any more (a single strategy, or an MDE winner
/// already locked): during a selection phase the skipped random strategy
/// draws would change the scores. It assumes the objective is a function of
/// (row, genome), as everywhere in this crate.
///
/// ```
/// use metapf::optim::algorithms::de::{DeEngine, StrategyEntry, StrategyPlan};
/// use metapf::optim::engine::search;
/// use metapf::optim::{Evaluator, Limits, SearchPopulation};
/// use metapf::optim::algorithms::de::strategy::Rand1;
/// use metapf::rng::stream;
///
/// let de = DeEngine::new(vec![StrategyEntry::new(Rand1 {}, 0.5, 0.9)], 20, StrategyPlan::Fixed(0))?;
/// let mut rng = stream(1, &[0]);
/// let mut pop = SearchPopulation::uniform(&[-5.0; 3], &[5.0; 3], 20, &[false; 3], &mut rng)?;
/// let mut sphere = |_: usize, x: &[f64]| x.iter().map(|v| v * v).sum::<f64>();
/// pop.evaluate_all(&mut Evaluator::new(&mut sphere));
/// let limits = Limits { g_max: 300, max_evaluations: None, early_stop: None };
/// let r = search(&de, &mut pop, &mut Evaluator::new(&mut sphere), &mut rng, limits, None)?;
/// assert_eq!(r.stats.generations, 300);
/// assert!(pop.objectives[pop.best()] < 1e-8);
/// # Ok::<(), metapf::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct DeEngine {
    entries: Vec<StrategyEntry>,
    meta: Vec<EntryMeta>,
    plan: StrategyPlan,
    np: usize,
    slots: usize,
    extra_evaluations: usize,
    exact_exit: bool,
}

/// What one DE population keeps between generations: the trial buffers
/// (allocated once), the strategy record and the generation count.
#[derive(Debug, Clone)]
pub struct DeState {
    np: usize,
    d: usize,
    trials: Vec<f64>,
    trial_fit: Vec<f64>,
    used: Vec<usize>,
    scratch: Vec<f64>,
    r: Vec<usize>,
    usage: StrategyUsage,
    generation: usize,
    /// The strategy of the fixed point the last generation reached.
    locked: Option<usize>,
    /// Targets of by-generation strategies, deferred to after the
    /// generation's draws (empty unless such a strategy is in use).
    deferred: Deferred,
}

/// The targets whose mutants a by-generation strategy makes in one call
/// ([`super::strategy::MutationStrategy::by_generation`]): for each, its
/// row, strategy, `F`, `CR` and random-vector slots.
#[derive(Debug, Clone, Default)]
struct Deferred {
    targets: Vec<usize>,
    strategy: Vec<usize>,
    f: Vec<f64>,
    cr: Vec<f64>,
    r: Vec<usize>,
    mutants: Vec<f64>,
}

impl DeState {
    /// Generations run so far (those skipped by the exact exit are added
    /// by [`Engine::finish`]).
    pub fn generations(&self) -> usize {
        self.generation
    }

    /// How each strategy was used and scored so far.
    pub fn usage(&self) -> &StrategyUsage {
        &self.usage
    }
}

impl DeEngine {
    /// An engine using `entries` according to `plan`, for per-particle
    /// populations of `NP = np`. Errors when `entries` is empty, when the
    /// plan names a strategy that does not exist, or when a strategy needs
    /// more distinct vectors than `NP` has (`NP >= k + 1`).
    pub fn new(entries: Vec<StrategyEntry>, np: usize, plan: StrategyPlan) -> Result<Self> {
        let engine = Self::unchecked(entries, np, plan);
        engine.check_entries()?;
        check_population(&engine.entries, np, "np")?;
        Ok(engine)
    }

    /// The engine without the checks of [`DeEngine::new`]; they run again
    /// when a search starts.
    pub(crate) fn unchecked(entries: Vec<StrategyEntry>, np: usize, plan: StrategyPlan) -> Self {
        let meta = entries
            .iter()
            .map(|e| EntryMeta {
                vectors: e.strategy.vectors(),
                skip: e.strategy.first_vector().saturating_sub(1),
                extra: e.strategy.evaluations_per_mutant(),
                builtin: e.strategy.builtin(),
                by_generation: e.strategy.by_generation(),
            })
            .collect::<Vec<_>>();
        let slots = meta.iter().map(|m| m.skip + m.vectors).max().unwrap_or(0);
        let extra_evaluations = meta.iter().map(|m| m.extra).max().unwrap_or(0);
        Self {
            entries,
            meta,
            plan,
            np,
            slots,
            extra_evaluations,
            exact_exit: true,
        }
    }

    /// With `false`, every generation is computed even after the
    /// population has reached a fixed point (the exact exit, see [`DeEngine`]);
    /// the result is the same, only slower. Default `true`.
    pub fn with_exact_exit(mut self, on: bool) -> Self {
        self.exact_exit = on;
        self
    }

    /// A fresh state for a population of `np` genomes of length `d` (what
    /// [`Engine::start`] gives), for driving [`DeEngine::generation`] by
    /// hand. Errors as [`DeEngine::new`] does, and when `d == 0`.
    pub fn state(&self, np: usize, d: usize) -> Result<DeState> {
        self.check_entries()?;
        if d == 0 {
            return Err(Error::input("genome", "genome dimension D is 0"));
        }
        check_population(&self.entries, np, "np")?;
        Ok(DeState {
            np,
            d,
            trials: vec![0.0; np * d],
            trial_fit: vec![0.0; np],
            used: vec![0; np],
            scratch: vec![0.0; 2 * d],
            r: vec![0; self.slots],
            usage: StrategyUsage::new(self.entries.len()),
            generation: 0,
            locked: None,
            deferred: Deferred::default(),
        })
    }

    /// The strategy entries.
    pub fn entries(&self) -> &[StrategyEntry] {
        &self.entries
    }

    pub(crate) fn check_entries(&self) -> Result<()> {
        if self.entries.is_empty() {
            return Err(Error::config(
                "strategies",
                "at least one mutation strategy is needed",
            ));
        }
        if let StrategyPlan::Fixed(s) = self.plan
            && s >= self.entries.len()
        {
            return Err(Error::config(
                "strategies",
                format!("strategy {s} does not exist ({} given)", self.entries.len()),
            ));
        }
        for e in &self.entries {
            e.strategy.validate()?;
        }
        Ok(())
    }

    /// The strategy every target must use this generation, or `None` when
    /// each target draws one uniformly; and whether the generation lies in
    /// the selection phase (its results are scored).
    #[inline]
    fn active(&self, st: &DeState) -> (Option<usize>, bool) {
        match self.plan {
            StrategyPlan::Fixed(s) => (Some(s), false),
            StrategyPlan::Uniform => (None, true),
            StrategyPlan::Phase { generations, .. } => match st.usage.winner {
                Some(w) => (Some(w), false),
                None if generations == 0 => (None, true),
                None => (None, st.generation < generations),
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
    /// This is [`Engine::step`] without the exact exit's fixed-point test.
    ///
    /// # Panics
    /// When `pop` does not have the `NP` and `D` that `st` was started with.
    pub fn generation(
        &self,
        st: &mut DeState,
        pop: &mut SearchPopulation,
        obj: &mut Evaluator<'_>,
        rng: &mut Rng,
    ) -> (usize, usize) {
        assert!(
            pop.np == st.np && pop.d == st.d,
            "population is {}x{}, engine state {}x{}",
            pop.np,
            pop.d,
            st.np,
            st.d
        );
        let (fixed, in_phase) = self.active(st);
        // The generator works on a local copy of the stream (not behind
        // the caller's reference, so it need not be reloaded after every
        // store) and, for the common genome lengths, on a constant `D`:
        // the same code specialised, the same draws in the same order.
        let mut local = rng.clone();
        let mut evaluations = match st.d {
            3 => self.make_trials(st, pop, obj, &mut local, fixed, 3),
            2 => self.make_trials(st, pop, obj, &mut local, fixed, 2),
            d => self.make_trials(st, pop, obj, &mut local, fixed, d),
        };
        *rng = local;
        let d = st.d;
        obj.evaluate_rows(&st.trials, d, &mut st.trial_fit);
        sanitize(&mut st.trial_fit);
        evaluations += st.np;
        // eq. 17: greedy selection, ties go to the trial
        let mut improved = 0;
        let usage = &mut st.usage;
        for (i, (&fu, &s)) in st.trial_fit.iter().zip(&st.used).enumerate() {
            let fx = pop.objectives[i];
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
                pop.genomes[i * d..i * d + d].copy_from_slice(&st.trials[i * d..i * d + d]);
                pop.objectives[i] = fu;
                improved += 1;
            }
        }
        st.generation += 1;
        if let StrategyPlan::Phase { generations, score } = self.plan
            && generations > 0
            && st.generation == generations
            && st.usage.winner.is_none()
        {
            st.usage.select_winner(score, generations);
        }
        (improved, evaluations)
    }

    /// The trial vectors of one generation into `st.trials` (their
    /// strategies into `st.used`), every target using strategy `fixed`
    /// or drawing one; returns the evaluations the strategies spent.
    /// `d == st.d`, passed so that an inlined call with a constant
    /// specialises the loops.
    #[inline(always)]
    fn make_trials(
        &self,
        st: &mut DeState,
        pop: &SearchPopulation,
        obj: &mut Evaluator<'_>,
        rng: &mut Rng,
        fixed: Option<usize>,
        d: usize,
    ) -> usize {
        let np = st.np;
        let n_strategies = self.entries.len();
        let best = pop.best();
        let mut evaluations = 0;
        let has_angles = pop.angles.iter().any(|&a| a);
        let angles: &[bool] = if has_angles { &pop.angles } else { &[] };
        let ang = &pop.angles[..d];
        let g = &pop.genomes[..np * d];
        let fit = &pop.objectives[..np];
        let used = &mut st.used[..np];
        let trials = &mut st.trials[..np * d];
        let (entries, metas) = (&self.entries[..], &self.meta[..]);
        let (slots, scratch) = (&mut st.r[..], &mut st.scratch[..d]);
        let shared_box = pop.shared_bounds();
        let slot_width = self.slots;
        let deferred = &mut st.deferred;
        deferred.targets.clear();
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
            if meta.by_generation {
                // mutated, crossed and repaired after the loop, in one call
                defer(deferred, i, s, f, cr, r, slot_width);
                continue;
            }
            let u = &mut trials[i * d..i * d + d];
            let mut objective = |g: &[f64]| obj.evaluate(i, g);
            let mut ctx = MutationContext {
                genomes: g,
                objectives: fit,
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
            let (lo, hi) = shared_box.unwrap_or_else(|| pop.bounds(i));
            cross_and_repair(u, x, &lo[..d], &hi[..d], ang, has_angles, cr, rng);
        }
        if !deferred.targets.is_empty() {
            self.by_generation(deferred, pop, trials, angles, best, slot_width, rng);
        }
        evaluations
    }

    /// The deferred targets of by-generation strategies: each strategy's
    /// mutants in one call (strategies in entry order), then eq. 15 and
    /// eq. 16 for each target in row order.
    #[allow(clippy::too_many_arguments)]
    fn by_generation(
        &self,
        deferred: &mut Deferred,
        pop: &SearchPopulation,
        trials: &mut [f64],
        angles: &[bool],
        best: usize,
        slot_width: usize,
        rng: &mut Rng,
    ) {
        let (np, d) = (pop.np, pop.d);
        let g = &pop.genomes[..np * d];
        let mut rows = Vec::new();
        for (s, entry) in self.entries.iter().enumerate() {
            if !self.meta[s].by_generation || !deferred.strategy.contains(&s) {
                continue;
            }
            rows.clear();
            rows.extend((0..deferred.targets.len()).filter(|&k| deferred.strategy[k] == s));
            let targets: Vec<usize> = rows.iter().map(|&k| deferred.targets[k]).collect();
            let r: Vec<usize> = rows
                .iter()
                .flat_map(|&k| {
                    deferred.r[k * slot_width..(k + 1) * slot_width]
                        .iter()
                        .copied()
                })
                .collect();
            let f: Vec<f64> = rows.iter().map(|&k| deferred.f[k]).collect();
            deferred.mutants.clear();
            deferred.mutants.resize(targets.len() * d, 0.0);
            let mut ctx = GenerationContext {
                genomes: g,
                objectives: &pop.objectives[..np],
                d,
                angles,
                best,
                targets: &targets,
                r: &r,
                width: slot_width,
                f: &f,
                rng,
            };
            entry
                .strategy
                .mutate_generation(&mut ctx, &mut deferred.mutants);
            for (q, &i) in targets.iter().enumerate() {
                trials[i * d..i * d + d].copy_from_slice(&deferred.mutants[q * d..q * d + d]);
            }
        }
        let has_angles = !angles.is_empty();
        let shared_box = pop.shared_bounds();
        for (k, &i) in deferred.targets.iter().enumerate() {
            let (lo, hi) = shared_box.unwrap_or_else(|| pop.bounds(i));
            let u = &mut trials[i * d..i * d + d];
            let x = &g[i * d..i * d + d];
            cross_and_repair(
                u,
                x,
                &lo[..d],
                &hi[..d],
                &pop.angles[..d],
                has_angles,
                deferred.cr[k],
                rng,
            );
        }
    }

    /// When `pop` is a fixed point of every later generation (see
    /// [`crate::optim::Generation`]): the strategy they would all use, and the evaluations
    /// each would spend.
    fn fixed_point(&self, st: &mut DeState, pop: &SearchPopulation) -> Option<(usize, usize)> {
        let s = match self.plan {
            StrategyPlan::Fixed(s) => s,
            StrategyPlan::Phase { .. } => st.usage.winner?,
            StrategyPlan::Uniform => return None,
        };
        let (np, d) = (st.np, st.d);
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
        let r = &mut st.r[..meta.skip + meta.vectors];
        r.fill(0);
        let (v, scratch) = st.scratch.split_at_mut(d);
        let mut rng = crate::rng::stream(0, &[]);
        let mut constant = |_: &[f64]| 0.0;
        for &f in entry.f.values() {
            let mut ctx = MutationContext {
                genomes: &pop.genomes[..np * d],
                objectives: &pop.objectives[..np],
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
}

/// Eq. 15, binomial crossover (gene `j_rand` always from the mutant; with
/// `CR >= 1` every gene, without draws), then eq. 16 on the genes taken
/// from the mutant: repair toward the target (a gene taken from the target
/// is the target's own value), the heading relative to its box centre,
/// wrapped when stored.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn cross_and_repair(
    u: &mut [f64],
    x: &[f64],
    lo: &[f64],
    hi: &[f64],
    ang: &[bool],
    has_angles: bool,
    cr: f64,
    rng: &mut Rng,
) {
    let d = u.len();
    let j_rand = if d > 1 { below(rng, d) } else { 0 };
    let all = cr >= 1.0;
    for j in 0..d {
        if !all && j != j_rand && rng.random::<f64>() > cr {
            u[j] = x[j];
        } else {
            u[j] = repair_gene(u[j], x[j], lo[j], hi[j], has_angles && ang[j], rng);
        }
    }
}

/// Records target `i` for its by-generation strategy `s`.
#[cold]
fn defer(q: &mut Deferred, i: usize, s: usize, f: f64, cr: f64, r: &[usize], width: usize) {
    if q.targets.is_empty() {
        q.strategy.clear();
        q.f.clear();
        q.cr.clear();
        q.r.clear();
    }
    q.targets.push(i);
    q.strategy.push(s);
    q.f.push(f);
    q.cr.push(cr);
    q.r.extend_from_slice(r);
    q.r.resize(q.targets.len() * width, i);
}

impl Engine for DeEngine {
    type State = DeState;
    type Extra = StrategyUsage;

    fn population_size(&self) -> usize {
        self.np
    }

    /// `NP >= k + 1` for every strategy entry.
    fn check_np(&self, np: usize, field: &str) -> Result<()> {
        check_population(&self.entries, np, field)
    }

    fn evaluations_per_generation(&self, np: usize) -> usize {
        np * (1 + self.extra_evaluations)
    }

    fn start(&self, pop: &SearchPopulation) -> Result<DeState> {
        self.state(pop.np, pop.d)
    }

    /// [`DeEngine::generation`], then, with the exact exit on, the
    /// fixed-point test (the exact exit, see [`DeEngine`]).
    #[inline]
    fn step(
        &self,
        st: &mut DeState,
        pop: &mut SearchPopulation,
        obj: &mut Evaluator<'_>,
        rng: &mut Rng,
    ) -> Generation {
        let evaluations = self.generation(st, pop, obj, rng).1;
        let fixed = if self.exact_exit {
            self.fixed_point(st, pop)
        } else {
            None
        };
        st.locked = fixed.map(|(s, _)| s);
        match fixed {
            Some((_, later)) => Generation::then_fixed(evaluations, later),
            None => Generation::spent(evaluations),
        }
    }

    /// The strategy record, with the skipped generations' bookkeeping as
    /// [`DeEngine::generation`] would do it (after the selection phase:
    /// every target uses the locked strategy).
    fn finish(&self, mut st: DeState, stats: &SearchStats) -> StrategyUsage {
        if let Some(s) = st.locked
            && stats.skipped > 0
        {
            st.usage.uses_after[s] += st.np * stats.skipped;
        }
        st.usage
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
