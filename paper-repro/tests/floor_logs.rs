//! The logs behind the floors: paper-repro's run `k` filters exactly the log
//! `simulate(map, preset, jobs::data_seed(S, k))`, and (ignored, expensive)
//! the floors over many logs of two seed families — paper-repro's derived
//! data seeds and the plain seeds 0, 1, 2, … that `tests/smoother_floor.rs`
//! uses — to tell whether their means differ beyond sampling.

mod common;

use common::{file_options, tmp};
use metapf::slam::config::{Algorithm, SlamConfig};
use metapf::slam::maps::map::Map;
use metapf::slam::run::run;
use metapf::slam::simulation::sim::{SimConfig, simulate};
use paper_repro::jobs::data_seed;
use paper_repro::record::{RunRecord, read_jsonl};
use paper_repro::run as run_experiment;
use std::path::PathBuf;

const FLOORS: &str = r#"
name = "floor-logs"
seed = 7
runs = 3
particles = [1]
map = "builtin"
[sim]
preset = "paper"
[slam]
association = "known"
[[algorithms]]
name = "EKF-SLAM"
filter = "ekf-slam"
[[algorithms]]
name = "Smoother"
filter = "smoother"
[[algorithms]]
name = "Causal smoother"
filter = "causal-smoother"
runs = 1
slam = { causal_every = 40 }
"#;

#[test]
fn each_run_filters_the_log_simulate_gives_for_its_data_seed() {
    let dir = tmp("floor-logs", "runs");
    let cfg = dir.join("floor-logs.toml");
    std::fs::write(&cfg, FLOORS).unwrap();
    let out = dir.join("out");
    run_experiment(&file_options(cfg, &out, None)).unwrap();
    let report = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    for (floor, kind) in [
        ("Causal smoother", "filtering floor"),
        ("Smoother", "hindsight floor"),
        ("EKF-SLAM", "reference filter"),
    ] {
        assert!(
            report.contains(&format!("| {floor} | {kind} |")),
            "{floor} named {kind}:\n{report}"
        );
    }
    let records: Vec<RunRecord> = read_jsonl(&out.join("runs.jsonl")).unwrap();
    assert_eq!(records.len(), 7);
    for r in &records {
        assert_eq!(
            r.data_seed,
            data_seed(7, r.run),
            "{} run {}",
            r.algorithm,
            r.run
        );
        let log = simulate(&Map::builtin(), &SimConfig::paper(), r.data_seed).unwrap();
        let (alg, cfg) = match r.algorithm.as_str() {
            "EKF-SLAM" => (Algorithm::EkfSlam, SlamConfig::default()),
            "Smoother" => (Algorithm::Smoother, SlamConfig::default()),
            _ => (
                Algorithm::CausalSmoother,
                SlamConfig {
                    causal_every: 40,
                    ..SlamConfig::default()
                },
            ),
        };
        let again = run(&alg, &log, &cfg).unwrap();
        // the same log and estimator: the same error to the bit
        assert_eq!(
            again.robot_rmse.to_bits(),
            r.robot_rmse.to_bits(),
            "{} run {}: {} vs {}",
            r.algorithm,
            r.run,
            again.robot_rmse,
            r.robot_rmse
        );
    }
}

fn paper_map() -> Option<Map> {
    let p = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/data/example_webmap.mat"
    ));
    if !p.exists() {
        eprintln!("skipped: {} not found", p.display());
        return None;
    }
    Some(Map::from_mat(&p).expect("the paper's map reads"))
}

/// `f(k)` for `k = 0..n` on two threads, in order of `k`.
fn on_two_threads<T: Send>(n: u64, f: impl Fn(u64) -> T + Sync) -> Vec<T> {
    std::thread::scope(|s| {
        let f = &f;
        let workers: Vec<_> = (0..2u64)
            .map(|w| s.spawn(move || (w..n).step_by(2).map(|k| (k, f(k))).collect::<Vec<_>>()))
            .collect();
        let mut all: Vec<_> = workers
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect();
        all.sort_by_key(|x| x.0);
        all.into_iter().map(|x| x.1).collect()
    })
}

/// The data seed of log `k` in a seed family.
type SeedOf = fn(u64) -> u64;

