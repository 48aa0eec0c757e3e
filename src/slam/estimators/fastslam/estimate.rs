//! Estimates from the particle set: weighted mean pose (circular mean
//! heading) with the mixture covariance, pose spread, and the map.

use super::gauss::pose_delta;
use super::particle::Particle;
use crate::num::wrap_angle;
use crate::particles::ParticleSet;
use crate::slam::maps::store::LandmarkStore;
use crate::slam::simulation::vehicle::Pose;
use nalgebra::{Matrix3, Vector2, Vector3};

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

/// Particles per block of [`Moments`]: a constant, so that the estimates do
/// not depend on how the particles are split between threads.
pub const BLOCK: usize = 16;

/// The weighted mean pose of `particles` with normalised weights `w`: the
/// mean of [`pose_estimate`].
pub fn pose_mean<S: LandmarkStore>(particles: &[Particle<S>], w: &[f64]) -> Pose {
    pose_estimate(particles, w).mean
}

/// The weighted mean pose and mixture covariance of `particles` with
/// normalised weights `w`: the [`Moments`] of each block of [`BLOCK`]
/// particles, then [`Moments::combine`] in block order.
pub fn pose_estimate<S: LandmarkStore>(particles: &[Particle<S>], w: &[f64]) -> PoseEstimate {
    Moments::combine(
        particles
            .chunks(BLOCK)
            .zip(w.chunks(BLOCK))
            .map(|(ps, ws)| {
                let mut m = Moments::default();
                for (p, &w) in ps.iter().zip(ws) {
                    m.add(&p.pose, &p.pv, w);
                }
                m
            }),
    )
}

/// Weighted moments of a block of poses about the block's first pose `r`:
/// `W = Σ wᵢ`, `s = Σ wᵢ dᵢ`, `M = Σ wᵢ (Pvᵢ + dᵢ dᵢᵀ)` with
/// `dᵢ = xᵢ − r` (heading wrapped), and the circular sums
/// `Σ wᵢ sin dφᵢ`, `Σ wᵢ cos dφᵢ`. A block can be summed where its
/// particles are processed (a thread of its own); [`Moments::combine`] then
/// shifts the blocks to the first block's reference, so the result is the
/// same whichever thread summed which block.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[repr(align(64))] // no two blocks' moments share a cache line
pub struct Moments {
    r: Option<Pose>,
    w: f64,
    s: Vector3<f64>,
    m: Matrix3<f64>,
    sin: f64,
    cos: f64,
}

impl Moments {
    /// Adds the pose Gaussian `(x, Pv)` with weight `w` (the first pose
    /// added is the reference).
    #[inline]
    pub fn add(&mut self, x: &Pose, pv: &Matrix3<f64>, w: f64) {
        let r = *self.r.get_or_insert(*x);
        let d = pose_delta(x, &r);
        let (sin, cos) = sin_cos_small(d.z);
        self.w += w;
        self.s += d * w;
        self.m += (pv + d * d.transpose()) * w;
        self.sin += w * sin;
        self.cos += w * cos;
    }

