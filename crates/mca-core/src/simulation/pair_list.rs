//! The pair list: every pair (bonded, contact, candidate) sorted by `(i, j)`, the per-pair arrays
//! of the step beside it, and each automaton's pairs through a CSR adjacency. The field list
//! below is the one place that names every per-pair array; the checkpoint codec is generated
//! from it ([`PairList::encode`], [`PairList::decode`]).

use super::*;
use crate::checkpoint::{Codec, Reader, Writer};

/// The pairs and their adjacency.
pub(super) struct PairList<D: Dim> {
    /// The pairs, sorted by `(i, j)`, `i < j`.
    pub(super) pairs: Vec<Pair<D>>,
    /// Per pair: this step's new distance and damping force.
    pub(super) scratch: Vec<PairScratch>,
    /// Per pair: the new separation vector (m), kept only in finite-strain scenes (not part of
    /// the state: recomputed every step).
    pub(super) face_d1: Vec<D::Vector>,
    /// Per pair: the kinematics the passes after the law read (scenes with plasticity, fracture
    /// or heat sources; empty otherwise).
    pub(super) motion: Vec<PairMotion<D>>,
    /// Per automaton `k`: its pairs are `adj[adj_start[k]..adj_start[k + 1]]`.
    pub(super) adj_start: Vec<u32>,
    /// Pair index × 2 + side (0: the automaton is the pair's `i`, 1: its `j`), in pair order.
    pub(super) adj: Vec<u32>,
}

impl<D: Dim> PairList<D> {
    /// An empty list.
    pub(super) fn new() -> Self {
        PairList {
            pairs: Vec::new(),
            scratch: Vec::new(),
            face_d1: Vec::new(),
            motion: Vec::new(),
            adj_start: Vec::new(),
            adj: Vec::new(),
        }
    }

    /// Write the state (every array but the per-step `face_d1`).
    pub(super) fn encode(&self, w: &mut Writer) {
        self.pairs.put(w);
        self.scratch.put(w);
        self.motion.put(w);
        self.adj_start.put(w);
        self.adj.put(w);
    }

    /// Read what [`Self::encode`] wrote.
    pub(super) fn decode(r: &mut Reader<'_>) -> Result<Self> {
        Ok(PairList {
            pairs: Codec::get(r)?,
            scratch: Codec::get(r)?,
            face_d1: Vec::new(),
            motion: Codec::get(r)?,
            adj_start: Codec::get(r)?,
            adj: Codec::get(r)?,
        })
    }
}
