//! Crash consistency in the manner of storage engines: a run is killed
//! (`abort`, no clean-up) at every step of its write path — each job
//! journaled, each file written, each step of the commit — while replacing
//! an earlier output; after each kill, `--out` is either the earlier output
//! or the new one, complete (or, between the two renames of the commit,
//! absent with the earlier one intact beside it), and `--resume` ends with
//! the same bytes as an uninterrupted run (timing fields masked), running
//! no finished job again.

mod common;

use common::*;
use paper_repro::crash::{ABORT_AT_STEP_ENV, TRACE_STEPS_ENV};
use paper_repro::{journal, manifest, output};
use std::path::Path;

/// Two algorithms, two runs, the figures: 4 jobs, every kind of output file.
const TINY: &str = r#"
name = "tiny"
description = "crash-consistency test"
seed = 3
runs = 2
particles = [3]

[sim]
preset = "paper"
speed = 8.0

[figures]
particles = 3
run = 0
algorithms = ["FastSLAM 2.0"]

[[algorithms]]
name = "FastSLAM 2.0"

[[algorithms]]
name = "EKF-SLAM"
filter = "ekf-slam"
"#;

fn copy_dir(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

#[test]
fn a_run_killed_at_every_step_of_its_write_path_resumes_to_the_same_bytes() {
    let base = tmp("crash", "steps");
    let cfg = base.join("tiny.toml");
    std::fs::write(&cfg, TINY).unwrap();
    let cfg = cfg.display().to_string();
    let go = |out: &Path, extra: &[&str], env: &[(&str, String)]| {
        let o = out.display().to_string();
        let mut a = vec!["--config", &cfg, "--threads", "2", "--quiet", "--out", &o];
        a.extend_from_slice(extra);
        command(&a, env).output().unwrap()
    };
    let whole = base.join("whole");
    assert!(go(&whole, &[], &[]).status.success());
    let want = comparable(&whole);
    let prev = base.join("prev");
    assert!(go(&prev, &["--seed", "9"], &[]).status.success());
    let prev_id = manifest::verify(&prev).unwrap().identity;

    // the steps of a run replacing an output
    let traced = base.join("traced");
    copy_dir(&prev, &traced);
    let st = go(&traced, &[], &[(TRACE_STEPS_ENV, "1".into())]);
    assert!(st.status.success());
    let steps: Vec<String> = stderr(&st)
        .lines()
        .filter_map(|l| l.strip_prefix("step ").map(String::from))
        .collect();
    let n = steps.len();
    let count = |s: &str| steps.iter().filter(|l| l.ends_with(s)).count();
    assert_eq!(count(": job-journaled"), 4);
    for s in [
        "manifest-written",
        "old-moved",
        "renamed",
        "old-removed",
        "staging-removed",
    ] {
        assert_eq!(count(&format!(": {s}")), 1, "{s}: {steps:?}");
    }
    assert!(count(": file-written") >= 10, "{steps:?}");
    eprintln!("{n} steps: {steps:?}");

    for k in 1..=n {
        let out = base.join(format!("out{k}"));
        copy_dir(&prev, &out);
        let staging = output::staging_dir(&out).unwrap();
        let old = output::old_dir(&out).unwrap();
        let st = go(&out, &[], &[(ABORT_AT_STEP_ENV, k.to_string())]);
        assert!(
            !st.status.success(),
            "step {k} ({}) was not reached",
            steps[k - 1]
        );

        // never a partial output: the earlier one, the new one, or (between
        // the renames) none with the earlier one intact beside it
        let what = &steps[k - 1];
        if out.exists() {
            let m = manifest::verify(&out).unwrap_or_else(|e| panic!("step {what}: {e}"));
            if m.identity != prev_id {
                assert_eq!(comparable(&out), want, "step {what}");
            }
        } else {
            let m = manifest::verify(&old).unwrap_or_else(|e| panic!("step {what}: {e}"));
            assert_eq!(m.identity, prev_id, "step {what}");
        }
        let journaled = lines(&staging.join(journal::RUNS));

        let st = go(&out, &["--resume"], &[]);
        assert!(st.status.success(), "step {what}: {}", stderr(&st));
        assert_eq!(comparable(&out), want, "step {what}");
        manifest::verify(&out).unwrap();
        let i = info(&out);
        assert!(
            i.jobs_resumed >= journaled,
            "step {what}: {journaled} journaled, {} resumed",
            i.jobs_resumed
        );
        for p in [
            staging.clone(),
            old.clone(),
            output::lock_path(&out).unwrap(),
        ] {
            assert!(!p.exists(), "step {what}: {} left", p.display());
        }
        std::fs::remove_dir_all(&out).unwrap();
    }
}
