//! The simulator of the paper's scenario (Bailey & Nieto's FastSLAM
//! simulator): a bicycle vehicle steered around a waypoint loop, measured
//! controls, and range-bearing scans of a point-landmark map.
//!
//! All data randomness (control and sensor noise) is drawn from
//! `stream(seed, &[purpose::DATA, ..])` only, so every filter, seed and
//! particle count fed the log of run `seed` sees exactly the same data
//! (common random numbers); filters draw from their own streams.

use super::sensor::observe;
use super::vehicle::{Bicycle, Control, Pose, VehicleModel};
use crate::error::{Error, Result};
use crate::num::wrap_angle;
use crate::rng::{purpose, stream};
use crate::slam::log::{Event, Fix, Measurement, SlamLog};
use crate::slam::maps::map::Map;
use nalgebra::{Matrix2, Vector2};
use rand::RngExt;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;
use std::sync::Arc;

/// Sub-tag of the data stream for the control noise of step `k`:
/// `stream(seed, &[purpose::DATA, CONTROL_NOISE, k])`.
pub const CONTROL_NOISE: u64 = 1;
/// Sub-tag of the data stream for the sensor noise of observation epoch `e`:
/// `stream(seed, &[purpose::DATA, SENSOR_NOISE, e])`.
pub const SENSOR_NOISE: u64 = 2;

/// Simulator settings. Angles are in degrees in the configuration (as in
/// the paper's Table 1) and converted to radians by the accessors.
///
/// Deserialising fills missing fields from [`SimConfig::paper`], so a
/// configuration file only needs the fields it overrides:
///
/// ```
/// use metapf::slam::simulation::sim::SimConfig;
/// let cfg: SimConfig = toml::from_str("loops = 2\nspeed = 2.0").unwrap();
/// assert_eq!((cfg.loops, cfg.speed, cfg.observe_every), (2, 2.0, 4));
/// cfg.validate()?;
/// # Ok::<(), metapf::Error>(())
/// ```
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// Vehicle speed `V` (m/s).
    pub speed: f64,
    /// Wheelbase `WB` (m).
    pub wheelbase: f64,
    /// Control period `dt` (s).
    pub dt: f64,
    /// Maximum steering angle `MAXG` (degrees).
    pub max_steer_deg: f64,
    /// Maximum steering rate `RATEG` (degrees/s).
    pub steer_rate_deg: f64,
    /// Speed noise σV (m/s).
    pub sigma_v: f64,
    /// Steering noise σG (degrees).
    pub sigma_g_deg: f64,
    /// Observe after every `observe_every`-th control step (an integer count:
    /// the reference accumulates `dt` in floating point, which at
    /// `dt = 0.025` observes every 9th step instead of every 8th).
    pub observe_every: usize,
    /// Sensor range `MAX_RANGE` (m); landmarks must also lie in the forward
    /// half-plane (|bearing| < 90°).
    pub max_range: f64,
    /// Range noise σr (m).
    pub sigma_r: f64,
    /// Bearing noise σb (degrees).
    pub sigma_b_deg: f64,
    /// Distance (m) at which a waypoint counts as reached (`AT_WAYPOINT`).
    pub at_waypoint: f64,
    /// Number of loops around the waypoints; the run stops on reaching the
    /// last waypoint of the last loop.
    pub loops: usize,
    /// Add control noise to the controls the filter sees (`false`: they are
    /// the true controls; the log's `Q` is unchanged).
    pub control_noise: bool,
    /// Add sensor noise to the measurements (`false`: exact; the log's `R`
    /// is unchanged).
    pub sensor_noise: bool,
    /// Give each measurement its landmark id (known data association).
    pub known_association: bool,
    /// Safety cap on the number of control steps (a waypoint the vehicle
    /// cannot reach would otherwise loop forever).
    pub max_steps: usize,
}

impl Default for SimConfig {
    /// [`SimConfig::paper`].
    fn default() -> Self {
        SimConfig::paper()
    }
}

