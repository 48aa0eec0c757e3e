//! Independent oracles for one landmark's EKF (shared by FastSLAM 1.0 and
//! 2.0) and for FastSLAM 2.0's pose draw (paper eqs. 6–7), on noisy
//! hand-made cases where every term of the update matters.
//!
//! - The Kalman-form update with the Joseph covariance (`update_landmark`)
//!   is checked against the information form `P⁺ = (P⁻¹ + Hᵀ R⁻¹ H)⁻¹`,
//!   `μ⁺ = μ + P⁺ Hᵀ R⁻¹ ν`, with `H` from central differences of the
//!   observation function: a different algebraic route to the same answer.
//! - The pose sampler (`PoseGaussian::sample`, and through it the pose
//!   FastSLAM 2.0's `propose` draws) is checked by its sample mean and
//!   covariance against bounds derived from the sample size.

use metapf::num::wrap_angle;
use metapf::rng::stream;
use metapf::slam::estimators::fastslam::Particle;
use metapf::slam::estimators::fastslam::feature::{
    feature_log_likelihood, init_landmark, update_landmark,
};
use metapf::slam::estimators::fastslam::fs2::{ProposalGaussians, propose};
use metapf::slam::estimators::fastslam::gauss::PoseGaussian;
use metapf::slam::log::Measurement;
use metapf::slam::maps::store::{Landmark, LandmarkStore, TreeStore};
use metapf::slam::simulation::sensor::{innovation, inverse_observe, observe};
use metapf::slam::simulation::vehicle::Pose;
use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

/// `∂h/∂landmark` by central differences of `observe` (bearing differences
/// wrapped): independent of the analytic Jacobian the filter uses.
fn hf_numeric(pose: &Pose, lm: &Vector2<f64>) -> Matrix2<f64> {
    let h = 1e-6;
    let mut out = Matrix2::zeros();
    for j in 0..2 {
        let mut e = Vector2::zeros();
        e[j] = h;
        let d = innovation(&observe(pose, &(lm + e)), &observe(pose, &(lm - e))) / (2.0 * h);
        out.set_column(j, &d);
    }
    out
}

/// `(pose, landmark mean, its covariance, measurement, R)`.
type Case = (Pose, Vector2<f64>, Matrix2<f64>, Vector2<f64>, Matrix2<f64>);

/// Noisy cases: pose, landmark mean, its covariance (correlated), the
/// measurement (not what the mean predicts) and a correlated `R` of the same
/// order as `Hf Pf Hfᵀ`, so the gain, the innovation and the `K R Kᵀ` term of
/// the Joseph form all change the answer by far more than the tolerance.
fn cases() -> Vec<Case> {
    vec![
        (
            Pose::new(1.0, -2.0, 0.3),
            Vector2::new(9.0, 4.0),
            Matrix2::new(0.5, 0.2, 0.2, 0.3),
            Vector2::new(10.4, 0.55),
            Matrix2::new(0.09, 0.004, 0.004, 0.003),
        ),
        (
            Pose::new(-3.0, 5.0, 2.9),
            Vector2::new(-12.0, 8.0),
            Matrix2::new(1.2, -0.4, -0.4, 0.8),
            // bearing near ±π: the innovation must wrap
            Vector2::new(9.5, -3.0),
            Matrix2::new(0.25, 0.0, 0.0, 0.01),
        ),
        (
            Pose::new(20.0, 20.0, -1.2),
            Vector2::new(23.0, 10.0),
            Matrix2::new(0.05, 0.01, 0.01, 0.2),
            Vector2::new(11.0, -0.1),
            Matrix2::new(0.04, -0.002, -0.002, 0.002),
        ),
    ]
}

