//! FastSLAM 2.0's observation-informed proposal (Montemerlo et al. 2003;
//! Bailey's `sample_proposal`), paper eqs. 6–7.

use super::feature::{Linearised, linearise, log_likelihood_keep, symmetrize2};
use super::gauss::{PoseGaussian, symmetrize3};
use crate::num::wrap_angle;
use crate::rng::Rng;
use crate::slam::log::Measurement;
use crate::slam::maps::store::Landmark;
use crate::slam::simulation::vehicle::{ControlStep, Pose, VehicleModel};
use nalgebra::{Matrix2, Matrix3};

/// FastSLAM 2.0 prediction (no sampling) with control `c` (from
/// [`VehicleModel::prepare`]): `Pv ← Gv Pv Gvᵀ + Gu Q Guᵀ`, `xv ← f(xv, u)`.
#[inline]
pub fn predict(
    pose: &mut Pose,
    pv: &mut Matrix3<f64>,
    vehicle: &dyn VehicleModel,
    c: &ControlStep,
    q: &Matrix2<f64>,
) {
    let (next, gv, gu) = vehicle.step(pose, c);
    *pv = symmetrize3(&(gv * *pv * gv.transpose() + gu * q * gu.transpose()));
    *pose = next;
}

/// The two pose Gaussians of one particle's proposal at one epoch.
#[derive(Debug, Clone, Copy)]
pub struct ProposalGaussians {
    /// The predicted pose Gaussian `N(xv, Pv)` before the observation (the
    /// prior `p(x_t | x_{t-1}, u)`).
    pub prior: (Pose, Matrix3<f64>),
    /// The refined Gaussian the pose was sampled from (the proposal).
    pub proposal: (Pose, Matrix3<f64>),
}

impl Default for ProposalGaussians {
    fn default() -> Self {
        Self {
            prior: (Pose::zeros(), Matrix3::zeros()),
            proposal: (Pose::zeros(), Matrix3::zeros()),
        }
    }
}

/// Refines the predicted pose Gaussian `(xv, Pv)` with each re-observed
/// feature in turn (measurement `z[matched[k].0]` of `landmarks[k]`),
/// re-linearising at the refined mean each time:
/// `S = Hv Pv Hvᵀ + Sf`, `K = Pv Hvᵀ S⁻¹`, `xv ← xv + K ν`,
/// `Pv ← (I − K Hv) Pv (I − K Hv)ᵀ + K Sf Kᵀ`. This is the Kalman form of
/// `Pv ← (Hvᵀ Sf⁻¹ Hv + Pv⁻¹)⁻¹`, `xv ← xv + Pv Hvᵀ Sf⁻¹ ν` (Woodbury),
/// which needs no `Pv⁻¹` and so also works for a singular `Pv` (e.g. 0).
/// `None` when a landmark is missing or a covariance is not invertible.
pub fn refine(
    prior: (Pose, Matrix3<f64>),
    z: &[Measurement],
    matched: &[(usize, usize)],
    landmarks: &[Landmark],
    r: &Matrix2<f64>,
) -> Option<(Pose, Matrix3<f64>)> {
    if landmarks.len() < matched.len() {
        return None;
    }
    let (mut xv, mut pv) = prior;
    for (&(j, _), lm) in matched.iter().zip(landmarks) {
        let l = linearise(&xv, lm, &z[j].z(), r);
        let s = symmetrize2(&(l.hv * pv * l.hv.transpose() + l.sf));
        let k = pv * l.hv.transpose() * s.try_inverse()?;
        xv += k * l.nu;
        xv.z = wrap_angle(xv.z);
        let ikh = Matrix3::identity() - k * l.hv;
        pv = symmetrize3(&(ikh * pv * ikh.transpose() + k * l.sf * k.transpose()));
    }
    Some((xv, pv))
}

/// FastSLAM 2.0's proposal step for one particle at `(pose, pv)` with
/// re-observed features `matched` (their landmarks `landmarks`): [`refine`],
/// then [`draw`] from the refined Gaussian. `None` when a covariance is
/// unusable (NaN).
#[allow(clippy::too_many_arguments)]
pub fn propose(
    pose: &mut Pose,
    pv: &mut Matrix3<f64>,
    z: &[Measurement],
    matched: &[(usize, usize)],
    landmarks: &[Landmark],
    r: &Matrix2<f64>,
    rng: &mut Rng,
    out: &mut ProposalGaussians,
    lin: &mut Vec<Linearised>,
) -> Option<f64> {
    let refined = refine((*pose, *pv), z, matched, landmarks, r)?;
    draw(pose, pv, refined, z, matched, landmarks, r, rng, out, lin)
}

