//! The many-body elastic pair law (docs/theory.md §2), with the resistance to relative
//! rotation and pair viscous damping; an unbonded contact's unilateral condition and friction
//! are [`crate::laws::contact`]'s.
//!
//! Psakhie, Shilko, Smolin et al., *Frattura ed Integrità Strutturale* 24 (2013) 26–59.
//! [`update_pair`] is the stateless kernel of one step for one pair: the strain distribution rule,
//! the mean-stress predictor term, the objective carrying of the tangential history (minimal
//! rotation plus twist about the pair axis), the resistance to relative rotation, unilateral
//! contact with Amontons friction, and the pair's share of the stored energy. The lane kernel
//! (`crate::exec::lanes::bonded_3d`) is a second execution of the same law, bitwise its result.

use crate::dim::{Dim, Linear};
use crate::pair::{Pair, PairKind};

/// Per-side constants of the law for one step.
#[derive(Clone, Copy, Debug)]
pub struct Side<D: Dim> {
    /// Shear modulus G (Pa).
    pub g: f64,
    /// Many-body coefficient D (dimensionless).
    pub d: f64,
    /// Predicted mean-stress increment Δσ_m of the automaton in this step (Pa).
    pub dsm: f64,
    /// P-wave modulus K + 4G/3 (Pa), for the viscous damping's normal stiffness.
    pub pm: f64,
    /// Angular velocity at mid-step (rad/s).
    pub w: D::Angular,
}

/// Settings of the pair law that hold for the whole scene.
#[derive(Clone, Copy, Debug)]
pub struct LawSettings {
    /// Time step (s).
    pub dt: f64,
    /// Friction coefficient μ of unbonded contacts (dimensionless).
    pub friction: f64,
    /// Whether bonded pairs resist relative rotation.
    pub rotational_resistance: bool,
    /// 2D thickness h (m), 0 in 3D: sets the contact face size ℓ (`ℓ = S/h` in 2D, `√S` in 3D).
    pub thickness_2d: f64,
    /// Fraction of critical damping α of the pair viscous damping (dimensionless).
    pub damping: f64,
    /// Bonds may be partly broken (a scene with fracture): weigh their forces by φ.
    pub partial_bonds: bool,
}

/// What one pair update returns beyond the pair's new state (the force and torques follow from
/// the state: [`Pair::force`], plus `damping_force` along `n`).
#[derive(Clone, Copy, Debug, Default)]
pub struct PairOutput<D: Dim> {
    /// Change of distance Δr (m) in this step.
    pub dr: f64,
    /// Tangential relative displacement Δu_t (m) in this step.
    pub du_t: D::Vector,
    /// Viscous damping force (N) on `i` along `n` (0 without damping).
    pub damping_force: f64,
    /// Elastic energy stored in the pair in this step (J).
    pub stored: f64,
    /// Energy dissipated in the pair in this step (J): viscous damping.
    pub damped: f64,
    /// Energy dissipated by friction slip in this step (J).
    pub slip: f64,
}

impl<D: Dim> PairOutput<D> {
    /// Equivalent strain increment of the pair in this step, `√(Δr² + |Δu_t|²/3)/r₀`
    /// (dimensionless), for the pair's distance `r0` (m) at the start of the step.
    pub fn strain_increment(&self, r0: f64) -> f64 {
        (self.dr * self.dr + self.du_t.norm2() / 3.0).sqrt() / r0
    }
}

/// Advance one pair by one step, given the new separation vector `d1 = x_j − x_i` (m) and its
/// length `r1` (m), the pair's reduced mass (kg, asked for only with damping) and the two sides'
/// constants.
#[inline(always)]
pub fn update_pair<D: Dim>(
    p: &mut Pair<D>,
    d1: D::Vector,
    r1: f64,
    si: &Side<D>,
    sj: &Side<D>,
    reduced_mass: impl Fn() -> f64,
    law: &LawSettings,
) -> PairOutput<D> {
    let dt = law.dt;
    let n1 = d1 * (1.0 / r1);
    let n0 = p.n;
    let r0 = p.r;
    let nh = (n0 + n1) * crate::dim::half_angle(n0.dot(&n1)).1;
    // Relative displacement of the contact point of j with respect to that of i:
    // Δ(x_j − x_i) − (ω_i × q_ij n_h + ω_j × q_ji n_h) Δt.
    let dd = d1 - n0 * r0;
    let du = dd - D::cross_wa(&((si.w * p.q_ij + sj.w * p.q_ji()) * dt), &nh);
    let du_t = du - n1 * du.dot(&n1);
    let dr = r1 - r0;
    let k = Kinematics {
        n1,
        nh,
        r1,
        dr,
        du_t,
        dr_work: dr,
        du_t_work: du_t,
    };
    update_pair_with(p, &k, si, sj, reduced_mass, law)
}

/// The kinematics of one pair in one step, in the frame of the pair's normal `n` (the bond
/// direction, or the face normal in finite-strain scenes).
#[derive(Clone, Copy, Debug)]
pub struct Kinematics<D: Dim> {
    /// New normal (unit vector).
    pub n1: D::Vector,
    /// Mid-step normal (unit vector; the twist axis).
    pub nh: D::Vector,
    /// New bond length r (m).
    pub r1: f64,
    /// Normal relative displacement driving the normal response (m).
    pub dr: f64,
    /// Tangential relative displacement driving the tangential response (m), ⟂ `n1`.
    pub du_t: D::Vector,
    /// Normal relative displacement on which the pair force works (m): `dr` unless the face and
    /// bond frames differ.
    pub dr_work: f64,
    /// Tangential relative displacement on which the pair force works (m).
    pub du_t_work: D::Vector,
}

