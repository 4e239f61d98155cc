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

/// The instruction set the vector kernels run on, chosen once per process at run time: the
/// widest the CPU has (`MCA_ISA=avx512|avx2|baseline` in the environment asks for a narrower one,
/// to compare). The kernels are compiled for each (`exec::lanes`), whatever `-C target-cpu` the
/// crate was built with, and give bitwise the same results on each — IEEE operations lane by
/// lane, no fused multiply-add — so a run's result does not depend on the host.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Isa {
    /// SSE2, every x86-64 CPU (and every other architecture: the portable code).
    Baseline,
    /// AVX2 with FMA (Haswell, Zen and later; FMA is enabled for the compiler's choice of
    /// instructions, never contracted into the arithmetic).
    Avx2,
    /// AVX-512 F/DQ/VL (Skylake-SP, Ice Lake, Sapphire Rapids, Zen 4 and later).
    Avx512,
}

impl Isa {
    /// The widest instruction set of this CPU, or the narrower one `MCA_ISA` names (an unknown
    /// or unavailable name is ignored: the detected one runs).
    pub fn detected() -> Isa {
        static ISA: std::sync::OnceLock<Isa> = std::sync::OnceLock::new();
        *ISA.get_or_init(|| {
            let best = Isa::best();
            match std::env::var("MCA_ISA").ok().as_deref() {
                Some("baseline") => Isa::Baseline,
                Some("avx2") if best >= Isa::Avx2 => Isa::Avx2,
                _ => best,
            }
        })
    }

    /// The widest instruction set of this CPU (`MCA_ISA` not read), found once per process.
    pub fn best() -> Isa {
        static BEST: std::sync::OnceLock<Isa> = std::sync::OnceLock::new();
        *BEST.get_or_init(|| Isa::available().into_iter().max().unwrap_or(Isa::Baseline))
    }

    /// Every instruction set this CPU can run, narrowest first.
    pub fn available() -> Vec<Isa> {
        let mut v = vec![Isa::Baseline];
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                v.push(Isa::Avx2);
                if std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512dq")
                    && std::arch::is_x86_feature_detected!("avx512vl")
                {
                    v.push(Isa::Avx512);
                }
            }
        }
        v
    }

    /// Its name, as `MCA_ISA` takes it and the plan prints it.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Baseline => "baseline",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
        }
    }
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