/// Samples the pose from the proposal Gaussian `refined` (and resets `Pv`
/// to 0), records the predicted and the proposal Gaussians in `out`, and
/// returns the log-weight increment
/// `log p(z | x) + log N(x; predicted) − log N(x; refined)` with
/// `p(z | x) = Π N(ν; 0, Hf Pf Hfᵀ + R)` at the sampled pose and `Pf` before
/// its update (linearisations kept in `lin`): the weight that keeps the set
/// properly weighted whatever Gaussian the pose was drawn from. `None` when a
/// covariance is unusable (NaN); then nothing is changed.
#[allow(clippy::too_many_arguments)]
pub fn draw(
    pose: &mut Pose,
    pv: &mut Matrix3<f64>,
    refined: (Pose, Matrix3<f64>),
    z: &[Measurement],
    matched: &[(usize, usize)],
    landmarks: &[Landmark],
    r: &Matrix2<f64>,
    rng: &mut Rng,
    out: &mut ProposalGaussians,
    lin: &mut Vec<Linearised>,
) -> Option<f64> {
    let prior = (*pose, *pv);
    // One jitter scale for both densities, so their ratio is unaffected.
    let scale = prior.1.trace();
    let g_prior = PoseGaussian::new(prior.0, &prior.1, scale)?;
    let g_prop = PoseGaussian::new(refined.0, &refined.1, scale)?;
    let x = g_prop.sample(rng);
    *pose = x;
    *pv = Matrix3::zeros();
    *out = ProposalGaussians {
        prior,
        proposal: refined,
    };
    Some(
        log_likelihood_keep(&x, z, matched, landmarks, r, lin) + g_prior.log_density(&x)
            - g_prop.log_density(&x),
    )
}

