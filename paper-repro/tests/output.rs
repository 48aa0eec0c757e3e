//! Results that cannot lie: output as a transaction, `--resume` after a
//! kill, manifests, merge refusals, NaN round trips, `--out` and `--threads`
//! checks, progress on a non-terminal. On `configs/quick.toml` with
//! `--runs 1` (a few seconds per run).

use paper_repro::config::ConfigSource;
use paper_repro::jobs::Shard;
use paper_repro::manifest;
use paper_repro::record::{Overrides, RunInfo, RunRecord, read_json, read_jsonl};
use paper_repro::{ABORT_AFTER_ENV, merge::merge, output, run};
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{comparable, lines, quick, read};

fn tmp(name: &str) -> PathBuf {
    common::tmp("output", name)
}

/// `--config quick --runs 1 --threads 2` plus `args` into `out`, with the
/// progress display left on, aborted after `abort_after` jobs if given.
fn cli(args: &[&str], out: &Path, abort_after: Option<usize>) -> std::process::Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_paper-repro"));
    c.args(["--config", "quick", "--runs", "1", "--threads", "2"])
        .args(args)
        .arg("--out")
        .arg(out);
    if let Some(n) = abort_after {
        c.env(ABORT_AFTER_ENV, n.to_string());
    } else {
        c.env_remove(ABORT_AFTER_ENV);
    }
    c.output().unwrap()
}

#[test]
fn a_killed_run_is_never_visible_and_resumes_to_the_same_bytes() {
    let base = tmp("resume");
    let whole = base.join("whole");
    run(&quick(&whole)).unwrap();
    let total = read_jsonl::<RunRecord>(&whole.join("runs.jsonl"))
        .unwrap()
        .len();
    assert!(total >= 8, "{total} jobs");
    manifest::verify(&whole).unwrap();

    // killed (abort: no clean-up) after 3 jobs
    let out = base.join("out");
    let st = cli(&["--quiet"], &out, Some(3));
    assert!(!st.status.success());
    assert!(!out.exists(), "an interrupted run is not visible as --out");
    let staging = output::staging_dir(&out).unwrap();
    let journal = staging.join(paper_repro::journal::RUNS);
    assert!(lines(&journal) >= 3, "3 records journaled");

    // without --resume: refused, nothing touched
    let st = cli(&["--quiet"], &out, None);
    assert_eq!(st.status.code(), Some(2));
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(
        err.contains("--resume") && err.contains("interrupted"),
        "{err}"
    );
    // --resume with another experiment: refused
    let st = cli(&["--quiet", "--resume", "--seed", "8"], &out, None);
    assert_eq!(st.status.code(), Some(2));
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(err.contains("another experiment"), "{err}");
    assert!(!out.exists());

    // a torn last line (a write cut short by the kill), then killed again
    let mut j = std::fs::read(&journal).unwrap();
    j.extend_from_slice(b"{\"algorithm\":\"FastSL");
    std::fs::write(&journal, &j).unwrap();
    let before = lines(&journal);
    let st = cli(&["--quiet", "--resume"], &out, Some(2));
    assert!(!st.status.success());
    assert!(!out.exists());
    assert!(lines(&journal) >= before + 2);

    // resumed to the end: the same files as the uninterrupted run
    let st = cli(&["--resume"], &out, None);
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert!(!staging.exists(), "staging directory renamed into place");
    assert_eq!(comparable(&out), comparable(&whole));
    let m = manifest::verify(&out).unwrap();
    assert_eq!(m.identity, manifest::verify(&whole).unwrap().identity);
    let info: RunInfo = read_json(&out.join("run.json")).unwrap();
    assert_eq!(info.jobs_run, total);
    assert!(info.jobs_resumed >= 5, "{}", info.jobs_resumed);
    // progress on a non-terminal stderr: log lines with an ETA
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(
        err.contains("% (cost-weighted)") && err.contains("ETA"),
        "{err}"
    );
}

