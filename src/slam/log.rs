//! The time-ordered SLAM log that every filter consumes: controls,
//! observations, ground truth. The simulator ([`crate::slam::simulation::sim::simulate`]) and
//! recorded data sets both produce one.

use crate::error::{Error, Result};
use crate::slam::simulation::vehicle::{Control, Pose, VehicleModel};
use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// One range-bearing measurement of a landmark.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Measurement {
    /// Range (m), ≥ 0.
    pub range: f64,
    /// Bearing relative to the vehicle heading (rad).
    pub bearing: f64,
    /// The true landmark index (known data association), or `None` when the
    /// association is unknown.
    pub id: Option<usize>,
}

impl Measurement {
    /// `[range, bearing]` as a vector.
    pub fn z(&self) -> Vector2<f64> {
        Vector2::new(self.range, self.bearing)
    }
}

/// One entry of a [`SlamLog`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Event {
    /// Apply control `u` (as measured, i.e. noisy) for `dt` seconds.
    Control {
        /// Duration (s), > 0.
        dt: f64,
        /// The measured control.
        u: Control,
    },
    /// A scan: every landmark measured at this instant (possibly none).
    Observe {
        /// The measurements.
        z: Vec<Measurement>,
    },
}

/// Ground truth after `events[after_event]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fix {
    /// Index of the event after which this fix holds.
    pub after_event: usize,
    /// True position (m).
    pub xy: Vector2<f64>,
    /// True heading (rad), when known (a GPS fix has none).
    pub heading: Option<f64>,
}

/// A time-ordered log of controls and observations with what the filters
/// must assume about them (vehicle model, `Q`, `R`) and, when known, the
/// truth.
#[derive(Debug, Clone)]
pub struct SlamLog {
    /// The events, in time order.
    pub events: Vec<Event>,
    /// The motion model the filters use.
    pub vehicle: Arc<dyn VehicleModel>,
    /// Control noise covariance of `(v, g)` the filters assume.
    pub q: Matrix2<f64>,
    /// Measurement noise covariance of `(range, bearing)` the filters assume.
    pub r: Matrix2<f64>,
    /// Ground-truth fixes in time order (may be empty; the simulator emits
    /// one after every [`Event::Control`]).
    pub truth: Vec<Fix>,
    /// The true map, indexed by [`Measurement::id`], when known.
    pub landmarks: Option<Vec<Vector2<f64>>>,
    /// The pose the vehicle (and every filter) starts from.
    pub initial_pose: Pose,
}

impl SlamLog {
    /// Number of [`Event::Control`] events.
    pub fn control_steps(&self) -> usize {
        self.events
            .iter()
            .filter(|e| matches!(e, Event::Control { .. }))
            .count()
    }

    /// Number of [`Event::Observe`] events.
    pub fn observation_epochs(&self) -> usize {
        self.events
            .iter()
            .filter(|e| matches!(e, Event::Observe { .. }))
            .count()
    }

    /// Checks that the log can be filtered: finite initial pose; `Q`
    /// symmetric positive semi-definite and `R` symmetric positive definite;
    /// every control finite with `dt > 0`; every measurement finite with
    /// `range ≥ 0` and, when the map is known, an id inside it; truth fixes
    /// finite, in order and pointing at existing events. The error names the
    /// event (or fix) index at fault.
    ///
    /// ```
    /// use metapf::slam::log::{Event, Measurement, SlamLog};
    /// use metapf::slam::simulation::vehicle::{Bicycle, Pose};
    /// use nalgebra::Matrix2;
    /// use std::sync::Arc;
    /// let mut log = SlamLog {
    ///     events: vec![Event::Observe { z: vec![Measurement { range: 1.0, bearing: 0.1, id: None }] }],
    ///     vehicle: Arc::new(Bicycle::new(4.0)?),
    ///     q: Matrix2::identity() * 0.01,
    ///     r: Matrix2::identity() * 0.01,
    ///     truth: vec![],
    ///     landmarks: None,
    ///     initial_pose: Pose::zeros(),
    /// };
    /// assert!(log.validate().is_ok());
    /// log.events[0] = Event::Observe { z: vec![Measurement { range: f64::NAN, bearing: 0.0, id: None }] };
    /// assert!(log.validate().unwrap_err().to_string().contains("event 0"));
    /// # Ok::<(), metapf::Error>(())
    /// ```
    pub fn validate(&self) -> Result<()> {
        if !self.initial_pose.iter().all(|v| v.is_finite()) {
            return Err(Error::input(
                "initial pose",
                format!("not finite: {:?}", self.initial_pose),
            ));
        }
        check_cov("Q (control noise)", &self.q, false)?;
        check_cov("R (measurement noise)", &self.r, true)?;
        if let Some(lms) = &self.landmarks
            && let Some(i) = lms
                .iter()
                .position(|l| !(l.x.is_finite() && l.y.is_finite()))
        {
            return Err(Error::input(format!("true landmark {i}"), "not finite"));
        }
        for (k, e) in self.events.iter().enumerate() {
            match e {
                Event::Control { dt, u } => {
                    if !(dt.is_finite() && *dt > 0.0) {
                        return Err(Error::input(
                            format!("control at event {k}"),
                            format!("dt must be finite and > 0, got {dt}"),
                        ));
                    }
                    if !(u.v.is_finite() && u.g.is_finite()) {
                        return Err(Error::input(
                            format!("control at event {k}"),
                            format!("not finite: v = {}, g = {}", u.v, u.g),
                        ));
                    }
                }
                Event::Observe { z } => {
                    for (j, m) in z.iter().enumerate() {
                        let what = || format!("measurement {j} at event {k}");
                        if !(m.range.is_finite() && m.bearing.is_finite()) {
                            return Err(Error::input(
                                what(),
                                format!("not finite: range = {}, bearing = {}", m.range, m.bearing),
                            ));
                        }
                        if m.range < 0.0 {
                            return Err(Error::input(
                                what(),
                                format!("negative range {}", m.range),
                            ));
                        }
                        if let (Some(id), Some(lms)) = (m.id, &self.landmarks)
                            && id >= lms.len()
                        {
                            return Err(Error::input(
                                what(),
                                format!(
                                    "landmark id {id} outside the map of {} landmarks",
                                    lms.len()
                                ),
                            ));
                        }
                    }
                }
            }
        }
        let mut last = 0;
        for (i, f) in self.truth.iter().enumerate() {
            let what = || format!("truth fix {i}");
            if f.after_event >= self.events.len() {
                return Err(Error::input(
                    what(),
                    format!(
                        "after_event {} but the log has {} events",
                        f.after_event,
                        self.events.len()
                    ),
                ));
            }
            if f.after_event < last {
                return Err(Error::input(what(), "fixes are not in time order"));
            }
            last = f.after_event;
            if !(f.xy.x.is_finite() && f.xy.y.is_finite() && f.heading.is_none_or(f64::is_finite)) {
                return Err(Error::input(what(), "not finite"));
            }
        }
        Ok(())
    }
}

