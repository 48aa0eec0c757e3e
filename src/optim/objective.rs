//! The engines on a plain function: an [`Objective`] generic over the float
//! type (`f64`, `f32`), the classic test functions, and [`minimize`].
//!
//! [`minimize`] runs exactly the engine code of the filter stage (the same
//! [`crate::optim::engine::search`] loop of DE, PSO and GA) on one population.
//! The engines compute in `f64`; the genome is converted to `F` at the
//! objective boundary and the value back to `f64` (for `f32` that means
//! the objective sees `f32`-rounded points, which is what an `f32` user
//! asked for).

use super::WeightOptimizer;
use super::search::{Batch, Evaluator, SearchPopulation};
use crate::error::{Error, Result};
use crate::rng::{purpose, stream};
use num_traits::Float;

/// A function to minimise over `F`-valued vectors.
///
/// Any `Fn(&[F]) -> F` closure is one.
pub trait Objective<F: Float> {
    /// `f(x)`.
    fn value(&self, x: &[F]) -> F;
}

impl<F: Float, T: Fn(&[F]) -> F> Objective<F> for T {
    #[inline]
    fn value(&self, x: &[F]) -> F {
        self(x)
    }
}

#[inline]
fn c<F: Float>(v: f64) -> F {
    F::from(v).unwrap_or_else(F::nan)
}

/// Sphere `Σ x_j²`; minimum 0 at the origin; usual box `[-100, 100]^D`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Sphere;

impl<F: Float> Objective<F> for Sphere {
    #[inline]
    fn value(&self, x: &[F]) -> F {
        x.iter().fold(F::zero(), |s, &v| s + v * v)
    }
}

/// Rosenbrock `Σ 100 (x_{j+1} − x_j²)² + (1 − x_j)²`; minimum 0 at
/// `(1, …, 1)`; usual box `[-30, 30]^D`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Rosenbrock;

impl<F: Float> Objective<F> for Rosenbrock {
    fn value(&self, x: &[F]) -> F {
        let (h, one) = (c::<F>(100.0), F::one());
        x.windows(2).fold(F::zero(), |s, w| {
            let a = w[1] - w[0] * w[0];
            let b = one - w[0];
            s + h * a * a + b * b
        })
    }
}

/// Rastrigin `10 D + Σ (x_j² − 10 cos 2π x_j)`; minimum 0 at the origin;
/// usual box `[-5.12, 5.12]^D`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Rastrigin;

impl<F: Float> Objective<F> for Rastrigin {
    fn value(&self, x: &[F]) -> F {
        let (ten, tau) = (c::<F>(10.0), c::<F>(std::f64::consts::TAU));
        x.iter().fold(ten * c(x.len() as f64), |s, &v| {
            s + v * v - ten * (tau * v).cos()
        })
    }
}

/// Ackley `−20 exp(−0.2 √(Σx²/D)) − exp(Σ cos 2πx / D) + 20 + e`; minimum 0
/// at the origin; usual box `[-32, 32]^D`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Ackley;

impl<F: Float> Objective<F> for Ackley {
    fn value(&self, x: &[F]) -> F {
        let n = c::<F>(x.len().max(1) as f64);
        let tau = c::<F>(std::f64::consts::TAU);
        let sq = x.iter().fold(F::zero(), |s, &v| s + v * v);
        let cs = x.iter().fold(F::zero(), |s, &v| s + (tau * v).cos());
        let twenty = c::<F>(20.0);
        -twenty * (c::<F>(-0.2) * (sq / n).sqrt()).exp() - (cs / n).exp()
            + twenty
            + c(std::f64::consts::E)
    }
}

/// The result of [`minimize`].
#[derive(Debug, Clone, PartialEq)]
pub struct Minimum<F> {
    /// The best point found.
    pub x: Vec<F>,
    /// Its objective value.
    pub value: F,
    /// Objective evaluations, the initial population's included.
    pub evaluations: usize,
    /// Generations run.
    pub generations: usize,
    /// Best objective after each generation (non-increasing for DE).
    pub trace: Vec<f64>,
    /// Strategy in use at the end (DE, MDE).
    pub strategy: Option<String>,
    /// When an MDE winner was chosen (generation).
    pub selected_at: Option<usize>,
}

