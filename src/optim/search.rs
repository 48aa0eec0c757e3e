//! What every population-based engine (DE, PSO, GA) works on: a
//! [`SearchPopulation`] of `NP` genomes with their objective values and
//! search box, an [`Evaluator`] that evaluates them, and the
//! bound handling shared by the engines (eq. 16 repair of every gene: an
//! angle gene is repaired relative to its box centre and wrapped when
//! stored; [`clamp_gene`] for the engines that clamp).

use crate::error::{Error, Result};
use crate::num::wrap_angle;
use crate::par::prelude::*;
use crate::rng::Rng;
use rand::RngExt;

/// `NP` genomes of length `D`, row-major, with their objective values and
/// their search box.
///
/// The box is either shared by all rows (a per-particle population, a plain
/// function) or given per row (the particle-set scope, where row `i` is
/// particle `i` and has that particle's box).
#[derive(Debug, Clone, PartialEq)]
pub struct SearchPopulation {
    /// Population size `NP`.
    pub np: usize,
    /// Genome length `D`.
    pub d: usize,
    /// Genomes, row `i` is `genomes[i*D..(i+1)*D]`.
    pub genomes: Vec<f64>,
    /// Objective of each row (`+inf` until evaluated; NaN is stored as `+inf`).
    pub objectives: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    per_row_bounds: bool,
    /// Whether dimension `j` is an angle: repaired into the box relative to
    /// the box centre ([`repair_gene`]) and stored wrapped to (-π, π].
    pub angles: Vec<bool>,
}

impl SearchPopulation {
    /// `NP` genomes drawn uniformly in `[lower, upper]` (eq. 9:
    /// `x_{j,i,0} = x_j^L + rand_{j,i}·(x_j^U − x_j^L)`), not yet evaluated.
    pub fn uniform(
        lower: &[f64],
        upper: &[f64],
        np: usize,
        angles: &[bool],
        rng: &mut Rng,
    ) -> Result<Self> {
        let d = angles.len();
        let genomes = vec![0.0; np * d];
        let mut p = Self::with_bounds(genomes, lower.to_vec(), upper.to_vec(), false, np, angles)?;
        for i in 0..np {
            p.randomize_row(i, rng);
        }
        Ok(p)
    }

    /// A population from given genomes (`genomes.len() == NP·D`) and a box
    /// shared by all rows (`lower.len() == D`) or given per row
    /// (`lower.len() == NP·D`), not yet evaluated.
    pub fn from_genomes(
        genomes: Vec<f64>,
        lower: Vec<f64>,
        upper: Vec<f64>,
        angles: &[bool],
    ) -> Result<Self> {
        let d = angles.len();
        if d == 0 {
            return Err(Error::input("genomes", "genome dimension is 0"));
        }
        if !genomes.len().is_multiple_of(d) {
            return Err(Error::input(
                "genomes",
                format!("{} values are not rows of D = {d}", genomes.len()),
            ));
        }
        let np = genomes.len() / d;
        let per_row = lower.len() != d;
        Self::with_bounds(genomes, lower, upper, per_row, np, angles)
    }

