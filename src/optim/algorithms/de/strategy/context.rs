//! What a strategy sees for one target vector.

use crate::optim::search::diff;
use crate::rng::Rng;

/// The objective of one genome in the target's context (see
/// [`MutationContext::evaluate_with`]).
pub type TargetObjective<'a> = &'a mut dyn FnMut(&[f64]) -> f64;

/// What a [`super::MutationStrategy`] sees for one target vector `x_i`:
/// the population of generation `G` (genomes and objective values), which
/// rows are the target, the best and the random vectors, `F`, a random
/// stream and, when the engine supplies one, the target's objective.
///
/// The engine builds one per target without allocating: the rows are
/// indices into the population. A test builds one from any vectors.
pub struct MutationContext<'a> {
    /// Genomes of generation `G`, row-major (`NP × D`).
    pub genomes: &'a [f64],
    /// Objective value of each row (`NP`; lower is better).
    pub objectives: &'a [f64],
    /// Genome length `D`.
    pub d: usize,
    /// `angles[j]`: dimension `j` is an angle (its differences wrap). May
    /// be empty when no dimension is.
    pub angles: &'a [bool],
    /// Row of the target vector `x_{i,G}`.
    pub target: usize,
    /// Row of the best vector of generation `G`, `x_{best,G}`.
    pub best: usize,
    /// `r[m − 1]` is the row of `x_rm` (the paper's numbering: `x_r1` is
    /// `r[0]`). Entries below the strategy's
    /// [`super::MutationStrategy::first_vector`] are unused.
    pub r: &'a [usize],
    /// Scale factor `F` for this mutant vector.
    pub f: f64,
    /// The target's random stream (the draws a strategy makes here come
    /// after the engine's draws of the indices, `F` and `CR`).
    pub rng: &'a mut Rng,
    /// The objective in the target's context, if any (see
    /// [`MutationContext::evaluate_with`]).
    pub objective: Option<TargetObjective<'a>>,
    /// A buffer of `D` values for [`MutationContext::evaluate_with`].
    pub scratch: &'a mut [f64],
    /// Objective evaluations spent by the strategy (the engine adds them
    /// to its count).
    pub evaluations: usize,
}

impl<'a> MutationContext<'a> {
    /// Row `k` of the population.
    #[inline(always)]
    pub fn row(&self, k: usize) -> &'a [f64] {
        let d = self.d;
        &self.genomes[k * d..k * d + d]
    }

    /// The random vector `x_rm` (`m` from 1, as in the paper).
    #[inline(always)]
    pub fn x_r(&self, m: usize) -> &'a [f64] {
        self.row(self.r[m - 1])
    }

    /// Objective value of `x_rm`.
    #[inline(always)]
    pub fn objective_r(&self, m: usize) -> f64 {
        self.objectives[self.r[m - 1]]
    }

    /// The target vector `x_i`.
    #[inline(always)]
    pub fn x_i(&self) -> &'a [f64] {
        self.row(self.target)
    }

    /// The generation's best vector `x_best`.
    #[inline(always)]
    pub fn x_best(&self) -> &'a [f64] {
        self.row(self.best)
    }

    /// Whether dimension `j` is an angle.
    #[inline(always)]
    pub fn is_angle(&self, j: usize) -> bool {
        !self.angles.is_empty() && self.angles[j]
    }

    /// `a − b` along dimension `j`, wrapped when it is an angle.
    #[inline(always)]
    pub fn sub(&self, a: f64, b: f64, j: usize) -> f64 {
        if self.angles.is_empty() {
            a - b
        } else {
            diff(a, b, self.angles[j])
        }
    }

    /// `mean(a, b)` along dimension `j`: `(a + b)/2`, or for an angle the
    /// midpoint along the shorter arc, `a + wrap(b − a)/2` (not wrapped
    /// itself: the trial is repaired and wrapped after crossover).
    #[inline(always)]
    pub fn mean(&self, a: f64, b: f64, j: usize) -> f64 {
        if self.angles.is_empty() || !self.angles[j] {
            0.5 * (a + b)
        } else {
            a + 0.5 * diff(b, a, true)
        }
    }

    /// Fills the scratch buffer (`D` values) with `fill`, evaluates the
    /// objective there in the target's context and counts the evaluation;
    /// NaN comes back as `+inf`.
    ///
    /// # Panics
    /// When the context has no objective (the engine always gives one).
    pub fn evaluate_with(&mut self, fill: impl FnOnce(&mut [f64])) -> f64 {
        let d = self.d;
        fill(&mut self.scratch[..d]);
        let objective = self
            .objective
            .as_mut()
            .expect("MutationContext::evaluate_with needs an objective");
        self.evaluations += 1;
        let v = objective(&self.scratch[..d]);
        if v.is_nan() { f64::INFINITY } else { v }
    }
}

impl std::fmt::Debug for MutationContext<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MutationContext")
            .field("d", &self.d)
            .field("target", &self.target)
            .field("best", &self.best)
            .field("r", &self.r)
            .field("f", &self.f)
            .field("evaluations", &self.evaluations)
            .finish_non_exhaustive()
    }
}

/// What a by-generation strategy
/// ([`super::MutationStrategy::by_generation`]) sees: the population of
/// generation `G` and, for each target it mutates, the indices and `F` the
/// engine drew, as a [`MutationContext`] would show them one by one.
pub struct GenerationContext<'a> {
    /// Genomes of generation `G`, row-major (`NP × D`).
    pub genomes: &'a [f64],
    /// Objective value of each row (`NP`; lower is better).
    pub objectives: &'a [f64],
    /// Genome length `D`.
    pub d: usize,
    /// `angles[j]`: dimension `j` is an angle; may be empty when none is.
    pub angles: &'a [bool],
    /// Row of the generation's best vector.
    pub best: usize,
    /// The rows this call mutates, ascending (`m` of them): mutant `q` is
    /// target `targets[q]`'s.
    pub targets: &'a [usize],
    /// `m × width` random-vector rows: `r[q * width + n − 1]` is target
    /// `q`'s `x_rn` (as [`MutationContext::r`]; slots below the strategy's
    /// first vector hold the target).
    pub r: &'a [usize],
    /// Slots per target in `r`.
    pub width: usize,
    /// `F` for each target.
    pub f: &'a [f64],
    /// The population's stream (its draws here come after every target's
    /// index, `F` and `CR` draws, and before the crossovers).
    pub rng: &'a mut Rng,
}

impl std::fmt::Debug for GenerationContext<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GenerationContext")
            .field("d", &self.d)
            .field("best", &self.best)
            .field("targets", &self.targets)
            .finish()
    }
}

impl GenerationContext<'_> {
    /// Target `q`'s view, as [`MutationContext`] (no objective: a
    /// by-generation strategy evaluates nothing). `scratch` is a buffer of
    /// at least `2·D` values.
    pub fn target<'b>(&'b mut self, q: usize, scratch: &'b mut [f64]) -> MutationContext<'b> {
        let w = self.width;
        MutationContext {
            genomes: self.genomes,
            objectives: self.objectives,
            d: self.d,
            angles: self.angles,
            target: self.targets[q],
            best: self.best,
            r: &self.r[q * w..q * w + w],
            f: self.f[q],
            rng: self.rng,
            objective: None,
            scratch,
            evaluations: 0,
        }
    }
}
