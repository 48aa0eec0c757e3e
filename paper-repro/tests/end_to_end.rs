//! End to end on `configs/quick.toml`: every output file, sharding + merge,
//! thread-count independence, bad configs failing before any run, the CLI.

use paper_repro::config::ConfigSource;
use paper_repro::jobs::Shard;
use paper_repro::record::{Overrides, RunRecord};
use paper_repro::report::RUN_INFO_MARKER;
use paper_repro::{RunOptions, run};
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("end_to_end")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn quick(out: &Path, threads: usize, shard: Option<Shard>) -> RunOptions {
    RunOptions {
        config: ConfigSource::parse("quick"),
        overrides: Overrides::default(),
        out: out.to_path_buf(),
        threads: Some(threads),
        shard,
        quiet: true,
        resume: false,
    }
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// runs.jsonl with the timing field zeroed.
fn records(dir: &Path) -> Vec<RunRecord> {
    paper_repro::record::read_jsonl::<RunRecord>(&dir.join("runs.jsonl"))
        .unwrap()
        .iter()
        .map(RunRecord::without_timing)
        .collect()
}

/// The text of a runs.jsonl with the `wall_time_s` values blanked.
fn strip_timing(text: &str) -> String {
    text.lines()
        .map(|l| match l.find("\"wall_time_s\":") {
            Some(i) => l[..i].to_string(),
            None => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn report_body(dir: &Path) -> String {
    let r = read(&dir.join("REPORT.md"));
    r.split(RUN_INFO_MARKER).next().unwrap().to_string()
}

const TABLES: [&str; 6] = [
    "table2.csv",
    "table2.md",
    "table3.csv",
    "table3.md",
    "metrics.csv",
    "metrics.md",
];
const FIGURES: [&str; 6] = [
    "fig1_map.svg",
    "fig2_paths.svg",
    "fig3_robot_pe.svg",
    "fig4_landmark_pe.svg",
    "fig5_rmse_vs_particles.svg",
    "fig6_rmse_per_run.svg",
];

#[test]
fn quick_config_writes_every_output_and_shards_merge_to_the_same() {
    let full = tmp("full2");
    let o = run(&quick(&full, 2, None)).unwrap();
    let exp =
        paper_repro::config::Experiment::load(&ConfigSource::parse("quick"), &Overrides::default())
            .unwrap();
    let jobs = paper_repro::jobs::job_list(&exp);
    assert_eq!(o.jobs_run, jobs.len());

    // every file non-empty and parseable
    for f in TABLES.iter().chain(&FIGURES).chain(&[
        "runs.jsonl",
        "series.jsonl",
        "REPORT.md",
        "run.json",
        "manifest.json",
    ]) {
        let text = read(&full.join(f));
        assert!(!text.trim().is_empty(), "{f} is empty");
    }
    for (f, first) in [
        ("table2.csv", "algorithm"),
        ("table3.csv", "algorithm"),
        ("metrics.csv", "algorithm"),
    ] {
        let mut r = csv::Reader::from_path(full.join(f)).unwrap();
        let h = r.headers().unwrap().clone();
        assert_eq!(&h[0], first);
        let rows: Vec<_> = r.records().map(|x| x.unwrap()).collect();
        // one row per algorithm and table particle count: 3 algorithms x [5, 10],
        // and the two floors without particles (EKF-SLAM, smoother)
        assert_eq!(rows.len(), 8, "{f}");
        assert!(
            rows.iter().all(|row| row.len() == h.len()),
            "{f}: ragged rows"
        );
    }
    let report = read(&full.join("REPORT.md"));
    let verdict = &report[report.find("## Verdict").expect("the report has a verdict")..];
    assert!(
        verdict.contains("| Smoother |") && verdict.contains("| EKF-SLAM |"),
        "the floors are in the verdict:\n{verdict}"
    );
    assert!(
        verdict.contains("SE"),
        "the paper's rows against the floors"
    );
    let t2 = read(&full.join("table2.csv"));
    assert!(
        t2.starts_with(
            "algorithm,particles,runs,mean_m,std_m,ci95_low_m,ci95_high_m,paper_m,ratio"
        )
    );
    for f in FIGURES {
        let s = read(&full.join(f));
        assert!(s.trim_start().starts_with("<svg"), "{f}");
        assert!(s.contains("<text"), "{f} has no text");
    }
    let lines: Vec<String> = read(&full.join("runs.jsonl"))
        .lines()
        .map(String::from)
        .collect();
    assert_eq!(lines.len(), jobs.len());
    for l in &lines {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        let obj = v.as_object().expect("one JSON object per line");
        for k in [
            "algorithm",
            "particles",
            "run",
            "data_seed",
            "filter_seed",
            "robot_rmse",
            "landmark_rmse",
            "wall_time_s",
        ] {
            assert!(obj.contains_key(k), "missing {k}");
        }
    }
    // common random numbers: run k has one data seed across algorithms and particle counts
    let recs = records(&full);
    for a in &recs {
        for b in &recs {
            assert_eq!(a.run == b.run, a.data_seed == b.data_seed);
        }
    }
    // the figure runs only: 3 algorithms x 10 particles x run 0
    let series = read(&full.join("series.jsonl"));
    assert_eq!(series.lines().count(), 3);
    let report = read(&full.join("REPORT.md"));
    for f in FIGURES {
        assert!(report.contains(&format!("({f})")), "REPORT links {f}");
    }
    assert!(report.contains("Total wall time"));

    // one thread gives the same runs
    let one = tmp("full1");
    run(&quick(&one, 1, None)).unwrap();
    assert_eq!(records(&one), recs, "1 vs 2 threads");
    for f in TABLES.iter().chain(&FIGURES).chain(&["series.jsonl"]) {
        assert_eq!(
            read(&one.join(f)),
            read(&full.join(f)),
            "{f}: 1 vs 2 threads"
        );
    }

    // shards 1/2 and 2/2, merged
    let (s1, s2, merged) = (tmp("shard1"), tmp("shard2"), tmp("merged"));
    run(&quick(&s1, 1, Some(Shard { k: 1, n: 2 }))).unwrap();
    run(&quick(&s2, 2, Some(Shard { k: 2, n: 2 }))).unwrap();
    assert!(s1.join("shard.json").is_file() && !s1.join("REPORT.md").exists());
    assert!(records(&s1).len() + records(&s2).len() == jobs.len() && !records(&s1).is_empty());
    let n = paper_repro::merge::merge(&[s2.clone(), s1.clone()], &merged).unwrap();
    assert_eq!(n, jobs.len());
    assert_eq!(records(&merged), recs, "merged runs.jsonl");
    assert_eq!(
        strip_timing(&read(&merged.join("runs.jsonl"))),
        strip_timing(&read(&full.join("runs.jsonl")))
    );
    for f in TABLES.iter().chain(&FIGURES).chain(&["series.jsonl"]) {
        assert_eq!(
            read(&merged.join(f)),
            read(&full.join(f)),
            "{f}: merged vs unsharded"
        );
    }
    assert_eq!(report_body(&merged), report_body(&full));

    // a missing shard is an error that names it
    let e = paper_repro::merge::merge(std::slice::from_ref(&s1), &tmp("merged_bad")).unwrap_err();
    assert!(e.to_string().contains("missing shards: 2/2"), "{e}");
}

#[test]
fn same_seed_same_runs_other_seed_other_runs() {
    let a = tmp("seed_a");
    let b = tmp("seed_b");
    let mut o = quick(&a, 2, None);
    o.overrides.runs = Some(1);
    run(&o).unwrap();
    o.out = b.clone();
    o.overrides.seed = Some(99);
    run(&o).unwrap();
    let (ra, rb) = (records(&a), records(&b));
    assert_eq!(ra.len(), rb.len());
    assert!(
        ra.iter().all(|r| r.run == 0),
        "--runs 1 caps table and sweep runs"
    );
    assert!(
        ra.iter()
            .zip(&rb)
            .all(|(x, y)| x.data_seed != y.data_seed && x.robot_rmse != y.robot_rmse)
    );
}

/// The quick config with `from` replaced by `to`, written to a file.
fn variant(name: &str, from: &str, to: &str) -> PathBuf {
    let text = paper_repro::config::BUILTIN
        .iter()
        .find(|(n, _)| *n == "quick")
        .unwrap()
        .1;
    assert!(text.contains(from), "quick.toml has no `{from}`");
    let dir = tmp(&format!("bad_{name}"));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("config.toml");
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    p
}

#[test]
fn bad_configs_fail_before_any_run_naming_the_field() {
    let cases: [(&str, &str, &str, &str); 12] = [
        ("runs0", "runs = 2", "runs = 0", "`runs`"),
        (
            "particles0",
            "particles = [5, 10]",
            "particles = [5, 0]",
            "`particles[1]`",
        ),
        (
            "opt_type",
            "preset = \"de-fastslam\"",
            "type = \"simulated-annealing\"",
            "algorithms[1].optimizer.type",
        ),
        (
            "opt_preset",
            "preset = \"de-fastslam\"",
            "preset = \"de-fastslam3\"",
            "algorithms[1].optimizer.preset",
        ),
        (
            "opt_field",
            "g_max = 4",
            "g_maks = 4",
            "algorithms[1].optimizer.g_maks",
        ),
        (
            "opt_value",
            "g_max = 4",
            "g_max = 0",
            "algorithms[1].optimizer.g_max",
        ),
        (
            "sim_preset",
            "preset = \"paper\"",
            "preset = \"papr\"",
            "sim.preset",
        ),
        ("sim_field", "speed = 4.0", "sped = 4.0", "sped"),
        ("sim_value", "speed = 4.0", "speed = -1.0", "sim.speed"),
        (
            "filter",
            "name = \"DE-FastSLAM\"",
            "name = \"DE-FastSLAM\"\nfilter = \"fastslam3\"",
            "algorithms[1].filter",
        ),
        (
            "slam",
            "[figures]",
            "[slam]\ness_threshold = 2.0\n[figures]",
            "ess_threshold",
        ),
        (
            "map",
            "seed = 7",
            "seed = 7\nmap = \"/no/such/map.mat\"",
            "`map`",
        ),
    ];
    for (name, from, to, field) in cases {
        let cfg = variant(name, from, to);
        let out = cfg.parent().unwrap().join("out");
        let opts = RunOptions {
            config: ConfigSource::File(cfg),
            ..quick(&out, 1, None)
        };
        let e = run(&opts).expect_err(name).to_string();
        assert!(e.contains(field), "{name}: `{e}` does not name {field}");
        assert!(!out.exists(), "{name}: output written before the error");
    }
}

#[test]
fn cli_runs_and_rejects_bad_input() {
    let exe = env!("CARGO_BIN_EXE_paper-repro");
    let out = tmp("cli");
    let st = std::process::Command::new(exe)
        .args([
            "--config",
            "quick",
            "--runs",
            "1",
            "--quiet",
            "--threads",
            "2",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert!(out.join("REPORT.md").is_file());
    for (args, needle) in [
        (vec!["--shard", "3/2"], "--shard"),
        (vec!["--threads", "0"], "--threads"),
        (vec!["--config", "/no/such.toml"], "/no/such.toml"),
        (vec!["--map", "/no/such/map.mat"], "--map"),
    ] {
        let config = if args[0] == "--config" {
            vec![]
        } else {
            vec!["--config", "quick"]
        };
        let st = std::process::Command::new(exe)
            .args(config)
            .arg("--quiet")
            .args(&args)
            .arg("--out")
            .arg(tmp("cli_bad"))
            .output()
            .unwrap();
        assert_eq!(st.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&st.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    let st = std::process::Command::new(exe)
        .args(["merge", "--out"])
        .arg(tmp("cli_merge"))
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&st.stderr).contains("--shard K/N"));
}

#[test]
fn paper_map_from_shared_data() {
    let map = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/data/example_webmap.mat"
    );
    if !Path::new(map).is_file() {
        eprintln!("skipping: {map} not present");
        return;
    }
    let out = tmp("webmap");
    let mut o = quick(&out, 2, None);
    o.overrides = Overrides {
        runs: Some(1),
        seed: None,
        map: Some(map.to_string()),
        data: None,
    };
    run(&o).unwrap();
    let info: paper_repro::record::RunInfo =
        paper_repro::record::read_json(&out.join("run.json")).unwrap();
    assert_eq!(
        (info.map.landmarks.len(), info.map.waypoints.len()),
        (35, 17)
    );
    assert!(read(&out.join("REPORT.md")).contains("example_webmap.mat"));
}
