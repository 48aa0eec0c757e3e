//! Small Gaussians: the 3-D pose Gaussian of FastSLAM 2.0's proposal (with a
//! guard for singular covariances) and the 2-D innovation density.

use crate::num::wrap_angle;
use crate::rng::Rng;
use crate::slam::simulation::vehicle::Pose;
use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};
use rand::RngExt;
use rand_distr::StandardNormal;

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Relative diagonal jitter tried, in turn, when a pose covariance is not
/// numerically positive definite (e.g. rank 2 right after one control step,
/// `Gu Q Guᵀ`).
pub const JITTERS: [f64; 4] = [1e-12, 1e-10, 1e-8, 1e-6];

/// `a − b` with the heading difference wrapped to (−π, π].
#[inline]
pub fn pose_delta(a: &Pose, b: &Pose) -> Vector3<f64> {
    Vector3::new(a.x - b.x, a.y - b.y, wrap_angle(a.z - b.z))
}

/// `(P + Pᵀ)/2`.
#[inline]
pub fn symmetrize3(p: &Matrix3<f64>) -> Matrix3<f64> {
    (p + p.transpose()) * 0.5
}

/// A pose Gaussian `N(mean, cov)` factorised (Cholesky) for sampling and
/// density evaluation. A zero covariance is a point mass: sampling returns
/// the mean and [`PoseGaussian::log_density`] returns 0, so a prior/proposal
/// ratio of two point masses is 1.
#[derive(Debug, Clone, Copy)]
pub struct PoseGaussian {
    mean: Pose,
    /// Lower Cholesky factor (zero for a point mass).
    l: Matrix3<f64>,
    /// `Σ log L_ii + (3/2) log 2π`: the normalising constant.
    log_norm: f64,
    point: bool,
}

impl PoseGaussian {
    /// Factorises `cov` (symmetrised). When it is not numerically positive
    /// definite, `jitter_scale · j · I` is added for the first `j` of
    /// [`JITTERS`] that works (use the same `jitter_scale` for densities
    /// that are divided by each other). `None` when nothing works (a NaN).
    pub fn new(mean: Pose, cov: &Matrix3<f64>, jitter_scale: f64) -> Option<Self> {
        let p = symmetrize3(cov);
        if !p.iter().all(|v| v.is_finite()) || !mean.iter().all(|v| v.is_finite()) {
            return None;
        }
        if p.iter().all(|&v| v == 0.0) {
            return Some(Self {
                mean,
                l: Matrix3::zeros(),
                log_norm: 0.0,
                point: true,
            });
        }
        let scale = jitter_scale.max(f64::MIN_POSITIVE);
        let l = cholesky3(&p).or_else(|| {
            JITTERS
                .iter()
                .find_map(|j| cholesky3(&(p + Matrix3::identity() * (j * scale))))
        })?;
        let prod = l[(0, 0)] * l[(1, 1)] * l[(2, 2)];
        let log_det_half = if prod > 0.0 && prod.is_finite() {
            prod.ln()
        } else {
            (0..3).map(|i| l[(i, i)].ln()).sum()
        };
        let log_norm = log_det_half + 1.5 * LN_2PI;
        Some(Self {
            mean,
            l,
            log_norm,
            point: false,
        })
    }

    /// The mean.
    pub fn mean(&self) -> &Pose {
        &self.mean
    }

    /// One draw `mean + L n`, `n ~ N(0, I₃)`, heading wrapped (three normal
    /// draws from `rng`, also for a point mass, so streams stay aligned).
    pub fn sample(&self, rng: &mut Rng) -> Pose {
        let n = Vector3::new(
            rng.sample::<f64, _>(StandardNormal),
            rng.sample::<f64, _>(StandardNormal),
            rng.sample::<f64, _>(StandardNormal),
        );
        if self.point {
            return self.mean;
        }
        let mut x = self.mean + self.l * n;
        x.z = wrap_angle(x.z);
        x
    }

    /// `log N(x; mean, cov)` (heading difference wrapped); 0 for a point mass.
    pub fn log_density(&self, x: &Pose) -> f64 {
        if self.point {
            return 0.0;
        }
        let d = pose_delta(x, &self.mean);
        let l = &self.l;
        // forward substitution L y = d
        let y0 = d[0] / l[(0, 0)];
        let y1 = (d[1] - l[(1, 0)] * y0) / l[(1, 1)];
        let y2 = (d[2] - l[(2, 0)] * y0 - l[(2, 1)] * y1) / l[(2, 2)];
        -0.5 * (y0 * y0 + y1 * y1 + y2 * y2) - self.log_norm
    }
}

