use super::*;

/// [`pair_geometry_scatter`] for the pairs from `*g` up to `need` (and a little beyond: the
/// geometry may run ahead), batches of active pairs in lanes ([`crate::exec::lanes::geometry`]: the
/// same operations), the predictor terms added to the sums in pair order as the scalar loop adds
/// them.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn geometry_until<D: Dim, const PER: bool>(
    per: &[Option<PeriodicAxis>; 3],
    x: &[D::Vector],
    diam: &[f64],
    pairs: &mut [Pair<D>],
    scratch: &mut [PairScratch],
    dsm: &mut [f64],
    g: &mut usize,
    need: usize,
) {
    const LW: usize = crate::exec::lanes::W;
    while *g < need {
        let k = *g;
        for p in pairs.iter().skip(k + PREFETCH_PAIRS).take(LW) {
            prefetch_pair(p);
        }
        if k + LW <= pairs.len() && pairs[k..k + LW].iter().all(|p| p.kind != PairKind::Open) {
            let (r1, t0, t1) = geometry_batch::<D, PER>(per, x, &pairs[k..k + LW]);
            for l in 0..LW {
                let p = &pairs[k + l];
                scratch[k + l].r1 = r1.0[l];
                dsm[p.i as usize] += t0.0[l];
                dsm[p.j as usize] += t1.0[l];
            }
            *g += LW;
        } else {
            pair_geometry_scatter(per, x, diam, &mut pairs[k], &mut scratch[k], dsm);
            *g += 1;
        }
    }
}

/// The geometry of a batch of [`crate::exec::lanes::W`] pairs, none a contact candidate, in
/// lanes ([`crate::exec::lanes::geometry`]): each pair's new distance (m) and its two predictor
/// terms (m³), bitwise [`pair_geometry`] and [`predictor_terms`].
#[inline(always)]
pub(super) fn geometry_batch<D: Dim, const PER: bool>(
    per: &[Option<PeriodicAxis>; 3],
    x: &[D::Vector],
    pb: &[Pair<D>],
) -> (
    crate::exec::lanes::L,
    crate::exec::lanes::L,
    crate::exec::lanes::L,
) {
    // The lanes built in registers (each written lane by lane into a struct and then loaded
    // whole, the loads waited for the stores to drain).
    use crate::exec::lanes::{GeometryInputs, L, V, W};
    use std::array::from_fn;
    let d: [[f64; 3]; W] = from_fn(|l| {
        let p = &pb[l];
        D::to3(&image::<D, PER>(per, x[p.j as usize] - x[p.i as usize]))
    });
    let gi = GeometryInputs {
        d: V {
            x: L(from_fn(|l| d[l][0])),
            y: L(from_fn(|l| d[l][1])),
            z: L(from_fn(|l| d[l][2])),
        },
        r0: L(from_fn(|l| pb[l].r)),
        q: L(from_fn(|l| pb[l].q_ij)),
        area: L(from_fn(|l| pb[l].area)),
    };
    crate::exec::lanes::geometry(&gi)
}

