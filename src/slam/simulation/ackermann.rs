//! The Ackermann vehicle of the Victoria Park data set, tracking the
//! position of a laser mounted ahead of and beside the rear axle.
//!
//! Geometry: `L` axle to axle, `H` the lateral offset of the encoder wheel
//! (rear left) from the axle centre, the laser `a` ahead of the rear axle
//! and `b` to the side. The encoder measures `v_e` at the wheel; the speed
//! at the rear axle centre is `v = v_e / (1 − tan(α) H / L)`. The pose
//! `(x, y, φ)` is the laser's position and the vehicle's heading, and
//! (Euler step of length `dt`)
//!
//! ```text
//! ẋ = v cos φ − (v/L) tan α (a sin φ + b cos φ)
//! ẏ = v sin φ + (v/L) tan α (a cos φ − b sin φ)
//! φ̇ = (v/L) tan α
//! ```
//!
//! ```
//! use metapf::slam::simulation::ackermann::Ackermann;
//! use metapf::slam::simulation::vehicle::{Control, Pose, VehicleModel};
//! let car = Ackermann::victoria_park();
//! // Straight ahead: the laser moves like the axle.
//! let p = car.predict(&Pose::zeros(), &Control { v: 2.0, g: 0.0 }, 0.5);
//! assert!((p.x - 1.0).abs() < 1e-15 && p.y == 0.0 && p.z == 0.0);
//! let bad = Ackermann::new(2.83, 0.76, 3.78, f64::NAN);
//! assert!(bad.is_err());
//! # Ok::<(), metapf::Error>(())
//! ```

use nalgebra::{Matrix3, Matrix3x2};
use serde::{Deserialize, Serialize};

use super::vehicle::{Control, Pose, VehicleModel};
use crate::num::wrap_angle;
use crate::{Error, Result};

/// Ackermann model with an offset laser (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ackermann {
    /// Distance between the axles `L` \[m\].
    pub wheelbase: f64,
    /// Lateral offset of the encoder wheel from the rear axle centre `H` \[m\].
    pub encoder_offset: f64,
    /// Laser position ahead of the rear axle `a` \[m\].
    pub laser_ahead: f64,
    /// Laser position to the side of the vehicle's centre line `b` \[m\], positive
    /// to the left (as the equations of the module docs place it).
    pub laser_side: f64,
}

impl Ackermann {
    /// A model with the given `L`, `H`, `a`, `b` (metres); errors unless all
    /// are finite and `L > 0`.
    pub fn new(
        wheelbase: f64,
        encoder_offset: f64,
        laser_ahead: f64,
        laser_side: f64,
    ) -> Result<Self> {
        if !(wheelbase.is_finite() && wheelbase > 0.0) {
            return Err(Error::config(
                "wheelbase",
                format!("must be finite and > 0, got {wheelbase}"),
            ));
        }
        for (name, v) in [
            ("encoder_offset", encoder_offset),
            ("laser_ahead", laser_ahead),
            ("laser_side", laser_side),
        ] {
            if !v.is_finite() {
                return Err(Error::config(name, format!("must be finite, got {v}")));
            }
        }
        Ok(Ackermann {
            wheelbase,
            encoder_offset,
            laser_ahead,
            laser_side,
        })
    }

    /// The Victoria Park vehicle: `L = 2.83`, `H = 0.76`, `a = 3.78`,
    /// `b = 0.50` m.
    pub fn victoria_park() -> Self {
        Ackermann {
            wheelbase: 2.83,
            encoder_offset: 0.76,
            laser_ahead: 3.78,
            laser_side: 0.50,
        }
    }

    /// `1 − tan(α) H / L`, the factor between the encoder speed and the
    /// axle-centre speed. The model is defined only where it is positive
    /// (for the Victoria Park vehicle: α < 75°); see [`Self::check`].
    pub fn encoder_factor(&self, steering: f64) -> f64 {
        1.0 - steering.tan() * self.encoder_offset / self.wheelbase
    }

    /// Checks that a control can be applied: finite, and steering where
    /// [`Self::encoder_factor`] is at least 0.1 (the axle speed is then at
    /// most ten times the encoder's).
    pub fn check(&self, u: &Control) -> Result<()> {
        if !(u.v.is_finite() && u.g.is_finite()) {
            return Err(Error::input(
                "Ackermann control",
                format!("not finite: v = {}, g = {}", u.v, u.g),
            ));
        }
        if u.g.abs() >= std::f64::consts::FRAC_PI_2 || self.encoder_factor(u.g) < 0.1 {
            return Err(Error::input(
                "Ackermann control",
                format!(
                    "steering {} rad is outside the model's range (1 - tan(g) H/L < 0.1)",
                    u.g
                ),
            ));
        }
        Ok(())
    }
}

