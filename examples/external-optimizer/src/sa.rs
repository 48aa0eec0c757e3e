use metapf::optim::prelude::*;
use metapf::rand::RngExt;

/// Simulated annealing per particle: `steps` uniform moves of
/// `±step·width`, accepted with probability `min(1, exp(−Δf / T))`, the
/// temperature falling geometrically from `t0` by `cooling` per move.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Annealing {
    /// Moves per particle and filter step.
    pub steps: usize,
    /// Move half-width as a fraction of the box width, in (0, 1].
    pub step: f64,
    /// Initial temperature (> 0).
    pub t0: f64,
    /// Temperature factor per move, in (0, 1].
    pub cooling: f64,
}

impl Default for Annealing {
    fn default() -> Self {
        Self { steps: 30, step: 0.1, t0: 1.0, cooling: 0.9 }
    }
}

#[typetag::serde(name = "sa")]
impl WeightOptimizer for Annealing {
    fn name(&self) -> String {
        format!("SA({} moves)", self.steps)
    }
    fn validate(&self) -> Result<()> {
        let unit = |v: f64| v > 0.0 && v <= 1.0;
        match () {
            _ if self.steps == 0 => Err(Error::config("steps", "must be at least 1")),
            _ if !unit(self.step) => Err(Error::config("step", "must be in (0, 1]")),
            _ if !(self.t0 > 0.0 && self.t0.is_finite()) => Err(Error::config("t0", "must be > 0")),
            _ if !unit(self.cooling) => Err(Error::config("cooling", "must be in (0, 1]")),
            _ => Ok(()),
        }
    }
    fn optimize(&mut self, p: &dyn GenomeProblem, pop: Population, ctx: StepContext) -> Result<OptimReport> {
        per_particle(p, pop, ctx, |w| {
            let mut t = self.t0;
            for _ in 0..self.steps {
                let f = w.propose(|_, x, width, r| x + self.step * width * (2.0 * r.random::<f64>() - 1.0));
                if f <= w.fx() || w.rng.random::<f64>() < (-(f - w.fx()) / t).exp() {
                    w.accept();
                }
                t *= self.cooling;
            }
        })
    }
}
