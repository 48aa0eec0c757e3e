//! Independent oracles for the EKF-SLAM update: a dense textbook Kalman
//! update (`K = P Hᵀ S⁻¹`, Joseph covariance, `H` from central differences
//! of the observation function) against the filter's Cholesky form, for the
//! batch and the sequential update; and the sequential update against the
//! batch one on the same data (they agree to first order in the step).

use metapf::num::wrap_angle;
use metapf::slam::estimators::ekf::{Ekf, UpdateMode};
use metapf::slam::log::Measurement;
use metapf::slam::simulation::sensor::observe;
use metapf::slam::simulation::vehicle::{Bicycle, Control, Pose};
use nalgebra::{DMatrix, DVector, Matrix2, Matrix3, Vector2};

fn state(ekf: &Ekf) -> (DVector<f64>, DMatrix<f64>) {
    let c = ekf.covariance();
    let n = ekf.dim();
    (
        DVector::from_column_slice(ekf.state()),
        DMatrix::from_fn(n, n, |i, j| c[(i, j)]),
    )
}

/// The stacked observation of the landmarks in slots `slots` from state `x`.
fn h_of(x: &DVector<f64>, slots: &[usize]) -> DVector<f64> {
    let pose = Pose::new(x[0], x[1], x[2]);
    let mut out = DVector::zeros(2 * slots.len());
    for (k, &s) in slots.iter().enumerate() {
        let z = observe(&pose, &Vector2::new(x[3 + 2 * s], x[4 + 2 * s]));
        out[2 * k] = z[0];
        out[2 * k + 1] = z[1];
    }
    out
}

/// `a − b` of stacked observations, bearings wrapped.
fn obs_diff(a: &DVector<f64>, b: &DVector<f64>) -> DVector<f64> {
    DVector::from_fn(a.len(), |i, _| {
        if i % 2 == 1 {
            wrap_angle(a[i] - b[i])
        } else {
            a[i] - b[i]
        }
    })
}

/// Textbook EKF update of `(x, P)` with the measurements `z` of slots
/// `slots`: numeric `H`, `S = H P Hᵀ + R`, `K = P Hᵀ S⁻¹`, `x + K ν`,
/// `(I − K H) P (I − K H)ᵀ + K R Kᵀ`.
fn textbook(
    x: &DVector<f64>,
    p: &DMatrix<f64>,
    slots: &[usize],
    z: &[Vector2<f64>],
    r: &Matrix2<f64>,
) -> (DVector<f64>, DMatrix<f64>) {
    let n = x.len();
    let d = 2 * slots.len();
    let eps = 1e-6;
    let mut h = DMatrix::zeros(d, n);
    for j in 0..n {
        let mut e = DVector::zeros(n);
        e[j] = eps;
        let col = obs_diff(&h_of(&(x + &e), slots), &h_of(&(x - &e), slots)) / (2.0 * eps);
        h.set_column(j, &col);
    }
    let mut rr = DMatrix::zeros(d, d);
    let mut zz = DVector::zeros(d);
    for k in 0..slots.len() {
        rr.view_mut((2 * k, 2 * k), (2, 2)).copy_from(r);
        zz[2 * k] = z[k][0];
        zz[2 * k + 1] = z[k][1];
    }
    let nu = obs_diff(&zz, &h_of(x, slots));
    let s = &h * p * h.transpose() + &rr;
    let k = p * h.transpose() * s.try_inverse().unwrap();
    let ikh = DMatrix::identity(n, n) - &k * &h;
    let mut x1 = x + &k * nu;
    x1[2] = wrap_angle(x1[2]);
    let p1 = &ikh * p * ikh.transpose() + &k * rr * k.transpose();
    (x1, p1)
}

