//! FastSLAM 1.0 / 2.0: exactness without noise, copy-on-write maps, store
//! equivalence, landmark initialisation, thread-count independence, the
//! optimiser hook, errors, and numerical health.

#[path = "../examples/common/largemap.rs"]
mod largemap;
mod slam_common;

use approx::assert_abs_diff_eq;
use metapf::optim::{GenomeProblem, OptimReport, Population, StepContext, WeightOptimizer};
use metapf::slam::config::{Algorithm, SlamConfig};
use metapf::slam::estimators::fastslam::FastSlam;
use metapf::slam::estimators::fastslam::feature::{init_landmark, is_pd2, update_landmark};
use metapf::slam::log::{Event, Measurement, SlamLog};
use metapf::slam::maps::store::StoreKind;
use metapf::slam::maps::store::{FlatStore, Landmark, LandmarkStore, TreeStore};
use metapf::slam::run::{RunResult, run};
use metapf::slam::simulation::sim::SimConfig;
use metapf::slam::simulation::vehicle::{Bicycle, Pose};
use metapf::{Error, Result};
use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};
use slam_common::{cfg, truncated, update_switched_off};
use std::sync::Arc;

/// A result with its timing removed (the only field allowed to differ), as
/// JSON: shortest round-trip floats, so equal strings mean bit-identical
/// numbers (and NaN, written `null`, equals NaN).
fn untimed(mut r: RunResult) -> String {
    r.wall_time_s = 0.0;
    serde_json::to_string(&r).unwrap()
}

#[test]
fn noise_free_estimates_equal_the_truth() {
    let sim = SimConfig {
        control_noise: false,
        sensor_noise: false,
        ..SimConfig::paper()
    };
    let mut log = truncated(&sim, 3, 3000);
    // The filter assumes (almost) no noise: Q = 0, a tiny R floor so that the
    // innovation covariances stay invertible.
    log.q = Matrix2::zeros();
    log.r = Matrix2::identity() * 1e-12;
    let truth_map = log.landmarks.clone().unwrap();
    for alg in [Algorithm::FastSlam1, Algorithm::FastSlam2] {
        let r = run(&alg, &log, &cfg(5, 1)).unwrap();
        assert_eq!(r.estimates.len(), log.truth.len());
        for (e, t) in r.estimates.iter().zip(&log.truth) {
            assert!((e.xy() - t.xy).norm() < 1e-9, "{alg:?}: {e} vs {:?}", t.xy);
            assert!((e.z - t.heading.unwrap()).abs() < 1e-9);
        }
        assert!(r.map_size >= 5, "{alg:?} mapped {} landmarks", r.map_size);
        for (k, e) in r.landmark_estimates.iter().enumerate() {
            if let Some(e) = e {
                assert!((e - truth_map[k]).norm() < 1e-9, "{alg:?} landmark {k}");
            }
        }
        assert!(r.robot_rmse < 1e-9 && r.landmark_rmse < 1e-9);
    }
    // ν = 0 throughout, so the means alone cannot show that the landmark
    // update runs: the covariances do. With its update every landmark seen
    // again ends with a smaller covariance than with its update switched off
    // (the update's numbers are pinned by tests/oracle_landmark.rs).
    let off = update_switched_off(&log);
    for version in [Algorithm::FastSlam1, Algorithm::FastSlam2] {
        let mut on_f = FastSlam::<TreeStore>::new(version, &log, &cfg(5, 1)).unwrap();
        let mut off_f = FastSlam::<TreeStore>::new(version, &off, &cfg(5, 1)).unwrap();
        for (a, b) in log.events.iter().zip(&off.events) {
            on_f.process(a).unwrap();
            off_f.process(b).unwrap();
        }
        let (p, q) = (
            &on_f.particles().states()[0],
            &off_f.particles().states()[0],
        );
        let mut compared = 0;
        p.map.for_each(|k, lm| {
            let before = q.map.get(k).unwrap();
            assert!(lm.seen >= 2, "{version:?}: landmark {k} seen once");
            assert!(
                lm.cov.trace() < 0.5 * before.cov.trace(),
                "{version:?}: landmark {k}: {} vs {}",
                lm.cov.trace(),
                before.cov.trace()
            );
            compared += 1;
        });
        assert!(compared >= 5, "{version:?}: {compared} landmarks");
    }
}

