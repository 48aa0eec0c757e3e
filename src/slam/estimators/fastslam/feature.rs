//! One landmark's EKF, shared by FastSLAM 1.0 and 2.0: linearisation of the
//! range-bearing observation, the feature likelihood, the 2×2 update and
//! the initialisation of a new landmark through the inverse observation.

use super::gauss::log_normal2;
use crate::slam::log::Measurement;
use crate::slam::maps::store::Landmark;
use crate::slam::simulation::sensor::{
    innovation, inverse_jacobians, inverse_observe, observe, observe_jacobians,
};
use crate::slam::simulation::vehicle::Pose;
use nalgebra::{Matrix2, Matrix2x3, Vector2};

/// The observation model linearised at a pose and a landmark mean.
#[derive(Debug, Clone, Copy)]
pub struct Linearised {
    /// Innovation `ν = z − ẑ` (bearing wrapped).
    pub nu: Vector2<f64>,
    /// `∂h/∂pose` (2×3).
    pub hv: Matrix2x3<f64>,
    /// `∂h/∂landmark` (2×2).
    pub hf: Matrix2<f64>,
    /// `Sf = Hf Pf Hfᵀ + R`: the innovation covariance given the pose.
    pub sf: Matrix2<f64>,
}

/// Linearises the observation `z` of `lm` at `pose` (Bailey's
/// `compute_jacobians`).
#[inline]
pub fn linearise(pose: &Pose, lm: &Landmark, z: &Vector2<f64>, r: &Matrix2<f64>) -> Linearised {
    let (hv, hf) = observe_jacobians(pose, &lm.mean);
    let sf = symmetrize2(&(hf * lm.cov * hf.transpose() + r));
    let nu = innovation(z, &observe(pose, &lm.mean));
    Linearised { nu, hv, hf, sf }
}

/// `log N(ν; 0, Sf)` of observation `z` of `lm` from `pose`, `Sf = Hf Pf Hfᵀ
/// + R` with `Pf` before its update (the FastSLAM weight of one feature).
#[inline]
pub fn feature_log_likelihood(
    pose: &Pose,
    lm: &Landmark,
    z: &Vector2<f64>,
    r: &Matrix2<f64>,
) -> f64 {
    let l = linearise(pose, lm, z, r);
    log_normal2(&l.nu, &l.sf)
}

/// `Σ log N(νₖ; 0, Sfₖ)` over the re-observed features at `pose`:
/// measurement `z[matched[k].0]` of landmark `landmarks[k]` (the matched
/// landmarks in order, before their update), keeping each linearisation in
/// `lin` (cleared first) for the map update. FastSLAM 1.0's weight increment
/// and FastSLAM 2.0's `p(z | x)`. NaN when a landmark is missing
/// (`landmarks` shorter than `matched`).
pub fn log_likelihood_keep(
    pose: &Pose,
    z: &[Measurement],
    matched: &[(usize, usize)],
    landmarks: &[Landmark],
    r: &Matrix2<f64>,
    lin: &mut Vec<Linearised>,
) -> f64 {
    lin.clear();
    if landmarks.len() < matched.len() {
        return f64::NAN;
    }
    let mut ll = 0.0;
    for (&(j, _), lm) in matched.iter().zip(landmarks) {
        let l = linearise(pose, lm, &z[j].z(), r);
        ll += log_normal2(&l.nu, &l.sf);
        lin.push(l);
    }
    ll
}

/// `(P + Pᵀ)/2`.
#[inline]
pub fn symmetrize2(p: &Matrix2<f64>) -> Matrix2<f64> {
    (p + p.transpose()) * 0.5
}

/// The EKF update of `lm` with observation `z` from the (known) `pose`:
/// `K = Pf Hfᵀ Sf⁻¹`, `μ ← μ + K ν`, `Pf ← (I − K Hf) Pf (I − K Hf)ᵀ + K R Kᵀ`
/// (Joseph form, symmetrised: stays positive definite). Also counts the
/// observation (`seen += 1`, `misses = 0`).
pub fn update_landmark(lm: &mut Landmark, pose: &Pose, z: &Vector2<f64>, r: &Matrix2<f64>) {
    update_linearised(lm, &linearise(pose, lm, z, r), r);
}

/// [`update_landmark`] with the linearisation already computed (at the
/// final pose, with this `lm`).
#[inline]
pub fn update_linearised(lm: &mut Landmark, l: &Linearised, r: &Matrix2<f64>) {
    let Some(sinv) = l.sf.try_inverse() else {
        return;
    };
    let k = lm.cov * l.hf.transpose() * sinv;
    let ikh = Matrix2::identity() - k * l.hf;
    lm.mean += k * l.nu;
    lm.cov = symmetrize2(&(ikh * lm.cov * ikh.transpose() + k * r * k.transpose()));
    lm.seen = lm.seen.saturating_add(1);
    lm.misses = 0;
}

/// A new landmark from its first observation `z` at `pose` (exactly known,
/// as a sampled particle pose is): mean `g(pose, z)` = `[x + r cos(φ+b),
/// y + r sin(φ+b)]`, covariance `Gz R Gzᵀ` with `Gz = ∂g/∂z` (Bailey's
/// `add_feature`).
pub fn init_landmark(pose: &Pose, z: &Vector2<f64>, r: &Matrix2<f64>, epoch: u32) -> Landmark {
    let (_, gz) = inverse_jacobians(pose, z);
    Landmark::new(
        inverse_observe(pose, z),
        symmetrize2(&(gz * r * gz.transpose())),
        epoch,
    )
}

/// Whether a 2×2 covariance is symmetric positive definite (finite, `a > 0`,
/// `det > 0`, symmetric to a relative 1e-9).
pub fn is_pd2(p: &Matrix2<f64>) -> bool {
    let sym = (p[(0, 1)] - p[(1, 0)]).abs() <= 1e-9 * (p[(0, 0)].abs() + p[(1, 1)].abs());
    p.iter().all(|v| v.is_finite()) && sym && p[(0, 0)] > 0.0 && p.determinant() > 0.0
}
