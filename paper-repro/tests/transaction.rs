//! The output transaction deletes nothing it did not create, and every
//! failure leaves a state `--resume` completes: one test per way an earlier
//! version lost or corrupted data. On `configs/quick.toml` with `--runs 1`.

mod common;

use common::*;
use paper_repro::config::ConfigSource;
use paper_repro::record::{RunRecord, read_jsonl};
use paper_repro::{ABORT_AFTER_ENV, journal, manifest, output, run};
use std::path::Path;

fn jobs_of_quick() -> usize {
    let exp = paper_repro::config::Experiment::from_toml(
        ConfigSource::parse("quick"),
        builtin("quick"),
        &quick(Path::new("x")).overrides,
    )
    .unwrap();
    paper_repro::jobs::job_list(&exp).len()
}

/// Case 1: an I/O error at the final write (a file-size limit, as a full
/// disk would) keeps the journal, and `--resume` finishes without running
/// any job again.
#[cfg(unix)]
#[test]
fn case1_an_io_error_at_the_final_write_keeps_every_finished_run() {
    let base = tmp("transaction", "case1");
    let big = "x".repeat(10 << 20);
    let text = builtin("quick")
        .lines()
        .map(|l| {
            if l.starts_with("description") {
                format!("description = \"{big}\"")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let cfg = base.join("big.toml");
    std::fs::write(&cfg, text).unwrap();
    let out = base.join("out");
    let args = |resume: bool| {
        let mut a: Vec<String> = [
            "--config",
            cfg.to_str().unwrap(),
            "--runs",
            "1",
            "--threads",
            "2",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]
        .map(String::from)
        .to_vec();
        if resume {
            a.push("--resume".into());
        }
        a
    };
    // files larger than 5000 KiB cannot be written (run.json holds the
    // 10 MiB config text): the write fails with EFBIG
    let st = std::process::Command::new("bash")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 5000; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_paper-repro"))
        .args(args(false))
        .env_remove(ABORT_AFTER_ENV)
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(2), "{}", stderr(&st));
    let err = stderr(&st);
    assert!(err.contains("--resume") && err.contains("kept"), "{err}");
    assert!(!out.exists());
    let staging = output::staging_dir(&out).unwrap();
    let total = jobs_of_quick();
    assert_eq!(
        lines(&staging.join(journal::RUNS)),
        total,
        "journal kept whole"
    );

    let a = args(true);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let st = command(&a, &[]).output().unwrap();
    assert!(st.status.success(), "{}", stderr(&st));
    let i = info(&out);
    assert_eq!((i.jobs_run, i.jobs_resumed), (total, total));
    manifest::verify(&out).unwrap();
    assert!(!staging.exists());
    // the report says the wall time is the last invocation's
    let report = read(&out.join("REPORT.md"));
    assert!(
        report.contains("earlier, interrupted invocation"),
        "no resume note"
    );
}

/// Case 2: a directory holding a file named `manifest.json` is not an
/// output; nothing in it is deleted.
#[test]
fn case2_a_directory_is_not_ours_because_of_a_file_name() {
    let base = tmp("transaction", "case2");
    let app = base.join("app");
    std::fs::create_dir_all(app.join("src")).unwrap();
    std::fs::write(app.join("manifest.json"), "{}").unwrap();
    std::fs::write(app.join("src/main.js"), "x").unwrap();
    let e = run(&quick(&app)).unwrap_err().to_string();
    assert!(
        e.contains("--out") && e.contains("not a paper-repro output"),
        "{e}"
    );
    assert_eq!(read(&app.join("src/main.js")), "x");
    assert_eq!(read(&app.join("manifest.json")), "{}");

    // a real output with one file changed, or one file added, is not
    // provably ours either: refused, untouched
    let out = base.join("out");
    run(&quick(&out)).unwrap();
    std::fs::write(out.join("table2.csv"), "my edits").unwrap();
    let e = run(&quick(&out)).unwrap_err().to_string();
    assert!(e.contains("table2.csv") && e.contains("changed"), "{e}");
    assert_eq!(read(&out.join("table2.csv")), "my edits");
    for n in ["run.json", "shard.json", "shards.json"] {
        let d = base.join(format!("with_{n}"));
        std::fs::create_dir_all(d.join("data")).unwrap();
        std::fs::write(d.join(n), "{}").unwrap();
        std::fs::write(d.join("data/keep"), "k").unwrap();
        assert!(run(&quick(&d)).is_err());
        assert_eq!(read(&d.join("data/keep")), "k");
    }
}

/// Case 3: a config or map inside `--out` is refused before anything runs
/// (replacing the output would delete it).
#[test]
fn case3_a_run_never_deletes_its_own_inputs() {
    let base = tmp("transaction", "case3");
    let out = base.join("out");
    run(&quick(&out)).unwrap();
    let cfg = out.join("c.toml");
    std::fs::write(&cfg, builtin("quick")).unwrap();
    let mut o = quick(&out);
    o.config = ConfigSource::File(cfg.clone());
    let e = run(&o).unwrap_err().to_string();
    assert!(e.contains("--config") && e.contains("inside --out"), "{e}");
    assert_eq!(read(&cfg), builtin("quick"));
    std::fs::remove_file(&cfg).unwrap();

    // a CSV map (its waypoint file too) inside --out
    let lm = out.join("m_landmarks.csv");
    std::fs::write(&lm, "x,y\n10,10\n").unwrap();
    std::fs::write(out.join("m_waypoints.csv"), "x,y\n40,0\n40,40\n0,40\n0,0\n").unwrap();
    let mut o = quick(&out);
    o.overrides.map = Some(lm.display().to_string());
    let e = run(&o).unwrap_err().to_string();
    assert!(e.contains("--map") && e.contains("inside --out"), "{e}");
    assert!(lm.is_file() && out.join("m_waypoints.csv").is_file());
    assert!(!output::staging_dir(&out).unwrap().exists());
}

/// Case 4: a `.NAME.old` that is not ours is never deleted: untouched by a
/// first run into a new `--out`, and a replacement that would need it is
/// refused before any job runs.
#[test]
fn case4_a_users_old_directory_is_never_deleted() {
    let base = tmp("transaction", "case4");
    let out = base.join("out");
    let old = base.join(".out.old");
    std::fs::create_dir_all(&old).unwrap();
    std::fs::write(old.join("keep.txt"), "mine").unwrap();
    run(&quick(&out)).unwrap();
    assert_eq!(read(&old.join("keep.txt")), "mine");

    let before = comparable(&out);
    let e = run(&quick(&out)).unwrap_err().to_string();
    assert!(e.contains(".out.old") && e.contains("move it away"), "{e}");
    assert_eq!(read(&old.join("keep.txt")), "mine");
    assert_eq!(comparable(&out), before);
    assert!(!output::staging_dir(&out).unwrap().exists());

    // once it is moved away, the replacement goes through
    std::fs::remove_dir_all(&old).unwrap();
    run(&quick(&out)).unwrap();
    assert!(!old.exists());
    manifest::verify(&out).unwrap();
}

/// Case 5: an `--out` the commit could not rename into (a symbolic-link
/// loop) is refused before any job runs, and a commit that fails after the
/// jobs (here `--out` turned into a file meanwhile) keeps the journal, so
/// `--resume` finishes without running a job again.
#[test]
fn case5_a_failed_commit_never_strands_a_finished_output() {
    let base = tmp("transaction", "case5");
    let lp = base.join("loop");
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&lp, &lp).unwrap();
        let st = cli(&[], &lp, &[]);
        assert_eq!(st.status.code(), Some(2));
        let err = stderr(&st);
        assert!(
            err.contains("--out") && err.contains("symbolic link"),
            "{err}"
        );
        assert!(!base.join(".loop.staging").exists(), "no job ran");
    }

    let out = base.join("out");
    let (child, go) = start_held(
        command(&quick_args(&["--out", out.to_str().unwrap()]), &[]),
        "manifest-written",
        &base,
    );
    std::fs::write(&out, "a file where the output should go").unwrap();
    std::fs::write(&go, "").unwrap();
    let st = child.wait_with_output().unwrap();
    assert_eq!(st.status.code(), Some(2));
    let err = stderr(&st);
    assert!(
        err.contains("not a directory") && err.contains("--resume"),
        "{err}"
    );
    let total = jobs_of_quick();
    let staging = output::staging_dir(&out).unwrap();
    assert_eq!(lines(&staging.join(journal::RUNS)), total);
    assert_eq!(read(&out), "a file where the output should go");

    std::fs::remove_file(&out).unwrap();
    let st = cli(&["--resume"], &out, &[]);
    assert!(st.status.success(), "{}", stderr(&st));
    let i = info(&out);
    assert_eq!((i.jobs_run, i.jobs_resumed), (total, total));
    manifest::verify(&out).unwrap();
    assert!(!staging.exists());
}