/// The lower Cholesky factor of a symmetric 3×3 matrix (closed form);
/// `None` unless every pivot is positive and finite.
#[inline]
pub fn cholesky3(p: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let a = p[(0, 0)];
    if a.is_nan() || a <= 0.0 {
        return None;
    }
    let l00 = a.sqrt();
    let l10 = p[(1, 0)] / l00;
    let l20 = p[(2, 0)] / l00;
    let b = p[(1, 1)] - l10 * l10;
    if b.is_nan() || b <= 0.0 {
        return None;
    }
    let l11 = b.sqrt();
    let l21 = (p[(2, 1)] - l20 * l10) / l11;
    let c = p[(2, 2)] - l20 * l20 - l21 * l21;
    if !(c.is_finite() && c > 0.0) {
        return None;
    }
    Some(Matrix3::new(
        l00,
        0.0,
        0.0,
        l10,
        l11,
        0.0,
        l20,
        l21,
        c.sqrt(),
    ))
}

/// `log N(ν; 0, S)` for a 2-D innovation; `-inf` when `S` is not positive
/// definite.
#[inline]
pub fn log_normal2(nu: &Vector2<f64>, s: &Matrix2<f64>) -> f64 {
    let (a, b, d) = (s[(0, 0)], 0.5 * (s[(0, 1)] + s[(1, 0)]), s[(1, 1)]);
    let det = a * d - b * b;
    if !(det > 0.0 && a > 0.0) {
        return f64::NEG_INFINITY;
    }
    let q = (d * nu[0] * nu[0] - 2.0 * b * nu[0] * nu[1] + a * nu[1] * nu[1]) / det;
    -0.5 * q - 0.5 * det.ln() - LN_2PI
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;

    #[test]
    fn cholesky3_matches_nalgebra() {
        let p = Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, -0.2, 0.5, -0.2, 0.7);
        let l = cholesky3(&p).unwrap();
        assert!((l - p.cholesky().unwrap().l()).abs().max() < 1e-14);
        assert!(cholesky3(&Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0))).is_none());
        assert!(cholesky3(&(p * f64::NAN)).is_none());
    }

    #[test]
    fn log_normal2_matches_formula() {
        let s: Matrix2<f64> = Matrix2::new(2.0, 0.5, 0.5, 1.0);
        let nu = Vector2::new(0.3, -0.7);
        let inv = s.try_inverse().unwrap();
        let expect = -0.5 * (nu.transpose() * inv * nu)[0] - 0.5 * s.determinant().ln() - LN_2PI;
        assert!((log_normal2(&nu, &s) - expect).abs() < 1e-13);
        assert_eq!(log_normal2(&nu, &Matrix2::zeros()), f64::NEG_INFINITY);
    }

    #[test]
    fn pose_gaussian_density_and_point_mass() {
        let cov = Matrix3::new(1.0, 0.2, 0.0, 0.2, 2.0, 0.1, 0.0, 0.1, 0.5);
        let g = PoseGaussian::new(Pose::new(1.0, 2.0, 3.0), &cov, 1.0).unwrap();
        let x = Pose::new(1.5, 1.0, -3.0);
        let d = pose_delta(&x, &Pose::new(1.0, 2.0, 3.0));
        let expect = -0.5 * (d.transpose() * cov.try_inverse().unwrap() * d)[0]
            - 0.5 * cov.determinant().ln()
            - 1.5 * LN_2PI;
        assert!((g.log_density(&x) - expect).abs() < 1e-12);
        let p = PoseGaussian::new(Pose::new(1.0, 2.0, 3.0), &Matrix3::zeros(), 1.0).unwrap();
        assert_eq!(p.sample(&mut stream(1, &[])), Pose::new(1.0, 2.0, 3.0));
        assert_eq!(p.log_density(&x), 0.0);
        // rank 2: jittered, finite
        let gu = nalgebra::Matrix3x2::new(1.0, 0.0, 0.0, 1.0, 0.5, 0.5);
        let r2 = gu * gu.transpose();
        let g2 = PoseGaussian::new(Pose::zeros(), &r2, r2.trace()).unwrap();
        assert!(g2.log_density(&g2.sample(&mut stream(2, &[]))).is_finite());
        assert!(PoseGaussian::new(Pose::zeros(), &(cov * f64::NAN), 1.0).is_none());
    }
}
