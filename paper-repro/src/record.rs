//! What a run leaves behind: one [`RunRecord`] per run (`runs.jsonl`), the
//! per-step [`Series`] of the runs the figures use (`series.jsonl`), and a
//! [`RunInfo`] describing the whole invocation (`run.json`, or `shard.json`
//! for one shard).
//!
//! Everything the tables, figures and report show is computed from these
//! three files, so `paper-repro merge` can rebuild them from shard outputs.

use metapf::slam::association::AssociationCounts;
use metapf::{Error, Result};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::Path;

/// One filter run: its configuration and every metric (a line of
/// `runs.jsonl`). Means over empty sequences are `None`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Algorithm name as in the experiment config.
    pub algorithm: String,
    /// Number of particles.
    pub particles: usize,
    /// Run index `k` (the data of run `k` is shared by every algorithm and
    /// particle count: common random numbers).
    pub run: usize,
    /// Seed of the simulated data (truth, control and sensor noise).
    pub data_seed: u64,
    /// Seed of the filter's own randomness.
    pub filter_seed: u64,
    /// Display name of the optimiser, `None` for the plain filter.
    pub optimizer: Option<String>,
    /// Robot path RMSE over the truth fixes (m) (from eq. 22's PE).
    #[serde(with = "crate::float::num")]
    pub robot_rmse: f64,
    /// Landmark RMSE over the observed landmarks of the final map (m).
    #[serde(with = "crate::float::num")]
    pub landmark_rmse: f64,
    /// Landmarks in the final estimated map.
    pub map_size: usize,
    /// Mean pose NEES over the fixes where it is defined (see
    /// `nees_undefined`).
    #[serde(with = "crate::float::opt")]
    pub nees_mean: Option<f64>,
    /// Median pose NEES over the fixes (robust to the heavy tail).
    #[serde(with = "crate::float::opt")]
    pub nees_median: Option<f64>,
    /// Fixes whose NEES is undefined: the pose covariance is singular
    /// (`metapf::metrics::nees`). Every filter has one at the first fix:
    /// one control step after the zero initial covariance at heading 0 the
    /// covariance has rank 2. (Read from older files as `nees_infinite`.)
    #[serde(alias = "nees_infinite")]
    pub nees_undefined: usize,
    /// Share of the fixes with a defined NEES that lie inside the two-sided
    /// 95 % band of χ²(3) (`floors::nees_fix_band`): 0.95 for a consistent
    /// filter. Absent in records written before it existed, and on recorded
    /// data.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "crate::float::opt"
    )]
    pub nees_in_band: Option<f64>,
    /// Mean effective sample size before resampling.
    #[serde(with = "crate::float::opt")]
    pub ess_mean: Option<f64>,
    /// Smallest effective sample size before resampling.
    #[serde(with = "crate::float::opt")]
    pub ess_min: Option<f64>,
    /// Resampling events.
    pub resamples: usize,
    /// Mean number of distinct particles after the resampling check of each
    /// epoch that re-observed a landmark (`M` when it did not resample).
    #[serde(with = "crate::float::opt")]
    pub unique_mean: Option<f64>,
    /// Fewest distinct particles after any resampling check.
    pub unique_min: Option<usize>,
    /// Mean pose spread (sqrt of the trace of the weighted xy covariance of
    /// the particle poses) over observation epochs (m).
    #[serde(with = "crate::float::opt")]
    pub pose_spread_mean: Option<f64>,
    /// Path degeneracy: the mean number of distinct ancestors of the
    /// particles `l` scans back, `l = 1 … 50`
    /// (`metapf::slam::run::RunResult::distinct_ancestors`); empty for
    /// EKF-SLAM, the smoother, short runs and older records.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub distinct_ancestors: Vec<f64>,
    /// Path degeneracy: the share of observation epochs at which every
    /// particle descends from one particle at most 50 scans back; absent
    /// where `distinct_ancestors` is.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "crate::float::opt"
    )]
    pub common_ancestor_share: Option<f64>,
    /// The largest robot positioning error per axis over the run's truth
    /// fixes, `[max |ex|, max |ey|]` (eq. 22's per-axis terms, as the
    /// paper's Fig. 3 plots them); absent where the run has no fix.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot_max_pe: Option<[f64; 2]>,
    /// The same over the final map's landmarks (Fig. 4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub landmark_max_pe: Option<[f64; 2]>,
    /// What the block move did over the run (proposals, acceptances,
    /// particles moved, summed over the epochs); absent without one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub block_move: Option<metapf::moves::MoveStats>,
    /// Mean optimiser generations per observation epoch.
    #[serde(with = "crate::float::opt")]
    pub generations_mean: Option<f64>,
    /// Most optimiser generations in one epoch.
    pub generations_max: Option<usize>,
    /// Mean over the optimiser's searches (one per particle and epoch in
    /// the per-particle scope) of the last generation that lowered the
    /// search's best objective: how far into its generations a search still
    /// improved. Absent in records written before it existed.
    #[serde(default, with = "crate::float::opt")]
    pub last_improvement_mean: Option<f64>,
    /// The winning mutation strategy of a multi-strategy DE, if any.
    pub strategy: Option<String>,
    /// When it was selected (generation or filter step), if any.
    pub selected_at: Option<usize>,
    /// What the data association did (`metapf::slam::association::AssociationCounts`:
    /// measurements matched, new, rejected, landmarks pruned; per particle);
    /// absent for the smoother and in older records.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub association: Option<AssociationCounts>,
    /// Largest error of the aligned path against the reference (m), on
    /// recorded data (where `robot_rmse` is the RMSE after the same rigid
    /// alignment).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "crate::float::opt"
    )]
    pub max_error: Option<f64>,
    /// CPU seconds of the run on its own thread (recorded data, where each
    /// job runs on one thread; a timing field).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "crate::float::opt"
    )]
    pub cpu_s: Option<f64>,
    /// Wall-clock time of the filter run (s) (a timing field: it differs
    /// between otherwise identical runs).
    #[serde(with = "crate::float::num")]
    pub wall_time_s: f64,
}

