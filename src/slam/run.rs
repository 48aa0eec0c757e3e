//! One entry point for every SLAM filter: [`run`] an [`Algorithm`] on a
//! [`SlamLog`] with a [`SlamConfig`] and get a [`RunResult`] with the
//! estimates and every metric.
//!
//! ```
//! use metapf::slam::map::Map;
//! use metapf::slam::run::{Algorithm, SlamConfig, run};
//! use metapf::slam::sim::{simulate, SimConfig};
//!
//! let log = simulate(&Map::builtin(), &SimConfig::paper(), 3)?;
//! let cfg: SlamConfig = toml::from_str("particles = 5\nseed = 1")?;
//! let res = run(&Algorithm::FastSlam2, &log, &cfg)?;
//! assert_eq!(res.estimates.len(), log.truth.len());
//! assert!(res.robot_rmse.is_finite() && res.robot_rmse < 10.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use super::fastslam::{FastSlam, Version};
use super::log::SlamLog;
use super::store::{FlatStore, LandmarkStore, TreeStore};
use crate::error::{Error, Result};
use crate::metrics::{match_nearest, nees, positioning_error, rmse};
use crate::optim::WeightOptimizer;
use crate::resample::ResamplerKind;
use crate::slam::fastslam::gauss::pose_delta;
use crate::slam::vehicle::Pose;
use nalgebra::{Matrix3, Vector2};
use serde::{Deserialize, Serialize};
use std::time::Instant;

pub use super::association::Association;
pub use super::fastslam::readings::{
    FitnessCovariance, OptimizerOrder, ResampleRule, ScoredEstimate,
};
pub use super::store::StoreKind;

/// The SLAM estimators [`run`] knows (serde: `fastslam1`, `fastslam2`,
/// `ekf-slam`, `smoother`).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Algorithm {
    /// FastSLAM 1.0.
    #[serde(rename = "fastslam1")]
    FastSlam1,
    /// FastSLAM 2.0 (the flagship; the optimiser stage plugs in here).
    #[serde(rename = "fastslam2")]
    FastSlam2,
    /// EKF-SLAM.
    #[serde(rename = "ekf-slam")]
    EkfSlam,
    /// The full-SLAM batch smoother ([`crate::slam::smoother`]): not a
    /// filter, it uses all the data for every pose (the hindsight floor).
    #[serde(rename = "smoother")]
    Smoother,
}

impl Algorithm {
    /// All names, for error messages.
    pub const NAMES: [&'static str; 4] = ["fastslam1", "fastslam2", "ekf-slam", "smoother"];

    /// Parses a name.
    ///
    /// ```
    /// use metapf::slam::run::Algorithm;
    /// assert_eq!(Algorithm::from_name("fastslam2")?, Algorithm::FastSlam2);
    /// assert!(Algorithm::from_name("fastslam3").unwrap_err().to_string().contains("ekf-slam"));
    /// # Ok::<(), metapf::Error>(())
    /// ```
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "fastslam1" => Ok(Self::FastSlam1),
            "fastslam2" => Ok(Self::FastSlam2),
            "ekf-slam" => Ok(Self::EkfSlam),
            "smoother" => Ok(Self::Smoother),
            _ => Err(Error::config(
                "algorithm",
                format!(
                    "unknown algorithm `{name}`; known: {}",
                    Self::NAMES.join(", ")
                ),
            )),
        }
    }

    /// The serde name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::FastSlam1 => "fastslam1",
            Self::FastSlam2 => "fastslam2",
            Self::EkfSlam => "ekf-slam",
            Self::Smoother => "smoother",
        }
    }
}