/// Case 6: a second process started while another commits is refused by
/// the lock beside `--out`, and creates nothing in the directory being
/// committed.
#[test]
fn case6_a_second_process_during_a_commit_changes_nothing() {
    let base = tmp("transaction", "case6");
    let out = base.join("out");
    let shard_args = |extra: &[&str]| {
        let mut a = quick_args(&["--shard", "1/2"]);
        a.extend_from_slice(extra);
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let o = out.display().to_string();
    for step in ["manifest-written", "old-moved", "renamed"] {
        // the first round creates the output, the others replace it
        let a = shard_args(&["--out", &o]);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let (child, go) = start_held(command(&a, &[]), step, &base);
        for extra in [&[][..], &["--resume"][..]] {
            let mut b = a.clone();
            b.extend_from_slice(extra);
            let st = command(&b, &[]).output().unwrap();
            assert_eq!(st.status.code(), Some(2), "{step}");
            let err = stderr(&st);
            assert!(err.contains("another paper-repro process"), "{step}: {err}");
        }
        std::fs::write(&go, "").unwrap();
        let st = child.wait_with_output().unwrap();
        assert!(st.status.success(), "{step}: {}", stderr(&st));
        let m = manifest::verify(&out).unwrap_or_else(|e| panic!("{step}: {e}"));
        assert_eq!(m.identity.shard, Some((1, 2)));
        let _ = std::fs::remove_file(&go);
    }
    assert!(!output::lock_path(&out).unwrap().exists());
    // the shard merges with its sibling: no stray file in it
    let s2 = base.join("s2");
    let a = shard_args(&["--out", s2.to_str().unwrap()]);
    let a: Vec<String> = a.into_iter().map(|s| s.replace("1/2", "2/2")).collect();
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    assert!(command(&a, &[]).status().unwrap().success());
    paper_repro::merge::merge(&[out, s2], &base.join("merged")).unwrap();
}

/// Case 7: `--resume` refuses journal records of another experiment (here
/// the journal of a run with another seed copied into the staging
/// directory), naming the file and line.
#[test]
fn case7_resume_refuses_records_of_another_experiment() {
    let base = tmp("transaction", "case7");
    let (a, b) = (base.join("a"), base.join("b"));
    let st = cli(&["--seed", "8"], &a, &[(ABORT_AFTER_ENV, "3".into())]);
    assert!(!st.status.success());
    let st = cli(&[], &b, &[(ABORT_AFTER_ENV, "1".into())]);
    assert!(!st.status.success());
    let (sa, sb) = (
        output::staging_dir(&a).unwrap(),
        output::staging_dir(&b).unwrap(),
    );
    for f in [journal::RUNS, journal::SERIES] {
        if sa.join(f).exists() {
            std::fs::copy(sa.join(f), sb.join(f)).unwrap();
        }
    }
    let st = cli(&["--resume"], &b, &[]);
    assert_eq!(st.status.code(), Some(2));
    let err = stderr(&st);
    assert!(
        err.contains(journal::RUNS) && err.contains("line 1") && err.contains("another experiment"),
        "{err}"
    );
    assert!(!b.exists());
    // the journal is left as it was (nothing deleted)
    assert_eq!(read(&sb.join(journal::RUNS)), read(&sa.join(journal::RUNS)));

    // the same experiment spelled differently (an explicit --seed equal to
    // the config's 7) resumes
    let c = base.join("c");
    let st = cli(&[], &c, &[(ABORT_AFTER_ENV, "2".into())]);
    assert!(!st.status.success());
    let st = cli(&["--resume", "--seed", "7"], &c, &[]);
    assert!(st.status.success(), "{}", stderr(&st));
    assert!(info(&c).jobs_resumed >= 2);
    // and another seed is refused with the field that differs
    let d = base.join("d");
    let st = cli(&[], &d, &[(ABORT_AFTER_ENV, "1".into())]);
    assert!(!st.status.success());
    let st = cli(&["--resume", "--seed", "9"], &d, &[]);
    let err = stderr(&st);
    assert!(err.contains("seed: 9 here, 7 there"), "{err}");
}

/// The same experiment with its map spelled `./maps/m_landmarks.csv` or
/// `maps/m_landmarks.csv` is recognised on `--resume`.
#[test]
fn identity_is_by_meaning_not_spelling() {
    let base = tmp("transaction", "identity");
    std::fs::create_dir_all(base.join("maps")).unwrap();
    std::fs::write(base.join("maps/m_landmarks.csv"), "x,y\n20,5\n30,35\n").unwrap();
    std::fs::write(
        base.join("maps/m_waypoints.csv"),
        "x,y\n40,0\n40,40\n0,40\n0,0\n",
    )
    .unwrap();
    let run_in = |map: &str, extra: &[&str], abort: Option<usize>| {
        let mut a = quick_args(&["--map", map, "--out", "out"]);
        a.extend_from_slice(extra);
        let env: Vec<(&str, String)> = abort
            .map(|n| (ABORT_AFTER_ENV, n.to_string()))
            .into_iter()
            .collect();
        let mut c = command(&a, &env);
        c.current_dir(&base);
        c.output().unwrap()
    };
    let st = run_in("./maps/m_landmarks.csv", &[], Some(2));
    assert!(!st.status.success());
    let st = run_in("maps/m_landmarks.csv", &["--resume"], None);
    assert!(st.status.success(), "{}", stderr(&st));
    let recs: Vec<RunRecord> = read_jsonl(&base.join("out/runs.jsonl")).unwrap();
    assert_eq!(recs.len(), jobs_of_quick());
    assert!(info(&base.join("out")).jobs_resumed >= 2);
}

/// A killed merge is completed by running the same merge again (its
/// staging directory holds no journal and is regenerated).
#[test]
fn a_killed_merge_completes_when_run_again() {
    let base = tmp("transaction", "merge");
    let mut dirs = Vec::new();
    for k in 1..=2 {
        let d = base.join(format!("s{k}"));
        let mut o = quick(&d);
        o.shard = Some(paper_repro::jobs::Shard { k, n: 2 });
        run(&o).unwrap();
        dirs.push(d.display().to_string());
    }
    let merged = base.join("merged");
    let mut a = vec!["merge"];
    a.extend(dirs.iter().map(String::as_str));
    let m = merged.display().to_string();
    a.extend_from_slice(&["--out", &m]);
    let st = command(&a, &[(paper_repro::crash::ABORT_AT_STEP_ENV, "4".into())])
        .output()
        .unwrap();
    assert!(!st.status.success());
    assert!(!merged.exists());
    assert!(output::staging_dir(&merged).unwrap().exists());
    let st = command(&a, &[]).output().unwrap();
    assert!(st.status.success(), "{}", stderr(&st));
    manifest::verify(&merged).unwrap();
    assert!(!output::staging_dir(&merged).unwrap().exists());
}