impl VehicleModel for Ackermann {
    fn predict(&self, pose: &Pose, u: &Control, dt: f64) -> Pose {
        let (l, a, b) = (self.wheelbase, self.laser_ahead, self.laser_side);
        let t = u.g.tan();
        let v = u.v / self.encoder_factor(u.g);
        let w = v / l * t; // yaw rate φ̇
        let (s, c) = pose.z.sin_cos();
        Pose::new(
            pose.x + dt * (v * c - w * (a * s + b * c)),
            pose.y + dt * (v * s + w * (a * c - b * s)),
            wrap_angle(pose.z + dt * w),
        )
    }

    fn jacobians(&self, pose: &Pose, u: &Control, dt: f64) -> (Matrix3<f64>, Matrix3x2<f64>) {
        let (l, h, a, b) = (
            self.wheelbase,
            self.encoder_offset,
            self.laser_ahead,
            self.laser_side,
        );
        let t = u.g.tan();
        let sec2 = 1.0 + t * t; // d tan(α)/dα
        let d = self.encoder_factor(u.g);
        let v = u.v / d;
        let w = v / l * t;
        // ∂v/∂v_e, ∂v/∂α (d' = −sec²α H/L), and the same for the yaw rate w = v tan α / L.
        let dv_dve = 1.0 / d;
        let dv_da = u.v * sec2 * h / (l * d * d);
        let dw_dve = dv_dve * t / l;
        let dw_da = (dv_da * t + v * sec2) / l;
        let (s, c) = pose.z.sin_cos();
        let (fwd_x, fwd_y) = (c, s); // ∂(ẋ, ẏ)/∂v
        let (lat_x, lat_y) = (-(a * s + b * c), a * c - b * s); // ∂(ẋ, ẏ)/∂w
        #[rustfmt::skip]
        let gv = Matrix3::new(
            1.0, 0.0, dt * (-v * s - w * (a * c - b * s)),
            0.0, 1.0, dt * (v * c - w * (a * s + b * c)),
            0.0, 0.0, 1.0,
        );
        #[rustfmt::skip]
        let gu = Matrix3x2::new(
            dt * (fwd_x * dv_dve + lat_x * dw_dve), dt * (fwd_x * dv_da + lat_x * dw_da),
            dt * (fwd_y * dv_dve + lat_y * dw_dve), dt * (fwd_y * dv_da + lat_y * dw_da),
            dt * dw_dve,                            dt * dw_da,
        );
        (gv, gu)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slam::simulation::vehicle::assert_jacobians_match_central_differences;
    use approx::assert_relative_eq;

    #[test]
    fn jacobians_match_central_differences() {
        assert_jacobians_match_central_differences(
            &Ackermann::victoria_park(),
            0.025,
            &[
                (1.0, -2.0, 0.3, 3.0, 0.2),
                (-50.0, 30.0, 3.1, 6.0, -0.55),
                (0.0, 0.0, -2.9, 0.5, 0.5),
                (10.0, 5.0, 1.6, -0.1, 0.0),
            ],
        );
    }

    #[test]
    fn circles_around_the_instant_centre() {
        // Constant steering: the rear axle centre moves on a circle of radius
        // L / tan α; the laser, rigidly attached, on a circle of its own about
        // the same centre. Small Euler steps must keep its distance to the
        // centre (up to O(dt) drift) and turn the heading by w·T.
        let car = Ackermann::victoria_park();
        let u = Control { v: 2.0, g: 0.3 };
        let radius = car.wheelbase / u.g.tan();
        // Rear axle centre at the origin heading +x: centre at (0, R). The
        // laser at (a, b) in the vehicle frame.
        let centre = nalgebra::Vector2::new(0.0, radius);
        let laser0 = nalgebra::Vector2::new(car.laser_ahead, car.laser_side);
        let r0 = (laser0 - centre).norm();
        let mut p = Pose::new(laser0.x, laser0.y, 0.0);
        let dt = 1e-4;
        let steps = 20_000; // 2 s
        for _ in 0..steps {
            p = car.predict(&p, &u, dt);
        }
        let r1 = (nalgebra::Vector2::new(p.x, p.y) - centre).norm();
        assert!((r1 - r0).abs() < 1e-3 * r0, "{r0} vs {r1}");
        let w = u.v / car.encoder_factor(u.g) * u.g.tan() / car.wheelbase;
        assert_relative_eq!(p.z, w * dt * steps as f64, epsilon = 1e-9);
    }

    #[test]
    fn encoder_speed_is_scaled_in_a_turn() {
        // Left turn (α > 0): the encoder wheel is on the inside (rear left),
        // slower than the axle centre, so v > v_e.
        let car = Ackermann::victoria_park();
        assert!(car.encoder_factor(0.3) < 1.0);
        assert!(car.encoder_factor(-0.3) > 1.0);
        assert_relative_eq!(car.encoder_factor(0.0), 1.0);
        assert!(car.check(&Control { v: 1.0, g: 0.6 }).is_ok());
        assert!(car.check(&Control { v: 1.0, g: 1.4 }).is_err());
        assert!(
            car.check(&Control {
                v: f64::NAN,
                g: 0.0
            })
            .is_err()
        );
        assert!(Ackermann::new(0.0, 0.76, 3.78, 0.5).is_err());
    }
}
