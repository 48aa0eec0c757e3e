//! FastSLAM 1.0, FastSLAM 2.0, DE-FastSLAM, MDE-FastSLAM 2.0 and EKF-SLAM on
//! one simulated run of the paper's scenario.
//!
//! ```text
//! cargo run --release --example fastslam -- [--map FILE] [--particles N] [--seed S]
//!     [--preset paper|bailey-default] [--steps K]
//! ```
//!
//! Every filter sees the same log (data seed `--seed`); each prints its robot
//! RMSE (eq. 22 over every control step), landmark RMSE over the final map
//! and wall time. The last line is a one-line summary.

#[path = "common/cli.rs"]
mod cli;

use clap::Parser;
use metapf::optim::presets::{de_fastslam, mde_fastslam2};
use metapf::slam::config::{Algorithm, SlamConfig};
use metapf::slam::log::SlamLog;
use metapf::slam::maps::map::Map;
use metapf::slam::run::run;
use metapf::slam::simulation::sim::{SimConfig, simulate};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(about = "Compare FastSLAM variants and EKF-SLAM on one simulated run")]
struct Args {
    /// Map file: a MATLAB 5 `.mat` (variables `lm`, `wp`) or `NAME_landmarks.csv`
    /// (with `NAME_waypoints.csv` beside it). Default: the built-in map.
    #[arg(long)]
    map: Option<PathBuf>,
    /// Particles for the FastSLAM filters.
    #[arg(long, default_value_t = 10, value_parser = cli::positive)]
    particles: usize,
    /// Seed of the data (and of the filters' own streams).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Simulator preset.
    #[arg(long, default_value = "paper")]
    preset: String,
    /// Keep only the first K control steps (a shorter run; K >= 1).
    #[arg(long, value_parser = cli::positive)]
    steps: Option<usize>,
    /// Also run FastSLAM 2.0 with this optimiser: a preset name or a
    /// `.toml` / `.json` optimiser config file.
    #[arg(long)]
    optimizer: Option<String>,
}

/// The log up to and including the `steps`-th control step (`steps >= 1`).
fn truncate(mut log: SlamLog, steps: usize) -> SlamLog {
    if steps >= log.truth.len() {
        return log;
    }
    let end = log.truth[steps - 1].after_event + 1;
    log.events.truncate(end);
    log.truth.truncate(steps);
    log
}

fn main() -> ExitCode {
    cli::exit(app(Args::parse()))
}

fn app(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let extra = match &args.optimizer {
        Some(arg) => cli::optimizer(arg)?,
        None => None,
    };
    let sim = SimConfig::preset(&args.preset)?;
    let (map, map_name) = match &args.map {
        Some(p) => (Map::load(p)?, p.display().to_string()),
        None => (Map::builtin(), "builtin".to_string()),
    };
    metapf::memory::fits(
        "--particles",
        args.particles as u128,
        args.particles as u128 * (24 + 48 * map.landmarks.len() as u128),
        "24 bytes a particle plus 48 per landmark",
    )?;
    let mut log = simulate(&map, &sim, args.seed)?;
    cli::course_has_length(&log, &map_name)?;
    if let Some(k) = args.steps {
        log = truncate(log, k);
    }
    println!(
        "map {map_name}: {} landmarks, {} waypoints; preset {}: {} control steps ({:.0} s), {} scans; {} particles, seed {}",
        map.landmarks.len(),
        map.waypoints.len(),
        args.preset,
        log.control_steps(),
        log.control_steps() as f64 * sim.dt,
        log.observation_epochs(),
        args.particles,
        args.seed
    );

    let base = SlamConfig {
        particles: args.particles,
        seed: args.seed,
        ..SlamConfig::default()
    };
    let mut filters: Vec<(String, Algorithm, SlamConfig)> = vec![
        ("FastSLAM 1.0".into(), Algorithm::FastSlam1, base.clone()),
        ("FastSLAM 2.0".into(), Algorithm::FastSlam2, base.clone()),
        (
            "DE-FastSLAM".into(),
            Algorithm::FastSlam2,
            SlamConfig {
                optimizer: Some(Box::new(de_fastslam())),
                ..base.clone()
            },
        ),
        (
            "MDE-FastSLAM 2.0".into(),
            Algorithm::FastSlam2,
            SlamConfig {
                optimizer: Some(Box::new(mde_fastslam2())),
                ..base.clone()
            },
        ),
        ("EKF-SLAM".into(), Algorithm::EkfSlam, base.clone()),
    ];
    if let Some(opt) = extra {
        let name = format!("FS2 + {}", opt.name());
        let cfg = SlamConfig {
            optimizer: Some(opt),
            ..base
        };
        filters.push((name, Algorithm::FastSlam2, cfg));
    }

    println!(
        "{:<18} {:>15} {:>18} {:>10}",
        "filter", "robot RMSE (m)", "landmark RMSE (m)", "time (s)"
    );
    let mut summary = Vec::new();
    let mut failed = None;
    for (name, alg, cfg) in &filters {
        match run(alg, &log, cfg) {
            Ok(r) => {
                println!(
                    "{name:<18} {:>15.4} {:>18.4} {:>10.3}",
                    r.robot_rmse, r.landmark_rmse, r.wall_time_s
                );
                summary.push(format!("{name} {:.3}/{:.3}", r.robot_rmse, r.landmark_rmse));
            }
            Err(e) => {
                println!("{name:<18} error: {e}");
                summary.push(format!("{name} error"));
                failed.get_or_insert(format!("{name}: {e}"));
            }
        }
    }
    println!(
        "fastslam: preset {} map {map_name} particles {} seed {}: robot/landmark RMSE (m) {}",
        args.preset,
        args.particles,
        args.seed,
        summary.join(", ")
    );
    match failed {
        Some(first) => Err(first.into()),
        None => Ok(()),
    }
}
