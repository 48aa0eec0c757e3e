//! The causal floor: at every event, the best estimate of the current pose
//! from the data up to that event (`docs/design.md`, "Floors").
//!
//! No filter can beat, on average, the posterior of the pose given the
//! data so far; its maximum a posteriori estimate is the batch smoother
//! ([`super::solve()`]) run on the prefix of the log that ends at the
//! current event. [`causal`] re-solves that prefix after every `every`-th
//! scan, warm-started from the previous prefix's optimum
//! ([`super::Graph::extend`]); between two solves the pose is dead reckoned
//! from the last solution with the measured controls, so scans not yet
//! solved are ignored. With `every = 1` the estimate after every event is
//! the prefix optimum itself; larger `every` only adds a lag (a worse
//! estimate), so the floor it reports is an upper bound on the one at
//! `every = 1` — how much it moves when `every` is halved is the check that
//! the lag does not matter.
//!
//! ```
//! use metapf::slam::{maps::map::Map, simulation::sim::{simulate, SimConfig}};
//! use metapf::slam::estimators::smoother::causal::{causal, CausalOptions};
//! let mut log = simulate(&Map::builtin(), &SimConfig::paper(), 3)?;
//! log.events.truncate(400);
//! log.truth.retain(|f| f.after_event < 400);
//! let c = causal(&log, &CausalOptions { every: 10, ..Default::default() })?;
//! assert_eq!(c.path.len(), log.events.len());
//! assert!(c.solves > 0);
//! # Ok::<(), metapf::Error>(())
//! ```

use super::graph::{Estimate, Graph};
use super::solve::{SolverOptions, solve};
use crate::error::{Error, Result};
use crate::slam::log::{Event, SlamLog};
use crate::slam::simulation::vehicle::Pose;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// Settings of [`causal`] (serde: every field has a default).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CausalOptions {
    /// Re-solve after every `every`-th scan that measured something (≥ 1).
    pub every: usize,
    /// The solver of each prefix.
    pub solver: SolverOptions,
}

impl Default for CausalOptions {
    /// `every = 16` (halving it to 8 moves the mean RMSE on the paper's
    /// scenario by a small fraction of its standard error: BENCHMARKS.md,
    /// "Floors on the paper's map"); the solver's default but for its first damping,
    /// `μ = 1e-12` (each prefix starts next to its optimum, and damping
    /// slows the long-wavelength modes of the path first).
    fn default() -> Self {
        CausalOptions {
            every: 16,
            solver: SolverOptions {
                initial_damping: 1e-12,
                ..SolverOptions::default()
            },
        }
    }
}

/// What [`causal`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Causal {
    /// The causal estimate of the pose after every event.
    pub path: Vec<Pose>,
    /// The landmark estimates `(id, position)` of the last prefix solved, in
    /// order of first sighting (empty before the first solve).
    pub landmarks: Vec<(usize, Vector2<f64>)>,
    /// Prefixes solved.
    pub solves: usize,
    /// Levenberg–Marquardt steps over all solves.
    pub iterations: usize,
}

