//! How the step's loops run, apart from what they compute: the parallelism (a value, never a
//! test inside a law), the fixed chunks whose sums make every thread count give the same bits,
//! the pool, prefetching, and the vector lanes of the law ([`lanes`]). Nothing here is a
//! constitutive equation but the lane kernel, which is a second execution of
//! [`crate::laws::many_body`], bitwise its result.

use crate::dim::Dim;
use crate::error::{McaError, Result};
use crate::pair::Pair;
use rayon::prelude::*;

pub mod lanes;

/// How the step runs in parallel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Parallelism {
    /// One thread.
    #[default]
    Sequential,
    /// A rayon pool of this many threads (results are bitwise identical to sequential).
    Threads(usize),
}

crate::codec_enum!([] Parallelism { 0 => Sequential, 1 => Threads(t) });

/// Pairs per chunk of the energy reduction: fixed, so sums are the same for any thread count.
pub const CHUNK: usize = 2048;

/// Automata per chunk of the radial return (fixed: its dissipation sums the same for any thread
/// count).
pub const RETURN_CHUNK: usize = 1024;

/// Automata per chunk of the kick and the drift.
pub const KICK_CHUNK: usize = 2048;

/// An optional per-automaton array in chunks of `size`, or `None` for every chunk: to zip with
/// the other arrays of a chunked loop over the automata (which sets the number of chunks).
pub fn opt_chunks<T>(v: Option<&mut [T]>, size: usize) -> impl Iterator<Item = Option<&mut [T]>> {
    v.into_iter()
        .flat_map(move |v| v.chunks_mut(size))
        .map(Some)
        .chain(std::iter::repeat_with(|| None))
}

/// [`opt_chunks`] for the pool: `n` values (the length of the arrays it is zipped with).
pub fn opt_par_chunks<T: Send>(
    v: Option<&mut [T]>,
    n: usize,
    size: usize,
) -> impl IndexedParallelIterator<Item = Option<&mut [T]>> {
    match v {
        Some(v) => rayon::iter::Either::Left(v.par_chunks_mut(size).map(Some)),
        None => rayon::iter::Either::Right((0..n.div_ceil(size)).into_par_iter().map(|_| None)),
    }
}

/// Run `f` on the pool, or here without one.
pub fn run<R: Send>(
    pool: &Option<std::sync::Arc<rayon::ThreadPool>>,
    f: impl FnOnce() -> R + Send,
) -> R {
    match pool {
        Some(p) => p.install(f),
        None => f(),
    }
}

/// The pool of `parallelism` (`None`: one thread).
pub fn make_pool(parallelism: Parallelism) -> Result<Option<std::sync::Arc<rayon::ThreadPool>>> {
    Ok(match parallelism {
        Parallelism::Sequential => None,
        Parallelism::Threads(t) => Some(std::sync::Arc::new(
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .map_err(|e| McaError::Invalid(format!("cannot start {t} threads: {e}")))?,
        )),
    })
}

/// How far ahead of the geometry's first touch the pairs are prefetched (pairs).
pub const PREFETCH_PAIRS: usize = 32;

/// Ask the memory system for the cache lines of pair `p` (a hint, no load: the first touch of
/// each pair in a step otherwise waits on memory). Three fields 64 B apart cover the 160 B of a
/// 3D pair whatever its alignment.
#[inline(always)]
pub fn prefetch_pair<D: Dim>(p: &Pair<D>) {
    #[cfg(target_arch = "x86_64")]
    {
        safe_arch::prefetch_t0(&p.n);
        safe_arch::prefetch_t0(&p.tau_i);
        safe_arch::prefetch_t0(&p.i);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}
