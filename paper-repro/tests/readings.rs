//! `configs/readings.toml` end to end with `--runs 2`, on 6 particles (the particle-set MDE needs NP >= 6) and a
//! faster course (speed 4 m/s) so that it stays cheap: every reading's rows
//! are written, run k of every row filters the same log (common random
//! numbers), and each reading changes its rows.

mod common;

use paper_repro::record::RunRecord;
use paper_repro::run;
use std::collections::BTreeMap;
use std::path::PathBuf;

#[test]
fn readings_config_runs_end_to_end() {
    let recs = readings_records();
    let mut by: BTreeMap<&str, Vec<&RunRecord>> = BTreeMap::new();
    for r in recs {
        by.entry(r.algorithm.as_str()).or_default().push(r);
    }
    // 3 default rows + 2 per optimiser reading (order, weight, Sf, Sf + prior,
    // three boxes, scope) + 3 per filter reading (resampling, estimate)
    assert_eq!(by.len(), 3 + 2 * 8 + 3 * 2, "{:?}", by.keys());
    assert!(by.values().all(|v| v.len() == 2));
    for (name, v) in &by {
        for r in v {
            assert_eq!(r.particles, 6);
            assert!(r.robot_rmse.is_finite(), "{name}");
        }
    }
    // common random numbers: run k has one data seed across all rows
    for k in 0..2 {
        let seeds: std::collections::BTreeSet<u64> = recs
            .iter()
            .filter(|r| r.run == k)
            .map(|r| r.data_seed)
            .collect();
        assert_eq!(seeds.len(), 1);
    }
    // every reading changes its rows: no reading row equals its default row
    let rmse = |n: &str| -> Vec<u64> {
        let mut v: Vec<_> = by[n]
            .iter()
            .map(|r| (r.run, r.robot_rmse.to_bits()))
            .collect();
        v.sort();
        v.into_iter().map(|x| x.1).collect()
    };
    for name in by.keys() {
        if let Some((alg, _)) = name.split_once(" | ") {
            assert_ne!(rmse(name), rmse(alg), "{name} equals {alg}");
        }
    }
}

/// The records of the cheap `readings` run, made once for every test here.
fn readings_records() -> &'static [RunRecord] {
    static RECORDS: std::sync::OnceLock<Vec<RunRecord>> = std::sync::OnceLock::new();
    RECORDS.get_or_init(|| run_cheap("readings"))
}

/// Runs built-in config `name` cheaply (6 particles, 4 m/s, 2 runs) in a
/// directory of its own and returns its records.
fn run_cheap(name: &str) -> Vec<RunRecord> {
    let text = paper_repro::config::BUILTIN
        .iter()
        .find(|(n, _)| *n == name)
        .unwrap()
        .1;
    let cheap = text
        .replacen("particles = [10, 30, 50]", "particles = [6]", 1)
        .replacen("preset = \"paper\"", "preset = \"paper\"\nspeed = 4.0", 1);
    assert_ne!(cheap, text);
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("cheap_{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("config.toml");
    std::fs::write(&cfg, cheap).unwrap();
    let out = dir.join("out");
    run(&common::file_options(cfg, &out, Some(2))).unwrap();
    paper_repro::record::read_jsonl::<RunRecord>(&out.join("runs.jsonl")).unwrap()
}

#[test]
fn two_loop_reading_runs_on_longer_data() {
    let two = run_cheap("readings-two-loops");
    // every reading of the one-loop config, on the two-loop scenario
    let names = |rs: &[RunRecord]| {
        rs.iter()
            .map(|r| r.algorithm.clone())
            .collect::<std::collections::BTreeSet<String>>()
    };
    assert_eq!(names(&two), names(readings_records()));
    assert!(names(&two).len() > 20);
    assert_eq!(two.len(), readings_records().len());
    assert!(two.iter().all(|r| r.robot_rmse.is_finite()));
    // Same base seed, same row names: the one-loop config's FastSLAM 2.0 rows
    // filter a prefix of the same course; the second loop must change them.
    let base = paper_repro::config::BUILTIN
        .iter()
        .find(|(n, _)| *n == "readings")
        .unwrap()
        .1;
    assert!(base.contains("seed = 1\n") && !base.contains("loops ="));
    let one_fs2: Vec<_> = readings_records()
        .iter()
        .filter(|r| r.algorithm == "FastSLAM 2.0")
        .collect();
    for r in two.iter().filter(|r| r.algorithm == "FastSLAM 2.0") {
        let o = one_fs2.iter().find(|o| o.run == r.run).unwrap();
        assert_eq!(o.data_seed, r.data_seed);
        assert_ne!(o.robot_rmse.to_bits(), r.robot_rmse.to_bits());
    }
}