#[test]
fn a_duplicated_map_is_never_changed_through_its_copy() {
    let mut a = TreeStore::default();
    for k in 0..300 {
        a.insert(
            k,
            Landmark::new(Vector2::new(k as f64, 0.0), Matrix2::identity(), 0),
        );
    }
    // resampling duplicates particle a three times
    let copies: Vec<TreeStore> = (0..3).map(|_| a.clone()).collect();
    let mut b = copies[1].clone();
    b.update(42, |lm| {
        update_landmark(
            lm,
            &Pose::new(40.0, -5.0, 0.0),
            &Vector2::new(5.0, 1.2),
            &Matrix2::identity(),
        )
    })
    .unwrap();
    b.remove(7);
    assert_ne!(b.get(42), a.get(42));
    for c in copies.iter().chain(std::iter::once(&a)) {
        assert_eq!(c.get(42).unwrap().mean, Vector2::new(42.0, 0.0));
        assert!(c.get(7).is_some());
        assert_eq!(c.len(), 300);
    }
}

/// Deep copy of every particle's pose and map.
fn snapshot<S: LandmarkStore>(f: &FastSlam<S>) -> Vec<(Pose, Vec<(usize, Landmark)>)> {
    f.particles()
        .states()
        .iter()
        .map(|p| {
            let mut lms = Vec::new();
            p.map.for_each(|k, lm| lms.push((k, *lm)));
            (p.pose, lms)
        })
        .collect()
}

#[test]
fn after_resampling_each_particle_updates_only_its_own_map() {
    let log = truncated(&SimConfig::paper(), 5, 4000);
    // FastSLAM 1.0 (the pose does not move at an observation) resampling at
    // every epoch with unequal weights, so duplicates share their maps.
    let c = SlamConfig {
        ess_threshold: 1.0,
        ..cfg(8, 2)
    };
    let mut f = FastSlam::<TreeStore>::new(Algorithm::FastSlam1, &log, &c).unwrap();
    let mut k = 0;
    loop {
        let r = f.process(&log.events[k]).unwrap();
        k += 1;
        if r.is_some_and(|r| r.resampled && r.unique_ancestors < 8) {
            break;
        }
    }
    // `update_landmark` is the reference here (bit-identical plumbing: which
    // landmark is updated, from which pose); its numbers are pinned by
    // tests/oracle_landmark.rs. Count the updates that moved a landmark, so
    // the check is not vacuous.
    let mut checked = 0;
    let mut moved = 0;
    while checked < 5 {
        while !matches!(log.events[k], Event::Observe { .. }) {
            f.process(&log.events[k]).unwrap();
            k += 1;
        }
        let ps = f.particles().states();
        let shared = (0..ps.len()).any(|i| (0..i).any(|j| ps[i].map.shares_root_with(&ps[j].map)));
        let before = snapshot(&f);
        let Event::Observe { z } = &log.events[k] else {
            unreachable!()
        };
        let r = f.process(&log.events[k]).unwrap().expect("an observation");
        k += 1;
        if !r.reweighted {
            continue;
        }
        assert!(
            shared || checked > 0,
            "the test needs particles that share a map"
        );
        for (j, p) in f.particles().states().iter().enumerate() {
            let a = if r.resampled { f.ancestors()[j] } else { j };
            let (pose, lms) = &before[a];
            for (key, lm0) in lms {
                let mut expect = *lm0;
                if let Some(m) = z.iter().find(|m| m.id == Some(*key)) {
                    update_landmark(&mut expect, pose, &m.z(), &log.r);
                    moved += usize::from(expect.mean != lm0.mean && expect.cov != lm0.cov);
                }
                assert_eq!(
                    p.map.get(*key),
                    Some(&expect),
                    "particle {j} landmark {key}"
                );
            }
        }
        checked += 1;
    }
    assert!(moved > 10, "only {moved} landmark updates moved a landmark");
}

#[test]
fn tree_and_flat_stores_give_identical_results() {
    let log = truncated(&SimConfig::paper(), 2, 1500);
    for alg in [Algorithm::FastSlam1, Algorithm::FastSlam2] {
        let tree = run(
            &alg,
            &log,
            &SlamConfig {
                store: StoreKind::Tree,
                ..cfg(10, 4)
            },
        )
        .unwrap();
        let flat = run(
            &alg,
            &log,
            &SlamConfig {
                store: StoreKind::Flat,
                ..cfg(10, 4)
            },
        )
        .unwrap();
        assert!(tree.resamples > 0);
        assert_eq!(untimed(tree), untimed(flat), "{alg:?}");
    }
}

