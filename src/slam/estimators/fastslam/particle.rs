//! A FastSLAM particle: a pose (with, for FastSLAM 2.0, the motion
//! covariance accumulated since the last observation) and its own map.

use super::feature::{
    Linearised, feature_log_likelihood, init_landmark, update_landmark, update_linearised,
};
use crate::slam::association::{may_need_pruning, predicted_visible};
use crate::slam::log::Measurement;
use crate::slam::maps::bound::Bound;
use crate::slam::maps::store::{Landmark, LandmarkStore};
use crate::slam::simulation::vehicle::Pose;
use nalgebra::{Matrix2, Matrix3};

/// One particle: a trajectory hypothesis (its current pose) and the map
/// conditioned on it.
#[derive(Debug, Clone)]
pub struct Particle<S> {
    /// The pose: FastSLAM 1.0 a sample; FastSLAM 2.0 between observations
    /// the mean of the predicted pose Gaussian, right after an observation a
    /// sample.
    pub pose: Pose,
    /// FastSLAM 2.0: the covariance of the pose Gaussian accumulated by
    /// prediction since the last observation (0 right after one). Always 0
    /// in FastSLAM 1.0.
    pub pv: Matrix3<f64>,
    /// The particle's map.
    pub map: S,
    /// Key for the next landmark created under unknown association.
    pub next_key: usize,
}

impl<S: LandmarkStore> Particle<S> {
    /// A particle at `pose` with an empty map and no pose uncertainty.
    pub fn new(pose: Pose) -> Self {
        Self {
            pose,
            pv: Matrix3::zeros(),
            map: S::default(),
            next_key: 0,
        }
    }

    /// `Σ log N(νₖ; 0, Sfₖ)` over the re-observed features `matched`
    /// (`(measurement, key)` pairs) at the particle's pose: FastSLAM 1.0's
    /// weight increment and FastSLAM 2.0's `p(z | x)`.
    pub fn log_likelihood(
        &self,
        z: &[Measurement],
        matched: &[(usize, usize)],
        r: &Matrix2<f64>,
    ) -> f64 {
        matched
            .iter()
            .map(|&(j, key)| match self.map.get(key) {
                Some(lm) => feature_log_likelihood(&self.pose, lm, &z[j].z(), r),
                None => f64::NAN,
            })
            .sum()
    }

    /// The landmarks of `matched` (`(measurement, key)` pairs) in order,
    /// copied into `out` (cleared first); false when a key is missing (then
    /// `out` holds those before it).
    pub fn matched_landmarks(&self, matched: &[(usize, usize)], out: &mut Vec<Landmark>) -> bool {
        out.clear();
        for &(_, key) in matched {
            match self.map.get(key) {
                Some(lm) => out.push(*lm),
                None => return false,
            }
        }
        true
    }

    /// EKF-updates every re-observed feature with the particle's (final)
    /// pose. `lin`, when given, holds the linearisations at exactly this pose
    /// and map (from [`super::feature::log_likelihood_keep`]), which are
    /// reused.
    pub fn update_features(
        &mut self,
        z: &[Measurement],
        matched: &[(usize, usize)],
        r: &Matrix2<f64>,
        lin: Option<&[Linearised]>,
    ) {
        let pose = self.pose;
        for (k, &(j, key)) in matched.iter().enumerate() {
            self.map.update(key, |lm| match lin {
                Some(l) => update_linearised(lm, &l[k], r),
                None => update_landmark(lm, &pose, &z[j].z(), r),
            });
        }
    }

    /// Initialises a landmark for each measurement in `new`, under key
    /// `key_of(j)` (the id under known association) or, when that is `None`,
    /// the next free key of this particle.
    pub fn add_features(
        &mut self,
        z: &[Measurement],
        new: &[usize],
        r: &Matrix2<f64>,
        epoch: u32,
        key_of: impl Fn(usize) -> Option<usize>,
    ) {
        for &j in new {
            let key = key_of(j).unwrap_or_else(|| {
                self.next_key += 1;
                self.next_key - 1
            });
            self.map
                .insert(key, init_landmark(&self.pose, &z[j].z(), r, epoch));
        }
    }