    /// The estimate from the blocks' moments, in their order. With `r` the
    /// first block's reference and `cᵦ` block `b`'s reference relative to
    /// it, the heading is the circular mean
    /// `φ̄ = r_φ + atan2(Σᵦ (sᵦ cos cᵦ + cᵦ' sin cᵦ), Σᵦ (cᵦ' cos cᵦ − sᵦ sin cᵦ))`
    /// (`sᵦ, cᵦ'` the block's sine and cosine sums, rotated by `cᵦ`), the
    /// position the weighted mean, and the covariance
    /// `Σ wᵢ (Pvᵢ + δᵢ δᵢᵀ) / W` with `δᵢ = dᵢ + cᵦ − μ`, `μ = x̄ − r`,
    /// expanded in the sums. This is the mixture covariance about the mean
    /// whenever the headings lie within ±π/2 of `r_φ` (beyond, the heading
    /// deviations of some particles are taken the other way round the circle).
    pub fn combine(blocks: impl IntoIterator<Item = Moments>) -> PoseEstimate {
        let mut r = None;
        let (mut w, mut s, mut m) = (0.0, Vector3::zeros(), Matrix3::zeros());
        let (mut sin, mut cos) = (0.0, 0.0);
        for b in blocks {
            let Some(rb) = b.r else { continue };
            let c = pose_delta(&rb, r.get_or_insert(rb));
            let (sc, cc) = c.z.sin_cos();
            w += b.w;
            s += b.s + c * b.w;
            m += b.m + b.s * c.transpose() + c * b.s.transpose() + c * c.transpose() * b.w;
            sin += b.sin * cc + b.cos * sc;
            cos += b.cos * cc - b.sin * sc;
        }
        let Some(r) = r else {
            return PoseEstimate {
                mean: Pose::zeros(),
                cov: Matrix3::zeros(),
            };
        };
        let mu = Vector3::new(s.x / w, s.y / w, sin.atan2(cos));
        let mean = Pose::new(r.x + mu.x, r.y + mu.y, wrap_angle(r.z + mu.z));
        // Σ w (D − μ)(D − μ)ᵀ = M − s μᵀ − μ sᵀ + W μ μᵀ, D = d + c.
        let cov = (m - s * mu.transpose() - mu * s.transpose() + mu * mu.transpose() * w) / w;
        PoseEstimate {
            mean,
            cov: (cov + cov.transpose()) * 0.5,
        }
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

/// Per landmark key, the mean of its mean over the particles that hold it,
/// weighted by `w` (one per particle, renormalised over those particles).
pub fn weighted_map<S: LandmarkStore>(
    set: &ParticleSet<Particle<S>>,
    w: &[f64],
) -> Vec<(usize, Vector2<f64>)> {
    let mut acc: Vec<(Vector2<f64>, f64, bool)> = Vec::new();
    for (p, &w) in set.states().iter().zip(w) {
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
    use crate::slam::maps::store::TreeStore;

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

    /// The mixture estimate by its definition, in one block and two passes.
    fn two_pass(ps: &[Particle<TreeStore>], w: &[f64]) -> PoseEstimate {
        let (s, c) = ps.iter().zip(w).fold((0.0, 0.0), |(s, c), (p, w)| {
            (s + w * p.pose.z.sin(), c + w * p.pose.z.cos())
        });
        let x = ps.iter().zip(w).map(|(p, w)| w * p.pose.x).sum::<f64>();
        let y = ps.iter().zip(w).map(|(p, w)| w * p.pose.y).sum::<f64>();
        let mean = Pose::new(x, y, s.atan2(c));
        let cov = ps.iter().zip(w).fold(Matrix3::zeros(), |a, (p, &w)| {
            let d = pose_delta(&p.pose, &mean);
            a + (p.pv + d * d.transpose()) * w
        });
        PoseEstimate { mean, cov }
    }

    #[test]
    fn blocked_moments_equal_the_two_pass_estimate() {
        use crate::rng::stream;
        use rand::RngExt;
        // 100 particles (7 blocks) around headings across the ±π cut and
        // around 0, spread from centimetres to metres.
        for (case, (heading, spread)) in [(3.1, 0.01), (-3.0, 0.3), (0.2, 2.0), (3.13, 1.0)]
            .into_iter()
            .enumerate()
        {
            let mut rng = stream(11, &[case as u64]);
            let mut ps = Vec::new();
            let mut w = Vec::new();
            for _ in 0..100 {
                let mut p = Particle::<TreeStore>::new(Pose::new(
                    150.0 + spread * rng.random_range(-1.0..1.0),
                    -80.0 + spread * rng.random_range(-1.0..1.0),
                    wrap_angle(heading + 0.5 * spread * rng.random_range(-1.0..1.0)),
                ));
                let a = spread * rng.random_range(0.0..1.0);
                p.pv = Matrix3::from_diagonal(&Vector3::new(a, 2.0 * a, 0.01 * a));
                ps.push(p);
                w.push(rng.random_range(0.1..1.0));
            }
            let total: f64 = w.iter().sum();
            w.iter_mut().for_each(|x| *x /= total);
            let (got, want) = (pose_estimate(&ps, &w), two_pass(&ps, &w));
            let d = pose_delta(&got.mean, &want.mean);
            assert!(d.norm() < 1e-12, "case {case}: mean off by {d}");
            let scale = want.cov.norm();
            assert!(
                (got.cov - want.cov).norm() < 1e-12 * scale,
                "case {case}: {} vs {}",
                got.cov,
                want.cov
            );
            assert_eq!(got.cov, got.cov.transpose());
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
