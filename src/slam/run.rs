//! One entry point for every SLAM filter: [`run`] an [`Algorithm`] on a
//! [`SlamLog`] with a [`SlamConfig`] and get a [`RunResult`] with the
//! estimates and every metric.
//!
//! ```
//! use metapf::slam::maps::map::Map;
//! use metapf::slam::config::{Algorithm, SlamConfig};
//! use metapf::slam::run::run;
//! use metapf::slam::simulation::sim::{simulate, SimConfig};
//!
//! let log = simulate(&Map::builtin(), &SimConfig::paper(), 3)?;
//! let cfg: SlamConfig = toml::from_str("particles = 5\nseed = 1")?;
//! let res = run(&Algorithm::FastSlam2, &log, &cfg)?;
//! assert_eq!(res.estimates.len(), log.truth.len());
//! assert!(res.robot_rmse.is_finite() && res.robot_rmse < 10.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use super::log::SlamLog;
use crate::error::{Error, Result};
use crate::metrics::{Ancestry, match_nearest, nees, positioning_error, rmse};
use crate::optim::OptimReport;
use crate::slam::estimators::fastslam::FastSlam;
use crate::slam::estimators::fastslam::gauss::pose_delta;
use crate::slam::maps::store::{FlatStore, LandmarkStore, TreeStore};
use crate::slam::simulation::vehicle::Pose;
use nalgebra::{Matrix3, Vector2};
use serde::{Deserialize, Serialize};
use std::time::Instant;

use crate::slam::association::{Association, AssociationCounts};
use crate::slam::config::{Algorithm, SlamConfig};
use crate::slam::maps::store::StoreKind;

/// Everything a run produced: estimates, errors and diagnostics.
/// Serialisable (a line of `runs.jsonl`); NaN fields serialise as `null`
/// and read back as NaN.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct RunResult {
    /// The algorithm that ran.
    pub algorithm: Algorithm,
    /// The pose estimate at each truth fix (same length as `log.truth`).
    pub estimates: Vec<Pose>,
    /// The pose estimate after every event (for plotting).
    pub path: Vec<Pose>,
    /// Per truth fix: `|ex|`, `|ey|`, Euclidean error (eq. 22).
    pub pe: Vec<[f64; 3]>,
    /// `sqrt(mean PE²)` over the fixes (NaN without truth).
    #[serde(deserialize_with = "nullable::f64")]
    pub robot_rmse: f64,
    /// The final map estimate, indexed like `log.landmarks` (`None` for a
    /// landmark never observed). Unknown association: each true landmark
    /// gets the nearest estimated landmark of those whose nearest true
    /// landmark it is (see [`crate::metrics::match_nearest`]).
    pub landmark_estimates: Vec<Option<Vector2<f64>>>,
    /// The final map estimate as the filter holds it (key order).
    pub map: Vec<Vector2<f64>>,
    /// Per observed landmark (in true-id order): `|ex|`, `|ey|`, Euclidean.
    /// Unknown association: per estimated landmark against its nearest true
    /// landmark, so spurious landmarks count.
    pub landmark_pe: Vec<[f64; 3]>,
    /// `sqrt(mean Euclidean²)` of `landmark_pe` (NaN without a true map).
    #[serde(deserialize_with = "nullable::f64")]
    pub landmark_rmse: f64,
    /// Landmarks in the estimate (unknown association: created and kept).
    pub map_size: usize,
    /// Pose NEES per truth fix: `(x, y, φ)` when the fix has a heading, else
    /// `(x, y)`, with the filter's covariance (FastSLAM: the particle mixture
    /// covariance); NaN (undefined) where that is singular.
    #[serde(deserialize_with = "nullable::vec")]
    pub nees: Vec<f64>,
    /// ESS before the resampling check, per epoch that re-observed a
    /// landmark.
    pub ess_before_resample: Vec<f64>,
    /// Distinct particles after that check (`M` when it did not resample).
    pub unique_after_resample: Vec<usize>,
    /// Per observation epoch: `sqrt(trace)` of the weighted covariance of
    /// the particle positions after the epoch.
    pub pose_spread: Vec<f64>,
    /// Path degeneracy, per observation epoch: how many scans back the
    /// current particles' most recent common ancestor lies (`None`: more
    /// than [`ANCESTRY_LAGS`] scans, or not yet that many scans). Empty for
    /// EKF-SLAM and the smoother.
    #[serde(default)]
    pub common_ancestor_lag: Vec<Option<usize>>,
    /// Path degeneracy: `distinct_ancestors[l − 1]` is the mean, over the
    /// observation epochs with at least [`ANCESTRY_LAGS`] scans behind
    /// them, of the number of distinct ancestors the particles have `l`
    /// scans back (see [`crate::metrics::Ancestry`]). Empty for EKF-SLAM,
    /// the smoother and runs shorter than that.
    #[serde(default)]
    pub distinct_ancestors: Vec<f64>,
    /// Optimiser generations used per observation epoch (0 without one).
    pub generations: Vec<usize>,
    /// The optimiser's report per observation epoch (evaluations, moved
    /// particles, termination, its own values such as DE-MC's acceptance
    /// rate); the default, empty report where no optimiser ran. Empty for
    /// EKF-SLAM and the smoother.
    #[serde(default)]
    pub optimizer: Vec<OptimReport>,
    /// What the data association did (mean per particle of the sums over
    /// the scans: measurements matched, new, rejected, landmarks pruned);
    /// `None` for the smoother, which takes the association as given.
    #[serde(default)]
    pub association: Option<AssociationCounts>,
    /// What FastSLAM 2.0's block move did over the run (`None` without
    /// one).
    #[serde(default)]
    pub block_move: Option<crate::moves::MoveStats>,
    /// Number of resamplings.
    pub resamples: usize,
    /// The multi-strategy optimiser's strategy at the end, if any.
    pub strategy: Option<String>,
    /// When that strategy was selected.
    pub selected_at: Option<usize>,
    /// Wall-clock time of the filter (s); the only field that differs
    /// between two identical runs.
    pub wall_time_s: f64,
}

