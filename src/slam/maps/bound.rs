//! A conservative summary of a group of landmarks — the box holding their
//! means, their largest covariance trace and their smallest `born` / `seen`
//! counters — so that a search (unknown data association, pruning) can skip
//! a whole group of a map that provably holds nothing it is looking for.
//!
//! [`TreeStore`](super::store::TreeStore) keeps one per subtree of its
//! radix tree, up to date on every change and shared between particles like
//! the nodes themselves; [`LandmarkStore::for_each_within`](super::store::LandmarkStore::for_each_within)
//! visits only the subtrees whose bound a predicate keeps.
//!
//! A predicate used to skip groups must be **monotone**: when it keeps a
//! bound it keeps every bound that [contains](Bound::contains) it (a larger
//! box, a larger spread, smaller counters), so that keeping no group bound
//! implies keeping none of its landmarks' own bounds.

use nalgebra::{Matrix2, Vector2};

/// The summary of a (possibly empty) group of landmarks.
///
/// ```
/// use metapf::slam::maps::bound::Bound;
/// use nalgebra::{Matrix2, Vector2};
/// let a = Bound::landmark(&Vector2::new(1.0, 2.0), &Matrix2::identity(), 3, 1);
/// let b = Bound::landmark(&Vector2::new(-1.0, 5.0), &(Matrix2::identity() * 4.0), 7, 2);
/// let u = a.union(&b);
/// assert!(u.contains(&a) && u.contains(&b) && !a.contains(&u));
/// assert_eq!((u.spread, u.born, u.seen), (8.0, 3, 1));
/// assert_eq!(u.distance2(&Vector2::new(4.0, 0.0)), 9.0 + 4.0);
/// assert!(Bound::EMPTY.union(&a) == a);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    /// Smallest `x` of a mean (m).
    pub x0: f64,
    /// Smallest `y` of a mean (m).
    pub y0: f64,
    /// Largest `x` of a mean (m).
    pub x1: f64,
    /// Largest `y` of a mean (m).
    pub y1: f64,
    /// Largest trace of a position covariance (m²), an upper bound on its
    /// largest eigenvalue; `+∞` when some covariance is not symmetric
    /// positive definite (nothing is known about its reach).
    pub spread: f64,
    /// Smallest creation epoch (`Landmark::born`).
    pub born: u32,
    /// Smallest observation count (`Landmark::seen`).
    pub seen: u32,
}

impl Bound {
    /// The bound of no landmark: the identity of [`Bound::union`], contained
    /// in every bound.
    pub const EMPTY: Bound = Bound {
        x0: f64::INFINITY,
        y0: f64::INFINITY,
        x1: f64::NEG_INFINITY,
        y1: f64::NEG_INFINITY,
        spread: f64::NEG_INFINITY,
        born: u32::MAX,
        seen: u32::MAX,
    };

    /// The bound of one landmark with mean `mean`, covariance `cov` and
    /// counters `born`, `seen`. A mean that is not finite gives the whole
    /// plane; a covariance that is not exactly symmetric, positive definite
    /// and finite gives an infinite spread.
    pub fn landmark(mean: &Vector2<f64>, cov: &Matrix2<f64>, born: u32, seen: u32) -> Bound {
        let (x0, y0, x1, y1) = if mean.x.is_finite() && mean.y.is_finite() {
            (mean.x, mean.y, mean.x, mean.y)
        } else {
            let inf = f64::INFINITY;
            (-inf, -inf, inf, inf)
        };
        let (a, b, c, d) = (cov[(0, 0)], cov[(0, 1)], cov[(1, 0)], cov[(1, 1)]);
        let spd = b == c && a > 0.0 && a * d - b * c > 0.0;
        let trace = a + d;
        let spread = if spd && trace.is_finite() {
            trace
        } else {
            f64::INFINITY
        };
        Bound {
            x0,
            y0,
            x1,
            y1,
            spread,
            born,
            seen,
        }
    }

    /// The bound of both groups (of bounds without `NaN`, as
    /// [`Bound::landmark`] makes them: plain comparisons, which compile to
    /// single min/max instructions, unlike `f64::min`).
    #[inline]
    pub fn union(&self, o: &Bound) -> Bound {
        let min = |a: f64, b: f64| if b < a { b } else { a };
        let max = |a: f64, b: f64| if b > a { b } else { a };
        Bound {
            x0: min(self.x0, o.x0),
            y0: min(self.y0, o.y0),
            x1: max(self.x1, o.x1),
            y1: max(self.y1, o.y1),
            spread: max(self.spread, o.spread),
            born: self.born.min(o.born),
            seen: self.seen.min(o.seen),
        }
    }

    /// Whether `self` holds everything `o` does (a monotone predicate that
    /// keeps `o` must keep `self`).
    pub fn contains(&self, o: &Bound) -> bool {
        self.x0 <= o.x0
            && self.y0 <= o.y0
            && self.x1 >= o.x1
            && self.y1 >= o.y1
            && self.spread >= o.spread
            && self.born <= o.born
            && self.seen <= o.seen
    }

    /// The squared Euclidean distance from `p` to the box (0 inside it; `+∞`
    /// for [`Bound::EMPTY`]): a lower bound on `|mean − p|²` for every mean
    /// of the group.
    #[inline]
    pub fn distance2(&self, p: &Vector2<f64>) -> f64 {
        let dx = (self.x0 - p.x).max(p.x - self.x1).max(0.0);
        let dy = (self.y0 - p.y).max(p.y - self.y1).max(0.0);
        dx * dx + dy * dy
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_is_a_lower_bound_on_every_member() {
        let pts = [(1.0, 2.0), (-3.0, 0.5), (2.5, -1.0)];
        let b = pts.iter().fold(Bound::EMPTY, |b, &(x, y)| {
            b.union(&Bound::landmark(
                &Vector2::new(x, y),
                &Matrix2::identity(),
                0,
                1,
            ))
        });
        for p in [(0.0, 0.0), (10.0, 3.0), (-7.0, -9.0), (2.0, 8.0)] {
            let p = Vector2::new(p.0, p.1);
            let d2 = b.distance2(&p);
            for &(x, y) in &pts {
                assert!(d2 <= (Vector2::new(x, y) - p).norm_squared());
            }
        }
        assert_eq!(b.distance2(&Vector2::new(0.0, 0.0)), 0.0);
        assert_eq!(b.distance2(&Vector2::new(5.0, 6.0)), 2.5 * 2.5 + 4.0 * 4.0);
        assert_eq!(Bound::EMPTY.distance2(&Vector2::zeros()), f64::INFINITY);
    }

    #[test]
    fn degenerate_landmarks_are_unbounded() {
        let nan = Bound::landmark(&Vector2::new(f64::NAN, 0.0), &Matrix2::identity(), 0, 1);
        assert_eq!(nan.distance2(&Vector2::new(1e9, -1e9)), 0.0);
        for cov in [
            Matrix2::new(1.0, 0.5, 0.4, 1.0), // not symmetric
            Matrix2::new(1.0, 2.0, 2.0, 1.0), // indefinite
            Matrix2::zeros(),
            Matrix2::new(f64::INFINITY, 0.0, 0.0, 1.0),
        ] {
            let b = Bound::landmark(&Vector2::zeros(), &cov, 0, 1);
            assert_eq!(b.spread, f64::INFINITY, "{cov}");
        }
    }
}
