//! Compares the DE mutation strategies and multi-strategy DE on four
//! classic functions at D = 10 with equal evaluation budgets.
//!
//! ```text
//! cargo run --release --example strategies [-- --seeds 30 --budget 50000 --optimizer NAME|FILE]
//! ```
//!
//! Every row runs the same engine (`metapf::optim::minimize`) with NP = 30
//! and the same budget of objective evaluations (the initial population
//! included), over 30 seeds; the table shows mean ± standard deviation of
//! the final best objective. Single strategies use F = 0.7, CR = 0.5 (a
//! setting under which all seven converge on the sphere); `mde-fastslam2`
//! is the paper's set (18a–18c with the F1/F2, CR1/CR2 pools, selection
//! over 50 generations) at NP = 30; `mde-all` puts the seven strategies
//! with F = 0.7, CR = 0.5 under the same selection rule. `--optimizer` adds
//! a row for any optimiser that minimises plain functions (a preset name or
//! a `.toml` / `.json` optimiser file), run at its own `NP`.

#[path = "common/cli.rs"]
mod cli;

use clap::Parser;
use metapf::optim::algorithms::de::strategy::*;
use metapf::optim::algorithms::de::{DeConfig, MdeConfig, StrategyEntry};
use metapf::optim::objective::{Ackley, Objective, Rastrigin, Rosenbrock, Sphere};
use metapf::optim::{Param, WeightOptimizer, minimize, presets};
use rayon::prelude::*;

const D: usize = 10;
const NP: usize = 30;

fn strategies() -> Vec<(String, Box<dyn MutationStrategy>)> {
    builtin()
        .into_iter()
        .map(|s| (tag(s.as_ref()), s))
        .collect()
}

fn rows() -> Vec<(String, Box<dyn WeightOptimizer>)> {
    let mut rows: Vec<(String, Box<dyn WeightOptimizer>)> = Vec::new();
    for (label, s) in strategies() {
        let de = DeConfig {
            strategy: s,
            f: Param::Fixed(0.7),
            cr: Param::Fixed(0.5),
            np: NP,
            g_max: usize::MAX,
            ..Default::default()
        };
        rows.push((label, Box::new(de)));
    }
    let paper = MdeConfig {
        np: NP,
        g_max: usize::MAX,
        ..presets::mde_fastslam2()
    };
    rows.push(("mde-fastslam2 (paper pools)".into(), Box::new(paper)));
    let all = MdeConfig {
        strategies: strategies()
            .into_iter()
            .map(|(_, strategy)| StrategyEntry {
                strategy,
                f: 0.7.into(),
                cr: 0.5.into(),
            })
            .collect(),
        np: NP,
        g_max: usize::MAX,
        ..presets::mde_fastslam2()
    };
    rows.push(("mde-all (7 strategies)".into(), Box::new(all)));
    rows
}

/// Command line of the example.
#[derive(Debug, Parser)]
#[command(about = "DE mutation strategies and multi-strategy DE on four functions at D = 10")]
struct Args {
    /// Seeds per row and function.
    #[arg(long, default_value_t = 30, value_parser = cli::positive)]
    seeds: usize,
    /// Objective evaluations per run (the initial population included).
    #[arg(long, default_value_t = 50_000, value_parser = cli::positive)]
    budget: usize,
    /// Add a row for this optimiser (at its own NP): a preset name or a
    /// `.toml` / `.json` optimiser config file.
    #[arg(long)]
    optimizer: Option<String>,
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
    (m, s)
}

fn main() -> std::process::ExitCode {
    cli::exit(app(Args::parse()))
}

fn app(args: Args) -> metapf::Result<()> {
    let (seeds, budget) = (args.seeds as u64, args.budget);
    let extra = match &args.optimizer {
        Some(arg) => cli::optimizer(arg)?,
        None => None,
    };
    let built = rows();
    let mut table: Vec<(String, &dyn WeightOptimizer)> =
        built.iter().map(|(l, o)| (l.clone(), o.as_ref())).collect();
    if let Some(o) = &extra {
        let np = o.searcher().map(|s| s.population_size()).ok_or_else(|| {
            metapf::Error::config(
                "optimizer",
                format!("`{}` does not minimise plain functions", o.name()),
            )
        })?;
        table.push((format!("{} (NP {np})", o.name()), o.as_ref()));
    }

    let functions: [(&str, &(dyn Objective<f64> + Sync), f64); 4] = [
        ("sphere", &Sphere, 100.0),
        ("rosenbrock", &Rosenbrock, 30.0),
        ("rastrigin", &Rastrigin, 5.12),
        ("ackley", &Ackley, 32.0),
    ];
    println!(
        "D = {D}, NP = {NP}, budget = {budget} evaluations per run, {seeds} seeds; final best objective, mean ± sd"
    );
    println!(
        "boxes: sphere [-100, 100], rosenbrock [-30, 30], rastrigin [-5.12, 5.12], ackley [-32, 32]\n"
    );
    print!("{:<30}", "strategy");
    for (name, _, _) in &functions {
        print!(" {name:>22}");
    }
    println!();
    let mut best: Vec<(f64, String)> = vec![(f64::INFINITY, String::new()); functions.len()];
    for (label, opt) in table {
        print!("{label:<30}");
        for (k, (_, f, half)) in functions.iter().enumerate() {
            let bounds = [(-half, *half); D];
            let finals: Vec<f64> = (0..seeds)
                .into_par_iter()
                .map(|seed| minimize(opt, *f, &bounds, seed, budget).map(|m| m.value))
                .collect::<metapf::Result<_>>()?;
            let (m, s) = mean_std(&finals);
            print!(" {:>22}", format!("{m:.3e} ± {s:.1e}"));
            if m < best[k].0 {
                best[k] = (m, label.split_whitespace().next().unwrap_or("").to_string());
            }
        }
        println!();
    }
    let bests: Vec<String> = functions
        .iter()
        .zip(&best)
        .map(|((n, _, _), (v, l))| format!("best_{n}={l} best_{n}_mean={v:.3e}"))
        .collect();
    println!(
        "\nstrategies: d={D} np={NP} budget={budget} seeds={seeds} {}",
        bests.join(" ")
    );
    Ok(())
}
