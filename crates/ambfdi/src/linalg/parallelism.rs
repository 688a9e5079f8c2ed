//! The parallelism a linear-algebra routine may use, passed explicitly by its caller; nothing in
//! `linalg` sets a global (faer's `set_global_parallelism` is never called).

use faer::Par;

/// Threads a routine of this module may use. Either way its results are bit-identical: the
/// parallel kernels split only independent work (disjoint rows, columns or output blocks).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Parallelism {
    /// The calling thread only.
    Sequential,
    /// The rayon pool the call runs in: the global pool, or the one a host program chooses with
    /// `rayon::ThreadPool::install`.
    #[default]
    CurrentPool,
}

impl Parallelism {
    /// The same choice for faer's kernels (`Par::rayon(0)`: the current pool's thread count).
    pub(crate) fn faer(self) -> Par {
        match self {
            Parallelism::Sequential => Par::Seq,
            Parallelism::CurrentPool => Par::rayon(0),
        }
    }

    /// Number of threads available.
    pub(crate) fn threads(self) -> usize {
        match self {
            Parallelism::Sequential => 1,
            Parallelism::CurrentPool => rayon::current_num_threads(),
        }
    }
}
