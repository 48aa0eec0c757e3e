//! EKF-SLAM: exactness without noise, consistency (NEES), the augmentation
//! and update formulas on hand-made numbers, input errors.

use approx::assert_abs_diff_eq;
use metapf::Error;
use metapf::slam::estimators::ekf::{Ekf, EkfOptions, UpdateMode, run_ekf, run_ekf_with};
use metapf::slam::log::{Event, Measurement, SlamLog};
use metapf::slam::maps::map::Map;
use metapf::slam::simulation::sim::{SimConfig, simulate};
use metapf::slam::simulation::vehicle::{Bicycle, Control, Pose};
use nalgebra::{DMatrix, DVector, Matrix2, Matrix3, Vector2};

mod slam_common;
use slam_common::update_switched_off;

/// The log up to (and including) the `steps`-th control step.
fn truncate(mut log: SlamLog, steps: usize) -> SlamLog {
    let end = log.truth[steps - 1].after_event + 1;
    log.events.truncate(end);
    log.truth.truncate(steps);
    log
}

#[test]
fn without_noise_the_estimate_is_the_truth() {
    let cfg = SimConfig {
        control_noise: false,
        sensor_noise: false,
        ..SimConfig::paper()
    };
    let log = simulate(&Map::builtin(), &cfg, 4).unwrap();
    for mode in [UpdateMode::Batch, UpdateMode::Sequential] {
        let out = run_ekf_with(&log, &EkfOptions { update: mode }).unwrap();
        assert_eq!(out.estimates.len(), log.truth.len());
        for (e, f) in out.estimates.iter().zip(&log.truth) {
            assert!((e.xy() - f.xy).norm() < 1e-9, "{mode:?}: {e:?} vs {f:?}");
            assert!(metapf::num::wrap_angle(e.z - f.heading.unwrap()).abs() < 1e-9);
        }
        let truth = log.landmarks.as_ref().unwrap();
        let mut seen = 0;
        for (est, lm) in out.landmarks.iter().zip(truth) {
            if let Some(est) = est {
                assert!((est - lm).norm() < 1e-9);
                seen += 1;
            }
        }
        assert_eq!(seen, truth.len(), "the loop sees every built-in landmark");
        // ν = 0 throughout, so the means alone cannot show that the update
        // runs: the covariances do. Every landmark is seen many times, so
        // with its update each ends with a smaller covariance than with its
        // update switched off (the numbers of the update are pinned by
        // tests/oracle_ekf_slam.rs).
        let off = run_ekf_with(&update_switched_off(&log), &EkfOptions { update: mode }).unwrap();
        for (id, (a, b)) in out
            .landmark_covariances
            .iter()
            .zip(&off.landmark_covariances)
            .enumerate()
        {
            let (a, b) = (a.unwrap(), b.unwrap());
            assert!(
                a.trace() < 0.5 * b.trace(),
                "{mode:?}: landmark {id}: {} vs {}",
                a.trace(),
                b.trace()
            );
        }
    }
}

/// Wilson–Hilferty approximation of the χ²(k) quantile for the standard
/// normal quantile `zp` (relative error < 1e-3 for k ≥ 30).
fn chi2_quantile(k: f64, zp: f64) -> f64 {
    let a = 2.0 / (9.0 * k);
    k * (1.0 - a + zp * a.sqrt()).powi(3)
}

