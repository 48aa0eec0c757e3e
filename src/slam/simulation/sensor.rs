//! The range-bearing sensor: `z = [range, bearing]` of a point landmark seen
//! from a pose, its Jacobians, and its inverse (landmark initialisation).

use super::vehicle::Pose;
use crate::num::wrap_angle;
use nalgebra::{Matrix2, Matrix2x3, Vector2};

/// The noise-free observation `[r, b]` of landmark `lm` from `pose`:
/// `r = |lm - xy|`, `b = atan2(dy, dx) - φ` (wrapped to (-π, π]).
///
/// ```
/// use metapf::slam::simulation::sensor::observe;
/// use metapf::slam::simulation::vehicle::Pose;
/// use nalgebra::Vector2;
/// let z = observe(&Pose::new(0.0, 0.0, 0.0), &Vector2::new(3.0, 4.0));
/// assert!((z[0] - 5.0).abs() < 1e-15);
/// assert!((z[1] - (4.0f64).atan2(3.0)).abs() < 1e-15);
/// ```
pub fn observe(pose: &Pose, lm: &Vector2<f64>) -> Vector2<f64> {
    let dx = lm.x - pose.x;
    let dy = lm.y - pose.y;
    Vector2::new(dx.hypot(dy), wrap_angle(dy.atan2(dx) - pose.z))
}

/// `(Hv, Hf)`: the Jacobians of [`observe`] with respect to the pose (2×3)
/// and to the landmark (2×2). Undefined (non-finite) when the landmark is at
/// the vehicle's position.
pub fn observe_jacobians(pose: &Pose, lm: &Vector2<f64>) -> (Matrix2x3<f64>, Matrix2<f64>) {
    let dx = lm.x - pose.x;
    let dy = lm.y - pose.y;
    let d2 = dx * dx + dy * dy;
    let d = d2.sqrt();
    #[rustfmt::skip]
    let hv = Matrix2x3::new(
        -dx / d, -dy / d, 0.0,
        dy / d2, -dx / d2, -1.0,
    );
    #[rustfmt::skip]
    let hf = Matrix2::new(
        dx / d, dy / d,
        -dy / d2, dx / d2,
    );
    (hv, hf)
}

/// The landmark position that produces observation `z = [r, b]` from `pose`:
/// `[x + r cos(φ+b), y + r sin(φ+b)]`.
pub fn inverse_observe(pose: &Pose, z: &Vector2<f64>) -> Vector2<f64> {
    let a = pose.z + z[1];
    Vector2::new(pose.x + z[0] * a.cos(), pose.y + z[0] * a.sin())
}

/// The Jacobians of [`inverse_observe`]: `(∂lm/∂pose` (2×3), `∂lm/∂z` (2×2)`)`.
/// A new landmark's covariance is `Jz R Jzᵀ` (+ `Jp Pv Jpᵀ` when the pose is
/// uncertain).
pub fn inverse_jacobians(pose: &Pose, z: &Vector2<f64>) -> (Matrix2x3<f64>, Matrix2<f64>) {
    let a = pose.z + z[1];
    let (s, c) = a.sin_cos();
    let r = z[0];
    #[rustfmt::skip]
    let jp = Matrix2x3::new(
        1.0, 0.0, -r * s,
        0.0, 1.0, r * c,
    );
    #[rustfmt::skip]
    let jz = Matrix2::new(
        c, -r * s,
        s, r * c,
    );
    (jp, jz)
}

/// The innovation `z - ẑ` with the bearing difference wrapped to (-π, π].
pub fn innovation(z: &Vector2<f64>, zhat: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(z[0] - zhat[0], wrap_angle(z[1] - zhat[1]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Vector3;

    const CASES: [(f64, f64, f64, f64, f64); 4] = [
        (0.0, 0.0, 0.0, 3.0, 4.0),
        (1.0, -2.0, 2.8, -7.0, -1.5),
        (-3.0, 5.0, -3.1, -20.0, 4.9),
        (10.0, 10.0, 1.2, 9.0, 25.0),
    ];

    #[test]
    fn observe_jacobians_match_central_differences() {
        let h = 1e-6;
        for &(x, y, phi, lx, ly) in &CASES {
            let p = Pose::new(x, y, phi);
            let lm = Vector2::new(lx, ly);
            let (hv, hf) = observe_jacobians(&p, &lm);
            for j in 0..3 {
                let mut e = Vector3::zeros();
                e[j] = h;
                let d = innovation(&observe(&(p + e), &lm), &observe(&(p - e), &lm)) / (2.0 * h);
                for i in 0..2 {
                    assert_relative_eq!(hv[(i, j)], d[i], epsilon = 1e-7);
                }
            }
            for j in 0..2 {
                let mut e = Vector2::zeros();
                e[j] = h;
                let d = innovation(&observe(&p, &(lm + e)), &observe(&p, &(lm - e))) / (2.0 * h);
                for i in 0..2 {
                    assert_relative_eq!(hf[(i, j)], d[i], epsilon = 1e-7);
                }
            }
        }
    }

    #[test]
    fn inverse_jacobians_match_central_differences() {
        let h = 1e-6;
        for &(x, y, phi, lx, ly) in &CASES {
            let p = Pose::new(x, y, phi);
            let z = observe(&p, &Vector2::new(lx, ly));
            let (jp, jz) = inverse_jacobians(&p, &z);
            for j in 0..3 {
                let mut e = Vector3::zeros();
                e[j] = h;
                let d = (inverse_observe(&(p + e), &z) - inverse_observe(&(p - e), &z)) / (2.0 * h);
                for i in 0..2 {
                    assert_relative_eq!(jp[(i, j)], d[i], epsilon = 1e-7);
                }
            }
            for j in 0..2 {
                let mut e = Vector2::zeros();
                e[j] = h;
                let d = (inverse_observe(&p, &(z + e)) - inverse_observe(&p, &(z - e))) / (2.0 * h);
                for i in 0..2 {
                    assert_relative_eq!(jz[(i, j)], d[i], epsilon = 1e-7);
                }
            }
        }
    }

    #[test]
    fn inverse_observe_round_trips() {
        for &(x, y, phi, lx, ly) in &CASES {
            let p = Pose::new(x, y, phi);
            let lm = Vector2::new(lx, ly);
            let z = observe(&p, &lm);
            assert!(z[1] > -std::f64::consts::PI && z[1] <= std::f64::consts::PI);
            assert_relative_eq!(inverse_observe(&p, &z), lm, epsilon = 1e-12);
            let z2 = observe(&p, &inverse_observe(&p, &z));
            assert_relative_eq!(innovation(&z2, &z), Vector2::zeros(), epsilon = 1e-12);
        }
    }

    #[test]
    fn innovation_wraps_bearing() {
        let nu = innovation(&Vector2::new(1.0, 3.1), &Vector2::new(0.5, -3.1));
        assert_relative_eq!(nu[0], 0.5);
        assert_relative_eq!(nu[1], 6.2 - 2.0 * std::f64::consts::PI, epsilon = 1e-12);
    }
}
