//! Per-particle landmark storage: a copy-on-write radix tree ([`TreeStore`],
//! the default) and a flat vector ([`FlatStore`], what the peer libraries do).
//!
//! FastSLAM resamples by duplicating particles, and every duplicate then
//! updates a handful of landmarks of its own map. A [`LandmarkStore`] makes
//! that cheap and safe:
//!
//! - **safe**: a store is a value. Cloning one (as resampling does) and then
//!   updating a landmark of the clone never changes the original, whatever the
//!   storage shares internally;
//! - **cheap** ([`TreeStore`]): cloning is O(1) (one `Arc` clone), and
//!   updating `k` landmarks of a map of `N` copies at most `k` root-to-leaf
//!   paths, O(k log N) (Montemerlo et al.'s "log N FastSLAM").
//!   [`FlatStore`] clones all `N` landmarks on every duplicate, O(N);
//! - **searchable** ([`TreeStore`]): every subtree carries a [`Bound`] of its
//!   landmarks (kept exact on every change, shared like the nodes), so
//!   [`LandmarkStore::for_each_within`] visits only the subtrees a search
//!   may need — unknown data association and pruning look only at the
//!   landmarks near the vehicle. [`FlatStore`] visits every landmark.
//!
//! ```
//! use metapf::slam::maps::store::{Landmark, LandmarkStore, TreeStore};
//! use nalgebra::{Matrix2, Vector2};
//!
//! let mut a = TreeStore::default();
//! a.insert(3, Landmark::new(Vector2::new(1.0, 2.0), Matrix2::identity(), 0));
//! let mut b = a.clone(); // resampling: an O(1) copy
//! b.update(3, |lm| lm.mean.x = 5.0);
//! assert_eq!(a.get(3).unwrap().mean.x, 1.0); // the original is untouched
//! assert_eq!(b.get(3).unwrap().mean.x, 5.0);
//! ```

use super::bound::Bound;
use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// One landmark of a particle's map: a 2-D Gaussian (mean, covariance) plus
/// the bookkeeping that unknown data association needs to prune tentative
/// landmarks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landmark {
    /// Mean position `[x, y]` (m).
    pub mean: Vector2<f64>,
    /// Position covariance (m²), symmetric positive definite.
    pub cov: Matrix2<f64>,
    /// How many observations were associated with it (1 at creation).
    pub seen: u32,
    /// Observation epoch at which it was created.
    pub born: u32,
    /// Consecutive epochs at which it was predicted visible but not seen.
    pub misses: u32,
}

impl Landmark {
    /// A landmark created at epoch `born` from its first observation.
    pub fn new(mean: Vector2<f64>, cov: Matrix2<f64>, born: u32) -> Self {
        Self {
            mean,
            cov,
            seen: 1,
            born,
            misses: 0,
        }
    }

    /// Its own [`Bound`] (`misses` plays no part).
    #[inline]
    pub fn bound(&self) -> Bound {
        Bound::landmark(&self.mean, &self.cov, self.born, self.seen)
    }
}

/// Which [`LandmarkStore`] FastSLAM uses (serde: `tree`, `flat`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StoreKind {
    /// [`TreeStore`]: copy-on-write radix tree, O(1) clone, O(log N) update.
    #[default]
    Tree,
    /// [`FlatStore`]: a vector cloned wholesale, O(N) clone.
    Flat,
}

