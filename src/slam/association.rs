//! Data association: which landmark of a particle's map each measurement
//! comes from.
//!
//! - [`Association::Known`]: by [`Measurement::id`] (as in the paper and in
//!   Bailey's simulator): a measurement of an id already in the map is a
//!   re-observation, any other id a new landmark.
//! - [`Association::Unknown`]: per particle, maximum-likelihood nearest
//!   neighbour by Mahalanobis distance, greedy (closest pairs first, no two
//!   measurements to one landmark in one epoch), with a gate for accepting
//!   an association, a larger threshold above which a measurement creates a
//!   new landmark (in between it is ignored as ambiguous), and pruning of
//!   tentative landmarks so spurious detections do not grow the map without
//!   bound.

use super::log::Measurement;
use crate::error::{Error, Result};
use crate::slam::maps::bound::Bound;
use crate::slam::maps::store::{Landmark, LandmarkStore};
use crate::slam::simulation::sensor::{innovation, observe, observe_jacobians};
use crate::slam::simulation::vehicle::Pose;
use nalgebra::{Matrix2, Matrix3, Vector2};
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use std::f64::consts::FRAC_PI_2;

/// How measurements are associated with landmarks (serde: `"known"` or
/// `{ unknown = { gate = 9.21, ... } }`; missing fields take the defaults
/// of [`Association::unknown`]).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Association {
    /// By [`Measurement::id`] (every measurement must carry one).
    #[default]
    Known,
    /// Maximum-likelihood nearest neighbour with gating.
    Unknown {
        /// Mahalanobis² below which a measurement may be associated with a
        /// landmark (default 9.21, the χ²₂ 0.99 quantile).
        #[serde(default = "defaults::gate")]
        gate: f64,
        /// Mahalanobis² (to every landmark of the map) above which a
        /// measurement creates a new landmark (default 50); between `gate`
        /// and this it is ignored.
        #[serde(default = "defaults::new_landmark")]
        new_landmark: f64,
        /// A landmark observed fewer than this many times (creation
        /// included) within `prune_after` epochs of its creation is removed
        /// (default 2; 1 disables this rule).
        #[serde(default = "defaults::min_observations")]
        min_observations: u32,
        /// See `min_observations` (default 10 epochs).
        #[serde(default = "defaults::prune_after")]
        prune_after: u32,
        /// A landmark predicted visible but not associated at this many
        /// consecutive epochs is removed (default 8; 0 disables this rule).
        #[serde(default = "defaults::max_misses")]
        max_misses: u32,
        /// Sensor range (m) used to predict visibility; `None` (default):
        /// the largest range measured in the log. A landmark counts as
        /// predicted visible when its predicted range is below 90 % of this
        /// and its bearing within ±80°.
        #[serde(default)]
        sensor_range: Option<f64>,
    },
}

mod defaults {
    pub(super) fn gate() -> f64 {
        9.21
    }
    pub(super) fn new_landmark() -> f64 {
        50.0
    }
    pub(super) fn min_observations() -> u32 {
        2
    }
    pub(super) fn prune_after() -> u32 {
        10
    }
    pub(super) fn max_misses() -> u32 {
        8
    }
}

/// Fraction of the sensor range inside which a landmark is predicted visible.
const VISIBLE_RANGE_FRACTION: f64 = 0.9;
/// Bearing (rad) inside which a landmark is predicted visible (80°).
const VISIBLE_BEARING: f64 = FRAC_PI_2 * 8.0 / 9.0;

impl Association {
    /// Unknown association with every parameter at its default.
    ///
    /// ```
    /// use metapf::slam::association::Association;
    /// let a = Association::unknown();
    /// a.validate()?;
    /// let b: Association = toml::from_str("[unknown]\ngate = 6.0").unwrap();
    /// assert!(matches!(b, Association::Unknown { gate: 6.0, new_landmark: 50.0, .. }));
    /// # Ok::<(), metapf::Error>(())
    /// ```
    pub fn unknown() -> Self {
        Association::Unknown {
            gate: defaults::gate(),
            new_landmark: defaults::new_landmark(),
            min_observations: defaults::min_observations(),
            prune_after: defaults::prune_after(),
            max_misses: defaults::max_misses(),
            sensor_range: None,
        }
    }

    /// Checks the parameters; errors name the field.
    pub fn validate(&self) -> Result<()> {
        if let Association::Unknown {
            gate,
            new_landmark,
            sensor_range,
            ..
        } = *self
        {
            if !(gate.is_finite() && gate > 0.0) {
                return Err(Error::config(
                    "association.gate",
                    format!("must be finite and > 0, got {gate}"),
                ));
            }
            if !(new_landmark.is_finite() && new_landmark >= gate) {
                return Err(Error::config(
                    "association.new_landmark",
                    format!("must be finite and >= gate ({gate}), got {new_landmark}"),
                ));
            }
            if let Some(r) = sensor_range
                && !(r.is_finite() && r > 0.0)
            {
                return Err(Error::config(
                    "association.sensor_range",
                    format!("must be finite and > 0, got {r}"),
                ));
            }
        }
        Ok(())
    }
}

/// What the data association did over a run: measurements seen, matched to
/// a landmark, turned into new landmarks, rejected (between the gate and the
/// new-landmark threshold, or a repeated match) and landmarks pruned. A
/// particle filter sums them over its particles and reports the mean per
/// particle ([`AssociationCounts::per_particle`]), so the numbers of a
/// particle filter and of EKF-SLAM read the same way.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct AssociationCounts {
    /// Measurements offered to the association.
    pub measurements: f64,
    /// Measurements matched to an existing landmark.
    pub matched: f64,
    /// Measurements that created a landmark.
    pub new: f64,
    /// Measurements neither matched nor used for a new landmark.
    pub rejected: f64,
    /// Landmarks removed again by the pruning of tentative or missed
    /// landmarks.
    pub pruned: f64,
}

impl AssociationCounts {
    /// Adds one scan: `measurements` offered, `matched` and `new` used,
    /// `pruned` landmarks removed; the rest counts as rejected.
    pub fn add_scan(&mut self, measurements: usize, matched: usize, new: usize, pruned: usize) {
        self.measurements += measurements as f64;
        self.matched += matched as f64;
        self.new += new as f64;
        self.rejected += measurements.saturating_sub(matched + new) as f64;
        self.pruned += pruned as f64;
    }