#[test]
fn pose_nees_is_in_the_chi_square_band() {
    // First 60 s of the paper preset (1200 control steps), K = 20 runs.
    // If the filter is consistent, K · mean NEES ~ χ²(3K) at each time, so the
    // 95 % band for the averaged NEES is [χ²₀.₀₂₅(60), χ²₀.₉₇₅(60)] / 20
    // = [2.02, 4.17]. We require the band to hold at ≥ 90 % of the fixes (95 %
    // expected; the per-time statistics are strongly correlated in time, so
    // this allows for runs of excursions) and the time-averaged NEES to be
    // inside the band as well.
    const K: usize = 20;
    const STEPS: usize = 1200;
    let (lo, hi) = (
        chi2_quantile(3.0 * K as f64, -1.959964) / K as f64,
        chi2_quantile(3.0 * K as f64, 1.959964) / K as f64,
    );
    assert!(
        (lo - 2.024).abs() < 0.01 && (hi - 4.165).abs() < 0.01,
        "band [{lo}, {hi}]"
    );
    let mut sum = vec![0.0; STEPS];
    for seed in 0..K as u64 {
        let log = truncate(
            simulate(&Map::builtin(), &SimConfig::paper(), 100 + seed).unwrap(),
            STEPS,
        );
        let out = run_ekf(&log).unwrap();
        // Skip the first second: P_vv is (nearly) singular right after the
        // start, when only the 2-D control noise has entered the 3-D pose.
        for (t, (s, n)) in sum
            .iter_mut()
            .zip(out.nees(&log.truth))
            .enumerate()
            .skip(20)
        {
            *s += n.unwrap_or_else(|| panic!("pose covariance not PD at fix {t}")) / K as f64;
        }
    }
    let tail = &sum[20..];
    let inside =
        tail.iter().filter(|&&v| (lo..=hi).contains(&v)).count() as f64 / tail.len() as f64;
    let mean = tail.iter().sum::<f64>() / tail.len() as f64;
    eprintln!("mean NEES {mean:.3}, inside band {:.1} %", 100.0 * inside);
    assert!(
        inside >= 0.90,
        "only {:.1} % of fixes inside [{lo:.2}, {hi:.2}]",
        100.0 * inside
    );
    assert!((lo..=hi).contains(&mean), "time-averaged NEES {mean}");
}

