//! EKF-SLAM: one extended Kalman filter over the joint state
//! `[x, y, φ, l₁ₓ, l₁ᵧ, l₂ₓ, …]` with its full covariance `P` (the baseline
//! the FastSLAM family is compared with; Bailey & Nieto's `ekfslam`).
//!
//! - predict: `x_v ← f(x_v, u)`, `P_vv ← Gv P_vv Gvᵀ + Gu Q Guᵀ`,
//!   `P_vm ← Gv P_vm` ([`VehicleModel::jacobians`]);
//! - update of re-observed landmarks (batch by default, or one at a time):
//!   `S = H P Hᵀ + R`, `S = L Lᵀ`, `W₁ = P Hᵀ L⁻ᵀ`, `x ← x + W₁ L⁻¹ ν`,
//!   `P ← P − W₁ W₁ᵀ`, then `P ← (P + Pᵀ)/2` (Cholesky form of the Kalman
//!   update; the O(n²) algebra uses faer);
//! - augmentation of a new landmark from the inverse observation
//!   `l = g(x_v, z)` with `Jp = ∂g/∂x_v`, `Jz = ∂g/∂z`:
//!   `P_ll = Jp P_vv Jpᵀ + Jz R Jzᵀ`, `P_l· = Jp P_v·`;
//! - data association known (measurements carry the landmark id) or
//!   unknown: nearest neighbour with a χ² gate and a new-landmark threshold
//!   ([`Ekf::observe_nearest`], Bailey's `data_associate`).

use super::spd::{CHECK_EVERY, check_spd, check_spd_dense};
use crate::error::{Error, Result};
use crate::metrics::nees;
use crate::num::wrap_angle;
use crate::slam::association::{Association, AssociationCounts};
use crate::slam::log::{Event, Fix, Measurement, SlamLog};
use crate::slam::simulation::sensor::{
    innovation, inverse_jacobians, inverse_observe, observe, observe_jacobians,
};
use crate::slam::simulation::vehicle::{Control, Pose, VehicleModel};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::{Accum, Mat, MatRef, Par, Side};
use nalgebra::{Matrix2, Matrix2x3, Matrix3, SMatrix, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// How the landmarks re-observed in one scan update the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum UpdateMode {
    /// All at once, linearised at the predicted state (Bailey's default).
    #[default]
    Batch,
    /// One landmark after another, re-linearising after each.
    Sequential,
}

/// EKF-SLAM options.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct EkfOptions {
    /// Batch or sequential update.
    pub update: UpdateMode,
}

/// The EKF-SLAM filter state.
///
/// ```
/// use metapf::slam::estimators::ekf::Ekf;
/// use metapf::slam::simulation::vehicle::{Bicycle, Control, Pose};
/// use nalgebra::{Matrix2, Matrix3, Vector2};
/// let r = Matrix2::from_diagonal(&Vector2::new(0.01, 1e-4));
/// let mut ekf = Ekf::new(Pose::zeros(), Matrix3::zeros(), Matrix2::identity() * 1e-3, r)?;
/// ekf.augment(7, &Vector2::new(10.0, 0.0))?;          // landmark 7 at (10, 0)
/// ekf.predict(&Bicycle::new(4.0)?, &Control { v: 1.0, g: 0.0 }, 1.0);
/// ekf.update(&[(7, Vector2::new(9.0, 0.0))])?;         // seen again, 9 m ahead
/// assert!((ekf.landmark(7).unwrap() - Vector2::new(10.0, 0.0)).norm() < 1e-9);
/// assert_eq!(ekf.num_landmarks(), 1);
/// # Ok::<(), metapf::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct Ekf {
    /// The state `[x, y, φ, l₁, l₂, …]`.
    x: Vec<f64>,
    /// Its covariance, `dim × dim`.
    p: Mat<f64>,
    /// Landmark id → slot (order of augmentation).
    slot: HashMap<usize, usize>,
    /// Slot → landmark id.
    ids: Vec<usize>,
    q: Matrix2<f64>,
    r: Matrix2<f64>,
}

