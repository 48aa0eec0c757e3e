//! FastSLAM 2.0 in the large-map corridor ([`Corridor`]) with `N` landmarks
//! already mapped, on the copy-on-write tree store or on flat copies: the
//! run whose peak memory issue 6 asks for.
//!
//! ```text
//! cargo run --release --example largemap -- [--landmarks N] [--particles M]
//!     [--store tree|flat] [--seed S]
//! /usr/bin/time -v target/release/examples/largemap --landmarks 100000 --store flat
//! ```
//!
//! The vehicle drives the corridor's 20 m with about six landmarks in view;
//! the set is resampled at every observation epoch (ESS threshold 1), so
//! every epoch duplicates particles and every duplicate then updates the
//! landmarks it sees. The last line is a `largemap: key=value ...` summary
//! (time per observation epoch, landmarks in the best particle's map).

use std::time::Instant;

#[path = "common/cli.rs"]
mod cli;
#[path = "common/largemap.rs"]
mod largemap;

use clap::{Parser, ValueEnum};
use largemap::Corridor;
use metapf::Result;
use metapf::slam::config::Algorithm;
use metapf::slam::config::SlamConfig;
use metapf::slam::estimators::fastslam::FastSlam;
use metapf::slam::maps::store::{FlatStore, LandmarkStore, TreeStore};
use metapf::slam::simulation::sim::{SimConfig, simulate};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Store {
    /// Copy-on-write radix tree (shared between particles).
    Tree,
    /// One full vector per particle, copied on resampling.
    Flat,
}

#[derive(Parser, Debug)]
#[command(about = "FastSLAM 2.0 in a corridor with N landmarks already mapped")]
struct Args {
    /// Landmarks already mapped (even).
    #[arg(long, default_value_t = 100_000)]
    landmarks: usize,
    /// Particles.
    #[arg(long, default_value_t = 100, value_parser = cli::positive)]
    particles: usize,
    /// Landmark storage.
    #[arg(long, value_enum, default_value_t = Store::Tree)]
    store: Store,
    /// Seed of the data and of the filter.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// Bytes of one landmark (mean and 2x2 covariance), a lower bound.
const LANDMARK_BYTES: u128 = 48;

/// Refuses `--landmarks` / `--particles` whose maps cannot fit in memory:
/// the map, the prior map and the store (shared by the tree, one per
/// particle for the flat store).
fn check_sizes(args: &Args) -> Result<()> {
    let copies = match args.store {
        Store::Tree => 3,
        Store::Flat => 2 + args.particles as u128,
    };
    metapf::memory::fits(
        "--landmarks",
        args.landmarks as u128,
        args.landmarks as u128 * LANDMARK_BYTES * copies,
        &format!(
            "{LANDMARK_BYTES} bytes a landmark, {copies} copies with --store {:?}",
            args.store
        ),
    )
}

fn drive<S: LandmarkStore>(args: &Args) -> Result<(u32, f64, usize)> {
    check_sizes(args)?;
    let corridor = Corridor::new(args.landmarks)?;
    let map = corridor.map()?;
    let log = simulate(&map, &SimConfig::paper(), args.seed)?;
    let cfg = SlamConfig {
        particles: args.particles,
        seed: args.seed,
        ess_threshold: 1.0,
        ..SlamConfig::default()
    };
    let mut filter = FastSlam::<S>::new(Algorithm::FastSlam2, &log, &cfg)?;
    filter.set_prior_map(&corridor.prior_map::<S>(&map, 0.01));
    let start = Instant::now();
    for event in &log.events {
        filter.process(event)?;
    }
    let seconds = start.elapsed().as_secs_f64();
    Ok((filter.epochs(), seconds, filter.map_estimate().len()))
}

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    let out = match args.store {
        Store::Tree => drive::<TreeStore>(&args),
        Store::Flat => drive::<FlatStore>(&args),
    };
    match out {
        Ok((epochs, seconds, mapped)) => {
            let per_epoch_ms = 1e3 * seconds / f64::from(epochs.max(1));
            println!(
                "largemap: store={:?} landmarks={} particles={} epochs={epochs} seconds={seconds:.3} ms_per_epoch={per_epoch_ms:.3} mapped={mapped}",
                args.store, args.landmarks, args.particles
            );
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("largemap: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