fn dm(m: faer::MatRef<'_, f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

fn r() -> Matrix2<f64> {
    Matrix2::from_diagonal(&Vector2::new(0.1f64.powi(2), 1f64.to_radians().powi(2)))
}

fn hand_made_filter() -> Ekf {
    #[rustfmt::skip]
    let pv = Matrix3::new(
        0.04, 0.01, 0.002,
        0.01, 0.09, -0.003,
        0.002, -0.003, 0.0025,
    );
    Ekf::new(
        Pose::new(1.0, 2.0, 0.5),
        pv,
        Matrix2::from_diagonal(&Vector2::new(0.01, 3e-4)),
        r(),
    )
    .unwrap()
}

#[test]
fn augmentation_is_the_inverse_observation_formula() {
    let mut ekf = hand_made_filter();
    let pv = ekf.pose_covariance();
    let (rng, b) = (10.0, 0.3);
    ekf.augment(4, &Vector2::new(rng, b)).unwrap();
    // Written out by hand: l = (x + r cos(φ+b), y + r sin(φ+b)), φ + b = 0.8.
    let (s, c) = 0.8f64.sin_cos();
    let want = Vector2::new(1.0 + 10.0 * c, 2.0 + 10.0 * s);
    assert_abs_diff_eq!(ekf.landmark(4).unwrap(), want, epsilon = 1e-14);
    let jp = nalgebra::Matrix2x3::new(1.0, 0.0, -10.0 * s, 0.0, 1.0, 10.0 * c);
    let jz = Matrix2::new(c, -10.0 * s, s, 10.0 * c);
    let want_p = jp * pv * jp.transpose() + jz * r() * jz.transpose();
    assert_abs_diff_eq!(ekf.landmark_covariance(4).unwrap(), want_p, epsilon = 1e-14);
    let p = dm(ekf.covariance());
    let cross = jp * pv;
    let p_lv = p.fixed_view::<2, 3>(3, 0).into_owned();
    assert_abs_diff_eq!(p_lv, cross, epsilon = 1e-15);
    assert_eq!(p_lv, p.fixed_view::<3, 2>(0, 3).transpose());
    // A second landmark is correlated with the first through the pose:
    // P(l2, l1) = Jp2 P(v, l1) = Jp2 Pv Jp1ᵀ.
    ekf.augment(9, &Vector2::new(5.0, -1.0)).unwrap();
    let (s2, c2) = (-0.5f64).sin_cos();
    let jp2 = nalgebra::Matrix2x3::new(1.0, 0.0, -5.0 * s2, 0.0, 1.0, 5.0 * c2);
    let want12 = jp2 * pv * jp.transpose();
    let p = dm(ekf.covariance());
    assert_abs_diff_eq!(
        p.fixed_view::<2, 2>(5, 3).into_owned(),
        want12,
        epsilon = 1e-14
    );
    assert_eq!(ekf.landmark_ids(), &[4, 9]);
    assert!(ekf.augment(4, &Vector2::new(1.0, 0.0)).is_err());
}

#[test]
fn batch_update_is_the_kalman_formula() {
    let mut ekf = hand_made_filter();
    ekf.augment(0, &Vector2::new(8.0, 0.2)).unwrap();
    ekf.augment(1, &Vector2::new(12.0, -0.4)).unwrap();
    ekf.predict(
        &Bicycle::new(4.0).unwrap(),
        &Control { v: 2.0, g: 0.1 },
        0.5,
    );
    let x0 = DVector::from_column_slice(ekf.state());
    let p0 = dm(ekf.covariance());
    let z = [(0, Vector2::new(7.3, 0.25)), (1, Vector2::new(11.2, -0.5))];
    // Dense textbook update K = P Hᵀ S⁻¹, x + K ν, P − K S Kᵀ.
    let pose = ekf.pose();
    let mut h = DMatrix::zeros(4, 7);
    let mut nu = DVector::zeros(4);
    for (k, (id, zk)) in z.iter().enumerate() {
        let lm = ekf.landmark(*id).unwrap();
        let (dx, dy) = (lm.x - pose.x, lm.y - pose.y);
        let q = dx * dx + dy * dy;
        let d = q.sqrt();
        let c = 3 + 2 * id;
        h[(2 * k, 0)] = -dx / d;
        h[(2 * k, 1)] = -dy / d;
        h[(2 * k, c)] = dx / d;
        h[(2 * k, c + 1)] = dy / d;
        h[(2 * k + 1, 0)] = dy / q;
        h[(2 * k + 1, 1)] = -dx / q;
        h[(2 * k + 1, 2)] = -1.0;
        h[(2 * k + 1, c)] = -dy / q;
        h[(2 * k + 1, c + 1)] = dx / q;
        nu[2 * k] = zk[0] - d;
        nu[2 * k + 1] = metapf::num::wrap_angle(zk[1] - (dy.atan2(dx) - pose.z));
    }
    let mut rr = DMatrix::zeros(4, 4);
    rr.view_mut((0, 0), (2, 2)).copy_from(&r());
    rr.view_mut((2, 2), (2, 2)).copy_from(&r());
    let s = &h * &p0 * h.transpose() + rr;
    let k = &p0 * h.transpose() * s.clone().try_inverse().unwrap();
    let x1 = &x0 + &k * nu;
    let p1 = &p0 - &k * &s * k.transpose();
    ekf.update(&z).unwrap();
    let got_x = DVector::from_column_slice(ekf.state());
    let got_p = dm(ekf.covariance());
    assert!((got_x - x1).amax() < 1e-12);
    assert!((&got_p - &p1).amax() < 1e-12);
    assert_eq!(got_p, got_p.transpose());
    assert!(got_p.cholesky().is_some());
    assert!(ekf.update(&[(5, Vector2::new(1.0, 0.0))]).is_err());
}

/// The gate of `observe_nearest` is on the normalised innovation squared
/// `νᵀ S⁻¹ ν`, with `S = H P Hᵀ + R` written out densely over the whole
/// state (pose–landmark correlations included): in each of four directions
/// of the measurement space, a measurement at 0.97 of the gate is
/// associated and one at 1.03 of it is ignored (it is below the
/// new-landmark threshold).
#[test]
fn nearest_neighbour_gates_on_the_dense_innovation_covariance() {
    let mut ekf = hand_made_filter();
    ekf.augment(0, &Vector2::new(8.0, 0.9)).unwrap();
    ekf.augment(1, &Vector2::new(40.0, -2.0)).unwrap();
    ekf.predict(
        &Bicycle::new(4.0).unwrap(),
        &Control { v: 2.0, g: 0.1 },
        0.5,
    );
    let (pose, lm) = (ekf.pose(), ekf.landmark(0).unwrap());
    let (dx, dy) = (lm.x - pose.x, lm.y - pose.y);
    let q = dx * dx + dy * dy;
    let d = q.sqrt();
    let mut h = DMatrix::zeros(2, ekf.dim());
    for (j, v) in [(0, -dx / d), (1, -dy / d), (3, dx / d), (4, dy / d)] {
        h[(0, j)] = v;
    }
    for (j, v) in [
        (0, dy / q),
        (1, -dx / q),
        (2, -1.0),
        (3, -dy / q),
        (4, dx / q),
    ] {
        h[(1, j)] = v;
    }
    let mut rr = DMatrix::zeros(2, 2);
    rr.copy_from(&r());
    let s = &h * dm(ekf.covariance()) * h.transpose() + rr;
    let s_inv = s.clone().try_inverse().unwrap();
    let zhat = Vector2::new(d, metapf::num::wrap_angle(dy.atan2(dx) - pose.z));
    // The filter's own NIS and normalised distance are the dense ones.
    let z = zhat + Vector2::new(0.3, -0.02);
    let nu = DVector::from_column_slice((z - zhat).as_slice());
    let nis = (nu.transpose() * &s_inv * &nu)[0];
    let (got_nis, got_nd) = ekf.normalised_innovation(0, &z).unwrap();
    assert!((got_nis - nis).abs() < 1e-9 * nis, "{got_nis} vs {nis}");
    let nd = nis + s.determinant().ln();
    assert!((got_nd - nd).abs() < 1e-9 * nd.abs(), "{got_nd} vs {nd}");
    assert_eq!(ekf.normalised_innovation(7, &z), None, "no landmark 7");
    let gate = 9.21;
    for u in [(1.0, 0.0), (0.0, 1.0), (1.0, 0.2), (1.0, -0.2)] {
        let u = DVector::from_vec(vec![u.0, u.1]);
        let quad = (u.transpose() * &s_inv * &u)[0];
        for (share, matched) in [(0.97, 1.0), (1.03, 0.0)] {
            let t = (share * gate / quad).sqrt();
            let z = Measurement {
                range: zhat.x + t * u[0],
                bearing: zhat.y + t * u[1],
                id: None,
            };
            let n = ekf
                .clone()
                .observe_nearest(&[z], gate, 50.0, UpdateMode::Batch)
                .unwrap();
            assert_eq!(
                (n.matched, n.new, n.rejected),
                (matched, 0.0, 1.0 - matched),
                "direction {u:?} at {share} of the gate"
            );
        }
    }
}

/// The thresholds of `observe_nearest` are strict, at the filter's own NIS
/// to the bit: a measurement whose NIS equals the gate is not associated
/// (the next float above it is), and one whose smallest NIS equals the
/// new-landmark threshold is ignored, not a new landmark.
#[test]
fn nearest_neighbour_thresholds_are_strict() {
    let mut ekf = hand_made_filter();
    ekf.augment(0, &Vector2::new(8.0, 0.9)).unwrap();
    let z = Vector2::new(8.2, 0.93);
    let (nis, _) = ekf.normalised_innovation(0, &z).unwrap();
    let m = [Measurement {
        range: z.x,
        bearing: z.y,
        id: None,
    }];
    let counts = |gate: f64, new: f64| {
        let n = ekf
            .clone()
            .observe_nearest(&m, gate, new, UpdateMode::Batch)
            .unwrap();
        (n.matched, n.new, n.rejected)
    };
    assert_eq!(counts(nis, 1e6), (0.0, 0.0, 1.0), "NIS at the gate");
    assert_eq!(counts(nis.next_up(), 1e6), (1.0, 0.0, 0.0), "just inside");
    assert_eq!(
        counts(0.1, nis),
        (0.0, 0.0, 1.0),
        "NIS at the new-landmark threshold"
    );
    assert_eq!(counts(0.1, nis.next_down()), (0.0, 1.0, 0.0), "just beyond");
}

/// Of two candidates inside the gate, `observe_nearest` takes the one with
/// the smaller normalised distance `nis + ln det S`, not the smaller NIS;
/// between two equal ones, the first in the map. Each outcome is the
/// update with that landmark, to the bit.
#[test]
fn nearest_neighbour_ranks_by_normalised_distance_and_ties_go_to_the_first() {
    let m = |z: Vector2<f64>| Measurement {
        range: z.x,
        bearing: z.y,
        id: None,
    };
    let update = |ekf: &Ekf, id: usize, z: Vector2<f64>| {
        let mut e = ekf.clone();
        e.update(&[(id, z)]).unwrap();
        e.state().to_vec()
    };
    // Landmark 0 is seen five times, landmark 1 once, 0.3 m further on the
    // same bearing: 1's S is the larger, so a measurement between them can be
    // nearer 1 in NIS but nearer 0 in normalised distance.
    let mut ekf = hand_made_filter();
    let z0 = Vector2::new(8.0, 0.3);
    ekf.augment(0, &z0).unwrap();
    for _ in 0..5 {
        ekf.update(&[(0, z0)]).unwrap();
    }
    ekf.augment(1, &Vector2::new(8.3, 0.3)).unwrap();
    let z = (0..=300)
        .map(|k| Vector2::new(8.0 + 0.3 * k as f64 / 300.0, 0.3))
        .find(|z| {
            let (n0, d0) = ekf.normalised_innovation(0, z).unwrap();
            let (n1, d1) = ekf.normalised_innovation(1, z).unwrap();
            n1 < n0 && d0 < d1 && n0 < 9.21
        })
        .expect("a measurement nearer 1 in NIS and nearer 0 in distance");
    let mut e = ekf.clone();
    e.observe_nearest(&[m(z)], 9.21, 50.0, UpdateMode::Batch)
        .unwrap();
    assert_eq!(e.state(), &update(&ekf, 0, z)[..], "associated with 0");
    assert_ne!(update(&ekf, 0, z), update(&ekf, 1, z));

    // Two landmarks from the same measurement at the same pose are equal to
    // the bit: the first one takes the measurement.
    let mut ekf = hand_made_filter();
    ekf.augment(0, &z0).unwrap();
    ekf.augment(1, &z0).unwrap();
    let z = z0 + Vector2::new(0.05, 0.001);
    assert_eq!(
        ekf.normalised_innovation(0, &z),
        ekf.normalised_innovation(1, &z)
    );
    let mut e = ekf.clone();
    e.observe_nearest(&[m(z)], 9.21, 50.0, UpdateMode::Batch)
        .unwrap();
    assert_eq!(e.state(), &update(&ekf, 0, z)[..], "the tie goes to 0");
    assert_ne!(update(&ekf, 0, z), update(&ekf, 1, z));
}

/// A measurement noise that is not symmetric positive definite is refused,
/// with the field named.
#[test]
fn a_measurement_noise_that_is_not_positive_definite_is_refused() {
    let pv = Matrix3::identity() * 0.01;
    let q = Matrix2::identity() * 0.01;
    for bad in [
        Matrix2::zeros(),
        Matrix2::new(0.01, 0.0, 0.0, -1e-4),
        Matrix2::new(0.01, 0.005, 0.0, 1e-4),
    ] {
        let err = Ekf::new(Pose::zeros(), pv, q, bad).unwrap_err().to_string();
        assert!(err.contains("measurement noise R"), "{err}");
    }
    assert!(Ekf::new(Pose::zeros(), pv, q, r()).is_ok());
}

/// `run_ekf_associating` over a part of the built-in loop: with known
/// association its landmarks are indexed by the true map (unseen ones
/// `None`) and every measurement of a seen id is matched; with unknown
/// association they are the filter's own, every one created; and a run
/// shorter than one checkpoint interval is not checked for definiteness
/// (one scan before any motion leaves the pose block of `P` zero).
#[test]
fn run_ekf_associating_indexes_and_counts_its_landmarks() {
    use metapf::slam::association::Association;
    use metapf::slam::estimators::ekf::run_ekf_associating;
    let log = truncate(
        simulate(&Map::builtin(), &SimConfig::paper(), 5).unwrap(),
        300,
    );
    let opts = EkfOptions::default();
    let known = run_ekf_associating(&log, &opts, &Association::Known).unwrap();
    let map = log.landmarks.as_ref().unwrap().len();
    let seen = known.landmarks.iter().flatten().count();
    assert_eq!(known.landmarks.len(), map);
    assert!(seen > 0 && seen < map, "{seen} of {map} seen");
    let measurements: usize = log
        .events
        .iter()
        .map(|e| match e {
            Event::Observe { z } => z.len(),
            Event::Control { .. } => 0,
        })
        .sum();
    let c = known.association;
    assert_eq!(
        (c.measurements, c.new, c.matched, c.rejected),
        (
            measurements as f64,
            seen as f64,
            (measurements - seen) as f64,
            0.0
        )
    );
    let unknown = run_ekf_associating(&log, &opts, &Association::unknown()).unwrap();
    let created = unknown.association.new as usize;
    assert!(created > 0);
    assert_eq!(unknown.landmarks.len(), created);
    assert!(unknown.landmarks.iter().all(Option::is_some));

    let first = log
        .events
        .iter()
        .position(|e| matches!(e, Event::Observe { .. }))
        .unwrap();
    let short = SlamLog {
        events: vec![log.events[first].clone()],
        truth: Vec::new(),
        ..log.clone()
    };
    for association in [Association::Known, Association::unknown()] {
        run_ekf_associating(&short, &opts, &association).unwrap();
    }
}

#[test]
fn bad_logs_give_clear_errors() {
    let log = truncate(
        simulate(&Map::builtin(), &SimConfig::paper(), 1).unwrap(),
        100,
    );
    let k = log
        .events
        .iter()
        .position(|e| matches!(e, Event::Observe { z } if !z.is_empty()))
        .unwrap();
    let mut bad = log.clone();
    if let Event::Observe { z } = &mut bad.events[k] {
        z[0].range = f64::NAN;
    }
    let e = run_ekf(&bad).unwrap_err();
    assert!(matches!(e, Error::InvalidInput { .. }));
    assert!(
        e.to_string().contains(&format!("event {k}")) && e.to_string().contains("NaN"),
        "{e}"
    );

    let mut bad = log.clone();
    bad.events[0] = Event::Control {
        dt: 0.05,
        u: Control {
            v: 1.0,
            g: f64::INFINITY,
        },
    };
    let e = run_ekf(&bad).unwrap_err().to_string();
    assert!(e.contains("control at event 0"), "{e}");

    let mut no_ids = log.clone();
    if let Event::Observe { z } = &mut no_ids.events[k] {
        z[0] = Measurement { id: None, ..z[0] };
    }
    let e = run_ekf(&no_ids).unwrap_err().to_string();
    assert!(
        e.contains(&format!("measurement 0 at event {k}")) && e.contains("known data association"),
        "{e}"
    );
}

#[test]
fn ekf_covariance_is_positive_definite_once_noise_has_entered_every_direction() {
    let r = Matrix2::new(0.01, 0.0, 0.0, 0.0003);
    let mut ekf = Ekf::new(
        Pose::zeros(),
        Matrix3::zeros(),
        Matrix2::identity() * 1e-3,
        r,
    )
    .unwrap();
    // zero initial covariance: not definite; one control step at heading 0
    // (Gu Q Guᵀ, rank 2) still not
    assert!(ekf.check_covariance().is_err());
    let model = Bicycle::new(4.0).unwrap();
    ekf.predict(&model, &Control { v: 1.0, g: 0.3 }, 1.0);
    assert!(ekf.check_covariance().is_err());
    // a second step from the new heading fills the third direction
    ekf.predict(&model, &Control { v: 1.0, g: 0.3 }, 1.0);
    ekf.check_covariance().unwrap();
    let z = Vector2::new(10.0, 0.2);
    ekf.augment(3, &z).unwrap();
    ekf.update(&[(3, z)]).unwrap();
    ekf.check_covariance().unwrap();
    // a whole simulated run passes its checkpoints and the final check
    let log = simulate(&Map::builtin(), &SimConfig::paper(), 2).unwrap();
    run_ekf(&log).unwrap();
}

/// Unknown association (Bailey's `data_associate`): a re-observation
/// inside the gate updates its landmark, a measurement far from every
/// landmark creates one, one in between is ignored.
#[test]
fn nearest_neighbour_associates_gates_and_creates() {
    use metapf::slam::association::Association;
    let m = |range: f64, bearing: f64| Measurement {
        range,
        bearing,
        id: None,
    };
    let mut ekf = Ekf::new(
        Pose::zeros(),
        Matrix3::zeros(),
        Matrix2::identity() * 1e-3,
        r(),
    )
    .unwrap();
    // first scan: nothing in the map, both measurements are new
    let n = ekf
        .observe_nearest(&[m(10.0, 0.0), m(10.0, 1.0)], 9.21, 50.0, UpdateMode::Batch)
        .unwrap();
    assert_eq!(
        (n.new, n.matched, n.rejected, ekf.num_landmarks()),
        (2.0, 0.0, 0.0, 2)
    );
    let before = ekf.landmark_covariance(0).unwrap();
    // a re-observation close to landmark 0: associated, no new landmark,
    // and its covariance shrinks
    let n = ekf
        .observe_nearest(&[m(10.05, 0.002)], 9.21, 50.0, UpdateMode::Batch)
        .unwrap();
    assert_eq!(
        (n.new, n.matched, n.rejected, ekf.num_landmarks()),
        (0.0, 1.0, 0.0, 2)
    );
    assert!(ekf.landmark_covariance(0).unwrap().trace() < before.trace());
    // far from both (nis > 50): a new landmark with the next id
    let n = ekf
        .observe_nearest(&[m(30.0, -1.0)], 9.21, 50.0, UpdateMode::Batch)
        .unwrap();
    assert_eq!(
        (n.new, n.matched, ekf.landmark_ids()),
        (1.0, 0.0, &[0, 1, 2][..])
    );
    // between the gate and the new-landmark threshold: ignored
    let cov = ekf.landmark_covariance(0).unwrap();
    let s = cov[(0, 0)] + r()[(0, 0)];
    let dr = (20.0 * s).sqrt(); // nis ≈ 20 in range alone
    let state = ekf.state().to_vec();
    let n = ekf
        .observe_nearest(&[m(10.0 + dr, 0.0)], 9.21, 50.0, UpdateMode::Batch)
        .unwrap();
    assert_eq!(
        (n.new, n.matched, n.rejected, ekf.num_landmarks()),
        (0.0, 0.0, 1.0, 3)
    );
    assert_eq!(ekf.state(), &state[..], "not associated either");

    // a whole simulated run: close to the known-association result, and
    // the map about the true one
    let log = simulate(&Map::builtin(), &SimConfig::paper(), 3).unwrap();
    let known = run_ekf(&log).unwrap();
    let unknown = metapf::slam::estimators::ekf::run_ekf_associating(
        &log,
        &EkfOptions::default(),
        &Association::unknown(),
    )
    .unwrap();
    let rmse = |out: &metapf::slam::estimators::ekf::EkfOutput| {
        (out.estimates
            .iter()
            .zip(&log.truth)
            .map(|(e, f)| (e.xy() - f.xy).norm_squared())
            .sum::<f64>()
            / log.truth.len() as f64)
            .sqrt()
    };
    let (rk, ru) = (rmse(&known), rmse(&unknown));
    assert!(ru < 2.0 * rk + 0.5, "unknown {ru} vs known {rk}");
    let truth = log.landmarks.as_ref().unwrap().len();
    let mapped = unknown.landmarks.iter().flatten().count();
    assert!(
        mapped >= truth * 8 / 10 && mapped <= truth * 3 / 2,
        "{mapped} landmarks for {truth}"
    );
    // known association through the new entry point is the old one, bit for bit
    let again = metapf::slam::estimators::ekf::run_ekf_associating(
        &log,
        &EkfOptions::default(),
        &Association::Known,
    )
    .unwrap();
    assert_eq!(again, known);
}

/// `run` accepts EKF-SLAM with unknown association (it used to refuse it).
#[test]
fn run_takes_ekf_slam_with_unknown_association() {
    use metapf::slam::association::Association;
    use metapf::slam::config::{Algorithm, SlamConfig};
    use metapf::slam::run::run;
    let log = truncate(
        simulate(&Map::builtin(), &SimConfig::paper(), 5).unwrap(),
        2000,
    );
    let cfg = SlamConfig {
        association: Association::unknown(),
        ..SlamConfig::default()
    };
    let r = run(&Algorithm::EkfSlam, &log, &cfg).unwrap();
    assert!(r.robot_rmse.is_finite() && r.landmark_rmse.is_finite());
    assert!(r.map_size > 0);
}