/// A filter with a correlated pose covariance, three landmarks and one
/// prediction step (so pose and landmarks are cross-correlated), its noise
/// scaled by `scale²`; and a scan of all three landmarks from a pose off the
/// estimate (innovations of order `scale`).
fn setup(scale: f64) -> (Ekf, Vec<Measurement>, Matrix2<f64>) {
    let s2 = scale * scale;
    let r = Matrix2::new(0.04, 0.002, 0.002, 0.003) * s2;
    let q = Matrix2::new(0.09, 0.0, 0.0, 0.003) * s2;
    let p0 = Matrix3::new(0.3, 0.05, 0.01, 0.05, 0.2, -0.01, 0.01, -0.01, 0.01) * s2;
    let mut ekf = Ekf::new(Pose::new(1.0, 2.0, 0.4), p0, q, r).unwrap();
    let lms = [
        Vector2::new(11.0, 6.0),
        Vector2::new(-3.0, 12.0),
        Vector2::new(8.0, -7.0),
    ];
    for (id, m) in lms.iter().enumerate() {
        ekf.augment(10 + id, &observe(&ekf.pose(), m)).unwrap();
    }
    ekf.predict(
        &Bicycle::new(4.0).unwrap(),
        &Control { v: 3.0, g: 0.1 },
        0.5,
    );
    let truth = ekf.pose() + nalgebra::Vector3::new(0.5, -0.4, 0.05) * scale;
    let z = lms
        .iter()
        .enumerate()
        .map(|(id, m)| {
            let m = m + Vector2::new(0.3, -0.2) * scale * (id as f64 - 1.0);
            let zk = observe(&truth, &m);
            Measurement {
                range: zk[0],
                bearing: zk[1],
                id: Some(10 + id),
            }
        })
        .collect();
    (ekf, z, r)
}

fn assert_close(a: &(DVector<f64>, DMatrix<f64>), b: &(DVector<f64>, DMatrix<f64>), what: &str) {
    let dx = (&a.0 - &b.0).amax();
    let dp = (&a.1 - &b.1).amax() / b.1.amax();
    assert!(dx < 1e-7, "{what}: state differs by {dx}\n{}\n{}", a.0, b.0);
    assert!(dp < 1e-7, "{what}: covariance differs by {dp} (relative)");
}

#[test]
fn batch_update_equals_the_textbook_kalman_update() {
    let (mut ekf, z, r) = setup(1.0);
    let before = state(&ekf);
    let zs: Vec<Vector2<f64>> = z.iter().map(|m| m.z()).collect();
    let expect = textbook(&before.0, &before.1, &[0, 1, 2], &zs, &r);
    ekf.observe(&z, UpdateMode::Batch).unwrap();
    let got = state(&ekf);
    assert!(
        (&expect.0 - &before.0).norm() > 0.1,
        "the update must move the state"
    );
    assert_close(&got, &expect, "batch");
}

#[test]
fn sequential_update_equals_textbook_updates_one_by_one() {
    let (mut ekf, z, r) = setup(1.0);
    let mut expect = state(&ekf);
    for (k, m) in z.iter().enumerate() {
        expect = textbook(&expect.0, &expect.1, &[k], &[m.z()], &r);
    }
    ekf.observe(&z, UpdateMode::Sequential).unwrap();
    assert_close(&state(&ekf), &expect, "sequential");
}

/// `|x_seq − x_batch| / |x_batch − x_prior|` on the case scaled by `scale`.
fn seq_vs_batch(scale: f64) -> f64 {
    let (prior, z, _) = setup(scale);
    let (mut batch, mut seq) = (prior.clone(), prior.clone());
    batch.observe(&z, UpdateMode::Batch).unwrap();
    seq.observe(&z, UpdateMode::Sequential).unwrap();
    let (x0, xb, xs) = (state(&prior).0, state(&batch).0, state(&seq).0);
    let pb = state(&batch).1;
    let ps = state(&seq).1;
    // covariances agree to first order as well
    let dp = (&ps - &pb).amax() / pb.amax();
    assert!(
        dp < 0.5 * scale,
        "scale {scale}: covariances differ by {dp}"
    );
    (xs - &xb).norm() / (xb - x0).norm()
}

#[test]
fn sequential_and_batch_agree_to_first_order() {
    // For a linear observation the two are identical; re-linearising after
    // each landmark changes the result by a term of second order in the
    // step. Shrinking noise and innovations by 10 shrinks the step by 10
    // and so the relative disagreement by about 10 (measured: 0.31, 0.044,
    // 0.0045 at scales 1, 0.1, 0.01). A sequential update that skipped
    // landmarks, or did nothing, would disagree by O(1) at every scale.
    let mid = seq_vs_batch(0.1);
    let small = seq_vs_batch(0.01);
    assert!(mid < 0.1, "relative disagreement {mid} at scale 0.1");
    assert!(small < 0.01, "relative disagreement {small} at scale 0.01");
    assert!(small < 0.2 * mid, "not first order: {mid} -> {small}");
}
