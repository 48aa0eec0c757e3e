//! Bearings-only tracking (Gordon, Salmond & Smith 1993): a target moving
//! with nearly constant velocity seen by a fixed observer that measures
//! only its bearing (noise sd 0.005 rad), 24 steps, the paper's prior;
//! position RMSE of the bootstrap filter over several seeds.
//!
//! Run: `cargo run --release --example bearings_only`

#[path = "common/cli.rs"]
mod cli;

use clap::Parser;
use metapf::filter::{FilterBuilder, Observer, StepReport};
use metapf::model::library::BearingsOnly;
use metapf::particles::ParticleSet;
use metapf::rng::{purpose, stream};
use nalgebra::Vector4;
use std::sync::{Arc, Mutex};

const SEEDS: u64 = 10;
const PARTICLES: [usize; 2] = [1_000, 4_000];

/// Records the weighted-mean position after each update.
#[derive(Clone, Default)]
struct Positions(Arc<Mutex<Vec<(f64, f64)>>>);

impl Observer<Vector4<f64>> for Positions {
    fn observe(&mut self, _: &StepReport, p: &ParticleSet<Vector4<f64>>) {
        let est = (p.weighted_mean(|s| s[0]), p.weighted_mean(|s| s[2]));
        self.0.lock().expect("positions lock").push(est);
    }
}

/// Position RMSE over the run, and the final position error.
fn run(model: BearingsOnly, n: usize, seed: u64) -> metapf::Result<(f64, f64)> {
    let (xs, zs) = model.simulate(BearingsOnly::STEPS, &mut stream(seed, &[purpose::DATA]));
    let mut pf = FilterBuilder::new(model)
        .particles(n)
        .seed(seed + 1000)
        .build()?;
    let positions = Positions::default();
    pf.observe(Box::new(positions.clone()));
    for z in &zs {
        pf.step(z)?;
    }
    let est = positions.0.lock().expect("positions lock").clone();
    let sq: Vec<f64> = est
        .iter()
        .zip(&xs)
        .map(|((ex, ey), x)| (ex - x[0]).powi(2) + (ey - x[2]).powi(2))
        .collect();
    let rmse = (sq.iter().sum::<f64>() / sq.len() as f64).sqrt();
    Ok((rmse, sq.last().copied().unwrap_or(0.0).sqrt()))
}

/// Command line of the example.
#[derive(Debug, Parser)]
#[command(about = "Bearings-only tracking with the bootstrap filter (no options)")]
struct Args {}

fn main() -> std::process::ExitCode {
    let Args {} = Args::parse();
    cli::exit(app())
}

fn app() -> metapf::Result<()> {
    let model = BearingsOnly::default();
    println!(
        "bearings-only tracking, {} steps, {SEEDS} seeds; position RMSE (bootstrap filter)",
        BearingsOnly::STEPS
    );
    print!("{:>5}", "seed");
    for n in PARTICLES {
        print!(" {:>12} {:>12}", format!("RMSE N={n}"), "final err");
    }
    println!();
    let mut totals = [0.0; PARTICLES.len()];
    for seed in 0..SEEDS {
        print!("{seed:>5}");
        for (k, &n) in PARTICLES.iter().enumerate() {
            let (rmse, last) = run(model, n, seed)?;
            totals[k] += rmse;
            print!(" {rmse:>12.4} {last:>12.4}");
        }
        println!();
    }
    let summary: Vec<String> = PARTICLES
        .iter()
        .zip(&totals)
        .map(|(n, t)| format!("pos_rmse_n{n}={:.4}", t / SEEDS as f64))
        .collect();
    println!(
        "bearings_only: seeds={SEEDS} steps={} {}",
        BearingsOnly::STEPS,
        summary.join(" ")
    );
    Ok(())
}
