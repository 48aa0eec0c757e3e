//! The journal of a run in progress: every finished job is appended, as the
//! exact line it will have in `runs.jsonl` (and, for a figure run, in
//! `series.jsonl`), to `journal-runs.jsonl` / `journal-series.jsonl` in the
//! staging directory, in the order the jobs finish.
//!
//! Each journal line is `<experiment SHA-256> <JSON>`: the
//! [`crate::manifest::Identity::experiment_sha256`] of the run that wrote
//! it, a space, and the line as it will be in the final file. A line of
//! another experiment (journal files copied between staging directories,
//! say) is refused by [`Journal::open`], naming file and line.
//!
//! Each line goes out in one `write` on a file opened for appending and is
//! synced to the disk before the next job's line (the series line first, so
//! a job whose record is on disk has its series too). A process killed at
//! any moment therefore leaves whole lines plus at most one torn last line;
//! [`Journal::open`] cuts that torn tail off and returns what is whole, so
//! `--resume` runs only the jobs without a record. The final files are these
//! lines re-ordered by job ([`crate::jobs::place`]), never re-printed, so a
//! resumed run writes the same bytes as an uninterrupted one.

use crate::record::{RunRecord, Series, io_err};
use metapf::{Error, Result};
use serde::de::DeserializeOwned;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// File name of the record journal.
pub const RUNS: &str = "journal-runs.jsonl";
/// File name of the series journal.
pub const SERIES: &str = "journal-series.jsonl";

/// The two append-only journal files of a staging directory.
#[derive(Debug)]
pub struct Journal {
    runs: Lines,
    series: Lines,
}

/// One append-only journal file: whole JSON lines, each tagged with the
/// experiment that wrote it, synced one by one (what [`Journal`] is made
/// of; usable for records of any type, as the arena's are).
#[derive(Debug)]
pub struct Lines {
    file: (File, PathBuf),
    experiment: String,
}

impl Lines {
    /// Opens (creating if absent) the journal file `path` of the
    /// experiment `experiment`, cuts a torn last line off, and returns it
    /// with its whole lines, each value with its line's text (see
    /// [`Journal::open`] for the errors).
    pub fn open<T: DeserializeOwned>(
        path: &Path,
        experiment: &str,
    ) -> Result<(Lines, Vec<(T, String)>)> {
        let (file, items) = open_one::<T>(path, experiment)?;
        Ok((
            Lines {
                file,
                experiment: experiment.to_string(),
            },
            items,
        ))
    }

    /// Appends `item` as one line, synced to the disk.
    pub fn append<T: serde::Serialize>(&mut self, item: &T) -> Result<()> {
        append_line(&mut self.file, &self.experiment, item)
    }
}

/// The whole lines found in a journal, each value with its line's text.
#[derive(Debug, Default)]
pub struct Recovered {
    /// Records of finished jobs.
    pub records: Vec<(RunRecord, String)>,
    /// Series of finished (or nearly finished) figure jobs.
    pub series: Vec<(Series, String)>,
}

impl Journal {
    /// Opens (creating if absent) the journal in `dir` of the experiment
    /// whose `experiment_sha256` is `experiment`, cuts a torn last line off
    /// each file, and returns the journal with what it holds. A whole line
    /// that does not parse, or that another experiment wrote, is an error
    /// naming file and line (that is damage, not an interruption).
    pub fn open(dir: &Path, experiment: &str) -> Result<(Journal, Recovered)> {
        let (runs, records) = Lines::open::<RunRecord>(&dir.join(RUNS), experiment)?;
        let (series, series_lines) = Lines::open::<Series>(&dir.join(SERIES), experiment)?;
        Ok((
            Journal { runs, series },
            Recovered {
                records,
                series: series_lines,
            },
        ))
    }

    /// Appends one finished job: its series line (if any), then its record
    /// line, each synced to the disk.
    pub fn append(&mut self, record: &RunRecord, series: Option<&Series>) -> Result<()> {
        if let Some(s) = series {
            self.series.append(s)?;
        }
        self.runs.append(record)
    }
}

