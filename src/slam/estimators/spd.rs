//! Covariance health: whether a covariance a filter carries is still
//! symmetric positive definite (finite, symmetric, and a Cholesky
//! factorisation exists). FastSLAM checks every landmark covariance of every
//! particle and EKF-SLAM its full covariance `P` every [`CHECK_EVERY`]
//! observation epochs and at the end of a run, so that a covariance that
//! lost definiteness stops the run with an error instead of turning into a
//! silent NaN later.

use faer::{MatRef, Side};
use nalgebra::SMatrix;

/// Observation epochs between two checkpoints of a run.
pub const CHECK_EVERY: u32 = 100;

/// Largest accepted asymmetry, relative: `|P_ij − P_ji| ≤ SYMMETRY_TOL ·
/// sqrt(|P_ii P_jj|)`.
pub const SYMMETRY_TOL: f64 = 1e-9;

/// Finite entries and symmetry of the `n × n` matrix with entries `p(i, j)`.
fn entries(n: usize, p: impl Fn(usize, usize) -> f64) -> Result<(), String> {
    for i in 0..n {
        for j in 0..=i {
            let (a, b) = (p(i, j), p(j, i));
            if !a.is_finite() || !b.is_finite() {
                return Err(format!("entry ({i}, {j}) is not finite ({a}, {b})"));
            }
            let scale = (p(i, i) * p(j, j)).abs().sqrt();
            if (a - b).abs() > SYMMETRY_TOL * scale {
                return Err(format!(
                    "not symmetric: P[{i},{j}] = {a:e}, P[{j},{i}] = {b:e}"
                ));
            }
        }
    }
    Ok(())
}

/// Checks that a small covariance is symmetric positive definite; the error
/// says what fails.
///
/// ```
/// use metapf::slam::estimators::spd::check_spd;
/// use nalgebra::Matrix2;
/// assert!(check_spd(&Matrix2::new(2.0, 1.0, 1.0, 2.0)).is_ok());
/// assert!(check_spd(&Matrix2::new(1.0, 1.0, 1.0, 1.0)).is_err()); // singular
/// assert!(check_spd(&Matrix2::new(1.0, 0.5, 0.0, 1.0)).is_err()); // asymmetric
/// ```
pub fn check_spd<const D: usize>(p: &SMatrix<f64, D, D>) -> Result<(), String> {
    entries(D, |i, j| p[(i, j)])?;
    match p.cholesky() {
        Some(_) => Ok(()),
        None => Err("no Cholesky factor: not positive definite".into()),
    }
}

/// [`check_spd`] for a dense (faer) matrix such as EKF-SLAM's `P`.
pub fn check_spd_dense(p: MatRef<'_, f64>) -> Result<(), String> {
    if p.nrows() != p.ncols() {
        return Err(format!("not square: {} × {}", p.nrows(), p.ncols()));
    }
    entries(p.nrows(), |i, j| p[(i, j)])?;
    match p.llt(Side::Lower) {
        Ok(_) => Ok(()),
        Err(e) => Err(format!("no Cholesky factor ({e:?}): not positive definite")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    #[test]
    fn spd_rank_deficient_and_non_finite() {
        // rank 2 (third row = second / 4): semi-definite, not definite
        let g = nalgebra::Matrix3x2::new(1.0, 0.0, 0.0, 1.0, 0.0, 0.25);
        let psd = g * g.transpose();
        assert!(check_spd(&psd).is_err());
        assert!(check_spd(&(psd + Matrix3::identity() * 1e-9)).is_ok());
        let mut nan = Matrix3::identity();
        nan[(2, 1)] = f64::NAN;
        assert!(check_spd(&nan).unwrap_err().contains("not finite"));
        let dense = faer::Mat::from_fn(3, 3, |i, j| psd[(i, j)]);
        assert!(check_spd_dense(dense.as_ref()).is_err());
        let ok = faer::Mat::<f64>::identity(4, 4);
        assert!(check_spd_dense(ok.as_ref()).is_ok());
        let neg = faer::Mat::from_fn(2, 2, |i, j| if i == j { -1.0 } else { 0.0 });
        assert!(check_spd_dense(neg.as_ref()).is_err());
    }
}
