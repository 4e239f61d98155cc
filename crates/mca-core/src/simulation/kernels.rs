use super::*;

/// One automaton's outputs in the gather: index, force, torque, stress.
/// The arm of a pair in the homogenization and the torques: the bond direction (the pair normal
/// unless faces follow the deformation).
#[inline(always)]
pub(super) fn arm<D: Dim>(
    p: &Pair<D>,
    k: usize,
    face_d1: &[D::Vector],
    s: &PairScratch,
    faces: bool,
) -> D::Vector {
    if faces {
        face_d1[k] * (1.0 / s.r1)
    } else {
        p.n
    }
}

/// The geometry of a contact candidate (`Open` pair) at the new separation `d1` (length `r1`,
/// m), for diameters `di`, `dj` (m): it becomes a contact, stress-free where the surfaces met in
/// this step — at the contact distance if it came from outside it (the overlap of this step is
/// not lost), at the start-of-step distance if it was already inside (a bond that broke open in
/// tension, or a contact the many-body term pulled to zero force, while closer than the contact
/// distance: starting such a pair at the contact distance would hand it the elastic energy of
/// an overlap no force ever worked through, and weld–break chatter then pumps energy); or it
/// stays a candidate and keeps its distance at the start of the next step in `r`.
#[inline(always)]
pub(super) fn open_pair_geometry<D: Dim>(
    p: &mut Pair<D>,
    d1: D::Vector,
    r1: f64,
    di: f64,
    dj: f64,
) {
    let rc = 0.5 * (di + dj);
    let r_free = rc.min(p.r);
    if r1 < r_free {
        p.kind = PairKind::Contact;
        p.reset_stress();
        p.n = d1 * (1.0 / r1);
        p.r = r_free;
        p.q_ij = r_free * di / (di + dj);
    } else {
        p.r = r1;
    }
}

/// A pair's separation `x_j − x_i` (m) from the positions `x`, the minimum image on the
/// periodic axes `per`: the one expression of it that the geometry, the law and the faces
/// evaluate (so that each gets it bitwise as the others did; the sweeps' lane form is
/// [`image`] of the same difference).
#[inline(always)]
pub(super) fn separation<D: Dim>(
    per: &[Option<PeriodicAxis>; 3],
    x: &[D::Vector],
    p: &Pair<D>,
) -> D::Vector {
    Simulation::<D>::min_image(per, x[p.j as usize] - x[p.i as usize])
}

/// Step 4a for one pair: its new separation (minimum image, `per`) from the positions `x` (m),
/// its length into `s.r1`, and a contact candidate's geometry ([`open_pair_geometry`], diameters
/// `diam`).
#[inline(always)]
pub(super) fn pair_geometry<D: Dim>(
    per: &[Option<PeriodicAxis>; 3],
    x: &[D::Vector],
    diam: &[f64],
    p: &mut Pair<D>,
    s: &mut PairScratch,
) {
    let (i, j) = (p.i as usize, p.j as usize);
    let d1 = separation(per, x, p);
    let r1 = d1.norm2().sqrt();
    s.r1 = r1;
    if p.kind == PairKind::Open {
        open_pair_geometry(p, d1, r1, diam[i], diam[j]);
    }
}

/// [`pair_geometry`], then (sequential) the pair's two predictor terms added to its automata's
/// sums in `dsm` (m³, before the division by the volume).
#[inline(always)]
pub(super) fn pair_geometry_scatter<D: Dim>(
    per: &[Option<PeriodicAxis>; 3],
    x: &[D::Vector],
    diam: &[f64],
    p: &mut Pair<D>,
    s: &mut PairScratch,
    dsm: &mut [f64],
) {
    pair_geometry(per, x, diam, p, s);
    if p.kind != PairKind::Open {
        let t = predictor_terms(p, s.r1);
        dsm[p.i as usize] += t[0];
        dsm[p.j as usize] += t[1];
    }
}

/// The minimum image of the separation `d` (m) on the periodic axes `per` — with `PER` false
/// (no periodic axis: the common case, decided once per sweep) `d` itself, and no test per
/// component in the sweep's inner loops.
#[inline(always)]
pub(super) fn image<D: Dim, const PER: bool>(
    per: &[Option<PeriodicAxis>; 3],
    d: D::Vector,
) -> D::Vector {
    if PER {
        Simulation::<D>::min_image(per, d)
    } else {
        d
    }
}

/// Step 4b's finish for automaton `i`: `Δσ_m = K_m Σ q S Δr/r / Ω` (Pa) from its summed
/// predictor terms `sum` (m³), with its material's `K_m` and its volume Ω (m³).
#[inline(always)]
pub(super) fn predictor_increment(
    coeffs: &[LawCoefficients],
    mat: &[u16],
    vol: &[f64],
    i: usize,
    sum: f64,
) -> f64 {
    coeffs[mat[i] as usize].k_m * sum / vol[i]
}

