//! Matching an estimated map to the true one by nearest neighbour (used for
//! the landmark metrics under unknown data association, where the estimate's
//! landmark keys say nothing about the true landmark ids).

use nalgebra::Vector2;

/// The result of [`match_nearest`].
#[derive(Debug, Clone, PartialEq)]
pub struct NearestMatch {
    /// For each estimated landmark, the index of its nearest true landmark.
    pub nearest_truth: Vec<usize>,
    /// For each true landmark, the estimate matched to it: the closest of the
    /// estimates whose nearest true landmark it is (`None` when no estimate
    /// picked it).
    pub estimate_of_truth: Vec<Option<usize>>,
}

/// Nearest-neighbour alignment of `estimates` with `truth` (Euclidean
/// distance, brute force O(n·m); ties go to the lower index).
///
/// Every estimate is assigned to its nearest true landmark; a true landmark
/// with several estimates keeps the closest one as *its* estimate, so a
/// spurious duplicate does not hide a well-estimated landmark.
///
/// ```
/// use metapf::metrics::match_nearest;
/// use nalgebra::Vector2;
/// let truth = [Vector2::new(0.0, 0.0), Vector2::new(10.0, 0.0), Vector2::new(20.0, 0.0)];
/// let est = [Vector2::new(9.0, 0.0), Vector2::new(0.5, 0.0), Vector2::new(10.2, 0.0)];
/// let m = match_nearest(&est, &truth);
/// assert_eq!(m.nearest_truth, vec![1, 0, 1]);
/// assert_eq!(m.estimate_of_truth, vec![Some(1), Some(2), None]);
/// ```
pub fn match_nearest(estimates: &[Vector2<f64>], truth: &[Vector2<f64>]) -> NearestMatch {
    let mut nearest_truth = Vec::with_capacity(estimates.len());
    let mut best: Vec<Option<(usize, f64)>> = vec![None; truth.len()];
    for (i, e) in estimates.iter().enumerate() {
        let Some((j, d)) = truth
            .iter()
            .enumerate()
            .map(|(j, t)| (j, (e - t).norm_squared()))
            .fold(None, |acc: Option<(usize, f64)>, (j, d)| match acc {
                Some((_, bd)) if bd <= d => acc,
                _ => Some((j, d)),
            })
        else {
            break; // no truth at all
        };
        nearest_truth.push(j);
        if best[j].is_none_or(|(_, bd)| d < bd) {
            best[j] = Some((i, d));
        }
    }
    NearestMatch {
        nearest_truth,
        estimate_of_truth: best.into_iter().map(|b| b.map(|(i, _)| i)).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;
    use rand::RngExt;

    fn v(x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(x, y)
    }

    #[test]
    fn ties_go_to_the_lower_index_and_a_duplicate_keeps_the_closest() {
        let truth = [v(0.0, 0.0), v(2.0, 0.0), v(9.0, 9.0)];
        // estimate 0 is 1 m from truth 0 and 1 (tie: truth 0); estimate 1 is
        // 0.5 m from truth 1; estimate 2 is 0.5 m from truth 1 too (tie with
        // estimate 1: the first keeps it); estimate 3 is 0.2 m from truth 0
        let est = [v(1.0, 0.0), v(2.5, 0.0), v(2.0, 0.5), v(0.0, -0.2)];
        let m = match_nearest(&est, &truth);
        assert_eq!(m.nearest_truth, vec![0, 1, 1, 0]);
        assert_eq!(m.estimate_of_truth, vec![Some(3), Some(1), None]);
        // the closest estimate wins whatever the order it comes in
        let rev: Vec<_> = est.iter().rev().copied().collect();
        let m = match_nearest(&rev, &truth);
        assert_eq!(m.nearest_truth, vec![0, 1, 1, 0]);
        assert_eq!(m.estimate_of_truth, vec![Some(0), Some(1), None]);
    }

    #[test]
    fn no_truth_or_no_estimate_matches_nothing() {
        let m = match_nearest(&[v(1.0, 2.0)], &[]);
        assert!(m.nearest_truth.is_empty() && m.estimate_of_truth.is_empty());
        let m = match_nearest(&[], &[v(1.0, 2.0), v(3.0, 4.0)]);
        assert!(m.nearest_truth.is_empty());
        assert_eq!(m.estimate_of_truth, vec![None, None]);
    }

    /// Against a brute force written from the definition: the nearest true
    /// landmark of every estimate (lowest index among equals), and for every
    /// true landmark the lowest-index estimate among its closest ones.
    #[test]
    fn agrees_with_a_brute_force_on_random_maps() {
        let mut rng = stream(5, &[2]);
        for _ in 0..50 {
            let n_truth = rng.random_range(1..12usize);
            let n_est = rng.random_range(0..15usize);
            // on a coarse grid, so that ties happen
            let mut pt = || v(rng.random_range(0..6) as f64, rng.random_range(0..6) as f64);
            let truth: Vec<_> = (0..n_truth).map(|_| pt()).collect();
            let est: Vec<_> = (0..n_est).map(|_| pt()).collect();
            let d = |e: &Vector2<f64>, t: &Vector2<f64>| (e - t).norm_squared();
            let nearest: Vec<usize> = est
                .iter()
                .map(|e| {
                    let dmin = truth.iter().map(|t| d(e, t)).fold(f64::INFINITY, f64::min);
                    truth.iter().position(|t| d(e, t) == dmin).unwrap()
                })
                .collect();
            let of_truth: Vec<Option<usize>> = (0..n_truth)
                .map(|j| {
                    let mine: Vec<usize> = (0..n_est).filter(|&i| nearest[i] == j).collect();
                    let dmin = mine
                        .iter()
                        .map(|&i| d(&est[i], &truth[j]))
                        .fold(f64::INFINITY, f64::min);
                    mine.into_iter().find(|&i| d(&est[i], &truth[j]) == dmin)
                })
                .collect();
            let m = match_nearest(&est, &truth);
            assert_eq!(m.nearest_truth, nearest);
            assert_eq!(m.estimate_of_truth, of_truth);
        }
    }
}
