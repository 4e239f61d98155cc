//! Bond formation by plastic work — micro-welding (docs/theory.md §7).
//!
//! Smolin et al., *Defence Technology* 14 (2018) 643–656: an unbonded pair compressed to yield
//! accumulates the plastic work of its two automata; at the bond energy `W_b` it becomes a bond.
//! The per-pair application (which pairs, the events) is `Simulation`'s breaking pass
//! (`simulation/breaking.rs`).

use crate::dim::Dim;
use crate::pair::{Pair, PairKind};

/// One step of micro-welding of the contact `p`: compressed to yield (`|σ̄| ≥ σ_Y`, `sy` the
/// yield stress of the weaker side, Pa), it accumulates in `p.aux` the mean of its automata's
/// plastic work density increments `dwp` (J/m³) of this step; at the bond energy `wb` (J/m³) it
/// becomes a bond with its current (compressive) forces, free to carry tension. Returns whether
/// it welded in this step.
#[inline]
pub fn weld_step<D: Dim>(p: &mut Pair<D>, sy: f64, dwp: [f64; 2], wb: f64) -> bool {
    let s = p.sigma_mean();
    if s < 0.0 && -s >= sy {
        p.aux += 0.5 * (dwp[0] + dwp[1]);
        if p.aux >= wb {
            p.kind = PairKind::Bonded;
            p.aux = 1.0;
            p.crack = false;
            p.moment = D::Angular::default();
            return true;
        }
    }
    false
}