    /// Tentative-landmark pruning (unknown association): counts a miss for
    /// every landmark predicted visible (by a sensor of range `range`) but not
    /// in `matched` nor created at this epoch, then removes a landmark that
    /// has `max_misses` consecutive misses (0 disables) or that, `prune_after`
    /// epochs after its creation, was seen fewer than `min_observations`
    /// times. `keys` is scratch. Only the landmarks that change are written
    /// (copy-on-write stays cheap), and only the groups of landmarks that may
    /// hold one of either kind are looked at ([`may_need_pruning`]: the
    /// same landmarks are found as by looking at every one). Returns the
    /// number of landmarks removed.
    #[allow(clippy::too_many_arguments)]
    pub fn prune(
        &mut self,
        matched: &[(usize, usize)],
        epoch: u32,
        range: f64,
        min_observations: u32,
        prune_after: u32,
        max_misses: u32,
        keys: &mut Vec<(usize, bool)>,
    ) -> usize {
        keys.clear();
        let pose = self.pose;
        let keep = |b: &Bound| {
            may_need_pruning(
                b,
                &pose,
                range,
                epoch,
                min_observations,
                prune_after,
                max_misses,
            )
        };
        self.map.for_each_within(keep, |key, lm| {
            let tentative =
                epoch.saturating_sub(lm.born) >= prune_after && lm.seen < min_observations;
            let missed = max_misses > 0
                && lm.born != epoch
                && predicted_visible(&pose, lm, range)
                && !matched.iter().any(|&(_, k)| k == key);
            if tentative || missed {
                keys.push((key, tentative || (missed && lm.misses + 1 >= max_misses)));
            }
        });
        self.apply_pruning(keys)
    }

    /// Applies pruning decisions `(key, remove)`: the landmark removed, or
    /// given one more miss. Returns the number removed.
    pub(crate) fn apply_pruning(&mut self, keys: &[(usize, bool)]) -> usize {
        let mut removed = 0;
        for &(key, remove) in keys {
            if remove {
                self.map.remove(key);
                removed += 1;
            } else {
                self.map.update(key, |lm| lm.misses += 1);
            }
        }
        removed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;
    use crate::slam::maps::store::{FlatStore, Landmark, TreeStore};
    use nalgebra::Vector2;
    use rand::RngExt;

    fn landmarks<S: LandmarkStore>(p: &Particle<S>) -> Vec<(usize, Landmark)> {
        let mut v = Vec::new();
        p.map.for_each(|k, lm| v.push((k, *lm)));
        v
    }

    /// Pruning through the tree's bounds (`TreeStore`, which skips groups)
    /// leaves exactly the map that looking at every landmark
    /// (`FlatStore`) does, on random maps, poses and rules — and it does
    /// change the maps.
    #[test]
    fn pruning_with_bounds_equals_pruning_every_landmark() {
        let mut rng = stream(14, &[0]);
        let (mut removed, mut missed) = (0, 0);
        for _ in 0..200 {
            let pose = Pose::new(
                rng.random_range(-30.0..30.0),
                rng.random_range(-30.0..30.0),
                rng.random_range(-3.1..3.1),
            );
            let mut tree = Particle::<TreeStore>::new(pose);
            let mut flat = Particle::<FlatStore>::new(pose);
            let mut at = Vector2::<f64>::zeros();
            let n = rng.random_range(1..400usize);
            for key in 0..n {
                at += Vector2::new(rng.random_range(-4.0..4.0), rng.random_range(-4.0..4.0));
                let mut lm = Landmark::new(at, Matrix2::identity() * 0.1, rng.random_range(0..40));
                lm.seen = rng.random_range(1..4);
                lm.misses = rng.random_range(0..8);
                tree.map.insert(key, lm);
                flat.map.insert(key, lm);
            }
            let matched: Vec<(usize, usize)> = (0..rng.random_range(0..5))
                .map(|j| (j, rng.random_range(0..n)))
                .collect();
            let epoch = rng.random_range(0..45);
            let range = rng.random_range(5.0..60.0);
            let (min_obs, after, max_misses) = (
                rng.random_range(1..4),
                rng.random_range(0..15),
                rng.random_range(0..9),
            );
            let before = tree.map.len();
            let mut keys = Vec::new();
            let gone = tree.prune(
                &matched, epoch, range, min_obs, after, max_misses, &mut keys,
            );
            let gone_flat = flat.prune(
                &matched, epoch, range, min_obs, after, max_misses, &mut keys,
            );
            assert_eq!(gone, gone_flat);
            assert_eq!(
                gone,
                before - tree.map.len(),
                "the count is what left the map"
            );
            assert_eq!(landmarks(&tree), landmarks(&flat));
            assert!(tree.map.bounds_are_exact());
            removed += before - tree.map.len();
            missed += keys.iter().filter(|k| !k.1).count();
        }
        assert!(
            removed > 500 && missed > 500,
            "{removed} removed, {missed} missed"
        );
    }
}
