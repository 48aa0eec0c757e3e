//! Data parallelism behind the `parallel` feature: with it, [`prelude`] is
//! rayon's; without it, the same method names run sequentially on the
//! standard iterators, so the code that uses them is written once. Every
//! random draw comes from a stream keyed by the particle or row, so both
//! give the same results to the bit.

/// Worker threads: rayon's current pool, or 1 without `parallel`.
pub fn current_num_threads() -> usize {
    #[cfg(feature = "parallel")]
    {
        rayon::current_num_threads()
    }
    #[cfg(not(feature = "parallel"))]
    {
        1
    }
}

/// `use crate::par::prelude::*` in place of `use rayon::prelude::*`.
#[cfg(feature = "parallel")]
pub mod prelude {
    pub use rayon::prelude::*;
}

/// Sequential stand-ins for the rayon methods metapf uses.
#[cfg(not(feature = "parallel"))]
pub mod prelude {
    /// `par_chunks*` and `par_iter` on slices, as `chunks*` and `iter`.
    pub trait ParallelSlice<T> {
        /// [`slice::iter`].
        fn par_iter(&self) -> std::slice::Iter<'_, T>;
        /// [`slice::chunks`].
        fn par_chunks(&self, n: usize) -> std::slice::Chunks<'_, T>;
        /// [`slice::chunks_exact`].
        fn par_chunks_exact(&self, n: usize) -> std::slice::ChunksExact<'_, T>;
    }
    impl<T> ParallelSlice<T> for [T] {
        fn par_iter(&self) -> std::slice::Iter<'_, T> {
            self.iter()
        }
        fn par_chunks(&self, n: usize) -> std::slice::Chunks<'_, T> {
            self.chunks(n)
        }
        fn par_chunks_exact(&self, n: usize) -> std::slice::ChunksExact<'_, T> {
            self.chunks_exact(n)
        }
    }

    /// `par_chunks_mut` and `par_iter_mut` on slices.
    pub trait ParallelSliceMut<T> {
        /// [`slice::chunks_mut`].
        fn par_chunks_mut(&mut self, n: usize) -> std::slice::ChunksMut<'_, T>;
        /// [`slice::iter_mut`].
        fn par_iter_mut(&mut self) -> std::slice::IterMut<'_, T>;
    }
    impl<T> ParallelSliceMut<T> for [T] {
        fn par_chunks_mut(&mut self, n: usize) -> std::slice::ChunksMut<'_, T> {
            self.chunks_mut(n)
        }
        fn par_iter_mut(&mut self) -> std::slice::IterMut<'_, T> {
            self.iter_mut()
        }
    }

    /// `into_par_iter` as `into_iter`.
    pub trait IntoParallelIterator: IntoIterator + Sized {
        /// [`IntoIterator::into_iter`].
        fn into_par_iter(self) -> Self::IntoIter {
            self.into_iter()
        }
    }
    impl<I: IntoIterator> IntoParallelIterator for I {}

    /// rayon's iterator adaptors that have no std counterpart.
    pub trait ParallelIterator: Iterator + Sized {
        /// A scheduling hint: nothing to do on one thread.
        fn with_min_len(self, _min: usize) -> Self {
            self
        }
        /// `map` with one scratch value made by `init` (rayon makes one per
        /// task; here there is one task).
        fn map_init<S, R>(
            self,
            init: impl FnOnce() -> S,
            mut f: impl FnMut(&mut S, Self::Item) -> R,
        ) -> impl Iterator<Item = R> {
            let mut scratch = init();
            self.map(move |x| f(&mut scratch, x))
        }
        /// Unzips the pairs into `a` and `b` (cleared first).
        fn unzip_into_vecs<A, B>(self, a: &mut Vec<A>, b: &mut Vec<B>)
        where
            Self: Iterator<Item = (A, B)>,
        {
            a.clear();
            b.clear();
            for (x, y) in self {
                a.push(x);
                b.push(y);
            }
        }
    }
    impl<I: Iterator> ParallelIterator for I {}
}