/// Unknown association and pruning through the tree's bounds (which skip
/// groups of landmarks out of reach) give bit-identical results to the flat
/// store (which looks at every landmark): on the paper's simulated map,
/// where the maps grow from empty and landmarks are created and pruned, and
/// in a corridor with 2000 landmarks already mapped.
#[test]
fn unknown_association_through_bounds_equals_looking_at_every_landmark() {
    use crate::largemap::Corridor;
    use metapf::slam::association::Association;
    use metapf::slam::simulation::sim::simulate;
    let unknown = |store| SlamConfig {
        store,
        association: Association::unknown(),
        ..cfg(10, 4)
    };
    let log = truncated(&SimConfig::paper(), 2, 3000);
    for alg in [Algorithm::FastSlam1, Algorithm::FastSlam2] {
        let tree = run(&alg, &log, &unknown(StoreKind::Tree)).unwrap();
        let flat = run(&alg, &log, &unknown(StoreKind::Flat)).unwrap();
        assert!(tree.resamples > 0 && tree.map_size > 5);
        assert_eq!(untimed(tree), untimed(flat), "{alg:?}");
    }

    // A pair every 2.5 m: a leaf of the tree (16 keys) spans 20 m of the
    // corridor, so groups are skipped at every scan.
    let c = Corridor {
        spacing: 2.5,
        ..Corridor::new(2000).unwrap()
    };
    let map = c.map().unwrap();
    let log = simulate(&map, &SimConfig::paper(), 3).unwrap();
    let cfg = SlamConfig {
        ess_threshold: 1.0,
        ..unknown(StoreKind::Tree)
    };
    fn filter<S: LandmarkStore>(log: &SlamLog, cfg: &SlamConfig, prior: &S) -> FastSlam<S> {
        let mut f = FastSlam::<S>::new(Algorithm::FastSlam2, log, cfg).unwrap();
        f.set_prior_map(prior);
        f
    }
    // Mapped before: each landmark seen twice, so none is tentative.
    fn prior<S: LandmarkStore>(c: &Corridor, map: &metapf::slam::maps::map::Map) -> S {
        let mut p: S = c.prior_map(map, 0.01);
        p.for_each_mut(|_, lm| lm.seen = 2);
        p
    }
    let mut tree = filter::<TreeStore>(&log, &cfg, &prior(&c, &map));
    let mut flat = filter::<FlatStore>(&log, &cfg, &prior(&c, &map));
    let mut matched = 0;
    for e in &log.events {
        let a = tree.process(e).unwrap();
        let b = flat.process(e).unwrap();
        matched += a.as_ref().is_some_and(|r| r.reweighted) as usize;
        assert_eq!(a, b);
        assert_eq!(tree.pose_estimate(), flat.pose_estimate());
    }
    assert!(matched > 10, "{matched} epochs with a re-observation");
    assert_eq!(snapshot(&tree), snapshot(&flat));
    assert_eq!(tree.map_estimate(), flat.map_estimate());
}

/// The corridor fixture (`examples/common/largemap.rs`): its map, the
/// prior map holding every landmark, a drive with more than ten observation
/// epochs, and its errors for an odd or too small landmark count.
#[test]
fn corridor_fixture_builds_its_map_prior_and_log() {
    use crate::largemap::Corridor;
    use metapf::slam::simulation::sim::simulate;
    let c = Corridor::new(1000).unwrap();
    let map = c.map().unwrap();
    assert_eq!(map.landmarks.len(), 1000);
    let log = simulate(&map, &SimConfig::paper(), 1).unwrap();
    let prior: TreeStore = c.prior_map(&map, 0.01);
    assert_eq!(prior.len(), 1000);
    assert!(log.observation_epochs() > 10);
    assert!(Corridor::new(0).is_err() && Corridor::new(999).is_err());
}

