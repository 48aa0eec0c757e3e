//! Rigid 2-D alignment of an estimated path to a reference (GPS) track.
//!
//! A SLAM estimate lives in a frame of its own (it starts at the origin,
//! heading 0), the reference in another (a GPS local frame). Before
//! measuring the error the estimate is moved by the rotation and
//! translation (no scale) that minimise the sum of squared distances to the
//! reference points, paired by index:
//!
//! `min over θ, t of Σᵢ ‖R(θ) sᵢ + t − rᵢ‖²`.
//!
//! This is Umeyama's closed form without the scale: with the centroids
//! `s̄`, `r̄` and the centred points `s'ᵢ = sᵢ − s̄`, `r'ᵢ = rᵢ − r̄`, the
//! cross-covariance's two invariants give
//! `θ = atan2(Σ s'ₓ r'ᵧ − s'ᵧ r'ₓ, Σ s'ₓ r'ₓ + s'ᵧ r'ᵧ)` and `t = r̄ − R(θ) s̄`.
//!
//! ```
//! use metapf::metrics::align::{Rigid2, fit_rigid_2d};
//! use nalgebra::Vector2;
//! let est = [Vector2::new(0.0, 0.0), Vector2::new(1.0, 0.0), Vector2::new(1.0, 2.0)];
//! let truth = Rigid2 { angle: 0.3, translation: Vector2::new(5.0, -1.0) };
//! let gps: Vec<_> = est.iter().map(|p| truth.apply(p)).collect();
//! let fit = fit_rigid_2d(&est, &gps)?;
//! assert!((fit.angle - 0.3).abs() < 1e-12);
//! assert!((fit.translation - truth.translation).norm() < 1e-12);
//! # Ok::<(), metapf::Error>(())
//! ```

use nalgebra::{Rotation2, Vector2};

use crate::{Error, Result};

/// A rigid 2-D transform: rotate by `angle`, then shift by `translation`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rigid2 {
    /// Rotation \[rad\], wrapped to (−π, π].
    pub angle: f64,
    /// Translation \[m\], applied after the rotation.
    pub translation: Vector2<f64>,
}

impl Rigid2 {
    /// `R(angle) p + translation`.
    pub fn apply(&self, p: &Vector2<f64>) -> Vector2<f64> {
        Rotation2::new(self.angle) * p + self.translation
    }
}

/// The rigid transform (no scale) that best maps `source[i]` onto
/// `target[i]` in the least-squares sense (see the module docs).
///
/// Errors when the lengths differ, when there are fewer than two pairs, when
/// a point is not finite, or when the source points all coincide (the
/// rotation is then undetermined).
pub fn fit_rigid_2d(source: &[Vector2<f64>], target: &[Vector2<f64>]) -> Result<Rigid2> {
    if source.len() != target.len() {
        return Err(Error::input(
            "rigid alignment",
            format!(
                "{} source points but {} target points",
                source.len(),
                target.len()
            ),
        ));
    }
    if source.len() < 2 {
        return Err(Error::input(
            "rigid alignment",
            format!("needs at least 2 point pairs, got {}", source.len()),
        ));
    }
    if let Some(i) = (0..source.len()).find(|&i| {
        !source[i]
            .iter()
            .chain(target[i].iter())
            .all(|v| v.is_finite())
    }) {
        return Err(Error::input(
            "rigid alignment",
            format!("point pair {i} is not finite"),
        ));
    }
    let n = source.len() as f64;
    let sc = source.iter().sum::<Vector2<f64>>() / n;
    let tc = target.iter().sum::<Vector2<f64>>() / n;
    let (mut cross, mut dot, mut spread) = (0.0, 0.0, 0.0);
    for (s, t) in source.iter().zip(target) {
        let (s, t) = (s - sc, t - tc);
        cross += s.x * t.y - s.y * t.x;
        dot += s.x * t.x + s.y * t.y;
        spread += s.norm_squared();
    }
    if spread <= 1e-24 * n {
        return Err(Error::input(
            "rigid alignment",
            "the source points all coincide: rotation undetermined",
        ));
    }
    let angle = cross.atan2(dot);
    Ok(Rigid2 {
        angle,
        translation: tc - Rotation2::new(angle) * sc,
    })
}

/// The error of a path after rigid alignment to a reference.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignedError {
    /// The fitted transform (estimate frame → reference frame).
    pub transform: Rigid2,
    /// Euclidean error at each pair after alignment \[m\].
    pub errors: Vec<f64>,
    /// `sqrt(mean(error²))` \[m\].
    pub rmse: f64,
    /// Largest error \[m\].
    pub max: f64,
}

