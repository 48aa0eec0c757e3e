//! The factor graph of a [`SlamLog`]: one pose node per scan (node 0 is the
//! known initial pose), one composed odometry [`Segment`] between
//! consecutive nodes, one range–bearing factor per measurement (known
//! association), and the mapping from nodes back to every event.

use super::odometry::{Segment, compose};
use crate::error::{Error, Result};
use crate::slam::log::{Event, SlamLog};
use crate::slam::simulation::sensor::{innovation, inverse_observe, observe, observe_jacobians};
use crate::slam::simulation::vehicle::{Control, Pose};
use nalgebra::{Matrix2, Matrix2x3, Vector2};

/// A range–bearing factor: landmark `slot` measured as `z` from `node`.
#[derive(Debug, Clone, Copy)]
pub struct Sighting {
    /// The pose node.
    pub node: usize,
    /// The landmark's slot (order of first sighting).
    pub slot: usize,
    /// `[range, bearing]`.
    pub z: Vector2<f64>,
}

/// The unknowns: every node pose (node 0 stays at the initial pose) and
/// every landmark slot.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Pose of each node.
    pub poses: Vec<Pose>,
    /// Position of each landmark slot.
    pub landmarks: Vec<Vector2<f64>>,
}

/// The smoothing problem built from a log.
#[derive(Debug, Clone)]
pub struct Graph {
    /// `segments[i]` joins node `i` and node `i + 1`.
    pub segments: Vec<Segment>,
    /// The range–bearing factors.
    pub sightings: Vec<Sighting>,
    /// Slot → landmark id.
    pub ids: Vec<usize>,
    /// For node `i ≥ 1`, the index of the last control event before its
    /// scan (its pose is the pose after that event).
    pub node_event: Vec<usize>,
    /// Relative poses after each control that follows the last node (dead
    /// reckoned: no later scan constrains them).
    tail: Vec<Pose>,
    /// Whether each event is a control.
    is_control: Vec<bool>,
    /// `L⁻¹` with `R = L Lᵀ`.
    whiten_r: Matrix2<f64>,
    initial_pose: Pose,
}

impl Graph {
    /// Builds the graph. Errors on a measurement without a landmark id, a
    /// non-positive-definite `R`, or a segment whose odometry covariance is
    /// rank deficient (see [`Segment::new`]); errors name the event.
    pub fn new(log: &SlamLog) -> Result<Graph> {
        log.validate()?;
        Self::prefix(log, log.events.len())
    }

    /// The graph of the first `end` events of `log` (the data up to event
    /// `end − 1`), for the causal floor ([`super::causal`]). Does not
    /// validate `log` (call [`Graph::new`] once for that); errors as
    /// [`Graph::new`].
    pub fn prefix(log: &SlamLog, end: usize) -> Result<Graph> {
        let events = &log.events[..end.min(log.events.len())];
        let whiten_r = log
            .r
            .cholesky()
            .and_then(|c| c.l().try_inverse())
            .ok_or_else(|| Error::input("R (measurement noise)", "not positive definite"))?;
        let model = log.vehicle.as_ref();
        let mut g = Graph {
            segments: Vec::new(),
            sightings: Vec::new(),
            ids: Vec::new(),
            node_event: vec![usize::MAX],
            tail: Vec::new(),
            is_control: events
                .iter()
                .map(|e| matches!(e, Event::Control { .. }))
                .collect(),
            whiten_r,
            initial_pose: log.initial_pose,
        };
        let mut slot_of = std::collections::HashMap::new();
        let mut pending: Vec<(Control, f64)> = Vec::new();
        let mut first_control = 0;
        for (k, e) in events.iter().enumerate() {
            match e {
                Event::Control { dt, u } => {
                    if pending.is_empty() {
                        first_control = k;
                    }
                    pending.push((*u, *dt));
                }
                Event::Observe { z } if z.is_empty() => {}
                Event::Observe { z } => {
                    if !pending.is_empty() {
                        let what = format!("controls at events {first_control}..={}", k - 1);
                        g.segments
                            .push(Segment::new(model, &pending, &log.q, &what)?);
                        g.node_event.push(k - 1);
                        pending.clear();
                    }
                    let node = g.segments.len();
                    for (j, m) in z.iter().enumerate() {
                        let id = m.id.ok_or_else(|| {
                            Error::input(
                                format!("measurement {j} at event {k}"),
                                "the smoother needs known data association (a landmark id)",
                            )
                        })?;
                        let slot = *slot_of.entry(id).or_insert_with(|| {
                            g.ids.push(id);
                            g.ids.len() - 1
                        });
                        g.sightings.push(Sighting {
                            node,
                            slot,
                            z: m.z(),
                        });
                    }
                }
            }
        }
        // No scan follows these: dead reckoning, which needs no rank check.
        let mut y = Pose::zeros();
        for (u, dt) in &pending {
            y = model.predict(&y, u, *dt);
            g.tail.push(y);
        }
        Ok(g)
    }