/// [`update_pair`] given the step's kinematics.
#[inline(always)]
pub fn update_pair_with<D: Dim>(
    p: &mut Pair<D>,
    k: &Kinematics<D>,
    si: &Side<D>,
    sj: &Side<D>,
    reduced_mass: impl Fn() -> f64,
    law: &LawSettings,
) -> PairOutput<D> {
    let dt = law.dt;
    let n0 = p.n;
    let (n1, nh, r1, dr, du_t) = (k.n1, k.nh, k.r1, k.dr, k.du_t);
    // Carry the tangential history and the moment with the pair.
    let wsum = si.w + sj.w;
    let twist = 0.5 * D::twist_about(&wsum, &nh) * dt;
    let rot = D::pair_rotation(&n0, &n1, twist);
    let mut ti = D::rotate_tangent(&rot, &p.tau_i);
    let mut tj = D::rotate_tangent(&rot, &p.tau_j);
    ti -= n1 * ti.dot(&n1);
    tj -= n1 * tj.dot(&n1);
    let m0 = D::rotate_angular(&rot, &p.moment);
    let sig0 = p.sigma_mean();
    let tau0 = (ti + tj) * 0.5;

    // Strain distribution between the two sides (normal and tangential).
    let (gi, gj) = (si.g, sj.g);
    let (qi, qj) = (p.q_ij, p.q_ji());
    let inv = 1.0 / (2.0 * (gj * qi + gi * qj));
    let mi = si.d * si.dsm;
    let mj = sj.d * sj.dsm;
    let de_i = (2.0 * gj * dr + qj * (p.sig_j - p.sig_i + mj - mi)) * inv;
    let de_j = (2.0 * gi * dr + qi * (p.sig_i - p.sig_j + mi - mj)) * inv;
    p.sig_i += 2.0 * gi * de_i + mi;
    p.sig_j += 2.0 * gj * de_j + mj;
    let dg_i = (du_t * (2.0 * gj) + (tj - ti) * qj) * inv;
    let dg_j = (du_t * (2.0 * gi) + (ti - tj) * qi) * inv;
    p.tau_i = ti + dg_i * (2.0 * gi);
    p.tau_j = tj + dg_j * (2.0 * gj);
    // q_ji follows as r − q_ij: q_ij(1 + Δε_i) + q_ji(1 + Δε_j) = r₀ + Δr exactly.
    p.q_ij = qi * (1.0 + de_i);

    // Resistance to relative rotation (bonded pairs): M = −k (φ_i − φ_j), with
    // k = 2 I / (q_ij/G_i + q_ji/G_j) and I = S ℓ²/12 the second moment of the contact face.
    let mut stored_rot = 0.0;
    if p.kind == PairKind::Bonded && law.rotational_resistance {
        // 1/(q_ij/G_i + q_ji/G_j) = G_i G_j / (G_j q_ij + G_i q_ji) = 2 G_i G_j inv.
        let l2 = if law.thickness_2d > 0.0 {
            let l = p.area / law.thickness_2d;
            l * l
        } else {
            p.area
        };
        let k = p.area * l2 * (4.0 / 12.0) * gi * gj * inv;
        let dphi = (si.w - sj.w) * dt;
        let m1 = m0 - dphi * k;
        stored_rot = -(m0 + m1).dot(&dphi) * 0.5;
        p.moment = m1;
    } else {
        p.moment = m0;
    }

    let slip = if p.kind == PairKind::Contact {
        crate::laws::contact::unilateral_friction(p, law.friction, [gi, gj], [qi, qj], tau0, &du_t)
    } else {
        0.0
    };

    let sig1 = p.sigma_mean();
    let tau1 = p.tau_mean();
    // The ledger books the work the pair force does on the automata: on the displacement of the
    // contact points (`dr_work`, `du_t_work`), not on the kinematics that drive the law (they
    // differ by the face-frame correction when faces follow the deformation).
    let (dr_w, du_t_w) = (k.dr_work, &k.du_t_work);
    let mut stored = p.area * (0.5 * (sig0 + sig1) * dr_w + ((tau0 + tau1) * 0.5).dot(du_t_w))
        + stored_rot
        - slip;
    if law.partial_bonds {
        let (wn, wt) = p.weights();
        if wn != 1.0 || wt != 1.0 {
            stored = p.area
                * (wn * 0.5 * (sig0 + sig1) * dr_w + wt * ((tau0 + tau1) * 0.5).dot(du_t_w))
                + stored_rot
                - slip;
        }
    }
    let mut damping_force = 0.0;
    let mut damped = 0.0;
    if law.damping > 0.0 && p.kind != PairKind::Open {
        // Pair viscous damping on the normal relative velocity: c = 2α√(k_n m_ij) with the
        // normal stiffness k_n = S/(q_ij/M_i + q_ji/M_j), M = K + 4G/3 the P-wave modulus.
        let kn = p.area / (qi / si.pm + qj / sj.pm);
        let c = 2.0 * law.damping * (kn * reduced_mass()).sqrt();
        let rate = dr_w / dt;
        damping_force = c * rate;
        damped = c * rate * dr_w;
    }
    p.n = n1;
    p.r = r1;
    PairOutput {
        dr,
        du_t,
        damping_force,
        stored,
        damped,
        slip,
    }
}

crate::codec_struct!([D: Dim] Kinematics<D> { n1, nh, r1, dr, du_t, dr_work, du_t_work });
