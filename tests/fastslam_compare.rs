//! Properties of FastSLAM on the paper's scenario that need several runs:
//! FastSLAM 2.0's proposal against FastSLAM 1.0's, unknown data association
//! and its tentative-landmark pruning.

mod slam_common;

use metapf::rng::{purpose, stream};
use metapf::slam::association::Association;
use metapf::slam::config::{Algorithm, SlamConfig};
use metapf::slam::log::{Event, Measurement, SlamLog};
use metapf::slam::maps::map::Map;
use metapf::slam::run::run;
use metapf::slam::simulation::sim::{SimConfig, simulate};
use rand::RngExt;
use slam_common::{cfg, truncated};
use std::collections::BTreeSet;

/// The paper preset with poor odometry next to the sensor: σV = 1 m/s,
/// σG = 10°, scans every 0.4 s.
fn poor_odometry() -> SimConfig {
    SimConfig {
        sigma_v: 1.0,
        sigma_g_deg: 10.0,
        observe_every: 8,
        ..SimConfig::paper()
    }
}

/// FastSLAM 2.0 samples from the observation-refined Gaussian, so its
/// importance weights vary less than FastSLAM 1.0's (whose poses come from
/// the motion model): it resamples less often and keeps a higher ESS.
/// Checked run by run where the motion noise is large enough for the
/// proposal to matter (on the paper preset the two differ by ~10 %).
#[test]
fn fastslam2_resamples_less_than_fastslam1() {
    for seed in 0..3 {
        let log = truncated(&poor_odometry(), seed, 900);
        let two = run(&Algorithm::FastSlam2, &log, &cfg(10, seed)).unwrap();
        let one = run(&Algorithm::FastSlam1, &log, &cfg(10, seed)).unwrap();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        println!(
            "seed {seed}: resamples {} vs {}, mean ESS {:.2} vs {:.2}",
            two.resamples,
            one.resamples,
            mean(&two.ess_before_resample),
            mean(&one.ess_before_resample)
        );
        assert!(
            two.resamples < one.resamples,
            "seed {seed}: {} vs {}",
            two.resamples,
            one.resamples
        );
        assert!(
            mean(&two.ess_before_resample) > mean(&one.ess_before_resample),
            "seed {seed}"
        );
    }
}

/// Per pose component, the mean over observation epochs (that re-observe a
/// landmark) and particles of `sqrt(Pv_refined,ii / Pv_predicted,ii)`: how
/// much FastSLAM 2.0's observation-refined proposal narrows the predicted
/// pose Gaussian (1 = the proposal is the motion prior).
fn proposal_narrowing(sim: &SimConfig, seed: u64, events: usize) -> [f64; 3] {
    use metapf::slam::association::{Associated, associate_known};
    use metapf::slam::config::Algorithm;
    use metapf::slam::estimators::fastslam::{FastSlam, fs2};
    use metapf::slam::maps::store::TreeStore;
    let log = truncated(sim, seed, events);
    let mut f = FastSlam::<TreeStore>::new(Algorithm::FastSlam2, &log, &cfg(10, seed)).unwrap();
    let mut assoc = Associated::default();
    let (mut sum, mut n) = ([0.0; 3], 0.0);
    for e in &log.events {
        if let Event::Observe { z } = e {
            for p in f.particles().states() {
                associate_known(z, &p.map, &mut assoc).unwrap();
                if assoc.matched.is_empty() {
                    continue;
                }
                let mut lms = Vec::new();
                assert!(p.matched_landmarks(&assoc.matched, &mut lms));
                let (_, refined) =
                    fs2::refine((p.pose, p.pv), z, &assoc.matched, &lms, &log.r).unwrap();
                for (i, s) in sum.iter_mut().enumerate() {
                    *s += (refined[(i, i)] / p.pv[(i, i)]).sqrt();
                }
                n += 1.0;
            }
        }
        f.process(e).unwrap();
    }
    assert!(n > 0.0);
    sum.map(|s| s / n)
}