/// Minimises `objective` over the box `bounds[j] = (lower_j, upper_j)`
/// with `optimizer`, from `seed`, spending at most `budget` objective
/// evaluations (the initial population included); the optimiser's `G_max`
/// and early stop apply too, so give it a large `g_max` for a purely
/// budget-limited run. The population is `NP` uniform draws in the box
/// (eq. 9) from `stream(seed, [OPTIMISE])`.
///
/// ```
/// use metapf::optim::{minimize, objective::Sphere, presets};
/// let mut de = presets::de_fastslam();
/// de.np = 20;
/// de.g_max = 10_000;
/// let m = minimize(&de, &Sphere, &[(-5.0f32, 5.0); 4], 7, 20_000)?;
/// assert!(m.value < 1e-6);
/// assert!(m.evaluations <= 20_000);
/// # Ok::<(), metapf::Error>(())
/// ```
pub fn minimize<F: Float, O: Objective<F> + ?Sized>(
    optimizer: &dyn WeightOptimizer,
    objective: &O,
    bounds: &[(F, F)],
    seed: u64,
    budget: usize,
) -> Result<Minimum<F>> {
    let as_f64 = |v: F| v.to_f64().unwrap_or(f64::NAN);
    let lower: Vec<f64> = bounds.iter().map(|b| as_f64(b.0)).collect();
    let upper: Vec<f64> = bounds.iter().map(|b| as_f64(b.1)).collect();
    let mut scratch: Vec<F> = vec![F::zero(); bounds.len()];
    let mut value = |_: usize, g: &[f64]| -> f64 {
        for (s, &v) in scratch.iter_mut().zip(g) {
            *s = c(v);
        }
        as_f64(objective.value(&scratch))
    };
    let m = search_box(
        optimizer,
        &lower,
        &upper,
        &mut Evaluator::new(&mut value),
        seed,
        budget,
    )?;
    Ok(Minimum {
        x: m.x.into_iter().map(c).collect(),
        value: c(m.value),
        evaluations: m.evaluations,
        generations: m.generations,
        trace: m.trace,
        strategy: m.strategy,
        selected_at: m.selected_at,
    })
}

/// [`minimize`] with an objective that takes a whole block of genomes at
/// once: `objective(genomes, d, out)` writes the values of the
/// `out.len()` rows of `genomes` (row-major, `d` per row) into `out`. A
/// generation is one call (the initial population another), so an
/// objective in a vectorised language pays its call overhead once per
/// generation. Same search, to the bit, as [`minimize`] with the same
/// values.
///
/// ```
/// use metapf::optim::{minimize_batch, presets};
/// let mut de = presets::de_fastslam();
/// de.np = 20;
/// de.g_max = 10_000;
/// let mut calls = 0;
/// let mut sphere = |g: &[f64], d: usize, out: &mut [f64]| {
///     calls += 1;
///     for (row, o) in g.chunks_exact(d).zip(out.iter_mut()) {
///         *o = row.iter().map(|v| v * v).sum();
///     }
/// };
/// let m = minimize_batch(&de, &mut sphere, &[(-5.0, 5.0); 4], 7, 20_000)?;
/// assert!(m.value < 1e-6);
/// assert!(calls <= 20_000 / 20);
/// # Ok::<(), metapf::Error>(())
/// ```
pub fn minimize_batch<B: FnMut(&[f64], usize, &mut [f64])>(
    optimizer: &dyn WeightOptimizer,
    objective: B,
    bounds: &[(f64, f64)],
    seed: u64,
    budget: usize,
) -> Result<Minimum<f64>> {
    let lower: Vec<f64> = bounds.iter().map(|b| b.0).collect();
    let upper: Vec<f64> = bounds.iter().map(|b| b.1).collect();
    let mut batch = Batch(objective);
    search_box(
        optimizer,
        &lower,
        &upper,
        &mut Evaluator::batch(&mut batch),
        seed,
        budget,
    )
}

/// The search behind [`minimize`] and [`minimize_batch`].
fn search_box(
    optimizer: &dyn WeightOptimizer,
    lower: &[f64],
    upper: &[f64],
    eval: &mut Evaluator<'_>,
    seed: u64,
    budget: usize,
) -> Result<Minimum<f64>> {
    optimizer.validate()?;
    let optimizer = optimizer.searcher().ok_or_else(|| {
        Error::config(
            "type",
            format!(
                "`{}` is not a population method: it cannot minimise a plain function",
                optimizer.name()
            ),
        )
    })?;
    let d = lower.len();
    if d == 0 {
        return Err(Error::input("bounds", "no dimension given"));
    }
    let np = optimizer.population_size();
    if budget < np {
        return Err(Error::config(
            "budget",
            format!("{budget} evaluations cannot even evaluate the NP = {np} initial genomes"),
        ));
    }
    let mut rng = stream(seed, &[purpose::OPTIMISE]);
    let mut pop = SearchPopulation::uniform(lower, upper, np, &vec![false; d], &mut rng)?;
    let initial = pop.evaluate_all(eval);
    let mut limits = optimizer.limits();
    limits.max_evaluations = Some(budget - initial);
    let mut trace = Vec::with_capacity(limits.g_max.min(budget / np.max(1) + 1));
    let s = optimizer.search(&mut pop, eval, &mut rng, limits, Some(&mut trace))?;
    let b = pop.best();
    Ok(Minimum {
        x: pop.row(b).to_vec(),
        value: pop.objectives[b],
        evaluations: initial + s.stats.evaluations,
        generations: s.stats.generations,
        trace,
        strategy: s.strategy,
        selected_at: s.selected_at,
    })
}
