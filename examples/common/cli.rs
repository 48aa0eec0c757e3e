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

/// The machine's physical memory (bytes): Linux's `MemTotal`; elsewhere
/// 1 TiB (so only absurd sizes are refused).
pub fn machine_memory() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find_map(|l| l.strip_prefix("MemTotal:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        })
        .map_or(1 << 40, |kb| kb * 1024)
}

/// Refuses a size before anything is allocated when its estimated memory
/// (a lower bound, `bytes`; `why` says how it was estimated) is more than
/// the machine has: the error names the option and both amounts.
pub fn fits(option: &str, value: u128, bytes: u128, why: &str) -> metapf::Result<()> {
    let have = machine_memory() as u128;
    if bytes > have {
        return Err(metapf::Error::config(
            option,
            format!(
                "{value} needs at least {:.1} GB of memory ({why}), more than this machine's {:.1} GB",
                bytes as f64 / 1e9,
                have as f64 / 1e9
            ),
        ));
    }
    Ok(())
}

/// Refuses a simulated course with no control step (every waypoint at the
/// start point): every metric of a run on it would be undefined.
pub fn course_has_length(log: &metapf::slam::log::SlamLog, map: &str) -> metapf::Result<()> {
    if log.control_steps() == 0 {
        return Err(metapf::Error::config(
            "--map",
            format!(
                "`{map}`: the course has no length: every waypoint is within reach of the start \
                 point (0, 0), so the run ends before its first control step and every metric \
                 would be undefined; give waypoints away from the start"
            ),
        ));
    }
    Ok(())
}
