//! Cheap accuracy oracles on noisy simulated runs (paper preset, first
//! 3000 events ≈ 120 s of driving, a few seeds): FastSLAM 1.0, FastSLAM
//! 2.0, EKF-SLAM (batch and sequential) and MDE-FastSLAM 2.0 must know
//! where the landmarks they see are, relative to themselves, better than a
//! single measurement does; the same filters with their observation update
//! switched off must not.
//!
//! The score: at every scan, for every measured landmark the filter has in
//! its map, the observation predicted from the estimated pose and landmark
//! is compared with the noise-free observation from the true pose and
//! landmark, normalised by the sensor noise:
//! `s = mean ((Δr/σr)² + (Δb/σb)²) / 2`.
//!
//! Why 1 is the bound. An estimate that is one measurement (a landmark
//! initialised from its first sighting and never updated, seen from a pose
//! that is never corrected) scores exactly one measurement's normalised
//! error at that sighting, `E[χ²₂/2] = 1`, plus the pose drift since, so
//! `E[s] ≥ 1`. A filter that fuses the later sightings has a posterior
//! relative error below a single measurement's, `E[s] < 1`. Measured (seeds
//! 500–503 of this setup, 20 particles): the filters 0.07–0.15
//! (MDE-FastSLAM 2.0 with `G_max = 10`: 0.11–0.15), with the update
//! switched off 1.8–10. Global position errors (RMSE against the truth)
//! are no such oracle on short runs: they are dominated by the unobservable
//! drift of the map frame, and were found to be on either side of dead
//! reckoning's.

mod slam_common;

use metapf::num::wrap_angle;
use metapf::optim::presets;
use metapf::slam::config::Algorithm;
use metapf::slam::config::SlamConfig;
use metapf::slam::estimators::ekf::{Ekf, UpdateMode};
use metapf::slam::estimators::fastslam::FastSlam;
use metapf::slam::log::{Event, SlamLog};
use metapf::slam::maps::store::TreeStore;
use metapf::slam::simulation::sensor::observe;
use metapf::slam::simulation::sim::SimConfig;
use metapf::slam::simulation::vehicle::Pose;
use nalgebra::{Matrix3, Vector2};
use slam_common::{cfg, truncated, update_switched_off};

const EVENTS: usize = 3000;
const SEEDS: [u64; 2] = [500, 501];

/// What a filter knows after an observation event: its pose estimate and
/// its map as `(landmark id, mean)`.
type Belief = (Pose, Vec<(usize, Vector2<f64>)>);

/// The score of the module docs over `log`, feeding the filter (`step`) the
/// events of `feed` (the same log, or one with observations removed).
fn score(log: &SlamLog, feed: &SlamLog, mut step: impl FnMut(&Event) -> Option<Belief>) -> f64 {
    let truth = log.landmarks.as_ref().expect("simulated map");
    let (sr, sb) = (log.r[(0, 0)].sqrt(), log.r[(1, 1)].sqrt());
    let mut fix = 0;
    let (mut sum, mut n) = (0.0, 0usize);
    for (k, (e, fed)) in log.events.iter().zip(&feed.events).enumerate() {
        while fix + 1 < log.truth.len() && log.truth[fix + 1].after_event <= k {
            fix += 1;
        }
        let belief = step(fed);
        if let (Event::Observe { z }, Some((pose, map))) = (e, belief) {
            let f = &log.truth[fix];
            let true_pose = Pose::new(f.xy.x, f.xy.y, f.heading.expect("simulated heading"));
            for m in z {
                let id = m.id.expect("known association");
                if let Some((_, lm)) = map.iter().find(|(key, _)| *key == id) {
                    let zt = observe(&true_pose, &truth[id]);
                    let ze = observe(&pose, lm);
                    sum += (((ze[0] - zt[0]) / sr).powi(2)
                        + (wrap_angle(ze[1] - zt[1]) / sb).powi(2))
                        / 2.0;
                    n += 1;
                }
            }
        }
    }
    assert!(n > 1000, "only {n} scored sightings");
    sum / n as f64
}

fn fastslam(log: &SlamLog, feed: &SlamLog, version: Algorithm, c: &SlamConfig) -> f64 {
    let mut f = FastSlam::<TreeStore>::new(version, feed, c).unwrap();
    score(log, feed, |e| {
        f.process(e).unwrap();
        matches!(e, Event::Observe { .. }).then(|| (f.pose_mean(), f.map_estimate()))
    })
}

fn ekf(log: &SlamLog, feed: &SlamLog, mode: UpdateMode) -> f64 {
    let mut f = Ekf::new(feed.initial_pose, Matrix3::zeros(), feed.q, feed.r).unwrap();
    score(log, feed, |e| match e {
        Event::Control { dt, u } => {
            f.predict(feed.vehicle.as_ref(), u, *dt);
            None
        }
        Event::Observe { z } => {
            f.observe(z, mode).unwrap();
            let map = f
                .landmark_ids()
                .iter()
                .map(|&i| (i, f.landmark(i).unwrap()))
                .collect();
            Some((f.pose(), map))
        }
    })
}

/// Runs `filter` on each seed's log with and without its update and checks
/// the bound of the module docs.
fn check(what: &str, filter: impl Fn(&SlamLog, &SlamLog, u64) -> f64) {
    for seed in SEEDS {
        let log = truncated(&SimConfig::paper(), seed, EVENTS);
        let on = filter(&log, &log, seed);
        let off = filter(&log, &update_switched_off(&log), seed);
        assert!(
            on < 1.0,
            "{what}, seed {seed}: score {on} not better than one measurement"
        );
        assert!(
            off > 1.0,
            "{what}, seed {seed}: without its update the score is {off}"
        );
    }
}

#[test]
fn fastslam1_fuses_its_observations() {
    check("FastSLAM 1.0", |log, feed, seed| {
        fastslam(log, feed, Algorithm::FastSlam1, &cfg(20, seed))
    });
}

#[test]
fn fastslam2_fuses_its_observations() {
    check("FastSLAM 2.0", |log, feed, seed| {
        fastslam(log, feed, Algorithm::FastSlam2, &cfg(20, seed))
    });
}

#[test]
fn ekf_slam_fuses_its_observations() {
    for mode in [UpdateMode::Batch, UpdateMode::Sequential] {
        check(&format!("EKF-SLAM {mode:?}"), |log, feed, _| {
            ekf(log, feed, mode)
        });
    }
}

#[test]
fn mde_fastslam2_fuses_its_observations() {
    check("MDE-FastSLAM 2.0", |log, feed, seed| {
        let mut mde = presets::mde_fastslam2();
        mde.g_max = 10;
        let c = SlamConfig {
            optimizer: Some(Box::new(mde)),
            ..cfg(20, seed)
        };
        fastslam(log, feed, Algorithm::FastSlam2, &c)
    });
}
