//! Vehicle motion models: the [`VehicleModel`] trait and Bailey's
//! [`Bicycle`] model used by the paper's simulator.

use crate::error::{Error, Result};
use crate::num::wrap_angle;
use nalgebra::{Matrix3, Matrix3x2, Vector3};
use serde::{Deserialize, Serialize};

/// A vehicle pose `[x (m), y (m), φ (rad, wrapped to (-π, π])]`.
pub type Pose = Vector3<f64>;

/// A control input: speed `v` (m/s) and steering angle `g` (rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Control {
    /// Forward speed (m/s).
    pub v: f64,
    /// Steering angle (rad).
    pub g: f64,
}

impl Control {
    /// `[v, g]` as a vector (for covariance algebra).
    pub fn as_vector(&self) -> nalgebra::Vector2<f64> {
        nalgebra::Vector2::new(self.v, self.g)
    }
}

/// A motion model `x' = f(x, u, dt)` with its Jacobians.
pub trait VehicleModel: Send + Sync + std::fmt::Debug {
    /// The pose after applying control `u` for `dt` seconds from `pose`
    /// (heading wrapped to (-π, π]).
    fn predict(&self, pose: &Pose, u: &Control, dt: f64) -> Pose;
    /// `(Gv, Gu)`: the Jacobians `∂f/∂pose` (3×3) and `∂f/∂u` (3×2) at
    /// `(pose, u)`.
    fn jacobians(&self, pose: &Pose, u: &Control, dt: f64) -> (Matrix3<f64>, Matrix3x2<f64>);
    /// The control `(u, dt)` prepared for [`VehicleModel::step`] at many
    /// poses: a model may compute its terms that do not depend on the pose
    /// once here (the default keeps none).
    fn prepare(&self, u: &Control, dt: f64) -> ControlStep {
        ControlStep {
            u: *u,
            dt,
            terms: [0.0; 4],
        }
    }
    /// `(f(pose, u, dt), Gv, Gu)` for a control from
    /// [`VehicleModel::prepare`]: bit for bit [`VehicleModel::predict`] and
    /// [`VehicleModel::jacobians`] (the default calls both; a model may share
    /// their work, e.g. a sine of the heading).
    fn step(&self, pose: &Pose, c: &ControlStep) -> (Pose, Matrix3<f64>, Matrix3x2<f64>) {
        let (gv, gu) = self.jacobians(pose, &c.u, c.dt);
        (self.predict(pose, &c.u, c.dt), gv, gu)
    }
}

/// One control prepared by [`VehicleModel::prepare`] for
/// [`VehicleModel::step`] at many poses (e.g. every particle's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlStep {
    /// The control.
    pub u: Control,
    /// The time step (s).
    pub dt: f64,
    /// The model's terms of `(u, dt)` that do not depend on the pose
    /// (model-specific; the default methods use none).
    pub terms: [f64; 4],
}

/// Bailey's bicycle model (the motion model of the paper's simulator):
///
/// `x += V dt cos(φ+G)`, `y += V dt sin(φ+G)`, `φ += V dt sin(G) / WB`.
///
/// ```
/// use metapf::slam::simulation::vehicle::{Bicycle, Control, Pose, VehicleModel};
/// let car = Bicycle::new(4.0)?;
/// let p = car.predict(&Pose::zeros(), &Control { v: 1.0, g: 0.0 }, 0.5);
/// assert!((p.x - 0.5).abs() < 1e-15 && p.y == 0.0 && p.z == 0.0);
/// # Ok::<(), metapf::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Bicycle {
    /// Wheelbase `WB` (m).
    pub wheelbase: f64,
}

impl Bicycle {
    /// A bicycle with wheelbase `wheelbase` (m); errors unless finite and > 0.
    pub fn new(wheelbase: f64) -> Result<Self> {
        if !(wheelbase.is_finite() && wheelbase > 0.0) {
            return Err(Error::config(
                "wheelbase",
                format!("must be finite and > 0, got {wheelbase}"),
            ));
        }
        Ok(Bicycle { wheelbase })
    }
}

impl VehicleModel for Bicycle {
    fn predict(&self, pose: &Pose, u: &Control, dt: f64) -> Pose {
        self.step(pose, &self.prepare(u, dt)).0
    }

    fn jacobians(&self, pose: &Pose, u: &Control, dt: f64) -> (Matrix3<f64>, Matrix3x2<f64>) {
        let (_, gv, gu) = self.step(pose, &self.prepare(u, dt));
        (gv, gu)
    }

    /// Terms `[V dt, V dt sin(G) / WB, dt sin(G) / WB, V dt cos(G) / WB]`.
    #[inline]
    fn prepare(&self, u: &Control, dt: f64) -> ControlStep {
        let (s, wb) = (u.v * dt, self.wheelbase);
        let (sg, cg) = (u.g.sin(), u.g.cos());
        ControlStep {
            u: *u,
            dt,
            terms: [s, s * sg / wb, dt * sg / wb, s * cg / wb],
        }
    }

    /// One `sin`/`cos` of `φ + G` for the pose and both Jacobians.
    #[inline]
    fn step(&self, pose: &Pose, c: &ControlStep) -> (Pose, Matrix3<f64>, Matrix3x2<f64>) {
        let [s, turn, gu20, gu21] = c.terms;
        let a = pose.z + c.u.g;
        let (sa, ca) = a.sin_cos();
        let next = Pose::new(pose.x + s * ca, pose.y + s * sa, wrap_angle(pose.z + turn));
        #[rustfmt::skip]
        let gv = Matrix3::new(
            1.0, 0.0, -s * sa,
            0.0, 1.0, s * ca,
            0.0, 0.0, 1.0,
        );
        let dt = c.dt;
        #[rustfmt::skip]
        let gu = Matrix3x2::new(
            dt * ca, -s * sa,
            dt * sa, s * ca,
            gu20, gu21,
        );
        (next, gv, gu)
    }
}