    fn with_bounds(
        genomes: Vec<f64>,
        lower: Vec<f64>,
        upper: Vec<f64>,
        per_row: bool,
        np: usize,
        angles: &[bool],
    ) -> Result<Self> {
        let d = angles.len();
        let want = if per_row { np * d } else { d };
        if lower.len() != want || upper.len() != want {
            return Err(Error::input(
                "bounds",
                format!(
                    "expected {want} lower and upper bounds, got {} and {}",
                    lower.len(),
                    upper.len()
                ),
            ));
        }
        for (k, (lo, hi)) in lower.iter().zip(&upper).enumerate() {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(Error::input(
                    format!("bounds[{}]", k % d),
                    format!("need finite lower <= upper, got [{lo}, {hi}]"),
                ));
            }
        }
        Ok(Self {
            np,
            d,
            genomes,
            objectives: vec![f64::INFINITY; np],
            lower,
            upper,
            per_row_bounds: per_row,
            angles: angles.to_vec(),
        })
    }

    /// Row `i` drawn afresh uniformly within its box (eq. 9); angles are
    /// stored wrapped.
    pub fn randomize_row(&mut self, i: usize, rng: &mut Rng) {
        let d = self.d;
        let b = if self.per_row_bounds { i * d } else { 0 };
        for j in 0..d {
            let (lo, hi) = (self.lower[b + j], self.upper[b + j]);
            self.genomes[i * d + j] =
                store_gene(lo + rng.random::<f64>() * (hi - lo), self.angles[j]);
        }
    }

    /// The box of row `i`: `(lower, upper)`.
    #[inline]
    pub fn bounds(&self, i: usize) -> (&[f64], &[f64]) {
        let d = self.d;
        let b = if self.per_row_bounds { i * d } else { 0 };
        (&self.lower[b..b + d], &self.upper[b..b + d])
    }

    /// The box shared by every row, if the box is not given per row.
    #[inline]
    pub fn shared_bounds(&self) -> Option<(&[f64], &[f64])> {
        (!self.per_row_bounds).then(|| self.bounds(0))
    }

    /// Row `i`.
    #[inline]
    pub fn row(&self, i: usize) -> &[f64] {
        &self.genomes[i * self.d..(i + 1) * self.d]
    }

    /// Replaces row `i` by `genome` with its objective `value` (NaN is
    /// stored as `+inf`).
    #[inline]
    pub fn set_row(&mut self, i: usize, genome: &[f64], value: f64) {
        let d = self.d;
        self.genomes[i * d..(i + 1) * d].copy_from_slice(genome);
        self.objectives[i] = if value.is_nan() { f64::INFINITY } else { value };
    }

    /// Evaluates every row; returns the number of evaluations (`NP`).
    pub fn evaluate_all(&mut self, obj: &mut Evaluator<'_>) -> usize {
        obj.evaluate_rows(&self.genomes, self.d, &mut self.objectives);
        sanitize(&mut self.objectives);
        self.np
    }

    /// Index of the row with the lowest objective (ties: lowest index).
    #[inline]
    pub fn best(&self) -> usize {
        argmin(&self.objectives)
    }
}

/// A uniform index in `0..n` from one 64-bit draw (DE's index draws): Lemire's
/// multiply-shift without its rejection step, so the bias is at most
/// `n / 2^64` (immaterial for population indices), and the draw costs one
/// generator step.
#[inline(always)]
pub fn below(rng: &mut Rng, n: usize) -> usize {
    use rand::Rng as _;
    ((u128::from(rng.next_u64()) * n as u128) >> 64) as usize
}

/// Index of the smallest value (ties: lowest index; NaN never wins).
#[inline]
pub(crate) fn argmin(v: &[f64]) -> usize {
    let mut b = 0;
    for (i, &f) in v.iter().enumerate().skip(1) {
        if f < v[b] {
            b = i;
        }
    }
    b
}

/// NaN objective values become `+inf` so that comparisons stay total.
#[inline]
pub fn sanitize(f: &mut [f64]) {
    for v in f {
        if v.is_nan() {
            *v = f64::INFINITY;
        }
    }
}

/// What an engine evaluates genomes with: row `r`'s genome is evaluated in
/// row `r`'s context (in a particle set, particle `r`'s map or state).
///
/// [`Evaluator::new`] makes one from any `FnMut(row, genome) -> objective`
/// closure; the filter stage makes its own, which evaluates a whole
/// generation at once (in parallel over a particle set, or with what
/// depends only on the particle gathered once, see
/// [`crate::optim::GenomeProblem::objectives`]).
pub struct Evaluator<'a> {
    inner: &'a mut (dyn Evaluate + 'a),
}

impl std::fmt::Debug for Evaluator<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Evaluator")
    }
}

