//! The full-SLAM batch smoother: the maximum a posteriori estimate of the
//! whole path and map from all the data (`docs/design.md`, "Floors": the
//! hindsight floor). Known data association.
//!
//! Unknowns: one pose per scan that measured something (the initial pose is
//! known, which fixes the gauge) and every landmark. Factors:
//! - odometry between consecutive scan poses, the control steps between them
//!   composed into one relative motion with a full-rank covariance
//!   ([`odometry`] says why one pose per control step would not do: the
//!   covariance of a single step, `Gu Q Guᵀ`, has rank 2);
//! - range–bearing, `z − h(X, l) ~ N(0, R)` (bearing wrapped), as in the
//!   filters.
//!
//! [`solve()`] minimises the sum of squared whitened residuals by
//! Levenberg–Marquardt with faer's sparse Cholesky factorisation; it starts
//! from dead reckoning ([`Graph::dead_reckoning`]). The pose after each
//! control step between two scans is the conditional mean of the linearised
//! motion given the two scan poses ([`odometry::Segment::interpolate`]), so
//! the smoother is scored at every truth fix like the filters.
//!
//! ```
//! use metapf::slam::{estimators::smoother::smooth, maps::map::Map, simulation::sim::{simulate, SimConfig}};
//! let mut log = simulate(&Map::builtin(), &SimConfig::paper(), 3)?;
//! log.events.truncate(400);
//! log.truth.retain(|f| f.after_event < 400);
//! let s = smooth(&log, &Default::default())?;
//! assert_eq!(s.path.len(), log.events.len());
//! assert!(s.solution.chi2 / s.solution.dof as f64 > 0.5);
//! # Ok::<(), metapf::Error>(())
//! ```

pub mod causal;
pub mod graph;
pub mod odometry;
pub mod solve;

pub use graph::{Estimate, Graph};
pub use solve::{Solution, SolverOptions, solve};

use crate::error::Result;
use crate::slam::log::SlamLog;
use crate::slam::simulation::vehicle::Pose;
use nalgebra::Vector2;

/// What [`smooth`] returns.
#[derive(Debug, Clone)]
pub struct Smoothed {
    /// The pose after every event of the log.
    pub path: Vec<Pose>,
    /// The landmark estimates `(id, position)`, in order of first sighting.
    pub landmarks: Vec<(usize, Vector2<f64>)>,
    /// The optimum and its χ².
    pub solution: Solution,
}