impl Ekf {
    /// A filter at `pose` with pose covariance `pose_cov`, no landmarks,
    /// control noise `q` and measurement noise `r`. Errors on non-finite
    /// input, a non-symmetric covariance or an `r` that is not symmetric
    /// positive definite.
    pub fn new(
        pose: Pose,
        pose_cov: Matrix3<f64>,
        q: Matrix2<f64>,
        r: Matrix2<f64>,
    ) -> Result<Ekf> {
        if !pose
            .iter()
            .chain(pose_cov.iter())
            .chain(q.iter())
            .chain(r.iter())
            .all(|v| v.is_finite())
        {
            return Err(Error::input(
                "EKF initial state",
                "pose, covariance, Q and R must be finite",
            ));
        }
        if (pose_cov - pose_cov.transpose()).abs().max() > 1e-12 * (1.0 + pose_cov.abs().max()) {
            return Err(Error::input("EKF initial pose covariance", "not symmetric"));
        }
        check_spd(&r).map_err(|why| {
            Error::input(
                "EKF measurement noise R",
                format!("{r:?} is not symmetric positive definite: {why}"),
            )
        })?;
        let mut p = Mat::zeros(3, 3);
        for i in 0..3 {
            for j in 0..3 {
                p[(i, j)] = pose_cov[(i, j)];
            }
        }
        let x = vec![pose.x, pose.y, wrap_angle(pose.z)];
        Ok(Ekf {
            x,
            p,
            slot: HashMap::new(),
            ids: Vec::new(),
            q,
            r,
        })
    }

