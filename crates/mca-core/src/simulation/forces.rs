use super::*;

/// Steps 4–6 of the pipeline — the force half of the step — as a list of stages, each a method
/// below; how each runs is the step's [`Route`] (from [`Simulation::plan`]), decided once.
impl<D: Dim> Simulation<D> {
    pub(super) fn compute_forces_impl(&mut self, dt: f64) {
        let t0 = Instant::now();
        // Sleeping regions: the pairs and automata the stages visit (`None`: all). Held out of
        // `self` through the pair law (finite strain, which borrows `self`, never sleeps).
        let sleep = self.sleep.take();
        let sl = sleep.as_ref().and_then(SleepState::view);
        let mut r = self.route(sl.is_none());
        r.blocks = r.lean && self.blocks_ready(sl.is_none());
        if r.on_demand {
            self.defer_stresses();
        } else {
            self.settle_stresses();
        }
        self.geometry_stage(&r, sl);
        if r.faces {
            self.faces_stage(dt);
        }
        self.predictor_stage(&r, sl);
        let t1 = Instant::now();
        self.times.geometry += (t1 - t0).as_secs_f64();
        self.law_stage(&r, sl, dt);
        self.sleep = sleep;
        let t2 = Instant::now();
        self.times.pairs += (t2 - t1).as_secs_f64();
        self.gather_stage(&r, dt);
        if r.faces {
            self.faces_finish();
        }
        self.times.gather += t2.elapsed().as_secs_f64();
    }

    /// Step 4a, the geometry of every pair: its new separation and distance (a contact candidate
    /// that starts touching becomes a contact); one thread, the pair's predictor terms scattered
    /// to its automata; the pool without sleepers, the terms left in the workspace; the fused
    /// sweep, nothing here (the law's sweep computes the geometry).
    fn geometry_stage(&mut self, r: &Route, sl: Option<&[u8]>) {
        let per = self.periodic;
        let x = &self.automata.x;
        let diam = &self.automata.diameter;
        let pairs = &mut self.pair_list.pairs;
        let scratch = &mut self.pair_list.scratch;
        let terms = &mut self.ws.terms;
        if r.lean && !r.blocks {
            terms.resize(pairs.len(), [0.0; 2]);
        }
        let geometry =
            |(p, s): (&mut Pair<D>, &mut PairScratch)| pair_geometry(&per, x, diam, p, s);
        if r.wave || r.blocks {
            // (Every pair: the law's sweep computes the geometry, on one thread or by parts.)
        } else if r.scatter_predictor {
            // Sequential: each pair scatters its share of the predictor (4b) to its two
            // automata while its geometry is in cache. The adjacency lists are in pair
            // order, so every automaton sums the same terms in the same order as the
            // gather below: bitwise the same Δσ_m, one pass over the pairs fewer.
            let dsm = &mut self.automata.dsm;
            dsm.fill(0.0);
            let mut scatter = |p: &mut Pair<D>, s: &mut PairScratch| {
                pair_geometry_scatter(&per, x, diam, p, s, dsm)
            };
            // (Sleeping regions: inactive pairs are skipped in a loop of their own.)
            match sl {
                None => {
                    for (p, s) in pairs.iter_mut().zip(scratch.iter_mut()) {
                        scatter(p, s);
                    }
                }
                Some(_) => {
                    for (p, s) in pairs.iter_mut().zip(scratch.iter_mut()) {
                        if crate::sleep::active(sl, p.i, p.j) {
                            scatter(p, s);
                        }
                    }
                }
            }
        } else {
            let asleep = |(p, s): (&mut Pair<D>, &mut PairScratch)| {
                if crate::sleep::active(sl, p.i, p.j) {
                    geometry((p, s));
                }
            };
            exec::run(&self.pool, || match (r.par, sl.is_some()) {
                _ if r.lean => pairs
                    .par_iter_mut()
                    .zip(scratch.par_iter_mut())
                    .zip(terms.par_iter_mut())
                    .for_each(|((p, s), t)| {
                        geometry((&mut *p, &mut *s));
                        *t = predictor_terms(p, s.r1);
                    }),
                (true, false) => pairs
                    .par_iter_mut()
                    .zip(scratch.par_iter_mut())
                    .for_each(geometry),
                (true, true) => pairs
                    .par_iter_mut()
                    .zip(scratch.par_iter_mut())
                    .for_each(asleep),
                (false, false) => pairs.iter_mut().zip(scratch.iter_mut()).for_each(geometry),
                (false, true) => pairs.iter_mut().zip(scratch.iter_mut()).for_each(asleep),
            });
        }
    }