/// How many observation epochs back FastSLAM's path-degeneracy diagnostics
/// look ([`RunResult::common_ancestor_lag`],
/// [`RunResult::distinct_ancestors`]).
pub const ANCESTRY_LAGS: usize = 50;

/// Runs `alg` on `log` with `cfg`: validates both, filters every event,
/// and computes the metrics against `log.truth` / `log.landmarks`.
///
/// [`Algorithm::EkfSlam`] runs [`crate::slam::estimators::ekf::run_ekf`] with known
/// association, [`crate::slam::estimators::ekf::run_ekf_associating`] (nearest
/// neighbour) with unknown association (no optimiser; `particles`, `seed`,
/// `resampler`, `store` are ignored); its particle diagnostics are empty and its NEES uses the
/// EKF's pose covariance. [`Algorithm::Smoother`] runs
/// [`crate::slam::estimators::smoother::smooth`] with the same restrictions; it computes
/// no pose covariance, so its NEES is NaN (undefined);
/// [`Algorithm::CausalSmoother`] runs [`crate::slam::estimators::smoother::causal::causal`]
/// every [`SlamConfig::causal_every`] scans, likewise, with the final map of
/// the last prefix (the hindsight smoother's map, up to the scans after the
/// last re-solve).
pub fn run(alg: &Algorithm, log: &SlamLog, cfg: &SlamConfig) -> Result<RunResult> {
    cfg.validate()?;
    log.validate()?;
    match alg {
        Algorithm::FastSlam1 | Algorithm::FastSlam2 => {}
        Algorithm::EkfSlam => return run_ekf_slam(log, cfg),
        Algorithm::Smoother | Algorithm::CausalSmoother => return run_smoother(log, cfg, *alg),
    }
    match cfg.store {
        StoreKind::Tree => run_fastslam::<TreeStore>(*alg, log, cfg),
        StoreKind::Flat => run_fastslam::<FlatStore>(*alg, log, cfg),
    }
}