    /// State dimension `3 + 2 · landmarks`.
    pub fn dim(&self) -> usize {
        self.x.len()
    }
    /// Number of landmarks in the state.
    pub fn num_landmarks(&self) -> usize {
        self.ids.len()
    }
    /// Landmark ids in state order.
    pub fn landmark_ids(&self) -> &[usize] {
        &self.ids
    }
    /// The full state vector `[x, y, φ, l₁ₓ, l₁ᵧ, …]`.
    pub fn state(&self) -> &[f64] {
        &self.x
    }
    /// The full covariance.
    pub fn covariance(&self) -> MatRef<'_, f64> {
        self.p.as_ref()
    }
    /// The pose estimate.
    pub fn pose(&self) -> Pose {
        Pose::new(self.x[0], self.x[1], self.x[2])
    }
    /// The pose covariance `P_vv`.
    pub fn pose_covariance(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|i, j| self.p[(i, j)])
    }
    /// Landmark `id`'s mean, if it is in the state.
    pub fn landmark(&self, id: usize) -> Option<Vector2<f64>> {
        let k = 3 + 2 * *self.slot.get(&id)?;
        Some(Vector2::new(self.x[k], self.x[k + 1]))
    }
    /// Landmark `id`'s 2×2 covariance, if it is in the state.
    pub fn landmark_covariance(&self, id: usize) -> Option<Matrix2<f64>> {
        let k = 3 + 2 * *self.slot.get(&id)?;
        Some(Matrix2::from_fn(|i, j| self.p[(k + i, k + j)]))
    }

    /// Whether the full covariance `P` is still symmetric positive definite
    /// ([`crate::slam::estimators::spd`]); the error says what fails. With a zero
    /// initial pose covariance `P` is only semi-definite for the first
    /// control steps (rank 2 after one).
    pub fn check_covariance(&self) -> std::result::Result<(), String> {
        // faer's Cholesky kernels leave the upper SIMD state dirty (crate::simd)
        let _clean = crate::simd::CleanUpperOnDrop;
        check_spd_dense(self.p.as_ref())
            .map_err(|e| format!("EKF covariance P ({0} × {0}): {e}", self.dim()))
    }

    /// `P[0..3, j]`.
    fn pose_col(&self, j: usize) -> Vector3<f64> {
        Vector3::new(self.p[(0, j)], self.p[(1, j)], self.p[(2, j)])
    }

    /// Prediction with the measured control `u` for `dt`:
    /// `x_v ← f(x_v, u)`, `P_vv ← Gv P_vv Gvᵀ + Gu Q Guᵀ`, `P_vm ← Gv P_vm`.
    pub fn predict(&mut self, model: &dyn VehicleModel, u: &Control, dt: f64) {
        let pose = self.pose();
        let (gv, gu) = model.jacobians(&pose, u, dt);
        let pvv = gv * self.pose_covariance() * gv.transpose() + gu * self.q * gu.transpose();
        for j in 3..self.dim() {
            let c = gv * self.pose_col(j);
            for i in 0..3 {
                self.p[(i, j)] = c[i];
                self.p[(j, i)] = c[i];
            }
        }
        let pvv = (pvv + pvv.transpose()) * 0.5;
        for i in 0..3 {
            for j in 0..3 {
                self.p[(i, j)] = pvv[(i, j)];
            }
        }
        let next = model.predict(&pose, u, dt);
        self.x[..3].copy_from_slice(next.as_slice());
    }

    /// Adds landmark `id` observed as `z = [r, b]` from the current pose:
    /// mean `g(x_v, z)` ([`inverse_observe`]), covariance
    /// `Jp P_vv Jpᵀ + Jz R Jzᵀ`, cross-covariance `Jp P_v·`
    /// ([`inverse_jacobians`]). Errors if `id` is already in the state.
    pub fn augment(&mut self, id: usize, z: &Vector2<f64>) -> Result<()> {
        if self.slot.contains_key(&id) {
            return Err(Error::input(
                format!("landmark {id}"),
                "already in the EKF state",
            ));
        }
        let pose = self.pose();
        let lm = inverse_observe(&pose, z);
        let (jp, jz) = inverse_jacobians(&pose, z);
        let n = self.dim();
        let pll = jp * self.pose_covariance() * jp.transpose() + jz * self.r * jz.transpose();
        let pll = (pll + pll.transpose()) * 0.5;
        let cross: Vec<Vector2<f64>> = (0..n).map(|j| jp * self.pose_col(j)).collect();
        self.p.resize_with(n + 2, n + 2, |_, _| 0.0);
        for (j, c) in cross.iter().enumerate() {
            for i in 0..2 {
                self.p[(n + i, j)] = c[i];
                self.p[(j, n + i)] = c[i];
            }
        }
        for i in 0..2 {
            for j in 0..2 {
                self.p[(n + i, n + j)] = pll[(i, j)];
            }
        }
        self.x.extend_from_slice(lm.as_slice());
        self.slot.insert(id, self.ids.len());
        self.ids.push(id);
        Ok(())
    }

    /// Batch Kalman update with re-observed landmarks `(id, z)` (every id
    /// must be in the state), in Cholesky form:
    /// `S = H P Hᵀ + R`, `S = L Lᵀ`, `Y = L⁻¹ H P`, `x ← x + Yᵀ L⁻¹ ν`,
    /// `P ← P − Yᵀ Y`, then symmetrised.
    pub fn update(&mut self, obs: &[(usize, Vector2<f64>)]) -> Result<()> {
        if obs.is_empty() {
            return Ok(());
        }
        // faer's kernels leave the upper SIMD state dirty (crate::simd)
        let _clean = crate::simd::CleanUpperOnDrop;
        let n = self.dim();
        let d = 2 * obs.len();
        let pose = self.pose();
        let mut h = Mat::<f64>::zeros(d, n);
        let mut nu = Mat::<f64>::zeros(d, 1);
        for (k, (id, z)) in obs.iter().enumerate() {
            let s = *self
                .slot
                .get(id)
                .ok_or_else(|| Error::input(format!("landmark {id}"), "not in the EKF state"))?;
            let c = 3 + 2 * s;
            let lm = Vector2::new(self.x[c], self.x[c + 1]);
            let (hv, hf): (Matrix2x3<f64>, Matrix2<f64>) = observe_jacobians(&pose, &lm);
            let v = innovation(z, &observe(&pose, &lm));
            for i in 0..2 {
                for j in 0..3 {
                    h[(2 * k + i, j)] = hv[(i, j)];
                }
                for j in 0..2 {
                    h[(2 * k + i, c + j)] = hf[(i, j)];
                }
                nu[(2 * k + i, 0)] = v[i];
            }
        }
        // Y = H P (d × n); S = Y Hᵀ + R.
        let mut y = Mat::<f64>::zeros(d, n);
        matmul(
            y.as_mut(),
            Accum::Replace,
            h.as_ref(),
            self.p.as_ref(),
            1.0,
            Par::Seq,
        );
        let mut s = Mat::<f64>::zeros(d, d);
        matmul(
            s.as_mut(),
            Accum::Replace,
            y.as_ref(),
            h.transpose(),
            1.0,
            Par::Seq,
        );
        for k in 0..obs.len() {
            for i in 0..2 {
                for j in 0..2 {
                    s[(2 * k + i, 2 * k + j)] += self.r[(i, j)];
                }
            }
        }
        for i in 0..d {
            for j in 0..i {
                let m = 0.5 * (s[(i, j)] + s[(j, i)]);
                s[(i, j)] = m;
                s[(j, i)] = m;
            }
        }
        let llt = s.llt(Side::Lower).map_err(|e| Error::Degenerate {
            step: 0,
            reason: format!("EKF innovation covariance S is not positive definite ({e:?})"),
        })?;
        solve_lower_triangular_in_place(llt.L(), y.as_mut(), Par::Seq); // Y ← L⁻¹ H P
        solve_lower_triangular_in_place(llt.L(), nu.as_mut(), Par::Seq); // ν ← L⁻¹ ν
        let mut dx = Mat::<f64>::zeros(n, 1);
        matmul(
            dx.as_mut(),
            Accum::Replace,
            y.transpose(),
            nu.as_ref(),
            1.0,
            Par::Seq,
        );
        matmul(
            self.p.as_mut(),
            Accum::Add,
            y.transpose(),
            y.as_ref(),
            -1.0,
            Par::Seq,
        );
        for i in 0..n {
            for j in 0..i {
                let m = 0.5 * (self.p[(i, j)] + self.p[(j, i)]);
                self.p[(i, j)] = m;
                self.p[(j, i)] = m;
            }
        }
        for (i, xi) in self.x.iter_mut().enumerate() {
            *xi += dx[(i, 0)];
        }
        self.x[2] = wrap_angle(self.x[2]);
        Ok(())
    }

    /// Processes one scan with known association: updates with the
    /// landmarks already in the state (batch or sequential), then augments
    /// the new ones (a second sighting of a new id in the same scan updates
    /// after augmentation). Errors on a measurement without id.
    pub fn observe(&mut self, z: &[Measurement], mode: UpdateMode) -> Result<()> {
        let mut known = Vec::new();
        let mut new = Vec::new();
        for (j, m) in z.iter().enumerate() {
            let id = m.id.ok_or_else(|| {
                Error::input(
                    format!("measurement {j}"),
                    "EKF-SLAM needs known data association (a landmark id)",
                )
            })?;
            if self.slot.contains_key(&id) {
                known.push((id, m.z()))
            } else {
                new.push((id, m.z()))
            }
        }
        self.update_with(&known, mode)?;
        let mut again = Vec::new();
        for (id, zi) in new {
            if self.slot.contains_key(&id) {
                again.push((id, zi));
            } else {
                self.augment(id, &zi)?;
            }
        }
        self.update_with(&again, mode)
    }

    /// The normalised innovation squared `νᵀ S⁻¹ ν` of measurement
    /// `z = (range, bearing)` against landmark `id`, and the normalised
    /// distance `nis + ln det S` that [`Ekf::observe_nearest`] ranks
    /// candidates by, with `S = H P Hᵀ + R`; `None` when the landmark is
    /// not in the map or `S` is not invertible. The NIS is the filter's
    /// consistency check on a measurement: χ²₂ when the filter is right.
    pub fn normalised_innovation(&self, id: usize, z: &Vector2<f64>) -> Option<(f64, f64)> {
        self.association_distance(z, *self.slot.get(&id)?)
    }

    /// [`Ekf::normalised_innovation`] against the landmark in slot `s`,
    /// from the pose and landmark blocks of `P`.
    fn association_distance(&self, z: &Vector2<f64>, s: usize) -> Option<(f64, f64)> {
        let pose = self.pose();
        let c = 3 + 2 * s;
        let lm = Vector2::new(self.x[c], self.x[c + 1]);
        let (hv, hf): (Matrix2x3<f64>, Matrix2<f64>) = observe_jacobians(&pose, &lm);
        let v = innovation(z, &observe(&pose, &lm));
        let idx = [0, 1, 2, c, c + 1];
        let sub = SMatrix::<f64, 5, 5>::from_fn(|i, j| self.p[(idx[i], idx[j])]);
        let h =
            SMatrix::<f64, 2, 5>::from_fn(|i, j| if j < 3 { hv[(i, j)] } else { hf[(i, j - 3)] });
        let s_mat = h * sub * h.transpose() + self.r;
        let s_mat = (s_mat + s_mat.transpose()) * 0.5;
        let inv = s_mat.try_inverse()?;
        let nis = (v.transpose() * inv * v)[0];
        let det = s_mat.determinant();
        (nis.is_finite() && det > 0.0).then(|| (nis, nis + det.ln()))
    }

    /// Processes one scan with unknown association, as Bailey's
    /// `data_associate`: each measurement goes to the landmark with the
    /// smallest normalised distance `nis + ln det S` among those with
    /// `nis < gate` (several measurements may go to one landmark); a
    /// measurement with none is a new landmark if its smallest `nis`
    /// exceeds `new_landmark`, and is ignored (ambiguous) otherwise. The
    /// state is updated with the associated measurements (batch or
    /// sequential), then the new landmarks are augmented, with fresh ids.
    /// Measurement ids are not used. Returns what the association did
    /// (measurements matched, new and ignored).
    pub fn observe_nearest(
        &mut self,
        z: &[Measurement],
        gate: f64,
        new_landmark: f64,
        mode: UpdateMode,
    ) -> Result<AssociationCounts> {
        let mut associated = Vec::new();
        let mut new = Vec::new();
        for m in z {
            let zi = m.z();
            let (mut best, mut nbest, mut outer) = (None, f64::INFINITY, f64::INFINITY);
            for s in 0..self.ids.len() {
                let Some((nis, nd)) = self.association_distance(&zi, s) else {
                    continue;
                };
                if nis < gate && nd < nbest {
                    nbest = nd;
                    best = Some(s);
                } else if nis < outer {
                    outer = nis;
                }
            }
            match best {
                Some(s) => associated.push((self.ids[s], zi)),
                None if outer > new_landmark => new.push(zi),
                None => {}
            }
        }
        self.update_with(&associated, mode)?;
        let first = self.ids.iter().max().map_or(0, |m| m + 1);
        for (id, zi) in (first..).zip(&new) {
            self.augment(id, zi)?;
        }
        let mut counts = AssociationCounts::default();
        counts.add_scan(z.len(), associated.len(), new.len(), 0);
        Ok(counts)
    }

    fn update_with(&mut self, obs: &[(usize, Vector2<f64>)], mode: UpdateMode) -> Result<()> {
        match mode {
            UpdateMode::Batch => self.update(obs),
            UpdateMode::Sequential => obs
                .iter()
                .try_for_each(|o| self.update(std::slice::from_ref(o))),
        }
    }
}