/// The lane kernel's inputs for the batch `pairs` (scratch `scratch`, the predicted
/// mean-stress increments `dsm` of their finished automata, `dsm[0]` automaton `a0`'s) written
/// into `inp`: separations,
/// distances, spins and both sides' coefficients, as [`law_step`] reads them. (Filled in place:
/// returned by value, the 1.2 kB of lanes went through `memcpy`, 6 % of the 3D step.)
#[inline(always)]
pub(super) fn lane_inputs<D: Dim, const PER: bool>(
    c: &LawContext<'_, D>,
    dsm: &[f64],
    a0: usize,
    pairs: &[Pair<D>],
    scratch: &[PairScratch],
    inp: &mut crate::exec::lanes::Inputs,
) {
    use crate::exec::lanes::{L, W};
    use std::array::from_fn;
    // (Called with batches of exactly `W`; the kernel refuses a batch of any other length.)
    let (Some(pairs), Some(scratch)) = (pairs.first_chunk::<W>(), scratch.first_chunk::<W>())
    else {
        return;
    };
    // Each quantity's lanes built in registers and stored whole (written lane by lane, the
    // kernel's vector loads of them waited for the stores to drain).
    let i: [usize; W] = from_fn(|l| pairs[l].i as usize);
    let j: [usize; W] = from_fn(|l| pairs[l].j as usize);
    let d1 = from_fn(|l| image::<D, PER>(&c.periodic, c.x[j[l]] - c.x[i[l]]));
    D::set_lane_motion(inp, &d1, &from_fn(|l| c.w[i[l]]), &from_fn(|l| c.w[j[l]]));
    inp.r1 = L(from_fn(|l| scratch[l].r1));
    if let [k] = c.coeffs {
        // One material: its coefficients in every lane, no look-up per automaton.
        (inp.gi, inp.gj) = (L([k.g; W]), L([k.g; W]));
        (inp.di, inp.dj) = (L([k.d; W]), L([k.d; W]));
        (inp.pmi, inp.pmj) = (L([k.pm; W]), L([k.pm; W]));
    } else {
        let ki: [&LawCoefficients; W] = from_fn(|l| &c.coeffs[c.mat[i[l]] as usize]);
        let kj: [&LawCoefficients; W] = from_fn(|l| &c.coeffs[c.mat[j[l]] as usize]);
        inp.gi = L(from_fn(|l| ki[l].g));
        inp.gj = L(from_fn(|l| kj[l].g));
        inp.di = L(from_fn(|l| ki[l].d));
        inp.dj = L(from_fn(|l| kj[l].d));
        inp.pmi = L(from_fn(|l| ki[l].pm));
        inp.pmj = L(from_fn(|l| kj[l].pm));
    }
    inp.dsmi = L(from_fn(|l| dsm[i[l] - a0]));
    inp.dsmj = L(from_fn(|l| dsm[j[l] - a0]));
    if c.law.damping > 0.0 {
        let m = c.mass;
        inp.mr = L(from_fn(|l| m[i[l]] * m[j[l]] / (m[i[l]] + m[j[l]])));
    }
}
impl<D: Dim> Simulation<D> {
    /// Steps 4–5 of the sequential step in one sweep over the pairs: their geometry and
    /// mean-stress predictor (4) run just ahead of the pair law (5), far enough that both
    /// automata of the pair being updated have every predictor term summed. The pairs are sorted
    /// by (i, j), so automaton `x` is complete once every pair whose first automaton is ≤ `x`
    /// has had its geometry (`block_end[x]` pairs: one lattice layer ahead in a spatially
    /// ordered scene). The law then scatters its terms of the gather (`scatter_pair`). Every sum
    /// is taken in the order of the separate passes, by the same operations — bitwise the same
    /// state — but each pair is read once per step, while in cache, instead of twice.
    /// `homogenize`: scatter the stresses too (otherwise the forces only, [`StressOnDemand`]);
    /// `lanes`: the bonded elastic law in lanes ([`Kernel::Lanes`]).
    pub(super) fn wave_law(&mut self, law: &LawSettings, homogenize: bool, lanes: bool) {
        if self.periodic.iter().all(Option::is_none) {
            self.wave_law_in::<false>(law, homogenize, lanes)
        } else {
            self.wave_law_in::<true>(law, homogenize, lanes)
        }
    }