fn run_fastslam<S: LandmarkStore>(
    alg: Algorithm,
    log: &SlamLog,
    cfg: &SlamConfig,
) -> Result<RunResult> {
    let start = Instant::now();
    let mut f = FastSlam::<S>::new(alg, log, cfg)?;
    let mut path = Vec::with_capacity(log.events.len());
    let mut covs = Vec::with_capacity(log.truth.len());
    // How many truth fixes follow each event (each takes the covariance).
    let mut fix_at = vec![0usize; log.events.len()];
    for fx in &log.truth {
        fix_at[fx.after_event] += 1;
    }
    let mut d = Diagnostics::default();
    let mut ancestry = Ancestry::new(ANCESTRY_LAGS);
    let mut profile = vec![0.0; ANCESTRY_LAGS];
    let mut full_depth = 0usize;
    let mut k = 0;
    while k < log.events.len() {
        let seg = f.process_segment(&log.events[k..])?;
        if let Some(rep) = seg.report {
            let n = f.particles().len();
            ancestry.record(n, rep.resampled.then(|| f.ancestors()));
            let distinct = ancestry.distinct();
            d.common_ancestor_lag
                .push(distinct.iter().position(|&u| u == 1).map(|l| l + 1));
            if distinct.len() == ANCESTRY_LAGS {
                full_depth += 1;
                for (s, &u) in profile.iter_mut().zip(&distinct) {
                    *s += u as f64;
                }
            }
            if rep.reweighted {
                d.ess.push(rep.ess);
                d.unique.push(rep.unique_ancestors);
            }
            d.resamples += rep.resampled as usize;
            d.spread.push(f.pose_spread());
            let o = rep.optimizer.unwrap_or_default();
            d.generations.push(o.generations);
            if o.strategy.is_some() {
                d.selected_at = o.selected_at();
                d.strategy = o.strategy.clone();
            }
            d.optimizer.push(o);
        }
        for (j, est) in seg.estimates.into_iter().enumerate() {
            path.push(est.mean);
            covs.extend(std::iter::repeat_n(est.cov, fix_at[k + j]));
        }
        k += seg.len;
    }
    if full_depth > 0 {
        d.distinct_ancestors = profile.iter().map(|s| s / full_depth as f64).collect();
    }
    f.check_covariances()?;
    d.association = Some(f.association_counts());
    d.block_move = f.move_stats();
    let map = f.map_estimate();
    let known = matches!(cfg.association, Association::Known);
    Ok(finish(alg, log, path, &covs, &map, known, d, start))
}

/// `alg` (a non-particle estimator) needs no optimiser.
fn check_no_optimizer(alg: Algorithm, cfg: &SlamConfig) -> Result<()> {
    if cfg.optimizer.is_some() {
        return Err(Error::config(
            "optimizer",
            format!("{} has no particles to optimise; use fastslam2", alg.name()),
        ));
    }
    Ok(())
}

/// `alg` (a non-particle estimator) needs no optimiser and known association.
fn check_gaussian(alg: Algorithm, cfg: &SlamConfig) -> Result<()> {
    check_no_optimizer(alg, cfg)?;
    if !matches!(cfg.association, Association::Known) {
        return Err(Error::config(
            "association",
            format!("{} supports known association only", alg.name()),
        ));
    }
    Ok(())
}

/// The hindsight smoother or the causal one (every `causal_every` scans).
fn run_smoother(log: &SlamLog, cfg: &SlamConfig, alg: Algorithm) -> Result<RunResult> {
    use crate::slam::estimators::smoother::causal::{CausalOptions, causal};
    check_gaussian(alg, cfg)?;
    let start = Instant::now();
    let (path, map) = if alg == Algorithm::CausalSmoother {
        let opts = CausalOptions {
            every: cfg.causal_every,
            ..CausalOptions::default()
        };
        let out = causal(log, &opts)?;
        (out.path, out.landmarks)
    } else {
        let out = crate::slam::estimators::smoother::smooth(log, &Default::default())?;
        (out.path, out.landmarks)
    };
    let covs = vec![Matrix3::from_element(f64::NAN); log.truth.len()];
    Ok(finish(
        alg,
        log,
        path,
        &covs,
        &map,
        true,
        Diagnostics::default(),
        start,
    ))
}

fn run_ekf_slam(log: &SlamLog, cfg: &SlamConfig) -> Result<RunResult> {
    let known = matches!(cfg.association, Association::Known);
    if known {
        check_gaussian(Algorithm::EkfSlam, cfg)?;
    } else {
        check_no_optimizer(Algorithm::EkfSlam, cfg)?;
    }
    let start = Instant::now();
    let out = if known {
        crate::slam::estimators::ekf::run_ekf(log)?
    } else {
        crate::slam::estimators::ekf::run_ekf_associating(
            log,
            &Default::default(),
            &cfg.association,
        )?
    };
    let d = Diagnostics {
        association: Some(out.association),
        ..Diagnostics::default()
    };
    let map: Vec<(usize, Vector2<f64>)> = out
        .landmarks
        .iter()
        .enumerate()
        .filter_map(|(k, m)| m.map(|m| (k, m)))
        .collect();
    Ok(finish(
        Algorithm::EkfSlam,
        log,
        out.path,
        &out.pose_covariances,
        &map,
        known,
        d,
        start,
    ))
}

