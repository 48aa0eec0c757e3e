//! The odometry factor between two consecutive scan poses.
//!
//! One control step moves three pose states with two noisy controls: its
//! covariance `Gu Q Guᵀ` has rank 2, so a factor between the poses of
//! consecutive control steps would have no inverse. The smoother therefore
//! keeps one pose per scan and composes the `n` control steps between two
//! scans into one relative motion, linearised in the control noise at the
//! measured controls (the FastSLAM 2.0 predict of `docs/design.md`, "FastSLAM
//! 2.0, step by step", run from the zero pose in the frame of the segment's
//! first pose):
//!
//! `Δ = f(…f(0, ũ₁)…, ũₙ)`, `Σ ← Gv Σ Gvᵀ + Gu Q Guᵀ` from `Σ = 0`.
//!
//! With `n ≥ 2` steps of a moving vehicle the columns of the `Gu` of the
//! different steps span all three directions and `Σ` has full rank; this is
//! checked (smallest eigenvalue at least [`MIN_EIGEN_RATIO`] times the
//! largest), never forced by adding an epsilon. Working in the frame of the
//! first pose makes `Δ` and `Σ` constants, which needs a motion model that
//! commutes with rigid motions of the plane, `f(X ⊕ Y, u) = X ⊕ f(Y, u)`
//! (true of every planar kinematic model; [`Segment::new`] checks it).
//!
//! Residual of the segment from `Xa` to `Xb`: `e = (Xa⁻¹ ∘ Xb) − Δ` (heading
//! wrapped), i.e. `[R(φa)ᵀ (pb − pa) − Δxy, φb − φa − Δφ]`, distributed
//! `N(0, Σ)` to first order in the control noise.

use crate::error::{Error, Result};
use crate::num::wrap_angle;
use crate::slam::estimators::fastslam::gauss::pose_delta;
use crate::slam::simulation::vehicle::{Control, Pose, VehicleModel};
use nalgebra::{Matrix2, Matrix3, SymmetricEigen, Vector3};

/// `Σ` is accepted as full rank when `λ_min ≥ MIN_EIGEN_RATIO · λ_max`.
pub const MIN_EIGEN_RATIO: f64 = 1e-12;

/// `X ⊕ Y`: pose `Y`, given in the frame of `X`, in the world frame.
pub fn compose(x: &Pose, y: &Pose) -> Pose {
    let (s, c) = x.z.sin_cos();
    Pose::new(
        x.x + c * y.x - s * y.y,
        x.y + s * y.x + c * y.y,
        wrap_angle(x.z + y.z),
    )
}

/// `Xa⁻¹ ∘ Xb`: pose `Xb` in the frame of `Xa`.
pub fn relative(a: &Pose, b: &Pose) -> Pose {
    let (s, c) = a.z.sin_cos();
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    Pose::new(c * dx + s * dy, -s * dx + c * dy, wrap_angle(b.z - a.z))
}

/// The control steps between two scans, composed.
#[derive(Debug, Clone)]
pub struct Segment {
    /// The relative motion `Δ` after each step (`deltas[n-1] = Δ`).
    deltas: Vec<Pose>,
    /// `Cov(δy_j, δy_n) Σ⁻¹` for each step `j` (the gain that spreads the end
    /// residual over the intermediate poses; identity at `j = n`).
    gains: Vec<Matrix3<f64>>,
    /// `L⁻¹` with `Σ = L Lᵀ` (whitens the residual).
    whiten: Matrix3<f64>,
}

impl Segment {
    /// Composes the controls `(u, dt)` (at least one) with control noise
    /// `q`. Errors when the composed covariance is rank deficient (one
    /// control step, or a vehicle that does not move) or when `model` does
    /// not commute with rigid motions; `what` names the segment.
    pub fn new(
        model: &dyn VehicleModel,
        controls: &[(Control, f64)],
        q: &Matrix2<f64>,
        what: &str,
    ) -> Result<Segment> {
        let n = controls.len();
        let mut y = Pose::zeros();
        let mut sigma = Matrix3::zeros();
        let mut deltas = Vec::with_capacity(n);
        let mut sigmas = Vec::with_capacity(n);
        let mut gvs = Vec::with_capacity(n);
        let probe = Pose::new(3.0, -2.0, 2.5);
        let mut moved = probe;
        for (u, dt) in controls {
            let (gv, gu) = model.jacobians(&y, u, *dt);
            sigma = gv * sigma * gv.transpose() + gu * q * gu.transpose();
            sigma = (sigma + sigma.transpose()) * 0.5;
            y = model.predict(&y, u, *dt);
            moved = model.predict(&moved, u, *dt);
            deltas.push(y);
            sigmas.push(sigma);
            gvs.push(gv);
        }
        if pose_delta(&moved, &compose(&probe, &y)).amax() > 1e-9 * (1.0 + y.xy().norm()) {
            return Err(Error::input(
                what,
                "the motion model does not commute with rigid motions of the plane; \
                 the smoother needs f(X ⊕ Y, u) = X ⊕ f(Y, u)",
            ));
        }
        let eig = SymmetricEigen::new(sigma).eigenvalues;
        let (lo, hi) = (eig.min(), eig.max());
        let chol = (lo >= MIN_EIGEN_RATIO * hi && hi > 0.0)
            .then(|| sigma.cholesky())
            .flatten()
            .ok_or_else(|| {
                Error::input(
                    what,
                    format!(
                        "the {n} control step(s) give a rank-deficient odometry covariance \
                         (eigenvalues {lo:.3e} .. {hi:.3e}); the smoother needs at least two \
                         control steps of a moving vehicle between scans"
                    ),
                )
            })?;
        let whiten = chol
            .l()
            .try_inverse()
            .ok_or_else(|| Error::input(what, "odometry covariance not invertible"))?;
        let sigma_inv = whiten.transpose() * whiten;
        // Φ(n, j) = Gv_{n-1} ⋯ Gv_{j+1}: propagates δy_j to δy_n.
        let mut gains = vec![Matrix3::identity(); n];
        let mut phi = Matrix3::identity();
        for j in (0..n).rev() {
            gains[j] = sigmas[j] * phi.transpose() * sigma_inv;
            phi *= gvs[j];
        }
        Ok(Segment {
            deltas,
            gains,
            whiten,
        })
    }

