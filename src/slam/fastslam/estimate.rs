//! Estimates from the particle set: weighted mean pose (circular mean
//! heading) with the mixture covariance, pose spread, and the map.

use super::gauss::pose_delta;
use super::particle::Particle;
use crate::num::wrap_angle;
use crate::particles::ParticleSet;
use crate::slam::store::LandmarkStore;
use crate::slam::vehicle::Pose;
use nalgebra::{Matrix3, Vector2};

/// The filter's pose estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseEstimate {
    /// Weighted particle mean; heading by the weighted circular mean
    /// `atan2(Σ wᵢ sin φᵢ, Σ wᵢ cos φᵢ)`.
    pub mean: Pose,
    /// Mixture covariance `Σ wᵢ (Pvᵢ + δᵢ δᵢᵀ)`, `δᵢ = xᵢ − mean` (heading
    /// wrapped); `Pvᵢ` is FastSLAM 2.0's predicted pose covariance (0 right
    /// after an observation and always in FastSLAM 1.0).
    pub cov: Matrix3<f64>,
}

/// The weighted mean pose of `particles` with normalised weights `w`: the
/// mean of [`pose_estimate`] without the covariance (what a path needs at
/// every event).
pub fn pose_mean<S: LandmarkStore>(particles: &[Particle<S>], w: &[f64]) -> Pose {
    let phi0 = particles.first().map_or(0.0, |p| p.pose.z);
    let (mut sx, mut sy, mut ss, mut sc) = (0.0, 0.0, 0.0, 0.0);
    for (p, &w) in particles.iter().zip(w) {
        sx += w * p.pose.x;
        sy += w * p.pose.y;
        let (s, c) = sin_cos_small(wrap_angle(p.pose.z - phi0));
        ss += w * s;
        sc += w * c;
    }
    Pose::new(sx, sy, wrap_angle(phi0 + ss.atan2(sc)))
}

/// The weighted mean pose and mixture covariance of `particles` with
/// normalised weights `w`.
///
/// The circular mean is taken relative to the first particle's heading
/// `φ₀`: `φ̄ = φ₀ + atan2(Σ wᵢ sin δᵢ, Σ wᵢ cos δᵢ)`, `δᵢ = φᵢ − φ₀` wrapped
/// (the same quantity, rotation invariant), so that the usual small `δᵢ`
/// can use [`sin_cos_small`].
pub fn pose_estimate<S: LandmarkStore>(particles: &[Particle<S>], w: &[f64]) -> PoseEstimate {
    let mean = pose_mean(particles, w);
    let mut cov = Matrix3::zeros();
    for (p, &w) in particles.iter().zip(w) {
        let d = pose_delta(&p.pose, &mean);
        cov += (p.pv + d * d.transpose()) * w;
    }
    PoseEstimate {
        mean,
        cov: (cov + cov.transpose()) * 0.5,
    }
}

/// `(sin x, cos x)`; for `|x| < 0.05` by Taylor polynomials to degree
/// 9/10, whose truncation error (< 1e-17) is below double rounding.
#[inline]
pub fn sin_cos_small(x: f64) -> (f64, f64) {
    if x.abs() >= 0.05 {
        return x.sin_cos();
    }
    let x2 = x * x;
    let s = x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0))));
    let c = 1.0
        - x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0 * (1.0 - x2 / 56.0 * (1.0 - x2 / 90.0))));
    (s, c)
}

/// `sqrt(trace)` of the weighted covariance of the particle positions
/// (`[x, y]` only, without `Pv`): how spread the particle cloud is, normalised weights `w`.
pub fn pose_spread<S: LandmarkStore>(particles: &[Particle<S>], w: &[f64]) -> f64 {
    let (mx, my) = particles.iter().zip(w).fold((0.0, 0.0), |(x, y), (p, w)| {
        (x + w * p.pose.x, y + w * p.pose.y)
    });
    particles
        .iter()
        .zip(w)
        .map(|(p, w)| w * ((p.pose.x - mx).powi(2) + (p.pose.y - my).powi(2)))
        .sum::<f64>()
        .max(0.0)
        .sqrt()
}

/// Per landmark key, the weighted mean of its mean over the particles that
/// hold it (weights renormalised over those particles).
pub fn weighted_map<S: LandmarkStore>(
    set: &ParticleSet<Particle<S>>,
) -> Vec<(usize, Vector2<f64>)> {
    let w = set.normalized_weights();
    let mut acc: Vec<(Vector2<f64>, f64, bool)> = Vec::new();
    for (p, &w) in set.states().iter().zip(&w) {
        p.map.for_each(|k, lm| {
            if k >= acc.len() {
                acc.resize(k + 1, (Vector2::zeros(), 0.0, false));
            }
            acc[k].0 += lm.mean * w;
            acc[k].1 += w;
            acc[k].2 = true;
        });
    }
    acc.into_iter()
        .enumerate()
        .filter(|(_, a)| a.2)
        .map(|(k, (s, sw, _))| {
            (
                k,
                if sw > 0.0 {
                    s / sw
                } else {
                    Vector2::repeat(f64::NAN)
                },
            )
        })
        .collect()
}

/// The map of the highest-weight particle (lowest index on ties).
pub fn best_particle_map<S: LandmarkStore>(
    set: &ParticleSet<Particle<S>>,
) -> Vec<(usize, Vector2<f64>)> {
    let lw = set.log_weights();
    let best = (0..lw.len()).fold(0, |b, i| if lw[i] > lw[b] { i } else { b });
    let mut out = Vec::with_capacity(set.states()[best].map.len());
    set.states()[best]
        .map
        .for_each(|k, lm| out.push((k, lm.mean)));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slam::store::TreeStore;

    #[test]
    fn small_angle_sin_cos_is_exact_to_rounding() {
        for k in -1000..=1000 {
            let x = k as f64 * 0.0000499;
            let (s, c) = sin_cos_small(x);
            assert!(
                (s - x.sin()).abs() <= 2.0 * f64::EPSILON * x.abs().max(1e-300),
                "{x}"
            );
            assert!((c - x.cos()).abs() <= 2.0 * f64::EPSILON, "{x}");
        }
    }

    #[test]
    fn circular_mean_across_the_cut() {
        let mut a = Particle::<TreeStore>::new(Pose::new(0.0, 0.0, 3.1));
        let mut b = a.clone();
        b.pose.z = -3.1;
        a.pose.x = 2.0;
        let e = pose_estimate(&[a, b], &[0.5, 0.5]);
        assert!((e.mean.z.abs() - std::f64::consts::PI).abs() < 1e-12);
        assert!((e.mean.x - 1.0).abs() < 1e-15);
        // heading variance from the wrapped deviations (±(π − 3.1))
        assert!((e.cov[(2, 2)] - (std::f64::consts::PI - 3.1).powi(2)).abs() < 1e-12);
        assert!((e.cov[(0, 0)] - 1.0).abs() < 1e-12);
    }
}