/// Checks a 2×2 covariance: finite, symmetric, positive (semi-)definite.
fn check_cov(name: &str, m: &Matrix2<f64>, strict: bool) -> Result<()> {
    if !m.iter().all(|v| v.is_finite()) {
        return Err(Error::input(name, format!("not finite: {m:?}")));
    }
    let scale = m.abs().max().max(f64::MIN_POSITIVE);
    if (m[(0, 1)] - m[(1, 0)]).abs() > 1e-12 * scale {
        return Err(Error::input(name, format!("not symmetric: {m:?}")));
    }
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    let ok = if strict {
        m[(0, 0)] > 0.0 && det > 0.0
    } else {
        m[(0, 0)] >= 0.0 && m[(1, 1)] >= 0.0 && det >= -1e-15 * scale * scale
    };
    if !ok {
        let kind = if strict {
            "positive definite"
        } else {
            "positive semi-definite"
        };
        return Err(Error::input(
            name,
            format!(
                "must be symmetric {kind}, got [[{}, {}], [{}, {}]]",
                m[(0, 0)],
                m[(0, 1)],
                m[(1, 0)],
                m[(1, 1)]
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slam::simulation::vehicle::Bicycle;

    fn log() -> SlamLog {
        SlamLog {
            events: vec![
                Event::Control {
                    dt: 0.05,
                    u: Control { v: 1.0, g: 0.0 },
                },
                Event::Observe {
                    z: vec![Measurement {
                        range: 2.0,
                        bearing: 0.1,
                        id: Some(0),
                    }],
                },
            ],
            vehicle: Arc::new(Bicycle::new(4.0).unwrap()),
            q: Matrix2::identity() * 0.01,
            r: Matrix2::identity() * 0.01,
            truth: vec![Fix {
                after_event: 0,
                xy: Vector2::new(0.05, 0.0),
                heading: Some(0.0),
            }],
            landmarks: Some(vec![Vector2::new(2.0, 0.2)]),
            initial_pose: Pose::zeros(),
        }
    }

    fn err(l: &SlamLog) -> String {
        l.validate().unwrap_err().to_string()
    }

    #[test]
    fn valid_log_passes() {
        log().validate().unwrap();
        assert_eq!(log().control_steps(), 1);
        assert_eq!(log().observation_epochs(), 1);
    }

    #[test]
    fn bad_entries_name_their_event() {
        let mut l = log();
        l.events[0] = Event::Control {
            dt: 0.05,
            u: Control {
                v: f64::NAN,
                g: 0.0,
            },
        };
        assert!(err(&l).contains("control at event 0"), "{}", err(&l));
        let mut l = log();
        l.events[0] = Event::Control {
            dt: 0.0,
            u: Control { v: 1.0, g: 0.0 },
        };
        assert!(err(&l).contains("dt"));
        let mut l = log();
        l.events[1] = Event::Observe {
            z: vec![Measurement {
                range: 1.0,
                bearing: f64::INFINITY,
                id: None,
            }],
        };
        assert!(err(&l).contains("measurement 0 at event 1"), "{}", err(&l));
        let mut l = log();
        l.events[1] = Event::Observe {
            z: vec![Measurement {
                range: 1.0,
                bearing: 0.0,
                id: Some(3),
            }],
        };
        assert!(err(&l).contains("landmark id 3"), "{}", err(&l));
        let mut l = log();
        l.r = Matrix2::zeros();
        assert!(err(&l).contains("R (measurement noise)"), "{}", err(&l));
        let mut l = log();
        l.q[(0, 0)] = -1.0;
        assert!(err(&l).contains("Q (control noise)"), "{}", err(&l));
        let mut l = log();
        l.truth[0].after_event = 2;
        assert!(err(&l).contains("truth fix 0"), "{}", err(&l));
    }
}