/// The association counts add up: every particle is offered every
/// measurement of the log; each is matched, new or rejected; with known
/// association nothing is rejected and the new ones are the mapped
/// landmarks; with one particle (and for EKF-SLAM) new minus pruned is the
/// final map.
#[test]
fn association_counts_add_up_and_match_the_map() {
    use metapf::slam::association::Association;
    let log = truncated(&SimConfig::paper(), 2, 3000);
    let offered: usize = log
        .events
        .iter()
        .map(|e| match e {
            Event::Observe { z } => z.len(),
            _ => 0,
        })
        .sum();
    let unknown = |particles| SlamConfig {
        association: Association::unknown(),
        ..cfg(particles, 4)
    };
    for alg in [
        Algorithm::FastSlam1,
        Algorithm::FastSlam2,
        Algorithm::EkfSlam,
    ] {
        let particles = if alg == Algorithm::EkfSlam { 1 } else { 10 };
        for (c, known) in [(cfg(particles, 4), true), (unknown(particles), false)] {
            let r = run(&alg, &log, &c).unwrap();
            let a = r.association.expect("a filter reports its association");
            assert_eq!(a.measurements, offered as f64, "{alg:?} known={known}");
            // means over particles: equal up to rounding
            assert_abs_diff_eq!(
                a.matched + a.new + a.rejected,
                a.measurements,
                epsilon = 1e-9
            );
            if known {
                assert_eq!((a.rejected, a.pruned), (0.0, 0.0), "{alg:?}");
                assert_eq!(a.new, r.map_size as f64, "{alg:?}");
            } else {
                assert!(a.matched > 0.5 * a.measurements, "{alg:?}: {a:?}");
            }
        }
        if alg != Algorithm::EkfSlam {
            let one = run(&alg, &log, &unknown(1)).unwrap();
            let a = one.association.unwrap();
            assert_eq!(a.new - a.pruned, one.map_size as f64, "{alg:?}");
        } else {
            let r = run(&alg, &log, &unknown(1)).unwrap();
            let a = r.association.unwrap();
            assert_eq!(a.new, r.map_size as f64);
        }
    }
    let smoother = run(&Algorithm::Smoother, &log, &cfg(1, 4)).unwrap();
    assert_eq!(smoother.association, None);
}

#[test]
fn a_new_landmark_follows_the_inverse_observation() {
    // Hand-made numbers: pose (1, 2, 0.5), z = (10 m, 0.3 rad),
    // R = diag(0.01, 0.0004). With a = φ + b = 0.8:
    // mean = (1 + 10 cos 0.8, 2 + 10 sin 0.8),
    // Gz = [[cos a, -r sin a], [sin a, r cos a]], P = Gz R Gzᵀ.
    let (c, s) = (0.8f64.cos(), 0.8f64.sin());
    let mean = Vector2::new(1.0 + 10.0 * c, 2.0 + 10.0 * s);
    let p = Matrix2::new(
        0.01 * c * c + 0.0004 * 100.0 * s * s,
        0.01 * c * s - 0.0004 * 100.0 * s * c,
        0.01 * c * s - 0.0004 * 100.0 * s * c,
        0.01 * s * s + 0.0004 * 100.0 * c * c,
    );
    let r = Matrix2::new(0.01, 0.0, 0.0, 0.0004);
    let lm = init_landmark(&Pose::new(1.0, 2.0, 0.5), &Vector2::new(10.0, 0.3), &r, 3);
    assert_abs_diff_eq!(lm.mean, mean, epsilon = 1e-12);
    assert_abs_diff_eq!(lm.cov, p, epsilon = 1e-15);
    assert_eq!((lm.seen, lm.born), (1, 3));

    // The same through a filter: one scan from the initial pose.
    let log = SlamLog {
        events: vec![Event::Observe {
            z: vec![Measurement {
                range: 10.0,
                bearing: 0.3,
                id: Some(4),
            }],
        }],
        vehicle: Arc::new(Bicycle::new(4.0).unwrap()),
        q: Matrix2::identity() * 0.01,
        r,
        truth: vec![],
        landmarks: None,
        initial_pose: Pose::new(1.0, 2.0, 0.5),
    };
    for v in [Algorithm::FastSlam1, Algorithm::FastSlam2] {
        let mut f = FastSlam::<TreeStore>::new(v, &log, &cfg(3, 0)).unwrap();
        f.process(&log.events[0]).unwrap();
        for q in f.particles().states() {
            let l = q.map.get(4).unwrap();
            assert_abs_diff_eq!(l.mean, mean, epsilon = 1e-12);
            assert_abs_diff_eq!(l.cov, p, epsilon = 1e-15);
        }
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    // 40 and 130 particles: 3 and 9 blocks, so 2 threads split them (FastSLAM
    // 1.0 also draws at control steps).
    let cases = [
        (800, Algorithm::FastSlam2, cfg(40, 3)),
        (150, Algorithm::FastSlam1, cfg(130, 3)),
        (
            800,
            Algorithm::FastSlam2,
            SlamConfig {
                association: metapf::slam::association::Association::unknown(),
                ..cfg(40, 3)
            },
        ),
        (
            800,
            Algorithm::FastSlam2,
            SlamConfig {
                optimizer: Some(Box::new(Nudge { step: 1e-3 })),
                ..cfg(40, 3)
            },
        ),
    ];
    for (events, alg, c) in &cases {
        let log = truncated(&SimConfig::paper(), 6, *events);
        let with = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| untimed(run(alg, &log, c).unwrap()))
        };
        assert_eq!(with(1), with(2), "{alg:?}");
    }
}

