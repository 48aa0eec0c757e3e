//! PSO and GA against an independent implementation of their equations
//! (the module docs of `optim::algorithms::pso` and `optim::algorithms::ga`), written here from
//! those equations with the random draws replicated from the same seeded
//! stream, compared bit for bit after one and after several generations.
//!
//! PSO, per generation, member `i` (in order) and gene `j` (in order), two
//! draws `r1, r2 ~ U(0, 1)`: `v ← w·v + c1·r1·(p_i − x_i) + c2·r2·(g − x_i)`
//! (`g` the best personal best at the start of the generation, lowest index
//! on ties; angle differences wrapped), `|v_j| ≤ κ·(x^U − x^L)`,
//! `x ← x + v`, the position taken relative to the box centre (`c +
//! wrap(x − c)` for an angle), clamped to the box with that velocity
//! component set to 0 when it left it, and stored (angle wrapped); then all
//! positions are evaluated and `p_i` takes `x_i` when `f(x_i) <= f(p_i)`.
//!
//! GA, per generation: the `elitism` best rows (ties: lower index) are kept
//! in their rows; every other row `i` (in order) gets two tournament
//! parents (each: `tournament` uniform indices with replacement, the first
//! strictly better one wins), one draw `< crossover_rate` deciding
//! crossover, then per gene: the crossover draws (BLX-α: one uniform,
//! `a + (u(1 + 2α) − α)·d`; SBX: one uniform for `β`, one fair coin for the
//! child, `a + ½(1 ∓ β)·d`, `d` the second parent minus the first, wrapped
//! for an angle), one draw `< mutation_rate` deciding mutation by
//! `σ·(x^U − x^L)·N(0, 1)`, and the clamp into the box relative to its
//! centre, angles stored wrapped. The whole generation is evaluated and
//! replaces the old one.

use metapf::num::wrap_angle;
use metapf::optim::algorithms::ga::{Crossover, GaConfig};
use metapf::optim::algorithms::pso::PsoConfig;
use metapf::optim::engine::{self, Engine};
use metapf::optim::{Evaluator, Limits, SearchPopulation};
use metapf::rand::RngExt;
use metapf::rand_distr::StandardNormal;
use metapf::rng::{Rng, stream};

/// `(x, y, θ)` with θ an angle; the box of θ straddles +π.
const LO: [f64; 3] = [-1.0, 0.0, 2.5];
const HI: [f64; 3] = [1.0, 2.0, 3.9];
const ANGLES: [bool; 3] = [false, false, true];

/// A bowl around `(1.6, −0.4, −2.0)`, outside the box in every gene (θ:
/// `−2.0 ≡ 4.28`, beyond the box's upper end 3.9 across +π), so the
/// position clamp fires.
fn bowl(_: usize, x: &[f64]) -> f64 {
    let (dx, dy, dt) = (x[0] - 1.6, x[1] + 0.4, wrap_angle(x[2] + 2.0));
    dx * dx + dy * dy + 2.0 * dt * dt
}

