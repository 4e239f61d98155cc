//! Spatial ordering of the automata: Morton (Z-order) permutations.
//!
//! The step reads, for every pair, the state of both automata; when automata close in space are
//! close in memory, those reads come from cache lines already loaded. Lattice packings are built
//! in that order, but a scene assembled from scattered points, or material stirred by a tool for
//! a long time, is not. [`Simulation::reorder`](crate::Simulation::reorder) sorts the automata
//! along a Morton curve of their current positions and returns the [`Permutation`], so that a
//! caller holding its own per-automaton arrays (a thermal model, a tool's contact list) can apply
//! the same order to them.
//!
//! A permutation is stored as `order[new] = old` and its inverse `rank[old] = new`.

use crate::error::{McaError, Result};

/// A permutation of the automata: automaton `old` of the previous numbering becomes automaton
/// `rank(old)`; automaton `new` was `order(new)`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Permutation {
    order: Vec<u32>,
    rank: Vec<u32>,
}

crate::codec_struct!([] Permutation { order, rank });

/// Bits of each coordinate in a Morton key (3 × 21 = 63 bits).
const BITS: u32 = 21;

/// Spread the low 21 bits of `v` so that bit `b` lands at bit `3b`.
fn spread3(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// Spread the low 21 bits of `v` so that bit `b` lands at bit `2b`.
fn spread2(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | (x << 16)) & 0x0000_ffff_0000_ffff;
    x = (x | (x << 8)) & 0x00ff_00ff_00ff_00ff;
    x = (x | (x << 4)) & 0x0f0f_0f0f_0f0f_0f0f;
    x = (x | (x << 2)) & 0x3333_3333_3333_3333;
    x = (x | (x << 1)) & 0x5555_5555_5555_5555;
    x
}

/// Morton key of the integer cell `q` in `dims` (2 or 3) dimensions.
pub fn morton_key(q: [u64; 3], dims: usize) -> u64 {
    if dims == 2 {
        spread2(q[0]) | (spread2(q[1]) << 1)
    } else {
        spread3(q[0]) | (spread3(q[1]) << 1) | (spread3(q[2]) << 2)
    }
}

impl Permutation {
    /// The permutation that changes nothing, for `n` automata.
    pub fn identity(n: usize) -> Self {
        let order: Vec<u32> = (0..n as u32).collect();
        Permutation {
            rank: order.clone(),
            order,
        }
    }

    /// The permutation with `order[new] = old`. Refused unless `order` holds every index
    /// `0..order.len()` exactly once.
    pub fn from_order(order: Vec<u32>) -> Result<Self> {
        let n = order.len();
        if n > u32::MAX as usize {
            return Err(McaError::Invalid(format!(
                "a permutation of {n} automata: at most {} are supported",
                u32::MAX
            )));
        }
        let mut rank = vec![u32::MAX; n];
        for (new, &old) in order.iter().enumerate() {
            let slot = rank.get_mut(old as usize).ok_or_else(|| {
                McaError::Invalid(format!(
                    "permutation of {n} automata names automaton {old}, allowed 0..{n}"
                ))
            })?;
            if *slot != u32::MAX {
                return Err(McaError::Invalid(format!(
                    "permutation names automaton {old} twice (at {} and {new})",
                    slot
                )));
            }
            *slot = new as u32;
        }
        Ok(Permutation { order, rank })
    }

    /// A pseudo-random permutation of `n` automata, the same for the same `seed` on every
    /// machine (Fisher–Yates on a 64-bit linear congruential generator): a scattered numbering,
    /// to measure what the ordering is worth or to test that results do not depend on it.
    pub fn shuffled(n: usize, seed: u64) -> Result<Self> {
        let mut order: Vec<u32> = (0..n as u32).collect();
        let mut s = seed;
        for k in (1..n).rev() {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            order.swap(k, ((s >> 33) % (k as u64 + 1)) as usize);
        }
        Self::from_order(order)
    }

