//! A conformance kit for optimisers: [`check_optimizer`] runs any
//! [`WeightOptimizer`] on a small problem ([`KitProblem`]) and panics, with
//! a message naming the fault, the particle, the gene and the values,
//! unless
//!
//! - its configuration validates and survives a serde round trip (JSON
//!   through typetag) unchanged, and the copy behaves the same;
//! - the same seed gives bit-identical genomes, weights, report and
//!   evaluated genomes, on 1 and on 3 rayon threads alike;
//! - the report's `evaluations` equals the objective calls actually made
//!   (or exceeds them when generations were skipped by an exact exit,
//!   which counts the evaluations they would have spent);
//! - **every evaluated genome** (each objective call is recorded with its
//!   particle) lies inside that particle's box, an angle relative to its
//!   box centre and stored in (-π, π]; an angle outside (-π, π] is named
//!   as not wrapped, apart from a gene outside its box. The problem's
//!   optima lie outside the box for some particles and genes (and inside
//!   for others), so an optimiser that does not repair is pulled out of
//!   the box and caught;
//! - under eq. 16 repair ([`BoxRule::Repair`]) no gene jumps exactly onto
//!   a bound: eq. 16 maps an out-of-box trial to `U + rand·(x − U)`, on the
//!   bound with probability ~0 unless an earlier value of that gene was
//!   already there, while a clamp puts it exactly on the bound;
//! - every final genome that moved was evaluated and lies in its box, and
//!   the objective reported with it (`Population::objectives`, what the
//!   stage's `fitness` weight rule uses) is, bit for bit, the objective of
//!   the final genome evaluated again (the objective is deterministic); an
//!   objective that belongs to another genome is named as stale. A move that
//!   leaves the target invariant (DE-MC) is not checked here: its stage
//!   keeps the weights whatever it reports;
//! - each given bad configuration is an [`Error::InvalidConfig`] naming
//!   the expected field.
//!
//! Use it in a test of your crate:
//!
//! ```
//! use metapf::optim::{presets, testing::check_optimizer};
//! let mut de = presets::de_fastslam();
//! de.g_max = 5;
//! check_optimizer(&de, &[("type = \"de\"\nnp = 1", "np")]);
//! ```
//!
//! An optimiser that clamps genes into the box by design (like the built-in
//! PSO and GA), or a move on an unbounded target (like DE-MC), says so
//! with [`KitOptions::box_rule`]:
//!
//! ```
//! use metapf::optim::testing::{BoxRule, KitOptions, check_optimizer_with};
//! let mut pso = metapf::optim::presets::pso();
//! pso.g_max = 5;
//! let options = KitOptions { box_rule: Some(BoxRule::Clamp), ..KitOptions::default() };
//! check_optimizer_with(&pso, &options);
//! ```
//!
//! (For the built-in ones the kit knows their rule: see
//! [`BoxRule::documented`].)

use super::config::{from_json_str, from_toml_str, to_json_string};
use super::search::unwrap_to_box;
use super::{GenomeProblem, OptimReport, Population, StepContext, WeightOptimizer};
use crate::error::Error;
use crate::num::wrap_angle;
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The kit's genome length: `(x, y, θ)`.
const D: usize = 3;

/// Where particle `i % 6`'s optimum lies relative to its start; the box
/// is the start ± 1 in every gene, so an offset beyond ±1 puts that gene's
/// optimum outside the box. Particles 0 and 3 have their optimum inside;
/// 1 and 4 outside in `x` and `θ` (particle 1's box straddles ±π, and so
/// does its optimum's direction), 2 and 5 outside in `y`.
const OFFSETS: [[f64; D]; 6] = [
    [0.4, -0.3, 0.5],
    [1.6, -0.3, -1.5],
    [0.4, -1.8, 0.5],
    [-0.2, 0.6, -0.4],
    [-1.7, 0.2, 1.6],
    [0.5, 1.5, 0.3],
];

/// One objective call the kit recorded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// The particle whose context the genome was evaluated in.
    pub particle: usize,
    /// The genome.
    pub genome: [f64; D],
    /// The objective value returned.
    pub value: f64,
}

