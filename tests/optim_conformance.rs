//! Every built-in optimiser passes the conformance kit (`optim::testing`).

use metapf::optim::algorithms::de::strategy::builtin;
use metapf::optim::algorithms::de::{DeConfig, MdeConfig};
use metapf::optim::prelude::*;
use metapf::optim::presets;
use metapf::optim::testing::check_optimizer;

fn short(mut o: Box<dyn WeightOptimizer>) -> Box<dyn WeightOptimizer> {
    let mut v = serde_json::to_value(&o).unwrap();
    if v.get("g_max").is_some() {
        v["g_max"] = 6.into();
    }
    o = serde_json::from_value(v).unwrap();
    o
}

#[test]
fn presets_pass_the_kit() {
    for name in presets::NAMES {
        check_optimizer(short(presets::by_name(name).unwrap()).as_ref(), &[]);
    }
    check_optimizer(
        &presets::pso(),
        &[("type = \"pso\"\nvelocity_clamp = 2.0", "velocity_clamp")],
    );
    check_optimizer(&presets::ga(), &[("type = \"ga\"\nnp = 1", "np")]);
    // PSO and GA over the particle set: row i in particle i's box
    let pso = metapf::optim::algorithms::pso::PsoConfig {
        scope: Scope::ParticleSet,
        g_max: 30,
        ..presets::pso()
    };
    check_optimizer(&pso, &[]);
    let ga = metapf::optim::algorithms::ga::GaConfig {
        scope: Scope::ParticleSet,
        g_max: 30,
        ..presets::ga()
    };
    check_optimizer(&ga, &[]);
}

#[test]
fn every_strategy_in_both_scopes_passes_the_kit() {
    for (k, strategy) in builtin().into_iter().enumerate() {
        let de = DeConfig {
            strategy,
            np: 7,
            g_max: 5,
            scope: if k % 2 == 0 {
                Scope::PerParticle
            } else {
                Scope::ParticleSet
            },
            ..Default::default()
        };
        check_optimizer(&de, &[("type = \"de\"\nf = 3.0", "f")]);
    }
    let mde = MdeConfig {
        g_max: 8,
        selection_phase: 3,
        ..presets::mde_fastslam2()
    };
    check_optimizer(
        &mde,
        &[(
            "type = \"mde\"\n[[strategies]]\ncr = 1.5",
            "strategies[0].cr",
        )],
    );
}

/// Reports one evaluation more than it made: the kit must catch it.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Dishonest {}

#[typetag::serde(name = "test-dishonest")]
impl WeightOptimizer for Dishonest {
    fn name(&self) -> String {
        "dishonest".into()
    }
    fn validate(&self) -> Result<()> {
        Ok(())
    }
    fn optimize(
        &mut self,
        p: &dyn GenomeProblem,
        pop: Population<'_>,
        ctx: StepContext,
    ) -> Result<OptimReport> {
        let mut r = per_particle(p, pop, ctx, |_| {})?;
        r.evaluations += 1;
        Ok(r)
    }
}

#[test]
#[should_panic(expected = "the objective was called")]
fn the_kit_catches_a_wrong_evaluation_count() {
    check_optimizer(&Dishonest {}, &[]);
}