    /// The Morton (Z-order) permutation of `points` (m; unused coordinates 0) on cells of size
    /// `cell` (m) in `dims` (2 or 3) dimensions: automata sorted by the key of the cell they are
    /// in, ties kept in their present order (the result depends on the points only, never on
    /// threads or timing). Non-finite coordinates or cell sizes are refused.
    pub fn morton(points: &[[f64; 3]], cell: f64, dims: usize) -> Result<Self> {
        if !(cell.is_finite() && cell > 0.0) {
            return Err(McaError::OutOfRange {
                name: "Morton cell size (m)",
                value: cell,
                allowed: "finite and > 0",
            });
        }
        let mut lo = [f64::INFINITY; 3];
        for p in points {
            for k in 0..3 {
                if !p[k].is_finite() {
                    return Err(McaError::OutOfRange {
                        name: "automaton coordinate (m) to order",
                        value: p[k],
                        allowed: "finite",
                    });
                }
                lo[k] = lo[k].min(p[k]);
            }
        }
        let top = ((1u64 << BITS) - 1) as f64;
        let mut keyed: Vec<(u64, u32)> = points
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let mut q = [0u64; 3];
                for k in 0..dims.min(3) {
                    q[k] = ((p[k] - lo[k]) / cell).floor().clamp(0.0, top) as u64;
                }
                (morton_key(q, dims), i as u32)
            })
            .collect();
        // (key, old index) pairs are distinct: an unstable sort is deterministic.
        keyed.sort_unstable();
        Self::from_order(keyed.into_iter().map(|(_, i)| i).collect())
    }

    /// Number of automata.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// Whether it permutes nothing at all (no automata).
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// Whether every automaton keeps its index.
    pub fn is_identity(&self) -> bool {
        self.order.iter().enumerate().all(|(k, &o)| k as u32 == o)
    }

    /// `order[new] = old`.
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// `rank[old] = new`.
    pub fn rank(&self) -> &[u32] {
        &self.rank
    }

    /// Reorder a per-automaton array in place (`v[new] = v_before[order[new]]`). An empty array
    /// (an optional field not in use) is left empty; any other length than the permutation's is
    /// refused.
    pub fn apply<T: Clone>(&self, v: &mut Vec<T>) -> Result<()> {
        if v.is_empty() {
            return Ok(());
        }
        if v.len() != self.len() {
            return Err(McaError::Invalid(format!(
                "per-automaton array of length {} reordered by a permutation of {} automata",
                v.len(),
                self.len()
            )));
        }
        self.gather(v);
        Ok(())
    }

    /// [`Permutation::apply`] for arrays known to have the right length (or none).
    pub(crate) fn gather<T: Clone>(&self, v: &mut Vec<T>) {
        if v.is_empty() {
            return;
        }
        debug_assert_eq!(v.len(), self.len());
        let old = std::mem::take(v);
        v.extend(self.order.iter().map(|&o| old[o as usize].clone()));
    }

    /// Renumber automaton indices in place (`i ← rank[i]`). Refused if one is out of range.
    pub fn renumber(&self, idx: &mut [u32]) -> Result<()> {
        let n = self.len();
        for i in idx.iter_mut() {
            *i = *self.rank.get(*i as usize).ok_or_else(|| {
                McaError::Invalid(format!("automaton index {i} out of range 0..{n}"))
            })?;
        }
        Ok(())
    }

    /// The permutation `other ∘ self`: `self` first, then `other`.
    pub fn then(&self, other: &Permutation) -> Result<Permutation> {
        if other.len() != self.len() {
            return Err(McaError::Invalid(format!(
                "composing permutations of {} and {} automata",
                self.len(),
                other.len()
            )));
        }
        Permutation::from_order(
            other
                .order
                .iter()
                .map(|&mid| self.order[mid as usize])
                .collect(),
        )
    }
}