fn population(np: usize, seed: u64) -> SearchPopulation {
    let mut rng = stream(seed, &[1]);
    let mut pop = SearchPopulation::uniform(&LO, &HI, np, &ANGLES, &mut rng).unwrap();
    pop.evaluate_all(&mut Evaluator::new(&mut bowl));
    pop
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn diff(a: f64, b: f64, angle: bool) -> f64 {
    if angle { wrap_angle(a - b) } else { a - b }
}

/// A gene relative to the box centre (an angle) or itself.
fn relative(v: f64, j: usize) -> f64 {
    if ANGLES[j] {
        let c = 0.5 * (LO[j] + HI[j]);
        c + wrap_angle(v - c)
    } else {
        v
    }
}

fn stored(v: f64, j: usize) -> f64 {
    if ANGLES[j] { wrap_angle(v) } else { v }
}

fn argmin(f: &[f64]) -> usize {
    (0..f.len()).fold(0, |b, i| if f[i] < f[b] { i } else { b })
}

/// The hand-written PSO: personal bests `p` with objectives `fp`,
/// positions `x`, velocities `v`. Counts the clamps of velocity and of
/// position it made.
struct Oracle {
    p: Vec<f64>,
    fp: Vec<f64>,
    x: Vec<f64>,
    v: Vec<f64>,
    velocity_clamps: usize,
    position_clamps: usize,
}

impl Oracle {
    fn new(pop: &SearchPopulation) -> Self {
        Self {
            p: pop.genomes.clone(),
            fp: pop.objectives.clone(),
            x: pop.genomes.clone(),
            v: vec![0.0; pop.genomes.len()],
            velocity_clamps: 0,
            position_clamps: 0,
        }
    }

    fn generation(&mut self, cfg: &PsoConfig, rng: &mut Rng) {
        let np = self.fp.len();
        let g = argmin(&self.fp);
        for i in 0..np {
            for j in 0..3 {
                let k = 3 * i + j;
                let r1: f64 = rng.random();
                let r2: f64 = rng.random();
                let (w, c1, c2) = (cfg.inertia, cfg.cognitive, cfg.social);
                let mut v = w * self.v[k]
                    + c1 * r1 * diff(self.p[k], self.x[k], ANGLES[j])
                    + c2 * r2 * diff(self.p[3 * g + j], self.x[k], ANGLES[j]);
                let vmax = cfg.velocity_clamp * (HI[j] - LO[j]);
                if v.abs() > vmax {
                    v = vmax.copysign(v);
                    self.velocity_clamps += 1;
                }
                let mut pos = relative(self.x[k] + v, j);
                if pos < LO[j] || pos > HI[j] {
                    pos = pos.max(LO[j]).min(HI[j]);
                    v = 0.0;
                    self.position_clamps += 1;
                }
                self.v[k] = v;
                self.x[k] = stored(pos, j);
            }
        }
        for i in 0..np {
            let f = bowl(i, &self.x[3 * i..3 * i + 3]);
            if f <= self.fp[i] {
                self.fp[i] = f;
                self.p[3 * i..3 * i + 3].copy_from_slice(&self.x[3 * i..3 * i + 3]);
            }
        }
    }
}

fn pso_configs() -> Vec<PsoConfig> {
    vec![
        PsoConfig {
            np: 7,
            ..PsoConfig::default()
        },
        // a tight velocity clamp and strong pulls: both clamps fire often
        PsoConfig {
            np: 5,
            inertia: 0.9,
            cognitive: 2.0,
            social: 2.5,
            velocity_clamp: 0.15,
            ..PsoConfig::default()
        },
    ]
}

#[test]
fn pso_generations_equal_the_hand_written_update_bit_for_bit() {
    for (c, cfg) in pso_configs().into_iter().enumerate() {
        for seed in 0..4 {
            let mut pop = population(cfg.np, seed);
            let mut oracle = Oracle::new(&pop);
            let mut rng = stream(seed, &[2, c as u64]);
            let mut mine = rng.clone();
            let mut swarm = cfg.start(&pop).unwrap();
            for generation in 1..=6 {
                let spent = cfg.step(
                    &mut swarm,
                    &mut pop,
                    &mut Evaluator::new(&mut bowl),
                    &mut rng,
                );
                oracle.generation(&cfg, &mut mine);
                assert_eq!(spent.evaluations, cfg.np);
                assert_eq!(
                    bits(&pop.genomes),
                    bits(&oracle.p),
                    "config {c} seed {seed} generation {generation}: personal bests"
                );
                assert_eq!(
                    bits(&pop.objectives),
                    bits(&oracle.fp),
                    "config {c} seed {seed} generation {generation}: their objectives"
                );
                // the engine drew exactly the draws the equations need
                assert_eq!(rng, mine, "config {c} seed {seed}: random stream position");
            }
            if c == 1 {
                assert!(
                    oracle.velocity_clamps > 0 && oracle.position_clamps > 0,
                    "seed {seed}: {} velocity and {} position clamps",
                    oracle.velocity_clamps,
                    oracle.position_clamps
                );
            }
        }
    }
}

#[test]
fn pso_search_over_several_generations_equals_the_hand_written_update() {
    let cfg = &pso_configs()[1];
    let mut pop = population(cfg.np, 9);
    let mut oracle = Oracle::new(&pop);
    let mut rng = stream(9, &[3]);
    let mut mine = rng.clone();
    let limits = Limits {
        g_max: 12,
        max_evaluations: None,
        early_stop: None,
    };
    let r = engine::search(
        cfg,
        &mut pop,
        &mut Evaluator::new(&mut bowl),
        &mut rng,
        limits,
        None,
    )
    .unwrap();
    for _ in 0..12 {
        oracle.generation(cfg, &mut mine);
    }
    assert_eq!(
        (r.stats.generations, r.stats.evaluations),
        (12, 12 * cfg.np)
    );
    assert_eq!(bits(&pop.genomes), bits(&oracle.p));
    assert_eq!(bits(&pop.objectives), bits(&oracle.fp));
    // every angle stored wrapped, every gene inside the box
    for row in pop.genomes.chunks(3) {
        assert!(row[2] > -std::f64::consts::PI && row[2] <= std::f64::consts::PI);
        for j in 0..3 {
            let r = relative(row[j], j);
            assert!(r >= LO[j] && r <= HI[j], "{row:?}");
        }
    }
}

/// One BLX-α child gene from parents `a` and `a + d` given the uniform
/// `u`: uniform in `[min − α·|d|, max + α·|d|]` of the parents.
fn blx(a: f64, d: f64, alpha: f64, u: f64) -> f64 {
    a + (u * (1.0 + 2.0 * alpha) - alpha) * d
}

/// One SBX child gene given the uniform `u` for the spread `β` and the
/// coin: the first child `½[(1 + β)a + (1 − β)b]` is `a + ½(1 − β)d`.
fn sbx(a: f64, d: f64, eta: f64, u: f64, first: bool) -> f64 {
    let e = 1.0 / (eta + 1.0);
    let beta = if u <= 0.5 {
        (2.0 * u).powf(e)
    } else {
        (1.0 / (2.0 * (1.0 - u))).powf(e)
    };
    let sign = if first { 1.0 } else { -1.0 };
    a + 0.5 * (1.0 - sign * beta) * d
}

#[test]
fn crossover_gene_equals_blx_and_sbx_from_the_same_draws() {
    let mut rng = stream(4, &[0]);
    for k in 0..500 {
        let a = rng.random::<f64>() * 4.0 - 2.0;
        let d = rng.random::<f64>() * 4.0 - 2.0;
        let alpha = [0.0, 0.3, 0.5][k % 3];
        let mut theirs = rng.clone();
        let u: f64 = rng.random();
        let child = Crossover::Blx { alpha }.gene(a, d, &mut theirs);
        assert_eq!(child.to_bits(), blx(a, d, alpha, u).to_bits());
        assert_eq!(theirs, rng);
        // inside the parents' interval extended by α·|d| on both sides
        let (lo, hi) = (a.min(a + d), a.max(a + d));
        assert!(child >= lo - alpha * d.abs() - 1e-12 && child <= hi + alpha * d.abs() + 1e-12);

        let eta = [1.0, 2.0, 15.0][k % 3];
        let mut theirs = rng.clone();
        let u: f64 = rng.random();
        let first: bool = rng.random();
        let child = Crossover::Sbx { eta }.gene(a, d, &mut theirs);
        assert_eq!(child.to_bits(), sbx(a, d, eta, u, first).to_bits());
        assert_eq!(theirs, rng);
        // the two children are symmetric about the parents' midpoint
        let other = sbx(a, d, eta, u, !first);
        assert!(((child + other) - (2.0 * a + d)).abs() <= 1e-12 * (1.0 + a.abs() + d.abs()));
    }
}

#[test]
fn sbx_spread_is_one_at_the_median_draw() {
    // β = 1 at u = ½: the children are the parents themselves
    assert_eq!(sbx(0.25, 1.5, 2.0, 0.5, true), 0.25);
    assert_eq!(sbx(0.25, 1.5, 2.0, 0.5, false), 1.75);
    // hand-computed: u = 1/8, η = 2 gives β = (1/4)^(1/3), child a + ½(1 − β)d
    let beta = 0.25f64.powf(1.0 / 3.0);
    assert!((sbx(0.0, 2.0, 2.0, 0.125, true) - (1.0 - beta)).abs() < 1e-15);
    assert!((beta - 0.629_960_524_947_436_6).abs() < 1e-15);
}

/// Counts of what the hand-written GA did.
#[derive(Debug, Default)]
struct GaCounts {
    crossed: usize,
    mutated: usize,
    clamped: usize,
}

/// One generation of the hand-written GA on `(genomes, fitness)`.
fn ga_generation(
    cfg: &GaConfig,
    genomes: &mut Vec<f64>,
    fitness: &mut [f64],
    rng: &mut Rng,
    counts: &mut GaCounts,
) {
    ga_generation_on(bowl, cfg, genomes, fitness, rng, counts)
}

/// [`ga_generation`] with the objective `f`.
fn ga_generation_on(
    f: fn(usize, &[f64]) -> f64,
    cfg: &GaConfig,
    genomes: &mut Vec<f64>,
    fitness: &mut [f64],
    rng: &mut Rng,
    counts: &mut GaCounts,
) {
    let np = fitness.len();
    let pm = cfg.mutation_rate.unwrap_or(1.0 / 3.0);
    let mut order: Vec<usize> = (0..np).collect();
    order.sort_by(|&a, &b| fitness[a].partial_cmp(&fitness[b]).unwrap().then(a.cmp(&b)));
    let elite = &order[..cfg.elitism];
    let tournament = |rng: &mut Rng| {
        let mut w = rng.random_range(0..np);
        for _ in 1..cfg.tournament {
            let c = rng.random_range(0..np);
            if fitness[c] < fitness[w] {
                w = c;
            }
        }
        w
    };
    let mut next = genomes.clone();
    for i in 0..np {
        if elite.contains(&i) {
            continue;
        }
        let p1 = tournament(rng);
        let p2 = tournament(rng);
        let cross = rng.random::<f64>() < cfg.crossover_rate;
        counts.crossed += usize::from(cross);
        for j in 0..3 {
            let (a, b) = (genomes[3 * p1 + j], genomes[3 * p2 + j]);
            let d = diff(b, a, ANGLES[j]);
            let mut gene = a;
            if cross {
                gene = match cfg.crossover {
                    Crossover::Blx { alpha } => blx(a, d, alpha, rng.random()),
                    Crossover::Sbx { eta } => {
                        let u: f64 = rng.random();
                        sbx(a, d, eta, u, rng.random())
                    }
                };
            }
            if rng.random::<f64>() < pm {
                let z: f64 = rng.sample(StandardNormal);
                gene += cfg.mutation_sd * (HI[j] - LO[j]) * z;
                counts.mutated += 1;
            }
            let r = relative(gene, j);
            if r < LO[j] || r > HI[j] {
                counts.clamped += 1;
            }
            next[3 * i + j] = stored(r.max(LO[j]).min(HI[j]), j);
        }
    }
    for i in 0..np {
        fitness[i] = f(i, &next[3 * i..3 * i + 3]);
    }
    *genomes = next;
}

fn ga_configs() -> Vec<GaConfig> {
    vec![
        GaConfig {
            np: 8,
            ..GaConfig::default()
        },
        GaConfig {
            np: 9,
            tournament: 3,
            crossover: Crossover::Blx { alpha: 0.3 },
            crossover_rate: 0.7,
            mutation_rate: Some(0.5),
            mutation_sd: 0.4,
            elitism: 2,
            ..GaConfig::default()
        },
        GaConfig {
            np: 6,
            tournament: 2,
            crossover: Crossover::Sbx { eta: 2.0 },
            crossover_rate: 1.0,
            mutation_rate: Some(0.3),
            mutation_sd: 0.25,
            elitism: 0,
            ..GaConfig::default()
        },
    ]
}

#[test]
fn ga_generations_equal_the_hand_written_operators_bit_for_bit() {
    for (c, cfg) in ga_configs().into_iter().enumerate() {
        let mut counts = GaCounts::default();
        for seed in 0..4 {
            let mut pop = population(cfg.np, 20 + seed);
            let (mut genomes, mut fitness) = (pop.genomes.clone(), pop.objectives.clone());
            let mut rng = stream(seed, &[5, c as u64]);
            let mut mine = rng.clone();
            let mut state = cfg.start(&pop).unwrap();
            for generation in 1..=5 {
                let spent = cfg.step(
                    &mut state,
                    &mut pop,
                    &mut Evaluator::new(&mut bowl),
                    &mut rng,
                );
                ga_generation(&cfg, &mut genomes, &mut fitness, &mut mine, &mut counts);
                assert_eq!(spent.evaluations, cfg.np);
                assert_eq!(
                    bits(&pop.genomes),
                    bits(&genomes),
                    "config {c} seed {seed} generation {generation}: genomes"
                );
                assert_eq!(
                    bits(&pop.objectives),
                    bits(&fitness),
                    "config {c} seed {seed} generation {generation}: objectives"
                );
                assert_eq!(rng, mine, "config {c} seed {seed}: random stream position");
            }
        }
        // every operator was exercised
        assert!(
            counts.crossed > 0 && counts.mutated > 0 && counts.clamped > 0,
            "config {c}: {counts:?}"
        );
    }
}

/// On a flat objective every tournament is a tie: the first row drawn
/// wins (a later one only when strictly better), and the elites are the
/// first rows by index, as the hand-written generation has it.
#[test]
fn ga_ties_keep_the_first_row_drawn() {
    fn flat(_: usize, _: &[f64]) -> f64 {
        1.0
    }
    let cfg = &ga_configs()[1];
    let mut pop = population(cfg.np, 40);
    let (mut genomes, mut fitness) = (pop.genomes.clone(), pop.objectives.clone());
    let mut rng = stream(40, &[7]);
    let mut mine = rng.clone();
    let mut state = cfg.start(&pop).unwrap();
    let mut counts = GaCounts::default();
    for generation in 1..=4 {
        cfg.step(
            &mut state,
            &mut pop,
            &mut Evaluator::new(&mut flat),
            &mut rng,
        );
        ga_generation_on(
            flat,
            cfg,
            &mut genomes,
            &mut fitness,
            &mut mine,
            &mut counts,
        );
        assert_eq!(
            bits(&pop.genomes),
            bits(&genomes),
            "generation {generation}"
        );
    }
    assert!(fitness.iter().all(|&f| f == 1.0));
}

#[test]
fn ga_search_keeps_the_elites_and_equals_the_hand_written_generations() {
    let cfg = &ga_configs()[1];
    let mut pop = population(cfg.np, 31);
    let (mut genomes, mut fitness) = (pop.genomes.clone(), pop.objectives.clone());
    let mut rng = stream(31, &[6]);
    let mut mine = rng.clone();
    let limits = Limits {
        g_max: 10,
        max_evaluations: None,
        early_stop: None,
    };
    let mut best = Vec::new();
    let r = engine::search(
        cfg,
        &mut pop,
        &mut Evaluator::new(&mut bowl),
        &mut rng,
        limits,
        Some(&mut best),
    )
    .unwrap();
    let mut counts = GaCounts::default();
    let mut hand_best = Vec::new();
    for _ in 0..10 {
        ga_generation(cfg, &mut genomes, &mut fitness, &mut mine, &mut counts);
        hand_best.push(fitness[argmin(&fitness)]);
    }
    assert_eq!(
        (r.stats.generations, r.stats.evaluations),
        (10, 10 * cfg.np)
    );
    assert_eq!(bits(&pop.genomes), bits(&genomes));
    assert_eq!(bits(&pop.objectives), bits(&fitness));
    assert_eq!(bits(&best), bits(&hand_best));
    // with elites kept (and re-evaluated to the same value), the best
    // objective never rises
    assert!(best.windows(2).all(|w| w[1] <= w[0]), "{best:?}");
}