/// Why FastSLAM 2.0 does not beat FastSLAM 1.0 on the paper preset: its
/// odometry is accurate next to its sensor. Over one 0.2 s scan interval the
/// predicted pose spread is ~7 mm and ~0.03° (σV = 0.1 m/s, σG = 1° at 20 Hz)
/// against σr = 0.1 m and σb = 1° for the one or two landmarks in view, so
/// the refined proposal (eqs. 6–7) is the motion prior to within a few per
/// cent and the two filters draw from nearly the same distribution: both
/// collapse onto one trajectory hypothesis (particle spread ~5 cm against a
/// ~1.7 m error), whose drift decides the RMSE. Measured with 10 particles
/// over data seeds 0..40 and 16 filter seeds each, mean robot RMSE FastSLAM
/// 2.0 1.78 m, 1.0 1.83 m (paired difference −0.05 ± 0.05 m): a tie, so no
/// test here claims either wins on this preset. With poor odometry the
/// proposal does narrow the prior.
#[test]
fn paper_preset_proposal_is_nearly_the_motion_prior() {
    let paper = proposal_narrowing(&SimConfig::paper(), 0, 2000);
    let poor = proposal_narrowing(&poor_odometry(), 0, 2000);
    println!(
        "sqrt(refined / predicted) per pose component: paper {paper:?}, poor odometry {poor:?}"
    );
    assert!(paper.iter().all(|&r| r > 0.98 && r <= 1.0), "{paper:?}");
    assert!(poor[0] < 0.8 && poor[1] < 0.8, "{poor:?}");
}

/// Distinct landmarks measured in the log: the landmarks the sensor model
/// (range and forward half-plane) let the vehicle see along its true path.
fn landmarks_in_view(log: &SlamLog) -> usize {
    let ids: BTreeSet<usize> = log
        .events
        .iter()
        .flat_map(|e| match e {
            Event::Observe { z } => z.iter().filter_map(|m| m.id).collect(),
            Event::Control { .. } => Vec::new(),
        })
        .collect();
    ids.len()
}

#[test]
fn unknown_association_finds_the_landmarks_in_view() {
    for (seed, events) in [(1, 2000)] {
        let log = truncated(&SimConfig::paper(), seed, events);
        let expect = landmarks_in_view(&log);
        assert!(
            (4..35).contains(&expect),
            "the truncated path sees part of the map ({expect})"
        );
        for alg in [Algorithm::FastSlam2, Algorithm::FastSlam1] {
            let c = SlamConfig {
                association: Association::unknown(),
                ..cfg(5, seed)
            };
            let r = run(&alg, &log, &c).unwrap();
            println!(
                "seed {seed} {alg:?}: {} landmarks, {expect} in view",
                r.map_size
            );
            assert!(
                r.map_size.abs_diff(expect) <= 1,
                "{alg:?} seed {seed}: {} vs {expect}",
                r.map_size
            );
            // every estimate is near a true landmark
            assert!(
                r.landmark_pe.iter().all(|p| p[2] < 3.0),
                "{:?}",
                r.landmark_pe
            );
        }
    }
}

/// Adds one spurious measurement (uniform range 2–30 m, bearing ±90°) to
/// every scan, from a stream of its own.
fn with_clutter(log: &mut SlamLog, seed: u64) {
    for (k, e) in log.events.iter_mut().enumerate() {
        if let Event::Observe { z } = e {
            let mut rng = stream(seed, &[purpose::DATA, 99, k as u64]);
            let range = rng.random_range(2.0..30.0);
            let bearing = rng.random_range(-1.5..1.5);
            z.push(Measurement {
                range,
                bearing,
                id: None,
            });
        }
    }
}

