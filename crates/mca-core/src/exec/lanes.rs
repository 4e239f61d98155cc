//! The 3D bonded elastic pair law on [`W`] pairs at once, in lanes (one `f64` per pair per
//! quantity), for the vector units: the same operations as [`crate::laws::many_body::update_pair`] in the
//! same order — no fused multiply-add, the division correctly rounded in both — so each lane's
//! result is bitwise the scalar law's (unit test below). It covers the elastic step's common
//! case only: bonded pairs whose axis turned by a small angle this step (the series branches of
//! [`crate::dim::half_angle`] and of the twist's sine and cosine) that are not partly broken
//! (an intact bond of a scene with fracture is the elastic law: its weights are 1);
//! a batch with any other lane is left to the scalar law (the kernel returns `None` before
//! touching anything).

pub use crate::dim::lane::{GeometryInputs, Inputs, Outputs, L, V, W};
use crate::dim::{Dim, PerDim, D2, D3};
pub use crate::exec::Isa;
use crate::laws::many_body::LawSettings;
use crate::pair::{Pair, PairKind};

/// Whether the step uses the kernel (`MCA_LANES=0` in the environment turns it off, to compare).
pub fn enabled() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| std::env::var("MCA_LANES").map_or(true, |v| v != "0"))
}

/// The law's function on a batch for each dimension ([`Dim::select`]).
struct Bonded;
impl PerDim for Bonded {
    type Of<D: Dim> = fn(&mut [Pair<D>], &Inputs, &LawSettings, bool, bool) -> Option<Outputs>;
}

/// [`bonded_3d`] where the dimension has the lane kernel (3D); `None`, nothing done, in 2D.
#[inline(always)]
pub fn bonded<D: Dim>(
    pairs: &mut [Pair<D>],
    inp: &Inputs,
    law: &LawSettings,
    forces: bool,
    motion: bool,
) -> Option<Outputs> {
    fn none(_: &mut [Pair<D2>], _: &Inputs, _: &LawSettings, _: bool, _: bool) -> Option<Outputs> {
        None
    }
    D::select::<Bonded>(none, bonded_3d)(pairs, inp, law, forces, motion)
}

/// The geometry of [`W`] active pairs (as `pair_geometry` and `predictor_terms` in the
/// simulation): the new distance `r1 = |d|` (m) and the two predictor terms `q S Δr/r` (m³) of
/// the first and the second automaton — the scalar operations in their order (in 2D `z = 0`
/// adds `+0` to a sum of squares, which leaves it bitwise unchanged).
#[inline(always)]
pub fn geometry(g: &GeometryInputs) -> (L, L, L) {
    let r1 = g.d.dot(g.d).sqrt();
    let dr = r1 - g.r0;
    let t0 = (g.q * g.area * dr).div(g.r0);
    let t1 = ((g.r0 - g.q) * g.area * dr).div(g.r0);
    (r1, t0, t1)
}

/// The law of the [`W`] bonded pairs `pairs` (as [`crate::laws::many_body::update_pair`] with the sides of
/// `inp`); `None`, with nothing changed, when a pair is not bonded, a bond is partly broken
/// (`law.partial_bonds` and `φ < 1`) or an angle is outside the series' range. `forces`: the
/// gather's force and torques too; `motion`: the pair's kinematics too. Runs the kernel compiled
/// for the widest instruction set of the CPU ([`Isa::detected`]), bitwise the same on each.
#[inline(never)]
pub fn bonded_3d(
    pairs: &mut [Pair<D3>],
    inp: &Inputs,
    law: &LawSettings,
    forces: bool,
    motion: bool,
) -> Option<Outputs> {
    bonded_3d_on(Isa::detected(), pairs, inp, law, forces, motion)
}

