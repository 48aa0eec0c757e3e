//! Adapts a [`GenomeModel`]'s particles to a [`GenomeProblem`] for the
//! optimiser stage.

use crate::error::Result;
use crate::model::{GenomeModel, StateModel};
use crate::optim::{
    GenomeProblem, OptimReport, Population, StepContext, WeightOptimizer, WeightUpdate,
};
use crate::particles::ParticleSet;

/// Type-erased access to a model's genome (fn pointers are `Copy`).
pub(super) struct Ops<M: StateModel> {
    pub(super) dim: fn(&M) -> usize,
    pub(super) get: fn(&M, &M::State, &mut [f64]),
    pub(super) set: fn(&M, &mut M::State, &[f64]),
    pub(super) angle: fn(&M, usize) -> bool,
}

impl<M: GenomeModel> Ops<M> {
    /// The accessors of a [`GenomeModel`].
    pub(super) fn of() -> Self {
        Ops {
            dim: <M as GenomeModel>::genome_dim,
            get: <M as GenomeModel>::genome,
            set: <M as GenomeModel>::set_genome,
            angle: <M as GenomeModel>::is_angle,
        }
    }
}

impl<M: StateModel> Clone for Ops<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M: StateModel> Copy for Ops<M> {}

/// The optimiser plus the model's genome accessors.
pub(super) struct GenomeStage<M: StateModel> {
    pub(super) optimizer: Box<dyn WeightOptimizer>,
    ops: Ops<M>,
    /// Half-width of the search box in population standard deviations
    /// (`FilterBuilder::box_sigmas`).
    pub(super) box_sigmas: f64,
    /// How the weights are set after the optimiser
    /// (`FilterBuilder::weight_update`, resolved by
    /// [`WeightUpdate::for_stage`]).
    pub(super) rule: WeightUpdate,
}

impl<M: StateModel> GenomeStage<M> {
    pub(super) fn new(optimizer: Box<dyn WeightOptimizer>) -> Self
    where
        M: GenomeModel,
    {
        Self {
            optimizer,
            ops: Ops::of(),
            box_sigmas: crate::optim::DEFAULT_BOX_SIGMAS,
            rule: WeightUpdate::Fitness,
        }
    }

    /// Runs the optimiser on the proposed particles, writes the moved
    /// genomes back into the states and sets the weights by the stage's
    /// rule. `prev` are the particles' parents
    /// (`None` at the first step), for the problem's log prior.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn run(
        &mut self,
        model: &M,
        t: usize,
        y: &M::Obs,
        set: &mut ParticleSet<M::State>,
        prev: Option<&[M::State]>,
        base: &[f64],
        seed: u64,
    ) -> Result<OptimReport> {
        let ops = self.ops;
        let d = (ops.dim)(model);
        let n = set.len();
        let mut genomes = vec![0.0; n * d];
        for (x, g) in set.states().iter().zip(genomes.chunks_mut(d)) {
            (ops.get)(model, x, g);
        }
        let half = spread(&genomes, d)
            .into_iter()
            .map(|s| self.box_sigmas * s.max(1e-9))
            .collect();
        let (states, lw) = set.parts_mut();
        let mut objectives = vec![f64::NAN; n];
        let report = {
            let problem = Problem {
                ops,
                model,
                t,
                y,
                states,
                prev,
                centres: genomes.clone(),
                half,
                d,
            };
            let pop = Population {
                genomes: &mut genomes,
                objectives: &mut objectives,
            };
            self.optimizer.optimize(
                &problem,
                pop,
                StepContext {
                    seed,
                    step: t as u64,
                },
            )?
        };
        self.rule.apply(lw, base, &objectives)?;
        for (x, g) in states.iter_mut().zip(genomes.chunks(d)) {
            (ops.set)(model, x, g);
        }
        Ok(report)
    }
}

/// Standard deviation of each genome dimension over the population.
fn spread(genomes: &[f64], d: usize) -> Vec<f64> {
    let n = (genomes.len() / d.max(1)) as f64;
    (0..d)
        .map(|j| {
            let mean = genomes.iter().skip(j).step_by(d).sum::<f64>() / n;
            let var = genomes
                .iter()
                .skip(j)
                .step_by(d)
                .map(|g| (g - mean).powi(2))
                .sum::<f64>()
                / n;
            var.sqrt()
        })
        .collect()
}

/// Particle `i`'s objective: `-log p(y_t | x_i with genome g)`; search box:
/// its proposed genome ± k population standard deviations per dimension
/// (`k` = `FilterBuilder::box_sigmas`, default 3);
/// log prior: `log p(x_i with genome g | x_{t-1}^i)` from the model's
/// transition density given the particle's parent (at `t = 0`, the
/// initial density), where the model knows it.
struct Problem<'a, M: StateModel> {
    ops: Ops<M>,
    model: &'a M,
    t: usize,
    y: &'a M::Obs,
    states: &'a [M::State],
    prev: Option<&'a [M::State]>,
    centres: Vec<f64>,
    half: Vec<f64>,
    d: usize,
}

impl<M: StateModel> GenomeProblem for Problem<'_, M> {
    fn dim(&self) -> usize {
        self.d
    }
    fn len(&self) -> usize {
        self.states.len()
    }
    fn objective(&self, i: usize, g: &[f64]) -> f64 {
        let mut x = self.states[i].clone();
        (self.ops.set)(self.model, &mut x, g);
        let l = -self.model.log_likelihood(self.t, &x, self.y);
        if l.is_nan() { f64::INFINITY } else { l }
    }
    fn is_angle(&self, j: usize) -> bool {
        (self.ops.angle)(self.model, j)
    }
    fn log_prior(&self, i: usize, g: &[f64]) -> Option<f64> {
        let mut x = self.states[i].clone();
        (self.ops.set)(self.model, &mut x, g);
        match self.prev {
            Some(prev) => self.model.transition_log_density(self.t, &prev[i], &x),
            None => self.model.initial_log_density(&x),
        }
    }
    fn bounds(&self, i: usize, lower: &mut [f64], upper: &mut [f64]) {
        let c = &self.centres[i * self.d..(i + 1) * self.d];
        for j in 0..self.d {
            lower[j] = c[j] - self.half[j];
            upper[j] = c[j] + self.half[j];
        }
    }
}
