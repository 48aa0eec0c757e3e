//! Sanity against the reference (Bailey & Nieto's MATLAB FastSLAM 2.0 under
//! Octave, paper preset, the ORIGINAL `example_webmap.mat`, one loop).
//! The reference's robot RMSE over 6 seeds: 0.8–3.5 m at 10 particles
//! (mean 2.1), 1.0–6.4 m at 30 (mean 3.0), 1.1–5.7 m at 50 (mean 2.6), with
//! the landmark RMSE within a few per cent of the robot's.
//!
//! Ours over 30 seeds must land in that range and never produce a NaN:
//! `cargo test --release --test fastslam_reference -- --ignored --nocapture`
//! prints per-seed figures and the summary. Needs the shared data
//! (`../shared/data`); returns early with a message when it is absent.

use metapf::slam::config::{Algorithm, SlamConfig};
use metapf::slam::maps::map::Map;
use metapf::slam::run::run;
use metapf::slam::simulation::sim::{SimConfig, simulate};
use std::path::Path;

const MAT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/data/example_webmap.mat"
);

fn stats(v: &[f64]) -> (f64, f64, f64, f64, f64) {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len() as f64;
    let mean = s.iter().sum::<f64>() / n;
    let sd = (s.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let median = if s.len() % 2 == 1 {
        s[s.len() / 2]
    } else {
        0.5 * (s[s.len() / 2 - 1] + s[s.len() / 2])
    };
    (mean, median, sd, s[0], s[s.len() - 1])
}

#[test]
#[ignore = "90 full loops; run with --release -- --ignored --nocapture"]
fn fastslam2_matches_the_matlab_reference_on_the_original_map() {
    if !Path::new(MAT).exists() {
        println!("skipped: {MAT} not found");
        return;
    }
    let map = Map::from_mat(Path::new(MAT)).unwrap();
    // (particles, the reference's min, max over its seeds)
    for (m, lo, hi) in [(10, 0.8, 3.5), (30, 1.0, 6.4), (50, 1.1, 5.7)] {
        let (mut robot, mut lm, mut fs1) = (Vec::new(), Vec::new(), Vec::new());
        for seed in 0..30 {
            let log = simulate(&map, &SimConfig::paper(), seed).unwrap();
            let cfg = SlamConfig {
                particles: m,
                seed,
                ..SlamConfig::default()
            };
            let r = run(&Algorithm::FastSlam2, &log, &cfg).unwrap();
            assert!(
                r.robot_rmse.is_finite() && r.landmark_rmse.is_finite(),
                "M = {m} seed {seed}"
            );
            assert!(r.path.iter().all(|p| p.iter().all(|v| v.is_finite())));
            println!(
                "M = {m:2} seed {seed:2}: robot {:.3} m, landmarks {:.3} m, resamples {}, {:.3} s",
                r.robot_rmse, r.landmark_rmse, r.resamples, r.wall_time_s
            );
            robot.push(r.robot_rmse);
            lm.push(r.landmark_rmse);
            fs1.push(run(&Algorithm::FastSlam1, &log, &cfg).unwrap().robot_rmse);
        }
        let (mean, median, sd, min, max) = stats(&robot);
        let (lmean, ..) = stats(&lm);
        let (f1, ..) = stats(&fs1);
        println!(
            "M = {m}: robot RMSE mean {mean:.3} median {median:.3} sd {sd:.3} range {min:.3}–{max:.3} m; \
             landmark RMSE mean {lmean:.3} m; (FastSLAM 1.0 mean {f1:.3} m); reference {lo}–{hi} m"
        );
        // The mean lies inside the reference's range; the landmark error
        // follows the robot's (the map drifts with the trajectory).
        assert!(mean > lo && mean < hi, "M = {m}: mean {mean}");
        assert!(
            (lmean / mean - 1.0).abs() < 0.1,
            "M = {m}: landmark {lmean} vs robot {mean}"
        );
    }
}
