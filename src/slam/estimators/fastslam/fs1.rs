//! FastSLAM 1.0 (Montemerlo et al. 2002; Bailey's `fastslam1_sim`): the pose
//! is sampled from the motion model at every control step, and the weight
//! increment of an observation is the feature likelihood at that pose
//! ([`super::feature::log_likelihood_keep`]).

use crate::rng::Rng;
use crate::slam::simulation::vehicle::{Control, Pose, VehicleModel};
use nalgebra::{Matrix2, Vector2};
use rand::RngExt;
use rand_distr::StandardNormal;

/// FastSLAM 1.0 prediction: the pose moves with the noisy control
/// `u + L n`, `L Lᵀ = Q`, `n ~ N(0, I₂)` (Bailey's `predict` with
/// `SWITCH_PREDICT_NOISE`).
#[inline]
pub fn predict(
    pose: &mut Pose,
    vehicle: &dyn VehicleModel,
    u: &Control,
    dt: f64,
    q_sqrt: &Matrix2<f64>,
    rng: &mut Rng,
) {
    let n = Vector2::new(
        rng.sample::<f64, _>(StandardNormal),
        rng.sample::<f64, _>(StandardNormal),
    );
    let e = q_sqrt * n;
    let noisy = Control {
        v: u.v + e[0],
        g: u.g + e[1],
    };
    *pose = vehicle.predict(pose, &noisy, dt);
}

/// A lower-triangular square root of a symmetric positive semi-definite 2×2
/// matrix (Cholesky with zero pivots allowed).
pub fn sqrt_psd2(q: &Matrix2<f64>) -> Matrix2<f64> {
    let l11 = q[(0, 0)].max(0.0).sqrt();
    let l21 = if l11 > 0.0 {
        0.5 * (q[(1, 0)] + q[(0, 1)]) / l11
    } else {
        0.0
    };
    let l22 = (q[(1, 1)] - l21 * l21).max(0.0).sqrt();
    Matrix2::new(l11, 0.0, l21, l22)
}