/// A pair's terms `q S Δr/r` (m³) of the mean-stress predictor of its first and second
/// automaton at the new distance `r1` (m); a contact candidate adds +0 (a bitwise no-op to the
/// sums, which start at +0 and so can never be −0).
#[inline(always)]
pub(super) fn predictor_terms<D: Dim>(p: &Pair<D>, r1: f64) -> [f64; 2] {
    if p.kind == PairKind::Open {
        [0.0; 2]
    } else {
        [
            p.q_ij * p.area * (r1 - p.r) / p.r,
            p.q_ji() * p.area * (r1 - p.r) / p.r,
        ]
    }
}

/// A pair's terms of the gather (step 6), scattered to its two automata right after its law
/// step: the force on `i` (N, with the damping force `fd` along `n`) and its opposite on `j`,
/// the torques (N·m), and both sides' `q S n ⊗ t` (N·m, the stress before the division by the
/// volume). The operations are the gather's, and a sequential loop over the pairs adds each
/// automaton's terms in its adjacency order (pair order), so the sums are bitwise the gather's.
/// `FORCE`: the forces and torques; `STRESS`: the stresses; `PARTIAL`: weigh a partly broken
/// bond; `FACES`: finite-strain faces, whose arm `b` (the unit bond vector, [`arm`]) differs from
/// the face normal `n` (without faces `b` is not read). The sums' element 0 is automaton `a0`'s.
#[inline(always)]
pub(crate) fn scatter_pair<
    D: Dim,
    const FORCE: bool,
    const STRESS: bool,
    const PARTIAL: bool,
    const FACES: bool,
>(
    p: &Pair<D>,
    fd: f64,
    b: &D::Vector,
    f: &mut [D::Vector],
    torque: &mut [D::Angular],
    stress: &mut [Sym3],
    a0: usize,
) {
    let (i, j) = (p.i as usize - a0, p.j as usize - a0);
    let (wn, wt) = if PARTIAL { p.weights() } else { (1.0, 1.0) };
    let b = if FACES { b } else { &p.n };
    if FORCE {
        let tau = p.tau_mean() * (wt * p.area);
        let force = p.n * (wn * p.sigma_mean() * p.area + fd) + tau;
        let arm = if FACES {
            D::cross_ab(b, &force)
        } else {
            D::cross_ab(&p.n, &tau)
        };
        f[i] += force;
        torque[i] += arm * p.q_ij + p.moment;
        f[j] -= force;
        torque[j] += arm * p.q_ji() - p.moment;
    }
    if STRESS {
        for (k, side_j) in [(i, false), (j, true)] {
            let (q, tr) = side_traction(p, side_j, wn, wt);
            homogenization::add_face::<D>(&mut stress[k], q, p.area, b, &tr);
        }
    }
}

/// Lane `l`'s kinematics from the lane kernel's outputs, as [`law_step`] records them.
#[inline(always)]
pub(super) fn lane_motion<D: Dim>(o: &crate::exec::lanes::Outputs, l: usize) -> PairMotion<D> {
    PairMotion {
        deq: o.deq.0[l],
        dr: o.dr.0[l],
        dut: D::vec(o.du_t.get(l).into()),
        heat: o.heat.0[l],
    }
}

/// One pair's step of the law (step 5 of the pipeline); returns its stored, damped and slip
/// energies (J).
#[inline(always)]
pub(super) fn law_step<D: Dim, const MOTION: bool>(
    c: &LawContext<'_, D>,
    p: &mut Pair<D>,
    s: &mut PairScratch,
    m: Option<&mut PairMotion<D>>,
    dsm: [f64; 2],
) -> [f64; 3] {
    if p.kind == PairKind::Open {
        s.fd = 0.0;
        if let Some(m) = m {
            m.heat = 0.0;
        }
        return [0.0; 3];
    }
    let side = |i: usize, dsm: f64| {
        let k = &c.coeffs[c.mat[i] as usize];
        Side::<D> {
            g: k.g,
            d: k.d,
            dsm,
            pm: k.pm,
            w: c.w[i],
        }
    };
    let (i, j) = (p.i as usize, p.j as usize);
    let mr = || c.mass[i] * c.mass[j] / (c.mass[i] + c.mass[j]);
    let r0 = p.r;
    // The new separation, as the geometry pass computed it (bitwise: the same expression).
    let d1 = separation(&c.periodic, c.x, p);
    let o = update_pair(p, d1, s.r1, &side(i, dsm[0]), &side(j, dsm[1]), mr, c.law);
    s.fd = o.damping_force;
    if !MOTION {
    } else if let Some(m) = m {
        *m = PairMotion {
            deq: o.strain_increment(r0),
            dr: o.dr,
            dut: o.du_t,
            heat: o.damped + o.slip,
        };
    }
    if p.kind == PairKind::Contact && p.sig_i == 0.0 && p.sig_j == 0.0 {
        // Separated: back to a candidate.
        p.kind = PairKind::Open;
    }
    [o.stored, o.damped, o.slip]
}
