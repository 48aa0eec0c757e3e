//! A real-coded genetic algorithm as a filter stage (type tag `ga`), e.g.
//! GA-FastSLAM.
//!
//! Per generation: the `elitism` best rows survive unchanged in their rows;
//! every other row is replaced by a child of two parents chosen by
//! tournament (`tournament` rows drawn with replacement, the best wins),
//! produced with probability `crossover_rate` by BLX-α or SBX crossover
//! (otherwise a copy of the first parent), then Gaussian mutation: each
//! gene with probability `mutation_rate` (default `1/D`) gets
//! `N(0, (mutation_sd·(x^U − x^L))²)`. Genes leaving the box are clamped,
//! angles too (relative to their box centre); angle dimensions work on
//! wrapped differences and are stored wrapped. The whole new
//! generation is evaluated at once (the elites again too: `NP` evaluations
//! per generation, all counted).

use crate::error::{Error, Result};

use crate::optim::engine::{EarlyStop, Engine, Generation, SearchStats};
use crate::optim::scope::Scope;
use crate::optim::search::{Evaluator, SearchPopulation, clamp_gene, diff, sanitize};
use crate::rng::Rng;
use rand::RngExt;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// The crossover operator.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Crossover {
    /// BLX-α (Eshelman & Schaffer 1993): each gene uniform in
    /// `[p1 − α·d, p2 + α·d]` around the parents' interval, `α ≥ 0`.
    Blx {
        /// The extension `α` (default 0.5).
        alpha: f64,
    },
    /// Simulated binary crossover (Deb & Agrawal 1995) with distribution
    /// index `η > 0`; one of the two children, chosen at random.
    Sbx {
        /// The distribution index `η` (e.g. 15).
        eta: f64,
    },
}

impl Default for Crossover {
    fn default() -> Self {
        Crossover::Blx { alpha: 0.5 }
    }
}

impl Crossover {
    /// One child gene from parent genes `a` and `a + d` (`d` the second
    /// parent relative to the first, wrapped for an angle): BLX-α draws
    /// one uniform `u`, `a + (u·(1 + 2α) − α)·d`; SBX draws `u` for the
    /// spread `β` (`(2u)^(1/(η+1))` for `u ≤ ½`, else
    /// `(1/(2(1 − u)))^(1/(η+1))`) and a fair coin for the child,
    /// `a + ½(1 ∓ β)·d` (the children `½[(1 ± β)a + (1 ∓ β)b]`).
    #[inline]
    pub fn gene(&self, a: f64, d: f64, rng: &mut Rng) -> f64 {
        match *self {
            Crossover::Blx { alpha } => a + (rng.random::<f64>() * (1.0 + 2.0 * alpha) - alpha) * d,
            Crossover::Sbx { eta } => {
                let u: f64 = rng.random();
                let beta = if u <= 0.5 {
                    (2.0 * u).powf(1.0 / (eta + 1.0))
                } else {
                    (1.0 / (2.0 * (1.0 - u))).powf(1.0 / (eta + 1.0))
                };
                let sign = if rng.random::<bool>() { 1.0 } else { -1.0 };
                a + 0.5 * (1.0 - sign * beta) * d
            }
        }
    }
}

/// GA configuration. Defaults: `NP = 10`, `G_max = 1000`, binary
/// tournaments, BLX-0.5 with rate 0.9, mutation rate `1/D` with sd 0.1 of
/// the box width, one elite, per-particle scope.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaConfig {
    /// Population size per particle (per-particle scope).
    pub np: usize,
    /// Generations.
    pub g_max: usize,
    /// Tournament size (≥ 1).
    pub tournament: usize,
    /// Crossover operator.
    pub crossover: Crossover,
    /// Probability of crossover for each child, in `[0, 1]`.
    pub crossover_rate: f64,
    /// Per-gene mutation probability in `[0, 1]`; `None` is `1/D`.
    pub mutation_rate: Option<f64>,
    /// Mutation standard deviation as a fraction of the box width (≥ 0).
    pub mutation_sd: f64,
    /// Rows kept unchanged each generation (the best ones), `< NP`.
    pub elitism: usize,
    /// Optional early stop.
    pub early_stop: Option<EarlyStop>,
    /// Population scope.
    pub scope: Scope,
}

impl Default for GaConfig {
    fn default() -> Self {
        Self {
            np: 10,
            g_max: 1000,
            tournament: 2,
            crossover: Crossover::default(),
            crossover_rate: 0.9,
            mutation_rate: None,
            mutation_sd: 0.1,
            elitism: 1,
            early_stop: None,
            scope: Scope::PerParticle,
        }
    }
}

#[inline]
fn tournament(fit: &[f64], size: usize, rng: &mut Rng) -> usize {
    let mut w = rng.random_range(0..fit.len());
    for _ in 1..size {
        let c = rng.random_range(0..fit.len());
        if fit[c] < fit[w] {
            w = c;
        }
    }
    w
}