impl SimConfig {
    /// The names [`SimConfig::preset`] knows.
    pub const PRESETS: [&'static str; 2] = ["paper", "bailey-default"];
    /// Particle count of Bailey & Nieto's default FastSLAM configuration (a
    /// filter setting that goes with [`SimConfig::bailey_default`]).
    pub const BAILEY_PARTICLES: usize = 100;
    /// Their resampling threshold: resample when `N_eff < 0.75 N`.
    pub const BAILEY_ESS_THRESHOLD: f64 = 0.75;

    /// The paper's Table 1: V = 1 m/s, WB = 4 m, dt = 1/20 s, MAXG = 30°,
    /// RATEG = 20°/s, σV = 0.1 m/s, σG = 1°, observations every 0.2 s
    /// (4 control steps), MAX_RANGE = 30 m, σr = 0.1 m, σb = 1°, one loop.
    pub fn paper() -> Self {
        SimConfig {
            speed: 1.0,
            wheelbase: 4.0,
            dt: 1.0 / 20.0,
            max_steer_deg: 30.0,
            steer_rate_deg: 20.0,
            sigma_v: 0.1,
            sigma_g_deg: 1.0,
            observe_every: 4,
            max_range: 30.0,
            sigma_r: 0.1,
            sigma_b_deg: 1.0,
            at_waypoint: 1.0,
            loops: 1,
            control_noise: true,
            sensor_noise: true,
            known_association: true,
            max_steps: 2_000_000,
        }
    }

    /// The defaults of Bailey & Nieto's simulator: V = 3 m/s, WB = 4 m,
    /// dt = 0.025 s, σV = 0.3 m/s, σG = 3°, observations every 8 control
    /// steps (0.2 s), MAX_RANGE = 30 m, σr = 0.1 m, σb = 1°, MAXG = 30°,
    /// RATEG = 20°/s and, as there, two loops. Its filter settings are
    /// [`SimConfig::BAILEY_PARTICLES`] particles and resampling below
    /// [`SimConfig::BAILEY_ESS_THRESHOLD`]` · N`.
    pub fn bailey_default() -> Self {
        SimConfig {
            speed: 3.0,
            dt: 0.025,
            sigma_v: 0.3,
            sigma_g_deg: 3.0,
            observe_every: 8,
            loops: 2,
            ..SimConfig::paper()
        }
    }

    /// A preset by name (see [`SimConfig::PRESETS`]).
    ///
    /// ```
    /// use metapf::slam::simulation::sim::SimConfig;
    /// assert_eq!(SimConfig::preset("paper")?, SimConfig::paper());
    /// let e = SimConfig::preset("papr").unwrap_err().to_string();
    /// assert!(e.contains("bailey-default"));
    /// # Ok::<(), metapf::Error>(())
    /// ```
    pub fn preset(name: &str) -> Result<Self> {
        match name {
            "paper" => Ok(SimConfig::paper()),
            "bailey-default" => Ok(SimConfig::bailey_default()),
            _ => Err(Error::config(
                "preset",
                format!(
                    "unknown simulator preset `{name}`; known: {}",
                    SimConfig::PRESETS.join(", ")
                ),
            )),
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        let positive = [
            ("speed", self.speed),
            ("wheelbase", self.wheelbase),
            ("dt", self.dt),
            ("steer_rate_deg", self.steer_rate_deg),
            ("max_range", self.max_range),
            ("sigma_r", self.sigma_r),
            ("sigma_b_deg", self.sigma_b_deg),
            ("at_waypoint", self.at_waypoint),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::config(
                    field,
                    format!("must be finite and > 0, got {v}"),
                ));
            }
        }
        for (field, v) in [("sigma_v", self.sigma_v), ("sigma_g_deg", self.sigma_g_deg)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::config(
                    field,
                    format!("must be finite and >= 0, got {v}"),
                ));
            }
        }
        if !(self.max_steer_deg > 0.0 && self.max_steer_deg < 90.0) {
            return Err(Error::config(
                "max_steer_deg",
                format!("must be in (0, 90) degrees, got {}", self.max_steer_deg),
            ));
        }
        for (field, v) in [
            ("observe_every", self.observe_every),
            ("loops", self.loops),
            ("max_steps", self.max_steps),
        ] {
            if v == 0 {
                return Err(Error::config(field, "must be at least 1"));
            }
        }
        Ok(())
    }

    /// `MAXG` in radians.
    pub fn max_steer(&self) -> f64 {
        self.max_steer_deg.to_radians()
    }
    /// `RATEG` in radians per second.
    pub fn steer_rate(&self) -> f64 {
        self.steer_rate_deg.to_radians()
    }
    /// `Q = diag(σV², σG²)` (σG in radians), the control noise covariance.
    pub fn q(&self) -> Matrix2<f64> {
        Matrix2::from_diagonal(&Vector2::new(
            self.sigma_v.powi(2),
            self.sigma_g_deg.to_radians().powi(2),
        ))
    }
    /// `R = diag(σr², σb²)` (σb in radians), the measurement noise covariance.
    pub fn r(&self) -> Matrix2<f64> {
        Matrix2::from_diagonal(&Vector2::new(
            self.sigma_r.powi(2),
            self.sigma_b_deg.to_radians().powi(2),
        ))
    }
    /// Time between observations, `observe_every · dt` (s).
    pub fn observe_period(&self) -> f64 {
        self.observe_every as f64 * self.dt
    }
}