/// What [`run_ekf`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct EkfOutput {
    /// The pose estimate at each truth fix (`estimates[i]` is the state after
    /// `log.events[log.truth[i].after_event]`); same length as `log.truth`.
    pub estimates: Vec<Pose>,
    /// The pose covariance `P_vv` at each truth fix.
    pub pose_covariances: Vec<Matrix3<f64>>,
    /// The pose estimate after every event (`path[k]` after `events[k]`).
    pub path: Vec<Pose>,
    /// The final landmark means indexed by id (`None`: never observed). Its
    /// length is `log.landmarks.len()` when the true map is known, otherwise
    /// the largest id + 1.
    pub landmarks: Vec<Option<Vector2<f64>>>,
    /// The final landmark covariances, indexed like `landmarks`.
    pub landmark_covariances: Vec<Option<Matrix2<f64>>>,
    /// What the association did over the run (with known association every
    /// measurement is matched or new).
    pub association: AssociationCounts,
}

impl EkfOutput {
    /// The pose NEES `eᵀ P_vv⁻¹ e` at each fix, with `e` the error of
    /// `(x, y, φ)` (heading wrapped) when the fix has a heading, else of
    /// `(x, y)` ([`crate::metrics::nees`]); `None` where the covariance is
    /// not numerically positive definite (right after the first control
    /// step, when only 2-D control noise has entered the 3-D pose).
    pub fn nees(&self, truth: &[Fix]) -> Vec<Option<f64>> {
        self.estimates
            .iter()
            .zip(&self.pose_covariances)
            .zip(truth)
            .map(|((est, cov), fix)| {
                let ex = fix.xy - est.xy();
                match fix.heading {
                    Some(h) => nees(&Vector3::new(ex.x, ex.y, wrap_angle(h - est.z)), cov),
                    None => nees(&ex, &cov.fixed_view::<2, 2>(0, 0).into_owned()),
                }
            })
            .collect()
    }
}