/// A particle's map: landmarks keyed by a small integer (the landmark id
/// under known association, a creation counter under unknown association).
///
/// `Clone` must produce an independent value: after `let b = a.clone()`,
/// no update through `b` is visible through `a` (and vice versa).
pub trait LandmarkStore: Clone + Default + Send + Sync + std::fmt::Debug {
    /// The landmark with key `key`, if any.
    fn get(&self, key: usize) -> Option<&Landmark>;
    /// Calls `f` on landmark `key` (copying whatever is shared first) and
    /// returns its result; `None` (and no copy) when there is no such key.
    fn update<R>(&mut self, key: usize, f: impl FnOnce(&mut Landmark) -> R) -> Option<R>;
    /// Inserts or replaces landmark `key`.
    fn insert(&mut self, key: usize, lm: Landmark);
    /// Removes landmark `key`, returning it.
    fn remove(&mut self, key: usize) -> Option<Landmark>;
    /// Number of landmarks.
    fn len(&self) -> usize;
    /// True when the map is empty.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Calls `f(key, landmark)` for every landmark, in ascending key order.
    fn for_each<F: FnMut(usize, &Landmark)>(&self, f: F);
    /// Calls `f(key, landmark)` for every landmark, in ascending key order,
    /// with mutable access (copying what is shared). Prefer
    /// [`LandmarkStore::update`] for a few keys.
    fn for_each_mut<F: FnMut(usize, &mut Landmark)>(&mut self, f: F);
    /// Calls `f(key, landmark)`, in ascending key order, for every landmark
    /// whose own [`Landmark::bound`] `keep` keeps, and perhaps for others:
    /// a store may skip a group of landmarks only when `keep` rejects a
    /// [`Bound`] containing all of them. `keep` must be monotone (see
    /// [`super::bound`]); the caller still tests each landmark it is given.
    /// The default visits every landmark.
    fn for_each_within<K, F>(&self, keep: K, f: F)
    where
        K: Fn(&Bound) -> bool,
        F: FnMut(usize, &Landmark),
    {
        let _ = keep;
        self.for_each(f)
    }
    /// Whether to keep the bounds [`LandmarkStore::for_each_within`] uses up
    /// to date (on by default): off saves their upkeep on every change where
    /// nothing searches (known association), and `for_each_within` then
    /// visits every landmark; turning it back on recomputes them (O(N),
    /// copying what is shared). The default does nothing.
    fn keep_bounds(&mut self, on: bool) {
        let _ = on;
    }
}

// ---------------------------------------------------------------- flat

/// A vector of landmarks indexed by key, cloned wholesale (O(N)) — the
/// storage of the peer libraries and of Bailey's MATLAB code; kept for the
/// issue-6 comparison benchmark.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FlatStore {
    slots: Vec<Option<Landmark>>,
    len: usize,
}

impl LandmarkStore for FlatStore {
    fn get(&self, key: usize) -> Option<&Landmark> {
        self.slots.get(key).and_then(Option::as_ref)
    }
    fn update<R>(&mut self, key: usize, f: impl FnOnce(&mut Landmark) -> R) -> Option<R> {
        self.slots.get_mut(key).and_then(Option::as_mut).map(f)
    }
    fn insert(&mut self, key: usize, lm: Landmark) {
        if key >= self.slots.len() {
            self.slots.resize(key + 1, None);
        }
        if self.slots[key].replace(lm).is_none() {
            self.len += 1;
        }
    }
    fn remove(&mut self, key: usize) -> Option<Landmark> {
        let old = self.slots.get_mut(key).and_then(Option::take);
        if old.is_some() {
            self.len -= 1;
        }
        old
    }
    fn len(&self) -> usize {
        self.len
    }
    fn for_each<F: FnMut(usize, &Landmark)>(&self, mut f: F) {
        for (k, s) in self.slots.iter().enumerate() {
            if let Some(lm) = s {
                f(k, lm);
            }
        }
    }
    fn for_each_mut<F: FnMut(usize, &mut Landmark)>(&mut self, mut f: F) {
        for (k, s) in self.slots.iter_mut().enumerate() {
            if let Some(lm) = s {
                f(k, lm);
            }
        }
    }
}

// ---------------------------------------------------------------- tree

/// log2 of the branching factor.
const BITS: u32 = 4;
/// Branching factor of [`TreeStore`] (children per inner node, landmarks
/// per leaf).
pub const BRANCHING: usize = 1 << BITS;
const MASK: usize = BRANCHING - 1;

/// A node of the radix tree. Children are shared between particles through
/// `Arc`; `Arc::make_mut` copies a node only while it is shared.
#[derive(Debug, Clone)]
enum Node {
    Inner(Box<Inner>),
    Leaf(Box<[Option<Landmark>; BRANCHING]>),
}

/// An inner node: its children and, beside each, the [`Bound`] of the
/// child's landmarks (so a search tests a child without loading it).
#[derive(Debug, Clone)]
struct Inner {
    children: [Option<Arc<Node>>; BRANCHING],
    /// `bounds[j]` is exact for `children[j]` ([`Bound::EMPTY`] for none).
    bounds: [Bound; BRANCHING],
}

