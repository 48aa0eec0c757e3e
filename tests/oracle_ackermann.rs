//! The Ackermann model (Victoria Park vehicle) against the exact solution of
//! its kinematics under constant controls, derived here from the geometry
//! alone: the rear axle centre turns about the instant centre at distance
//! `R = L / tan α` to its left; the encoder wheel, `H` to the left of the
//! axle centre, is at radius `R − H`, so it measures `v_e = ω (R − H)`;
//! the laser, rigidly at `(a, b)` in the vehicle frame, follows.
//!
//! The model's Euler step must agree with this solution to `O(dt²)` per step
//! and converge to it at first order over a fixed time.

use metapf::num::wrap_angle;
use metapf::slam::simulation::ackermann::Ackermann;
use metapf::slam::simulation::vehicle::{Control, Pose, VehicleModel};
use nalgebra::Vector2;

/// The laser pose after `t` seconds of constant encoder speed `ve` and
/// steering `alpha` (`alpha ≠ 0`), from laser pose `p0`.
fn exact(car: &Ackermann, p0: &Pose, ve: f64, alpha: f64, t: f64) -> Pose {
    let (l, h, a, b) = (
        car.wheelbase,
        car.encoder_offset,
        car.laser_ahead,
        car.laser_side,
    );
    let rot = |phi: f64, v: Vector2<f64>| {
        let (s, c) = phi.sin_cos();
        Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
    };
    let radius = l / alpha.tan(); // signed: > 0 turns left
    let omega = ve / (radius - h); // yaw rate from the encoder wheel's circle
    let phi0 = p0.z;
    let axle0 = Vector2::new(p0.x, p0.y) - rot(phi0, Vector2::new(a, b));
    let centre = axle0 + rot(phi0, Vector2::new(0.0, radius));
    let phi = phi0 + omega * t;
    let axle = centre + rot(phi, Vector2::new(0.0, -radius));
    let laser = axle + rot(phi, Vector2::new(a, b));
    Pose::new(laser.x, laser.y, wrap_angle(phi))
}

fn run(car: &Ackermann, p0: &Pose, u: &Control, t: f64, steps: usize) -> Pose {
    let dt = t / steps as f64;
    (0..steps).fold(*p0, |p, _| car.predict(&p, u, dt))
}

fn err(a: &Pose, b: &Pose) -> f64 {
    ((a.x - b.x).powi(2) + (a.y - b.y).powi(2) + wrap_angle(a.z - b.z).powi(2)).sqrt()
}

const CASES: [(f64, f64, f64, f64, f64); 4] = [
    // x, y, φ, v_e, α
    (0.0, 0.0, 0.0, 3.0, 0.3),
    (-20.0, 15.0, 2.8, 5.0, -0.45),
    (4.0, -7.0, -1.9, 1.5, 0.6),
    (100.0, 50.0, 3.1, 8.0, -0.1),
];

#[test]
fn euler_step_converges_to_the_exact_motion_at_first_order() {
    let car = Ackermann::victoria_park();
    for &(x, y, phi, ve, alpha) in &CASES {
        let p0 = Pose::new(x, y, phi);
        let u = Control { v: ve, g: alpha };
        let t = 2.0;
        let truth = exact(&car, &p0, ve, alpha, t);
        let e1 = err(&run(&car, &p0, &u, t, 2_000), &truth);
        let e2 = err(&run(&car, &p0, &u, t, 4_000), &truth);
        // global error of an Euler scheme ~ C dt: halving dt halves it
        assert!(e1 < 5e-2, "case {x},{y}: error {e1} with dt = 1 ms");
        assert!(
            (e1 / e2 - 2.0).abs() < 0.05,
            "case {x},{y}: order ratio {}",
            e1 / e2
        );
        // the heading is exact at any step (constant yaw rate)
        assert!(wrap_angle(run(&car, &p0, &u, t, 7).z - truth.z).abs() < 1e-12);
    }
}

#[test]
fn one_step_has_second_order_local_error() {
    let car = Ackermann::victoria_park();
    for &(x, y, phi, ve, alpha) in &CASES {
        let p0 = Pose::new(x, y, phi);
        let u = Control { v: ve, g: alpha };
        let e = |dt: f64| err(&car.predict(&p0, &u, dt), &exact(&car, &p0, ve, alpha, dt));
        let (a, b) = (e(0.02), e(0.01));
        assert!(
            (a / b - 4.0).abs() < 0.1,
            "case {x},{y}: local order ratio {}",
            a / b
        );
    }
}

#[test]
fn encoder_factor_is_the_ratio_of_the_wheel_and_axle_radii() {
    // v / v_e = R / (R − H) with R = L / tan α
    let car = Ackermann::victoria_park();
    for alpha in [-0.6, -0.3, -0.05, 0.05, 0.3, 0.6] {
        let radius = car.wheelbase / f64::tan(alpha);
        let expect = (radius - car.encoder_offset) / radius;
        assert!(
            (car.encoder_factor(alpha) - expect).abs() < 1e-14,
            "α = {alpha}: {} vs {expect}",
            car.encoder_factor(alpha)
        );
    }
}