/// Runs EKF-SLAM over a log with default [`EkfOptions`] (batch update).
///
/// ```
/// use metapf::slam::{estimators::ekf::run_ekf, maps::map::Map, simulation::sim::{simulate, SimConfig}};
/// let mut log = simulate(&Map::builtin(), &SimConfig::paper(), 1)?;
/// log.events.truncate(500);
/// log.truth.retain(|f| f.after_event < 500);
/// let out = run_ekf(&log)?;
/// assert_eq!(out.estimates.len(), log.truth.len());
/// let last = log.truth.last().unwrap();
/// assert!((out.estimates.last().unwrap().xy() - last.xy).norm() < 1.0);
/// # Ok::<(), metapf::Error>(())
/// ```
pub fn run_ekf(log: &SlamLog) -> Result<EkfOutput> {
    run_ekf_with(log, &EkfOptions::default())
}

/// Runs EKF-SLAM over a log: validates it ([`SlamLog::validate`]), starts
/// at `log.initial_pose` with zero covariance and an empty map, predicts
/// with every control and updates/augments with every scan. Every
/// [`CHECK_EVERY`] scans and at the end (after at least that many) `P` must
/// be symmetric positive definite ([`Ekf::check_covariance`]), else
/// [`Error::Degenerate`].
pub fn run_ekf_with(log: &SlamLog, opts: &EkfOptions) -> Result<EkfOutput> {
    run_ekf_associating(log, opts, &Association::Known)
}

