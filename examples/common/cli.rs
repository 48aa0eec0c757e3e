//! What every example's command line shares: `--optimizer NAME|FILE` and
//! the exit status. Included with `#[path = "common/cli.rs"] mod cli;` (and
//! by `tests/examples_cli.rs`, which checks it).
#![allow(dead_code)] // each example uses part of it

use metapf::optim::WeightOptimizer;
use metapf::optim::{config, presets};
use std::fmt::Display;
use std::path::Path;
use std::process::ExitCode;

/// `--optimizer`: a file (`.toml` or `.json`, an optimiser config) when one
/// exists at that path or the argument ends in `.toml`/`.json`, else a
/// preset name (`metapf::optim::presets::by_name`). `none` is no optimiser.
pub fn optimizer(arg: &str) -> metapf::Result<Option<Box<dyn WeightOptimizer>>> {
    let looks_like_file = [".toml", ".json"].iter().any(|e| arg.ends_with(e));
    let opt = if looks_like_file || Path::new(arg).is_file() {
        // every error of the reader names the file (and the field)
        config::from_file(arg)?
    } else {
        presets::by_name(arg)?
    };
    Ok((opt.name() != "none").then_some(opt))
}

/// The example's exit status: on an error its `Display` text on stderr
/// and status 1.
pub fn exit<E: Display>(result: Result<(), E>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// A clap value parser for counts that must be at least 1 (`--runs`,
/// `--particles`, `--steps`): `0` is refused with a message, not run.
pub fn positive(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(format!("`{s}` is not a count: {e}")),
    }
}