#[test]
fn a_segment_is_the_same_filter_as_its_events_one_by_one() {
    // One pass per epoch on 2 threads against one call per event on 1 thread:
    // the same state, and the same estimate after every event.
    let log = truncated(&SimConfig::paper(), 4, 600);
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let cases = [
        (Algorithm::FastSlam1, cfg(50, 2)),
        (Algorithm::FastSlam2, cfg(50, 2)),
        (
            Algorithm::FastSlam2,
            SlamConfig {
                association: metapf::slam::association::Association::unknown(),
                ..cfg(50, 2)
            },
        ),
        (
            Algorithm::FastSlam2,
            SlamConfig {
                optimizer: Some(Box::new(Nudge { step: 1e-3 })),
                ..cfg(50, 2)
            },
        ),
    ];
    for (version, c) in &cases {
        let mut a = FastSlam::<TreeStore>::new(*version, &log, c).unwrap();
        let mut b = a.clone();
        let mut k = 0;
        let mut epochs = 0;
        while k < log.events.len() {
            let seg = two.install(|| a.process_segment(&log.events[k..]).unwrap());
            assert!(seg.len >= 1 && seg.estimates.len() == seg.len);
            epochs += usize::from(seg.report.is_some());
            for (j, est) in seg.estimates.iter().enumerate() {
                let rep = one.install(|| b.process(&log.events[k + j]).unwrap());
                if j + 1 == seg.len {
                    assert_eq!(rep, seg.report, "{version:?} event {}", k + j);
                }
                assert_eq!(b.pose_estimate(), *est, "{version:?} event {}", k + j);
            }
            k += seg.len;
        }
        assert_eq!(epochs as u32, a.epochs());
        assert_eq!(snapshot(&a), snapshot(&b), "{version:?}");
        assert_eq!(a.particles().log_weights(), b.particles().log_weights());
    }
}

/// A small optimiser written here to test the hook: for every particle it
/// tries one coordinate step `±step` in x and y and keeps an improvement
/// that stays inside the box; weights from the final fitness.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Nudge {
    step: f64,
}

#[typetag::serde(name = "test-nudge")]
impl WeightOptimizer for Nudge {
    fn name(&self) -> String {
        "nudge".into()
    }
    fn validate(&self) -> Result<()> {
        if self.step > 0.0 {
            Ok(())
        } else {
            Err(Error::config("step", "must be > 0"))
        }
    }
    fn optimize(
        &mut self,
        p: &dyn GenomeProblem,
        pop: Population<'_>,
        _: StepContext,
    ) -> Result<OptimReport> {
        let d = p.dim();
        assert_eq!(d, 3);
        assert!(p.is_angle(2) && !p.is_angle(0));
        let (mut lo, mut hi) = (vec![0.0; d], vec![0.0; d]);
        let mut fin = vec![0.0; p.len()];
        let mut moved = 0;
        for (i, fin_i) in fin.iter_mut().enumerate() {
            p.bounds(i, &mut lo, &mut hi);
            let g = &mut pop.genomes[i * d..(i + 1) * d];
            // A non-empty box around the proposal mean (the sampled genome
            // itself may lie beyond its 3σ).
            assert!(
                (0..d).all(|j| lo[j] < hi[j]
                    && (g[j] - 0.5 * (lo[j] + hi[j])).abs() < 3.0 * (hi[j] - lo[j]))
            );
            assert!(p.log_prior(i, g).is_some_and(f64::is_finite));
            let mut best = p.objective(i, g);
            for j in 0..2 {
                for s in [-self.step, self.step] {
                    let mut t = g.to_vec();
                    t[j] += s;
                    let f = p.objective(i, &t);
                    if f < best && t[j] >= lo[j] && t[j] <= hi[j] {
                        best = f;
                        g.copy_from_slice(&t);
                        moved += 1;
                    }
                }
            }
            *fin_i = best;
        }
        pop.objectives.copy_from_slice(&fin);
        Ok(OptimReport {
            generations: 1,
            evaluations: 5 * p.len(),
            moved,
            ..OptimReport::default()
        })
    }
}

