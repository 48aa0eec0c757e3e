//! Normalised estimation error squared: `eᵀ P⁻¹ e`.
//!
//! For a consistent filter the NEES of a `d`-dimensional state is χ²(d)
//! distributed (mean `d`).

use nalgebra::{Matrix2, Matrix3, SMatrix, SVector, Vector2, Vector3};

/// `eᵀ P⁻¹ e` by a Cholesky factorisation of `P`; `None` (undefined) when
/// `P` is not numerically positive definite or the result is not finite.
///
/// The χ²(D) statistic needs a full-rank `P`. A rank-deficient `P` (for
/// example the pose covariance one control step after a start with zero
/// covariance at heading 0: `Gu Q Guᵀ` has rank 2, its `y` and `φ` rows
/// being proportional) can still pass a Cholesky factorisation by the sign
/// of a rounding error, with a pivot of ~1e-23 beside diagonal entries of
/// ~1e-5 and a meaningless NEES. So a pivot `L_ii²` that cancels to rounding
/// level, `L_ii² ≤ D·ε·P_ii`, counts as singular: the NEES is undefined
/// there, whatever the rounding did.
pub fn nees<const D: usize>(e: &SVector<f64, D>, p: &SMatrix<f64, D, D>) -> Option<f64> {
    let sym = (p + p.transpose()) * 0.5;
    let chol = sym.cholesky()?;
    let l = chol.l_dirty();
    let tol = D as f64 * f64::EPSILON;
    if (0..D).any(|i| l[(i, i)] * l[(i, i)] <= tol * sym[(i, i)]) {
        return None;
    }
    let y = chol.l().solve_lower_triangular(e)?;
    let v = y.norm_squared();
    v.is_finite().then_some(v)
}

/// NEES of a pose error `[ex, ey, eφ]` (the heading error must already be
/// wrapped to (−π, π]).
pub fn nees3(e: &Vector3<f64>, p: &Matrix3<f64>) -> Option<f64> {
    nees(e, p)
}

/// NEES of a position error `[ex, ey]`.
pub fn nees2(e: &Vector2<f64>, p: &Matrix2<f64>) -> Option<f64> {
    nees(e, p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nees_of_diagonal_and_correlated() {
        let p = Matrix2::new(4.0, 0.0, 0.0, 9.0);
        let v = nees2(&Vector2::new(2.0, 3.0), &p).unwrap();
        assert!((v - 2.0).abs() < 1e-12);
        // correlated: P⁻¹ = [[3, −2], [−2, 4]] / 8, e = (1, 2) → 11/8
        let c = nees2(&Vector2::new(1.0, 2.0), &Matrix2::new(4.0, 2.0, 2.0, 3.0)).unwrap();
        assert!((c - 11.0 / 8.0).abs() < 1e-14);
        assert!(nees2(&Vector2::new(1.0, 0.0), &Matrix2::zeros()).is_none());
    }

    #[test]
    fn rank_deficient_covariance_is_undefined_whatever_the_rounding() {
        // rank 2 with the null direction (0, 1, -4)/√17; a rounding-level
        // perturbation along it keeps Cholesky alive (pivot ~1e-23)
        let g = nalgebra::Matrix3x2::new(1e-3, 0.0, 0.0, 4e-3, 0.0, 1e-3);
        let n = Vector3::new(0.0, 1.0, -4.0).normalize();
        let e = Vector3::new(1e-3, 4e-3, 1e-3);
        for eps in [1e-23, 0.0, -1e-23] {
            let p = g * g.transpose() + n * n.transpose() * eps;
            assert!(nees3(&e, &p).is_none(), "eps {eps}");
        }
        // The rule at its edge, with every step exact in binary: P = L Lᵀ,
        // L = [[1, 0, 0], [1, 1, 0], [1, 1, √δ]], so Cholesky's last pivot
        // is L₃₃² = δ beside P₃₃ = 2 + δ; undefined when δ ≤ 3ε(2 + δ),
        // i.e. at δ = 2⁻⁵⁰ (1 against 1.5 in units of 2⁻⁵⁰); defined at 2⁻⁴⁹ (2 against 1.5)
        let edge = |delta: f64| Matrix3::new(1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 1.0, 2.0, 2.0 + delta);
        let e = Vector3::new(1.0, 0.0, 0.0);
        assert!(nees3(&e, &edge(2f64.powi(-50))).is_none());
        // L y = e gives y = (1, −1, 0): the NEES is |y|² = 2, exactly
        assert_eq!(nees3(&e, &edge(2f64.powi(-49))), Some(2.0));
        // a well-conditioned but tiny covariance stays defined
        let p = Matrix3::identity() * 1e-20;
        assert!((nees3(&Vector3::new(1e-10, 0.0, 0.0), &p).unwrap() - 1.0).abs() < 1e-12);
    }
}