impl RunRecord {
    /// The record with its timing field zeroed, for comparisons.
    pub fn without_timing(&self) -> RunRecord {
        RunRecord {
            wall_time_s: 0.0,
            cpu_s: self.cpu_s.map(|_| 0.0),
            ..self.clone()
        }
    }
}

/// The per-step data of one run, kept for the figures (a line of
/// `series.jsonl`). Only the runs the figures use are recorded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Algorithm name.
    pub algorithm: String,
    /// Number of particles.
    pub particles: usize,
    /// Run index.
    pub run: usize,
    /// Time of each truth fix (s).
    #[serde(with = "crate::float::vec")]
    pub t: Vec<f64>,
    /// True position at each fix (m).
    #[serde(with = "crate::float::pairs")]
    pub truth: Vec<[f64; 2]>,
    /// Estimated position (weighted particle mean) at each fix (m).
    #[serde(with = "crate::float::pairs")]
    pub estimate: Vec<[f64; 2]>,
    /// Robot positioning error per fix: |e_x|, |e_y| (m) (eq. 22 per axis).
    #[serde(with = "crate::float::pairs")]
    pub pe: Vec<[f64; 2]>,
    /// Final estimated landmark positions, indexed like the true map; `None`
    /// for landmarks never observed.
    #[serde(with = "crate::float::opt_pairs")]
    pub landmarks: Vec<Option<[f64; 2]>>,
    /// Landmark positioning error |e_x|, |e_y| per landmark (m).
    #[serde(with = "crate::float::opt_pairs")]
    pub landmark_pe: Vec<Option<[f64; 2]>>,
}

/// The map a run used (for the figures).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapData {
    /// Where it came from (`builtin` or the path given).
    pub source: String,
    /// True landmark positions (m).
    #[serde(with = "crate::float::pairs")]
    pub landmarks: Vec<[f64; 2]>,
    /// Waypoints (m).
    #[serde(with = "crate::float::pairs")]
    pub waypoints: Vec<[f64; 2]>,
    /// Recorded data: SHA-256 of the data set's files and of the log
    /// settings, so that the experiment's identity (and `--resume`) knows
    /// the data by content, not by its directory's name. `None` for a map.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub data_sha256: Option<String>,
}

/// The command-line overrides applied on top of a config file.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Overrides {
    /// `--runs N`.
    pub runs: Option<usize>,
    /// `--seed S`.
    pub seed: Option<u64>,
    /// `--map FILE`.
    pub map: Option<String>,
    /// `--data DIR` (an experiment on recorded data).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub data: Option<String>,
}

/// The machine an invocation ran on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Machine {
    /// Operating system.
    pub os: String,
    /// CPU architecture.
    pub arch: String,
    /// Logical CPUs available.
    pub cpus: usize,
    /// Host name, when known.
    pub host: Option<String>,
}

impl Machine {
    /// This machine.
    pub fn current() -> Machine {
        let host = std::fs::read_to_string("/etc/hostname")
            .ok()
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty());
        Machine {
            os: std::env::consts::OS.into(),
            arch: std::env::consts::ARCH.into(),
            cpus: std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1),
            host,
        }
    }
}

/// One invocation of the experiment (the whole job list or one shard).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// Where the config came from (`builtin:paper` or a path).
    pub config_source: String,
    /// The config text, verbatim, so a merge can rebuild the experiment.
    pub config_toml: String,
    /// Command-line overrides.
    pub overrides: Overrides,
    /// The map.
    pub map: MapData,
    /// `(K, N)` for shard K of N, `None` for a full run.
    pub shard: Option<(usize, usize)>,
    /// Jobs in the whole experiment.
    pub jobs_total: usize,
    /// Jobs whose records this output holds.
    pub jobs_run: usize,
    /// Of those, the jobs found finished on disk by `--resume` (run by an
    /// earlier, interrupted invocation; `elapsed_s` and `cpu_s` cover this
    /// invocation only).
    #[serde(default)]
    pub jobs_resumed: usize,
    /// Worker threads.
    pub threads: usize,
    /// Elapsed wall-clock time of the invocation (s).
    #[serde(with = "crate::float::num")]
    pub elapsed_s: f64,
    /// CPU time (user + system) the process used during the runs (s), where
    /// the OS tells it (Linux `/proc/self/stat`); with other load on the
    /// machine it is the better measure of the experiment's cost.
    #[serde(default, with = "crate::float::opt")]
    pub cpu_s: Option<f64>,
    /// The machine.
    pub machine: Machine,
    /// metapf's version.
    pub metapf_version: String,
}