/// A waypoint the vehicle reached.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct WaypointHit {
    /// Control steps completed when it was reached.
    pub step: usize,
    /// Its index in [`Map::waypoints`].
    pub waypoint: usize,
    /// Loop number, from 0.
    pub lap: usize,
}

/// A simulated run: the log a filter sees plus what only the simulator
/// knows.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The log (noisy controls and measurements, truth, `Q`, `R`, the map).
    pub log: SlamLog,
    /// The noise-free control applied at each control step.
    pub true_controls: Vec<Control>,
    /// The true pose after each control step (same instants as `log.truth`).
    pub true_poses: Vec<Pose>,
    /// The waypoints reached, in order.
    pub waypoints_reached: Vec<WaypointHit>,
}

/// One step of the steering controller (Bailey's `compute_steering`): turn
/// `g` toward waypoint `target` from `pose`, by at most `rate·dt`, clamped
/// to `±max`.
pub fn steer(pose: &Pose, target: &Vector2<f64>, g: f64, rate_dt: f64, max: f64) -> f64 {
    let bearing = (target.y - pose.y).atan2(target.x - pose.x);
    let dg = wrap_angle(bearing - pose.z - g).clamp(-rate_dt, rate_dt);
    (g + dg).clamp(-max, max)
}

/// Simulates one run on `map` with data seed `seed` (see
/// [`simulate_detailed`]).
///
/// ```
/// use metapf::slam::{maps::map::Map, simulation::sim::{simulate, SimConfig}};
/// let log = simulate(&Map::builtin(), &SimConfig::paper(), 1)?;
/// assert_eq!(log.truth.len(), log.control_steps());
/// log.validate()?;
/// # Ok::<(), metapf::Error>(())
/// ```
pub fn simulate(map: &Map, cfg: &SimConfig, seed: u64) -> Result<SlamLog> {
    Ok(simulate_detailed(map, cfg, seed)?.log)
}

