//! Particle swarm optimisation as a filter stage (type tag `pso`), e.g.
//! PSO-FastSLAM.
//!
//! Each member `i` of a swarm has a position `x_i`, a velocity `v_i` and
//! its best position so far `p_i`; `g` is the best of the `p_i` (global best
//! within the population). Per generation and dimension, with
//! `r1, r2 ~ U(0, 1)`:
//! `v ← w·v + c1·r1·(p_i − x_i) + c2·r2·(g − x_i)`, `|v_j| ≤ κ·(x_j^U − x_j^L)`,
//! `x ← x + v`; a position leaving the box is clamped to it and that
//! velocity component set to 0; angle dimensions use wrapped differences,
//! are bounded like the others relative to their box centre and are stored
//! wrapped. Velocities start at 0, positions at the population (eq. 9 draws
//! plus the particle itself, or the particle set). At the end the
//! population holds the `p_i`: per-particle scope takes the best, the
//! particle-set scope gives particle `i` its `p_i`.

use crate::error::{Error, Result};

use crate::optim::engine::{EarlyStop, Engine, Generation, SearchStats};
use crate::optim::scope::Scope;
use crate::optim::search::{Evaluator, SearchPopulation, clamp_gene, diff, sanitize};
use crate::rng::Rng;
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// PSO configuration. Defaults: `NP = 10`, `G_max = 1000`, Clerc–Kennedy
/// constriction values `w = 0.7298`, `c1 = c2 = 1.49618`, velocity clamp
/// `κ = 0.2` of the box width, per-particle scope.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PsoConfig {
    /// Swarm size per particle (per-particle scope).
    pub np: usize,
    /// Generations.
    pub g_max: usize,
    /// Inertia weight `w` (in `[0, 1)` … any finite value ≥ 0 is accepted).
    pub inertia: f64,
    /// Cognitive factor `c1` (≥ 0).
    pub cognitive: f64,
    /// Social factor `c2` (≥ 0).
    pub social: f64,
    /// Velocity clamp `κ` as a fraction of the box width, in `(0, 1]`.
    pub velocity_clamp: f64,
    /// Optional early stop (on the global best).
    pub early_stop: Option<EarlyStop>,
    /// Population scope.
    pub scope: Scope,
}

impl Default for PsoConfig {
    fn default() -> Self {
        Self {
            np: 10,
            g_max: 1000,
            inertia: 0.7298,
            cognitive: 1.49618,
            social: 1.49618,
            velocity_clamp: 0.2,
            early_stop: None,
            scope: Scope::PerParticle,
        }
    }
}

fn nonneg(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::config(
            field,
            format!("must be finite and >= 0, got {v}"),
        ))
    }
}

/// A swarm's state: positions `x`, velocities `v` and the positions'
/// objectives (the population itself holds the personal bests `p_i`).
#[derive(Debug, Clone)]
pub struct Swarm {
    x: Vec<f64>,
    v: Vec<f64>,
    fx: Vec<f64>,
}

impl Engine for PsoConfig {
    type State = Swarm;
    type Extra = ();
    fn population_size(&self) -> usize {
        self.np
    }
    fn check_np(&self, np: usize, field: &str) -> Result<()> {
        if np < 2 {
            Err(Error::config(
                field,
                format!("a swarm needs at least 2 members, got {np}"),
            ))
        } else {
            Ok(())
        }
    }
    fn validate(&self) -> Result<()> {
        nonneg("inertia", self.inertia)?;
        nonneg("cognitive", self.cognitive)?;
        nonneg("social", self.social)?;
        if !(self.velocity_clamp > 0.0 && self.velocity_clamp <= 1.0) {
            return Err(Error::config(
                "velocity_clamp",
                format!(
                    "must be a fraction of the box width in (0, 1], got {}",
                    self.velocity_clamp
                ),
            ));
        }
        Ok(())
    }
    fn start(&self, pop: &SearchPopulation) -> Result<Swarm> {
        Ok(Swarm {
            x: pop.genomes.clone(),
            v: vec![0.0; pop.np * pop.d],
            fx: vec![0.0; pop.np],
        })
    }
    fn step(
        &self,
        swarm: &mut Swarm,
        pop: &mut SearchPopulation,
        obj: &mut Evaluator<'_>,
        rng: &mut Rng,
    ) -> Generation {
        let (np, d) = (pop.np, pop.d);
        let Swarm { x, v, fx } = swarm;
        // pop.genomes / pop.objectives hold the personal bests p_i
        let g = pop.best();
        for i in 0..np {
            let (lo, hi) = pop.bounds(i);
            for j in 0..d {
                let k = i * d + j;
                let a = pop.angles[j];
                let (r1, r2) = (rng.random::<f64>(), rng.random::<f64>());
                let vmax = self.velocity_clamp * (hi[j] - lo[j]);
                let vel = self.inertia * v[k]
                    + self.cognitive * r1 * diff(pop.genomes[k], x[k], a)
                    + self.social * r2 * diff(pop.genomes[g * d + j], x[k], a);
                v[k] = vel.clamp(-vmax, vmax);
                let (nx, out) = clamp_gene(x[k] + v[k], lo[j], hi[j], a);
                if out {
                    v[k] = 0.0;
                }
                x[k] = nx;
            }
        }
        obj.evaluate_rows(x, d, fx);
        sanitize(fx);
        for i in 0..np {
            if fx[i] <= pop.objectives[i] {
                pop.objectives[i] = fx[i];
                pop.genomes[i * d..(i + 1) * d].copy_from_slice(&x[i * d..(i + 1) * d]);
            }
        }
        Generation::spent(np)
    }
    fn finish(&self, _: Swarm, _: &SearchStats) {}
}

crate::population_optimizer!(PsoConfig, "pso", "PSO");