    /// Step 4a′, finite strain: the separation vectors as the geometry computed them, then each
    /// automaton's deformation and each face by Nanson (`faces_prepare`).
    fn faces_stage(&mut self, dt: f64) {
        let per = self.periodic;
        // (Finite strain: the separation vectors, as the geometry computed them.)
        let (pairs, x) = (&self.pair_list.pairs, &self.automata.x);
        self.pair_list.face_d1.clear();
        self.pair_list
            .face_d1
            .extend(pairs.iter().map(|p| separation(&per, x, p)));
        self.faces_prepare(dt);
    }

    /// Step 4b, the mean-stress predictor of every automaton, `Δσ_m = K_m Δθ`,
    /// `Δθ = Σ q S Δr/r / Ω` (docs/theory.md §2): one thread, from the sums the geometry
    /// scattered; the pool, each automaton over its pairs in adjacency order.
    fn predictor_stage(&mut self, r: &Route, sl: Option<&[u8]>) {
        if r.wave || r.blocks {
            // (Every pair: the law's sweep finishes each automaton's Δσ_m.)
            return;
        }
        let face_kin = &self.face_kin;
        let faces = !face_kin.is_empty();
        let pairs = &self.pair_list.pairs;
        let scratch = &self.pair_list.scratch;
        let adj = &self.pair_list.adj;
        let start = &self.pair_list.adj_start;
        let vol = &self.automata.volume;
        let mat = &self.automata.material;
        let coeffs = &self.coeffs;
        // Surface correction with faces that follow: an automaton whose bonded faces do not
        // close its cell (reference fabric Σ (q/r) S₀ d₀⊗d₀/|d₀| ≠ Ω₀ I) takes its volumetric
        // increment from its fitted strain increment, tr Δε (exact for any spanning set of
        // bonds), instead of the pair sum (which is exact only for a closed cell).
        let surface = if faces && self.settings.surface_correction {
            self.faces.as_ref()
        } else {
            None
        };
        let body = |(i, dsm): (usize, &mut f64)| {
            if !crate::sleep::live(sl, i) {
                *dsm = 0.0;
                return;
            }
            let mut s = 0.0;
            let mut a0 = [[0.0f64; 3]; 3];
            for &e in &adj[start[i] as usize..start[i + 1] as usize] {
                let k = (e >> 1) as usize;
                let p = &pairs[k];
                if p.kind == PairKind::Open {
                    continue;
                }
                let q = if e & 1 == 0 { p.q_ij } else { p.q_ji() };
                if faces {
                    s += q * face_kin[k].1;
                    if let Some(fs) = surface {
                        let fp = &fs.pairs[k];
                        if p.kind == PairKind::Bonded && fp.follows() {
                            let d0 = D::to3(&fp.d_ref);
                            let l0 = fp.d_ref.norm2().sqrt();
                            let w = q / p.r * fp.s0 / l0;
                            for (r, row) in a0.iter_mut().enumerate() {
                                for (c, x) in row.iter_mut().enumerate() {
                                    *x += w * d0[r] * d0[c];
                                }
                            }
                        }
                    }
                } else {
                    s += q * p.area * (scratch[k].r1 - p.r) / p.r;
                }
            }
            let km = coeffs[mat[i] as usize].k_m;
            if let Some(fs) = surface {
                let om = fs.omega0[i];
                let closed = (0..D::N).all(|r| {
                    (0..D::N).all(|c| {
                        let id = if r == c { om } else { 0.0 };
                        (a0[r][c] - id).abs() <= 1e-6 * om
                    })
                });
                let de = &fs.deps[i];
                if !closed && *de != nalgebra::Matrix3::zeros() {
                    *dsm = km * (0..D::N).map(|r| de[(r, r)]).sum::<f64>();
                    return;
                }
            }
            *dsm = predictor_increment(coeffs, mat, vol, i, s);
        };
        // The lean parallel gather: the terms the geometry pass left in the workspace.
        let terms = &self.ws.terms;
        let lean_body = |(i, dsm): (usize, &mut f64)| {
            let mut s = 0.0;
            for &e in &adj[start[i] as usize..start[i + 1] as usize] {
                s += terms[(e >> 1) as usize][(e & 1) as usize];
            }
            *dsm = predictor_increment(coeffs, mat, vol, i, s);
        };
        let dsm = &mut self.automata.dsm;
        exec::run(&self.pool, || {
            if r.wave {
            } else if r.scatter_predictor {
                for (i, d) in dsm.iter_mut().enumerate() {
                    *d = predictor_increment(coeffs, mat, vol, i, *d);
                }
            } else if r.lean {
                dsm.par_iter_mut().enumerate().for_each(lean_body)
            } else if r.par {
                dsm.par_iter_mut().enumerate().for_each(body)
            } else {
                dsm.iter_mut().enumerate().for_each(body)
            }
        });
    }