/// CPU time (user + system, all threads) of this process so far (s), from
/// Linux's `/proc/self/stat` (in clock ticks of 1/100 s, Linux's `USER_HZ`);
/// `None` elsewhere.
pub fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // fields after the parenthesised command name start at field 3 (state)
    let rest = &stat[stat.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = f.get(11)?.parse().ok()?;
    let stime: f64 = f.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// Writes one JSON object per line.
pub fn write_jsonl<T: Serialize>(path: &Path, items: &[T]) -> Result<()> {
    let f = std::fs::File::create(path).map_err(|e| io_err(path, e))?;
    let mut w = BufWriter::new(f);
    for it in items {
        let line = serde_json::to_string(it)
            .map_err(|e| Error::file(path.display().to_string(), e.to_string()))?;
        writeln!(w, "{line}").map_err(|e| io_err(path, e))?;
    }
    w.flush().map_err(|e| io_err(path, e))
}

/// Reads one JSON object per line (blank lines skipped); errors name the line.
pub fn read_jsonl<T: DeserializeOwned>(path: &Path) -> Result<Vec<T>> {
    let f = std::fs::File::open(path).map_err(|e| io_err(path, e))?;
    let mut out = Vec::new();
    for (i, line) in BufReader::new(f).lines().enumerate() {
        let line = line.map_err(|e| io_err(path, e))?;
        if line.trim().is_empty() {
            continue;
        }
        let v = serde_json::from_str(&line)
            .map_err(|e| Error::file(path.display().to_string(), format!("line {}: {e}", i + 1)))?;
        out.push(v);
    }
    Ok(out)
}

/// Reads one JSON object per line, keeping each line's text beside its
/// value (a merge writes the lines back verbatim, so no float is re-printed).
pub fn read_jsonl_lines<T: DeserializeOwned>(path: &Path) -> Result<Vec<(T, String)>> {
    let text = std::fs::read_to_string(path).map_err(|e| io_err(path, e))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let v = serde_json::from_str(line)
            .map_err(|e| Error::file(path.display().to_string(), format!("line {}: {e}", i + 1)))?;
        out.push((v, line.to_string()));
    }
    Ok(out)
}

/// Writes lines of text, each followed by a newline.
pub fn write_lines(path: &Path, lines: &[&str]) -> Result<()> {
    let mut s = String::with_capacity(lines.iter().map(|l| l.len() + 1).sum());
    for l in lines {
        s.push_str(l);
        s.push('\n');
    }
    write_text(path, &s)
}

/// Writes pretty JSON.
pub fn write_json<T: Serialize>(path: &Path, item: &T) -> Result<()> {
    let s = serde_json::to_string_pretty(item)
        .map_err(|e| Error::file(path.display().to_string(), e.to_string()))?;
    write_text(path, &(s + "\n"))
}

/// Reads JSON.
pub fn read_json<T: DeserializeOwned>(path: &Path) -> Result<T> {
    let s = std::fs::read_to_string(path).map_err(|e| io_err(path, e))?;
    serde_json::from_str(&s).map_err(|e| Error::file(path.display().to_string(), e.to_string()))
}

/// Writes a text file (a step of the write path:
/// [`crate::crash::crash_point`]).
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|e| io_err(path, e))?;
    crate::crash::crash_point("file-written");
    Ok(())
}

/// An I/O error as an [`Error::File`].
pub fn io_err(path: &Path, e: std::io::Error) -> Error {
    Error::file(path.display().to_string(), e.to_string())
}

#[cfg(test)]
impl RunRecord {
    /// A record with every field set (for tests): algorithm `A`, 10
    /// particles, data seed 1, robot RMSE 1.25.
    pub(crate) fn example(run: usize) -> RunRecord {
        RunRecord {
            algorithm: "A".into(),
            particles: 10,
            run,
            data_seed: 1,
            filter_seed: 2,
            optimizer: None,
            robot_rmse: 1.25,
            landmark_rmse: f64::NAN,
            map_size: 0,
            nees_mean: None,
            nees_median: None,
            nees_undefined: 0,
            nees_in_band: None,
            ess_mean: Some(3.0),
            ess_min: Some(f64::INFINITY),
            resamples: 0,
            unique_mean: None,
            unique_min: None,
            pose_spread_mean: None,
            distinct_ancestors: Vec::new(),
            common_ancestor_share: None,
            block_move: None,
            robot_max_pe: None,
            landmark_max_pe: None,
            generations_mean: None,
            generations_max: None,
            last_improvement_mean: None,
            strategy: None,
            selected_at: None,
            association: None,
            max_error: None,
            cpu_s: None,
            wall_time_s: 0.5,
        }
    }
}
