//! The BBOB runs written with COCO's own logger, in COCO's data format
//! (`exdata/<optimiser>/…`: `.info`, `.dat`, `.tdat`, `.rdat`), so the
//! field's post-processing, `cocopp`, reads them.
//!
//! COCO's logger writes below `exdata/` of the process's working directory
//! (its C code fixes that prefix), and one logger must see its problems in
//! order. So the export is a pass of its own, in child processes whose
//! working directory is the output directory, one per optimiser ([`spawn`]
//! runs the arena binary's hidden `coco-export` command, which calls
//! [`export_in_cwd`]):
//! every BBOB job is run again, serially, with the logger attached, and
//! must end on the same best value, to the bit, as the recorded run.

use crate::config::Arena;
use crate::execute::bbob_record;
use crate::record::RunRecord;
use crate::suite::{self, Problem, bbob};
use metapf::{Error, Result};
use std::path::Path;

/// The folder below the output directory that holds COCO's data.
pub const EXDATA: &str = "exdata";

/// COCO's name for an optimiser: its label with every character other
/// than ASCII letters, digits, `-` and `.` replaced by `_` (COCO's names
/// may not hold spaces; `cocopp` shows them in its figures).
pub fn coco_name(label: &str) -> String {
    label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Writes `exdata/<coco_name(label)>/` in the working directory for every
/// optimiser of `arena` (or only optimiser `only`), from a fresh re-run of each BBOB job, checking
/// each against its record in `runs` (`(record, its line in runs.jsonl)`,
/// found by job index): the re-run's line must be the recorded line, byte
/// for byte.
pub fn export_in_cwd(
    arena: &Arena,
    runs: &[(RunRecord, String)],
    only: Option<usize>,
) -> Result<()> {
    let jobs = suite::jobs(arena);
    if let Some(k) = only
        && k >= arena.optimizers.len()
    {
        return Err(Error::config(
            "--optimizer",
            format!("{k}: the config has {} optimisers", arena.optimizers.len()),
        ));
    }
    let mut names: Vec<String> = Vec::new();
    for (o, entry) in arena.optimizers.iter().enumerate() {
        let mut name = coco_name(&entry.label);
        while names.contains(&name) {
            name.push('_');
        }
        names.push(name.clone());
        if only.is_some_and(|k| k != o) {
            continue;
        }
        if Path::new(EXDATA).join(&name).exists() {
            return Err(Error::file(
                format!("{EXDATA}/{name}"),
                "exists already: COCO would write beside it under another name",
            ));
        }
        let info = entry.optimizer.name().replace('"', "'");
        let observer = {
            let _coco = bbob::coco_lock();
            coco_rs::Observer::new(
                coco_rs::observer::Name::Bbob,
                &format!("result_folder: {name} algorithm_name: {name} algorithm_info: \"{info}\""),
            )
        };
        let mut observer =
            observer.ok_or_else(|| Error::config("bbob", "COCO made no observer"))?;
        let logged = log_optimizer(arena, runs, &jobs, o, &entry.label, &mut observer);
        {
            let _coco = bbob::coco_lock();
            drop(observer);
        }
        logged?;
    }
    Ok(())
}

/// Re-runs optimiser `o`'s BBOB jobs under COCO's `observer`, each checked
/// against its record in `runs`.
fn log_optimizer(
    arena: &Arena,
    runs: &[(RunRecord, String)],
    jobs: &[suite::Job],
    o: usize,
    label: &str,
    observer: &mut coco_rs::Observer,
) -> Result<()> {
    for (k, job) in jobs.iter().enumerate() {
        let Problem::Bbob {
            function,
            dimension,
            instance,
        } = job.problem
        else {
            continue;
        };
        if job.optimizer != Some(o) {
            continue;
        }
        let again = bbob_record(arena, k, o, (function, dimension, instance), Some(observer))?;
        let (recorded, line) = runs.iter().find(|r| r.0.job == k).ok_or_else(|| {
            Error::config("bbob", format!("job {k} has no record to compare with"))
        })?;
        let again_line =
            serde_json::to_string(&again).map_err(|e| Error::config("bbob", e.to_string()))?;
        if again_line != *line {
            return Err(Error::config(
                "bbob",
                format!(
                    "job {k} ({} on f{function}, D = {dimension}, instance {instance}) ended \
                     on {:e} after {} evaluations under COCO's logger, {:e} after {} when \
                     recorded: the run is not reproducible",
                    label, again.best, again.evaluations, recorded.best, recorded.evaluations
                ),
            ));
        }
    }
    Ok(())
}

/// Runs `exe coco-export --config <config> --records <runs> --optimizer K`
/// for every optimiser `K` of the config (`optimizers` of them), with `dir`
/// as the working directory, at most `jobs` at once (one logger per
/// optimiser, each in its own folder, so they do not meet; see the module's
/// documentation). The first failure is returned with the child's message
/// after the running children end.
pub fn spawn(
    exe: &Path,
    dir: &Path,
    config: &Path,
    runs: &Path,
    optimizers: usize,
    jobs: usize,
) -> Result<()> {
    let start = |k: usize| {
        std::process::Command::new(exe)
            .arg("coco-export")
            .arg("--config")
            .arg(config)
            .arg("--records")
            .arg(runs)
            .arg("--optimizer")
            .arg(k.to_string())
            .current_dir(dir)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .map_err(|e| Error::file(exe.display().to_string(), format!("cannot run: {e}")))
    };
    let mut running = std::collections::VecDeque::new();
    let mut first_error = None;
    for k in 0..optimizers {
        if running.len() >= jobs.max(1) {
            let (j, child) = running.pop_front().expect("a running child");
            first_error = first_error.or(finish(exe, j, child).err());
        }
        running.push_back((k, start(k)?));
    }
    for (j, child) in running {
        first_error = first_error.or(finish(exe, j, child).err());
    }
    first_error.map_or(Ok(()), Err)
}

fn finish(exe: &Path, k: usize, child: std::process::Child) -> Result<()> {
    let out = child
        .wait_with_output()
        .map_err(|e| Error::file(exe.display().to_string(), e.to_string()))?;
    if out.status.success() {
        return Ok(());
    }
    Err(Error::file(
        exe.display().to_string(),
        format!(
            "the COCO export of optimiser {k} failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coco_names_have_no_spaces_or_slashes() {
        assert_eq!(coco_name("DE/rand/1"), "DE_rand_1");
        assert_eq!(coco_name("MDE (paper set)"), "MDE__paper_set_");
        assert_eq!(coco_name("(1+λ)-ES"), "_1___-ES");
    }
}
