//! Error metrics against values computed by hand: RMSE on errors of
//! different sizes (so that it differs from the mean and the maximum
//! absolute error), and NEES with full, correlated covariances (so that a
//! diagonal-only or transposed solve gives a different number).

use metapf::metrics::{nees2, nees3, positioning_error, rmse};
use metapf::slam::estimators::ekf::EkfOutput;
use metapf::slam::log::Fix;
use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};
use std::f64::consts::PI;

#[test]
fn rmse_is_the_root_of_the_mean_square() {
    // (9 + 16 + 1 + 0 + 4) / 5 = 6; mean |e| = 2, max |e| = 4
    let e = [3.0, -4.0, 1.0, 0.0, 2.0];
    assert!((rmse(e.into_iter()) - 6f64.sqrt()).abs() < 1e-15);
    // order and sign do not matter, the count does
    assert!((rmse([0.0, 2.0, 1.0, -4.0, 3.0].into_iter()) - 6f64.sqrt()).abs() < 1e-15);
    assert!((rmse([3.0, -4.0].into_iter()) - 12.5f64.sqrt()).abs() < 1e-15);
    assert_eq!(rmse([-7.0].into_iter()), 7.0);
}

#[test]
fn positioning_error_is_eq_22() {
    let pe = positioning_error(&Vector2::new(1.0, -5.0), &Vector2::new(4.0, -1.0));
    assert_eq!(pe, [3.0, 4.0, 5.0]);
}

#[test]
fn nees_uses_the_full_covariance() {
    // P⁻¹ = [[3, −2], [−2, 4]] / 8, e = (1, 2): (3 − 8 + 16) / 8 = 11/8
    let p = Matrix2::new(4.0, 2.0, 2.0, 3.0);
    let v = nees2(&Vector2::new(1.0, 2.0), &p).unwrap();
    assert!((v - 11.0 / 8.0).abs() < 1e-14, "{v}");
    // diag-only would give 1/4 + 4/3; the sign of the correlation matters
    let v2 = nees2(&Vector2::new(1.0, -2.0), &p).unwrap();
    assert!((v2 - 27.0 / 8.0).abs() < 1e-14, "{v2}");
    // P = tridiag(1, 2, 1), det 4, adj = [[3,−2,1],[−2,4,−2],[1,−2,3]];
    // e = (1, −1, 2): eᵀ adj e / 4 = 35 / 4
    let p3 = Matrix3::new(2.0, 1.0, 0.0, 1.0, 2.0, 1.0, 0.0, 1.0, 2.0);
    let v3 = nees3(&Vector3::new(1.0, -1.0, 2.0), &p3).unwrap();
    assert!((v3 - 35.0 / 4.0).abs() < 1e-13, "{v3}");
    // not positive definite: no value
    let indefinite = Matrix2::new(1.0, 2.0, 2.0, 1.0);
    assert!(nees2(&Vector2::new(1.0, 0.0), &indefinite).is_none());
}

#[test]
fn ekf_output_nees_wraps_the_heading_and_uses_p_vv() {
    let p3 = Matrix3::new(2.0, 1.0, 0.0, 1.0, 2.0, 1.0, 0.0, 1.0, 2.0);
    let out = EkfOutput {
        estimates: vec![Vector3::new(1.0, 2.0, 3.1), Vector3::new(1.0, 2.0, 3.1)],
        pose_covariances: vec![p3, p3],
        path: Vec::new(),
        landmarks: Vec::new(),
        landmark_covariances: Vec::new(),
        association: Default::default(),
    };
    let truth = [
        Fix {
            after_event: 0,
            xy: Vector2::new(2.0, 1.0),
            heading: Some(-3.1),
        },
        Fix {
            after_event: 1,
            xy: Vector2::new(2.0, 1.0),
            heading: None,
        },
    ];
    let n = out.nees(&truth);
    // e = (1, −1, δ), δ = wrap(−3.1 − 3.1) = 2π − 6.2:
    // eᵀ adj e / 4 = (3 + 4 + 3δ² + 4 + 2δ + 4δ) / 4
    let d = 2.0 * PI - 6.2;
    let expect = (11.0 + 6.0 * d + 3.0 * d * d) / 4.0;
    assert!(
        (n[0].unwrap() - expect).abs() < 1e-12,
        "{:?} vs {expect}",
        n[0]
    );
    // no heading: the position block [[2, 1], [1, 2]], e = (1, −1):
    // P⁻¹ = [[2, −1], [−1, 2]] / 3 → (2 + 2 + 2) / 3 = 2
    assert!((n[1].unwrap() - 2.0).abs() < 1e-12, "{:?}", n[1]);
}
