use super::*;

impl<D: Dim> Simulation<D> {
    /// Plane strain: σ_zz follows Δσ_zz = D Δσ_m (tracked in `szz`; written into the stresses
    /// `into_stress`).
    pub(super) fn plane_strain_zz(&mut self, into_stress: bool) {
        if !self.automata.szz.is_empty() {
            for i in 0..self.automata.x.len() {
                let c = &self.coeffs[self.automata.material[i] as usize];
                self.automata.szz[i] += c.d * self.automata.dsm[i];
                if into_stress {
                    self.automata.stress[i].zz = self.automata.szz[i];
                }
            }
        }
    }

    /// Per automaton over its pairs: the force and torque (`FORCE`) and the homogenized
    /// stress `σ_i = (1/Ω_i) Σ q S n ⊗ (σ_i n + τ_i)` (`STRESS`); `PARTIAL` weighs partly broken
    /// bonds (scenes with fracture). Const parameters, so each variant is compiled without the
    /// branches of the others.
    pub(super) fn gather<
        const FORCE: bool,
        const STRESS: bool,
        const PARTIAL: bool,
        const FACES: bool,
    >(
        &mut self,
    ) {
        let (want_force, want_stress) = (FORCE, STRESS);
        let par = self.pool.is_some();
        let pairs = &self.pair_list.pairs;
        let scratch = &self.pair_list.scratch;
        let face_d1 = &self.pair_list.face_d1[..];
        let adj = &self.pair_list.adj;
        let start = &self.pair_list.adj_start;
        let vol = &self.automata.volume;
        let sl = self.sleep.as_ref().and_then(SleepState::view);
        let body = |(i, ((f, t), s)): GatherItem<'_, D>| {
            if !crate::sleep::gathered(sl, i) {
                // None of its pairs changed: force, torque and stress stand.
                return;
            }
            let mut fi = D::zero();
            let mut ti = D::Angular::default();
            let mut si = Sym3::default();
            for &e in &adj[start[i] as usize..start[i + 1] as usize] {
                let k = (e >> 1) as usize;
                let p = &pairs[k];
                if p.kind == PairKind::Open {
                    continue;
                }
                let side_j = e & 1 == 1;
                let (wn, wt) = if PARTIAL { p.weights() } else { (1.0, 1.0) };
                let b = arm(p, k, face_d1, &scratch[k], FACES);
                if want_force {
                    let tau = p.tau_mean() * (wt * p.area);
                    let force = p.n * (wn * p.sigma_mean() * p.area + scratch[k].fd) + tau;
                    let arm = if FACES {
                        D::cross_ab(&b, &force)
                    } else {
                        D::cross_ab(&p.n, &tau)
                    };
                    if side_j {
                        fi -= force;
                        ti += arm * p.q_ji() - p.moment;
                    } else {
                        fi += force;
                        ti += arm * p.q_ij + p.moment;
                    }
                }
                if want_stress {
                    let (q, tr) = side_traction(p, side_j, wn, wt);
                    homogenization::add_face::<D>(&mut si, q, p.area, &b, &tr);
                }
            }
            if want_force {
                *f = fi;
                *t = ti;
            }
            if want_stress {
                *s = homogenization::per_volume(si, vol[i]);
            }
        };
        let f = &mut self.automata.f;
        let torque = &mut self.automata.torque;
        let stress = &mut self.automata.stress;
        // Forces only: the stress array is not touched (it is empty while the stresses are
        // computed on demand).
        let forces = |(i, (f, t)): (usize, (&mut D::Vector, &mut D::Angular))| {
            body((i, ((f, t), &mut Sym3::default())))
        };
        exec::run(&self.pool, || {
            if !want_stress {
                if par {
                    f.par_iter_mut()
                        .zip(torque.par_iter_mut())
                        .enumerate()
                        .for_each(forces)
                } else {
                    f.iter_mut()
                        .zip(torque.iter_mut())
                        .enumerate()
                        .for_each(forces)
                }
            } else if par {
                f.par_iter_mut()
                    .zip(torque.par_iter_mut())
                    .zip(stress.par_iter_mut())
                    .enumerate()
                    .for_each(body)
            } else {
                f.iter_mut()
                    .zip(torque.iter_mut())
                    .zip(stress.iter_mut())
                    .enumerate()
                    .for_each(body)
            }
        });
    }

    /// Leave this step's stresses to be computed when read ([`StressOnDemand`]): the eager array's
    /// buffer (or the last step's cache) becomes the spare the next read computes into.
    pub(super) fn defer_stresses(&mut self) {
        let od = &mut self.on_demand;
        let spare = od
            .spare
            .get_mut()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if !od.stale {
            *spare = std::mem::take(&mut self.automata.stress);
            od.stale = true;
        } else if let Some(v) = od.cache.take() {
            *spare = v;
        }
    }

    /// Make the stress array current: stresses left to be computed on demand are computed (or
    /// taken from this step's cache) into it.
    pub(super) fn settle_stresses(&mut self) {
        if !self.on_demand.stale {
            return;
        }
        let out = match self.on_demand.cache.take() {
            Some(v) => v,
            None => {
                let mut v = std::mem::take(
                    self.on_demand
                        .spare
                        .get_mut()
                        .unwrap_or_else(std::sync::PoisonError::into_inner),
                );
                self.homogenize_into(&mut v);
                v
            }
        };
        self.automata.stress = out;
        self.on_demand.stale = false;
    }

    /// The homogenized stresses of the pairs' current state into `out`, as the step of an elastic
    /// scene without faces or sleeping regions computes them: the gather (in adjacency order, the
    /// law's scatter order), the surface correction, plane strain's σ_zz.
    pub(super) fn homogenize_into(&self, out: &mut Vec<Sym3>) {
        monomorphic::homogenize_into::<D>(self, out)
    }

    pub(super) fn homogenize_into_impl(&self, out: &mut Vec<Sym3>) {
        out.clear();
        out.resize(self.automata.x.len(), Sym3::default());
        let (pairs, adj, start, vol) = (
            &self.pair_list.pairs,
            &self.pair_list.adj,
            &self.pair_list.adj_start,
            &self.automata.volume,
        );
        let body = |(i, s): (usize, &mut Sym3)| {
            let mut si = Sym3::default();
            for &e in &adj[start[i] as usize..start[i + 1] as usize] {
                let p = &pairs[(e >> 1) as usize];
                if p.kind == PairKind::Open {
                    continue;
                }
                let (q, tr) = side_traction(p, e & 1 == 1, 1.0, 1.0);
                homogenization::add_face::<D>(&mut si, q, p.area, &p.n, &tr);
            }
            *s = homogenization::per_volume(si, vol[i]);
        };
        let par = self.pool.is_some();
        exec::run(&self.pool, || {
            if par {
                out.par_iter_mut().enumerate().for_each(body)
            } else {
                out.iter_mut().enumerate().for_each(body)
            }
        });
        self.surface_correct_into(out);
        for (s, &z) in out.iter_mut().zip(&self.automata.szz) {
            s.zz = z;
        }
    }

    /// The surface correction of the homogenized stress ([`Settings::surface_correction`]):
    /// `σ_i = sym(A_i⁻¹ T_i)`, `A_i = Σ q S b⊗m`, `T_i = Σ q S b⊗t` over the faces `i` has (the
    /// in-plane block in 2D). For a homogeneous σ, `t = σ m` and `T = A σ`, so this recovers σ
    /// from any set of faces that spans the space; where `A_i = Ω_i I` (interior) the gather's
    /// value is kept bitwise.
    pub(super) fn surface_correct(&mut self) {
        let mut stress = std::mem::take(&mut self.automata.stress);
        self.surface_correct_into(&mut stress);
        self.automata.stress = stress;
    }

    /// [`Simulation::surface_correct`] of the stresses `stress`.
    pub(super) fn surface_correct_into(&self, stress: &mut [Sym3]) {
        if !self.settings.surface_correction {
            return;
        }
        let n = D::N;
        let faces = self.faces.is_some();
        let fracture = self.fracture;
        let (pairs, scratch, face_d1, adj, start, vol) = (
            &self.pair_list.pairs,
            &self.pair_list.scratch,
            &self.pair_list.face_d1[..],
            &self.pair_list.adj,
            &self.pair_list.adj_start,
            &self.automata.volume,
        );
        let sl = self.sleep.as_ref().and_then(SleepState::view);
        let body = |(i, st): (usize, &mut Sym3)| {
            if !crate::sleep::gathered(sl, i) {
                return;
            }
            let mut sums = homogenization::SurfaceSums::default();
            for &e in &adj[start[i] as usize..start[i + 1] as usize] {
                let k = (e >> 1) as usize;
                let p = &pairs[k];
                if p.kind == PairKind::Open {
                    continue;
                }
                let side_j = e & 1 == 1;
                let (wn, wt) = if fracture { p.weights() } else { (1.0, 1.0) };
                let b = arm(p, k, face_d1, &scratch[k], faces);
                let (q, tr) = side_traction(p, side_j, wn, wt);
                let (b3, m3, t3) = (D::to3(&b), D::to3(&p.n), D::to3(&tr));
                sums.add(n, q * p.area, &b3, &m3, &t3);
            }
            sums.correct(n, vol[i], st);
        };
        let par = self.pool.is_some();
        exec::run(&self.pool, || {
            if par {
                stress.par_iter_mut().enumerate().for_each(body)
            } else {
                stress.iter_mut().enumerate().for_each(body)
            }
        });
    }
}