    /// Number of pose nodes (including the fixed node 0).
    pub fn nodes(&self) -> usize {
        self.segments.len() + 1
    }

    /// Number of scalar unknowns: 3 per free node, 2 per landmark.
    pub fn unknowns(&self) -> usize {
        3 * self.segments.len() + 2 * self.ids.len()
    }

    /// Number of scalar residuals: 3 per segment, 2 per sighting.
    pub fn residuals(&self) -> usize {
        3 * self.segments.len() + 2 * self.sightings.len()
    }

    /// The start the smoother uses by default: poses dead reckoned from the
    /// measured controls, each landmark placed by its first sighting
    /// ([`Graph::extend`] of the initial pose alone).
    pub fn dead_reckoning(&self) -> Estimate {
        self.extend(&Estimate {
            poses: vec![self.initial_pose],
            landmarks: Vec::new(),
        })
    }

    /// A start for this graph from the optimum `prev` of a prefix of it
    /// (its first poses and landmark slots): `prev`'s unknowns kept, the
    /// later poses dead reckoned from its last pose, each later landmark
    /// placed by its first sighting. `prev` must have at least one pose and
    /// no more poses or landmarks than the graph.
    pub fn extend(&self, prev: &Estimate) -> Estimate {
        let mut poses = prev.poses.clone();
        for s in &self.segments[poses.len() - 1..] {
            let last = *poses.last().expect("at least one pose");
            poses.push(compose(&last, s.delta()));
        }
        let known = prev.landmarks.len();
        let mut landmarks: Vec<Option<Vector2<f64>>> =
            prev.landmarks.iter().copied().map(Some).collect();
        landmarks.resize(self.ids.len(), None);
        for s in self.sightings.iter().filter(|s| s.slot >= known) {
            landmarks[s.slot].get_or_insert_with(|| inverse_observe(&poses[s.node], &s.z));
        }
        Estimate {
            poses,
            landmarks: landmarks
                .into_iter()
                .map(|l| l.expect("every slot has a sighting"))
                .collect(),
        }
    }

    /// The whitened range–bearing residual `L⁻¹ (z − h(X, l))` and its
    /// Jacobians with respect to the pose and the landmark.
    pub fn sighting_residual(
        &self,
        s: &Sighting,
        x: &Estimate,
    ) -> (Vector2<f64>, Matrix2x3<f64>, Matrix2<f64>) {
        let (p, l) = (&x.poses[s.node], &x.landmarks[s.slot]);
        let (hv, hf) = observe_jacobians(p, l);
        let w = &self.whiten_r;
        (w * innovation(&s.z, &observe(p, l)), -(w * hv), -(w * hf))
    }

    /// `Σ r²` over every factor (the χ² of the estimate).
    pub fn chi2(&self, x: &Estimate) -> f64 {
        let odo: f64 = self
            .segments
            .iter()
            .enumerate()
            .map(|(i, s)| s.residual(&x.poses[i], &x.poses[i + 1]).0.norm_squared())
            .sum();
        let obs: f64 = self
            .sightings
            .iter()
            .map(|s| self.sighting_residual(s, x).0.norm_squared())
            .sum();
        odo + obs
    }

    /// The pose after every event of the log (`path[k]` after event `k`):
    /// the nodes, and between them the intermediate poses of
    /// [`Segment::interpolate`]; after the last node, dead reckoning.
    pub fn path(&self, x: &Estimate) -> Vec<Pose> {
        let mut steps = Vec::new();
        for (i, s) in self.segments.iter().enumerate() {
            steps.extend(s.interpolate(&x.poses[i], &x.poses[i + 1]));
        }
        let last = x.poses.last().expect("node 0");
        steps.extend(self.tail.iter().map(|d| compose(last, d)));
        // Walk the events again: a control takes the next step's pose, a
        // scan keeps the current pose.
        let mut cur = self.initial_pose;
        let mut next = steps.into_iter();
        self.is_control
            .iter()
            .map(|&c| {
                if c {
                    cur = next.next().expect("one step per control");
                }
                cur
            })
            .collect()
    }
}
