//! The optimiser's view of FastSLAM 2.0 at one observation epoch: a
//! [`GenomeProblem`] over the particles' poses.
//!
//! - genome `[x, y, φ]` (φ an angle: repaired into its box like `x` and `y`,
//!   relative to the box centre, and stored wrapped);
//! - objective (paper eq. 21, as `−log fitness`):
//!   `fᵢ(g) = ½ Σₖ νₖᵀ R⁻¹ νₖ` over the features particle `i` re-observed
//!   this epoch, with `νₖ = zₖ − h(g, μₖ)` against particle `i`'s own map
//!   (bearing wrapped); by [`FitnessCovariance`] `Sf⁻¹` instead of `R⁻¹`,
//!   and optionally minus the log prior (a MAP objective);
//! - bounds: the proposal mean ± k·σ (`k` = `SlamConfig::box_sigmas`,
//!   default 3), σ from the refined proposal covariance's diagonal, at least
//!   [`SIGMA_FLOOR`]; or, by [`SearchBox::Cloud`], the bounding box of all
//!   the particles' sampled poses;
//! - log prior: `log N(g; predicted mean, predicted Pv + PRIOR_FLOOR·I)` (for
//!   a posterior-preserving move such as DE-MC).
//!
//! What does not depend on the genome is gathered once per epoch: each
//! particle's re-observed features as `(zₖ, μₖ, Wₖ)` in one flat list, so an
//! evaluation reads contiguous memory instead of looking landmarks up in the
//! particle's map. `Wₖ` is the feature's 2×2 weight matrix (`R⁻¹`, or `Sfₖ⁻¹`
//! by [`FitnessCovariance`]).

use super::Work;
use super::gauss::PoseGaussian;
use super::particle::Particle;
use crate::num::lanes::{self, F64x4};
use crate::num::wrap_angle;
use crate::optim::GenomeProblem;
use crate::slam::log::Measurement;
use crate::slam::maps::store::LandmarkStore;
use crate::slam::readings::{FitnessCovariance, SearchBox};
use crate::slam::simulation::vehicle::Pose;
use nalgebra::{Matrix2, Matrix3, Vector2};

/// Smallest σ (m, m, rad) of the search box, so it is never empty.
pub const SIGMA_FLOOR: f64 = 1e-6;
/// Added to the predicted `Pv` diagonal in the log prior (m², rad²).
pub const PRIOR_FLOOR: f64 = 1e-9;

/// One re-observed feature of eq. 21 for one particle.
#[derive(Debug, Clone, Copy)]
struct Feature {
    /// The measurement `zₖ = (range, bearing)`.
    z: Vector2<f64>,
    /// The particle's landmark mean `μₖ`.
    mean: Vector2<f64>,
    /// The weight matrix `Wₖ` of `½ νₖᵀ Wₖ νₖ` (`R⁻¹` or `Sfₖ⁻¹`).
    w: Matrix2<f64>,
}

/// Particle poses as genomes, with the eq. 21 objective.
pub struct PoseProblem<'a, S> {
    particles: &'a [Particle<S>],
    works: &'a [Work],
    /// Particle `i`'s features are `features[first[i]..first[i + 1]]`.
    features: Vec<Feature>,
    first: Vec<usize>,
    /// A particle whose map lacks a matched landmark: objective `+inf`.
    missing: Vec<bool>,
    priors: Vec<Option<PoseGaussian>>,
    box_sigmas: f64,
    /// `(lower, upper)` shared by every particle ([`SearchBox::Cloud`]).
    cloud: Option<([f64; 3], [f64; 3])>,
    /// Per particle, `Σₖ ½ log det(2π Sfₖ)` (empty with `R`): with it the
    /// objective is exactly `−log Πₖ N(νₖ; 0, Sfₖ)`, so a weight set from
    /// it compares particles correctly.
    sf_norm: Vec<f64>,
    with_prior: bool,
}