/// Filter settings. Every field has a default (serde fills missing ones):
/// 100 particles, seed 0, resample below `0.75 · N`, systematic resampling,
/// known association, no optimiser, copy-on-write tree store, search box
/// ± 3σ, and the default reading of each switch of
/// [`crate::slam::fastslam::readings`].
#[derive(Serialize, Deserialize, Clone, Debug)]
#[serde(default, deny_unknown_fields)]
pub struct SlamConfig {
    /// Number of particles `M` (FastSLAM).
    pub particles: usize,
    /// Seed of the filter's random streams (the data have their own).
    pub seed: u64,
    /// Resample when `N_eff < ess_threshold · M` (a fraction in [0, 1]).
    pub ess_threshold: f64,
    /// The resampling scheme.
    pub resampler: ResamplerKind,
    /// Data association.
    pub association: Association,
    /// The optimiser stage (FastSLAM 2.0): `None` is the plain filter.
    pub optimizer: Option<Box<dyn WeightOptimizer>>,
    /// Landmark storage.
    pub store: StoreKind,
    /// Half-width `k` of the optimiser's search box, "proposal mean ± k·σ"
    /// per genome dimension (eqs. 9 and 16), σ from the refined proposal
    /// covariance; default 3 ([`crate::optim::DEFAULT_BOX_SIGMAS`]).
    pub box_sigmas: f64,
    /// Reading: where the optimiser runs, before the map update (default)
    /// or after it (Algorithm 1's order).
    pub optimizer_order: OptimizerOrder,
    /// Reading: the covariance of the optimiser's objective, `R` as eq. 21
    /// prints it (default), `Sf`, or `Sf` plus the motion prior (MAP).
    pub fitness_covariance: FitnessCovariance,
    /// Reading: resample when `N_eff < ess_threshold · M` (default) or after
    /// every optimisation (every epoch that re-observed a landmark).
    pub resample: ResampleRule,
    /// Reading: the scored estimate, the weighted particle mean (default)
    /// or the plain mean of eq. 22.
    pub estimate: ScoredEstimate,
}

impl Default for SlamConfig {
    fn default() -> Self {
        Self {
            particles: 100,
            seed: 0,
            ess_threshold: 0.75,
            resampler: ResamplerKind::Systematic,
            association: Association::Known,
            optimizer: None,
            store: StoreKind::Tree,
            box_sigmas: crate::optim::DEFAULT_BOX_SIGMAS,
            optimizer_order: OptimizerOrder::default(),
            fitness_covariance: FitnessCovariance::default(),
            resample: ResampleRule::default(),
            estimate: ScoredEstimate::default(),
        }
    }
}

impl SlamConfig {
    /// Checks every field (errors name it), including the optimiser's.
    ///
    /// ```
    /// use metapf::slam::run::SlamConfig;
    /// let bad = SlamConfig { particles: 0, ..SlamConfig::default() };
    /// assert!(bad.validate().unwrap_err().to_string().contains("particles"));
    /// ```
    pub fn validate(&self) -> Result<()> {
        if self.particles == 0 {
            return Err(Error::config(
                "particles",
                "need at least one particle, got 0",
            ));
        }
        if !(0.0..=1.0).contains(&self.ess_threshold) {
            return Err(Error::config(
                "ess_threshold",
                format!(
                    "a fraction of the particle count in [0, 1], got {}",
                    self.ess_threshold
                ),
            ));
        }
        self.association.validate()?;
        crate::optim::validate_box_sigmas("box_sigmas", self.box_sigmas)?;
        if let Some(o) = &self.optimizer {
            o.validate()?;
        }
        Ok(())
    }
}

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
    /// Optimiser generations used per observation epoch (0 without one).
    pub generations: Vec<usize>,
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

