use metapf::nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use metapf::slam::estimators::fastslam::feature::linearise;
use metapf::slam::estimators::fastslam::gauss::{pose_delta, symmetrize3};
use metapf::slam::estimators::fastslam::proposal::{
    ControlContext, ObservationContext, PoseProposal, Proposed,
};
use metapf::slam::simulation::vehicle::Pose;
use metapf::typetag;
use serde::{Deserialize, Serialize};

/// FastSLAM 2.0 with an iterated linearisation of the measurement (an iterated EKF step): all
/// re-observed features are stacked, `H` and `ν` are re-linearised at the current iterate `xᵢ`, and
/// `xᵢ₊₁ = x₀ + K (ν(xᵢ) + H (xᵢ − x₀))`, `K = P₀ Hᵀ (H P₀ Hᵀ + Sf)⁻¹`, for `iterations` steps (1 is
/// one joint EKF update). The pose is drawn from `N(x_N, (I − K H) P₀)` and weighted by
/// `p(z | x) · N(x; x₀, P₀) / q(x)` as FastSLAM 2.0 is, so the set stays properly weighted.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IteratedProposal {
    /// Gauss–Newton iterations (≥ 1).
    pub iterations: usize,
}

impl Default for IteratedProposal {
    fn default() -> Self {
        Self { iterations: 3 }
    }
}

#[typetag::serde(name = "iterated")]
impl PoseProposal for IteratedProposal {
    fn name(&self) -> String {
        format!("iterated FastSLAM 2.0 ({} iterations)", self.iterations)
    }
    fn validate(&self) -> metapf::Result<()> {
        match self.iterations {
            0 => Err(metapf::Error::config("proposal.iterations", "must be at least 1")),
            _ => Ok(()),
        }
    }
    fn gaussian(&self) -> bool {
        true
    }
    fn predict(&self, pose: &mut Pose, pv: &mut Matrix3<f64>, step: &ControlContext<'_>) {
        metapf::slam::estimators::fastslam::fs2::predict(pose, pv, step.vehicle, step.control, step.q)
    }
    fn observe(
        &self,
        pose: &mut Pose,
        pv: &mut Matrix3<f64>,
        obs: &ObservationContext<'_>,
        out: &mut Proposed,
    ) {
        if obs.without_matches(pose, pv, out) {
            return;
        }
        match self.mode(*pose, *pv, obs) {
            Some(proposal) => obs.draw(pose, pv, proposal, out),
            None => out.failed = true,
        }
    }
}

impl IteratedProposal {
    /// The iterated update of the prior `(x₀, P₀)` with every matched feature: mean and covariance
    /// (`None` when a landmark is missing or `S` is not positive definite).
    fn mode(&self, x0: Pose, p0: Matrix3<f64>, obs: &ObservationContext<'_>) -> Option<(Pose, Matrix3<f64>)> {
        if obs.landmarks.len() < obs.matched.len() {
            return None;
        }
        let m = 2 * obs.matched.len();
        let p0d = DMatrix::from_column_slice(3, 3, p0.as_slice());
        let (mut x, mut gain, mut h, mut sf) =
            (x0, DMatrix::zeros(3, m), DMatrix::zeros(m, 3), DMatrix::zeros(m, m));
        for _ in 0..self.iterations {
            let mut rhs = DVector::zeros(m);
            let dx = DVector::from_column_slice(pose_delta(&x, &x0).as_slice());
            for (k, (&(j, _), lm)) in obs.matched.iter().zip(obs.landmarks).enumerate() {
                let l = linearise(&x, lm, &obs.z[j].z(), obs.r);
                h.view_mut((2 * k, 0), (2, 3)).copy_from(&l.hv);
                sf.view_mut((2 * k, 2 * k), (2, 2)).copy_from(&l.sf);
                rhs.rows_mut(2 * k, 2).copy_from(&(l.nu + l.hv * Vector3::from_column_slice(dx.as_slice())));
            }
            let s = &h * &p0d * h.transpose() + &sf;
            gain = &p0d * h.transpose() * s.cholesky()?.inverse();
            let step = &gain * rhs;
            x = x0 + Vector3::new(step[0], step[1], step[2]);
            x.z = metapf::num::wrap_angle(x.z);
        }
        // Joseph form, as FastSLAM 2.0's refinement: stays positive semi-definite
        let ikh = DMatrix::identity(3, 3) - &gain * &h;
        let cov = &ikh * p0d * ikh.transpose() + &gain * sf * gain.transpose();
        Some((x, symmetrize3(&Matrix3::from_column_slice(cov.as_slice()))))
    }
}