#[test]
fn a_new_run_replaces_an_output_whole_and_a_failed_one_leaves_it_intact() {
    let base = tmp("replace");
    let out = base.join("out");
    run(&quick(&out)).unwrap();
    let first = manifest::verify(&out).unwrap();

    // a stale file in a finished output
    std::fs::write(out.join("table9.csv"), "stale").unwrap();
    let e = manifest::verify(&out).unwrap_err().to_string();
    assert!(
        e.contains("table9.csv") && e.contains("not in manifest"),
        "{e}"
    );

    // ... so the output is no longer provably ours: refused, nothing deleted
    let e = run(&quick(&out)).unwrap_err().to_string();
    assert!(
        e.contains("table9.csv") && e.contains("not a paper-repro output"),
        "{e}"
    );
    assert_eq!(read(&out.join("table9.csv")), "stale");
    std::fs::remove_file(out.join("table9.csv")).unwrap();

    // a shard into the finished directory: replaced whole, no old REPORT
    let mut o = quick(&out);
    o.shard = Some(Shard { k: 1, n: 2 });
    run(&o).unwrap();
    let m = manifest::verify(&out).unwrap();
    assert_eq!(m.identity.shard, Some((1, 2)));
    assert!(!out.join("REPORT.md").exists() && !out.join("table9.csv").exists());
    assert_eq!(m.identity.jobs_total, first.identity.jobs_total);

    // a run that fails (bad map) leaves the previous output as it was
    let before = comparable(&out);
    let mut o = quick(&out);
    o.overrides.map = Some(base.join("no_such_map.mat").display().to_string());
    assert!(run(&o).is_err());
    assert_eq!(comparable(&out), before);
    manifest::verify(&out).unwrap();
    assert!(!output::staging_dir(&out).unwrap().exists());
}

#[test]
fn out_is_checked_before_any_job() {
    let base = tmp("out_checks");
    // parent is a file
    let file = base.join("a_file");
    std::fs::write(&file, "x").unwrap();
    let e = run(&quick(&file.join("results"))).unwrap_err().to_string();
    assert!(e.contains("--out") && e.contains("not a directory"), "{e}");
    // --out is a file
    let e = run(&quick(&file)).unwrap_err().to_string();
    assert!(e.contains("--out") && e.contains("not a directory"), "{e}");
    // --out is someone else's non-empty directory: refused, untouched
    let theirs = base.join("theirs");
    std::fs::create_dir_all(&theirs).unwrap();
    std::fs::write(theirs.join("thesis.tex"), "mine").unwrap();
    let e = run(&quick(&theirs)).unwrap_err().to_string();
    assert!(e.contains("not a paper-repro output"), "{e}");
    assert_eq!(read(&theirs.join("thesis.tex")), "mine");
    // absurd thread counts
    let mut o = quick(&base.join("t"));
    o.threads = Some(100_000);
    let e = run(&o).unwrap_err().to_string();
    assert!(e.contains("--threads") && e.contains("100000"), "{e}");
    assert!(!base.join("t").exists());
}

