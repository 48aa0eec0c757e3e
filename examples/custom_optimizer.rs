//! Writing an optimiser of your own: a stochastic hill-climber, defined in
//! this file on the public per-particle adaptor
//! ([`metapf::optim::per_particle`]: the loop over particles, their random
//! streams and boxes, the weight update and the evaluation count come from
//! there), registered under the type tag `hill-climb`, loaded from TOML
//! through `metapf::optim::config` and run inside the UNGM particle filter
//! (Gordon, Salmond & Smith 1993).
//!
//! ```text
//! cargo run --release --example custom_optimizer [-- --optimizer NAME|FILE]
//! ```
//!
//! Prints the RMSE of the filter's weighted-mean estimate over 20 data
//! sets (T = 100, N = 200 particles) without and with the optimiser: the
//! hill-climber by default, or `--optimizer` (a preset name, or a `.toml` /
//! `.json` optimiser file, which may use `type = "hill-climb"` since this
//! binary registers it).

#[path = "common/cli.rs"]
mod cli;

use clap::Parser;
use metapf::optim::config::from_toml_str;
use metapf::prelude::*;
use metapf::rng::purpose;
use rand::RngExt;
use rand_distr::StandardNormal;

/// For each particle: `steps` times, propose `x + N(0, (step_size·width)²)`
/// per gene (repaired into the particle's box) and keep it when its
/// objective is no worse.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct HillClimb {
    /// Proposals per particle.
    steps: usize,
    /// Step standard deviation as a fraction of the box width.
    step_size: f64,
}

impl Default for HillClimb {
    fn default() -> Self {
        Self {
            steps: 20,
            step_size: 0.05,
        }
    }
}

#[typetag::serde(name = "hill-climb")]
impl WeightOptimizer for HillClimb {
    fn name(&self) -> String {
        format!("hill-climb({} steps)", self.steps)
    }

    fn validate(&self) -> Result<()> {
        if self.steps == 0 {
            return Err(Error::config("steps", "must be at least 1"));
        }
        if !(self.step_size > 0.0 && self.step_size.is_finite()) {
            return Err(Error::config(
                "step_size",
                format!("must be > 0, got {}", self.step_size),
            ));
        }
        Ok(())
    }

    fn optimize(
        &mut self,
        problem: &dyn GenomeProblem,
        pop: Population<'_>,
        ctx: StepContext,
    ) -> Result<OptimReport> {
        per_particle(problem, pop, ctx, |w| {
            for _ in 0..self.steps {
                let f = w.propose(|_, x, width, rng| {
                    x + self.step_size * width * rng.sample::<f64, _>(StandardNormal)
                });
                if f <= w.fx() {
                    w.accept();
                }
            }
        })
    }
}

const CONFIG: &str = r#"
type = "hill-climb"
steps = 20
step_size = 0.05
"#;

fn rmse(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

/// Command line of the example.
#[derive(Debug, Parser)]
#[command(about = "A user-defined weight optimiser read from TOML and run in a filter")]
struct Args {
    /// The optimiser to run instead of the built-in hill-climber: a preset
    /// name or a `.toml` / `.json` optimiser file (`type = "hill-climb"`
    /// works: this binary registers it).
    #[arg(long)]
    optimizer: Option<String>,
}

fn main() -> std::process::ExitCode {
    cli::exit(app(Args::parse()))
}

fn app(args: Args) -> Result<()> {
    let optimizer = match &args.optimizer {
        Some(arg) => cli::optimizer(arg)?
            .ok_or_else(|| Error::config("optimizer", "`none` leaves nothing to compare"))?,
        None => from_toml_str(CONFIG)?, // deserialised and validated
    };
    match &args.optimizer {
        Some(arg) => println!("loaded `{}` from {arg}", optimizer.name()),
        None => println!("loaded `{}` from TOML:{CONFIG}", optimizer.name()),
    }
    // a config error names its field, through the same loader
    let bad = from_toml_str("type = \"hill-climb\"\nsteps = 0").unwrap_err();
    println!("a bad config is an error: {bad}\n");

    let (runs, t_len, n) = (20u64, 100, 200);
    let (mut plain, mut climbed, mut moved) = (0.0, 0.0, 0usize);
    for run in 0..runs {
        let model = Ungm::default();
        let (xs, ys) = model.simulate(t_len, &mut stream(run, &[purpose::DATA]));
        let mut pf = FilterBuilder::new(Ungm::default())
            .particles(n)
            .seed(1000 + run)
            .build()?;
        let (_, est) = pf.run(&ys, |x| *x)?;
        plain += rmse(&est, &xs) / runs as f64;
        let mut pf = FilterBuilder::new(Ungm::default())
            .particles(n)
            .seed(1000 + run)
            .optimizer(optimizer.clone())
            .build()?;
        let (diags, est) = pf.run(&ys, |x| *x)?;
        climbed += rmse(&est, &xs) / runs as f64;
        moved += diags
            .iter()
            .filter_map(|d| d.optimizer.as_ref())
            .map(|r| r.moved)
            .sum::<usize>();
    }
    let moved_share = moved as f64 / (runs as usize * t_len * n) as f64;
    println!(
        "UNGM, {runs} data sets, T = {t_len}, N = {n}: mean RMSE of the weighted-mean estimate"
    );
    println!("  bootstrap filter           {plain:.4}");
    println!(
        "  with {:<22}{climbed:.4}   ({:.1}% of particles moved per step)",
        optimizer.name(),
        100.0 * moved_share
    );
    println!(
        "  (a greedy move toward high likelihood ignores the prior, and with fitness weights nothing"
    );
    println!(
        "   corrects for it: on UNGM's bimodal likelihood it can make the filter worse, not better)"
    );
    println!(
        "\ncustom_optimizer: runs={runs} t={t_len} n={n} rmse_plain={plain:.4} rmse_optimised={climbed:.4} moved_share={moved_share:.3}"
    );
    Ok(())
}
