//! The `paper-repro` command line, as a library function: the binary is
//! `fn main() -> ExitCode { paper_repro::cli::main() }`, and a crate with
//! optimisers of its own gets a `paper-repro` that knows them with the same
//! two lines (`use my_crate as _;` links it, so its typetag impls register).

use crate::config::ConfigSource;
use crate::jobs::Shard;
use crate::record::Overrides;
use crate::{RunOptions, merge, run};
use clap::{Args, Parser, Subcommand};
use std::ffi::OsString;
use std::path::PathBuf;
use std::process::ExitCode;

/// Reproduces the MDE-FastSLAM 2.0 paper's tables and figures.
///
/// Without a subcommand it runs an experiment config (default: the paper's,
/// on the built-in map) and writes tables, figures, runs.jsonl and
/// REPORT.md into --out.
#[derive(Parser)]
#[command(name = "paper-repro", version, args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Run an experiment (the default when no subcommand is given).
    Run(RunArgs),
    /// Join the outputs of `--shard K/N` runs into tables, figures and report.
    Merge {
        /// Shard output directories (each with runs.jsonl, series.jsonl, shard.json).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "results")]
        out: PathBuf,
    },
    /// Compare two outputs of one experiment cell by cell, paired by run:
    /// each side's mean and the paired difference A − B with its 95 % CI
    /// (robot and landmark RMSE, NEES in band, NEES median), as Markdown.
    Compare {
        /// Output directory A (with runs.jsonl).
        a: PathBuf,
        /// Output directory B (with runs.jsonl), the same experiment.
        b: PathBuf,
    },
}

#[derive(Args)]
struct RunArgs {
    /// Experiment config: a TOML file, or a built-in config by name (paper, paper-literal, literal, ablation, readings, readings-two-loops, moves, moves-two-loops, quick, floors, floors-two-loops, victoria-park, victoria-park-literal, victoria-park-moves, victoria-park-quick).
    #[arg(long, default_value = "paper")]
    config: String,
    /// Output directory.
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Map file (.mat with lm/wp, or X_landmarks.csv with X_waypoints.csv beside it); overrides the config's.
    #[arg(long)]
    map: Option<String>,
    /// Directory of a recorded data set (for a config with a [data] table, e.g. victoria-park); overrides the config's.
    #[arg(long)]
    data: Option<String>,
    /// Runs per algorithm and particle count (also caps the sweep's and per-algorithm runs).
    #[arg(long)]
    runs: Option<usize>,
    /// Base seed S (run k uses data seed (S, k) for every algorithm: common random numbers).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Run only shard K of N (1-based) and write runs.jsonl, series.jsonl and shard.json.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Continue an interrupted run (same config and options) from the runs
    /// already on disk; without one to continue, start afresh.
    #[arg(long)]
    resume: bool,
}

/// Runs the command line on the process arguments.
pub fn main() -> ExitCode {
    main_with_args(std::env::args_os())
}

/// Runs the command line on `args` (the first is the program name); exit
/// code 0 on success, 2 on an error (printed to stderr).
pub fn main_with_args<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = Cli::parse_from(args);
    let result = match cli.command {
        Some(Command::Merge { dirs, out }) => merge::merge(&dirs, &out).map(|n| {
            eprintln!(
                "merged {n} runs from {} shards into {}",
                dirs.len(),
                out.display()
            );
        }),
        Some(Command::Compare { a, b }) => crate::compare::compare(&a, &b).map(|cells| {
            print!("{}", crate::compare::markdown(&a, &b, &cells));
        }),
        Some(Command::Run(args)) => run_cmd(args),
        None => run_cmd(cli.run),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn run_cmd(a: RunArgs) -> metapf::Result<()> {
    let shard = a.shard.as_deref().map(Shard::parse).transpose()?;
    let opts = RunOptions {
        config: ConfigSource::parse(&a.config),
        overrides: Overrides {
            runs: a.runs,
            seed: a.seed,
            map: a.map,
            data: a.data,
        },
        out: a.out,
        threads: a.threads,
        shard,
        quiet: a.quiet,
        resume: a.resume,
    };
    let o = run(&opts)?;
    if !a.quiet {
        eprintln!(
            "{} runs in {:.1} s; wrote {}",
            o.jobs_run,
            o.elapsed_s,
            o.out.display()
        );
    }
    Ok(())
}