#[test]
fn the_optimiser_stage_moves_poses_and_reports_generations() {
    let log = truncated(&SimConfig::paper(), 8, 1000);
    let c = SlamConfig {
        optimizer: Some(Box::new(Nudge { step: 1e-3 })),
        ..cfg(10, 1)
    };
    let r = run(&Algorithm::FastSlam2, &log, &c).unwrap();
    assert_eq!(r.generations.len(), log.observation_epochs());
    let reobserved = r.ess_before_resample.len();
    assert!(reobserved > 150);
    assert_eq!(
        r.generations.iter().filter(|&&g| g == 1).count(),
        reobserved
    );
    let plain = run(&Algorithm::FastSlam2, &log, &cfg(10, 1)).unwrap();
    assert_ne!(plain.path, r.path, "the optimiser moved nothing");
    assert!(r.robot_rmse.is_finite());
    // FastSLAM 1.0 has no proposal box: a clear configuration error.
    match run(&Algorithm::FastSlam1, &log, &c) {
        Err(Error::InvalidConfig { field, .. }) => assert_eq!(field, "optimizer"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn de_fastslam_runs_and_reports_generations() {
    let log = truncated(&SimConfig::paper(), 9, 800);
    let mut de = metapf::optim::presets::de_fastslam();
    de.g_max = 5;
    let c = SlamConfig {
        optimizer: Some(Box::new(de)),
        ..cfg(10, 2)
    };
    let r = run(&Algorithm::FastSlam2, &log, &c).unwrap();
    assert_eq!(r.generations.len(), log.observation_epochs());
    assert!(r.generations.iter().all(|&g| g <= 5));
    assert!(r.generations.contains(&5));
    assert!(r.robot_rmse.is_finite() && r.landmark_rmse.is_finite());
}

#[test]
fn bad_input_gives_clear_errors() {
    let mut log = truncated(&SimConfig::paper(), 1, 200);
    match run(&Algorithm::FastSlam2, &log, &cfg(0, 0)) {
        Err(Error::InvalidConfig { field, .. }) => assert_eq!(field, "particles"),
        other => panic!("{other:?}"),
    }
    let k = log
        .events
        .iter()
        .position(|e| matches!(e, Event::Observe { z } if !z.is_empty()))
        .unwrap();
    if let Event::Observe { z } = &mut log.events[k] {
        z[0].bearing = f64::NAN;
    }
    for alg in [
        Algorithm::FastSlam1,
        Algorithm::FastSlam2,
        Algorithm::EkfSlam,
    ] {
        let e = run(&alg, &log, &cfg(5, 0)).unwrap_err();
        assert!(matches!(e, Error::InvalidInput { .. }), "{e}");
        assert!(e.to_string().contains(&format!("event {k}")), "{e}");
    }
    // Known association needs ids.
    let mut log = truncated(&SimConfig::paper(), 1, 200);
    if let Event::Observe { z } = &mut log.events[k] {
        z[0].id = None;
    }
    let e = run(&Algorithm::FastSlam2, &log, &cfg(5, 0)).unwrap_err();
    assert!(e.to_string().contains("unknown association"), "{e}");
}

#[test]
fn no_nan_and_no_non_pd_covariance_over_30_seeds() {
    for seed in 0..30 {
        let log = truncated(&SimConfig::paper(), 100 + seed, 400);
        let alg = if seed % 2 == 0 {
            Algorithm::FastSlam2
        } else {
            Algorithm::FastSlam1
        };
        let mut f = FastSlam::<TreeStore>::new(alg, &log, &cfg(8, seed)).unwrap();
        for e in &log.events {
            let observe = matches!(e, Event::Observe { .. });
            if observe {
                // Pv, accumulated since the last scan, is a covariance:
                // symmetric positive semi-definite.
                for p in f.particles().states() {
                    assert!((p.pv - p.pv.transpose()).abs().max() == 0.0);
                    let eig = p.pv.symmetric_eigenvalues();
                    assert!(
                        eig.iter().all(|&l| l >= -1e-15 * p.pv.norm()),
                        "seed {seed}: Pv {:?}",
                        eig
                    );
                }
            }
            f.process(e).unwrap();
            let est = f.pose_estimate();
            assert!(est.mean.iter().all(|v| v.is_finite()), "seed {seed}");
            assert!(est.cov.iter().all(|v| v.is_finite()));
            assert!(
                f.particles()
                    .states()
                    .iter()
                    .all(|p| p.pose.iter().all(|v| v.is_finite()))
            );
            assert!(f.particles().log_weights().iter().all(|w| w.is_finite()));
            if observe {
                for p in f.particles().states() {
                    p.map.for_each(|k, lm| {
                        assert!(
                            lm.mean.iter().all(|v| v.is_finite()),
                            "seed {seed} landmark {k}"
                        );
                        assert!(is_pd2(&lm.cov), "seed {seed} landmark {k}: {}", lm.cov);
                    });
                }
            }
        }
    }
}

#[test]
fn configs_and_results_round_trip_through_serde() {
    let c: SlamConfig = toml::from_str(
        "particles = 7\nstore = \"flat\"\nresampler = \"residual\"\n[association.unknown]\ngate = 6.0\n",
    )
    .unwrap();
    assert_eq!(
        (c.particles, c.store, c.ess_threshold),
        (7, StoreKind::Flat, 0.75)
    );
    assert!(matches!(
        c.association,
        metapf::slam::association::Association::Unknown {
            gate: 6.0,
            min_observations: 2,
            ..
        }
    ));
    assert!(
        toml::from_str::<SlamConfig>("particle = 7").is_err(),
        "unknown fields are rejected"
    );
    let k: SlamConfig = toml::from_str("association = \"known\"\nstore = \"tree\"").unwrap();
    assert!(
        matches!(k.association, metapf::slam::association::Association::Known)
            && k.store == StoreKind::Tree
    );
    let d = SlamConfig::default();
    assert_eq!((d.particles, d.seed, d.store), (100, 0, StoreKind::Tree));
    // An optimiser named by its type tag.
    let de = metapf::optim::presets::de_fastslam();
    let with = SlamConfig {
        optimizer: Some(Box::new(de)),
        ..cfg(4, 1)
    };
    let back: SlamConfig = serde_json::from_str(&serde_json::to_string(&with).unwrap()).unwrap();
    assert_eq!(back.optimizer.unwrap().name(), "DE/rand/1");
    // A result is one JSON line.
    let r = run(
        &Algorithm::FastSlam2,
        &truncated(&SimConfig::paper(), 1, 300),
        &cfg(4, 1),
    )
    .unwrap();
    let line = serde_json::to_string(&r).unwrap();
    assert!(!line.contains('\n') && line.contains("\"algorithm\":\"fastslam2\""));
    let back: RunResult = serde_json::from_str(&line).unwrap();
    assert_eq!(back.estimates.len(), r.estimates.len());
    // serde_json's default float parsing may differ in the last bit
    assert!(
        back.estimates
            .iter()
            .zip(&r.estimates)
            .all(|(a, b)| (a - b).abs().max() < 1e-12)
    );
    assert_eq!(back.generations, r.generations);
}

/// Widths of the heading boxes seen by [`BoxProbe`], per probe tag.
static BOX_WIDTHS: std::sync::Mutex<Vec<(u32, f64)>> = std::sync::Mutex::new(Vec::new());

/// A test optimiser that moves nothing, keeps the proposal weights and
/// records the width of every particle's heading box under its `tag`.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct BoxProbe {
    tag: u32,
}

#[typetag::serde(name = "test-box-probe")]
impl WeightOptimizer for BoxProbe {
    fn name(&self) -> String {
        "box-probe".into()
    }
    fn validate(&self) -> Result<()> {
        Ok(())
    }
    /// It moves nothing: the identity, whose weights the stage keeps.
    fn leaves_target_invariant(&self) -> bool {
        true
    }
    fn optimize(
        &mut self,
        p: &dyn GenomeProblem,
        _: Population<'_>,
        _: StepContext,
    ) -> Result<OptimReport> {
        let (mut lo, mut hi) = ([0.0; 3], [0.0; 3]);
        let mut w = BOX_WIDTHS.lock().unwrap();
        for i in 0..p.len() {
            p.bounds(i, &mut lo, &mut hi);
            w.push((self.tag, hi[2] - lo[2]));
        }
        Ok(OptimReport::default())
    }
}

#[test]
fn box_sigmas_scales_the_search_box_and_defaults_to_three() {
    let log = truncated(&SimConfig::paper(), 5, 300);
    for (tag, k) in [(1, 3.0), (2, 1.5)] {
        let c = SlamConfig {
            optimizer: Some(Box::new(BoxProbe { tag })),
            box_sigmas: k,
            ..cfg(10, 1)
        };
        run(&Algorithm::FastSlam2, &log, &c).unwrap();
    }
    let w = BOX_WIDTHS.lock().unwrap().clone();
    let three: Vec<f64> = w.iter().filter(|t| t.0 == 1).map(|t| t.1).collect();
    let half: Vec<f64> = w.iter().filter(|t| t.0 == 2).map(|t| t.1).collect();
    assert!(three.len() > 100 && three.len() == half.len());
    // the probe moves nothing, so both runs see the same proposal σ
    for (a, b) in three.iter().zip(&half) {
        assert!((a / b - 2.0).abs() < 1e-12, "{a} vs {b}");
    }
    // the default is 3: same bits as setting it explicitly
    let mut de = metapf::optim::presets::de_fastslam();
    de.g_max = 5;
    let with = |k: Option<f64>| {
        let mut c = SlamConfig {
            optimizer: Some(Box::new(de.clone())),
            ..cfg(10, 2)
        };
        if let Some(k) = k {
            c.box_sigmas = k;
        }
        untimed(run(&Algorithm::FastSlam2, &log, &c).unwrap())
    };
    assert_eq!(with(None), with(Some(3.0)));
    assert_ne!(with(None), with(Some(1.0)));
    let bad = SlamConfig {
        box_sigmas: 0.0,
        ..cfg(10, 2)
    };
    match run(&Algorithm::FastSlam2, &log, &bad) {
        Err(Error::InvalidConfig { field, .. }) => assert_eq!(field, "box_sigmas"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_landmark_covariance_that_is_not_positive_definite_stops_the_run() {
    // 600 events: 120 observation epochs (one per 4 controls), past the
    // first checkpoint at epoch 100
    let log = truncated(&SimConfig::paper(), 4, 600);
    let mut f = FastSlam::<TreeStore>::new(Algorithm::FastSlam2, &log, &cfg(5, 1)).unwrap();
    f.check_covariances().unwrap();
    // a singular covariance on a key no measurement refers to (never updated)
    let mut map = TreeStore::default();
    map.insert(
        1000,
        Landmark::new(Vector2::new(5.0, 1.0), Matrix2::new(1.0, 1.0, 1.0, 1.0), 0),
    );
    f.set_prior_map(&map);
    let e = f.check_covariances().unwrap_err().to_string();
    assert!(
        e.contains("particle 0, landmark 1000") && e.contains("not positive definite"),
        "{e}"
    );
    // the filter stops by itself at its first checkpoint, epoch 100
    let mut k = 0;
    let err = loop {
        match f.process_segment(&log.events[k..]) {
            Ok(seg) => k += seg.len,
            Err(e) => break e,
        }
        assert!(k < log.events.len(), "no checkpoint fired");
    };
    assert_eq!(f.epochs(), 100);
    assert!(matches!(err, Error::Degenerate { .. }), "{err:?}");
    assert!(err.to_string().contains("landmark 1000"), "{err}");
}

/// Path degeneracy: the ancestry diagnostics against what they must be
/// without resampling (every line distinct, no common ancestor) and with
/// it (at most `M` distinct, non-increasing with the lag, and consistent
/// with the common-ancestor lag of the same epochs).
#[test]
fn ancestry_diagnostics_follow_the_resampling() {
    use metapf::slam::run::ANCESTRY_LAGS;
    let log = truncated(&SimConfig::paper(), 2, 3000);
    let never = run(
        &Algorithm::FastSlam2,
        &log,
        &SlamConfig {
            ess_threshold: 0.0,
            ..cfg(10, 4)
        },
    )
    .unwrap();
    assert_eq!(never.resamples, 0);
    assert!(!never.common_ancestor_lag.is_empty());
    assert!(never.common_ancestor_lag.iter().all(Option::is_none));
    assert_eq!(never.distinct_ancestors, vec![10.0; ANCESTRY_LAGS]);

    let r = run(&Algorithm::FastSlam2, &log, &cfg(10, 4)).unwrap();
    assert!(r.resamples > 0);
    assert_eq!(r.common_ancestor_lag.len(), never.common_ancestor_lag.len());
    let d = &r.distinct_ancestors;
    assert_eq!(d.len(), ANCESTRY_LAGS);
    assert!(d[0] <= 10.0 && d[ANCESTRY_LAGS - 1] >= 1.0);
    assert!(d.windows(2).all(|w| w[1] <= w[0]), "{d:?}");
    let found = r.common_ancestor_lag.iter().filter(|l| l.is_some()).count();
    assert!(
        found > 0,
        "10 particles over 3000 events merge within 50 scans"
    );
    assert!(
        r.common_ancestor_lag
            .iter()
            .flatten()
            .all(|&l| (1..=ANCESTRY_LAGS).contains(&l))
    );
}