/// A GA population's buffers: the next generation and its objectives,
/// the rank order and the elite flags.
#[derive(Debug, Clone)]
pub struct Breeding {
    next: Vec<f64>,
    fnext: Vec<f64>,
    order: Vec<usize>,
    elite: Vec<bool>,
}

impl Engine for GaConfig {
    type State = Breeding;
    type Extra = ();
    fn population_size(&self) -> usize {
        self.np
    }
    /// `NP >= 2` (the error names `field`) and `elitism < NP` (the error
    /// names `elitism`).
    fn check_np(&self, np: usize, field: &str) -> Result<()> {
        if np < 2 {
            return Err(Error::config(
                field,
                format!("a population needs at least 2 rows, got {np}"),
            ));
        }
        if self.elitism >= np {
            return Err(Error::config(
                "elitism",
                format!(
                    "must be smaller than NP = {np} (set by `{field}`), got {}",
                    self.elitism
                ),
            ));
        }
        Ok(())
    }
    fn validate(&self) -> Result<()> {
        if self.tournament == 0 {
            return Err(Error::config(
                "tournament",
                "tournament size must be at least 1, got 0",
            ));
        }
        if !(0.0..=1.0).contains(&self.crossover_rate) {
            return Err(Error::config(
                "crossover_rate",
                format!("must be in [0, 1], got {}", self.crossover_rate),
            ));
        }
        if let Some(p) = self.mutation_rate
            && !(0.0..=1.0).contains(&p)
        {
            return Err(Error::config(
                "mutation_rate",
                format!("must be in [0, 1], got {p}"),
            ));
        }
        if !(self.mutation_sd.is_finite() && self.mutation_sd >= 0.0) {
            return Err(Error::config(
                "mutation_sd",
                format!("must be finite and >= 0, got {}", self.mutation_sd),
            ));
        }
        match self.crossover {
            Crossover::Blx { alpha } if !(alpha.is_finite() && alpha >= 0.0) => {
                return Err(Error::config(
                    "crossover.alpha",
                    format!("must be finite and >= 0, got {alpha}"),
                ));
            }
            Crossover::Sbx { eta } if !(eta.is_finite() && eta > 0.0) => {
                return Err(Error::config(
                    "crossover.eta",
                    format!("must be finite and > 0, got {eta}"),
                ));
            }
            _ => {}
        }
        Ok(())
    }
    fn start(&self, pop: &SearchPopulation) -> Result<Breeding> {
        self.check_np(pop.np, "np")?;
        Ok(Breeding {
            next: pop.genomes.clone(),
            fnext: vec![0.0; pop.np],
            order: (0..pop.np).collect(),
            elite: vec![false; pop.np],
        })
    }
    fn step(
        &self,
        b: &mut Breeding,
        pop: &mut SearchPopulation,
        obj: &mut Evaluator<'_>,
        rng: &mut Rng,
    ) -> Generation {
        let (np, d) = (pop.np, pop.d);
        let pm = self.mutation_rate.unwrap_or(1.0 / d as f64);
        let Breeding {
            next,
            fnext,
            order,
            elite,
        } = b;
        for (k, o) in order.iter_mut().enumerate() {
            *o = k;
        }
        let fit = &pop.objectives;
        order.sort_unstable_by(|&a, &b| fit[a].total_cmp(&fit[b]).then(a.cmp(&b)));
        elite.iter_mut().for_each(|e| *e = false);
        for &k in &order[..self.elitism] {
            elite[k] = true;
        }
        for i in 0..np {
            let child = &mut next[i * d..(i + 1) * d];
            if elite[i] {
                child.copy_from_slice(pop.row(i));
                continue;
            }
            let p1 = tournament(fit, self.tournament, rng);
            let p2 = tournament(fit, self.tournament, rng);
            let (a, b) = (pop.row(p1), pop.row(p2));
            let cross = rng.random::<f64>() < self.crossover_rate;
            let (lo, hi) = pop.bounds(i);
            for j in 0..d {
                let ang = pop.angles[j];
                let dj = diff(b[j], a[j], ang); // b relative to a
                let mut g = a[j];
                if cross {
                    g = self.crossover.gene(a[j], dj, rng);
                }
                if rng.random::<f64>() < pm {
                    g += self.mutation_sd * (hi[j] - lo[j]) * rng.sample::<f64, _>(StandardNormal);
                }
                child[j] = clamp_gene(g, lo[j], hi[j], ang).0;
            }
        }
        obj.evaluate_rows(next, d, fnext);
        sanitize(fnext);
        std::mem::swap(&mut pop.genomes, next);
        std::mem::swap(&mut pop.objectives, fnext);
        Generation::spent(np)
    }
    fn finish(&self, _: Breeding, _: &SearchStats) {}
}

crate::population_optimizer!(GaConfig, "ga", "GA");
