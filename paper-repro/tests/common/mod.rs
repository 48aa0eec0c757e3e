//! Helpers shared by the output-transaction tests.
#![allow(dead_code)]

use paper_repro::config::ConfigSource;
use paper_repro::record::{Overrides, RunInfo, read_json};
use paper_repro::report::RUN_INFO_MARKER;
use paper_repro::{ABORT_AFTER_ENV, RunOptions};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

/// A fresh directory under the target's test scratch space.
pub fn tmp(group: &str, name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(group)
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `configs/quick.toml` with `--runs 1` into `out`.
pub fn quick(out: &Path) -> RunOptions {
    options(ConfigSource::parse("quick"), out, Some(1))
}

/// A config file run into `out` on two threads, quietly, with `runs` if given.
pub fn file_options(config: PathBuf, out: &Path, runs: Option<usize>) -> RunOptions {
    options(ConfigSource::File(config), out, runs)
}

/// `config` run into `out` on two threads, quietly, with `runs` if given.
fn options(config: ConfigSource, out: &Path, runs: Option<usize>) -> RunOptions {
    RunOptions {
        config,
        overrides: Overrides {
            runs,
            ..Overrides::default()
        },
        out: out.to_path_buf(),
        threads: Some(2),
        shard: None,
        quiet: true,
        resume: false,
    }
}

/// The text of a built-in config.
pub fn builtin(name: &str) -> &'static str {
    paper_repro::config::BUILTIN
        .iter()
        .find(|(n, _)| *n == name)
        .unwrap()
        .1
}

/// A file's text.
pub fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Every file of a finished output except the timing ones, with the timing
/// fields masked: `runs.jsonl` without `wall_time_s`, `REPORT.md` without
/// its run-information section; `run.json` (elapsed and CPU time, threads,
/// resumed count) and `manifest.json` (digests of those) are left out.
pub fn comparable(dir: &Path) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    for n in names {
        let text = read(&dir.join(&n));
        let text = match n.as_str() {
            "run.json" | "shard.json" | "manifest.json" => continue,
            "runs.jsonl" => text
                .lines()
                .map(|l| &l[..l.find("\"wall_time_s\":").unwrap()])
                .collect::<Vec<_>>()
                .join("\n"),
            "REPORT.md" => text.split(RUN_INFO_MARKER).next().unwrap().to_string(),
            _ => text,
        };
        out.push((n, text));
    }
    out
}

/// The binary with `args`, the test hooks cleared and `env` set.
pub fn command(args: &[&str], env: &[(&str, String)]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_paper-repro"));
    c.args(args);
    for k in [
        ABORT_AFTER_ENV,
        paper_repro::crash::ABORT_AT_STEP_ENV,
        paper_repro::crash::HOLD_AT_ENV,
        paper_repro::crash::TRACE_STEPS_ENV,
    ] {
        c.env_remove(k);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    c
}

/// The quick run's arguments: `--config quick --runs 1 --threads 2 --quiet`.
pub const QUICK: [&str; 7] = [
    "--config",
    "quick",
    "--runs",
    "1",
    "--threads",
    "2",
    "--quiet",
];

/// [`QUICK`] followed by `args`.
pub fn quick_args<'a>(args: &[&'a str]) -> Vec<&'a str> {
    QUICK.iter().copied().chain(args.iter().copied()).collect()
}

/// [`QUICK`] plus `args` into `out`.
pub fn cli(args: &[&str], out: &Path, env: &[(&str, String)]) -> Output {
    let mut a = quick_args(args);
    let out_s = out.display().to_string();
    a.extend_from_slice(&["--out", &out_s]);
    command(&a, env).output().unwrap()
}

/// stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Lines in a file (0 when absent).
pub fn lines(p: &Path) -> usize {
    std::fs::read(p).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count())
}

/// `run.json` of an output.
pub fn info(out: &Path) -> RunInfo {
    read_json(&out.join("run.json")).unwrap()
}

/// Starts `c` with the hold hook at `step`; waits until the child is held
/// there (panics if it exits first) and returns it with the release file.
pub fn start_held(mut c: Command, step: &str, base: &Path) -> (Child, PathBuf) {
    let go = base.join(format!("go-{step}"));
    let _ = std::fs::remove_file(&go);
    let mut reached = go.clone().into_os_string();
    reached.push(".reached");
    let reached = PathBuf::from(reached);
    let _ = std::fs::remove_file(&reached);
    c.env(
        paper_repro::crash::HOLD_AT_ENV,
        format!("{step}:{}", go.display()),
    )
    .stderr(Stdio::piped());
    let mut child = c.spawn().unwrap();
    while !reached.exists() {
        if let Some(st) = child.try_wait().unwrap() {
            let mut err = String::new();
            if let Some(mut e) = child.stderr.take() {
                use std::io::Read;
                let _ = e.read_to_string(&mut err);
            }
            panic!("the run exited ({st}) before reaching step `{step}`: {err}");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    (child, go)
}