/// [`bonded_3d`] compiled for `isa`, or for the widest instruction set this CPU has if `isa` is
/// wider ([`Isa::best`]: never an instruction the CPU lacks).
pub fn bonded_3d_on(
    isa: Isa,
    pairs: &mut [Pair<D3>],
    inp: &Inputs,
    law: &LawSettings,
    forces: bool,
    motion: bool,
) -> Option<Outputs> {
    let isa = isa.min(Isa::best());
    #[cfg(target_arch = "x86_64")]
    {
        /// The body compiled with `features` on (it is all inlined, lanes included, so the
        /// compiler vectorizes it for them).
        macro_rules! with_features {
            ($name:ident, $features:literal) => {
                #[target_feature(enable = $features)]
                fn $name(
                    pairs: &mut [Pair<D3>],
                    inp: &Inputs,
                    law: &LawSettings,
                    forces: bool,
                    motion: bool,
                ) -> Option<Outputs> {
                    bonded_3d_body(pairs, inp, law, forces, motion)
                }
            };
        }
        with_features!(avx512, "avx512f,avx512dq,avx512vl,avx2,fma,avx");
        with_features!(avx2, "avx2,fma,avx");
        #[allow(unsafe_code)]
        match isa {
            // SAFETY: `isa` is no wider than `Isa::best`, which found these features on this CPU.
            Isa::Avx512 => return unsafe { avx512(pairs, inp, law, forces, motion) },
            // SAFETY: as above.
            Isa::Avx2 => return unsafe { avx2(pairs, inp, law, forces, motion) },
            Isa::Baseline => {}
        }
    }
    let _ = isa;
    bonded_3d_body(pairs, inp, law, forces, motion)
}

