//! Reproduction of "Enhancing FastSLAM 2.0 performance using a DE Algorithm
//! with Multi-mutation Strategies" (MDE-FastSLAM 2.0) with metapf.
//!
//! The binary `paper-repro` runs an experiment config (TOML under
//! `configs/`) and writes Tables 2–3, Figs. 1–5, `runs.jsonl` and
//! `REPORT.md`; `paper-repro merge` joins shard outputs, `paper-repro compare`
//! pairs two outputs cell by cell. This library is the
//! same code, callable from tests:
//!
//! - [`config`]: experiment TOML and its validation;
//! - [`jobs`]: the job list, seeds (common random numbers) and sharding;
//! - [`execute`]: runs jobs in parallel through metapf's SLAM API (the only
//!   module that calls it);
//! - [`record`]: what a run leaves behind (`runs.jsonl`, `series.jsonl`,
//!   `run.json` / `shard.json`), with [`float`] for NaN and infinities;
//! - [`journal`], [`output`], [`manifest`]: each finished run streamed to a
//!   journal, output as a transaction (staging directory renamed into
//!   place, `--resume`), and the manifest with a digest per file;
//!   [`crash`]: the write path's steps and the hooks that kill a run at one;
//! - [`progress`]: a bar on a terminal, log lines with ETA elsewhere;
//! - [`stats`], [`tables`], [`figures`], [`report`], [`floors`], [`recorded`]: computed from
//!   those files ([`recorded`]: the sections of an experiment on recorded data);
//! - [`merge`]: shard outputs → the same tables, figures and report;
//! - [`compare`]: two outputs of one experiment, paired cell by cell (`paper-repro compare A B`).
#![warn(missing_docs)]

pub mod cli;
pub mod compare;
pub mod config;
pub mod crash;
pub mod execute;
pub mod figures;
pub mod float;
pub mod floors;
pub mod jobs;
pub mod journal;
pub mod manifest;
pub mod merge;
pub mod output;
pub mod progress;
pub mod record;
pub mod recorded;
pub mod report;
pub mod stats;
pub mod tables;

use config::{ConfigSource, Experiment};
use crash::crash_point;
use jobs::{Job, Shard};
use journal::Journal;
use manifest::Identity;
use metapf::{Error, Result};
use output::{Kind, Staging};
use progress::Progress;
use record::{
    Machine, Overrides, RunInfo, RunRecord, Series, read_jsonl, write_json, write_lines, write_text,
};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Environment variable of a test hook: when set to `N`, the process aborts
/// (as if killed: no clean-up runs) right after the `N`-th job of this
/// invocation is journaled. The interrupted-run tests use it.
pub const ABORT_AFTER_ENV: &str = "PAPER_REPRO_ABORT_AFTER_JOBS";

/// `--threads` above this many times the available CPUs is refused.
pub const MAX_THREADS_PER_CPU: usize = 4;

/// What to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The experiment config.
    pub config: ConfigSource,
    /// `--runs`, `--seed`, `--map`.
    pub overrides: Overrides,
    /// Output directory.
    pub out: PathBuf,
    /// Worker threads (`None`: rayon's default, one per core).
    pub threads: Option<usize>,
    /// Run only this shard.
    pub shard: Option<Shard>,
    /// No progress output.
    pub quiet: bool,
    /// Continue the interrupted run of the same experiment (and shard) whose
    /// staging directory is beside `out` (see [`output`]); without one, start
    /// afresh.
    pub resume: bool,
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Output directory.
    pub out: PathBuf,
    /// Jobs run by this invocation.
    pub jobs_run: usize,
    /// Jobs found finished on disk (`--resume`).
    pub jobs_resumed: usize,
    /// Elapsed wall-clock time (s).
    pub elapsed_s: f64,
}