impl<'a, S: LandmarkStore> PoseProblem<'a, S> {
    pub(crate) fn new(
        particles: &'a [Particle<S>],
        works: &'a [Work],
        z: &'a [Measurement],
        r_inv: &'a Matrix2<f64>,
        box_sigmas: f64,
        search_box: SearchBox,
        fitness: FitnessCovariance,
    ) -> Self {
        let priors = works
            .iter()
            .map(|w| {
                let (m, p) = w.out.gaussians.prior;
                PoseGaussian::new(m, &(p + Matrix3::identity() * PRIOR_FLOOR), PRIOR_FLOOR)
            })
            .collect();
        // With `Sf`, each feature's weight matrix is Sf⁻¹ at the sampled pose
        // with Pf before its update (the FastSLAM 2.0 weight's covariance,
        // kept by the proposal in `Proposed::lin`, in `matched` order).
        let use_sf = fitness != FitnessCovariance::R;
        let sf_norm = if use_sf {
            works
                .iter()
                .map(|w| {
                    w.out
                        .lin
                        .iter()
                        .map(|l| 0.5 * (std::f64::consts::TAU.powi(2) * l.sf.determinant()).ln())
                        .sum()
                })
                .collect()
        } else {
            Vec::new()
        };
        let total = works.iter().map(|w| w.assoc.matched.len()).sum();
        let mut features = Vec::with_capacity(total);
        let mut first = Vec::with_capacity(particles.len() + 1);
        let mut missing = vec![false; particles.len()];
        for (i, (p, w)) in particles.iter().zip(works).enumerate() {
            first.push(features.len());
            for (k, &(j, key)) in w.assoc.matched.iter().enumerate() {
                match p.map.get(key) {
                    Some(lm) => features.push(Feature {
                        z: z[j].z(),
                        mean: lm.mean,
                        w: if use_sf {
                            w.out
                                .lin
                                .get(k)
                                .and_then(|l| l.sf.try_inverse())
                                .unwrap_or(Matrix2::repeat(f64::NAN))
                        } else {
                            *r_inv
                        },
                    }),
                    None => missing[i] = true,
                }
            }
        }
        first.push(features.len());
        Self {
            particles,
            works,
            features,
            first,
            missing,
            priors,
            box_sigmas,
            cloud: (search_box == SearchBox::Cloud).then(|| cloud_box(particles)),
            sf_norm,
            with_prior: fitness == FitnessCovariance::SfPrior,
        }
    }

    /// The eq. 21 objective of pose `g` for particle `i` (with the
    /// configured [`FitnessCovariance`]): the four-lane evaluation with `g`
    /// in every lane, so that it equals what [`GenomeProblem::objectives`]
    /// gives for the same pose to the bit.
    #[inline]
    pub fn objective_at(&self, i: usize, g: &Pose) -> f64 {
        let s = F64x4::splat;
        self.objectives4(i, [s(g.x), s(g.y), s(g.z)])[0]
    }

    /// The eq. 21 objective of particle `i` at four poses (`x`, `y`, `φ`
    /// lane by lane): each feature's `½ νᵀ W ν` for all four at once,
    /// the range as `√(dx² + dy²)` and the bearing by [`lanes::atan2`]
    /// (so every lane's bits are the same whatever the vector width, see
    /// [`lanes`]).
    #[inline]
    fn objectives4(&self, i: usize, [x, y, phi]: [F64x4; 3]) -> [f64; 4] {
        if self.missing[i] {
            return [f64::INFINITY; 4];
        }
        let s = F64x4::splat;
        let mut f = s(self.sf_norm.get(i).copied().unwrap_or(0.0));
        for k in &self.features[self.first[i]..self.first[i + 1]] {
            let dx = s(k.mean.x) - x;
            let dy = s(k.mean.y) - y;
            let nu_r = s(k.z.x) - (dx * dx + dy * dy).sqrt();
            let nu_b = lanes::wrap_angle(s(k.z.y) - (lanes::atan2(dy, dx) - phi));
            let wr = s(k.w[(0, 0)]) * nu_r + s(k.w[(0, 1)]) * nu_b;
            let wb = s(k.w[(1, 0)]) * nu_r + s(k.w[(1, 1)]) * nu_b;
            f += s(0.5) * (wr * nu_r + wb * nu_b);
        }
        let mut f = f.to_array();
        if self.with_prior {
            let (x, y, phi) = (x.to_array(), y.to_array(), phi.to_array());
            for (l, f) in f.iter_mut().enumerate() {
                *f -= self.priors[i].as_ref().map_or(f64::NEG_INFINITY, |pr| {
                    pr.log_density(&Pose::new(x[l], y[l], phi[l]))
                });
            }
        }
        f.map(|v| if v.is_nan() { f64::INFINITY } else { v })
    }
}