/// The causal estimate of the pose after every event of `log` (known
/// association, as the smoother). Errors as [`super::smooth`], and on
/// `every = 0`.
pub fn causal(log: &SlamLog, opts: &CausalOptions) -> Result<Causal> {
    if opts.every == 0 {
        return Err(Error::config("every", "must be at least 1 scan"));
    }
    Graph::new(log)?; // validates the log and every measurement once
    let model = log.vehicle.as_ref();
    let mut best = Estimate {
        poses: vec![log.initial_pose],
        landmarks: Vec::new(),
    };
    let mut out = Causal {
        path: Vec::with_capacity(log.events.len()),
        landmarks: Vec::new(),
        solves: 0,
        iterations: 0,
    };
    let mut ids = Vec::new();
    let mut current = log.initial_pose;
    let mut scans = 0usize;
    for (k, e) in log.events.iter().enumerate() {
        match e {
            Event::Control { dt, u } => current = model.predict(&current, u, *dt),
            Event::Observe { z } if z.is_empty() => {}
            Event::Observe { .. } => {
                scans += 1;
                if scans.is_multiple_of(opts.every) {
                    let g = Graph::prefix(log, k + 1)?;
                    let sol = solve(&g, g.extend(&best), &opts.solver)?;
                    out.solves += 1;
                    out.iterations += sol.iterations;
                    best = sol.estimate;
                    ids = g.ids;
                    // The prefix ends at a scan: its last node is the pose
                    // after event k.
                    current = *best.poses.last().expect("node 0");
                }
            }
        }
        out.path.push(current);
    }
    out.landmarks = ids.into_iter().zip(best.landmarks).collect();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slam::estimators::ekf::run_ekf;
    use crate::slam::estimators::fastslam::gauss::pose_delta;
    use crate::slam::estimators::smoother::smooth;
    use crate::slam::maps::map::Map;
    use crate::slam::simulation::sim::{SimConfig, simulate};

    fn log(cfg: &SimConfig, seed: u64, events: usize) -> SlamLog {
        let mut log = simulate(&Map::builtin(), cfg, seed).unwrap();
        log.events.truncate(events);
        log.truth.retain(|f| f.after_event < events);
        log
    }

    fn every(n: usize) -> CausalOptions {
        CausalOptions {
            every: n,
            ..Default::default()
        }
    }

    fn truth_pose(f: &crate::slam::log::Fix) -> Pose {
        Pose::new(f.xy.x, f.xy.y, f.heading.unwrap())
    }

    #[test]
    fn noise_free_log_gives_the_truth_at_every_fix() {
        let cfg = SimConfig {
            control_noise: false,
            sensor_noise: false,
            ..SimConfig::paper()
        };
        let log = log(&cfg, 2, 1500);
        let c = causal(&log, &every(3)).unwrap();
        assert!(c.solves > 10, "{} solves", c.solves);
        for f in &log.truth {
            let d = pose_delta(&c.path[f.after_event], &truth_pose(f));
            assert!(d.amax() < 1e-6, "fix after event {}: {d}", f.after_event);
        }
    }

    /// The last prefix is the whole log: after its last scan the causal
    /// estimate is the hindsight smoother's (same graph, same optimum from
    /// a different start).
    #[test]
    fn after_the_last_scan_it_is_the_smoother() {
        let log = log(&SimConfig::paper(), 4, 600);
        let last_scan = log
            .events
            .iter()
            .rposition(|e| matches!(e, Event::Observe { z } if !z.is_empty()))
            .unwrap();
        let c = causal(&log, &every(1)).unwrap();
        let s = smooth(&log, &SolverOptions::default()).unwrap();
        let d = pose_delta(&c.path[last_scan], &s.path[last_scan]);
        assert!(d.amax() < 1e-7, "{d}");
        // ... and not before it: the smoother uses later scans.
        let first_scan = log
            .events
            .iter()
            .position(|e| matches!(e, Event::Observe { z } if !z.is_empty()))
            .unwrap();
        let mid = (first_scan + last_scan) / 2;
        assert!(pose_delta(&c.path[mid], &s.path[mid]).amax() > 1e-4);
    }

    /// With small noise the problem is linear-Gaussian to first order, and
    /// the prefix optimum is the Kalman filter's estimate: EKF-SLAM (an
    /// independent implementation) at every fix. Their difference is second
    /// order in the noise, the error of either first order: at 1/1000 of
    /// the paper's noise the two agree to within 1 % of the error.
    #[test]
    fn with_small_noise_it_is_the_kalman_filter() {
        let s = 1e-3;
        let p = SimConfig::paper();
        let cfg = SimConfig {
            sigma_v: p.sigma_v * s,
            sigma_g_deg: p.sigma_g_deg * s,
            sigma_r: p.sigma_r * s,
            sigma_b_deg: p.sigma_b_deg * s,
            ..p
        };
        let log = log(&cfg, 6, 1200);
        let c = causal(&log, &every(1)).unwrap();
        let ekf = run_ekf(&log).unwrap();
        let (mut gap, mut err) = (0.0f64, 0.0f64);
        for f in log.truth.iter().filter(|f| f.after_event > 100) {
            let k = f.after_event;
            gap = gap.max((c.path[k].xy() - ekf.path[k].xy()).norm());
            err = err.max((c.path[k].xy() - truth_pose(f).xy()).norm());
        }
        assert!(err > 1e-5, "error {err}: the test needs noise");
        assert!(gap < 0.01 * err, "causal − EKF {gap} against error {err}");
    }

    #[test]
    fn zero_interval_is_a_clear_error() {
        let log = log(&SimConfig::paper(), 1, 100);
        let err = causal(&log, &every(0)).unwrap_err().to_string();
        assert!(err.contains("every"), "{err}");
    }
}
