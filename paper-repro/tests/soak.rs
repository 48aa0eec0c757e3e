//! Soak test (ignored: hours of CPU; command in BENCHMARKS.md): 100 seeds ×
//! 10 loops of the paper preset, every filter — FastSLAM 1.0, FastSLAM 2.0,
//! EKF-SLAM, the batch smoother, and FastSLAM 2.0 with each optimiser of the
//! built-in configs (DE and MDE with the paper's settings, PSO, GA and the
//! DE-MC move of `ablation.toml`) — 10 particles, through the whole
//! paper-repro pipeline (journal, staging, manifest). Checks:
//! - no record lost: one per job, manifest verified;
//! - no NaN or infinity in any metric;
//! - no covariance that is not symmetric positive definite: the filters
//!   check it themselves (`metapf::slam::estimators::spd`: every landmark covariance of
//!   every particle, EKF-SLAM's full `P`) every 100 observation epochs and
//!   at the end of each run, and fail the run (a lost record) if one is not;
//! - the NEES is undefined only where the pose covariance is singular: for
//!   EKF-SLAM exactly at the first fix (rank 2 after one control step from
//!   the zero initial covariance); the particle filters' counts are printed.
//!
//! `SOAK_SEEDS` and `SOAK_LOOPS` scale it down (defaults 100 and 10);
//! `SOAK_SKIP` is a comma-separated list of algorithm names to leave out
//! (the smoother's cost grows faster than the path: a 10-loop run takes
//! minutes where a 1-loop run takes a second).

use paper_repro::config::{BUILTIN, ConfigSource};
use paper_repro::record::{Overrides, RunRecord, read_jsonl};
use paper_repro::{RunOptions, manifest, run};
use std::collections::BTreeMap;
use std::path::PathBuf;

fn env_or(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The `[algorithms.optimizer]` table of algorithm `name` in built-in
/// config `config`, verbatim.
fn optimizer_of(config: &str, name: &str) -> String {
    let text = BUILTIN.iter().find(|(n, _)| *n == config).unwrap().1;
    let alg = text
        .split("[[algorithms]]")
        .find(|a| a.contains(&format!("name = \"{name}\"")))
        .unwrap_or_else(|| panic!("{config}: no algorithm {name}"));
    let table = alg
        .split("[algorithms.optimizer]")
        .nth(1)
        .unwrap_or_else(|| panic!("{config}: {name} has no optimiser"));
    format!("[algorithms.optimizer]\n{}", table.trim())
}

#[test]
#[ignore = "hours of CPU; see BENCHMARKS.md"]
fn soak_every_filter_many_seeds_long_runs() {
    let (seeds, loops) = (env_or("SOAK_SEEDS", 100), env_or("SOAK_LOOPS", 10));
    let skip = std::env::var("SOAK_SKIP").unwrap_or_default();
    let skipped = |name: &str| skip.split(',').any(|s| s.trim() == name);
    let mut algorithms = String::new();
    for (name, filter) in [
        ("FastSLAM 1.0", "fastslam1"),
        ("FastSLAM 2.0", "fastslam2"),
        ("EKF-SLAM", "ekf-slam"),
        ("Smoother", "smoother"),
    ] {
        if !skipped(name) {
            algorithms += &format!("[[algorithms]]\nname = \"{name}\"\nfilter = \"{filter}\"\n\n");
        }
    }
    for (config, name) in [
        ("paper", "DE-FastSLAM"),
        ("paper", "MDE-FastSLAM 2.0"),
        ("ablation", "PSO"),
        ("ablation", "GA"),
        ("ablation", "DE-MC move"),
    ] {
        if !skipped(name) {
            algorithms += &format!(
                "[[algorithms]]\nname = \"{name}\"\nfilter = \"fastslam2\"\n{}\n\n",
                optimizer_of(config, name)
            );
        }
    }
    let n_alg = algorithms.matches("[[algorithms]]").count();
    let cfg = format!(
        r#"name = "soak"
runs = {seeds}
particles = [10]
seed = 1
[sim]
preset = "paper"
loops = {loops}
[slam]
ess_threshold = 0.75
resampler = "systematic"
association = "known"
{algorithms}"#
    );
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("soak");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("soak.toml");
    std::fs::write(&path, cfg).unwrap();
    let out = dir.join("out");
    let _ = std::fs::remove_dir_all(&out);
    // `resume`: an interrupted soak continues where it stopped
    let o = run(&RunOptions {
        config: ConfigSource::File(path),
        overrides: Overrides::default(),
        out: out.clone(),
        threads: None,
        shard: None,
        quiet: false,
        resume: true,
    })
    .unwrap();
    manifest::verify(&out).unwrap();
    let recs: Vec<RunRecord> = read_jsonl(&out.join("runs.jsonl")).unwrap();
    assert_eq!(recs.len(), n_alg * seeds, "a record per job");
    assert_eq!(o.jobs_run + o.jobs_resumed, recs.len());
    let mut undefined = BTreeMap::<&str, (usize, usize)>::new();
    for r in &recs {
        let what = format!("{} run {}", r.algorithm, r.run);
        assert!(
            r.robot_rmse.is_finite(),
            "{what}: robot RMSE {}",
            r.robot_rmse
        );
        assert!(
            r.landmark_rmse.is_finite(),
            "{what}: landmark RMSE {}",
            r.landmark_rmse
        );
        for (k, v) in [
            ("nees_mean", r.nees_mean),
            ("nees_median", r.nees_median),
            ("ess_mean", r.ess_mean),
            ("pose_spread_mean", r.pose_spread_mean),
            ("common_ancestor_share", r.common_ancestor_share),
        ] {
            assert!(v.is_none_or(f64::is_finite), "{what}: {k} = {v:?}");
        }
        if r.algorithm == "EKF-SLAM" {
            assert_eq!(
                r.nees_undefined, 1,
                "{what}: NEES undefined beyond the first fix"
            );
        }
        let u = undefined.entry(&r.algorithm).or_default();
        u.0 += r.nees_undefined;
        u.1 = u.1.max(r.nees_undefined);
    }
    eprintln!(
        "soak: fixes with an undefined NEES (singular pose covariance), per filter (total, most in one run): {undefined:?}"
    );
    eprintln!(
        "soak: {} runs ({seeds} seeds x {loops} loops x {n_alg} filters), all finite, none lost, every covariance check passed",
        recs.len()
    );
}
