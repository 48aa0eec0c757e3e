//! Filter problems: the optimiser stage inside a particle filter, scored by
//! the filter's RMSE against the simulated truth. Each run has its own data
//! (the same for every optimiser) and its own filter seed.
//!
//! - `ungm`: the univariate nonstationary growth model (Gordon, Salmond &
//!   Smith 1993), 50 steps, 100 particles; RMSE of the filter mean.
//! - `bearings-only`: bearings-only tracking (same paper), its 24 steps,
//!   200 particles; position RMSE.
//! - `fastslam2`: FastSLAM 2.0 on metapf's built-in map with the paper's
//!   simulator preset at 4 m/s (a shorter course), 10 particles; robot RMSE
//!   (eq. 22).

use metapf::filter::{FilterBuilder, Observer, StepReport};
use metapf::model::library::{BearingsOnly, Ungm};
use metapf::nalgebra::Vector4;
use metapf::optim::WeightOptimizer;
use metapf::particles::ParticleSet;
use metapf::rng::{purpose, stream};
use metapf::slam::config::{Algorithm, SlamConfig};
use metapf::slam::maps::map::Map;
use metapf::slam::simulation::sim::{SimConfig, simulate};
use metapf::{Error, Result};
use std::sync::{Arc, Mutex};

/// The filter problems.
pub const PROBLEMS: [&str; 3] = ["ungm", "bearings-only", "fastslam2"];

/// Checks a problem name.
pub fn check(name: &str) -> Result<()> {
    if PROBLEMS.contains(&name) {
        Ok(())
    } else {
        Err(Error::config(
            "filter.problems",
            format!("unknown problem `{name}`; known: {}", PROBLEMS.join(", ")),
        ))
    }
}

/// Runs problem `name` on data seed `data_seed` with filter seed
/// `filter_seed` and the optimiser stage `optimizer` (`None`: the plain
/// filter); returns the RMSE.
pub fn rmse(
    name: &str,
    optimizer: Option<Box<dyn WeightOptimizer>>,
    data_seed: u64,
    filter_seed: u64,
) -> Result<f64> {
    match name {
        "ungm" => ungm(optimizer, data_seed, filter_seed),
        "bearings-only" => bearings_only(optimizer, data_seed, filter_seed),
        "fastslam2" => fastslam2(optimizer, data_seed, filter_seed),
        other => check(other).map(|()| f64::NAN),
    }
}

fn ungm(optimizer: Option<Box<dyn WeightOptimizer>>, data: u64, seed: u64) -> Result<f64> {
    let model = Ungm::default();
    let (xs, ys) = model.simulate(50, &mut stream(data, &[purpose::DATA]));
    let mut b = FilterBuilder::new(model).particles(100).seed(seed);
    if let Some(o) = optimizer {
        b = b.optimizer(o);
    }
    let (_, means) = b.build()?.run(&ys, |x| *x)?;
    Ok(root_mean(
        means.iter().zip(&xs).map(|(m, x)| (m - x).powi(2)),
    ))
}

/// The weighted-mean position after each update.
#[derive(Clone, Default)]
struct Positions(Arc<Mutex<Vec<[f64; 2]>>>);

impl Observer<Vector4<f64>> for Positions {
    fn observe(&mut self, _: &StepReport, p: &ParticleSet<Vector4<f64>>) {
        let est = [p.weighted_mean(|s| s[0]), p.weighted_mean(|s| s[2])];
        self.0.lock().unwrap_or_else(|e| e.into_inner()).push(est);
    }
}

fn bearings_only(optimizer: Option<Box<dyn WeightOptimizer>>, data: u64, seed: u64) -> Result<f64> {
    let model = BearingsOnly::default();
    let (xs, zs) = model.simulate(BearingsOnly::STEPS, &mut stream(data, &[purpose::DATA]));
    let est = bearings_only_track(&zs, 200, seed, optimizer)?;
    Ok(root_mean(est.iter().zip(&xs).map(|(e, x)| {
        (e[0] - x[0]).powi(2) + (e[1] - x[2]).powi(2)
    })))
}

/// The bootstrap filter of [`BearingsOnly`] (its defaults) on the bearings
/// `zs` with `particles` particles, filter seed `seed` and an optional
/// optimiser stage: the weighted-mean position `[x, y]` after each step.
pub fn bearings_only_track(
    zs: &[f64],
    particles: usize,
    seed: u64,
    optimizer: Option<Box<dyn WeightOptimizer>>,
) -> Result<Vec<[f64; 2]>> {
    let mut b = FilterBuilder::new(BearingsOnly::default())
        .particles(particles)
        .seed(seed);
    if let Some(o) = optimizer {
        b = b.optimizer(o);
    }
    let mut pf = b.build()?;
    let positions = Positions::default();
    pf.observe(Box::new(positions.clone()));
    for z in zs {
        pf.step(z)?;
    }
    let est = positions
        .0
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .clone();
    Ok(est)
}

fn fastslam2(optimizer: Option<Box<dyn WeightOptimizer>>, data: u64, seed: u64) -> Result<f64> {
    let sim = SimConfig {
        speed: 4.0,
        ..SimConfig::preset("paper")?
    };
    let log = simulate(&Map::builtin(), &sim, data)?;
    let cfg = SlamConfig {
        particles: 10,
        seed,
        optimizer,
        ..SlamConfig::default()
    };
    Ok(metapf::slam::run::run(&Algorithm::FastSlam2, &log, &cfg)?.robot_rmse)
}

fn root_mean(sq: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = sq.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (s / n.max(1) as f64).sqrt()
}
