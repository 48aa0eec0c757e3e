//! Dead reckoning: the baseline a SLAM filter on recorded data is compared
//! with. It integrates the log's controls with the log's own vehicle model
//! from the initial pose and ignores every observation.

use crate::slam::log::{Event, SlamLog};
use crate::slam::simulation::vehicle::Pose;

/// The dead-reckoned path of a log.
#[derive(Debug, Clone, PartialEq)]
pub struct DeadReckoning {
    /// The pose after every event (`path.len() == log.events.len()`).
    pub path: Vec<Pose>,
    /// The pose at every truth fix (`estimates.len() == log.truth.len()`).
    pub estimates: Vec<Pose>,
}

/// Integrates `log`'s controls with `log.vehicle` (no noise, no
/// observations).
///
/// ```
/// use metapf::dataset::dead_reckoning::dead_reckoning;
/// use metapf::slam::log::{Event, Fix, SlamLog};
/// use metapf::slam::simulation::vehicle::{Bicycle, Control, Pose};
/// use nalgebra::{Matrix2, Vector2};
/// use std::sync::Arc;
/// let step = Event::Control { dt: 0.5, u: Control { v: 2.0, g: 0.0 } };
/// let log = SlamLog {
///     events: vec![step.clone(), Event::Observe { z: vec![] }, step],
///     vehicle: Arc::new(Bicycle::new(4.0)?),
///     q: Matrix2::identity(),
///     r: Matrix2::identity(),
///     truth: vec![Fix { after_event: 2, xy: Vector2::new(2.0, 0.0), heading: None }],
///     landmarks: None,
///     initial_pose: Pose::zeros(),
/// };
/// let dr = dead_reckoning(&log);
/// assert_eq!(dr.path[1], Pose::new(1.0, 0.0, 0.0));
/// assert_eq!(dr.estimates, vec![Pose::new(2.0, 0.0, 0.0)]);
/// # Ok::<(), metapf::Error>(())
/// ```
pub fn dead_reckoning(log: &SlamLog) -> DeadReckoning {
    let mut pose = log.initial_pose;
    let path: Vec<Pose> = log
        .events
        .iter()
        .map(|e| {
            if let Event::Control { dt, u } = e {
                pose = log.vehicle.predict(&pose, u, *dt);
            }
            pose
        })
        .collect();
    let estimates = log.truth.iter().map(|f| path[f.after_event]).collect();
    DeadReckoning { path, estimates }
}