    /// Step 5, the pair law on every pair (or, in the fused sweep, geometry, predictor, law and the
    /// gather's scatter in one pass: `wave_law`); the energy accounts and the heat of each
    /// pair's dissipation.
    fn law_stage(&mut self, r: &Route, sl: Option<&[u8]>, dt: f64) {
        let law = LawSettings {
            partial_bonds: self.fracture,
            dt,
            friction: self.settings.friction,
            rotational_resistance: self.settings.rotational_resistance,
            thickness_2d: if D::N == 2 { self.thickness } else { 0.0 },
            damping: self.settings.pair_damping,
        };
        if r.faces {
            self.faces_law(&law, r.face_scatter);
        }
        let coeffs = &self.coeffs;
        let mat = &self.automata.material;
        let dsm = &self.automata.dsm;
        let w = &self.automata.w;
        let mass = &self.automata.mass;
        let ctx = LawContext {
            x: &self.automata.x,
            periodic: self.periodic,
            coeffs,
            mat,
            w,
            mass,
            law: &law,
        };
        // The lane kernel of the bonded law ([`Kernel::Lanes`]; scenes with per-pair kinematics
        // run `chunk_motion`, whose batches give them too). (`D::LANES` first: a constant, so a
        // dimension without the kernel compiles no test of it into the loop.)
        let lanes = D::LANES && r.lanes;
        let update = |p: &mut Pair<D>, s: &mut PairScratch, m: Option<&mut PairMotion<D>>| match m {
            Some(m) => {
                law_step::<D, true>(&ctx, p, s, Some(m), [dsm[p.i as usize], dsm[p.j as usize]])
            }
            None => law_step::<D, false>(&ctx, p, s, None, [dsm[p.i as usize], dsm[p.j as usize]]),
        };
        // Sleeping regions: an inactive pair (both ends at rest) does not change. The test
        // sits in a loop of its own, so a scene without sleeping runs the plain loop.
        // One chunk of pairs, with their kinematics where the scene keeps them (`mc`).
        let chunk = |((pc, sc), mut mc): MotionChunk<'_, D>| -> [f64; 3] {
            let mut acc = [0.0; 3];
            let mut add = |o: [f64; 3]| {
                acc[0] += o[0];
                acc[1] += o[1];
                acc[2] += o[2];
            };
            match sl {
                None if lanes => {
                    // Batches of bonded pairs in lanes, with their kinematics where kept
                    // (bitwise `update`); a batch the kernel leaves runs pair by pair.
                    const LW: usize = crate::exec::lanes::W;
                    let mut inp = crate::exec::lanes::Inputs::default();
                    let (mut k, mut scalar_until) = (0, 0);
                    while k < pc.len() {
                        if k >= scalar_until && k + LW <= pc.len() {
                            let (pb, sb) = (&mut pc[k..k + LW], &mut sc[k..k + LW]);
                            lane_inputs::<D, true>(&ctx, dsm, 0, pb, sb, &mut inp);
                            let motion = mc.is_some();
                            if let Some(o) =
                                crate::exec::lanes::bonded::<D>(pb, &inp, &law, false, motion)
                            {
                                for (l, s) in sb.iter_mut().enumerate() {
                                    s.fd = o.fd.0[l];
                                    if let Some(mc) = mc.as_deref_mut() {
                                        mc[k + l] = lane_motion(&o, l);
                                    }
                                    add([o.stored.0[l], o.damped.0[l], 0.0]);
                                }
                                k += LW;
                                continue;
                            }
                            scalar_until = k + LW;
                        }
                        let m = mc.as_deref_mut().map(|mc| &mut mc[k]);
                        add(update(&mut pc[k], &mut sc[k], m));
                        k += 1;
                    }
                }
                None => {
                    for (k, (p, s)) in pc.iter_mut().zip(sc.iter_mut()).enumerate() {
                        add(update(p, s, mc.as_deref_mut().map(|mc| &mut mc[k])));
                    }
                }
                Some(_) => {
                    for (k, (p, s)) in pc.iter_mut().zip(sc.iter_mut()).enumerate() {
                        let m = mc.as_deref_mut().map(|mc| &mut mc[k]);
                        if crate::sleep::active(sl, p.i, p.j) {
                            add(update(p, s, m));
                        } else {
                            s.fd = 0.0;
                            if let Some(m) = m {
                                *m = PairMotion::default();
                            }
                        }
                    }
                }
            }
            acc
        };
        let pairs = &mut self.pair_list.pairs;
        let scratch = &mut self.pair_list.scratch;
        let motion = &mut self.pair_list.motion;
        let with_motion = !motion.is_empty();
        let skip = r.faces;
        let sums = &mut self.ws.sums3;
        sums.clear();
        let np = pairs.len();
        let motion = Some(&mut motion[..]).filter(|_| with_motion);
        exec::run(&self.pool, || {
            // Sequential, every pair computed, no faces: `wave_law` below, where each pair
            // scatters its terms of the gather to its two automata right after its update,
            // while it is in cache (`scatter_pair`: bitwise the gather's sums) — elastic
            // scenes their forces and stresses, scenes with plasticity or fracture their
            // stresses (the forces follow the radial return and bond breaking). On the pool
            // with every pair computed, `wave_by_parts` below (the same fusion by parts).
            if skip || r.wave || r.blocks {
            } else if r.par {
                pairs
                    .par_chunks_mut(CHUNK)
                    .zip(scratch.par_chunks_mut(CHUNK))
                    .zip(opt_par_chunks(motion, np, CHUNK))
                    .map(chunk)
                    .collect_into_vec(sums)
            } else {
                sums.extend(
                    pairs
                        .chunks_mut(CHUNK)
                        .zip(scratch.chunks_mut(CHUNK))
                        .zip(opt_chunks(motion, CHUNK))
                        .map(chunk),
                )
            }
        });
        if r.wave {
            self.wave_law(&law, !r.on_demand, r.lanes);
        } else if r.blocks {
            // The pool, every pair computed: the sweep by parts — geometry, predictor, law and
            // each pair's terms of the gather in one pass (bitwise the one-thread sweep).
            match (r.elastic, r.on_demand) {
                (true, true) => self.wave_by_parts::<true, false, false>(&law, r.lanes),
                (true, false) => self.wave_by_parts::<true, true, false>(&law, r.lanes),
                _ => self.wave_by_parts::<false, true, true>(&law, r.lanes),
            }
        }
        // Energy accounts, summed chunk by chunk in pair order (deterministic).
        for c in &self.ws.sums3 {
            self.ledger.stored += c[0];
            self.ledger.damping += c[1];
            self.ledger.friction += c[2];
        }
        if r.blocks {
            // (The sweep by parts scattered the heat.)
        } else if let Some(h) = self.heat.as_mut() {
            // Each pair's dissipation, split equally between its two automata.
            // (Scenes with heat keep the per-pair kinematics, `motion`.)
            for (p, m) in self.pair_list.pairs.iter().zip(&self.pair_list.motion) {
                if m.heat != 0.0 {
                    h.dissipated[p.i as usize] += 0.5 * m.heat;
                    h.dissipated[p.j as usize] += 0.5 * m.heat;
                }
            }
        }
    }

    /// Step 6, stresses, forces and torques of every automaton from its pairs; with plasticity or
    /// fracture the stress first, the radial return, the correction of the pairs with bond
    /// breaking and welding, then the forces.
    fn gather_stage(&mut self, r: &Route, dt: f64) {
        // Plane strain without the surface correction: σ_zz is set in the same sweep as the
        // division by Ω below (it only overwrites the zz the scatter left at 0; `Route::zz_now`).
        let zz_now = r.zz_now;
        if r.on_demand {
            // (The stresses are computed when read: plane strain's σ_zz history advances —
            // in the law's sweep when it ran.)
            if !r.wave {
                self.plane_strain_zz(false);
            }
        } else if r.wave || r.face_scatter {
            // The law scattered the stress sums (and, elastic, the forces): divide by Ω (and,
            // `zz_now`, Δσ_zz = D Δσ_m as `plane_strain_zz`).
            let (coeffs, mat, dsm, szz) = (
                &self.coeffs,
                &self.automata.material,
                &self.automata.dsm,
                &mut self.automata.szz,
            );
            for (i, (s, v)) in self
                .automata
                .stress
                .iter_mut()
                .zip(&self.automata.volume)
                .enumerate()
            {
                *s = homogenization::per_volume(*s, *v);
                if zz_now {
                    szz[i] += coeffs[mat[i] as usize].d * dsm[i];
                    s.zz = szz[i];
                }
            }
        }
        if r.on_demand {
            if !r.wave && !r.blocks {
                self.gather::<true, false, false, false>();
            }
        } else if r.elastic {
            if !r.wave && !r.blocks {
                self.gather::<true, true, false, false>();
            }
            self.surface_correct();
            if !zz_now {
                self.plane_strain_zz(true);
            }
        } else {
            if r.wave || r.face_scatter || r.blocks {
            } else if r.faces {
                self.gather::<false, true, true, true>();
            } else {
                self.gather::<false, true, true, false>();
            }
            self.surface_correct();
            if !zz_now {
                self.plane_strain_zz(true);
            }
            self.radial_return();
            // Sequential with every pair computed: the pass that corrects the pairs and breaks
            // bonds also scatters the forces.
            self.finish_pairs(dt, r.fuse_finish, r.blocks);
            if r.fuse_finish || r.blocks {
            } else if r.faces {
                self.gather::<true, false, true, true>();
            } else {
                self.gather::<true, false, true, false>();
            }
        }
    }
}
