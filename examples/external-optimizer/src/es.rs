use metapf::optim::prelude::*;
use metapf::rand::RngExt;
use metapf::rand_distr::StandardNormal;

/// The (1+λ) evolution strategy with λ = NP − 1: each generation the best
/// row is the parent and every other row becomes one of its offspring,
/// `parent + σ·width·N(0, 1)` per gene, repaired toward the row's own gene
/// (eq. 16); σ follows Rechenberg's 1/5 success rule.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OnePlusLambda {
    /// Initial step σ as a fraction of the box width, in (0, 1].
    pub sigma: f64,
    /// NP = 1 + λ rows per population.
    pub np: usize,
    /// Generations.
    pub g_max: usize,
    /// Optional early stop.
    pub early_stop: Option<EarlyStop>,
    /// Population scope.
    pub scope: Scope,
}

impl Default for OnePlusLambda {
    fn default() -> Self {
        Self { sigma: 0.2, np: 8, g_max: 20, early_stop: None, scope: Scope::PerParticle }
    }
}

impl Engine for OnePlusLambda {
    type State = f64; // σ of this population
    type Extra = ();
    fn population_size(&self) -> usize {
        self.np
    }
    fn validate(&self) -> Result<()> {
        match self.sigma > 0.0 && self.sigma <= 1.0 {
            true => Ok(()),
            false => Err(Error::config("sigma", format!("must be in (0, 1], got {}", self.sigma))),
        }
    }
    fn start(&self, _: &SearchPopulation) -> Result<f64> {
        Ok(self.sigma)
    }
    fn step(
        &self,
        sigma: &mut f64,
        pop: &mut SearchPopulation,
        obj: &mut Evaluator<'_>,
        rng: &mut Rng,
    ) -> Generation {
        let p = pop.best();
        let (parent, f_parent, mut wins) = (pop.row(p).to_vec(), pop.objectives[p], 0);
        let mut child = vec![0.0; pop.d];
        for i in (0..pop.np).filter(|&i| i != p) {
            let (lo, hi) = pop.bounds(i);
            for j in 0..pop.d {
                let x = parent[j] + *sigma * (hi[j] - lo[j]) * rng.sample::<f64, _>(StandardNormal);
                // eq. 16 toward the row's own gene, inside its box (the parent
                // lies in another particle's box under `Scope::ParticleSet`)
                child[j] = repair_gene(x, pop.row(i)[j], lo[j], hi[j], pop.angles[j], rng);
            }
            let f = obj.evaluate(i, &child);
            wins += usize::from(f < f_parent);
            pop.set_row(i, &child, f);
        }
        *sigma *= if 5 * wins > pop.np - 1 { 1.22 } else { 0.82 };
        Generation::spent(pop.np - 1)
    }
    fn finish(&self, _: f64, _: &SearchStats) {}
}

metapf::population_optimizer!(OnePlusLambda, "one-plus-lambda", "(1+λ)-ES");