/// Simulates one run: the vehicle starts at the origin, heading 0, steering
/// 0, and drives with the noise-free controls `(V, G)`; each control step
/// appends an [`Event::Control`] with the measured control `(V + N(0, σV²),
/// G + N(0, σG²))` and one truth [`Fix`]; every `observe_every` steps an
/// [`Event::Observe`] with every landmark closer than `max_range` in the
/// forward half-plane, range and bearing + N(0, R), id = landmark index.
pub fn simulate_detailed(map: &Map, cfg: &SimConfig, seed: u64) -> Result<Simulation> {
    cfg.validate()?;
    let map = Map::new(map.landmarks.clone(), map.waypoints.clone())?;
    let vehicle = Bicycle::new(cfg.wheelbase)?;
    let (rate_dt, max_g) = (cfg.steer_rate() * cfg.dt, cfg.max_steer());
    let (sigma_g, sigma_b) = (cfg.sigma_g_deg.to_radians(), cfg.sigma_b_deg.to_radians());
    let range2 = cfg.max_range * cfg.max_range;

    let mut x = Pose::zeros();
    let mut g = 0.0;
    let (mut iwp, mut lap) = (0usize, 0usize);
    let mut events = Vec::new();
    let mut truth = Vec::new();
    let mut true_controls = Vec::new();
    let mut true_poses = Vec::new();
    let mut hits = Vec::new();
    let mut epoch = 0u64;
    'run: for k in 0.. {
        // Steering controller; switch waypoint within `at_waypoint`.
        while (map.waypoints[iwp] - x.xy()).norm() < cfg.at_waypoint {
            hits.push(WaypointHit {
                step: k,
                waypoint: iwp,
                lap,
            });
            iwp += 1;
            if iwp == map.waypoints.len() {
                lap += 1;
                if lap == cfg.loops {
                    break 'run;
                }
                iwp = 0;
            }
        }
        if k == cfg.max_steps {
            return Err(Error::config(
                "max_steps",
                format!(
                    "the vehicle did not finish within {k} control steps (heading for waypoint {iwp} \
                     of loop {lap}); is the waypoint inside the turning circle?"
                ),
            ));
        }
        g = steer(&x, &map.waypoints[iwp], g, rate_dt, max_g);
        let u = Control { v: cfg.speed, g };
        x = vehicle.predict(&x, &u, cfg.dt);

        let mut measured = u;
        if cfg.control_noise {
            let mut rng = stream(seed, &[purpose::DATA, CONTROL_NOISE, k as u64]);
            measured.v += cfg.sigma_v * rng.sample::<f64, _>(StandardNormal);
            measured.g += sigma_g * rng.sample::<f64, _>(StandardNormal);
        }
        events.push(Event::Control {
            dt: cfg.dt,
            u: measured,
        });
        truth.push(Fix {
            after_event: events.len() - 1,
            xy: x.xy(),
            heading: Some(x.z),
        });
        true_controls.push(u);
        true_poses.push(x);

        if (k + 1) % cfg.observe_every == 0 {
            let mut rng = stream(seed, &[purpose::DATA, SENSOR_NOISE, epoch]);
            epoch += 1;
            let (s, c) = x.z.sin_cos();
            let mut z = Vec::new();
            for (id, lm) in map.landmarks.iter().enumerate() {
                let (dx, dy) = (lm.x - x.x, lm.y - x.y);
                // Bailey's `get_observations`: in range and in front.
                if dx * dx + dy * dy >= range2 || dx * c + dy * s <= 0.0 {
                    continue;
                }
                let mut zi = observe(&x, lm);
                debug_assert!(zi[1].abs() < FRAC_PI_2);
                if cfg.sensor_noise {
                    zi[0] += cfg.sigma_r * rng.sample::<f64, _>(StandardNormal);
                    zi[1] += sigma_b * rng.sample::<f64, _>(StandardNormal);
                }
                if zi[0] < 0.0 {
                    // (-r, b) is the point (r, b + π): keep ranges >= 0.
                    zi = Vector2::new(-zi[0], zi[1] + std::f64::consts::PI);
                }
                z.push(Measurement {
                    range: zi[0],
                    bearing: wrap_angle(zi[1]),
                    id: cfg.known_association.then_some(id),
                });
            }
            events.push(Event::Observe { z });
        }
    }
    let log = SlamLog {
        events,
        vehicle: Arc::new(vehicle),
        q: cfg.q(),
        r: cfg.r(),
        truth,
        landmarks: Some(map.landmarks.clone()),
        initial_pose: Pose::zeros(),
    };
    Ok(Simulation {
        log,
        true_controls,
        true_poses,
        waypoints_reached: hits,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steer_is_rate_limited_and_clamped() {
        let p = Pose::zeros();
        // Target straight left: wants +90°, gets the rate limit.
        let g = steer(&p, &Vector2::new(0.0, 10.0), 0.0, 0.01, 0.5);
        assert_eq!(g, 0.01);
        // Already steering near the clamp.
        let g = steer(&p, &Vector2::new(0.0, 10.0), 0.495, 0.01, 0.5);
        assert_eq!(g, 0.5);
        // Small correction is applied exactly.
        let g = steer(&p, &Vector2::new(10.0, 0.01), 0.0, 0.01, 0.5);
        assert!((g - (0.01f64).atan2(10.0)).abs() < 1e-15);
    }

    #[test]
    fn presets_are_valid_and_match_table_1() {
        let p = SimConfig::paper();
        p.validate().unwrap();
        SimConfig::bailey_default().validate().unwrap();
        assert!((p.observe_period() - 0.2).abs() < 1e-12);
        assert!((SimConfig::bailey_default().observe_period() - 0.2).abs() < 1e-12);
        let q = p.q();
        assert_eq!(q[(0, 0)], 0.1f64.powi(2));
        assert!((q[(1, 1)] - (std::f64::consts::PI / 180.0).powi(2)).abs() < 1e-18);
    }

    #[test]
    fn validate_names_the_field() {
        for (f, c) in [
            (
                "dt",
                SimConfig {
                    dt: 0.0,
                    ..SimConfig::paper()
                },
            ),
            (
                "speed",
                SimConfig {
                    speed: f64::NAN,
                    ..SimConfig::paper()
                },
            ),
            (
                "sigma_v",
                SimConfig {
                    sigma_v: -1.0,
                    ..SimConfig::paper()
                },
            ),
            (
                "observe_every",
                SimConfig {
                    observe_every: 0,
                    ..SimConfig::paper()
                },
            ),
            (
                "max_steer_deg",
                SimConfig {
                    max_steer_deg: 95.0,
                    ..SimConfig::paper()
                },
            ),
            (
                "loops",
                SimConfig {
                    loops: 0,
                    ..SimConfig::paper()
                },
            ),
        ] {
            match c.validate() {
                Err(Error::InvalidConfig { field, .. }) => assert_eq!(field, f),
                other => panic!("{f}: {other:?}"),
            }
        }
    }

    #[test]
    fn unknown_fields_are_rejected() {
        assert!(toml::from_str::<SimConfig>("sped = 2.0").is_err());
    }
}