/// Test helper: asserts that `model`'s Jacobians match central differences
/// of its `predict` (step `1e-6`, heading differences wrapped, to `1e-8`) at
/// every `(x, y, φ, v, g)` of `cases`, for a step of `dt` seconds.
#[cfg(test)]
pub(crate) fn assert_jacobians_match_central_differences(
    model: &dyn VehicleModel,
    dt: f64,
    cases: &[(f64, f64, f64, f64, f64)],
) {
    use crate::slam::estimators::fastslam::gauss::pose_delta as diff;
    use approx::assert_relative_eq;
    let h = 1e-6;
    for &(x, y, phi, v, g) in cases {
        let p = Pose::new(x, y, phi);
        let u = Control { v, g };
        let (gv, gu) = model.jacobians(&p, &u, dt);
        for j in 0..3 {
            let mut e = Pose::zeros();
            e[j] = h;
            let d = diff(
                &model.predict(&(p + e), &u, dt),
                &model.predict(&(p - e), &u, dt),
            ) / (2.0 * h);
            for i in 0..3 {
                assert_relative_eq!(gv[(i, j)], d[i], epsilon = 1e-8);
            }
        }
        for j in 0..2 {
            let (mut up, mut um) = (u, u);
            if j == 0 {
                up.v += h;
                um.v -= h;
            } else {
                up.g += h;
                um.g -= h;
            }
            let d = diff(&model.predict(&p, &up, dt), &model.predict(&p, &um, dt)) / (2.0 * h);
            for i in 0..3 {
                assert_relative_eq!(gu[(i, j)], d[i], epsilon = 1e-8);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn jacobians_match_central_differences() {
        assert_jacobians_match_central_differences(
            &Bicycle::new(4.0).unwrap(),
            0.05,
            &[
                (1.0, -2.0, 0.3, 1.0, 0.2),
                (-5.0, 3.0, 3.0, 3.0, -0.5),
                (0.0, 0.0, -2.9, 0.5, 0.52),
            ],
        );
    }

    /// `Bicycle::step` (one sin/cos of `φ + G`, the control's terms from
    /// `prepare`) gives bit for bit the textbook formulas, each evaluated on
    /// its own, and `predict`/`jacobians` (which go through it) too.
    #[test]
    fn step_is_the_separate_formulas_bit_for_bit() {
        use crate::rng::stream;
        use rand::RngExt;
        let mut rng = stream(21, &[0]);
        let bits = |m: &[f64]| m.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        for _ in 0..2000 {
            let car = Bicycle::new(rng.random_range(0.5..5.0)).unwrap();
            let pose = Pose::new(
                rng.random_range(-50.0..50.0),
                rng.random_range(-50.0..50.0),
                rng.random_range(-3.2..3.2),
            );
            let u = Control {
                v: rng.random_range(-1.0..10.0),
                g: rng.random_range(-0.6..0.6),
            };
            let dt = rng.random_range(0.001..0.5);
            let (a, s, wb) = (pose.z + u.g, u.v * dt, car.wheelbase);
            let x = Pose::new(
                pose.x + s * a.cos(),
                pose.y + s * a.sin(),
                wrap_angle(pose.z + s * u.g.sin() / wb),
            );
            #[rustfmt::skip]
            let gv = Matrix3::new(
                1.0, 0.0, -s * a.sin(),
                0.0, 1.0, s * a.cos(),
                0.0, 0.0, 1.0,
            );
            #[rustfmt::skip]
            let gu = Matrix3x2::new(
                dt * a.cos(), -s * a.sin(),
                dt * a.sin(), s * a.cos(),
                dt * u.g.sin() / wb, s * u.g.cos() / wb,
            );
            let (x1, gv1, gu1) = car.step(&pose, &car.prepare(&u, dt));
            assert_eq!(bits(x1.as_slice()), bits(x.as_slice()));
            assert_eq!(bits(gv1.as_slice()), bits(gv.as_slice()));
            assert_eq!(bits(gu1.as_slice()), bits(gu.as_slice()));
            let (gv2, gu2) = car.jacobians(&pose, &u, dt);
            assert_eq!(car.predict(&pose, &u, dt), x1);
            assert_eq!((gv2, gu2), (gv1, gu1));
        }
    }

    #[test]
    fn predict_turns_and_wraps() {
        let car = Bicycle::new(4.0).unwrap();
        // Heading near +pi turning left wraps to near -pi.
        let p = car.predict(&Pose::new(0.0, 0.0, 3.0), &Control { v: 10.0, g: 0.5 }, 1.0);
        assert!(p.z < 0.0 && p.z > -std::f64::consts::PI);
        assert_relative_eq!(
            p.z,
            3.0 + 10.0 * 0.5f64.sin() / 4.0 - 2.0 * std::f64::consts::PI,
            epsilon = 1e-15
        );
        assert_relative_eq!(p.x, 10.0 * (3.5f64).cos(), epsilon = 1e-12);
    }

    #[test]
    fn new_rejects_bad_wheelbase() {
        assert!(Bicycle::new(0.0).is_err());
        assert!(Bicycle::new(f64::NAN).is_err());
        assert!(Bicycle::new(-1.0).is_err());
    }
}