    /// Number of control steps.
    pub fn steps(&self) -> usize {
        self.deltas.len()
    }

    /// The whitened residual `L⁻¹ e` and its Jacobians with respect to `Xa`
    /// and `Xb`.
    pub fn residual(&self, a: &Pose, b: &Pose) -> (Vector3<f64>, Matrix3<f64>, Matrix3<f64>) {
        let e = pose_delta(&relative(a, b), self.delta());
        let (s, c) = a.z.sin_cos();
        let (dx, dy) = (b.x - a.x, b.y - a.y);
        #[rustfmt::skip]
        let ja = Matrix3::new(
            -c, -s, -s * dx + c * dy,
            s, -c, -c * dx - s * dy,
            0.0, 0.0, -1.0,
        );
        #[rustfmt::skip]
        let jb = Matrix3::new(
            c, s, 0.0,
            -s, c, 0.0,
            0.0, 0.0, 1.0,
        );
        (self.whiten * e, self.whiten * ja, self.whiten * jb)
    }

    /// The composed motion `Δ`.
    pub fn delta(&self) -> &Pose {
        self.deltas.last().expect("a segment has at least one step")
    }

    /// The pose after each control step given the segment's end poses: the
    /// mean of the linearised intermediate poses conditioned on the end
    /// residual, `Xa ⊕ (Δ_j + Cov(δy_j, δy_n) Σ⁻¹ e)`. The last one is `Xb`
    /// (up to rounding).
    pub fn interpolate(&self, a: &Pose, b: &Pose) -> impl Iterator<Item = Pose> + '_ {
        let e = pose_delta(&relative(a, b), self.delta());
        let a = *a;
        self.deltas
            .iter()
            .zip(&self.gains)
            .map(move |(d, k)| compose(&a, &(d + k * e)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slam::simulation::vehicle::Bicycle;
    use approx::assert_relative_eq;

    fn q() -> Matrix2<f64> {
        Matrix2::from_diagonal(&nalgebra::Vector2::new(0.01, 1f64.to_radians().powi(2)))
    }

    fn controls(n: usize) -> Vec<(Control, f64)> {
        (0..n)
            .map(|k| {
                (
                    Control {
                        v: 1.0,
                        g: 0.2 - 0.05 * k as f64,
                    },
                    0.05,
                )
            })
            .collect()
    }

    #[test]
    fn one_step_is_rank_deficient_and_four_are_not() {
        let car = Bicycle::new(4.0).unwrap();
        let err = Segment::new(&car, &controls(1), &q(), "segment 7").unwrap_err();
        assert!(err.to_string().contains("segment 7"), "{err}");
        assert!(err.to_string().contains("rank-deficient"), "{err}");
        let stop = [(Control { v: 0.0, g: 0.1 }, 0.05); 4];
        assert!(Segment::new(&car, &stop, &q(), "s").is_err());
        assert_eq!(
            Segment::new(&car, &controls(4), &q(), "s").unwrap().steps(),
            4
        );
    }

    #[test]
    fn residual_jacobians_match_central_differences() {
        let car = Bicycle::new(4.0).unwrap();
        let seg = Segment::new(&car, &controls(4), &q(), "s").unwrap();
        let a = Pose::new(1.0, -2.0, 3.0);
        let b = Pose::new(1.1, -1.95, -3.1);
        let (_, ja, jb) = seg.residual(&a, &b);
        let h = 1e-6;
        for j in 0..3 {
            let mut d = Pose::zeros();
            d[j] = h;
            let num_a = (seg.residual(&(a + d), &b).0 - seg.residual(&(a - d), &b).0) / (2.0 * h);
            let num_b = (seg.residual(&a, &(b + d)).0 - seg.residual(&a, &(b - d)).0) / (2.0 * h);
            for i in 0..3 {
                assert_relative_eq!(ja[(i, j)], num_a[i], epsilon = 1e-4, max_relative = 1e-6);
                assert_relative_eq!(jb[(i, j)], num_b[i], epsilon = 1e-4, max_relative = 1e-6);
            }
        }
    }

    #[test]
    fn interpolation_follows_the_controls_and_ends_at_the_end_pose() {
        let car = Bicycle::new(4.0).unwrap();
        let u = controls(4);
        let seg = Segment::new(&car, &u, &q(), "s").unwrap();
        let a = Pose::new(5.0, 1.0, 3.1);
        let mut x = a;
        let exact: Vec<Pose> = u
            .iter()
            .map(|(u, dt)| {
                x = car.predict(&x, u, *dt);
                x
            })
            .collect();
        // Zero residual: the intermediate poses are the dead reckoning.
        for (p, e) in seg.interpolate(&a, &x).zip(&exact) {
            assert!(pose_delta(&p, e).amax() < 1e-12);
        }
        // A perturbed end pose is met exactly at the last step.
        let b = x + Pose::new(0.01, -0.02, 0.003);
        let last = seg.interpolate(&a, &b).last().unwrap();
        assert!(pose_delta(&last, &b).amax() < 1e-12);
    }
}