/// [`run_ekf_with`] with the data association `association`:
/// [`Association::Known`] is exactly [`run_ekf_with`];
/// [`Association::Unknown`] associates each scan by nearest neighbour
/// ([`Ekf::observe_nearest`] with its `gate` and `new_landmark`; the
/// pruning parameters are FastSLAM's and are not used, as in Bailey's
/// `ekfslam`), and the output's landmarks are indexed by the filter's own
/// ids (in order of creation), not by the true map's.
pub fn run_ekf_associating(
    log: &SlamLog,
    opts: &EkfOptions,
    association: &Association,
) -> Result<EkfOutput> {
    association.validate()?;
    log.validate()?;
    let mut ekf = Ekf::new(log.initial_pose, Matrix3::zeros(), log.q, log.r)?;
    let mut path = Vec::with_capacity(log.events.len());
    let mut estimates = Vec::with_capacity(log.truth.len());
    let mut pose_covariances = Vec::with_capacity(log.truth.len());
    let mut fixes = log.truth.iter().peekable();
    let mut epochs = 0u32;
    let mut counts = AssociationCounts::default();
    for (k, e) in log.events.iter().enumerate() {
        match e {
            Event::Control { dt, u } => ekf.predict(log.vehicle.as_ref(), u, *dt),
            Event::Observe { z } => {
                match *association {
                    Association::Known => {
                        let before = ekf.num_landmarks();
                        ekf.observe(z, opts.update).map(|()| {
                            let new = ekf.num_landmarks() - before;
                            counts.add_scan(z.len(), z.len() - new, new, 0);
                        })
                    }
                    Association::Unknown {
                        gate, new_landmark, ..
                    } => ekf
                        .observe_nearest(z, gate, new_landmark, opts.update)
                        .map(|c| counts = counts.plus(&c)),
                }
                .map_err(|err| match err {
                    Error::InvalidInput { what, reason } => {
                        Error::input(format!("{what} at event {k}"), reason)
                    }
                    Error::Degenerate { reason, .. } => Error::Degenerate { step: k, reason },
                    other => other,
                })?;
                epochs += 1;
                if epochs.is_multiple_of(CHECK_EVERY) {
                    ekf.check_covariance()
                        .map_err(|reason| Error::Degenerate { step: k, reason })?;
                }
            }
        }
        path.push(ekf.pose());
        while fixes.next_if(|f| f.after_event == k).is_some() {
            estimates.push(ekf.pose());
            pose_covariances.push(ekf.pose_covariance());
        }
    }
    // the end of the run (a run shorter than one checkpoint interval may
    // still have a rank-deficient P, from the zero initial pose covariance)
    if epochs >= CHECK_EVERY {
        ekf.check_covariance().map_err(|reason| Error::Degenerate {
            step: log.events.len().saturating_sub(1),
            reason,
        })?;
    }
    let n = match (&log.landmarks, association) {
        (Some(l), Association::Known) => l.len(),
        _ => ekf.landmark_ids().iter().max().map_or(0, |m| m + 1),
    };
    let landmarks = (0..n).map(|id| ekf.landmark(id)).collect();
    let landmark_covariances = (0..n).map(|id| ekf.landmark_covariance(id)).collect();
    Ok(EkfOutput {
        estimates,
        pose_covariances,
        path,
        landmarks,
        landmark_covariances,
        association: counts,
    })
}
