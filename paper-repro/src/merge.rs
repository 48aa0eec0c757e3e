//! `paper-repro merge DIR... --out DIR`: joins shard outputs (each a
//! `runs.jsonl`, `series.jsonl` and `shard.json`) into the same tables,
//! figures and report an unsharded run writes.
//!
//! The shards must be complete (their files match their `manifest.json`),
//! come from the same experiment (config text, overrides, map: one hash) and
//! shard count, every shard `1..=N` exactly once, and together hold exactly
//! the experiment's job list.

use crate::config::{ConfigSource, Experiment};
use crate::jobs::{job_list, order_series, place};
use crate::manifest::{self, MANIFEST, Manifest};
use crate::output::{Kind, Staging};
use crate::record::{
    RunInfo, RunRecord, Series, io_err, read_json, read_jsonl_lines, write_json, write_lines,
};
use metapf::{Error, Result};
use std::path::{Path, PathBuf};

/// Merges the shard outputs in `dirs` into `out`; returns the number of runs.
///
/// Each input must be a complete shard output whose files match its
/// `manifest.json`; their manifests must agree (experiment hash, job count,
/// shard count) and cover every shard once. `out` may not be one of the
/// inputs, nor inside one, nor contain one. The merge writes through a
/// staging directory like a run ([`crate::output`]).
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<usize> {
    if dirs.is_empty() {
        return Err(Error::config(
            "DIR",
            "give at least one shard output directory",
        ));
    }
    check_out_is_not_an_input(dirs, out)?;
    let mut infos: Vec<RunInfo> = Vec::new();
    let mut manifests: Vec<Manifest> = Vec::new();
    // each value with its line's text: the merged files repeat the lines verbatim
    let mut records: Vec<(RunRecord, String)> = Vec::new();
    let mut series: Vec<(Series, String)> = Vec::new();
    for d in dirs {
        let m = manifest::verify(d)?;
        let marker = d.join("shard.json");
        if m.identity.shard.is_none() || !marker.is_file() {
            return Err(Error::file(
                d.display().to_string(),
                "is not the output of a `--shard K/N` run (its manifest.json has no shard)",
            ));
        }
        let info: RunInfo = read_json(&marker)?;
        records.extend(read_jsonl_lines::<RunRecord>(&d.join("runs.jsonl"))?);
        series.extend(read_jsonl_lines::<Series>(&d.join("series.jsonl"))?);
        infos.push(info);
        manifests.push(m);
    }
    let first = &manifests[0].identity;
    let n = first.shard.map_or(1, |s| s.1);
    for (d, m) in dirs.iter().zip(&manifests) {
        let id = &m.identity;
        let what = d.join(MANIFEST).display().to_string();
        let mut as_first = first.clone();
        as_first.shard = id.shard;
        if let Some(diff) = id.difference(&as_first) {
            return Err(Error::file(
                what,
                format!("disagrees with {} ({diff})", dirs[0].display()),
            ));
        }
        if id.shard.map(|s| s.1) != Some(n) {
            return Err(Error::file(
                what,
                format!(
                    "is a shard of {:?}, the others of {n}",
                    id.shard.map(|s| s.1)
                ),
            ));
        }
    }
    let mut seen = vec![0usize; n];
    for m in &manifests {
        if let Some((k, _)) = m.identity.shard {
            seen[k - 1] += 1;
        }
    }
    let missing: Vec<String> = (1..=n)
        .filter(|k| seen[k - 1] == 0)
        .map(|k| format!("{k}/{n}"))
        .collect();
    let twice: Vec<String> = (1..=n)
        .filter(|k| seen[k - 1] > 1)
        .map(|k| format!("{k}/{n}"))
        .collect();
    if !twice.is_empty() {
        return Err(Error::config(
            "DIR",
            format!("shards given more than once: {}", list(&twice)),
        ));
    }
    if !missing.is_empty() {
        return Err(Error::config(
            "DIR",
            format!("missing shards: {}", list(&missing)),
        ));
    }
    infos.sort_by_key(|i| i.shard);

    let info = &infos[0];
    let exp = Experiment::from_toml(
        ConfigSource::from_label(&info.config_source),
        &info.config_toml,
        &info.overrides,
    )?;
    let jobs = job_list(&exp);
    let placed = place(&exp, &jobs, records, "shard records")?;
    let absent = placed.iter().filter(|p| p.is_none()).count();
    if absent > 0 {
        return Err(Error::input(
            "shard records",
            format!("{absent} of {} jobs have no record", jobs.len()),
        ));
    }
    let records: Vec<&str> = placed.iter().flatten().map(String::as_str).collect();
    let series = order_series(&exp, series);
    let series: Vec<&str> = series.iter().map(String::as_str).collect();

    let mut identity = first.clone();
    identity.shard = None;
    identity.jobs_run = records.len();
    let staging = Staging::begin(out, &identity, Kind::Merge, false)?;
    let written = (|| {
        let dir = &staging.files;
        write_lines(&dir.join("runs.jsonl"), &records)?;
        write_lines(&dir.join("series.jsonl"), &series)?;
        write_json(&dir.join("shards.json"), &infos)?;
        crate::render(dir, &exp, &infos, jobs.len())
    })();
    match written {
        Ok(()) => {
            staging.commit()?;
            Ok(records.len())
        }
        Err(e) => Err(staging.fail(e)),
    }
}

/// The first [`LISTED`] items, then how many more.
fn list(items: &[String]) -> String {
    let mut s = items
        .iter()
        .take(LISTED)
        .cloned()
        .collect::<Vec<_>>()
        .join(", ");
    if items.len() > LISTED {
        s += &format!(
            " and {} more ({} in all)",
            items.len() - LISTED,
            items.len()
        );
    }
    s
}

/// How many shards a message lists.
const LISTED: usize = 10;

/// Refuses an `out` that is one of `dirs`, inside one, or contains one
/// (replacing it would destroy an input).
fn check_out_is_not_an_input(dirs: &[PathBuf], out: &Path) -> Result<()> {
    let abs = |p: &Path| std::fs::canonicalize(p).map_err(|e| io_err(p, e));
    // `out` may not exist yet: resolve its nearest existing ancestor
    let out_abs = {
        let mut tail = Vec::new();
        let mut p = out.to_path_buf();
        loop {
            if p.exists() {
                let mut a = abs(&p)?;
                a.extend(tail.iter().rev());
                break a;
            }
            match (p.file_name(), p.parent()) {
                (Some(n), Some(parent)) => {
                    tail.push(n.to_os_string());
                    p = if parent.as_os_str().is_empty() {
                        PathBuf::from(".")
                    } else {
                        parent.to_path_buf()
                    };
                }
                _ => {
                    break std::env::current_dir()
                        .map_err(|e| io_err(out, e))?
                        .join(out);
                }
            }
        }
    };
    for d in dirs {
        let d_abs = abs(d)?;
        if out_abs.starts_with(&d_abs) || d_abs.starts_with(&out_abs) {
            return Err(Error::config(
                "--out",
                format!(
                    "{} is (or holds, or is inside) the input {}: a merge must write elsewhere",
                    out.display(),
                    d.display()
                ),
            ));
        }
    }
    Ok(())
}