/// The kit's problem: `n` particles, genome `(x, y, θ)` with `θ` an angle;
/// particle `i`'s box is its start ± 1 (θ ± 1 rad) and its objective a
/// quadratic bowl `½ (dx² + dy² + 4 dθ²)` around [`KitProblem::optimum`]
/// (θ by wrapped difference), which lies outside the box in some genes of
/// some particles. Counts and records every objective call.
#[derive(Debug)]
pub struct KitProblem {
    starts: Vec<f64>,
    optima: Vec<f64>,
    calls: AtomicUsize,
    log: Mutex<Vec<Evaluation>>,
}

impl KitProblem {
    /// `n` particles; the particles near `θ = ±π` have boxes straddling ±π.
    pub fn new(n: usize) -> Self {
        let starts: Vec<f64> = (0..n)
            .flat_map(|i| {
                let t = i as f64;
                [t * 0.7 - 1.0, 2.0 - t * 0.3, wrap_angle(PI - 0.2 + 0.9 * t)]
            })
            .collect();
        let optima = starts
            .chunks(D)
            .enumerate()
            .flat_map(|(i, s)| {
                let o = OFFSETS[i % OFFSETS.len()];
                [s[0] + o[0], s[1] + o[1], wrap_angle(s[2] + o[2])]
            })
            .collect();
        Self {
            starts,
            optima,
            calls: AtomicUsize::new(0),
            log: Mutex::new(Vec::new()),
        }
    }
    /// The particles' starting genomes (each the centre of its box).
    pub fn starts(&self) -> &[f64] {
        &self.starts
    }
    /// Particle `i`'s optimum (its angle wrapped); outside the box in
    /// some genes of some particles.
    pub fn optimum(&self, i: usize) -> &[f64] {
        &self.optima[D * i..D * i + D]
    }
    /// The objective of `g` in particle `i`'s context, neither counted nor
    /// recorded (what [`GenomeProblem::objective`] returns).
    pub fn value(&self, i: usize, g: &[f64]) -> f64 {
        let o = self.optimum(i);
        let dx = g[0] - o[0];
        let dy = g[1] - o[1];
        let dt = wrap_angle(g[2] - o[2]);
        0.5 * (dx * dx + dy * dy + 4.0 * dt * dt)
    }
    /// Objective calls so far (reset by [`KitProblem::reset_calls`]).
    pub fn calls(&self) -> usize {
        self.calls.load(Ordering::SeqCst)
    }
    /// The objective calls recorded so far, ordered by particle and, for
    /// each particle, in the order they were made (so the record does not
    /// depend on the thread count).
    pub fn evaluations(&self) -> Vec<Evaluation> {
        let mut v = self.log.lock().unwrap_or_else(|e| e.into_inner()).clone();
        v.sort_by_key(|e| e.particle); // stable: call order within a particle
        v
    }
    /// Sets the call count to 0 and clears the record.
    pub fn reset_calls(&self) {
        self.calls.store(0, Ordering::SeqCst);
        self.log.lock().unwrap_or_else(|e| e.into_inner()).clear();
    }
}

impl GenomeProblem for KitProblem {
    fn dim(&self) -> usize {
        D
    }
    fn len(&self) -> usize {
        self.starts.len() / D
    }
    /// # Panics
    /// When `g` does not have 3 genes or `i` is not a particle.
    fn objective(&self, i: usize, g: &[f64]) -> f64 {
        assert!(
            g.len() == D && i < self.len(),
            "the kit's objective was called for particle {i} with {} genes (it has {} particles of D = {D})",
            g.len(),
            self.len()
        );
        self.calls.fetch_add(1, Ordering::SeqCst);
        let value = self.value(i, g);
        let genome = [g[0], g[1], g[2]];
        self.log
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(Evaluation {
                particle: i,
                genome,
                value,
            });
        value
    }
    fn is_angle(&self, j: usize) -> bool {
        j == 2
    }
    fn bounds(&self, i: usize, lower: &mut [f64], upper: &mut [f64]) {
        for j in 0..D {
            lower[j] = self.starts[D * i + j] - 1.0;
            upper[j] = self.starts[D * i + j] + 1.0;
        }
    }
    fn log_prior(&self, i: usize, g: &[f64]) -> Option<f64> {
        let s = &self.starts[D * i..D * i + D];
        let (dx, dy, dt) = (g[0] - s[0], g[1] - s[1], wrap_angle(g[2] - s[2]));
        Some(-0.5 * (dx * dx + dy * dy + dt * dt))
    }
}