#[test]
fn merge_refuses_its_own_input_and_disagreeing_or_damaged_shards() {
    let base = tmp("merge");
    let (s1, s2) = (base.join("s1"), base.join("s2"));
    for (d, k) in [(&s1, 1), (&s2, 2)] {
        let mut o = quick(d);
        o.shard = Some(Shard { k, n: 2 });
        run(&o).unwrap();
    }
    let dirs = [s1.clone(), s2.clone()];
    // out is an input, or inside one
    for out in [s1.clone(), s2.join("sub")] {
        let e = merge(&dirs, &out).unwrap_err().to_string();
        assert!(e.contains("--out") && e.contains("input"), "{e}");
    }
    manifest::verify(&s1).unwrap();

    // a shard of another seed
    let other = base.join("s2_seed8");
    let mut o = quick(&other);
    o.shard = Some(Shard { k: 2, n: 2 });
    o.overrides.seed = Some(8);
    run(&o).unwrap();
    let e = merge(&[s1.clone(), other], &base.join("m1"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("disagrees") && e.contains("seed: 8 here, 7 there"),
        "{e}"
    );

    // a whole run given as a shard
    let whole = base.join("whole");
    run(&quick(&whole)).unwrap();
    let e = merge(&[s1.clone(), whole], &base.join("m2"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("--shard"), "{e}");

    // a damaged shard (a record edited)
    let runs = s2.join("runs.jsonl");
    let text = read(&runs).replacen("\"run\":0", "\"run\":0 ", 1);
    std::fs::write(&runs, text).unwrap();
    let e = merge(&dirs, &base.join("m3")).unwrap_err().to_string();
    assert!(e.contains("runs.jsonl") && e.contains("changed"), "{e}");
    assert!(!base.join("m3").exists());
}

#[test]
fn a_map_without_landmarks_runs_end_to_end_and_its_nan_round_trips() {
    let base = tmp("no_landmarks");
    let lm = base.join("empty_landmarks.csv");
    std::fs::write(&lm, "x,y\n").unwrap();
    std::fs::write(
        base.join("empty_waypoints.csv"),
        "x,y\n40,0\n40,40\n0,40\n0,0\n",
    )
    .unwrap();
    let (s1, s2, merged) = (base.join("s1"), base.join("s2"), base.join("merged"));
    for (d, k) in [(&s1, 1), (&s2, 2)] {
        let mut o = quick(d);
        o.overrides.map = Some(lm.display().to_string());
        o.shard = Some(Shard { k, n: 2 });
        run(&o).unwrap();
    }
    merge(&[s1, s2], &merged).unwrap();
    let recs: Vec<RunRecord> = read_jsonl(&merged.join("runs.jsonl")).unwrap();
    assert!(!recs.is_empty());
    assert!(
        recs.iter()
            .all(|r| r.landmark_rmse.is_nan() && r.map_size == 0)
    );
    assert!(read(&merged.join("runs.jsonl")).contains("\"landmark_rmse\":\"NaN\""));
    // Table 3: no landmark RMSE is defined, so its mean is an empty cell;
    // Table 2's robot RMSE is a number
    for (table, defined) in [("table3.csv", false), ("table2.csv", true)] {
        let mut t = csv::Reader::from_path(merged.join(table)).unwrap();
        let h = t.headers().unwrap().clone();
        let col = h.iter().position(|c| c == "mean_m").unwrap();
        for row in t.records() {
            let cell = row.unwrap()[col].to_string();
            if defined {
                assert!(cell.parse::<f64>().unwrap().is_finite(), "{table}: {cell}");
            } else {
                assert_eq!(cell, "", "{table}");
            }
        }
    }
    assert!(merged.join("REPORT.md").is_file());
}

#[test]
fn a_selection_phase_no_run_can_finish_is_an_error() {
    // the recorded-data configs name their data relative to the repository's
    // parent; tests run in the package's folder
    let data = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/data/victoria-park"
    );
    for (name, _) in paper_repro::config::BUILTIN {
        let mut overrides = Overrides::default();
        if name.starts_with("victoria-park") {
            if !Path::new(data).is_dir() {
                eprintln!("skipping {name}: {data} not present");
                continue;
            }
            overrides.data = Some(data.into());
        }
        let exp =
            paper_repro::config::Experiment::load(&ConfigSource::parse(name), &overrides).unwrap();
        paper_repro::execute::prepare(&exp).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    let quick = paper_repro::config::BUILTIN
        .iter()
        .find(|(n, _)| *n == "quick")
        .unwrap()
        .1;
    let base = tmp("phase");
    for (from, to, needle) in [
        (
            "selection_phase = 2",
            "selection_phase = 100000",
            "observation epochs",
        ),
        (
            "selection_phase = 2\nphase_unit = \"filter-steps\"",
            "selection_phase = 4\nphase_unit = \"generations\"",
            "g_max = 4",
        ),
    ] {
        assert!(quick.contains(from));
        let p = base.join("c.toml");
        std::fs::write(&p, quick.replacen(from, to, 1)).unwrap();
        let exp =
            paper_repro::config::Experiment::load(&ConfigSource::File(p), &Overrides::default())
                .unwrap();
        let e = paper_repro::execute::prepare(&exp).unwrap_err().to_string();
        assert!(
            e.contains("selection_phase") && e.contains(needle) && e.contains("never"),
            "{e}"
        );
    }
}