    /// The sum of `self` and `other`, field by field.
    pub fn plus(&self, other: &AssociationCounts) -> AssociationCounts {
        AssociationCounts {
            measurements: self.measurements + other.measurements,
            matched: self.matched + other.matched,
            new: self.new + other.new,
            rejected: self.rejected + other.rejected,
            pruned: self.pruned + other.pruned,
        }
    }

    /// Every field divided by `particles` (the mean per particle of a sum
    /// over particles).
    pub fn per_particle(&self, particles: usize) -> AssociationCounts {
        let n = particles.max(1) as f64;
        AssociationCounts {
            measurements: self.measurements / n,
            matched: self.matched / n,
            new: self.new / n,
            rejected: self.rejected / n,
            pruned: self.pruned / n,
        }
    }
}

/// The association of one particle at one epoch (buffers reused across
/// epochs).
#[derive(Debug, Clone, Default)]
pub struct Associated {
    /// Re-observed features: `(measurement index, landmark key)`.
    pub matched: Vec<(usize, usize)>,
    /// Measurements that create new landmarks.
    pub new: Vec<usize>,
    /// Candidate pairs `(d², measurement, key)` (scratch).
    candidates: Vec<(f64, usize, usize)>,
    /// Per measurement: the smallest d² to any landmark (scratch).
    nearest: Vec<f64>,
    /// Per measurement: already associated (scratch).
    used: Vec<bool>,
    /// Per measurement: the measured direction in the world frame (scratch).
    directions: Vec<Vector2<f64>>,
}

impl Associated {
    /// Whether no landmark key appears twice in `matched` (known association
    /// with a repeated id in one scan).
    pub fn distinct_keys(&self) -> bool {
        let m = &self.matched;
        (1..m.len()).all(|a| (0..a).all(|b| m[a].1 != m[b].1))
    }

    /// Clears both lists.
    pub fn clear(&mut self) {
        self.matched.clear();
        self.new.clear();
    }
}

/// Known association: ids already in `map` are re-observations, the others
/// new landmarks (in measurement order). Errors on a measurement without id.
pub fn associate_known<S: LandmarkStore>(
    z: &[Measurement],
    map: &S,
    out: &mut Associated,
) -> Result<()> {
    out.clear();
    for (j, m) in z.iter().enumerate() {
        let id = m.id.ok_or_else(|| {
            Error::input(
                format!("measurement {j}"),
                "known data association needs a landmark id on every measurement; use unknown association",
            )
        })?;
        if map.get(id).is_some() {
            out.matched.push((j, id))
        } else {
            out.new.push(j)
        }
    }
    Ok(())
}

/// The predicted observation of landmark `lm` from the pose Gaussian
/// `(xv, pv)` and the inverse of its innovation covariance
/// `S = Hf Pf Hfᵀ + Hv Pv Hvᵀ + R`; `None` when `S` is singular.
fn predict(
    lm: &Landmark,
    xv: &Pose,
    pv: &Matrix3<f64>,
    r: &Matrix2<f64>,
) -> Option<(Vector2<f64>, Matrix2<f64>)> {
    let (hv, hf) = observe_jacobians(xv, &lm.mean);
    let s = hf * lm.cov * hf.transpose() + hv * pv * hv.transpose() + r;
    Some((observe(xv, &lm.mean), s.try_inverse()?))
}

/// `νᵀ S⁻¹ ν` for `ν = z ⊖ ẑ`; `None` when not finite.
fn distance2(z: &Measurement, zhat: &Vector2<f64>, s_inv: &Matrix2<f64>) -> Option<f64> {
    let nu = innovation(&z.z(), zhat);
    let d2 = (s_inv * nu).dot(&nu);
    d2.is_finite().then_some(d2)
}

/// Mahalanobis² of measurement `z` against landmark `lm` seen from the pose
/// Gaussian `(xv, pv)`: `νᵀ S⁻¹ ν` with
/// `S = Hf Pf Hfᵀ + Hv Pv Hvᵀ + R`; `None` when not finite.
pub fn mahalanobis2(
    z: &Measurement,
    lm: &Landmark,
    xv: &Pose,
    pv: &Matrix3<f64>,
    r: &Matrix2<f64>,
) -> Option<f64> {
    let (zhat, s_inv) = predict(lm, xv, pv, r)?;
    distance2(z, &zhat, &s_inv)
}

/// Whether a symmetric 2×2 matrix is positive definite.
fn pd2(m: &Matrix2<f64>) -> bool {
    m[(0, 0)] > 0.0 && m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)] > 0.0
}

/// Relative margin that absorbs rounding in [`surely_beyond`].
const MARGIN: f64 = 1e-6;

/// A cheap test (no `hypot`, no `atan2`) that the Mahalanobis² of every
/// measurement of `z` to landmark `lm` exceeds `k / (1 + MARGIN)` for
/// certain (`k` is the threshold with its rounding margin, so that the caller
/// computes it once per epoch).
///
/// For a positive definite `S` the smallest `νᵀ S⁻¹ ν` over all `ν` with a
/// given range component is `ν_r² / S_rr` (a Schur complement), and likewise
/// `ν_b² / S_bb`: each is a lower bound on the Mahalanobis². Both diagonal
/// entries have closed forms in the unit vector `u` from the pose to the
/// landmark and its normal `w` (the rows of `Hf`, `Hv` at distance `d`):
/// `S_rr = uᵀ(Pf + Pv_xy)u + R_rr`,
/// `S_bb = wᵀ(Pf + Pv_xy)w / d² + 2 wᵀPv_xyθ / d + Pv_θθ + R_bb`.
/// A measurement is out of reach when `|d − z_r| > √(k · S_rr)` or
/// its bearing is farther than `β = √(k · S_bb)` from the
/// landmark's, tested as `cos Δb < 1 − β²/2 ≤ cos β` with the measured
/// direction `dirs[j] = (cos, sin)(φ + b_j)`.
fn surely_beyond(
    z: &[Measurement],
    dirs: &[Vector2<f64>],
    lm: &Landmark,
    xv: &Pose,
    pv: &Matrix3<f64>,
    r: &Matrix2<f64>,
    k: f64,
) -> bool {
    let delta = lm.mean - Vector2::new(xv.x, xv.y);
    let d2 = delta.norm_squared();
    if !(d2 > 0.0 && d2.is_finite() && pd2(&lm.cov)) {
        return false;
    }
    let d = d2.sqrt();
    let u = delta / d;
    let p = lm.cov + pv.fixed_view::<2, 2>(0, 0);
    let reach_r2 = k * ((p * u).dot(&u) + r[(0, 0)]);
    let far_r = |m: &Measurement| {
        let dr = d - m.range;
        dr * dr > reach_r2
    };
    // Most landmarks are out of range of every measurement: no bearing work.
    if z.iter().all(far_r) {
        return true;
    }
    let w = Vector2::new(-u.y, u.x);
    let s_bb = (p * w).dot(&w) / d2
        + 2.0 * w.dot(&pv.fixed_view::<2, 1>(0, 2)) / d
        + pv[(2, 2)]
        + r[(1, 1)];
    let cos_reach = 1.0 - 0.5 * k * s_bb;
    z.iter()
        .zip(dirs)
        .all(|(m, dir)| far_r(m) || delta.dot(dir) < d * (cos_reach - MARGIN))
}