/// What one run of the kit produced.
#[derive(Debug, Clone, PartialEq)]
pub struct KitRun {
    /// Final genomes.
    pub genomes: Vec<f64>,
    /// The objective the optimiser reported with each final genome
    /// (`objectives` of the [`Population`], NaN where it wrote none).
    pub objectives: Vec<f64>,
    /// The optimiser's report.
    pub report: OptimReport,
    /// Objective calls made.
    pub calls: usize,
    /// Every objective call, as [`KitProblem::evaluations`] orders them.
    pub evaluations: Vec<Evaluation>,
}

/// Runs a fresh copy of `opt` (after `reset`) on `problem` at `seed`,
/// step 1, on a rayon pool of `threads` threads, from the problem's start
/// genomes.
pub fn run_on(
    opt: &dyn WeightOptimizer,
    problem: &KitProblem,
    seed: u64,
    threads: usize,
) -> KitRun {
    let mut o = opt.clone_box();
    o.reset();
    let n = problem.len();
    let mut genomes = problem.starts().to_vec();
    let mut objectives = vec![f64::NAN; n];
    problem.reset_calls();
    let run = || {
        o.optimize(
            problem,
            Population {
                genomes: &mut genomes,
                objectives: &mut objectives,
            },
            StepContext { seed, step: 1 },
        )
    };
    // Without the `parallel` feature every run is sequential: `threads`
    // has nothing to choose.
    #[cfg(feature = "parallel")]
    let result = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a rayon pool")
        .install(run);
    #[cfg(not(feature = "parallel"))]
    let result = {
        let _ = threads;
        let mut run = run;
        run()
    };
    let report = result
        .unwrap_or_else(|e| panic!("{}: optimize failed on the kit problem: {e}", opt.name()));
    KitRun {
        genomes,
        objectives,
        report,
        calls: problem.calls(),
        evaluations: problem.evaluations(),
    }
}

/// How an optimiser keeps its genomes in their particle's box, which
/// decides what the kit checks of every evaluated genome.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoxRule {
    /// Eq. 16 repair ([`crate::optim::repair_gene`]; DE, MDE, the
    /// walker): every evaluated genome inside its box, angles wrapped, and
    /// no gene jumps exactly onto a bound.
    Repair,
    /// A deterministic clamp ([`crate::optim::clamp_gene`]; the built-in
    /// PSO and GA): every evaluated genome inside its box, angles wrapped;
    /// genes on a bound are allowed.
    Clamp,
    /// No box (a move on an unbounded target such as DE-MC): only angles
    /// stored in (-π, π] are checked.
    Unbounded,
}

impl BoxRule {
    /// The rule the optimiser's type documents: the built-in `pso` and
    /// `ga` clamp, `de-mc` is unbounded, and every other type (the DE
    /// family, `none`, any type of another crate) repairs by eq. 16.
    pub fn documented(opt: &dyn WeightOptimizer) -> BoxRule {
        match type_tag(opt).as_deref() {
            Some("pso" | "ga") => BoxRule::Clamp,
            Some("de-mc") => BoxRule::Unbounded,
            _ => BoxRule::Repair,
        }
    }
}

/// What [`check_optimizer_with`] is told besides the optimiser.
#[derive(Debug, Clone, Copy, Default)]
pub struct KitOptions<'a> {
    /// `(toml, field)` pairs: each TOML document must fail to load with an
    /// [`Error::InvalidConfig`] whose field is `field`.
    pub bad_configs: &'a [(&'a str, &'a str)],
    /// How the optimiser keeps genomes in their box; `None` is
    /// [`BoxRule::documented`].
    pub box_rule: Option<BoxRule>,
}