/// Runs `alg` on `log` with `cfg`: validates both, filters every event,
/// and computes the metrics against `log.truth` / `log.landmarks`.
///
/// [`Algorithm::EkfSlam`] runs [`crate::slam::ekf::run_ekf`] (known
/// association only, no optimiser; `particles`, `seed`, `resampler`, `store`
/// are ignored); its particle diagnostics are empty and its NEES uses the
/// EKF's pose covariance. [`Algorithm::Smoother`] runs
/// [`crate::slam::smoother::smooth`] with the same restrictions; it computes
/// no pose covariance, so its NEES is NaN (undefined).
pub fn run(alg: &Algorithm, log: &SlamLog, cfg: &SlamConfig) -> Result<RunResult> {
    cfg.validate()?;
    log.validate()?;
    let version = match alg {
        Algorithm::FastSlam1 => Version::One,
        Algorithm::FastSlam2 => Version::Two,
        Algorithm::EkfSlam => return run_ekf_slam(log, cfg),
        Algorithm::Smoother => return run_smoother(log, cfg),
    };
    match cfg.store {
        StoreKind::Tree => run_fastslam::<TreeStore>(*alg, version, log, cfg),
        StoreKind::Flat => run_fastslam::<FlatStore>(*alg, version, log, cfg),
    }
}

fn run_fastslam<S: LandmarkStore>(
    alg: Algorithm,
    version: Version,
    log: &SlamLog,
    cfg: &SlamConfig,
) -> Result<RunResult> {
    let start = Instant::now();
    let mut f = FastSlam::<S>::new(version, log, cfg)?;
    let mut path = Vec::with_capacity(log.events.len());
    let mut covs = Vec::with_capacity(log.truth.len());
    // How many truth fixes follow each event (each takes the covariance).
    let mut fix_at = vec![0usize; log.events.len()];
    for fx in &log.truth {
        fix_at[fx.after_event] += 1;
    }
    let mut d = Diagnostics::default();
    let mut k = 0;
    while k < log.events.len() {
        let seg = f.process_segment(&log.events[k..])?;
        let rep = seg.report;
        if let Some(ess) = rep.ess {
            d.ess.push(ess);
            d.unique.push(rep.unique.unwrap_or(cfg.particles));
        }
        d.resamples += rep.resampled as usize;
        if rep.epoch.is_some() {
            d.spread.push(f.pose_spread());
            let o = rep.optimizer.unwrap_or_default();
            d.generations.push(o.generations);
            if o.strategy.is_some() {
                d.strategy = o.strategy;
                d.selected_at = o.selected_at;
            }
        }
        for (j, est) in seg.estimates.into_iter().enumerate() {
            path.push(est.mean);
            covs.extend(std::iter::repeat_n(est.cov, fix_at[k + j]));
        }
        k += seg.len;
    }
    f.check_covariances()?;
    let map = f.map_estimate();
    let known = matches!(cfg.association, Association::Known);
    Ok(finish(alg, log, path, &covs, &map, known, d, start))
}

/// `alg` (a non-particle estimator) needs no optimiser and known association.
fn check_gaussian(alg: Algorithm, cfg: &SlamConfig) -> Result<()> {
    if cfg.optimizer.is_some() {
        return Err(Error::config(
            "optimizer",
            format!("{} has no particles to optimise; use fastslam2", alg.name()),
        ));
    }
    if !matches!(cfg.association, Association::Known) {
        return Err(Error::config(
            "association",
            format!("{} supports known association only", alg.name()),
        ));
    }
    Ok(())
}

fn run_smoother(log: &SlamLog, cfg: &SlamConfig) -> Result<RunResult> {
    check_gaussian(Algorithm::Smoother, cfg)?;
    let start = Instant::now();
    let out = crate::slam::smoother::smooth(log, &Default::default())?;
    let covs = vec![Matrix3::from_element(f64::NAN); log.truth.len()];
    Ok(finish(
        Algorithm::Smoother,
        log,
        out.path,
        &covs,
        &out.landmarks,
        true,
        Diagnostics::default(),
        start,
    ))
}

fn run_ekf_slam(log: &SlamLog, cfg: &SlamConfig) -> Result<RunResult> {
    check_gaussian(Algorithm::EkfSlam, cfg)?;
    let start = Instant::now();
    let out = crate::slam::ekf::run_ekf(log)?;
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
        true,
        Diagnostics::default(),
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
        generations: d.generations,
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
    generations: Vec<usize>,
    resamples: usize,
    strategy: Option<String>,
    selected_at: Option<usize>,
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