#[test]
fn landmark_update_equals_the_information_form() {
    for (k, (pose, mean, cov, z, r)) in cases().into_iter().enumerate() {
        let mut lm = Landmark::new(mean, cov, 0);
        update_landmark(&mut lm, &pose, &z, &r);

        let h = hf_numeric(&pose, &mean);
        let rinv = r.try_inverse().unwrap();
        let p_post = (cov.try_inverse().unwrap() + h.transpose() * rinv * h)
            .try_inverse()
            .unwrap();
        let nu = Vector2::new(
            z[0] - observe(&pose, &mean)[0],
            wrap_angle(z[1] - observe(&pose, &mean)[1]),
        );
        let mean_post = mean + p_post * h.transpose() * rinv * nu;

        // the step is large against the tolerance: every term matters
        assert!((mean_post - mean).norm() > 0.05, "case {k}: weak case");
        assert!(
            (lm.mean - mean_post).norm() < 1e-7,
            "case {k}: mean {} vs {mean_post}",
            lm.mean
        );
        assert!(
            (lm.cov - p_post).abs().max() < 1e-7 * p_post.abs().max(),
            "case {k}: cov {} vs {p_post}",
            lm.cov
        );
        assert_eq!(lm.seen, 2);
        assert_eq!(lm.misses, 0);
    }
}

#[test]
fn feature_likelihood_is_the_innovation_density() {
    for (k, (pose, mean, cov, z, r)) in cases().into_iter().enumerate() {
        let lm = Landmark::new(mean, cov, 0);
        let h = hf_numeric(&pose, &mean);
        let s = h * cov * h.transpose() + r;
        let zhat = observe(&pose, &mean);
        let nu = Vector2::new(z[0] - zhat[0], wrap_angle(z[1] - zhat[1]));
        let expect = -0.5 * (nu.transpose() * s.try_inverse().unwrap() * nu)[0]
            - 0.5 * s.determinant().ln()
            - (2.0 * std::f64::consts::PI).ln();
        let got = feature_log_likelihood(&pose, &lm, &z, &r);
        assert!((got - expect).abs() < 1e-6, "case {k}: {got} vs {expect}");
    }
}

#[test]
fn new_landmark_covariance_is_the_propagated_measurement_noise() {
    for (k, (pose, _, _, z, r)) in cases().into_iter().enumerate() {
        let lm = init_landmark(&pose, &z, &r, 3);
        // Jz = ∂g/∂z by central differences of the inverse observation
        let h = 1e-6;
        let mut jz = Matrix2::zeros();
        for j in 0..2 {
            let mut e = Vector2::zeros();
            e[j] = h;
            jz.set_column(
                j,
                &((inverse_observe(&pose, &(z + e)) - inverse_observe(&pose, &(z - e)))
                    / (2.0 * h)),
            );
        }
        let expect = jz * r * jz.transpose();
        assert!((lm.mean - inverse_observe(&pose, &z)).norm() < 1e-12);
        assert!(
            (lm.cov - expect).abs().max() < 1e-6 * expect.abs().max(),
            "case {k}: {} vs {expect}",
            lm.cov
        );
        assert_eq!(lm.born, 3);
    }
}

/// Sample mean and covariance (about the known mean, heading differences
/// wrapped) of draws `x`.
fn moments(x: &[Pose], mean: &Pose) -> (Vector3<f64>, Matrix3<f64>) {
    let n = x.len() as f64;
    let d: Vec<Vector3<f64>> = x
        .iter()
        .map(|p| Vector3::new(p.x - mean.x, p.y - mean.y, wrap_angle(p.z - mean.z)))
        .collect();
    let m = d.iter().sum::<Vector3<f64>>() / n;
    let c = d.iter().map(|v| v * v.transpose()).sum::<Matrix3<f64>>() / n;
    (m, c)
}

/// Checks `n` draws against `N(mean, cov)`:
///
/// - mean: `n · m̄ᵀ Σ⁻¹ m̄ ~ χ²(3)`; the bound 30 is its 1 − 1.4·10⁻⁶
///   quantile;
/// - covariance: `S_ij = (1/n) Σ d_i d_j` (known mean) has variance
///   `(Σ_ii Σ_jj + Σ_ij²)/n` for Gaussian draws; each of the 6 entries is
///   held to 5 standard deviations (two-sided 5.7·10⁻⁷ each by the CLT,
///   n = 20 000).
///
/// The seeds are fixed, so the test is deterministic; the bounds say that a
/// correct sampler would fail with probability < 10⁻⁵ for a random seed.
fn assert_gaussian_draws(x: &[Pose], mean: &Pose, cov: &Matrix3<f64>, what: &str) {
    let n = x.len() as f64;
    let (m, s) = moments(x, mean);
    let chi2 = n * (m.transpose() * cov.try_inverse().unwrap() * m)[0];
    assert!(chi2 < 30.0, "{what}: mean off, n·m̄ᵀΣ⁻¹m̄ = {chi2}");
    for i in 0..3 {
        for j in i..3 {
            let sd = ((cov[(i, i)] * cov[(j, j)] + cov[(i, j)].powi(2)) / n).sqrt();
            let z = (s[(i, j)] - cov[(i, j)]) / sd;
            assert!(
                z.abs() < 5.0,
                "{what}: cov[{i}{j}] {} vs {} ({z} sd)",
                s[(i, j)],
                cov[(i, j)]
            );
        }
    }
}