fn type_tag(opt: &dyn WeightOptimizer) -> Option<String> {
    let v = serde_json::to_value(opt).ok()?;
    v.get("type")?.as_str().map(str::to_owned)
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Checks every property listed in the [module docs](self) with the box
/// rule the optimiser's type documents; panics with the optimiser's name
/// and the fault. `bad_configs` are `(toml, field)` pairs: each TOML
/// document must fail to load with an [`Error::InvalidConfig`] whose field
/// is `field`.
pub fn check_optimizer(opt: &dyn WeightOptimizer, bad_configs: &[(&str, &str)]) {
    check_optimizer_with(
        opt,
        &KitOptions {
            bad_configs,
            box_rule: None,
        },
    );
}

/// [`check_optimizer`] with [`KitOptions`].
pub fn check_optimizer_with(opt: &dyn WeightOptimizer, options: &KitOptions<'_>) {
    let name = opt.name();
    if let Err(e) = opt.validate() {
        panic!("{name}: the configuration under test does not validate: {e}");
    }
    let rule = options.box_rule.unwrap_or_else(|| BoxRule::documented(opt));
    // serde round trip
    let json = to_json_string(opt).unwrap_or_else(|e| panic!("{name}: cannot serialise: {e}"));
    let back = from_json_str(&json).unwrap_or_else(|e| panic!("{name}: cannot load {json}: {e}"));
    let again = to_json_string(back.as_ref()).expect("serialises");
    assert!(
        json == again,
        "{name}: serde round trip changed the config from {json} to {again}"
    );
    let problem = KitProblem::new(6);
    let a = run_on(opt, &problem, 11, 1);
    let b = run_on(back.as_ref(), &problem, 11, 1);
    let same = |x: &KitRun, y: &KitRun| {
        bits(&x.genomes) == bits(&y.genomes)
            && bits(&x.objectives) == bits(&y.objectives)
            && x.report == y.report
            && x.evaluations.len() == y.evaluations.len()
            && x.evaluations
                .iter()
                .zip(&y.evaluations)
                .all(|(p, q)| p.particle == q.particle && bits(&p.genome) == bits(&q.genome))
    };
    assert!(
        same(&a, &b),
        "{name}: the round-tripped config behaves differently"
    );
    // seed determinism and thread-count independence
    let c = run_on(opt, &problem, 11, 1);
    assert!(same(&a, &c), "{name}: the same seed gave different results");
    let t = run_on(opt, &problem, 11, 3);
    assert!(
        same(&a, &t),
        "{name}: 1 and 3 threads gave different results"
    );
    // evaluation count honest
    // (generations skipped by an exact exit count the evaluations they
    // would have spent: then the calls can only be fewer)
    let honest = if a.report.skipped_generations == 0 {
        a.report.evaluations == a.calls
    } else {
        a.report.evaluations >= a.calls
    };
    assert!(
        honest,
        "{name}: wrong evaluation count: the report says {} evaluations, the objective was called {} times",
        a.report.evaluations, a.calls
    );
    if let Some(fault) = evaluated_genome_faults(&problem, &a.evaluations, rule) {
        panic!("{name}: {fault}");
    }
    if let Some(fault) = final_genome_faults(&problem, &a, rule) {
        panic!("{name}: {fault}");
    }
    if !opt.leaves_target_invariant()
        && let Some(fault) = objective_faults(&problem, &a)
    {
        panic!("{name}: {fault}");
    }
    // clear config errors
    for (toml, field) in options.bad_configs {
        match from_toml_str(toml) {
            Err(Error::InvalidConfig { field: f, reason }) => assert!(
                f == *field,
                "{name}: config {toml:?} failed on `{f}` ({reason}), expected `{field}`"
            ),
            Err(e) => panic!(
                "{name}: config {toml:?} gave {e}, expected an invalid-config error on `{field}`"
            ),
            Ok(_) => panic!("{name}: config {toml:?} loaded, expected an error on `{field}`"),
        }
    }
}

/// How far (in box widths) an earlier value of a gene must have been from
/// a bound for a later value exactly on it to count as a clamp.
const NEAR_BOUND: f64 = 1e-6;
/// Slack of an angle against its box (wrapping and unwrapping round).
const ANGLE_SLACK: f64 = 1e-12;
/// How close an angle must be to a bound to be on it.
const ANGLE_ON_BOUND: f64 = 1e-13;

/// The first example of one fault in one gene, and how often it occurred.
#[derive(Debug, Default)]
struct Tally {
    count: usize,
    first: Option<String>,
}

impl Tally {
    fn add(&mut self, example: impl FnOnce() -> String) {
        self.count += 1;
        if self.first.is_none() {
            self.first = Some(example());
        }
    }
}

fn gene_kind(problem: &KitProblem, j: usize) -> &'static str {
    if problem.is_angle(j) { "angle" } else { "real" }
}