#[test]
fn pruning_keeps_clutter_out_of_the_map() {
    let mut log = truncated(&SimConfig::paper(), 3, 1500);
    let expect = landmarks_in_view(&log);
    with_clutter(&mut log, 3);
    let epochs = log.observation_epochs();
    let pruned = run(
        &Algorithm::FastSlam2,
        &log,
        &SlamConfig {
            association: Association::unknown(),
            ..cfg(5, 1)
        },
    )
    .unwrap();
    let Association::Unknown {
        gate,
        new_landmark,
        prune_after,
        ..
    } = Association::unknown()
    else {
        unreachable!()
    };
    let keep_all = Association::Unknown {
        gate,
        new_landmark,
        min_observations: 1,
        prune_after,
        max_misses: 0,
        sensor_range: None,
    };
    let unpruned = run(
        &Algorithm::FastSlam2,
        &log,
        &SlamConfig {
            association: keep_all,
            ..cfg(5, 1)
        },
    )
    .unwrap();
    println!(
        "{expect} in view, {epochs} epochs: pruned {} unpruned {}",
        pruned.map_size, unpruned.map_size
    );
    // Without pruning nearly every clutter point becomes a landmark.
    assert!(unpruned.map_size > expect + epochs / 2);
    // With it, about the clutter of the last `prune_after` = 10 epochs remains
    // (still tentative), plus the odd clutter point confirmed by chance.
    assert!(
        pruned.map_size <= expect + 10 + 3,
        "{} vs {expect}",
        pruned.map_size
    );
    assert!(pruned.map_size + 2 >= expect);
}

/// When the odometry is poor next to the sensor (σV = 1 m/s, σG = 10°,
/// scans every 0.4 s), FastSLAM 1.0's motion-model samples mostly miss the
/// likelihood and its particle set degenerates at nearly every scan;
/// FastSLAM 2.0's proposal puts its samples where the observations are.
/// (On the paper preset itself, whose odometry is accurate, the two tie:
/// see `paper_preset_proposal_is_nearly_the_motion_prior`.) Slow in a debug
/// build:
/// `cargo test --release --test fastslam_compare -- --ignored`.
#[test]
#[ignore = "twenty full loops per filter; run with --release -- --ignored"]
fn fastslam2_is_more_accurate_than_fastslam1_with_poor_odometry() {
    let sim = poor_odometry();
    let (mut two, mut one) = (0.0, 0.0);
    let n = 20;
    for seed in 0..n {
        let log = simulate(&Map::builtin(), &sim, seed).unwrap();
        let a = run(&Algorithm::FastSlam2, &log, &cfg(10, seed)).unwrap();
        let b = run(&Algorithm::FastSlam1, &log, &cfg(10, seed)).unwrap();
        println!(
            "seed {seed}: FastSLAM 2.0 {:.3} m, 1.0 {:.3} m",
            a.robot_rmse, b.robot_rmse
        );
        two += a.robot_rmse / n as f64;
        one += b.robot_rmse / n as f64;
    }
    println!("mean robot RMSE: FastSLAM 2.0 {two:.3} m, 1.0 {one:.3} m");
    assert!(two < one);
}

/// The numerical-health check of `tests/fastslam.rs` on full loops: 30
/// seeds, both filters, every landmark covariance positive definite at every
/// scan, every pose and weight finite.
#[test]
#[ignore = "sixty full loops; run with --release -- --ignored"]
fn full_loops_stay_finite_and_positive_definite() {
    use metapf::slam::config::Algorithm;
    use metapf::slam::estimators::fastslam::FastSlam;
    use metapf::slam::estimators::fastslam::feature::is_pd2;
    use metapf::slam::maps::store::{LandmarkStore, TreeStore};
    for seed in 0..30 {
        let log = simulate(&Map::builtin(), &SimConfig::paper(), 200 + seed).unwrap();
        for v in [Algorithm::FastSlam1, Algorithm::FastSlam2] {
            let mut f = FastSlam::<TreeStore>::new(v, &log, &cfg(10, seed)).unwrap();
            for e in &log.events {
                f.process(e).unwrap();
                if matches!(e, Event::Observe { .. }) {
                    for p in f.particles().states() {
                        assert!(p.pose.iter().all(|x| x.is_finite()), "seed {seed} {v:?}");
                        p.map.for_each(|k, lm| {
                            assert!(
                                lm.mean.iter().all(|x| x.is_finite()),
                                "seed {seed} {v:?} landmark {k}"
                            );
                            assert!(
                                is_pd2(&lm.cov),
                                "seed {seed} {v:?} landmark {k}: {}",
                                lm.cov
                            );
                        });
                    }
                    assert!(f.particles().log_weights().iter().all(|w| w.is_finite()));
                }
            }
        }
    }
}