/// State held per automaton as arrays indexed by automaton (a block of a structure of arrays:
/// the automata's own arrays, the plastic state, the heat sources, the sleep flags). Each block
/// lists its arrays once ([`per_automaton!`]); renumbering, appending copies of automata (ghost
/// automata of a neighbouring subdomain, or automata migrating in) and dropping the last ones
/// (ghosts, or automata that migrated out after a renumbering put them last) are generated from
/// that list, so a law never sees any of it. An empty array — a field the scene does not use —
/// stays empty through all three.
// `extend_from` and `truncate` are the ghost and migration operations of the distributed solver
// (crates/mca-mpi, to come); tested in `simulation::automata`.
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) trait PerAutomaton {
    /// Move every array's entries with their automata ([`Permutation::gather`]).
    fn permute(&mut self, p: &Permutation);
    /// Append, to every array in use, the entries of the automata `idx` of `src` (a block of
    /// the same scene), in that order.
    fn extend_from(&mut self, src: &Self, idx: &[usize]);
    /// Keep the first `n` automata of every array.
    fn truncate(&mut self, n: usize);
}

/// `per_automaton!([generics] Type { field, ... })`: [`PerAutomaton`] for a struct whose listed
/// fields are `Vec`s indexed by automaton.
macro_rules! per_automaton {
    ([$($g:tt)*] $t:ty { $($f:ident),* $(,)? }) => {
        impl<$($g)*> $crate::order::PerAutomaton for $t {
            fn permute(&mut self, p: &$crate::order::Permutation) {
                $( p.gather(&mut self.$f); )*
            }
            fn extend_from(&mut self, src: &Self, idx: &[usize]) {
                $(
                    if !src.$f.is_empty() {
                        self.$f.extend(idx.iter().map(|&i| src.$f[i].clone()));
                    }
                )*
            }
            fn truncate(&mut self, n: usize) {
                $( self.$f.truncate(n); )*
            }
        }
    };
}
pub(crate) use per_automaton;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_interleave_bits() {
        assert_eq!(morton_key([1, 0, 0], 3), 1);
        assert_eq!(morton_key([0, 1, 0], 3), 2);
        assert_eq!(morton_key([0, 0, 1], 3), 4);
        assert_eq!(morton_key([2, 0, 0], 3), 8);
        assert_eq!(morton_key([3, 3, 3], 3), 63);
        assert_eq!(morton_key([1, 1, 0], 2), 3);
        assert_eq!(morton_key([2, 0, 0], 2), 4);
        let top = (1u64 << BITS) - 1;
        assert_eq!(morton_key([top, top, top], 3), (1u64 << 63) - 1);
        assert_eq!(spread2(top).count_ones(), 21);
    }

    #[test]
    fn morton_orders_a_shuffled_square_into_quadrants() {
        // A 4 × 4 grid listed backwards: the Z curve visits the lower-left 2 × 2 quadrant first.
        let mut pts = Vec::new();
        for y in (0..4).rev() {
            for x in (0..4).rev() {
                pts.push([x as f64, y as f64, 0.0]);
            }
        }
        let p = Permutation::morton(&pts, 1.0, 2).unwrap();
        let first: Vec<[f64; 3]> = p.order()[..4].iter().map(|&o| pts[o as usize]).collect();
        assert_eq!(
            first,
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [1.0, 1.0, 0.0]
            ]
        );
        for (new, &old) in p.order().iter().enumerate() {
            assert_eq!(p.rank()[old as usize] as usize, new);
        }
        let mut v: Vec<usize> = (0..16).collect();
        p.apply(&mut v).unwrap();
        assert_eq!(v[0], 15);
        let back = Permutation::from_order(p.rank().to_vec()).unwrap();
        assert!(p.then(&back).unwrap().is_identity());
    }

    #[test]
    fn bad_permutations_are_refused() {
        assert!(Permutation::from_order(vec![0, 0]).is_err());
        assert!(Permutation::from_order(vec![0, 2]).is_err());
        let p = Permutation::identity(3);
        assert!(p.apply(&mut vec![1.0; 2]).is_err());
        assert!(p.renumber(&mut [3]).is_err());
        assert!(Permutation::morton(&[[f64::NAN, 0.0, 0.0]], 1.0, 3).is_err());
        assert!(Permutation::morton(&[[0.0; 3]], 0.0, 3).is_err());
        let mut empty: Vec<f64> = Vec::new();
        assert!(p.apply(&mut empty).is_ok());
    }
}