#[inline(always)]
fn bonded_3d_body(
    pairs: &mut [Pair<D3>],
    inp: &Inputs,
    law: &LawSettings,
    forces: bool,
    motion: bool,
) -> Option<Outputs> {
    if pairs.len() != W
        || pairs
            .iter()
            .any(|p| p.kind != PairKind::Bonded || law.partial_bonds && p.phi() < 1.0)
    {
        return None;
    }
    let mut n0 = V::default();
    let (mut tau_i, mut tau_j, mut mom) = (V::default(), V::default(), V::default());
    let (mut r0, mut qi, mut area, mut sig_i, mut sig_j) = (
        L::default(),
        L::default(),
        L::default(),
        L::default(),
        L::default(),
    );
    for (k, p) in pairs.iter().enumerate() {
        n0.set(k, &p.n);
        tau_i.set(k, &p.tau_i);
        tau_j.set(k, &p.tau_j);
        mom.set(k, &p.moment);
        r0.0[k] = p.r;
        qi.0[k] = p.q_ij;
        area.0[k] = p.area;
        sig_i.0[k] = p.sig_i;
        sig_j.0[k] = p.sig_j;
    }
    let dt = law.dt;
    let one_over_r1 = L::splat(1.0).div(inp.r1);
    let n1 = inp.d1 * one_over_r1;
    let c = n0.dot(n1);
    let u = 0.5 * (1.0 - c);
    if !u.all_below(crate::dim::HALF_ANGLE_SERIES) {
        return None;
    }
    // half_angle's two factors by its series.
    use crate::dim::{H1, H2, H3};
    let kf = 0.5 * (1.0 + u * (1.0 + u * (1.0 + u)));
    let h = 0.5 * (1.0 + u * (H1 + u * (H2 + u * H3)));
    let nh = (n0 + n1) * h;
    let dd = inp.d1 - n0 * r0;
    let qj = r0 - qi;
    let wq = (inp.wi * qi + inp.wj * qj) * dt;
    let du = dd - wq.cross(nh);
    let du_t = du - n1 * du.dot(n1);
    let dr = inp.r1 - r0;

    // The pair rotation: minimal rotation n0 → n1, then the twist about n1.
    let wsum = inp.wi + inp.wj;
    let twist = 0.5 * wsum.dot(nh) * dt;
    if !twist.all_abs_below(crate::dim::SIN_COS_SERIES) {
        return None;
    }
    let t2 = twist * twist;
    use crate::dim::{C4, C6, S3, S5, S7};
    let st = twist * (1.0 - t2 * S3 * (1.0 - t2 * S5 * (1.0 - t2 * S7)));
    let ct = 1.0 - 0.5 * t2 * (1.0 - t2 * C4 * (1.0 - t2 * C6));
    let a = n0.cross(n1);
    let s = n0 + n1;
    // (A function, not a closure: it must inline into the kernel compiled per instruction set.)
    #[inline(always)]
    fn rot_t(t: V, s: V, n1: V, kf: L, st: L, ct: L) -> V {
        let w = t - s * (t.dot(n1) * kf);
        st.select_zero(w, w * ct + n1.cross(w) * st)
    }
    let ti = rot_t(tau_i, s, n1, kf, st, ct);
    let tj = rot_t(tau_j, s, n1, kf, st, ct);
    let ti = ti - n1 * ti.dot(n1);
    let tj = tj - n1 * tj.dot(n1);
    let m0 = {
        let v = mom;
        let w = v * c + a.cross(v) + a * (a.dot(v) * kf);
        st.select_zero(w, w * ct + n1.cross(w) * st + n1 * (n1.dot(w) * (1.0 - ct)))
    };
    let sig0 = 0.5 * (sig_i + sig_j);
    let tau0 = (ti + tj) * 0.5;

    // Strain distribution between the two sides.
    let (gi, gj) = (inp.gi, inp.gj);
    let inv = L::splat(1.0).div(2.0 * (gj * qi + gi * qj));
    let mi = inp.di * inp.dsmi;
    let mj = inp.dj * inp.dsmj;
    let de_i = (2.0 * gj * dr + qj * (sig_j - sig_i + mj - mi)) * inv;
    let de_j = (2.0 * gi * dr + qi * (sig_i - sig_j + mi - mj)) * inv;
    let sig_i1 = sig_i + (2.0 * gi * de_i + mi);
    let sig_j1 = sig_j + (2.0 * gj * de_j + mj);
    let dg_i = (du_t * (2.0 * gj) + (tj - ti) * qj) * inv;
    let dg_j = (du_t * (2.0 * gi) + (ti - tj) * qi) * inv;
    let tau_i1 = ti + dg_i * (2.0 * gi);
    let tau_j1 = tj + dg_j * (2.0 * gj);
    let q1 = qi * (1.0 + de_i);

    let (m1, stored_rot) = if law.rotational_resistance {
        let l2 = if law.thickness_2d > 0.0 {
            let l = area.div(L::splat(law.thickness_2d));
            l * l
        } else {
            area
        };
        let k = area * l2 * (4.0 / 12.0) * gi * gj * inv;
        let dphi = (inp.wi - inp.wj) * dt;
        let m1 = m0 - dphi * k;
        (m1, -(m0 + m1).dot(dphi) * 0.5)
    } else {
        (m0, L::splat(0.0))
    };

    let sig1 = 0.5 * (sig_i1 + sig_j1);
    let tau1 = (tau_i1 + tau_j1) * 0.5;
    // (The scalar law subtracts the slip energy, +0 for a bond: x − 0 = x.)
    let stored = area * (0.5 * (sig0 + sig1) * dr + ((tau0 + tau1) * 0.5).dot(du_t)) + stored_rot;
    let (fd, damped) = if law.damping > 0.0 {
        let kn = area.div(qi.div(inp.pmi) + qj.div(inp.pmj));
        let cd = 2.0 * law.damping * (kn * inp.mr).sqrt();
        let rate = dr.div(L::splat(dt));
        (cd * rate, cd * rate * dr)
    } else {
        (L::splat(0.0), L::splat(0.0))
    };
    for (k, p) in pairs.iter_mut().enumerate() {
        p.n = n1.get(k);
        p.r = inp.r1.0[k];
        p.q_ij = q1.0[k];
        p.sig_i = sig_i1.0[k];
        p.sig_j = sig_j1.0[k];
        p.tau_i = tau_i1.get(k);
        p.tau_j = tau_j1.get(k);
        p.moment = m1.get(k);
    }
    // The gather's terms of each pair at its new state, as `scatter_pair` computes them (the
    // bonded weights are 1: `1·x = x`).
    let (force, torque_i, torque_j) = if forces {
        let tau = tau1 * area;
        let force = n1 * (sig1 * area + fd) + tau;
        let arm = n1.cross(tau);
        (force, arm * q1 + m1, arm * (inp.r1 - q1) - m1)
    } else {
        Default::default()
    };
    // The kinematics `law_step` records: `strain_increment(r0)`, and the heat `damped + slip`
    // with a bond's slip of +0.
    let (deq, heat) = if motion {
        (
            (dr * dr + du_t.dot(du_t).div(L::splat(3.0))).sqrt().div(r0),
            damped + 0.0,
        )
    } else {
        Default::default()
    };
    Some(Outputs {
        fd,
        stored,
        damped,
        force,
        torque_i,
        torque_j,
        dr,
        du_t,
        deq,
        heat,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laws::many_body::{update_pair, Side};
    use nalgebra::Vector3;

    /// A deterministic generator of numbers in [0, 1) (splitmix64).
    struct Gen(u64);
    impl Gen {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }
        fn sym(&mut self, a: f64) -> f64 {
            a * (2.0 * self.next() - 1.0)
        }
        fn unit(&mut self) -> Vector3<f64> {
            Vector3::new(self.sym(1.0), self.sym(1.0), self.sym(1.0) + 1.5).normalize()
        }
    }

    /// A batch's pairs, each pair's two sides, and the kernel's inputs.
    type Batch = (Vec<Pair<D3>>, Vec<(Side<D3>, Side<D3>)>, Inputs);

    /// A batch of stressed bonded pairs whose axes turn by up to `turn` (rad) in the step, with
    /// their sides and new separations; spins up to `spin` (rad/s), exactly zero in some lanes.
    fn batch(g: &mut Gen, turn: f64, spin: f64) -> Batch {
        let mut pairs = Vec::new();
        let mut sides = Vec::new();
        let mut inp = Inputs::default();
        for k in 0..W {
            let n = g.unit();
            let r = 1e-3 * (1.0 + g.sym(0.01));
            let mut p = Pair::<D3>::new(
                0,
                1,
                PairKind::Bonded,
                n,
                r,
                1e-3,
                1e-3 * (1.0 + g.sym(0.2)),
                1e-6,
            );
            let t = |g: &mut Gen| {
                let v = g.unit();
                (v - n * v.dot(&n)) * g.sym(1e8)
            };
            p.sig_i = g.sym(3e8);
            p.sig_j = p.sig_i + g.sym(1e6);
            p.tau_i = t(g);
            p.tau_j = p.tau_i + t(g) * 0.01;
            p.moment = g.unit() * g.sym(1e-3);
            let d = g.unit();
            let n1 = (n + (d - n * d.dot(&n)) * g.sym(turn)).normalize();
            let d1 = n1 * (r * (1.0 + g.sym(1e-4)));
            let still = k == 1;
            let side = |g: &mut Gen| Side::<D3> {
                g: 2.7e10 * (1.0 + g.sym(0.1)),
                d: 1.9 + g.sym(0.1),
                dsm: g.sym(1e5),
                pm: 1.1e11 * (1.0 + g.sym(0.1)),
                w: if still {
                    Vector3::zeros()
                } else {
                    g.unit() * g.sym(spin)
                },
            };
            let (si, sj) = (side(g), side(g));
            inp.set_motion(k, &d1, d1.norm(), &si.w, &sj.w);
            inp.gi.0[k] = si.g;
            inp.gj.0[k] = sj.g;
            inp.di.0[k] = si.d;
            inp.dj.0[k] = sj.d;
            inp.dsmi.0[k] = si.dsm;
            inp.dsmj.0[k] = sj.dsm;
            inp.pmi.0[k] = si.pm;
            inp.pmj.0[k] = sj.pm;
            inp.mr.0[k] = 1e-6 * (1.0 + g.sym(0.3));
            pairs.push(p);
            sides.push((si, sj));
        }
        (pairs, sides, inp)
    }

    fn bits(p: &Pair<D3>) -> Vec<u64> {
        let mut v = vec![p.r, p.q_ij, p.sig_i, p.sig_j];
        for w in [p.n, p.tau_i, p.tau_j, p.moment] {
            v.extend([w.x, w.y, w.z]);
        }
        v.into_iter().map(f64::to_bits).collect()
    }

    #[test]
    fn lanes_are_the_scalar_law_bit_for_bit() {
        let mut g = Gen(7);
        for case in 0..400 {
            let law = LawSettings {
                dt: 1e-8,
                friction: 0.3,
                rotational_resistance: case % 2 == 0,
                thickness_2d: 0.0,
                damping: if case % 5 == 0 { 0.0 } else { 0.1 },
                // A scene with fracture: its intact bonds are the elastic law.
                partial_bonds: case % 3 == 0,
            };
            let (start, sides, inp) = batch(&mut g, 1e-3, 1e4);
            let r0: Vec<f64> = start.iter().map(|p| p.r).collect();
            // Every instruction set gives the scalar law's bits (one the CPU lacks runs as the
            // widest it has).
            for isa in [Isa::Baseline, Isa::Avx2, Isa::Avx512] {
                let mut lanes = start.clone();
                let mut scalar = start.clone();
                let o = bonded_3d_on(isa, &mut lanes, &inp, &law, true, true)
                    .expect("small angles run in lanes");
                for k in 0..W {
                    let mr = inp.mr.0[k];
                    let s = update_pair(
                        &mut scalar[k],
                        inp.d1.get(k),
                        inp.r1.0[k],
                        &sides[k].0,
                        &sides[k].1,
                        || mr,
                        &law,
                    );
                    assert_eq!(
                        bits(&lanes[k]),
                        bits(&scalar[k]),
                        "case {case} lane {k} {isa:?}"
                    );
                    assert_eq!(
                        o.fd.0[k].to_bits(),
                        s.damping_force.to_bits(),
                        "case {case} lane {k}"
                    );
                    assert_eq!(
                        o.stored.0[k].to_bits(),
                        s.stored.to_bits(),
                        "case {case} lane {k}"
                    );
                    assert_eq!(
                        o.damped.0[k].to_bits(),
                        s.damped.to_bits(),
                        "case {case} lane {k}"
                    );
                    // The kinematics, as `law_step` records them.
                    for (lane, scalar) in [
                        (o.dr.0[k], s.dr),
                        (o.deq.0[k], s.strain_increment(r0[k])),
                        (o.heat.0[k], s.damped + s.slip),
                    ] {
                        assert_eq!(lane.to_bits(), scalar.to_bits(), "case {case} lane {k}");
                    }
                    assert_eq!(
                        o.du_t.get(k).map(f64::to_bits),
                        s.du_t.map(f64::to_bits),
                        "case {case} lane {k}"
                    );
                    // The gather's terms, as the sweep's scatter computes them from the pair (its
                    // two automata are 0 and 1; every sum starts at +0, which adds exactly).
                    let p = &scalar[k];
                    let (mut f, mut t) = ([Vector3::zeros(); 2], [Vector3::zeros(); 2]);
                    crate::simulation::scatter_pair::<D3, true, false, false, false>(
                        p,
                        s.damping_force,
                        &p.n,
                        &mut f,
                        &mut t,
                        &mut [],
                        0,
                    );
                    for (lane, scalar) in [
                        (o.force.get(k), f[0]),
                        (o.torque_i.get(k), t[0]),
                        (o.torque_j.get(k), t[1]),
                    ] {
                        let b = |v: Vector3<f64>| v.map(f64::to_bits);
                        assert_eq!(b(lane), b(scalar), "case {case} lane {k} {isa:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn lanes_leave_other_batches_to_the_scalar_law() {
        let mut g = Gen(11);
        let law = LawSettings {
            dt: 1e-8,
            friction: 0.3,
            rotational_resistance: true,
            thickness_2d: 0.0,
            damping: 0.0,
            partial_bonds: false,
        };
        // A turn of up to 0.1 rad leaves the series' range.
        let (mut pairs, _, inp) = batch(&mut g, 0.1, 1e4);
        let before: Vec<_> = pairs.iter().map(bits).collect();
        assert!(bonded_3d(&mut pairs, &inp, &law, true, false).is_none());
        assert_eq!(before, pairs.iter().map(bits).collect::<Vec<_>>());
        // So does a twist of more than 1e-2 rad in one step.
        let (mut pairs, _, inp) = batch(&mut g, 1e-3, 1e7);
        assert!(bonded_3d(&mut pairs, &inp, &law, true, false).is_none());
        // A partly broken bond in a scene with fracture.
        let (mut pairs, _, inp) = batch(&mut g, 1e-3, 1e4);
        pairs[5].aux = 0.5;
        let fracture = LawSettings {
            partial_bonds: true,
            ..law
        };
        assert!(bonded_3d(&mut pairs, &inp, &fracture, true, true).is_none());
        let (mut pairs, _, inp) = batch(&mut g, 1e-3, 1e4);
        pairs[3].kind = PairKind::Contact;
        assert!(bonded_3d(&mut pairs, &inp, &law, true, false).is_none());
        // Intact bonds of a scene with fracture run in lanes.
        let (mut pairs, _, inp) = batch(&mut g, 1e-3, 1e4);
        assert!(bonded_3d(&mut pairs, &inp, &fracture, true, true).is_some());
        assert!(bonded_3d(&mut pairs[..W - 1], &inp, &law, true, false).is_none());
    }
}