fn list(genes: &[usize]) -> String {
    genes
        .iter()
        .map(|j| j.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Every evaluated genome against its particle's box under `rule`; `None`
/// when all pass, else one message naming each fault found.
fn evaluated_genome_faults(
    problem: &KitProblem,
    evaluations: &[Evaluation],
    rule: BoxRule,
) -> Option<String> {
    let n = problem.len();
    let total = evaluations.len();
    let mut outside: Vec<Tally> = (0..D).map(|_| Tally::default()).collect();
    let mut unwrapped: Vec<Tally> = (0..D).map(|_| Tally::default()).collect();
    let mut clamped: Vec<Tally> = (0..D).map(|_| Tally::default()).collect();
    // per particle and gene: the smallest distance of an earlier value
    // to the lower and to the upper bound
    let mut nearest = vec![[f64::INFINITY; 2]; n * D];
    let mut seen = vec![0usize; n];
    let (mut lo, mut hi) = ([0.0; D], [0.0; D]);
    for e in evaluations {
        let i = e.particle;
        // the k-th evaluation made for particle i
        let k = seen[i];
        seen[i] += 1;
        problem.bounds(i, &mut lo, &mut hi);
        for j in 0..D {
            let v = e.genome[j];
            let angle = problem.is_angle(j);
            let at = || {
                format!(
                    "particle {i} gene {j} = {v} (the particle's evaluation {})",
                    k + 1
                )
            };
            if angle && !(v > -PI && v <= PI) {
                unwrapped[j].add(|| {
                    format!(
                        "particle {i} gene {j} = {v} is an angle outside (-π, π]: not wrapped (the particle's evaluation {})",
                        k + 1
                    )
                });
            }
            if rule == BoxRule::Unbounded {
                continue;
            }
            let r = unwrap_to_box(v, lo[j], hi[j], angle);
            let slack = if angle { ANGLE_SLACK } else { 0.0 };
            if !(r >= lo[j] - slack && r <= hi[j] + slack) {
                outside[j].add(|| {
                    let relative = if r.to_bits() != v.to_bits() {
                        format!(", {r} relative to its box centre,")
                    } else {
                        String::new()
                    };
                    format!(
                        "{}{relative} is outside its box [{}, {}]",
                        at(),
                        lo[j],
                        hi[j]
                    )
                });
            }
            if rule == BoxRule::Repair {
                let width = hi[j] - lo[j];
                let near = &mut nearest[i * D + j];
                for (side, bound) in [lo[j], hi[j]].into_iter().enumerate() {
                    let dist = (r - bound).abs();
                    let on = if angle {
                        dist <= ANGLE_ON_BOUND
                    } else {
                        dist == 0.0
                    };
                    if on && near[side] > NEAR_BOUND * width {
                        clamped[j].add(|| {
                            let which = if side == 0 { "lower" } else { "upper" };
                            let before = if near[side].is_finite() {
                                format!(
                                    "the nearest earlier value of that gene was {} away",
                                    near[side]
                                )
                            } else {
                                "no earlier value of that gene".into()
                            };
                            format!(
                                "{} lies exactly on its {which} bound {bound} ({before})",
                                at()
                            )
                        });
                    }
                    near[side] = near[side].min(dist);
                }
            }
        }
    }
    let mut msg = String::new();
    let out_genes: Vec<usize> = (0..D).filter(|&j| outside[j].count > 0).collect();
    if !out_genes.is_empty() {
        let in_genes: Vec<usize> = (0..D).filter(|&j| outside[j].count == 0).collect();
        let kinds = |g: &[usize]| -> Vec<&str> {
            let mut k: Vec<&str> = g.iter().map(|&j| gene_kind(problem, j)).collect();
            k.sort_unstable();
            k.dedup();
            k
        };
        let (out_kinds, in_kinds) = (kinds(&out_genes), kinds(&in_genes));
        let verdict = match (out_kinds.as_slice(), in_kinds.as_slice()) {
            (_, []) => "no gene is kept in its box (no repair)".to_string(),
            (["real"], ["angle"]) => format!(
                "the real genes {} are not repaired (the angle gene {} is)",
                list(&out_genes),
                list(&in_genes)
            ),
            (["angle"], ["real"]) => format!(
                "the angle gene {} is not repaired (the real genes {} are)",
                list(&out_genes),
                list(&in_genes)
            ),
            _ => format!(
                "genes {} are not kept in their box (genes {} are)",
                list(&out_genes),
                list(&in_genes)
            ),
        };
        let _ = write!(
            msg,
            "evaluated genomes outside their particle's box: {verdict}; every evaluated genome must lie in its box (eq. 16, `repair_gene`)"
        );
        for &j in &out_genes {
            let _ = write!(
                msg,
                "\n  gene {j} ({}): {} of {total} evaluations, first {}",
                gene_kind(problem, j),
                outside[j].count,
                outside[j].first.as_deref().unwrap_or_default()
            );
        }
    }
    for (j, u) in unwrapped.iter().enumerate().filter(|(_, u)| u.count > 0) {
        if !msg.is_empty() {
            msg.push('\n');
        }
        let _ = write!(
            msg,
            "{}; {} of {total} evaluations had gene {j} unwrapped; an angle is stored wrapped to (-π, π] (`store_gene`)",
            u.first.as_deref().unwrap_or_default(),
            u.count
        );
    }
    let hit: Vec<usize> = (0..D).filter(|&j| clamped[j].count > 0).collect();
    if msg.is_empty() && !hit.is_empty() {
        let _ = write!(
            msg,
            "genes clamped onto their bound instead of repaired by eq. 16, which maps an out-of-box trial to U + rand·(x − U), on the bound with probability ~0"
        );
        for &j in &hit {
            let _ = write!(
                msg,
                "\n  gene {j} ({}): {} evaluations jumped onto a bound, first {}",
                gene_kind(problem, j),
                clamped[j].count,
                clamped[j].first.as_deref().unwrap_or_default()
            );
        }
        msg.push_str("\n(an optimiser that clamps by design is checked with `BoxRule::Clamp`)");
    }
    (!msg.is_empty()).then_some(msg)
}

/// The final genomes: wrapped angles, inside their box (unless
/// unbounded), and, when moved, evaluated.
fn final_genome_faults(problem: &KitProblem, run: &KitRun, rule: BoxRule) -> Option<String> {
    let (mut lo, mut hi) = ([0.0; D], [0.0; D]);
    for (i, g) in run.genomes.chunks(D).enumerate() {
        problem.bounds(i, &mut lo, &mut hi);
        for j in 0..D {
            let angle = problem.is_angle(j);
            if angle && !(g[j] > -PI && g[j] <= PI) {
                return Some(format!(
                    "final genome of particle {i}: gene {j} = {} is an angle outside (-π, π]: not wrapped",
                    g[j]
                ));
            }
            let r = unwrap_to_box(g[j], lo[j], hi[j], angle);
            let slack = if angle { ANGLE_SLACK } else { 0.0 };
            if rule != BoxRule::Unbounded && !(r >= lo[j] - slack && r <= hi[j] + slack) {
                return Some(format!(
                    "final genome of particle {i}: gene {j} = {} is outside its box [{}, {}]",
                    g[j], lo[j], hi[j]
                ));
            }
        }
        let start = &problem.starts()[D * i..D * i + D];
        let evaluated = run
            .evaluations
            .iter()
            .any(|e| e.particle == i && bits(&e.genome) == bits(g));
        if bits(g) != bits(start) && !evaluated {
            return Some(format!(
                "final genome of particle {i} {g:?} was never evaluated for that particle (it moved from {start:?})"
            ));
        }
    }
    None
}

/// The reported objectives against the final genomes evaluated again.
fn objective_faults(problem: &KitProblem, run: &KitRun) -> Option<String> {
    for i in 0..problem.len() {
        let g = &run.genomes[D * i..D * i + D];
        let reported = run.objectives[i];
        if reported.is_nan() {
            return Some(format!(
                "particle {i}: no objective reported with the final genome {g:?} (`Population::objectives` left NaN; a NaN objective is reported as +inf)"
            ));
        }
        let f = problem.value(i, g);
        if reported.to_bits() == f.to_bits() {
            continue;
        }
        let stale = run
            .evaluations
            .iter()
            .filter(|e| e.particle == i)
            .enumerate()
            .find(|(_, e)| e.value.to_bits() == reported.to_bits());
        return Some(match stale {
            Some((k, e)) => format!(
                "particle {i}: stale objective stored with the final genome: the reported objective {reported} is that of genome {:?} (the particle's evaluation {}), but the final genome {g:?} evaluates to {f}",
                e.genome,
                k + 1
            ),
            None => format!(
                "particle {i}: the reported objective {reported} is not f(final genome {g:?}) = {f}, nor the objective of any genome evaluated for that particle: the objective stored with the final genome is wrong"
            ),
        });
    }
    None
}
