//! The univariate nonstationary growth model of Gordon, Salmond & Smith
//! (1993), `x_t = x/2 + 25x/(1+x²) + 8cos(1.2t) + N(0, 10)`,
//! `y_t = x²/20 + N(0, 1)`, filtered with the bootstrap filter; RMSE of the
//! filter mean against the simulated truth, averaged over several runs.
//!
//! The observation `x²/20` does not tell the sign of `x`, so the posterior
//! is often bimodal and its mean sits between the modes: the RMSE is
//! dominated by that, not by Monte Carlo error, and barely moves from
//! N = 100 to N = 1000. It is the yardstick an optimiser that moves
//! particles is measured against.
//!
//! With `--block-lag L` each particle's last `L` states are moved after
//! resampling by the target-invariant block move of `metapf::moves`
//! (DE-MC on the other particles' blocks plus a jitter of `--block-jitter`),
//! the weights kept.
//!
//! Run: `cargo run --release --example ungm [-- --runs 20 --steps 50 --seed 1 --optimizer pso --block-lag 5]`

#[path = "common/cli.rs"]
mod cli;

use clap::Parser;
use metapf::filter::FilterBuilder;
use metapf::model::library::Ungm;
use metapf::moves::BlockMove;
use metapf::rng::{purpose, stream};
use std::process::ExitCode;

/// Command line of the example.
#[derive(Debug, Parser)]
#[command(about = "Bootstrap particle filter on the UNGM (Gordon et al. 1993)")]
struct Args {
    /// Independent runs (each with its own simulated data).
    #[arg(long, default_value_t = 20, value_parser = cli::positive)]
    runs: usize,
    /// Observations per run.
    #[arg(long, default_value_t = 50, value_parser = cli::positive)]
    steps: usize,
    /// Base seed: run r uses data seed `seed + r` and filter seed `seed + 1000 + r`.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Optimiser stage between proposal and update: a preset name (`none`,
    /// `de-fastslam`, `mde-fastslam2`, `pso`, `ga`, `de-mc`) or a `.toml` /
    /// `.json` file with an optimiser config.
    #[arg(long, default_value = "none")]
    optimizer: String,
    /// The block move's lag `L` (0: no block move).
    #[arg(long, default_value_t = 0)]
    block_lag: usize,
    /// The block move's jitter σ per state.
    #[arg(long, default_value_t = 1.0)]
    block_jitter: f64,
}

/// All argument parsing lives here.
fn parse_args() -> Args {
    Args::parse()
}

/// Filters one data set with `n` particles; returns the RMSE of the
/// filter mean against the truth.
fn filter_rmse(
    model: Ungm,
    n: usize,
    seed: u64,
    optimizer: &str,
    block: Option<&BlockMove>,
    xs: &[f64],
    ys: &[f64],
) -> metapf::Result<f64> {
    let mut builder = FilterBuilder::new(model).particles(n).seed(seed);
    if let Some(opt) = cli::optimizer(optimizer)? {
        builder = builder.optimizer(opt);
    }
    if let Some(m) = block {
        builder = builder.block_move(m.clone());
    }
    let mut pf = builder.build()?;
    let (_, means) = pf.run(ys, |x| *x)?;
    let mse = means
        .iter()
        .zip(xs)
        .map(|(m, x)| (m - x).powi(2))
        .sum::<f64>()
        / xs.len() as f64;
    Ok(mse.sqrt())
}

fn main() -> ExitCode {
    cli::exit(app(parse_args()))
}

fn app(args: Args) -> metapf::Result<()> {
    cli::optimizer(&args.optimizer)?; // a bad name or file fails before any run
    let block = (args.block_lag > 0).then(|| BlockMove {
        lag: args.block_lag,
        jitter: vec![args.block_jitter],
        ..BlockMove::default()
    });
    if let Some(m) = &block {
        m.validate()?;
    }
    let model = Ungm::default();
    let sizes = [100usize, 1_000];
    // sizes bounded before anything is allocated: one RMSE per run and
    // size (16 bytes with the vector's growth), three values per step
    metapf::memory::fits(
        "--runs",
        args.runs as u128,
        args.runs as u128 * sizes.len() as u128 * 16,
        "16 bytes per run and particle count",
    )?;
    metapf::memory::fits(
        "--steps",
        args.steps as u128,
        args.steps as u128 * 24,
        "truth, observation and estimate: 24 bytes a step",
    )?;
    let mut rmse = vec![Vec::new(); sizes.len()];
    for r in 0..args.runs {
        let r = r as u64;
        let (xs, ys) = model.simulate(args.steps, &mut stream(args.seed + r, &[purpose::DATA]));
        for (k, &n) in sizes.iter().enumerate() {
            rmse[k].push(filter_rmse(
                model,
                n,
                args.seed + 1000 + r,
                &args.optimizer,
                block.as_ref(),
                &xs,
                &ys,
            )?);
        }
    }
    println!(
        "UNGM, {} runs x {} steps, bootstrap filter, optimizer {}, block move lag {}",
        args.runs, args.steps, args.optimizer, args.block_lag
    );
    println!("{:>6} {:>10} {:>10} {:>10}", "N", "mean RMSE", "min", "max");
    let mut summary = Vec::new();
    for (k, &n) in sizes.iter().enumerate() {
        let v = &rmse[k];
        let mean = v.iter().sum::<f64>() / v.len() as f64; // runs >= 1
        let min = v.iter().copied().fold(f64::INFINITY, f64::min);
        let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        println!("{n:>6} {mean:>10.3} {min:>10.3} {max:>10.3}");
        summary.push(format!("rmse_n{n}={mean:.3}"));
    }
    println!(
        "ungm: runs={} steps={} optimizer={} block_lag={} {}",
        args.runs,
        args.steps,
        args.optimizer,
        args.block_lag,
        summary.join(" ")
    );
    Ok(())
}