/// Builds the [`RunResult`] from the path (pose after every event), the
/// pose covariance at every truth fix and the final map.
#[allow(clippy::too_many_arguments)]
fn finish(
    alg: Algorithm,
    log: &SlamLog,
    path: Vec<Pose>,
    covs: &[Matrix3<f64>],
    map: &[(usize, Vector2<f64>)],
    known: bool,
    d: Diagnostics,
    start: Instant,
) -> RunResult {
    let wall_time_s = start.elapsed().as_secs_f64();
    let mut res = RunResult {
        algorithm: alg,
        estimates: Vec::with_capacity(log.truth.len()),
        path,
        pe: Vec::new(),
        robot_rmse: f64::NAN,
        landmark_estimates: Vec::new(),
        map: map.iter().map(|(_, m)| *m).collect(),
        landmark_pe: Vec::new(),
        landmark_rmse: f64::NAN,
        map_size: map.len(),
        nees: Vec::new(),
        ess_before_resample: d.ess,
        unique_after_resample: d.unique,
        pose_spread: d.spread,
        common_ancestor_lag: d.common_ancestor_lag,
        distinct_ancestors: d.distinct_ancestors,
        generations: d.generations,
        optimizer: d.optimizer,
        association: d.association,
        block_move: d.block_move,
        resamples: d.resamples,
        strategy: d.strategy,
        selected_at: d.selected_at,
        wall_time_s,
    };
    for (fx, cov) in log.truth.iter().zip(covs) {
        let est = res.path[fx.after_event];
        res.estimates.push(est);
        res.pe.push(positioning_error(&est.xy(), &fx.xy));
        let n = match fx.heading {
            Some(h) => nees(&pose_delta(&est, &Pose::new(fx.xy.x, fx.xy.y, h)), cov),
            None => nees(
                &(est.xy() - fx.xy),
                &cov.fixed_view::<2, 2>(0, 0).into_owned(),
            ),
        };
        res.nees.push(n.unwrap_or(f64::NAN));
    }
    res.robot_rmse = rmse(res.pe.iter().map(|p| p[2]));
    if let Some(truth) = &log.landmarks {
        landmark_metrics(&mut res, map, truth, known);
    }
    res
}

#[derive(Default)]
struct Diagnostics {
    ess: Vec<f64>,
    unique: Vec<usize>,
    spread: Vec<f64>,
    common_ancestor_lag: Vec<Option<usize>>,
    distinct_ancestors: Vec<f64>,
    generations: Vec<usize>,
    optimizer: Vec<OptimReport>,
    resamples: usize,
    strategy: Option<String>,
    selected_at: Option<usize>,
    association: Option<AssociationCounts>,
    block_move: Option<crate::moves::MoveStats>,
}

/// Fills the landmark fields: known association by key = true id, unknown
/// by nearest neighbour.
fn landmark_metrics(
    res: &mut RunResult,
    map: &[(usize, Vector2<f64>)],
    truth: &[Vector2<f64>],
    known: bool,
) {
    res.landmark_estimates = vec![None; truth.len()];
    if known {
        for &(k, m) in map {
            if k < truth.len() {
                res.landmark_estimates[k] = Some(m);
            }
        }
        res.landmark_pe = res
            .landmark_estimates
            .iter()
            .zip(truth)
            .filter_map(|(e, t)| e.map(|e| positioning_error(&e, t)))
            .collect();
    } else {
        let est: Vec<Vector2<f64>> = map.iter().map(|(_, m)| *m).collect();
        let m = match_nearest(&est, truth);
        for (j, e) in m.estimate_of_truth.iter().enumerate() {
            res.landmark_estimates[j] = e.map(|i| est[i]);
        }
        res.landmark_pe = est
            .iter()
            .zip(&m.nearest_truth)
            .map(|(e, &j)| positioning_error(e, &truth[j]))
            .collect();
    }
    res.landmark_rmse = rmse(res.landmark_pe.iter().map(|p| p[2]));
}

/// `null` (how serde_json writes NaN) read back as NaN.
mod nullable {
    use serde::{Deserialize, Deserializer};

    pub(super) fn f64<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }

    pub(super) fn vec<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        Ok(Vec::<Option<f64>>::deserialize(d)?
            .into_iter()
            .map(|v| v.unwrap_or(f64::NAN))
            .collect())
    }
}
