//! FastSLAM 2.0's eq. 21 objective evaluated a generation at a time
//! (`GenomeProblem::objectives`, what a per-particle population calls) is
//! the row-by-row objective, bit for bit, under every fitness covariance
//! reading, at every observation epoch of a run.

mod slam_common;

use metapf::optim::{GenomeProblem, OptimReport, Population, StepContext, WeightOptimizer};
use metapf::rng::stream;
use metapf::slam::config::SlamConfig;
use metapf::slam::estimators::fastslam::FastSlamBuilder;
use metapf::slam::maps::store::TreeStore;
use metapf::slam::readings::FitnessCovariance;
use metapf::slam::simulation::sim::SimConfig;
use rand::RngExt;
use serde::{Deserialize, Serialize};
use slam_common::truncated;
use std::sync::atomic::{AtomicUsize, Ordering};

static COMPARED: AtomicUsize = AtomicUsize::new(0);
static DIFFERENT: AtomicUsize = AtomicUsize::new(0);

/// An optimiser stage that only checks: for every particle, genomes drawn
/// in its box (and two outside it) evaluated both ways. It leaves the
/// particles and their weights as the proposal set them.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct CheckObjectives;

#[typetag::serde(name = "test/check-objectives")]
impl WeightOptimizer for CheckObjectives {
    fn name(&self) -> String {
        "check".into()
    }
    fn validate(&self) -> metapf::Result<()> {
        Ok(())
    }
    /// It moves nothing: the identity, whose weights the stage keeps.
    fn leaves_target_invariant(&self) -> bool {
        true
    }
    fn optimize(
        &mut self,
        problem: &dyn GenomeProblem,
        _pop: Population<'_>,
        ctx: StepContext,
    ) -> metapf::Result<OptimReport> {
        let d = problem.dim();
        let mut rng = stream(ctx.seed, &[ctx.step]);
        let (mut lo, mut hi) = (vec![0.0; d], vec![0.0; d]);
        for i in 0..problem.len() {
            problem.bounds(i, &mut lo, &mut hi);
            let rows = 9;
            let genomes: Vec<f64> = (0..rows * d)
                .map(|k| {
                    let j = k % d;
                    let t = rng.random::<f64>() * 1.4 - 0.2;
                    lo[j] + t * (hi[j] - lo[j])
                })
                .collect();
            let mut batch = vec![0.0; rows];
            problem.objectives(i, &genomes, &mut batch);
            for (g, b) in genomes.chunks_exact(d).zip(&batch) {
                COMPARED.fetch_add(1, Ordering::Relaxed);
                if problem.objective(i, g).to_bits() != b.to_bits() {
                    DIFFERENT.fetch_add(1, Ordering::Relaxed);
                }
            }
        }
        Ok(OptimReport::default())
    }
}

#[test]
fn objectives_of_a_generation_equal_the_row_by_row_objective() {
    let log = truncated(&SimConfig::paper(), 2, 1200);
    for fitness in [
        FitnessCovariance::R,
        FitnessCovariance::Sf,
        FitnessCovariance::SfPrior,
    ] {
        let before = COMPARED.load(Ordering::Relaxed);
        let config = SlamConfig {
            fitness_covariance: fitness,
            ..SlamConfig::default()
        };
        let mut f = FastSlamBuilder::new(&log)
            .config(config)
            .particles(8)
            .seed(4)
            .optimizer(Box::new(CheckObjectives))
            .build::<TreeStore>()
            .unwrap();
        for e in &log.events {
            f.process(e).unwrap();
        }
        let compared = COMPARED.load(Ordering::Relaxed) - before;
        assert!(
            compared > 1000,
            "{fitness:?}: only {compared} genomes compared"
        );
    }
    assert_eq!(DIFFERENT.load(Ordering::Relaxed), 0);
}