impl Node {
    fn empty(height: u32) -> Node {
        if height == 0 {
            Node::Leaf(Box::new([None; BRANCHING]))
        } else {
            Node::Inner(Box::new(Inner {
                children: std::array::from_fn(|_| None),
                bounds: [Bound::EMPTY; BRANCHING],
            }))
        }
    }

    /// The exact bound of the node's landmarks.
    fn bound(&self) -> Bound {
        match self {
            Node::Leaf(lms) => lms
                .iter()
                .flatten()
                .fold(Bound::EMPTY, |b, lm| b.union(&lm.bound())),
            Node::Inner(n) => n.bounds.iter().fold(Bound::EMPTY, |b, c| b.union(c)),
        }
    }
}

/// Index of `key` in a node at `height` (0 = leaf).
#[inline]
fn slot(key: usize, height: u32) -> usize {
    (key >> (BITS * height)) & MASK
}

/// A persistent (copy-on-write) radix tree of landmarks keyed by index:
/// a [`BRANCHING`]-way trie of `Arc` nodes of height ⌈log₁₆ N⌉, each inner
/// node holding the [`Bound`] of each child's landmarks.
///
/// - `clone`: O(1), the two copies share every node;
/// - `get`: O(log N);
/// - `update` / `insert` / `remove`: O(log N) — the root-to-leaf path is
///   copied (`Arc::make_mut`) only where it is still shared with another
///   store, so updating `k` landmarks after a resampling costs O(k log N)
///   and never changes another particle's map; the bounds on the path are
///   recomputed from their 16 entries (skipped when the landmark's own bound
///   did not change);
/// - `for_each_within`: descends only into children whose bound is kept.
#[derive(Debug, Clone, Default)]
pub struct TreeStore {
    root: Option<Arc<Node>>,
    /// Inner levels above the leaves: keys `< 16^(height+1)` fit.
    height: u32,
    len: usize,
    /// The bounds are not kept up to date (see [`LandmarkStore::keep_bounds`]).
    stale: bool,
}

/// What a change did to the bound of the subtree it went through.
type Changed = Option<Bound>;

impl TreeStore {
    /// Number of keys the current height can hold.
    fn capacity(&self) -> usize {
        let bits = BITS * (self.height + 1);
        if bits >= usize::BITS {
            usize::MAX
        } else {
            1 << bits
        }
    }

    /// Adds levels on top until `key` fits.
    fn grow_to(&mut self, key: usize) {
        while key >= self.capacity() {
            let old = self.root.take();
            self.height += 1;
            if let Some(old) = old {
                let mut top = Node::empty(self.height);
                if let Node::Inner(n) = &mut top {
                    if !self.stale {
                        n.bounds[0] = old.bound();
                    }
                    n.children[0] = Some(old);
                }
                self.root = Some(Arc::new(top));
            }
        }
    }

    /// Applies `f` to the leaf slot of `key`, creating the nodes on the way
    /// when `create` (else `None` on a missing node), and refreshes the
    /// bounds on the path.
    fn modify<R>(
        &mut self,
        key: usize,
        create: bool,
        f: impl FnOnce(&mut Option<Landmark>) -> R,
    ) -> Option<R> {
        if key >= self.capacity() {
            if !create {
                return None;
            }
            self.grow_to(key);
        }
        if self.root.is_none() {
            if !create {
                return None;
            }
            self.root = Some(Arc::new(Node::empty(self.height)));
        }
        let root = self.root.as_mut().expect("root exists");
        Self::modify_node(root, self.height, key, create, !self.stale, f).map(|(r, _)| r)
    }