impl<'a> Evaluator<'a> {
    /// An evaluator that calls `f(row, genome)` for every genome.
    pub fn new<F: FnMut(usize, &[f64]) -> f64>(f: &'a mut F) -> Self {
        Self { inner: f }
    }

    /// An evaluator that calls `f(genomes, d, out)` once for a whole block
    /// of rows (`out.len()` rows of `d` values, row-major), e.g. a
    /// vectorised objective in another language: an engine's generation is
    /// one call, a single genome a call with one row. Gives the same
    /// values, hence the same search, as [`Evaluator::new`] with the same
    /// function row by row.
    pub fn batch<F: FnMut(&[f64], usize, &mut [f64])>(f: &'a mut Batch<F>) -> Self {
        Self { inner: f }
    }

    fn of(inner: &'a mut (dyn Evaluate + 'a)) -> Self {
        Self { inner }
    }

    /// Objective of `genome` in the context of row `row`.
    #[inline]
    pub fn evaluate(&mut self, row: usize, genome: &[f64]) -> f64 {
        self.inner.one(row, genome)
    }

    /// Evaluates every row of `genomes` (`out.len()` rows of `d`, row `r`
    /// in row `r`'s context) into `out`.
    #[inline]
    pub fn evaluate_rows(&mut self, genomes: &[f64], d: usize, out: &mut [f64]) {
        self.inner.rows(genomes, d, out)
    }
}

/// The evaluators behind [`Evaluator`] (private: a user makes one from a
/// closure).
trait Evaluate {
    fn one(&mut self, row: usize, genome: &[f64]) -> f64;
    fn rows(&mut self, genomes: &[f64], d: usize, out: &mut [f64]) {
        for (r, (g, o)) in genomes.chunks_exact(d).zip(out.iter_mut()).enumerate() {
            *o = self.one(r, g);
        }
    }
}

/// A block objective for [`Evaluator::batch`]: `Batch(f)` with
/// `f(genomes, d, out)`.
#[derive(Debug)]
pub struct Batch<F>(pub F);

impl<F: FnMut(&[f64], usize, &mut [f64])> Evaluate for Batch<F> {
    fn one(&mut self, _row: usize, genome: &[f64]) -> f64 {
        let mut v = [f64::NAN];
        (self.0)(genome, genome.len(), &mut v);
        v[0]
    }
    fn rows(&mut self, genomes: &[f64], d: usize, out: &mut [f64]) {
        (self.0)(&genomes[..out.len() * d], d, out)
    }
}

impl<F: FnMut(usize, &[f64]) -> f64> Evaluate for F {
    #[inline]
    fn one(&mut self, row: usize, genome: &[f64]) -> f64 {
        self(row, genome)
    }
}

/// A population whose rows are the particles of a [`crate::optim::GenomeProblem`]:
/// row `r` in particle `r`'s context; a generation is evaluated in parallel
/// (each evaluation is a pure function of its row, so the result does not
/// depend on the thread count).
pub(crate) struct ParticleSetObjective<'a> {
    pub(crate) problem: &'a dyn crate::optim::GenomeProblem,
}

impl ParticleSetObjective<'_> {
    pub(crate) fn evaluator(&mut self) -> Evaluator<'_> {
        Evaluator::of(self)
    }
}

impl Evaluate for ParticleSetObjective<'_> {
    #[inline]
    fn one(&mut self, row: usize, genome: &[f64]) -> f64 {
        self.problem.objective(row, genome)
    }
    fn rows(&mut self, genomes: &[f64], d: usize, out: &mut [f64]) {
        let p = self.problem;
        out.par_iter_mut()
            .zip(genomes.par_chunks_exact(d))
            .enumerate()
            .with_min_len(8)
            .for_each(|(r, (o, g))| *o = p.objective(r, g));
    }
}

/// Every row of a per-particle population is evaluated in particle `i`'s
/// context.
pub(crate) struct OneParticleObjective<'a> {
    pub(crate) problem: &'a dyn crate::optim::GenomeProblem,
    pub(crate) particle: usize,
}