fn append_line<T: serde::Serialize>(
    f: &mut (File, PathBuf),
    experiment: &str,
    item: &T,
) -> Result<()> {
    let json = serde_json::to_string(item)
        .map_err(|e| Error::file(f.1.display().to_string(), e.to_string()))?;
    let line = format!("{experiment} {json}\n");
    f.0.write_all(line.as_bytes())
        .and_then(|()| f.0.sync_data())
        .map_err(|e| io_err(&f.1, e))
}

type Opened<T> = ((File, PathBuf), Vec<(T, String)>);

fn open_one<T: DeserializeOwned>(path: &Path, experiment: &str) -> Result<Opened<T>> {
    let text = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(e) => return Err(io_err(path, e)),
    };
    // everything after the last newline is a torn write
    let whole = text.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let mut items = Vec::new();
    for (i, line) in text[..whole].split(|&b| b == b'\n').enumerate() {
        if line.is_empty() {
            continue;
        }
        let bad =
            |why: String| Error::file(path.display().to_string(), format!("line {}: {why}", i + 1));
        let line = std::str::from_utf8(line).map_err(|e| bad(e.to_string()))?;
        let line = match line.split_once(' ') {
            Some((tag, json)) if tag == experiment => json,
            Some((tag, _)) if tag.len() == experiment.len() && !tag.starts_with('{') => {
                return Err(bad(format!(
                    "a run of another experiment (experiment SHA-256 {tag}, this run's is \
                     {experiment}): the journal holds records this run did not write; delete \
                     the staging directory to start afresh"
                )));
            }
            _ => {
                return Err(bad(
                    "no experiment identity (not written by this paper-repro): the journal \
                     cannot be checked against this run; delete the staging directory to start \
                     afresh"
                        .into(),
                ));
            }
        };
        let v = serde_json::from_str(line).map_err(|e| bad(e.to_string()))?;
        items.push((v, line.to_string()));
    }
    let f = OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| io_err(path, e))?;
    if whole < text.len() {
        f.set_len(whole as u64).map_err(|e| io_err(path, e))?;
    }
    Ok(((f, path.to_path_buf()), items))
}

#[cfg(test)]
mod tests {
    use super::*;

    const EXP: &str = "e1e1";

    fn record(run: usize) -> RunRecord {
        RunRecord::example(run)
    }

    #[test]
    fn a_torn_tail_is_cut_and_whole_lines_survive() {
        let dir = std::env::temp_dir().join(format!("paper-repro-journal-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let (mut j, rec) = Journal::open(&dir, EXP).unwrap();
        assert!(rec.records.is_empty() && rec.series.is_empty());
        j.append(&record(0), None).unwrap();
        j.append(&record(1), None).unwrap();
        drop(j);
        // a write cut short: half of a third line
        let path = dir.join(RUNS);
        let whole = std::fs::read(&path).unwrap();
        let mut torn = whole.clone();
        torn.extend_from_slice(&whole[..whole.len() / 4]);
        std::fs::write(&path, &torn).unwrap();

        let (mut j, rec) = Journal::open(&dir, EXP).unwrap();
        let runs: Vec<usize> = rec.records.iter().map(|(r, _)| r.run).collect();
        assert_eq!(runs, vec![0, 1]);
        // NaN and infinity came back
        assert!(rec.records[0].0.landmark_rmse.is_nan());
        assert_eq!(rec.records[0].0.ess_min, Some(f64::INFINITY));
        assert_eq!(std::fs::read(&path).unwrap(), whole, "torn tail cut off");
        j.append(&record(2), None).unwrap();
        drop(j);
        let (_, rec) = Journal::open(&dir, EXP).unwrap();
        assert_eq!(rec.records.len(), 3);
        assert_eq!(rec.records[2].0.run, 2);

        // a damaged whole line is an error naming file and line
        let mut damaged = std::fs::read(&path).unwrap();
        damaged[EXP.len() + 3] = b'#';
        std::fs::write(&path, &damaged).unwrap();
        let e = Journal::open(&dir, EXP).unwrap_err().to_string();
        assert!(e.contains(RUNS) && e.contains("line 1"), "{e}");

        // a whole line of another experiment is refused, naming it
        std::fs::remove_file(&path).unwrap();
        let (mut j, _) = Journal::open(&dir, "f0f0").unwrap();
        j.append(&record(0), None).unwrap();
        drop(j);
        let e = Journal::open(&dir, EXP).unwrap_err().to_string();
        assert!(
            e.contains("another experiment") && e.contains("f0f0"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