    /// [`TreeStore::modify`] below `node` (at height `h`): the result and,
    /// when the node's bound may have changed (and `refresh`), its new bound.
    fn modify_node<R>(
        node: &mut Arc<Node>,
        h: u32,
        key: usize,
        create: bool,
        refresh: bool,
        f: impl FnOnce(&mut Option<Landmark>) -> R,
    ) -> Option<(R, Changed)> {
        match Arc::make_mut(node) {
            Node::Leaf(lms) => {
                let s = &mut lms[slot(key, 0)];
                if !refresh {
                    return Some((f(s), None));
                }
                // What a bound depends on (a change of `misses` alone keeps
                // every bound).
                let basis = |s: &Option<Landmark>| s.map(|l| (l.mean, l.cov, l.born, l.seen));
                let before = basis(s);
                let r = f(s);
                if basis(s) == before {
                    return Some((r, None));
                }
                let b = lms
                    .iter()
                    .flatten()
                    .fold(Bound::EMPTY, |b, lm| b.union(&lm.bound()));
                Some((r, Some(b)))
            }
            Node::Inner(n) => {
                let j = slot(key, h);
                if n.children[j].is_none() {
                    if !create {
                        return None;
                    }
                    n.children[j] = Some(Arc::new(Node::empty(h - 1)));
                }
                let child = n.children[j].as_mut().expect("child exists");
                let (r, changed) = Self::modify_node(child, h - 1, key, create, refresh, f)?;
                let Some(b) = changed else {
                    return Some((r, None));
                };
                n.bounds[j] = b;
                let all = n.bounds.iter().fold(Bound::EMPTY, |a, c| a.union(c));
                Some((r, Some(all)))
            }
        }
    }

    fn visit<F: FnMut(usize, &Landmark)>(node: &Node, h: u32, base: usize, f: &mut F) {
        match node {
            Node::Leaf(lms) => {
                for (j, lm) in lms.iter().enumerate() {
                    if let Some(lm) = lm {
                        f(base | j, lm);
                    }
                }
            }
            Node::Inner(n) => {
                for (j, c) in n.children.iter().enumerate() {
                    if let Some(c) = c {
                        Self::visit(c, h - 1, base | (j << (BITS * h)), f);
                    }
                }
            }
        }
    }

    fn visit_within<K, F>(node: &Node, h: u32, base: usize, keep: &K, f: &mut F)
    where
        K: Fn(&Bound) -> bool,
        F: FnMut(usize, &Landmark),
    {
        match node {
            Node::Leaf(_) => Self::visit(node, h, base, f),
            Node::Inner(n) => {
                for (j, (c, b)) in n.children.iter().zip(&n.bounds).enumerate() {
                    if let Some(c) = c
                        && keep(b)
                    {
                        Self::visit_within(c, h - 1, base | (j << (BITS * h)), keep, f);
                    }
                }
            }
        }
    }

    /// Visits every landmark mutably and returns the node's new bound.
    fn visit_mut<F: FnMut(usize, &mut Landmark)>(
        node: &mut Arc<Node>,
        h: u32,
        base: usize,
        f: &mut F,
    ) -> Bound {
        match Arc::make_mut(node) {
            Node::Leaf(lms) => {
                let mut b = Bound::EMPTY;
                for (j, lm) in lms.iter_mut().enumerate() {
                    if let Some(lm) = lm {
                        f(base | j, lm);
                        b = b.union(&lm.bound());
                    }
                }
                b
            }
            Node::Inner(n) => {
                let mut all = Bound::EMPTY;
                for (j, c) in n.children.iter_mut().enumerate() {
                    if let Some(c) = c {
                        n.bounds[j] = Self::visit_mut(c, h - 1, base | (j << (BITS * h)), f);
                        all = all.union(&n.bounds[j]);
                    }
                }
                all
            }
        }
    }

    /// Whether `self` and `other` share their root node (test helper: true
    /// right after a clone).
    pub fn shares_root_with(&self, other: &TreeStore) -> bool {
        match (&self.root, &other.root) {
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            _ => false,
        }
    }

    /// Whether every stored bound equals the bound recomputed from the
    /// landmarks below it (test helper).
    pub fn bounds_are_exact(&self) -> bool {
        fn check(node: &Node) -> bool {
            match node {
                Node::Leaf(_) => true,
                Node::Inner(n) => n.children.iter().zip(&n.bounds).all(|(c, b)| match c {
                    Some(c) => c.bound() == *b && check(c),
                    None => *b == Bound::EMPTY,
                }),
            }
        }
        !self.stale && self.root.as_deref().is_none_or(check)
    }
}