/// The bounding box of the particles' poses, each side at least
/// `2 · SIGMA_FLOOR` wide; headings as offsets from the first particle's
/// (wrapped), so a cloud across ±π gets a narrow box, not the whole circle.
fn cloud_box<S>(particles: &[Particle<S>]) -> ([f64; 3], [f64; 3]) {
    let h0 = particles.first().map_or(0.0, |p| p.pose.z);
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in particles {
        let v = [p.pose.x, p.pose.y, h0 + wrap_angle(p.pose.z - h0)];
        for j in 0..3 {
            lo[j] = lo[j].min(v[j]);
            hi[j] = hi[j].max(v[j]);
        }
    }
    for j in 0..3 {
        let pad = (SIGMA_FLOOR - 0.5 * (hi[j] - lo[j])).max(0.0);
        lo[j] -= pad;
        hi[j] += pad;
    }
    (lo, hi)
}

impl<S: LandmarkStore> GenomeProblem for PoseProblem<'_, S> {
    fn dim(&self) -> usize {
        3
    }
    fn len(&self) -> usize {
        self.particles.len()
    }
    fn objective(&self, i: usize, g: &[f64]) -> f64 {
        self.objective_at(i, &Pose::new(g[0], g[1], g[2]))
    }
    /// Four genomes at a time in the lanes of `objectives4`; a
    /// last group of fewer than four fills its empty lanes with its first.
    fn objectives(&self, i: usize, genomes: &[f64], out: &mut [f64]) {
        for (g, o) in genomes.chunks(12).zip(out.chunks_mut(4)) {
            let lane = |j: usize| {
                F64x4::new(std::array::from_fn(|l| {
                    let r = if 3 * l < g.len() { l } else { 0 };
                    g[3 * r + j]
                }))
            };
            let f = self.objectives4(i, [lane(0), lane(1), lane(2)]);
            o.copy_from_slice(&f[..o.len()]);
        }
    }
    fn is_angle(&self, j: usize) -> bool {
        j == 2
    }
    fn bounds(&self, i: usize, lower: &mut [f64], upper: &mut [f64]) {
        if let Some((lo, hi)) = &self.cloud {
            lower.copy_from_slice(lo);
            upper.copy_from_slice(hi);
            return;
        }
        // A particle that re-observed nothing was drawn from its prediction.
        let (mean, cov) = self.works[i].out.gaussians.proposal;
        for j in 0..3 {
            let h = self.box_sigmas * cov[(j, j)].max(0.0).sqrt().max(SIGMA_FLOOR);
            lower[j] = mean[j] - h;
            upper[j] = mean[j] + h;
        }
    }
    fn log_prior(&self, i: usize, g: &[f64]) -> Option<f64> {
        self.priors[i]
            .as_ref()
            .map(|p| p.log_density(&Pose::new(g[0], g[1], g[2])))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slam::maps::store::FlatStore;
    use std::f64::consts::PI;

    #[test]
    fn the_cloud_box_bounds_every_pose_and_wraps_headings() {
        let poses = [
            Pose::new(1.0, -2.0, PI - 0.1),
            Pose::new(3.0, 0.5, -PI + 0.05),
            Pose::new(2.0, -1.0, PI - 0.2),
        ];
        let set: Vec<Particle<FlatStore>> = poses.iter().map(|p| Particle::new(*p)).collect();
        let (lo, hi) = cloud_box(&set);
        assert_eq!((lo[0], hi[0], lo[1], hi[1]), (1.0, 3.0, -2.0, 0.5));
        // headings: from π − 0.2 to π + 0.05 (not the whole circle)
        assert!((lo[2] - (PI - 0.2)).abs() < 1e-12, "{}", lo[2]);
        assert!((hi[2] - (PI + 0.05)).abs() < 1e-12, "{}", hi[2]);
        // one particle: a box of width 2·SIGMA_FLOOR around it
        let (lo, hi) = cloud_box(&set[..1]);
        for j in 0..3 {
            assert!((hi[j] - lo[j] - 2.0 * SIGMA_FLOOR).abs() < 1e-15);
        }
    }

    /// Two particles with features (one with none, one marked missing):
    /// the lane objective against eq. 21 written with the scalar sensor
    /// model (`observe`, `innovation`, `hypot`, libm's `atan2`), and one
    /// genome alone against the same genome among others, to the bit.
    #[test]
    fn the_lane_objective_is_eq_21_and_agrees_with_itself() {
        use crate::rng::stream;
        use crate::slam::simulation::sensor::{innovation, observe};
        use rand::RngExt;
        let mut rng = stream(5, &[1]);
        let set: Vec<Particle<FlatStore>> = (0..4)
            .map(|_| Particle::new(Pose::new(0.0, 0.0, 0.0)))
            .collect();
        let mut features = vec![];
        let mut first = vec![0];
        for i in 0..4 {
            for _ in 0..[6, 0, 3, 2][i] {
                let a = Matrix2::new(
                    rng.random_range(0.5..2.0),
                    rng.random_range(-0.3..0.3),
                    0.0,
                    rng.random_range(0.5..2.0),
                );
                features.push(Feature {
                    z: Vector2::new(rng.random_range(1.0..20.0), rng.random_range(-PI..PI)),
                    mean: Vector2::new(
                        rng.random_range(-15.0..15.0),
                        rng.random_range(-15.0..15.0),
                    ),
                    w: a * a.transpose(),
                });
            }
            first.push(features.len());
        }
        let problem = PoseProblem {
            particles: &set,
            works: &[],
            features,
            first,
            missing: vec![false, false, false, true],
            priors: vec![None; 4],
            box_sigmas: 3.0,
            cloud: None,
            sf_norm: vec![0.25, 0.0, -1.0, 0.0],
            with_prior: false,
        };
        let eq21 = |i: usize, g: &Pose| {
            let mut f = problem.sf_norm[i];
            for k in &problem.features[problem.first[i]..problem.first[i + 1]] {
                let nu = innovation(&k.z, &observe(g, &k.mean));
                f += 0.5 * (k.w * nu).dot(&nu);
            }
            f
        };
        for n in 1..=9 {
            let genomes: Vec<f64> = (0..3 * n)
                .map(|j| {
                    if j % 3 == 2 {
                        rng.random_range(-PI..PI)
                    } else {
                        rng.random_range(-12.0..12.0)
                    }
                })
                .collect();
            for i in 0..4 {
                let mut out = vec![f64::NAN; n];
                problem.objectives(i, &genomes, &mut out);
                for (g, o) in genomes.chunks(3).zip(&out) {
                    let pose = Pose::new(g[0], g[1], g[2]);
                    let alone = problem.objective(i, g);
                    assert_eq!(o.to_bits(), alone.to_bits(), "particle {i}, {n} genomes");
                    if i == 3 {
                        assert_eq!(alone, f64::INFINITY, "a missing landmark");
                        continue;
                    }
                    let want = eq21(i, &pose);
                    assert!(
                        (alone - want).abs() <= 1e-12 * (1.0 + want.abs()),
                        "particle {i}: {alone} vs {want}"
                    );
                }
            }
        }
        // a NaN genome gives +inf, not NaN
        assert_eq!(problem.objective(0, &[f64::NAN, 0.0, 0.0]), f64::INFINITY);
    }
}