    /// [`Self::wave_law`] with (`PER`) or without periodic axes.
    pub(super) fn wave_law_in<const PER: bool>(
        &mut self,
        law: &LawSettings,
        homogenize: bool,
        lanes: bool,
    ) {
        let per = self.periodic;
        let elastic = self.plastic.is_none() && !self.fracture;
        let (x, diam, coeffs, mat, vol) = (
            &self.automata.x,
            &self.automata.diameter,
            &self.coeffs,
            &self.automata.material,
            &self.automata.volume,
        );
        let ctx = LawContext {
            x,
            periodic: per,
            coeffs,
            mat,
            w: &self.automata.w,
            mass: &self.automata.mass,
            law,
        };
        let (block_end, sums) = (&self.ws.block_end, &mut self.ws.sums3);
        let (pairs, scratch, motion, dsm) = (
            &mut self.pair_list.pairs,
            &mut self.pair_list.scratch,
            &mut self.pair_list.motion,
            &mut self.automata.dsm,
        );
        let (f, torque, stress) = (
            &mut self.automata.f,
            &mut self.automata.torque,
            &mut self.automata.stress,
        );
        // Stresses on demand: plane strain's σ_zz history advances as each Δσ_m is finished
        // (`plane_strain_zz`'s operation; the eager path sets it with the division by Ω).
        let szz = if homogenize {
            &mut [][..]
        } else {
            &mut self.automata.szz[..]
        };
        sums.clear();
        if elastic {
            f.fill(D::zero());
            torque.fill(D::Angular::default());
        }
        if homogenize {
            stress.fill(Sym3::default());
        }
        dsm.fill(0.0);
        let with_motion = !motion.is_empty();
        // (`D::LANES` first: a constant, so a dimension without the kernel compiles no test of
        // it into the loop.)
        let lanes = D::LANES && lanes;
        let (np, n) = (pairs.len(), x.len());
        // Δσ_m = K_m Σ q S Δr/r / Ω of an automaton whose terms are all summed (as 4b).
        let mut finish = |dsm: &mut [f64], i: usize| {
            dsm[i] = predictor_increment(coeffs, mat, vol, i, dsm[i]);
            if !szz.is_empty() {
                szz[i] += coeffs[mat[i] as usize].d * dsm[i];
            }
        };
        // Next pair for the geometry, next automaton whose predictor is finished.
        let (mut g, mut fin) = (0usize, 0usize);
        const LW: usize = crate::exec::lanes::W;
        let mut inp = crate::exec::lanes::Inputs::default();
        for k0 in (0..np).step_by(CHUNK) {
            let mut acc = [0.0; 3];
            let k1 = (k0 + CHUNK).min(np);
            let mut k = k0;
            // A batch the kernel left to the scalar law runs pair by pair up to here.
            let mut scalar_until = k0;
            while k < k1 {
                if lanes && k >= scalar_until && k + LW <= k1 {
                    let mut need = k + 1;
                    for m in k..k + LW {
                        need = need.max((block_end[pairs[m].j as usize] as usize).max(m + 1));
                    }
                    geometry_until::<D, PER>(&per, x, diam, pairs, scratch, dsm, &mut g, need);
                    while fin < n && block_end[fin] as usize <= g {
                        finish(dsm, fin);
                        fin += 1;
                    }
                    let (pb, sb) = (&pairs[k..k + LW], &scratch[k..k + LW]);
                    lane_inputs::<D, PER>(&ctx, dsm, 0, pb, sb, &mut inp);
                    if let Some(o) = crate::exec::lanes::bonded::<D>(
                        &mut pairs[k..k + LW],
                        &inp,
                        law,
                        elastic,
                        with_motion,
                    ) {
                        for l in 0..LW {
                            let (p, s) = (&pairs[k + l], &mut scratch[k + l]);
                            s.fd = o.fd.0[l];
                            acc[0] += o.stored.0[l];
                            acc[1] += o.damped.0[l];
                            // (A bond slips nothing: the scalar path's +0 to acc[2] is a no-op.)
                            if with_motion {
                                motion[k + l] = lane_motion(&o, l);
                            }
                            if !elastic {
                                // The stresses only (the forces follow the return).
                                scatter_pair::<D, false, true, true, false>(
                                    p, s.fd, &p.n, f, torque, stress, 0,
                                );
                                continue;
                            }
                            // The forces and torques the kernel computed as `scatter_pair`
                            // does, added in its order.
                            let (i, j) = (p.i as usize, p.j as usize);
                            let force = D::vec(o.force.get(l).into());
                            f[i] += force;
                            torque[i] += D::ang(o.torque_i.get(l).into());
                            f[j] -= force;
                            torque[j] += D::ang(o.torque_j.get(l).into());
                            if homogenize {
                                scatter_pair::<D, false, true, false, false>(
                                    p, s.fd, &p.n, f, torque, stress, 0,
                                );
                            }
                        }
                        k += LW;
                        continue;
                    }
                    scalar_until = k + LW;
                }
                let need = (block_end[pairs[k].j as usize] as usize).max(k + 1);
                geometry_until::<D, PER>(&per, x, diam, pairs, scratch, dsm, &mut g, need);
                while fin < n && block_end[fin] as usize <= g {
                    finish(dsm, fin);
                    fin += 1;
                }
                let (p, s) = (&mut pairs[k], &mut scratch[k]);
                let ds = [dsm[p.i as usize], dsm[p.j as usize]];
                let o = if with_motion {
                    law_step::<D, true>(&ctx, p, s, Some(&mut motion[k]), ds)
                } else {
                    law_step::<D, false>(&ctx, p, s, None, ds)
                };
                acc[0] += o[0];
                acc[1] += o[1];
                acc[2] += o[2];
                k += 1;
                if p.kind == PairKind::Open {
                    continue;
                }
                if elastic && !homogenize {
                    scatter_pair::<D, true, false, false, false>(
                        p, s.fd, &p.n, f, torque, stress, 0,
                    );
                } else if elastic {
                    scatter_pair::<D, true, true, false, false>(
                        p, s.fd, &p.n, f, torque, stress, 0,
                    );
                } else {
                    scatter_pair::<D, false, true, true, false>(
                        p, s.fd, &p.n, f, torque, stress, 0,
                    );
                }
            }
            sums.push(acc);
        }
        while fin < n {
            finish(dsm, fin);
            fin += 1;
        }
    }
}