const DRAWS: usize = 20_000;

#[test]
fn pose_gaussian_draws_have_its_mean_and_covariance() {
    // correlated, with very different scales; the second mean heading sits
    // next to π so that the draws wrap
    let cov = Matrix3::new(0.3, 0.12, -0.01, 0.12, 0.2, 0.015, -0.01, 0.015, 0.004);
    for (k, mean) in [Pose::new(1.0, -2.0, 0.4), Pose::new(-5.0, 3.0, 3.1)]
        .into_iter()
        .enumerate()
    {
        let g = PoseGaussian::new(mean, &cov, cov.trace()).unwrap();
        let mut rng = stream(404, &[k as u64]);
        let x: Vec<Pose> = (0..DRAWS).map(|_| g.sample(&mut rng)).collect();
        assert!(
            x.iter()
                .all(|p| p.z > -std::f64::consts::PI && p.z <= std::f64::consts::PI)
        );
        assert_gaussian_draws(&x, &mean, &cov, &format!("mean {k}"));
    }
}

#[test]
fn fastslam2_draws_its_pose_from_the_refined_gaussian() {
    // a particle with a correlated predicted pose Gaussian, two known
    // landmarks, and a scan taken from a pose away from the predicted mean:
    // the refined Gaussian differs clearly from the predicted one, and the
    // particle's new pose must be a draw from the refined one
    let mut p = Particle::<TreeStore>::new(Pose::new(1.0, -2.0, 0.3));
    p.pv = Matrix3::new(0.4, 0.1, 0.01, 0.1, 0.6, -0.02, 0.01, -0.02, 0.01);
    let lms = [Vector2::new(12.0, 6.0), Vector2::new(-4.0, 9.0)];
    let truth = Pose::new(1.6, -2.5, 0.36);
    let mut z = Vec::new();
    for (k, m) in lms.iter().enumerate() {
        p.map.insert(
            k,
            Landmark::new(*m, Matrix2::new(0.05, 0.01, 0.01, 0.04), 0),
        );
        let zk = observe(&truth, m);
        z.push(Measurement {
            range: zk[0],
            bearing: zk[1],
            id: Some(k),
        });
    }
    let r = Matrix2::new(0.04, 0.0, 0.0, 4e-4);
    let matched = [(0, 0), (1, 1)];
    let mut out = ProposalGaussians::default();
    let mut x = Vec::with_capacity(DRAWS);
    for k in 0..DRAWS {
        let mut q = p.clone();
        let mut lin = Vec::new();
        let mut lms = Vec::new();
        assert!(q.matched_landmarks(&matched, &mut lms));
        let dlw = propose(
            &mut q.pose,
            &mut q.pv,
            &z,
            &matched,
            &lms,
            &r,
            &mut stream(405, &[k as u64]),
            &mut out,
            &mut lin,
        )
        .unwrap();
        assert!(dlw.is_finite());
        assert_eq!(q.pv, Matrix3::zeros());
        x.push(q.pose);
    }
    let (mean, cov) = out.proposal;
    assert_eq!(out.prior, (p.pose, p.pv));
    // the refinement moved the Gaussian: a sampler that drew from the
    // prediction would fail the mean bound by far
    let shift = mean - p.pose;
    let n = DRAWS as f64;
    assert!(n * (shift.transpose() * cov.try_inverse().unwrap() * shift)[0] > 1e3);
    assert!(cov.trace() < 0.5 * p.pv.trace());
    assert_gaussian_draws(&x, &mean, &cov, "propose");
}