impl OneParticleObjective<'_> {
    pub(crate) fn evaluator(&mut self) -> Evaluator<'_> {
        Evaluator::of(self)
    }
}

impl Evaluate for OneParticleObjective<'_> {
    #[inline]
    fn one(&mut self, _row: usize, genome: &[f64]) -> f64 {
        self.problem.objective(self.particle, genome)
    }
    #[inline]
    fn rows(&mut self, genomes: &[f64], _d: usize, out: &mut [f64]) {
        self.problem.objectives(self.particle, genomes, out);
    }
}

/// Bound repair of eq. 16 for one gene of trial `u` with target value `x`:
/// `u > U → U + rand·(x − U)`, `u < L → L + rand·(x − L)`, unchanged
/// otherwise. With a target inside `[L, U]` the result is inside too; a
/// target outside its box (possible only when the caller supplies one)
/// is clamped afterwards. Plain reals only: an angle gene goes through
/// [`repair_gene`].
#[inline(always)]
pub fn repair_eq16(u: f64, x: f64, lo: f64, hi: f64, rng: &mut Rng) -> f64 {
    if u > hi {
        (hi + rng.random::<f64>() * (x - hi)).clamp(lo, hi)
    } else if u < lo {
        (lo + rng.random::<f64>() * (x - lo)).clamp(lo, hi)
    } else {
        u
    }
}

/// A gene as seen from its box `[lo, hi]`: an angle is taken as
/// `c + wrap(v − c)` with `c` the box centre (the representative of `v`
/// nearest the box, continuous across ±π); any other gene is `v` itself.
#[inline(always)]
pub fn unwrap_to_box(v: f64, lo: f64, hi: f64, angle: bool) -> f64 {
    if angle {
        let c = 0.5 * (lo + hi);
        c + wrap_angle(v - c)
    } else {
        v
    }
}

/// A gene as stored: an angle wraps to (-π, π], any other gene is kept.
#[inline(always)]
pub fn store_gene(v: f64, angle: bool) -> f64 {
    if angle { wrap_angle(v) } else { v }
}

/// Eq. 16 on every gene, the heading included: trial gene `u` with target
/// value `x`, both taken relative to the box ([`unwrap_to_box`]), repaired
/// by [`repair_eq16`], and stored ([`store_gene`]). For a non-angle gene
/// this is exactly [`repair_eq16`].
#[inline(always)]
pub fn repair_gene(u: f64, x: f64, lo: f64, hi: f64, angle: bool, rng: &mut Rng) -> f64 {
    if angle {
        let (u, x) = (
            unwrap_to_box(u, lo, hi, true),
            unwrap_to_box(x, lo, hi, true),
        );
        store_gene(repair_eq16(u, x, lo, hi, rng), true)
    } else {
        repair_eq16(u, x, lo, hi, rng)
    }
}

/// Whether [`repair_gene`] gives back `x` itself, bit for bit and without
/// a random draw, when trial and target gene are both `x`.
#[inline]
pub fn repair_keeps(x: f64, lo: f64, hi: f64, angle: bool) -> bool {
    let r = unwrap_to_box(x, lo, hi, angle);
    !(r > hi || r < lo) && store_gene(r, angle).to_bits() == x.to_bits()
}

/// `a − b`, wrapped to (-π, π] when the dimension is an angle.
#[inline(always)]
pub fn diff(a: f64, b: f64, angle: bool) -> f64 {
    if angle { wrap_angle(a - b) } else { a - b }
}

/// Puts a gene back in its box without randomness (PSO and GA):
/// the gene relative to the box ([`unwrap_to_box`]) clamped to `[lo, hi]`
/// and stored ([`store_gene`]); also whether it had left the box.
#[inline]
pub fn clamp_gene(v: f64, lo: f64, hi: f64, angle: bool) -> (f64, bool) {
    let r = unwrap_to_box(v, lo, hi, angle);
    let out = r < lo || r > hi;
    (store_gene(r.clamp(lo, hi), angle), out)
}