/// Fits [`fit_rigid_2d`] from `estimate` to `reference` and reports the
/// Euclidean error at each pair, its RMSE and maximum.
pub fn aligned_error(
    estimate: &[Vector2<f64>],
    reference: &[Vector2<f64>],
) -> Result<AlignedError> {
    let transform = fit_rigid_2d(estimate, reference)?;
    let errors: Vec<f64> = estimate
        .iter()
        .zip(reference)
        .map(|(e, r)| (transform.apply(e) - r).norm())
        .collect();
    let rmse = super::rmse(errors.iter().copied());
    let max = errors.iter().copied().fold(0.0, f64::max);
    Ok(AlignedError {
        transform,
        errors,
        rmse,
        max,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;
    use rand::RngExt;
    use rand_distr::StandardNormal;

    fn points() -> Vec<Vector2<f64>> {
        // An irregular hand-made set (not symmetric, so the rotation is unique).
        [
            (0.0, 0.0),
            (4.0, 0.5),
            (7.0, 3.0),
            (6.0, 9.0),
            (-2.0, 5.0),
            (-3.0, 1.0),
            (1.0, -4.0),
        ]
        .iter()
        .map(|&(x, y)| Vector2::new(x, y))
        .collect()
    }

    #[test]
    fn recovers_an_exact_rigid_motion() {
        for &angle in &[0.0, 0.7, -2.5, std::f64::consts::PI] {
            let truth = Rigid2 {
                angle,
                translation: Vector2::new(-12.0, 30.5),
            };
            let src = points();
            let dst: Vec<_> = src.iter().map(|p| truth.apply(p)).collect();
            let fit = fit_rigid_2d(&src, &dst).unwrap();
            let dangle = crate::num::wrap_angle(fit.angle - angle);
            assert!(dangle.abs() < 1e-12, "angle {angle}: got {}", fit.angle);
            assert!((fit.translation - truth.translation).norm() < 1e-10);
            let err = aligned_error(&src, &dst).unwrap();
            assert!(err.rmse < 1e-10 && err.max < 1e-10);
        }
    }

    #[test]
    fn is_the_least_squares_fit_under_noise() {
        let truth = Rigid2 {
            angle: 1.1,
            translation: Vector2::new(3.0, -7.0),
        };
        let mut rng = stream(11, &[1]);
        let sigma = 0.05;
        let mut src = Vec::new();
        for _ in 0..400 {
            src.push(Vector2::new(
                rng.random_range(-50.0..50.0),
                rng.random_range(-50.0..50.0),
            ));
        }
        let dst: Vec<_> = src
            .iter()
            .map(|p| {
                let n = Vector2::new(
                    rng.sample::<f64, _>(StandardNormal),
                    rng.sample::<f64, _>(StandardNormal),
                );
                truth.apply(p) + sigma * n
            })
            .collect();
        let fit = aligned_error(&src, &dst).unwrap();
        // Angle s.d. ≈ σ / sqrt(Σ|s'|²) ≈ 0.05 / sqrt(400·1667) ≈ 6e-5; 10 s.d. bound.
        assert!(
            (fit.transform.angle - 1.1).abs() < 6e-4,
            "{:?}",
            fit.transform
        );
        // Translation s.d. ≈ σ/sqrt(n) = 2.5e-3 (at the centroid, which is near 0).
        assert!((fit.transform.translation - truth.translation).norm() < 0.03);
        // Residual RMSE ≈ σ·sqrt(2·(n-3)/n) for 2-D noise.
        let expected = sigma * (2.0f64 * 397.0 / 400.0).sqrt();
        assert!(
            (fit.rmse - expected).abs() < 0.15 * expected,
            "rmse {}",
            fit.rmse
        );
        // Least squares: any perturbed transform does worse.
        let sse = |t: &Rigid2| {
            src.iter()
                .zip(&dst)
                .map(|(s, d)| (t.apply(s) - d).norm_squared())
                .sum::<f64>()
        };
        let best = sse(&fit.transform);
        for (da, dx, dy) in [
            (1e-3, 0.0, 0.0),
            (-1e-3, 0.0, 0.0),
            (0.0, 1e-2, 0.0),
            (0.0, 0.0, -1e-2),
        ] {
            let t = Rigid2 {
                angle: fit.transform.angle + da,
                translation: fit.transform.translation + Vector2::new(dx, dy),
            };
            assert!(sse(&t) > best);
        }
    }

    #[test]
    fn two_pairs_are_enough_and_one_is_not() {
        let truth = Rigid2 {
            angle: -0.4,
            translation: Vector2::new(2.0, 5.0),
        };
        let src = [Vector2::new(1.0, -1.0), Vector2::new(-3.0, 2.0)];
        let dst: Vec<_> = src.iter().map(|p| truth.apply(p)).collect();
        let fit = fit_rigid_2d(&src, &dst).unwrap();
        assert!((fit.angle + 0.4).abs() < 1e-12);
        assert!((fit.translation - truth.translation).norm() < 1e-12);
        let e = fit_rigid_2d(&src[..1], &dst[..1]).unwrap_err();
        assert!(
            e.to_string().contains("at least 2 point pairs, got 1"),
            "{e}"
        );
    }

    /// The source points coincide when their spread `Σ |s'|²` is at most
    /// `1e-24 · n`: two points `d` apart have a spread of `d² / 2`.
    #[test]
    fn coincident_sources_are_told_by_their_spread_per_pair() {
        let pair = |d: f64| [Vector2::new(3.0, 0.0), Vector2::new(3.0 + d, 0.0)];
        let dst = [Vector2::new(0.0, 1.0), Vector2::new(0.0, 2.0)];
        // d² / 2 = 1e-24 ≤ 2e-24: refused
        let e = fit_rigid_2d(&pair(2e-24f64.sqrt()), &dst).unwrap_err();
        assert!(e.to_string().contains("coincide"), "{e}");
        // d² / 2 = 5e-23 and 0.5, both above 2e-24: fitted
        for d in [1e-11, 1.0] {
            assert!(fit_rigid_2d(&pair(d), &dst).is_ok(), "d = {d}");
        }
    }

    #[test]
    fn rejects_bad_input() {
        let p = points();
        assert!(fit_rigid_2d(&p[..3], &p[..2]).is_err());
        assert!(fit_rigid_2d(&p[..1], &p[..1]).is_err());
        let same = vec![Vector2::new(1.0, 1.0); 5];
        assert!(fit_rigid_2d(&same, &p[..5]).is_err());
        let mut nan = p.clone();
        nan[2].x = f64::NAN;
        let e = fit_rigid_2d(&nan, &p).unwrap_err();
        assert!(e.to_string().contains("pair 2"), "{e}");
    }
}
