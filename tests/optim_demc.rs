//! The DE-MC move (ter Braak 2006) keeps a weighted particle system
//! properly weighted for prior × likelihood, and converges to it.
#![allow(clippy::needless_range_loop)]

mod optim_common;

use metapf::Error;
use metapf::optim::algorithms::demc::{DeMcConfig, Epsilon};
use metapf::optim::{GenomeProblem, WeightOptimizer};
use metapf::rng::stream;
use optim_common::{Bowls, run_once};
use rand_distr::{Distribution, Normal};

/// Prior N(0, 1), likelihood N(y; x, 1): the posterior is N(y/2, 1/2).
struct Gaussian {
    n: usize,
    y: f64,
}

impl GenomeProblem for Gaussian {
    fn dim(&self) -> usize {
        1
    }
    fn len(&self) -> usize {
        self.n
    }
    fn objective(&self, _i: usize, g: &[f64]) -> f64 {
        0.5 * (g[0] - self.y).powi(2)
    }
    fn bounds(&self, _i: usize, lo: &mut [f64], hi: &mut [f64]) {
        lo[0] = -10.0;
        hi[0] = 10.0;
    }
    fn log_prior(&self, _i: usize, g: &[f64]) -> Option<f64> {
        Some(-0.5 * g[0] * g[0])
    }
}

fn draws(n: usize, mean: f64, sd: f64, seed: u64) -> Vec<f64> {
    let d = Normal::new(mean, sd).unwrap();
    let mut rng = stream(seed, &[0]);
    (0..n).map(|_| d.sample(&mut rng)).collect()
}

fn weighted_moments(x: &[f64], lw: &[f64]) -> (f64, f64, f64) {
    let m = lw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let w: Vec<f64> = lw.iter().map(|l| (l - m).exp()).collect();
    let s: f64 = w.iter().sum();
    let mean = x.iter().zip(&w).map(|(x, w)| x * w).sum::<f64>() / s;
    let var = x
        .iter()
        .zip(&w)
        .map(|(x, w)| (x - mean).powi(2) * w)
        .sum::<f64>()
        / s;
    let ess = s * s / w.iter().map(|w| w * w).sum::<f64>();
    (mean, var, ess)
}

const N: usize = 20_000;
const Y: f64 = 1.0;

/// Particles from the prior weighted by the likelihood (a bootstrap step),
/// then moved by DE-MC with weights kept: still N(0.5, 0.5). ESS ≈ 0.73 N
/// ≈ 14 700, so the standard error of mean and variance is ≈ 0.006; the
/// tolerance 0.03 is 5 of them.
#[test]
fn weighted_particles_stay_properly_weighted() {
    let problem = Gaussian { n: N, y: Y };
    let start = draws(N, 0.0, 1.0, 1);
    let mut demc = DeMcConfig {
        sweeps: 5,
        ..Default::default()
    };
    let out = run_once(&mut demc, &problem, &start, 2, 0);
    let (mean0, var0, ess) = weighted_moments(&start, &out.log_weights);
    assert!(ess > 0.7 * N as f64, "{ess}");
    let (mean, var, _) = weighted_moments(&out.genomes, &out.log_weights);
    assert!(
        (mean - 0.5).abs() < 0.03 && (var - 0.5).abs() < 0.03,
        "before: {mean0}, {var0}; after: {mean} {var}"
    );
    let rate = out.report.acceptance_rate().unwrap();
    assert!(rate > 0.2 && rate < 0.9, "acceptance {rate}");
    assert!(out.report.moved > N / 2);
    assert_eq!(out.report.evaluations, N * 6);
    // Keep: the weights are the proposal's (base 0 − objective at the start)
    for (i, w) in out.log_weights.iter().enumerate() {
        assert_eq!(*w, -problem.objective(i, &[start[i]]));
    }
}

/// Unweighted particles drawn from the posterior stay distributed as it:
/// mean 0.5 ± 0.025 (5 SE of 0.005) and variance 0.5 ± 0.025.
#[test]
fn the_posterior_is_invariant() {
    let problem = Gaussian { n: N, y: Y };
    let start = draws(N, 0.5, 0.5f64.sqrt(), 3);
    let mut demc = DeMcConfig {
        sweeps: 10,
        ..Default::default()
    };
    let out = run_once(&mut demc, &problem, &start, 4, 0);
    let uniform = vec![0.0; N];
    let (mean, var, _) = weighted_moments(&out.genomes, &uniform);
    assert!(
        (mean - 0.5).abs() < 0.025 && (var - 0.5).abs() < 0.025,
        "{mean} {var}"
    );
}

/// Unweighted prior draws converge to the posterior under repeated sweeps
/// (the chain targets prior × likelihood, not the likelihood alone, whose
/// mean would be 1.0 and variance 1.0).
#[test]
fn sweeps_converge_to_prior_times_likelihood() {
    let problem = Gaussian { n: N, y: Y };
    let start = draws(N, 0.0, 1.0, 5);
    let mut demc = DeMcConfig {
        sweeps: 40,
        epsilon: Epsilon::Absolute(1e-3),
        gamma: None,
    };
    let out = run_once(&mut demc, &problem, &start, 6, 0);
    let (mean, var, _) = weighted_moments(&out.genomes, &vec![0.0; N]);
    assert!(
        (mean - 0.5).abs() < 0.03 && (var - 0.5).abs() < 0.04,
        "{mean} {var}"
    );
}

#[test]
fn a_problem_without_prior_is_a_clear_error() {
    let problem = Bowls::new(5, 2, 7);
    let mut genomes = problem.starts.clone();
    let mut objectives = vec![0.0; 5];
    let r = DeMcConfig::default().optimize(
        &problem,
        metapf::optim::Population {
            genomes: &mut genomes,
            objectives: &mut objectives,
        },
        metapf::optim::StepContext { seed: 0, step: 0 },
    );
    match r {
        Err(Error::InvalidInput { what, reason }) => {
            assert_eq!(what, "GenomeProblem::log_prior");
            assert!(reason.contains("prior"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(genomes, problem.starts, "nothing moved");
}

#[test]
fn de_mc_is_thread_count_independent() {
    let problem = Gaussian { n: 500, y: Y };
    let start = draws(500, 0.0, 1.0, 8);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                run_once(
                    &mut DeMcConfig {
                        sweeps: 3,
                        ..Default::default()
                    },
                    &problem,
                    &start,
                    9,
                    1,
                )
            })
    };
    assert_eq!(run(1).bits(), run(2).bits());
}