/// A monotone test (see [`crate::slam::maps::bound`]) that a group of landmarks
/// with bound `b` may hold one within Mahalanobis² `k / (1 + MARGIN)` of
/// some measurement of range at most `z_max` seen from `xy`: `false` means
/// that none can, by the range residual alone.
///
/// For a landmark at distance `d` from the pose, `ν_r = z_r − d` and
/// `S_rr = uᵀ(Pf + Pv_xy)u + R_rr ≤ tr Pf + tr Pv_xy + R_rr` (all three
/// symmetric positive semi-definite, `tr ≥` the largest eigenvalue), and
/// `νᵀ S⁻¹ ν ≥ ν_r² / S_rr` (see `surely_beyond`). Every landmark of the
/// group has `d ≥ D`, the distance from `xy` to the box, and
/// `S_rr ≤ s = spread + tr Pv_xy + R_rr` with `spread` the group's largest
/// `tr Pf`; so when `D > (z_max + √(k s)) (1 + MARGIN)` every measurement
/// has `d − z_r > √(k s) (1 + MARGIN)` and a Mahalanobis² above
/// `k (1 + MARGIN)²`. `extra = tr Pv_xy + R_rr`. The test keeps a group
/// whenever a number is not finite (`NaN` compares false).
fn may_reach(b: &Bound, xy: &Vector2<f64>, z_max: f64, k: f64, extra: f64) -> bool {
    let reach = (z_max + (k * (b.spread + extra)).sqrt()) * (1.0 + MARGIN);
    b.distance2(xy).partial_cmp(&(reach * reach)) != Some(Ordering::Greater)
}

/// The group test of [`associate_nearest`] for the threshold `k` (margin
/// included): [`may_reach`] when its premises hold — `use_bound` (positive
/// (semi-)definite `Pv`, positive definite `R`), both exactly symmetric,
/// finite ranges — and otherwise a test that keeps everything.
fn reach_test(
    z: &[Measurement],
    xv: &Pose,
    pv: &Matrix3<f64>,
    r: &Matrix2<f64>,
    k: f64,
    use_bound: bool,
) -> impl Fn(&Bound) -> bool {
    let z_max = z.iter().map(|m| m.range).fold(f64::NEG_INFINITY, f64::max);
    let premises = use_bound
        && *pv == pv.transpose()
        && r[(0, 1)] == r[(1, 0)]
        && z.iter().all(|m| m.range.is_finite());
    let xy = Vector2::new(xv.x, xv.y);
    let extra = pv[(0, 0)] + pv[(1, 1)] + r[(0, 0)];
    move |b: &Bound| !premises || may_reach(b, &xy, z_max, k, extra)
}

/// Unknown association of the measurements `z` with `map` from the pose
/// Gaussian `(xv, pv)` (see the module doc). `gate` and `new_landmark` are
/// Mahalanobis² thresholds.
///
/// A landmark whose Mahalanobis² to every measurement provably exceeds both
/// thresholds (bounds on the range and bearing residuals, see
/// `surely_beyond`) is skipped without predicting its observation: it could
/// neither be a candidate nor change whether a measurement is farther than
/// `new_landmark` from every landmark, so the result is the same as
/// evaluating every pair. Whole groups of landmarks are skipped the same way
/// when their [`Bound`] puts all of them out of reach (`may_reach`, through
/// [`LandmarkStore::for_each_within`]): with a
/// [`TreeStore`](crate::slam::maps::store::TreeStore) only the landmarks near the
/// vehicle are looked at.
#[allow(clippy::too_many_arguments)]
pub fn associate_nearest<S: LandmarkStore>(
    z: &[Measurement],
    map: &S,
    xv: &Pose,
    pv: &Matrix3<f64>,
    r: &Matrix2<f64>,
    gate: f64,
    new_landmark: f64,
    out: &mut Associated,
) {
    out.clear();
    out.candidates.clear();
    out.nearest.clear();
    out.nearest.resize(z.len(), f64::INFINITY);
    let (cands, nearest) = (&mut out.candidates, &mut out.nearest);
    let k = gate.max(new_landmark) * (1.0 + MARGIN);
    // The bound needs positive definite covariances: checked once for the
    // pose and the sensor, per landmark for the features.
    let use_bound = (*pv == Matrix3::zeros() || pv.cholesky().is_some()) && pd2(r);
    out.directions.clear();
    out.directions.extend(z.iter().map(|m| {
        let (s, c) = (xv.z + m.bearing).sin_cos();
        Vector2::new(c, s)
    }));
    let dirs = &out.directions;
    let keep = reach_test(z, xv, pv, r, k, use_bound);
    map.for_each_within(keep, |key, lm| {
        if use_bound && surely_beyond(z, dirs, lm, xv, pv, r, k) {
            return;
        }
        let Some((zhat, s_inv)) = predict(lm, xv, pv, r) else {
            return;
        };
        for (j, m) in z.iter().enumerate() {
            if let Some(d2) = distance2(m, &zhat, &s_inv) {
                nearest[j] = nearest[j].min(d2);
                if d2 < gate {
                    cands.push((d2, j, key));
                }
            }
        }
    });
    // Closest pairs first; ties broken by (measurement, key) so the result
    // does not depend on anything but the data.
    cands.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let used_z = &mut out.used;
    used_z.clear();
    used_z.resize(z.len(), false);
    for &(_, j, key) in cands.iter() {
        if used_z[j] || out.matched.iter().any(|&(_, k)| k == key) {
            continue;
        }
        used_z[j] = true;
        out.matched.push((j, key));
    }
    out.matched.sort_unstable();
    for j in 0..z.len() {
        if !used_z[j] && nearest[j] > new_landmark {
            out.new.push(j);
        }
    }
}