/// Mean, SD and SE of `x`.
fn describe(x: &[f64]) -> (f64, f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let sd = (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    (m, sd, sd / n.sqrt())
}

/// The floors over `FLOOR_LOGS` logs (default 200) of each seed family on
/// the paper's map, one loop: per family the smoother's and EKF-SLAM's mean
/// robot RMSE with SD and SE, the first 30 logs apart, and the difference of
/// the family means in combined SEs. Prints; asserts only that every log
/// was solved. `cargo test --release -p paper-repro --test floor_logs --
/// --ignored --nocapture`.
#[test]
#[ignore]
fn floors_over_many_logs_of_both_seed_families() {
    let Some(map) = paper_map() else { return };
    let n: u64 = std::env::var("FLOOR_LOGS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200);
    let sim = SimConfig::paper();
    let cfg = SlamConfig::default();
    let families: [(&str, SeedOf); 2] = [
        ("plain seeds 0, 1, …", |k| k),
        ("paper-repro data seeds (S = 1)", |k| {
            data_seed(1, k as usize)
        }),
    ];
    let mut means = Vec::new();
    for (name, seed) in &families {
        let per_log = on_two_threads(n, |k| {
            let log = simulate(&map, &sim, seed(k)).unwrap();
            let sm = run(&Algorithm::Smoother, &log, &cfg).unwrap();
            let ekf = run(&Algorithm::EkfSlam, &log, &cfg).unwrap();
            (sm.robot_rmse, ekf.robot_rmse)
        });
        assert_eq!(per_log.len() as u64, n);
        let sm: Vec<f64> = per_log.iter().map(|x| x.0).collect();
        let ekf: Vec<f64> = per_log.iter().map(|x| x.1).collect();
        let (a, b) = (describe(&sm), describe(&ekf));
        let m = sm.len().min(30);
        let (a30, b30) = (describe(&sm[..m]), describe(&ekf[..m]));
        let mut sorted = sm.clone();
        sorted.sort_by(f64::total_cmp);
        let q = |p: f64| sorted[((p * (n - 1) as f64).round()) as usize];
        println!(
            "{name}, {n} logs: smoother {:.4} m (sd {:.4}, se {:.4}; median {:.4}, 90 % {:.4}, \
             max {:.4}), EKF-SLAM {:.4} m (sd {:.4}, se {:.4}); first {m} logs: smoother {:.4} \
             (se {:.4}), EKF-SLAM {:.4} (se {:.4})",
            a.0,
            a.1,
            a.2,
            q(0.5),
            q(0.9),
            sorted[sorted.len() - 1],
            b.0,
            b.1,
            b.2,
            a30.0,
            a30.2,
            b30.0,
            b30.2
        );
        means.push((a, b));
    }
    let z = |x: (f64, f64, f64), y: (f64, f64, f64)| (x.0 - y.0) / (x.2 * x.2 + y.2 * y.2).sqrt();
    println!(
        "difference of the family means: smoother {:+.2} combined SE, EKF-SLAM {:+.2} combined SE",
        z(means[0].0, means[1].0),
        z(means[0].1, means[1].1)
    );
}

/// The causal floor (the filtering floor) over the plain seeds 0–29 on the
/// paper's map, `CAUSAL_LOOPS` loops (default 1), beside the hindsight
/// smoother on the same logs: mean, sqrt(mean MSE), percentiles and CPU per
/// log, and the paired difference causal − hindsight (paper-repro's own data
/// seeds are in `--config floors`). Prints; asserts only that every log was
/// solved. `cargo test --release -p paper-repro --test floor_logs causal --
/// --ignored --nocapture`.
#[test]
#[ignore]
fn causal_floor_over_the_plain_seeds() {
    let Some(map) = paper_map() else { return };
    let loops: usize = std::env::var("CAUSAL_LOOPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let sim = SimConfig {
        loops,
        ..SimConfig::paper()
    };
    let cfg = SlamConfig::default();
    let per_log = on_two_threads(30, |k| {
        let log = simulate(&map, &sim, k).unwrap();
        let c = run(&Algorithm::CausalSmoother, &log, &cfg).unwrap();
        let sm = run(&Algorithm::Smoother, &log, &cfg).unwrap();
        (c.robot_rmse, sm.robot_rmse, c.wall_time_s)
    });
    assert_eq!(per_log.len(), 30);
    for (name, i) in [("causal smoother", 0), ("hindsight smoother", 1)] {
        let x: Vec<f64> = per_log.iter().map(|v| [v.0, v.1][i]).collect();
        let (m, sd, se) = describe(&x);
        let rms = (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
        let mut sorted = x.clone();
        sorted.sort_by(f64::total_cmp);
        let q = |p: f64| sorted[((p * (sorted.len() - 1) as f64).round()) as usize];
        println!(
            "{loops} loop(s), seeds 0–29, {name}: mean {m:.4} m (sd {sd:.4}, se {se:.4}), sqrt(mean \
             MSE) {rms:.4}, 10/50/90 % {:.4} / {:.4} / {:.4}, max {:.4}",
            q(0.1),
            q(0.5),
            q(0.9),
            sorted[29]
        );
    }
    let d: Vec<f64> = per_log.iter().map(|v| v.0 - v.1).collect();
    let (m, _, se) = describe(&d);
    let cpu = per_log.iter().map(|v| v.2).sum::<f64>() / 30.0;
    println!("causal − hindsight: {m:+.4} m (paired se {se:.4}); causal {cpu:.2} s per log");
}
