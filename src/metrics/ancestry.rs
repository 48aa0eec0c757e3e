//! Path degeneracy: how many distinct ancestors the current particles have
//! `l` steps back, and how far back their most recent common ancestor
//! lies.
//!
//! Resampling copies some particles and drops others, so going back in
//! time the particles' ancestral lines merge. In FastSLAM this is what
//! makes the filter overconfident however many particles it has (Bailey,
//! Nieto & Nebot 2006): a landmark seen `l` scans ago is estimated from as
//! many distinct poses as there are distinct ancestors at lag `l`.

use std::collections::VecDeque;

/// The genealogy of a particle set over its last `max_lag` steps.
///
/// Feed it each step's ancestor vector (`ancestors[i]`: the index, in the
/// previous set, of particle `i`'s parent; `None` for a step that did not
/// resample). Memory and the cost of a query are `O(N · max_lag)`.
///
/// ```
/// use metapf::metrics::Ancestry;
/// let mut a = Ancestry::new(10);
/// a.record(4, Some(&[0, 0, 2, 3])); // particles 0 and 1 share a parent
/// a.record(4, None); // no resampling
/// a.record(4, Some(&[1, 1, 1, 3]));
/// assert_eq!(a.distinct(), vec![2, 2, 2]);
/// a.record(4, Some(&[3, 3, 3, 3]));
/// assert_eq!(a.distinct(), vec![1, 1, 1, 1]);
/// assert_eq!(a.common_ancestor_lag(), Some(1));
/// ```
#[derive(Debug, Clone)]
pub struct Ancestry {
    max_lag: usize,
    /// The most recent step last; `None`: no resampling at that step.
    steps: VecDeque<Option<Vec<usize>>>,
    /// The size of the set after each step.
    sizes: VecDeque<usize>,
}

impl Ancestry {
    /// A tracker looking back at most `max_lag` steps.
    pub fn new(max_lag: usize) -> Self {
        Self {
            max_lag,
            steps: VecDeque::with_capacity(max_lag + 1),
            sizes: VecDeque::with_capacity(max_lag + 1),
        }
    }

    /// Records one step of a set of `n` particles (`ancestors.len() == n`
    /// when given; each entry an index into the previous set).
    pub fn record(&mut self, n: usize, ancestors: Option<&[usize]>) {
        if self.max_lag == 0 {
            return;
        }
        if self.steps.len() == self.max_lag {
            self.steps.pop_front();
            self.sizes.pop_front();
        }
        self.steps.push_back(ancestors.map(<[usize]>::to_vec));
        self.sizes.push_back(n);
    }

    /// Steps recorded, at most `max_lag`.
    pub fn depth(&self) -> usize {
        self.steps.len()
    }

    /// `distinct()[l − 1]`: the number of distinct ancestors of the
    /// current particles `l` steps back, `l = 1 ..= depth()` (lag 1 is the
    /// set before the last step). Non-increasing in `l`.
    pub fn distinct(&self) -> Vec<usize> {
        let Some(&n) = self.sizes.back() else {
            return Vec::new();
        };
        let mut line: Vec<usize> = (0..n).collect();
        let mut seen: Vec<bool> = Vec::new();
        let mut out = Vec::with_capacity(self.steps.len());
        let mut distinct = n;
        for step in self.steps.iter().rev() {
            if let Some(a) = step {
                for j in &mut line {
                    *j = a[*j];
                }
                let width = line.iter().max().map_or(0, |&m| m + 1);
                seen.clear();
                seen.resize(width, false);
                distinct = 0;
                for &j in &line {
                    if !seen[j] {
                        seen[j] = true;
                        distinct += 1;
                    }
                }
            }
            out.push(distinct);
        }
        out
    }

    /// The smallest lag at which every current particle descends from one
    /// particle (the most recent common ancestor), or `None` when they do
    /// not within `depth()` steps.
    pub fn common_ancestor_lag(&self) -> Option<usize> {
        self.distinct().iter().position(|&d| d == 1).map(|l| l + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;
    use std::collections::HashSet;

    /// Each particle's line followed back one at a time, the distinct
    /// ancestors counted with a set per lag.
    fn brute_force_distinct(all: &[Option<Vec<usize>>], n: usize, max_lag: usize) -> Vec<usize> {
        let recent = &all[all.len().saturating_sub(max_lag)..];
        let mut per_lag = vec![HashSet::new(); recent.len()];
        for i in 0..n {
            let mut j = i;
            for (l, step) in recent.iter().rev().enumerate() {
                if let Some(a) = step {
                    j = a[j];
                }
                per_lag[l].insert(j);
            }
        }
        per_lag.iter().map(HashSet::len).collect()
    }

    #[test]
    fn matches_following_each_line_back_by_hand() {
        let mut rng = stream(3, &[]);
        let n = 30;
        let mut a = Ancestry::new(12);
        let mut all: Vec<Option<Vec<usize>>> = Vec::new();
        for t in 0..40 {
            let anc = if t % 3 == 1 {
                None
            } else {
                let mut v: Vec<usize> = (0..n).map(|_| crate::optim::below(&mut rng, n)).collect();
                v.sort_unstable();
                Some(v)
            };
            a.record(n, anc.as_deref());
            all.push(anc);
            let expect = brute_force_distinct(&all, n, 12);
            assert_eq!(a.distinct(), expect, "step {t}");
            let d = a.distinct();
            assert!(d.windows(2).all(|w| w[1] <= w[0]));
        }
    }

    #[test]
    fn the_common_ancestor_lag_is_the_first_lag_with_one_ancestor() {
        let mut a = Ancestry::new(10);
        a.record(3, Some(&[0, 0, 0])); // every particle from particle 0
        a.record(3, None);
        a.record(3, Some(&[2, 1, 0])); // a permutation: nothing merges
        assert_eq!(a.distinct(), vec![3, 3, 1]);
        assert_eq!(a.common_ancestor_lag(), Some(3));
    }

    #[test]
    fn without_resampling_nothing_merges_and_depth_is_capped() {
        let mut a = Ancestry::new(5);
        for _ in 0..9 {
            a.record(7, None);
        }
        assert_eq!(a.depth(), 5);
        assert_eq!(a.distinct(), vec![7; 5]);
        assert_eq!(a.common_ancestor_lag(), None);
        assert!(Ancestry::new(0).distinct().is_empty());
    }
}
