//! The hindsight floor on the paper's own map: the batch smoother on the
//! logs `simulate(map, &SimConfig::paper(), seed)`, seeds 0–29, one loop.
//!
//! Expensive (≈ 30 smoother solves): `#[ignore]`d; run with
//! `cargo test --release --test smoother_floor -- --ignored --nocapture`.
//! Reads `../shared/data/example_webmap.mat` and returns early with a
//! message when it is absent; prints the per-seed robot RMSE.

use metapf::slam::config::{Algorithm, SlamConfig};
use metapf::slam::estimators::smoother::{SolverOptions, smooth};
use metapf::slam::maps::map::Map;
use metapf::slam::run::run;
use metapf::slam::simulation::sim::{SimConfig, simulate};
use std::path::PathBuf;

fn paper_map() -> Option<Map> {
    let p = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/example_webmap.mat"
    ));
    if !p.exists() {
        eprintln!("skipped: {} not found", p.display());
        return None;
    }
    Some(Map::from_mat(&p).expect("the paper's map reads"))
}

/// Per seed the smoother's χ² at the optimum is ≈ χ²(dof); summed over 30
/// independent seeds it is ≈ χ²(Σ dof), so `Σχ² / Σdof` lies within
/// `4 √(2 / Σdof)` of 1 (4 standard deviations). One loop and two loops.
#[test]
#[ignore]
fn smoother_on_the_paper_map_seeds_0_to_29() {
    let Some(map) = paper_map() else { return };
    for loops in [1, 2] {
        floor(
            &map,
            &SimConfig {
                loops,
                ..SimConfig::paper()
            },
        );
    }
}

fn floor(map: &Map, sim: &SimConfig) {
    println!("--- {} loop(s)", sim.loops);
    let cfg = SlamConfig::default();
    let (mut chi2, mut dof) = (0.0, 0.0);
    let mut rmse = Vec::new();
    for seed in 0..30 {
        let log = simulate(map, sim, seed).unwrap();
        let s = smooth(&log, &SolverOptions::default()).unwrap();
        chi2 += s.solution.chi2;
        dof += s.solution.dof as f64;
        let r = run(&Algorithm::Smoother, &log, &cfg).unwrap();
        let ekf = run(&Algorithm::EkfSlam, &log, &cfg).unwrap();
        println!(
            "seed {seed:2}: smoother robot RMSE {:.4} m, landmark RMSE {:.4} m, χ²/dof {:.4}, \
             {} iterations, {:.2} s; EKF-SLAM robot RMSE {:.4} m",
            r.robot_rmse,
            r.landmark_rmse,
            s.solution.chi2 / s.solution.dof as f64,
            s.solution.iterations,
            r.wall_time_s,
            ekf.robot_rmse
        );
        rmse.push((r.robot_rmse, ekf.robot_rmse));
    }
    let n = rmse.len() as f64;
    let mean = rmse.iter().map(|r| r.0).sum::<f64>() / n;
    let sd = (rmse.iter().map(|r| (r.0 - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let ms = (rmse.iter().map(|r| r.0 * r.0).sum::<f64>() / n).sqrt();
    let ekf = rmse.iter().map(|r| r.1).sum::<f64>() / n;
    println!(
        "smoother: mean robot RMSE {mean:.4} m (sd {sd:.4}, se {:.4}), sqrt(mean MSE) {ms:.4} m; \
         EKF-SLAM mean {ekf:.4} m; Σχ²/Σdof = {:.4} (dof {dof})",
        sd / n.sqrt(),
        chi2 / dof
    );
    assert!(
        (chi2 / dof - 1.0).abs() < 4.0 * (2.0 / dof).sqrt(),
        "Σχ²/Σdof = {}",
        chi2 / dof
    );
}