/// Builds the [`Graph`] of `log`, solves it from dead reckoning, and
/// expands the optimum to every event.
pub fn smooth(log: &SlamLog, opts: &SolverOptions) -> Result<Smoothed> {
    let g = Graph::new(log)?;
    let solution = solve(&g, g.dead_reckoning(), opts)?;
    Ok(Smoothed {
        path: g.path(&solution.estimate),
        landmarks: g
            .ids
            .iter()
            .copied()
            .zip(solution.estimate.landmarks.iter().copied())
            .collect(),
        solution,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slam::estimators::fastslam::gauss::pose_delta;
    use crate::slam::maps::map::Map;
    use crate::slam::simulation::sim::{SimConfig, simulate};

    fn short_log(seed: u64, events: usize, noise: bool) -> SlamLog {
        let cfg = SimConfig {
            control_noise: noise,
            sensor_noise: noise,
            ..SimConfig::paper()
        };
        let mut log = simulate(&Map::builtin(), &cfg, seed).unwrap();
        log.events.truncate(events);
        log.truth.retain(|f| f.after_event < events);
        log
    }

    fn truth_start(g: &Graph, log: &SlamLog) -> Estimate {
        let mut poses = vec![log.initial_pose];
        for &k in &g.node_event[1..] {
            let f = log.truth.iter().find(|f| f.after_event == k).unwrap();
            poses.push(Pose::new(f.xy.x, f.xy.y, f.heading.unwrap()));
        }
        let lms = log.landmarks.as_ref().unwrap();
        Estimate {
            poses,
            landmarks: g.ids.iter().map(|&i| lms[i]).collect(),
        }
    }

    #[test]
    fn noise_free_log_recovers_the_truth() {
        let log = short_log(1, 1000, false);
        let g = Graph::new(&log).unwrap();
        // Noise-free dead reckoning is the truth: start away from it.
        let mut start = g.dead_reckoning();
        for (i, p) in start.poses.iter_mut().enumerate().skip(1) {
            let t = i as f64;
            *p += Pose::new(0.3 * (t / 7.0).sin(), 0.2 * (t / 5.0).cos(), 0.02);
        }
        start
            .landmarks
            .iter_mut()
            .for_each(|l| *l += Vector2::new(0.4, -0.3));
        let s = solve(&g, start, &SolverOptions::default()).unwrap();
        let path = g.path(&s.estimate);
        for f in &log.truth {
            let p = path[f.after_event];
            let t = Pose::new(f.xy.x, f.xy.y, f.heading.unwrap());
            assert!(pose_delta(&p, &t).amax() < 1e-6, "{p} vs {t}");
        }
        let lms = log.landmarks.as_ref().unwrap();
        assert!(!g.ids.is_empty());
        for (id, l) in g.ids.iter().zip(&s.estimate.landmarks) {
            assert!((l - lms[*id]).norm() < 1e-6);
        }
        assert!(s.chi2 < 1e-10, "{}", s.chi2);
    }

    /// At the optimum of a linear least-squares problem with Gaussian noise
    /// `χ² ~ χ²(dof)`: mean `dof`, standard deviation `√(2 dof)`. The
    /// problem is nearly linear at these noise levels, so `χ²/dof` must lie
    /// within 4 standard deviations of 1, `|χ²/dof − 1| < 4 √(2/dof)`
    /// (two-sided tail ≈ 6e-5 per seed), for each of three seeds (whole
    /// one-loop logs on the built-in map: dof ≈ 9800, bound ±0.057).
    #[test]
    fn noisy_log_has_chi2_per_dof_near_one() {
        for seed in 0..3 {
            let log = short_log(seed, usize::MAX, true); // the whole loop
            let s = smooth(&log, &SolverOptions::default()).unwrap();
            let dof = s.solution.dof as f64;
            let ratio = s.solution.chi2 / dof;
            assert!(dof > 3000.0, "dof {dof}");
            assert!(
                (ratio - 1.0).abs() < 4.0 * (2.0 / dof).sqrt(),
                "seed {seed}: χ²/dof = {ratio} with dof = {dof}"
            );
        }
    }

    #[test]
    fn truth_and_dead_reckoning_starts_reach_the_same_optimum() {
        let log = short_log(5, 2500, true);
        let g = Graph::new(&log).unwrap();
        let opts = SolverOptions::default();
        let a = solve(&g, g.dead_reckoning(), &opts).unwrap();
        let b = solve(&g, truth_start(&g, &log), &opts).unwrap();
        // The two starts differ by decimetres: a real test of convergence.
        let dr = g.dead_reckoning();
        let gap = dr
            .poses
            .iter()
            .zip(&truth_start(&g, &log).poses)
            .map(|(p, q)| (p.xy() - q.xy()).norm())
            .fold(0.0, f64::max);
        assert!(gap > 0.1, "starts only {gap} m apart");
        for (p, q) in a.estimate.poses.iter().zip(&b.estimate.poses) {
            assert!(pose_delta(p, q).amax() < 1e-7, "{p} vs {q}");
        }
        for (p, q) in a.estimate.landmarks.iter().zip(&b.estimate.landmarks) {
            assert!((p - q).norm() < 1e-7);
        }
        assert!((a.chi2 - b.chi2).abs() < 1e-8 * a.chi2);
    }

    #[test]
    fn unknown_association_is_a_clear_error() {
        let mut log = short_log(1, 100, true);
        for e in &mut log.events {
            if let crate::slam::log::Event::Observe { z } = e {
                z.iter_mut().for_each(|m| m.id = None);
            }
        }
        let err = Graph::new(&log).unwrap_err().to_string();
        assert!(err.contains("known data association"), "{err}");
    }
}