/// Whether landmark `lm` is predicted visible from `pose` by a sensor of
/// range `range` (inside 90 % of the range, bearing within ±80°).
pub fn predicted_visible(pose: &Pose, lm: &Landmark, range: f64) -> bool {
    let (dx, dy) = (lm.mean.x - pose.x, lm.mean.y - pose.y);
    let limit = VISIBLE_RANGE_FRACTION * range;
    // Clearly out of range: skip the hypot/atan2 (margin for rounding).
    if dx * dx + dy * dy > limit * limit * (1.0 + 1e-9) {
        return false;
    }
    let z = observe(pose, &lm.mean);
    z[0] < limit && z[1].abs() < VISIBLE_BEARING
}

/// A monotone test (see [`crate::slam::maps::bound`]) that a group of landmarks
/// with bound `b` may hold one that [`Particle::prune`](crate::slam::estimators::fastslam::particle::Particle::prune)
/// changes at epoch `epoch`: a tentative one (created `prune_after` epochs
/// ago or more, seen fewer than `min_observations` times), or, when
/// `max_misses > 0`, one that may be [`predicted_visible`] from `pose`
/// (within 90 % of `range`, with a margin for rounding). `false` means none
/// is either.
pub fn may_need_pruning(
    b: &Bound,
    pose: &Pose,
    range: f64,
    epoch: u32,
    min_observations: u32,
    prune_after: u32,
    max_misses: u32,
) -> bool {
    let tentative = epoch.saturating_sub(b.born) >= prune_after && b.seen < min_observations;
    let limit = VISIBLE_RANGE_FRACTION * range * (1.0 + MARGIN);
    let near = || {
        let d2 = b.distance2(&Vector2::new(pose.x, pose.y));
        d2.partial_cmp(&(limit * limit)) != Some(Ordering::Greater)
    };
    tentative || (max_misses > 0 && near())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;
    use crate::slam::maps::store::TreeStore;
    use rand::RngExt;

    fn measurement(range: f64, bearing: f64) -> Measurement {
        Measurement {
            range,
            bearing,
            id: None,
        }
    }

    /// A random symmetric positive definite 2×2 matrix with eigenvalues in
    /// `[lo, hi]`.
    fn spd2(rng: &mut crate::rng::Rng, lo: f64, hi: f64) -> Matrix2<f64> {
        let (a, b) = (rng.random_range(lo..hi), rng.random_range(lo..hi));
        let t: f64 = rng.random_range(0.0..std::f64::consts::PI);
        let q = nalgebra::Rotation2::new(t).into_inner();
        q * Matrix2::new(a, 0.0, 0.0, b) * q.transpose()
    }

    /// `Association::unknown()` and an empty `[unknown]` table both take the
    /// documented defaults.
    #[test]
    fn unknown_takes_the_documented_defaults() {
        let want = Association::Unknown {
            gate: 9.21,
            new_landmark: 50.0,
            min_observations: 2,
            prune_after: 10,
            max_misses: 8,
            sensor_range: None,
        };
        assert_eq!(Association::unknown(), want);
        let parsed: Association = toml::from_str("[unknown]").unwrap();
        assert_eq!(parsed, want);
    }

    /// The counts' arithmetic on numbers that tell every field apart: a scan
    /// adds its five numbers (rejected = offered − matched − new, never
    /// below 0), `plus` adds field by field, `per_particle` divides each.
    #[test]
    fn counts_add_field_by_field() {
        let mut a = AssociationCounts::default();
        a.add_scan(10, 4, 3, 2);
        a.add_scan(7, 5, 1, 6);
        a.add_scan(2, 2, 1, 0);
        let want = AssociationCounts {
            measurements: 19.0,
            matched: 11.0,
            new: 5.0,
            rejected: 4.0,
            pruned: 8.0,
        };
        assert_eq!(a, want);
        let b = AssociationCounts {
            measurements: 0.5,
            matched: 0.25,
            new: 2.0,
            rejected: 3.0,
            pruned: 16.0,
        };
        let sum = AssociationCounts {
            measurements: 19.5,
            matched: 11.25,
            new: 7.0,
            rejected: 7.0,
            pruned: 24.0,
        };
        assert_eq!(a.plus(&b), sum);
        assert_eq!(b.plus(&a), sum);
        let quarter = AssociationCounts {
            measurements: 4.875,
            matched: 2.8125,
            new: 1.75,
            rejected: 1.75,
            pruned: 6.0,
        };
        assert_eq!(sum.per_particle(4), quarter);
        assert_eq!(sum.per_particle(0), sum, "no particles: divided by 1");
    }

    /// `distinct_keys` is false exactly when a landmark key repeats, wherever
    /// the two stand.
    #[test]
    fn distinct_keys_finds_a_repeated_key_anywhere() {
        let with = |keys: &[usize]| Associated {
            matched: keys.iter().copied().enumerate().collect(),
            ..Associated::default()
        };
        assert!(with(&[]).distinct_keys());
        assert!(with(&[4]).distinct_keys());
        assert!(with(&[4, 7, 1]).distinct_keys());
        assert!(!with(&[4, 4]).distinct_keys());
        assert!(!with(&[4, 7, 1, 7]).distinct_keys());
        assert!(!with(&[3, 7, 1, 3]).distinct_keys());
    }

    /// `pd2` against hand-made matrices on each side of each condition:
    /// zero or negative leading entry, zero or negative determinant, and
    /// off-diagonals that matter.
    #[test]
    fn pd2_is_positive_definiteness_by_the_leading_minors() {
        let m = |a: f64, b: f64, d: f64| Matrix2::new(a, b, b, d);
        for (x, want) in [
            (m(1.0, 0.0, 1.0), true),
            (m(2.0, 0.0, 1e-300), true),
            (m(1.0, 0.9, 1.0), true),
            (m(0.0, 0.0, 1.0), false),
            (m(-1.0, 0.0, -1.0), false),
            (m(1.0, 1.0, 1.0), false),
            (m(1.0, 2.0, 1.0), false),
            (m(1.0, 0.5, 0.1), false),
        ] {
            assert_eq!(pd2(&x), want, "{x:?}");
        }
    }

    /// Each bound of `validate`, on both sides, with the field named.
    #[test]
    fn validate_checks_each_field_at_its_bound() {
        let with = |gate: f64, new_landmark: f64, sensor_range: Option<f64>| {
            let Association::Unknown {
                min_observations,
                prune_after,
                max_misses,
                ..
            } = Association::unknown()
            else {
                unreachable!()
            };
            Association::Unknown {
                gate,
                new_landmark,
                min_observations,
                prune_after,
                max_misses,
                sensor_range,
            }
            .validate()
        };
        let field = |r: Result<()>| match r {
            Err(Error::InvalidConfig { field, .. }) => field,
            other => panic!("not a config error: {other:?}"),
        };
        assert!(Association::Known.validate().is_ok());
        assert!(with(1e-300, 1e-300, Some(1e-300)).is_ok());
        for gate in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(field(with(gate, 50.0, None)), "association.gate", "{gate}");
        }
        assert!(with(9.0, 9.0, None).is_ok(), "new_landmark may equal gate");
        for new in [9.0f64.next_down(), f64::NAN, f64::INFINITY] {
            assert_eq!(
                field(with(9.0, new, None)),
                "association.new_landmark",
                "{new}"
            );
        }
        for r in [0.0, -5.0, f64::NAN, f64::INFINITY] {
            assert_eq!(
                field(with(9.0, 50.0, Some(r))),
                "association.sensor_range",
                "{r}"
            );
        }
    }

    /// A random pose Gaussian, sensor noise (with a correlation between
    /// range and bearing, or without) and landmark near the pose.
    fn random_case(
        rng: &mut crate::rng::Rng,
        correlated: bool,
    ) -> (Pose, Matrix3<f64>, Matrix2<f64>, Landmark) {
        let xv = Pose::new(
            rng.random_range(-5.0..5.0),
            rng.random_range(-5.0..5.0),
            rng.random_range(-3.1..3.1),
        );
        let a = Matrix3::<f64>::from_fn(|_, _| rng.random_range(-0.2..0.2));
        let (sr, sb) = (rng.random_range(0.05..1.0), rng.random_range(0.005..0.05));
        let c = if correlated {
            rng.random_range(-0.9..0.9) * sr * sb
        } else {
            0.0
        };
        let lm = Landmark::new(
            Vector2::new(rng.random_range(-40.0..40.0), rng.random_range(-40.0..40.0)),
            spd2(rng, 1e-4, 4.0),
            0,
        );
        (
            xv,
            a * a.transpose(),
            Matrix2::new(sr * sr, c, c, sb * sb),
            lm,
        )
    }

    /// The pre-test never skips a landmark that some measurement could
    /// reach: whenever `surely_beyond` says so, every exact Mahalanobis² is
    /// above the threshold. Measurements are drawn near the landmark as well
    /// as anywhere, so both outcomes occur often.
    #[test]
    fn surely_beyond_is_a_lower_bound() {
        let mut rng = stream(11, &[0]);
        let (mut skipped, mut kept) = (0, 0);
        for _ in 0..20_000 {
            let (xv, pv, r, lm) = random_case(&mut rng, true);
            let zl = observe(&xv, &lm.mean);
            let count = rng.random_range(1..=3);
            let z: Vec<_> = (0..count)
                .map(|_| {
                    // Near the landmark on a random scale: from well inside
                    // the gate to far outside it.
                    let s: f64 = 10f64.powf(rng.random_range(-1.0..2.0));
                    measurement(
                        (zl[0] + s * rng.random_range(-1.0..1.0)).abs(),
                        zl[1] + s * rng.random_range(-0.1..0.1),
                    )
                })
                .collect();
            let dirs: Vec<_> = z
                .iter()
                .map(|m| Vector2::new((xv.z + m.bearing).cos(), (xv.z + m.bearing).sin()))
                .collect();
            let threshold = rng.random_range(1.0..60.0);
            if surely_beyond(&z, &dirs, &lm, &xv, &pv, &r, threshold * (1.0 + MARGIN)) {
                skipped += 1;
                for m in &z {
                    let d2 = mahalanobis2(m, &lm, &xv, &pv, &r).unwrap();
                    assert!(d2 > threshold, "skipped at d2 = {d2} <= {threshold}");
                }
            } else {
                kept += 1;
            }
        }
        assert!(
            skipped > 2_000 && kept > 2_000,
            "{skipped} skipped, {kept} kept"
        );
    }

    /// The pre-test is also tight where it can be: whenever, for every
    /// measurement, the range part `ν_r² / S_rr` or (for a bearing error
    /// under 2 rad) the bearing part `ν_b² / S_bb` of the exact `S` exceeds
    /// twice the threshold, `surely_beyond` skips the landmark (for
    /// `|x| < 2`, `1 − cos x ≥ x² / 2 · (1 − x² / 12) > x² / 6`, so its cosine
    /// test holds once `ν_b² ≥ 2 k S_bb`). Half of the measurements are at
    /// about the landmark's range, so the bearing part is what decides. A
    /// landmark whose covariance is not positive definite is never skipped:
    /// the bounds assume it is. And a case at a tight bearing, sound.
    #[test]
    fn surely_beyond_skips_what_its_bounds_put_clearly_beyond() {
        let mut rng = stream(12, &[0]);
        let (mut clear, mut by_bearing) = (0, 0);
        for _ in 0..20_000 {
            let (xv, pv, r, lm) = random_case(&mut rng, false);
            let zl = observe(&xv, &lm.mean);
            let (hv, hf) = observe_jacobians(&xv, &lm.mean);
            let s = hf * lm.cov * hf.transpose() + hv * pv * hv.transpose() + r;
            let z: Vec<_> = (0..rng.random_range(1..=3))
                .map(|_| {
                    let b = zl[1] + rng.random_range(-1.5..1.5);
                    if rng.random_bool(0.5) {
                        measurement(zl[0] * (1.0 + rng.random_range(-1e-3..1e-3)), b)
                    } else {
                        measurement(zl[0] + rng.random_range(-10.0..10.0), b)
                    }
                })
                .filter(|m| m.range > 0.0)
                .collect();
            if z.is_empty() {
                continue;
            }
            let dirs: Vec<_> = z
                .iter()
                .map(|m| Vector2::new((xv.z + m.bearing).cos(), (xv.z + m.bearing).sin()))
                .collect();
            let k = rng.random_range(1.0..60.0) * (1.0 + MARGIN);
            let parts = |m: &Measurement| {
                let nu = innovation(&m.z(), &zl);
                let b = if nu[1].abs() < 2.0 {
                    nu[1] * nu[1] / s[(1, 1)]
                } else {
                    0.0
                };
                (nu[0] * nu[0] / s[(0, 0)], b)
            };
            if z.iter().all(|m| {
                let (r, b) = parts(m);
                r.max(b) > 2.0 * k
            }) {
                clear += 1;
                by_bearing += z.iter().all(|m| parts(m).0 <= k) as usize;
                assert!(
                    surely_beyond(&z, &dirs, &lm, &xv, &pv, &r, k),
                    "not skipped: {:?}",
                    z.iter().map(parts).collect::<Vec<_>>()
                );
            }
        }
        assert!(
            clear > 2_000 && by_bearing > 500,
            "{clear} clear, {by_bearing} by bearing"
        );

        // Sound at a tight bearing: S_bb ≈ 1e-6 rad², a measurement at the
        // landmark's range whose bearing error puts it at 0.9999 of the
        // threshold is not skipped (the margin on the cosine, 1e-6, is of
        // the order of 1 − cos of that error).
        let xv = Pose::new(0.0, 0.0, 0.0);
        let (pv, r) = (Matrix3::zeros(), Matrix2::new(0.01, 0.0, 0.0, 1e-6));
        let lm = Landmark::new(Vector2::new(40.0, 0.0), Matrix2::identity() * 1e-8, 0);
        let (hv, hf) = observe_jacobians(&xv, &lm.mean);
        let s = hf * lm.cov * hf.transpose() + hv * pv * hv.transpose() + r;
        let b = (9.0 * 0.9999 * s[(1, 1)]).sqrt();
        let z = [measurement(40.0, b)];
        let dirs = [Vector2::new(b.cos(), b.sin())];
        let d2 = mahalanobis2(&z[0], &lm, &xv, &pv, &r).unwrap();
        assert!(d2 < 9.0, "{d2}");
        assert!(!surely_beyond(
            &z,
            &dirs,
            &lm,
            &xv,
            &pv,
            &r,
            9.0 * (1.0 + MARGIN)
        ));

        let r = Matrix2::new(0.01, 0.0, 0.0, 1e-4);
        let z = [measurement(5.0, 3.0)];
        let dirs = [Vector2::new(3f64.cos(), 3f64.sin())];
        for cov in [-Matrix2::identity(), Matrix2::new(1.0, 2.0, 2.0, 1.0)] {
            let lm = Landmark::new(Vector2::new(5.0, 0.0), cov, 0);
            assert!(!surely_beyond(&z, &dirs, &lm, &xv, &pv, &r, 9.0), "{cov:?}");
        }
    }

    /// The group test never drops a landmark in reach: on random maps
    /// (landmarks laid along a vehicle's random path in key order, as a
    /// filter creates them, some with wide covariances) seen from random poses with random
    /// pose and sensor covariances, every landmark whose Mahalanobis² to some
    /// measurement is at most the threshold is visited by
    /// `for_each_within` with the test `associate_nearest` uses — and the
    /// test does skip most of each map.
    #[test]
    fn group_test_keeps_every_landmark_in_reach() {
        let mut rng = stream(13, &[0]);
        let (mut visited, mut total, mut in_reach) = (0usize, 0usize, 0usize);
        for _ in 0..60 {
            let mut map = TreeStore::default();
            let (mut at, mut heading) = (Vector2::<f64>::zeros(), 0.0f64);
            for key in 0..700 {
                heading += rng.random_range(-0.3..0.3);
                at += Vector2::new(heading.cos(), heading.sin()) * 3.0;
                let wide = rng.random_range(0..20) == 0;
                // Exactly symmetric, as the filter keeps them (else the
                // bound knows nothing of the landmark's reach).
                let cov = spd2(&mut rng, 1e-4, if wide { 60.0 } else { 2.0 });
                let cov = (cov + cov.transpose()) * 0.5;
                let mean =
                    at + Vector2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
                map.insert(key, Landmark::new(mean, cov, 0));
            }
            let mut keys = Vec::new();
            map.for_each(|k, _| keys.push(k));
            let centre = map.get(keys[rng.random_range(0..keys.len())]).unwrap().mean;
            let xv = Pose::new(
                centre.x + rng.random_range(-20.0..20.0),
                centre.y + rng.random_range(-20.0..20.0),
                rng.random_range(-3.1..3.1),
            );
            let a = Matrix3::<f64>::from_fn(|_, _| rng.random_range(-0.5..0.5));
            let pv = if rng.random_range(0..4) == 0 {
                Matrix3::zeros()
            } else {
                let p = a * a.transpose();
                (p + p.transpose()) * 0.5
            };
            let (sr, sb) = (rng.random_range(0.05..1.5), rng.random_range(0.005..0.05));
            let c = rng.random_range(-0.9..0.9) * sr * sb;
            let r = Matrix2::new(sr * sr, c, c, sb * sb);
            let z: Vec<_> = (0..rng.random_range(1..=6))
                .map(|_| {
                    let lm = map.get(keys[rng.random_range(0..keys.len())]).unwrap().mean;
                    let zl = observe(&xv, &lm);
                    let s: f64 = 10f64.powf(rng.random_range(-1.0..1.5));
                    measurement(
                        (zl[0].min(45.0) + s * rng.random_range(-1.0..1.0)).abs(),
                        zl[1] + s * rng.random_range(-0.05..0.05),
                    )
                })
                .collect();
            let threshold = rng.random_range(1.0..60.0);
            let use_bound = (pv == Matrix3::zeros() || pv.cholesky().is_some()) && pd2(&r);
            assert!(use_bound);
            let keep = reach_test(&z, &xv, &pv, &r, threshold * (1.0 + MARGIN), use_bound);
            let mut seen = Vec::new();
            map.for_each_within(keep, |k, _| seen.push(k));
            visited += seen.len();
            total += map.len();
            map.for_each(|key, lm| {
                let reach = z
                    .iter()
                    .any(|m| mahalanobis2(m, lm, &xv, &pv, &r).is_none_or(|d2| d2 <= threshold));
                if reach {
                    in_reach += 1;
                    assert!(
                        seen.binary_search(&key).is_ok(),
                        "landmark {key} in reach, skipped"
                    );
                }
            });
        }
        assert!(in_reach > 100, "{in_reach} landmarks in reach");
        assert!(visited * 5 < total, "visited {visited} of {total}");
    }

    /// A tree holding landmark 0 at `at` alone in its leaf, and a second
    /// leaf far away, so that the first is an inner node's child with a
    /// bound of its own (a tree of one leaf is visited without a test).
    fn two_leaves(at: Vector2<f64>, cov: Matrix2<f64>) -> TreeStore {
        let mut map = TreeStore::default();
        map.insert(0, Landmark::new(at, cov, 0));
        let far = Landmark::new(Vector2::new(-1e3, -1e3), Matrix2::identity(), 0);
        map.insert(1 << 16, far);
        map
    }

    /// Whether a group holding only the landmark `(at, cov)` is visited by
    /// `for_each_within` with the group test for `z` from the origin at
    /// gate 9, and the landmark's Mahalanobis² to `z[0]`.
    fn group_kept(
        at: Vector2<f64>,
        cov: Matrix2<f64>,
        pv: &Matrix3<f64>,
        r: &Matrix2<f64>,
        z: &[Measurement],
        use_bound: bool,
    ) -> (bool, Option<f64>) {
        let map = two_leaves(at, cov);
        let xv = Pose::new(0.0, 0.0, 0.0);
        let d2 = mahalanobis2(&z[0], map.get(0).unwrap(), &xv, pv, r);
        let keep = reach_test(z, &xv, pv, r, 9.0 * (1.0 + MARGIN), use_bound);
        let mut seen = Vec::new();
        map.for_each_within(keep, |k, _| seen.push(k));
        (seen.contains(&0), d2)
    }

    /// The group test at the edge of its reach, where the random maps above
    /// seldom go. Kept: a landmark 10 m beyond the farthest measurement,
    /// within the gate through its own and the pose's covariance; and
    /// landmarks √90 (1 − 10⁻⁷) m beyond on the x axis, at 1 − 2·10⁻⁷ of the
    /// gate (the bound's rounding margin is on the safe side), and 11.2 m on
    /// the y axis, at Mahalanobis² 8.96 against a gate of 9, with every variance
    /// along the line of sight, where the bound `√(k (spread + tr Pv_xy +
    /// R_rr))` is exact. Dropped: a landmark 90 m out, unless a premise of
    /// the bound fails (the caller's, a covariance not exactly symmetric, a
    /// range not finite), when every group is kept.
    #[test]
    fn group_test_keeps_what_is_in_reach_at_the_edge() {
        let z = [measurement(10.0, 0.0)];
        let pv = Matrix3::from_diagonal(&nalgebra::Vector3::new(4.0, 4.0, 0.01));
        let r = Matrix2::new(0.01, 0.0, 0.0, 1e-4);
        let at = |x: f64, y: f64| Vector2::new(x, y);
        let (k, d2) = group_kept(at(20.0, 0.0), Matrix2::identity() * 9.0, &pv, &r, &z, true);
        assert!(k && (d2.unwrap() - 100.0 / 13.01).abs() < 1e-9, "{d2:?}");

        let r1 = Matrix2::new(1.0, 0.0, 0.0, 1e-4);
        let cov_x = Matrix2::new(9.0, 0.0, 0.0, 1e-9);
        let edge = 90f64.sqrt() * (1.0 - 1e-7);
        let (k, d2) = group_kept(
            at(10.0 + edge, 0.0),
            cov_x,
            &Matrix3::zeros(),
            &r1,
            &z,
            true,
        );
        assert!(
            k && (d2.unwrap() - edge * edge / 10.0).abs() < 1e-9,
            "{d2:?}"
        );
        // S_rr = 9 + 4 + 1, Pv_yy the part of the pose's that counts
        let pv_y = Matrix3::from_diagonal(&nalgebra::Vector3::new(0.0, 4.0, 0.0));
        let cov_y = Matrix2::new(1e-9, 0.0, 0.0, 9.0);
        let z_y = [measurement(10.0, FRAC_PI_2)];
        let (k, d2) = group_kept(at(0.0, 21.2), cov_y, &pv_y, &r1, &z_y, true);
        assert!(
            k && (d2.unwrap() - 11.2f64.powi(2) / 14.0).abs() < 1e-9,
            "{d2:?}"
        );

        let (far, cov) = (at(100.0, 0.0), Matrix2::identity());
        assert!(!group_kept(far, cov, &pv, &r, &z, true).0, "far: dropped");
        assert!(
            group_kept(far, cov, &pv, &r, &z, false).0,
            "no bound asked for"
        );
        let mut pv_asym = pv;
        pv_asym[(0, 2)] = 1e-3;
        assert!(
            group_kept(far, cov, &pv_asym, &r, &z, true).0,
            "Pv not symmetric"
        );
        let r_asym = Matrix2::new(0.01, 1e-5, 0.0, 1e-4);
        assert!(
            group_kept(far, cov, &pv, &r_asym, &z, true).0,
            "R not symmetric"
        );
        let z_nan = [measurement(10.0, 0.0), measurement(f64::NAN, 0.0)];
        assert!(
            group_kept(far, cov, &pv, &r, &z_nan, true).0,
            "a range not finite"
        );
    }

    /// `associate_nearest` at its edges, through a tree whose groups are
    /// tested: a measurement at 1 − 10⁻⁷ of the gate is matched (the
    /// pre-tests' rounding margin is on the safe side); one whose smallest
    /// Mahalanobis² equals `new_landmark` to the bit is ignored, not new, and
    /// one at the gate to the bit is not matched;
    /// and with a pose covariance that is not positive definite (a premise
    /// of the bounds) the bounds are not used, so a landmark they would put
    /// out of reach is still matched.
    #[test]
    fn associate_nearest_at_its_edges() {
        let map = |x: f64, cov: Matrix2<f64>| two_leaves(Vector2::new(x, 0.0), cov);
        let xv = Pose::new(0.0, 0.0, 0.0);
        let r = Matrix2::new(1.0, 0.0, 0.0, 1e-2);
        let mut out = Associated::default();
        // S_rr = 1 + 1: the range error at 1 − 1e-7 of the gate 9.21
        let m = map(20.0, Matrix2::identity());
        let dr = (2.0 * 9.21 * (1.0 - 1e-7f64)).sqrt();
        let z = [measurement(20.0 - dr, 0.0)];
        let pv0 = Matrix3::zeros();
        associate_nearest(&z, &m, &xv, &pv0, &r, 9.21, 50.0, &mut out);
        assert_eq!(out.matched, [(0, 0)]);
        // beyond the gate, at new_landmark exactly: ignored; just below: new
        let z = [measurement(14.0, 0.0)];
        let d2 = mahalanobis2(&z[0], m.get(0).unwrap(), &xv, &pv0, &r).unwrap();
        assert!(d2 > 9.21, "{d2}");
        associate_nearest(&z, &m, &xv, &pv0, &r, 9.21, d2, &mut out);
        assert!(out.matched.is_empty() && out.new.is_empty(), "{out:?}");
        associate_nearest(&z, &m, &xv, &pv0, &r, d2, 50.0, &mut out);
        assert!(out.matched.is_empty(), "at the gate: not matched");
        associate_nearest(&z, &m, &xv, &pv0, &r, d2.next_up(), 50.0, &mut out);
        assert_eq!(out.matched, [(0, 0)], "just inside the gate");
        associate_nearest(&z, &m, &xv, &pv0, &r, 9.21, d2.next_down(), &mut out);
        assert_eq!(out.new, [0]);
        // Pv = diag(−0.5, −0.5, 0): S_rr = 2 − 0.5 + 1 = 2.5, so a landmark
        // 4.5 m beyond the measurement is in the gate (8.1); the group bound
        // with tr Pv_xy = −1 would reach 10 + √(9.21 · 2) = 14.29 m only (both
        // thresholds at 9.21, which is what the bounds use).
        let pv = Matrix3::from_diagonal(&nalgebra::Vector3::new(-0.5, -0.5, 0.0));
        let m = map(14.5, Matrix2::new(2.0, 0.0, 0.0, 1e-9));
        let z = [measurement(10.0, 0.0)];
        let d2 = mahalanobis2(&z[0], m.get(0).unwrap(), &xv, &pv, &r).unwrap();
        assert!((d2 - 8.1).abs() < 1e-9, "{d2}");
        associate_nearest(&z, &m, &xv, &pv, &r, 9.21, 9.21, &mut out);
        assert_eq!(out.matched, [(0, 0)]);
    }

    /// `predicted_visible` is its definition, the predicted range below 90 %
    /// of the sensor's and the bearing within ±80°, whatever its pre-test
    /// skips: on random landmarks, half of them at the range limit (to a
    /// relative 10⁻⁹, the pre-test's margin) or at the bearing limit.
    #[test]
    fn predicted_visible_is_range_and_bearing_inside_their_limits() {
        let mut rng = stream(14, &[0]);
        let (range, limit) = (30.0, 27.0);
        let (mut seen, mut unseen) = (0, 0);
        for k in 0..40_000 {
            let pose = Pose::new(
                rng.random_range(-50.0..50.0),
                rng.random_range(-50.0..50.0),
                rng.random_range(-3.1..3.1),
            );
            let radius = match k % 4 {
                0 => limit * (1.0 + rng.random_range(-2e-9..2e-9)),
                _ => rng.random_range(0.0..40.0),
            };
            let bearing = match k % 4 {
                1 => VISIBLE_BEARING * (1.0 + rng.random_range(-1e-9..1e-9)),
                3 => -VISIBLE_BEARING * (1.0 + rng.random_range(-1e-9..1e-9)),
                _ => rng.random_range(-3.1..3.1),
            };
            let phi = pose.z + bearing;
            let at = Vector2::new(pose.x + radius * phi.cos(), pose.y + radius * phi.sin());
            let lm = Landmark::new(at, Matrix2::identity(), 0);
            let z = observe(&pose, &lm.mean);
            let want = z[0] < limit && z[1].abs() < VISIBLE_BEARING;
            assert_eq!(
                predicted_visible(&pose, &lm, range),
                want,
                "{pose:?} {at:?}"
            );
            if want { seen += 1 } else { unseen += 1 }
        }
        assert!(seen > 5_000 && unseen > 5_000, "{seen} seen, {unseen} not");
        // inside the pre-test's rounding margin, visible by its range; at
        // either limit exactly, not visible
        let pose = Pose::new(0.0, 0.0, 0.0);
        let lm = |x: f64| Landmark::new(Vector2::new(x, 0.0), Matrix2::identity(), 0);
        assert!(predicted_visible(&pose, &lm(limit * (1.0 - 2e-10)), range));
        assert!(
            !predicted_visible(&pose, &lm(limit), range),
            "range 27 of 27"
        );
        let turned = Pose::new(0.0, 0.0, -VISIBLE_BEARING);
        assert_eq!(observe(&turned, &lm(10.0).mean)[1], VISIBLE_BEARING);
        assert!(!predicted_visible(&turned, &lm(10.0), range), "at 80°");
        let inside = Pose::new(0.0, 0.0, (-VISIBLE_BEARING).next_up());
        assert!(
            predicted_visible(&inside, &lm(10.0), range),
            "just inside 80°"
        );
    }

    /// The pre-test does not change the association: the same result as
    /// evaluating every pair without it.
    #[test]
    fn associate_nearest_equals_every_pair() {
        let mut rng = stream(12, &[0]);
        for _ in 0..200 {
            let mut map = TreeStore::default();
            for key in 0..60 {
                let mean =
                    Vector2::new(rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0));
                map.insert(key, Landmark::new(mean, spd2(&mut rng, 0.01, 2.0), 0));
            }
            let xv = Pose::new(0.5, -1.0, rng.random_range(-3.1..3.1));
            let pv = Matrix3::from_diagonal(&nalgebra::Vector3::new(0.1, 0.2, 0.003));
            let r = Matrix2::from_diagonal(&Vector2::new(1.0, 0.0012));
            let z: Vec<_> = (0..8)
                .map(|k| {
                    let lm = map.get(k * 7).unwrap().mean;
                    let zl = observe(&xv, &lm);
                    measurement(zl[0] + rng.random_range(-2.0..2.0), zl[1] + 0.02)
                })
                .collect();
            let mut fast = Associated::default();
            associate_nearest(&z, &map, &xv, &pv, &r, 9.21, 50.0, &mut fast);
            // Every pair, as the definition in the module doc says.
            let mut pairs = Vec::new();
            let mut nearest = vec![f64::INFINITY; z.len()];
            map.for_each(|key, lm| {
                for (j, m) in z.iter().enumerate() {
                    let d2 = mahalanobis2(m, lm, &xv, &pv, &r).unwrap();
                    nearest[j] = nearest[j].min(d2);
                    if d2 < 9.21 {
                        pairs.push((d2, j, key));
                    }
                }
            });
            pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
            let (mut matched, mut used) = (Vec::new(), vec![false; z.len()]);
            for &(_, j, key) in &pairs {
                if !used[j] && !matched.iter().any(|&(_, k)| k == key) {
                    used[j] = true;
                    matched.push((j, key));
                }
            }
            matched.sort_unstable();
            let new: Vec<_> = (0..z.len())
                .filter(|&j| !used[j] && nearest[j] > 50.0)
                .collect();
            assert_eq!(fast.matched, matched);
            assert_eq!(fast.new, new);
        }
    }
}