impl LandmarkStore for TreeStore {
    fn get(&self, key: usize) -> Option<&Landmark> {
        if key >= self.capacity() {
            return None;
        }
        let mut node = self.root.as_deref()?;
        let mut h = self.height;
        loop {
            match node {
                Node::Leaf(lms) => return lms[slot(key, 0)].as_ref(),
                Node::Inner(n) => {
                    node = n.children[slot(key, h)].as_deref()?;
                    h -= 1;
                }
            }
        }
    }
    fn update<R>(&mut self, key: usize, f: impl FnOnce(&mut Landmark) -> R) -> Option<R> {
        // Look first, so a miss never copies a shared path.
        self.get(key)?;
        self.modify(key, false, |s| s.as_mut().map(f)).flatten()
    }
    fn insert(&mut self, key: usize, lm: Landmark) {
        if self.modify(key, true, |s| s.replace(lm).is_none()) == Some(true) {
            self.len += 1;
        }
    }
    fn remove(&mut self, key: usize) -> Option<Landmark> {
        self.get(key)?;
        let old = self.modify(key, false, Option::take).flatten();
        if old.is_some() {
            self.len -= 1;
        }
        old
    }
    fn len(&self) -> usize {
        self.len
    }
    fn for_each<F: FnMut(usize, &Landmark)>(&self, mut f: F) {
        if let Some(r) = &self.root {
            Self::visit(r, self.height, 0, &mut f);
        }
    }
    fn for_each_mut<F: FnMut(usize, &mut Landmark)>(&mut self, mut f: F) {
        let h = self.height;
        if let Some(r) = &mut self.root {
            Self::visit_mut(r, h, 0, &mut f);
        }
    }
    fn for_each_within<K, F>(&self, keep: K, mut f: F)
    where
        K: Fn(&Bound) -> bool,
        F: FnMut(usize, &Landmark),
    {
        if self.stale {
            return self.for_each(f);
        }
        if let Some(r) = &self.root {
            Self::visit_within(r, self.height, 0, &keep, &mut f);
        }
    }
    fn keep_bounds(&mut self, on: bool) {
        if on && self.stale {
            let h = self.height;
            if let Some(r) = &mut self.root {
                Self::visit_mut(r, h, 0, &mut |_, _| ());
            }
        }
        self.stale = !on;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lm(x: f64) -> Landmark {
        Landmark::new(
            Vector2::new(x, -x),
            Matrix2::identity() * x.abs().max(1.0),
            0,
        )
    }

    fn exercise<S: LandmarkStore>() {
        let mut s = S::default();
        assert!(s.is_empty());
        let keys = [0usize, 5, 15, 16, 17, 255, 256, 4095, 4096, 70_000, 3];
        for &k in &keys {
            s.insert(k, lm(k as f64));
        }
        assert_eq!(s.len(), keys.len());
        for &k in &keys {
            assert_eq!(s.get(k).unwrap().mean.x, k as f64);
        }
        assert!(s.get(1).is_none() && s.get(1 << 40).is_none());
        assert!(s.update(2, |_| ()).is_none());
        // ascending order
        let mut seen = Vec::new();
        s.for_each(|k, l| {
            assert_eq!(l.mean.x, k as f64);
            seen.push(k);
        });
        let mut sorted = keys.to_vec();
        sorted.sort();
        assert_eq!(seen, sorted);
        // replace does not change len
        s.insert(5, lm(50.0));
        assert_eq!(s.len(), keys.len());
        assert_eq!(s.get(5).unwrap().mean.x, 50.0);
        // remove
        assert_eq!(s.remove(16).unwrap().mean.x, 16.0);
        assert!(s.remove(16).is_none());
        assert!(s.get(16).is_none());
        assert_eq!(s.len(), keys.len() - 1);
        // copy independence, both directions
        let mut c = s.clone();
        c.update(70_000, |l| l.mean.x = -1.0).unwrap();
        c.insert(9, lm(9.0));
        c.remove(0);
        s.update(3, |l| l.seen = 7).unwrap();
        assert_eq!(s.get(70_000).unwrap().mean.x, 70_000.0);
        assert!(s.get(9).is_none() && s.get(0).is_some());
        assert_eq!(c.get(3).unwrap().seen, 1);
        assert_eq!(c.get(70_000).unwrap().mean.x, -1.0);
        c.for_each_mut(|_, l| l.misses += 1);
        s.for_each(|_, l| assert_eq!(l.misses, 0));
        c.for_each(|_, l| assert_eq!(l.misses, 1));
    }

    #[test]
    fn flat_store_semantics() {
        exercise::<FlatStore>();
    }

    #[test]
    fn tree_store_semantics() {
        exercise::<TreeStore>();
    }

    /// With the bounds off a search visits every landmark, and turning
    /// them back on makes them exact again.
    #[test]
    fn tree_bounds_can_be_switched_off_and_back_on() {
        let mut a = TreeStore::default();
        for k in 0..500 {
            a.insert(k, lm(k as f64));
        }
        let far = |b: &Bound| b.distance2(&Vector2::new(1e6, 0.0)) < 1.0;
        let count = |s: &TreeStore| {
            let mut n = 0;
            s.for_each_within(far, |_, _| n += 1);
            n
        };
        assert_eq!(count(&a), 0);
        a.keep_bounds(false);
        for k in 0..500 {
            a.update(k, |l| l.mean.x += 1e6);
        }
        assert_eq!(count(&a), 500);
        assert!(!a.bounds_are_exact());
        let b = a.clone();
        a.keep_bounds(true);
        assert!(a.bounds_are_exact() && count(&a) > 0);
        // the clone keeps its own (switched-off) state
        assert_eq!(count(&b), 500);
    }

    #[test]
    fn tree_clone_shares_until_written() {
        let mut a = TreeStore::default();
        for k in 0..1000 {
            a.insert(k, lm(k as f64));
        }
        let b = a.clone();
        assert!(a.shares_root_with(&b));
        // a read-only miss does not copy
        let mut c = a.clone();
        assert!(c.update(5000, |_| ()).is_none());
        assert!(c.shares_root_with(&a));
        a.update(10, |l| l.mean.y = 1.0).unwrap();
        assert!(!a.shares_root_with(&b));
        assert_eq!(b.get(10).unwrap().mean.y, -10.0);
    }

    /// After any sequence of inserts, updates, removals and whole-map
    /// writes, on a store and on its clones, every bound in the tree is the
    /// exact bound of the landmarks below it, and a search with a monotone
    /// predicate visits every landmark the predicate keeps (and only
    /// landmarks, in key order).
    #[test]
    fn tree_bounds_stay_exact_and_searches_miss_nothing() {
        use crate::rng::stream;
        use rand::RngExt;
        let mut rng = stream(21, &[0]);
        let mut stores = vec![TreeStore::default()];
        for step in 0..4000 {
            let i = rng.random_range(0..stores.len());
            let key = rng.random_range(0..600usize);
            let mut s = stores[i].clone();
            match rng.random_range(0..10) {
                0..=4 => {
                    let mean =
                        Vector2::new(rng.random_range(-99.0..99.0), rng.random_range(-99.0..99.0));
                    let v = rng.random_range(0.01..3.0);
                    let born = rng.random_range(0..50);
                    s.insert(key, Landmark::new(mean, Matrix2::identity() * v, born));
                }
                5..=6 => {
                    let (dx, seen) = (rng.random_range(-5.0..5.0), rng.random_range(1..5));
                    s.update(key, |l| {
                        l.mean.x += dx;
                        l.seen = seen;
                        l.cov *= 0.9;
                    });
                }
                7 => {
                    s.update(key, |l| l.misses += 1);
                }
                8 => {
                    s.remove(key);
                }
                _ => {
                    if step % 50 == 0 {
                        s.for_each_mut(|_, l| l.mean.y *= 0.99);
                    }
                }
            }
            assert!(s.bounds_are_exact(), "step {step}");
            if stores.len() < 8 {
                stores.push(s);
            } else {
                stores[i] = s;
            }
        }
        for s in &stores {
            assert!(s.bounds_are_exact());
            for _ in 0..20 {
                let c = Vector2::new(rng.random_range(-99.0..99.0), rng.random_range(-99.0..99.0));
                let r2 = rng.random_range(0.0f64..40.0).powi(2);
                let keep = |b: &Bound| b.distance2(&c) <= r2 || b.seen < 2;
                let mut all = Vec::new();
                s.for_each(|k, l| {
                    if keep(&l.bound()) {
                        all.push(k)
                    }
                });
                let mut visited = Vec::new();
                s.for_each_within(keep, |k, l| {
                    assert_eq!(s.get(k), Some(l));
                    visited.push(k)
                });
                assert!(visited.windows(2).all(|w| w[0] < w[1]));
                assert!(all.iter().all(|k| visited.binary_search(k).is_ok()));
            }
        }
    }
}
