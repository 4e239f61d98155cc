//! Unbonded contact: the unilateral condition and Amontons friction (docs/theory.md §2 and §7).
//!
//! Smolin et al., *Defence Technology* 14 (2018) 643–656 (unbonded pairs of the welding model).
//! A contact carries the many-body law's normal and tangential specific forces
//! ([`crate::laws::many_body`]) while it is compressed; this law is applied to it after that
//! update, in the same step.

use crate::dim::{Dim, Linear};
use crate::pair::Pair;

/// The unilateral condition and Amontons friction on the contact `p` after the elastic update
/// of its specific forces: a contact that would pull separates (its forces drop to zero); a
/// compressed one whose mean tangential specific force exceeds `μ |σ̄|` (`friction` = μ) slips
/// back to the friction cone. `g` are both sides' shear moduli (Pa), `q` their arms (m),
/// `tau0` the mean tangential specific force carried from the start of the step (Pa) and
/// `du_t` the step's tangential relative displacement (m). Returns the work dissipated by the
/// slip (J): the work put in minus the change of the tangential elastic energy `S|τ̄|²/(2k)`,
/// `k = 2G_iG_j/(G_j q_ij + G_i q_ji)` the tangential pair stiffness.
#[inline(always)]
pub fn unilateral_friction<D: Dim>(
    p: &mut Pair<D>,
    friction: f64,
    g: [f64; 2],
    q: [f64; 2],
    tau0: D::Vector,
    du_t: &D::Vector,
) -> f64 {
    let ([gi, gj], [qi, qj]) = (g, q);
    let s = p.sigma_mean();
    if s > 0.0 {
        // Unilateral: a contact that would pull separates.
        p.reset_stress();
        return 0.0;
    }
    let t = p.tau_mean();
    let tn = t.norm2().sqrt();
    let limit = friction * (-s);
    if tn > limit {
        // Amontons: scale the tangential history back to the friction cone.
        let f = if tn > 0.0 { limit / tn } else { 0.0 };
        p.tau_i *= f;
        p.tau_j *= f;
        let t1 = p.tau_mean();
        let k = 2.0 * gi * gj / (gj * qi + gi * qj);
        let w_in = ((tau0 + t1) * 0.5).dot(du_t);
        return (w_in - (t1.norm2() - tau0.norm2()) / (2.0 * k)).max(0.0) * p.area;
    }
    0.0
}