/// The pose draw of an epoch that only sees new features: `x ~ N(xv, Pv)`,
/// `Pv ← 0`, no weight change.
pub fn sample_predicted(pose: &mut Pose, pv: &mut Matrix3<f64>, rng: &mut Rng) -> Option<()> {
    let g = PoseGaussian::new(*pose, pv, pv.trace())?;
    *pose = g.sample(rng);
    *pv = Matrix3::zeros();
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;
    use crate::slam::estimators::fastslam::particle::Particle;
    use crate::slam::maps::store::LandmarkStore;

    /// `refine` from a particle's predicted Gaussian and map.
    fn refine(
        p: &Particle<TreeStore>,
        z: &[Measurement],
        matched: &[(usize, usize)],
        r: &Matrix2<f64>,
    ) -> Option<(Pose, Matrix3<f64>)> {
        let mut lms = Vec::new();
        p.matched_landmarks(matched, &mut lms);
        super::refine((p.pose, p.pv), z, matched, &lms, r)
    }

    /// `propose` on a particle's pose, covariance and map.
    fn propose(
        p: &mut Particle<TreeStore>,
        z: &[Measurement],
        matched: &[(usize, usize)],
        r: &Matrix2<f64>,
        rng: &mut Rng,
        out: &mut ProposalGaussians,
        lin: &mut Vec<Linearised>,
    ) -> Option<f64> {
        let mut lms = Vec::new();
        p.matched_landmarks(matched, &mut lms);
        super::propose(&mut p.pose, &mut p.pv, z, matched, &lms, r, rng, out, lin)
    }
    use crate::slam::estimators::fastslam::gauss::{log_normal2, pose_delta};
    use crate::slam::maps::store::{Landmark, TreeStore};
    use crate::slam::simulation::sensor::{innovation, observe, observe_jacobians};
    use nalgebra::Vector2;

    fn setup(p0: Matrix3<f64>) -> (Particle<TreeStore>, Vec<Measurement>, Matrix2<f64>) {
        let mut p = Particle::<TreeStore>::new(Pose::new(1.0, -2.0, 0.3));
        p.pv = p0;
        let lm = Landmark::new(
            Vector2::new(60.0, 30.0),
            Matrix2::new(0.04, 0.01, 0.01, 0.09),
            0,
        );
        p.map.insert(4, lm);
        let truth = Pose::new(1.3, -2.2, 0.31);
        let z0 = observe(&truth, &lm.mean);
        let z = vec![Measurement {
            range: z0[0],
            bearing: z0[1],
            id: Some(4),
        }];
        (p, z, Matrix2::new(0.01, 0.0, 0.0, 3e-4))
    }

    #[test]
    fn refine_equals_information_form_for_one_feature() {
        let p0 = Matrix3::new(0.2, 0.05, 0.01, 0.05, 0.3, -0.02, 0.01, -0.02, 0.01);
        let (p, z, r) = setup(p0);
        let (xv, pv) = refine(&p, &z, &[(0, 4)], &r).unwrap();
        let lm = p.map.get(4).unwrap();
        let (hv, hf) = observe_jacobians(&p.pose, &lm.mean);
        let sf = hf * lm.cov * hf.transpose() + r;
        let sinv = sf.try_inverse().unwrap();
        let info = (hv.transpose() * sinv * hv + p0.try_inverse().unwrap())
            .try_inverse()
            .unwrap();
        let nu = innovation(&z[0].z(), &observe(&p.pose, &lm.mean));
        let x_info = p.pose + info * hv.transpose() * sinv * nu;
        assert!((pv - info).abs().max() < 1e-12, "{pv} vs {info}");
        assert!((xv - x_info).abs().max() < 1e-12);
    }

    #[test]
    fn weight_is_the_marginal_likelihood_whatever_the_sample() {
        // With a far landmark the model is nearly linear over the pose
        // spread, so like · prior / proposal = N(ν; 0, Hv P0 Hvᵀ + Sf) for
        // every sample (the optimal proposal's weight does not depend on it).
        let p0 = Matrix3::from_diagonal(&nalgebra::Vector3::new(0.04, 0.04, 1e-4));
        let (p, z, r) = setup(p0);
        let lm = *p.map.get(4).unwrap();
        let (hv, hf) = observe_jacobians(&p.pose, &lm.mean);
        let s = hv * p0 * hv.transpose() + hf * lm.cov * hf.transpose() + r;
        let nu = innovation(&z[0].z(), &observe(&p.pose, &lm.mean));
        let expect = log_normal2(&nu, &s);
        let mut out = ProposalGaussians::default();
        for k in 0..20 {
            let mut q = p.clone();
            let dlw = propose(
                &mut q,
                &z,
                &[(0, 4)],
                &r,
                &mut stream(k, &[]),
                &mut out,
                &mut Vec::new(),
            )
            .unwrap();
            assert!((dlw - expect).abs() < 0.02, "sample {k}: {dlw} vs {expect}");
            assert_eq!(q.pv, Matrix3::zeros());
            assert_ne!(q.pose, p.pose);
        }
    }

    /// A particle with a wide prior `p0` and two landmarks, measured from a
    /// pose well away from its mean (so the first refinement moves the mean
    /// enough for the second feature's linearisation point to matter).
    fn setup_two() -> (Particle<TreeStore>, Vec<Measurement>, Matrix2<f64>) {
        let mut p = Particle::<TreeStore>::new(Pose::new(1.0, -2.0, 0.3));
        p.pv = Matrix3::new(0.5, 0.1, 0.02, 0.1, 0.8, -0.03, 0.02, -0.03, 0.02);
        let lms = [
            Landmark::new(
                Vector2::new(8.0, 3.0),
                Matrix2::new(0.04, 0.01, 0.01, 0.09),
                0,
            ),
            Landmark::new(
                Vector2::new(-2.0, 6.0),
                Matrix2::new(0.02, 0.0, 0.0, 0.05),
                0,
            ),
        ];
        let truth = Pose::new(1.6, -2.7, 0.42);
        let mut z = Vec::new();
        for (key, lm) in lms.iter().enumerate() {
            p.map.insert(key, *lm);
            let zi = observe(&truth, &lm.mean);
            z.push(Measurement {
                range: zi[0],
                bearing: zi[1],
                id: Some(key),
            });
        }
        (p, z, Matrix2::new(0.01, 0.0, 0.0, 3e-4))
    }

    /// One information-form refinement step (paper eqs. 6–7) linearised at
    /// `xv`: `Pv' = (Hvᵀ Sf⁻¹ Hv + Pv⁻¹)⁻¹`, `xv' = xv + Pv' Hvᵀ Sf⁻¹ ν`.
    fn info_step(
        xv: &Pose,
        pv: &Matrix3<f64>,
        lm: &Landmark,
        z: &Vector2<f64>,
        r: &Matrix2<f64>,
    ) -> (Pose, Matrix3<f64>) {
        let (hv, hf) = observe_jacobians(xv, &lm.mean);
        let sinv = (hf * lm.cov * hf.transpose() + r).try_inverse().unwrap();
        let p = (hv.transpose() * sinv * hv + pv.try_inverse().unwrap())
            .try_inverse()
            .unwrap();
        let nu = innovation(z, &observe(xv, &lm.mean));
        (xv + p * hv.transpose() * sinv * nu, p)
    }

    /// `log N(d; 0, P)` by the textbook formula.
    fn log_gauss3(d: &nalgebra::Vector3<f64>, p: &Matrix3<f64>) -> f64 {
        let ln_2pi = (2.0 * std::f64::consts::PI).ln();
        -0.5 * (d.transpose() * p.try_inverse().unwrap() * d)[0]
            - 0.5 * p.determinant().ln()
            - 1.5 * ln_2pi
    }

    #[test]
    fn refine_relinearises_each_feature_at_the_refined_mean() {
        let (p, z, r) = setup_two();
        let (xv, pv) = refine(&p, &z, &[(0, 0), (1, 1)], &r).unwrap();
        let (l0, l1) = (p.map.get(0).unwrap(), p.map.get(1).unwrap());
        let (x1, p1) = info_step(&p.pose, &p.pv, l0, &z[0].z(), &r);
        let (x2, p2) = info_step(&x1, &p1, l1, &z[1].z(), &r);
        assert!((pv - p2).abs().max() < 1e-12, "{pv} vs {p2}");
        assert!((xv - x2).abs().max() < 1e-12, "{xv} vs {x2}");
        // The test discriminates: linearising the second feature at the
        // predicted mean instead gives a visibly different proposal.
        let (hv, hf) = observe_jacobians(&p.pose, &l1.mean);
        let sinv = (hf * l1.cov * hf.transpose() + r).try_inverse().unwrap();
        let p_stale = (hv.transpose() * sinv * hv + p1.try_inverse().unwrap())
            .try_inverse()
            .unwrap();
        let nu = innovation(&z[1].z(), &observe(&p.pose, &l1.mean));
        let x_stale = x1 + p_stale * hv.transpose() * sinv * nu;
        assert!((x_stale - x2).abs().max() > 1e-3, "{x_stale} vs {x2}");
    }

    #[test]
    fn weight_is_likelihood_times_prior_over_proposal_at_the_sample() {
        let (p, z, r) = setup_two();
        let matched = [(0, 0), (1, 1)];
        let (xr, pr) = refine(&p, &z, &matched, &r).unwrap();
        let mut q = p.clone();
        let mut out = ProposalGaussians::default();
        let mut lin = Vec::new();
        let dlw = propose(
            &mut q,
            &z,
            &matched,
            &r,
            &mut stream(3, &[]),
            &mut out,
            &mut lin,
        )
        .unwrap();
        let x = q.pose;
        assert_eq!(q.pv, Matrix3::zeros());
        assert_eq!((out.prior.0, out.prior.1), (p.pose, p.pv));
        assert_eq!((out.proposal.0, out.proposal.1), (xr, pr));
        // p(z | x) = Π N(ν; 0, Hf Pf Hfᵀ + R) at the sample, Pf not updated.
        let mut expect = 0.0;
        for &(j, key) in &matched {
            let lm = p.map.get(key).unwrap();
            assert_eq!(q.map.get(key).unwrap().cov, lm.cov);
            let (_, hf) = observe_jacobians(&x, &lm.mean);
            let sf = hf * lm.cov * hf.transpose() + r;
            let nu = innovation(&z[j].z(), &observe(&x, &lm.mean));
            let ln_2pi = (2.0 * std::f64::consts::PI).ln();
            expect += -0.5 * (nu.transpose() * sf.try_inverse().unwrap() * nu)[0]
                - 0.5 * sf.determinant().ln()
                - ln_2pi;
        }
        // · prior N(x; predicted) / proposal N(x; refined).
        expect += log_gauss3(&pose_delta(&x, &p.pose), &p.pv);
        expect -= log_gauss3(&pose_delta(&x, &xr), &pr);
        assert!((dlw - expect).abs() < 1e-9, "{dlw} vs {expect}");
    }

    #[test]
    fn zero_prior_covariance_keeps_the_pose() {
        let (p, z, r) = setup(Matrix3::zeros());
        let mut q = p.clone();
        let dlw = propose(
            &mut q,
            &z,
            &[(0, 4)],
            &r,
            &mut stream(1, &[]),
            &mut ProposalGaussians::default(),
            &mut Vec::new(),
        )
        .unwrap();
        assert_eq!(q.pose, p.pose);
        assert!((dlw - p.log_likelihood(&z, &[(0, 4)], &r)).abs() < 1e-12);
    }
}