/// Loads and validates the config (everything, including the map file and
/// the simulator and filter settings), checks `--out`, then runs its jobs (or
/// one shard of them) in parallel, streaming each finished run to a journal
/// in the staging directory, and finally writes the outputs there and
/// renames it to `opts.out` ([`output`]): `opts.out` appears complete or not
/// at all.
///
/// A full run writes `runs.jsonl`, `series.jsonl`, `run.json`, the tables,
/// figures, `REPORT.md` and `manifest.json`; a shard writes `runs.jsonl`,
/// `series.jsonl`, `shard.json` and `manifest.json` for [`merge::merge`].
pub fn run(opts: &RunOptions) -> Result<Outcome> {
    let exp = Experiment::load(&opts.config, &opts.overrides)?;
    let prepared = execute::prepare(&exp)?;
    let all = jobs::job_list(&exp);
    let mine = match &opts.shard {
        Some(s) => s.select(&all),
        None => all.clone(),
    };
    let pool = thread_pool(opts.threads)?;
    let identity = Identity::new(
        &exp,
        &prepared.map_data,
        opts.shard.map(|s| (s.k, s.n)),
        (all.len(), mine.len()),
    );
    check_inputs_outside(&exp, &opts.out)?;
    let staging = Staging::begin(&opts.out, &identity, Kind::Run, opts.resume)?;
    let ctx = Staged {
        opts,
        exp: &exp,
        prepared: &prepared,
        jobs_total: all.len(),
        mine: &mine,
        pool: &pool,
        dir: &staging.dir,
        files: &staging.files,
        experiment: &identity.experiment_sha256,
    };
    match ctx.run() {
        Ok((resumed, elapsed_s)) => Ok(Outcome {
            out: staging.commit()?,
            jobs_run: mine.len() - resumed,
            jobs_resumed: resumed,
            elapsed_s,
        }),
        Err(e) => Err(staging.fail(e)),
    }
}

/// Refuses a config or map file inside `--out` (or its staging
/// directory): replacing the output would delete it.
fn check_inputs_outside(exp: &Experiment, out: &Path) -> Result<()> {
    let out_abs = output::resolve_out(out)?;
    let staging = output::staging_dir(out)?;
    let mut inputs: Vec<(&str, PathBuf)> = Vec::new();
    if let config::ConfigSource::File(p) = &exp.source {
        inputs.push(("--config", p.clone()));
    }
    if let config::MapSource::File(p) = &exp.map {
        let field = if exp.overrides.map.is_some() {
            "--map"
        } else {
            "map"
        };
        inputs.push((field, p.clone()));
        // a CSV map's waypoint file beside it
        if let Some(n) = p.file_name().and_then(|n| n.to_str())
            && let Some(stem) = n.strip_suffix("_landmarks.csv")
        {
            inputs.push((field, p.with_file_name(format!("{stem}_waypoints.csv"))));
        }
    }
    for (field, p) in inputs {
        let Ok(abs) = std::fs::canonicalize(&p) else {
            continue;
        };
        for dir in [&out_abs, &staging] {
            if abs.starts_with(dir) {
                return Err(Error::config(
                    field,
                    format!(
                        "{} is inside --out {} ({}): the output replaces that directory whole, \
                         so its inputs must live elsewhere; move the file out of it",
                        p.display(),
                        out.display(),
                        dir.display()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The worker pool; `--threads` must be at least 1 and at most
/// [`MAX_THREADS_PER_CPU`] times the available CPUs (the arena's too).
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    match threads {
        Some(0) => return Err(Error::config("--threads", "must be at least 1, got 0")),
        Some(n) if n > MAX_THREADS_PER_CPU * cpus => {
            return Err(Error::config(
                "--threads",
                format!(
                    "{n} is more than {MAX_THREADS_PER_CPU} x the {cpus} CPUs available \
                     (more threads than cores only adds memory and switching)"
                ),
            ));
        }
        _ => {}
    }
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n);
    }
    builder
        .build()
        .map_err(|e| Error::config("--threads", e.to_string()))
}

/// One run into its staging directory.
struct Staged<'a> {
    opts: &'a RunOptions,
    exp: &'a Experiment,
    prepared: &'a execute::Prepared<'a>,
    jobs_total: usize,
    mine: &'a [Job],
    pool: &'a rayon::ThreadPool,
    /// The staging directory (journal).
    dir: &'a Path,
    /// Its output files.
    files: &'a Path,
    /// The experiment's SHA-256 (every journal line carries it).
    experiment: &'a str,
}

impl Staged<'_> {
    /// Runs the jobs without a record in the journal, then writes every
    /// output file into the staging directory; returns the number of jobs
    /// found done and the elapsed time of this invocation.
    fn run(&self) -> Result<(usize, f64)> {
        let (journal, recovered) = Journal::open(self.dir, self.experiment)?;
        let what = self.dir.join(journal::RUNS).display().to_string();
        let placed = jobs::place(self.exp, self.mine, recovered.records, &what)?;
        let todo: Vec<Job> = self
            .mine
            .iter()
            .zip(&placed)
            .filter(|(_, p)| p.is_none())
            .map(|(j, _)| j.clone())
            .collect();
        let resumed = self.mine.len() - todo.len();
        let mut label = format!("{} runs of {}", todo.len(), self.exp.name);
        if resumed > 0 {
            label += &format!(" ({resumed} done before)");
        }
        let progress = Progress::new(
            self.opts.quiet,
            todo.iter().map(|j| cost(self.exp, j)).sum(),
            label,
        );
        let abort_after: Option<usize> = std::env::var(ABORT_AFTER_ENV)
            .ok()
            .and_then(|v| v.parse().ok());
        let finished = AtomicUsize::new(0);
        let journal = Mutex::new(journal);
        let start = Instant::now();
        let cpu_start = record::process_cpu_seconds();
        let ran = self.pool.install(|| {
            execute::run_jobs(self.prepared, &todo, &|job, record, series| {
                journal
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .append(&record, series.as_ref())?;
                progress.inc(cost(self.exp, job));
                crash_point("job-journaled");
                if abort_after == Some(finished.fetch_add(1, Ordering::SeqCst) + 1) {
                    std::process::abort();
                }
                Ok(())
            })
        });
        progress.finish();
        ran?;
        drop(journal);
        let elapsed_s = start.elapsed().as_secs_f64();
        let cpu_s = record::process_cpu_seconds()
            .zip(cpu_start)
            .map(|(b, a)| b - a);

        // the journal, in job order, is runs.jsonl and series.jsonl
        let (_, recovered) = Journal::open(self.dir, self.experiment)?;
        let placed = jobs::place(self.exp, self.mine, recovered.records, &what)?;
        let records: Vec<&str> = placed.iter().flatten().map(String::as_str).collect();
        if records.len() != self.mine.len() {
            return Err(Error::file(
                what,
                format!(
                    "{} of {} jobs have no record",
                    self.mine.len() - records.len(),
                    self.mine.len()
                ),
            ));
        }
        write_lines(&self.files.join("runs.jsonl"), &records)?;
        let series = jobs::order_series(self.exp, recovered.series);
        let series: Vec<&str> = series.iter().map(String::as_str).collect();
        write_lines(&self.files.join("series.jsonl"), &series)?;

        let info = RunInfo {
            config_source: self.exp.source.label(),
            config_toml: self.exp.toml_text.clone(),
            overrides: self.exp.overrides.clone(),
            map: self.prepared.map_data.clone(),
            shard: self.opts.shard.map(|s| (s.k, s.n)),
            jobs_total: self.jobs_total,
            jobs_run: self.mine.len(),
            jobs_resumed: resumed,
            threads: self.pool.current_num_threads(),
            elapsed_s,
            cpu_s,
            machine: Machine::current(),
            metapf_version: env!("CARGO_PKG_VERSION").to_string(),
        };
        if self.opts.shard.is_some() {
            write_json(&self.files.join("shard.json"), &info)?;
        } else {
            write_json(&self.files.join("run.json"), &info)?;
            render(
                self.files,
                self.exp,
                std::slice::from_ref(&info),
                self.jobs_total,
            )?;
        }
        Ok((resumed, elapsed_s))
    }
}

/// A rough relative cost of a job for the progress ETA: particles, times
/// ten with an optimiser.
fn cost(exp: &Experiment, job: &Job) -> u64 {
    let opt = exp.algorithms[job.algorithm].optimizer.is_some();
    job.particles as u64 * if opt { 10 } else { 1 }
}

/// Writes the tables, figures and `REPORT.md` into `dir` from the
/// `runs.jsonl` and `series.jsonl` already there (so an unsharded run and a
/// merge compute them from the same bytes).
pub fn render(dir: &Path, exp: &Experiment, infos: &[RunInfo], jobs_total: usize) -> Result<()> {
    let records: Vec<RunRecord> = read_jsonl(&dir.join("runs.jsonl"))?;
    let series: Vec<Series> = read_jsonl(&dir.join("series.jsonl"))?;
    tables::write_all(dir, exp, &records)?;
    figures::write_all(dir, exp, &infos[0].map, &records, &series)?;
    write_text(
        &dir.join("REPORT.md"),
        &report::render(exp, infos, &records, jobs_total),
    )
}
