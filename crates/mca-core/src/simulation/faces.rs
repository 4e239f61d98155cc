use super::*;

impl<D: Dim> Simulation<D> {
    /// Per-automaton reference data of the finite-strain faces.
    pub(super) fn init_faces(&mut self) {
        use crate::laws::finite_strain::{embed, inverse_or_identity, outer};
        let n = self.automata.x.len();
        let mut a = vec![nalgebra::Matrix3::<f64>::zeros(); n];
        let f = self.faces.as_mut().expect("faces on");
        for (p, fp) in self.pair_list.pairs.iter().zip(&f.pairs) {
            if fp.follows() {
                let o = outer::<D>(&fp.d_ref, &fp.d_ref);
                a[p.i as usize] += o;
                a[p.j as usize] += o;
            }
        }
        f.a_inv = a
            .iter()
            .map(|m| inverse_or_identity(&embed(*m, D::N)))
            .collect();
        f.f_prev = vec![nalgebra::Matrix3::identity(); n];
        f.f_now = vec![nalgebra::Matrix3::identity(); n];
        f.deps = vec![nalgebra::Matrix3::zeros(); n];
        f.omega0 = self.automata.volume.clone();
    }

    /// Finite strain, before the law: each automaton's deformation gradient, volume and
    /// incremental strain; each pair's face (Nanson) and the kinematics that drive the law.
    pub(super) fn faces_prepare(&mut self, dt: f64) {
        use crate::laws::finite_strain::{apply, bisector, embed, face, outer, sym};
        let Some(fs) = self.faces.as_mut() else {
            return;
        };
        let n = self.automata.x.len();
        // Fit over the bonds the automaton has now (broken bonds drop out of the fit).
        let mut b = vec![nalgebra::Matrix3::<f64>::zeros(); n];
        let mut a = vec![nalgebra::Matrix3::<f64>::zeros(); n];
        for (p, (fp, d1)) in self
            .pair_list
            .pairs
            .iter()
            .zip(fs.pairs.iter().zip(&self.pair_list.face_d1))
        {
            if fp.follows() && p.kind == PairKind::Bonded {
                let o = outer::<D>(d1, &fp.d_ref);
                b[p.i as usize] += o;
                b[p.j as usize] += o;
                let r = outer::<D>(&fp.d_ref, &fp.d_ref);
                a[p.i as usize] += r;
                a[p.j as usize] += r;
            }
        }
        let plane_stress = D::N == 2 && self.plane == PlaneMode::Stress;
        for i in 0..n {
            let ai = embed(a[i], D::N);
            // Too few bonds to span the space (a fragment edge): keep the last gradient.
            let det_ref = 1.0 / fs.a_inv[i].determinant();
            let Some(ainv) = ai
                .try_inverse()
                .filter(|_| ai.determinant().abs() > 1e-3 * det_ref.abs())
            else {
                fs.deps[i] = nalgebra::Matrix3::zeros();
                fs.f_now[i] = fs.f_prev[i];
                continue;
            };
            let mut f = embed(b[i], D::N) * ainv;
            if plane_stress {
                // The thickness follows from plastic incompressibility and the elastic volume
                // change tr σ/(3K): λ_z = (1 + (σ_xx + σ_yy)/(3K)) / det F_plane.
                let k = self.materials[self.automata.material[i] as usize].bulk;
                let s = &self.automata.stress[i];
                f[(2, 2)] = (1.0 + (s.xx + s.yy) / (3.0 * k)) / f.determinant();
            }
            let f = if f.determinant() > 0.0 && f[(2, 2)] > 0.0 {
                f
            } else {
                fs.f_prev[i]
            };
            let mid = (f + fs.f_prev[i]) * 0.5;
            let l = (f - fs.f_prev[i]) * crate::laws::finite_strain::inverse_or_identity(&mid);
            fs.deps[i] = sym(&l);
            fs.f_now[i] = f;
            self.automata.volume[i] = fs.omega0[i] * f.determinant();
        }
        self.face_kin.clear();
        for (k, (p, (fp, s))) in self
            .pair_list
            .pairs
            .iter()
            .zip(fs.pairs.iter().zip(&self.pair_list.scratch))
            .enumerate()
        {
            let (i, j) = (p.i as usize, p.j as usize);
            let d1 = self.pair_list.face_d1[k];
            let r1 = s.r1;
            let b1 = d1 * (1.0 / r1);
            let r0 = fp.b_prev.norm2().sqrt();
            let b0 = fp.b_prev * (1.0 / r0);
            let bh = bisector::<D>(&b0, &b1);
            let du = (d1 - fp.b_prev)
                - D::cross_wa(
                    &((self.automata.w[i] * p.q_ij + self.automata.w[j] * (r0 - p.q_ij)) * dt),
                    &bh,
                );
            let (area, m1, ueff) = if fp.follows() && p.kind == PairKind::Bonded {
                let fbar = (fs.f_now[i] + fs.f_now[j]) * 0.5;
                let (area, m1) = face::<D>(&fbar, fp);
                let mh = bisector::<D>(&p.n, &m1);
                let de = (fs.deps[i] + fs.deps[j]) * 0.5;
                (area, m1, du + apply::<D>(&de, &(mh - bh)) * r0)
            } else {
                (p.area, if p.kind == PairKind::Open { p.n } else { b1 }, du)
            };
            let mh = bisector::<D>(&p.n, &m1);
            let dr = ueff.dot(&m1);
            let drw = du.dot(&m1);
            let k = Kinematics {
                n1: m1,
                nh: mh,
                r1,
                dr,
                du_t: ueff - m1 * dr,
                dr_work: drw,
                du_t_work: du - m1 * drw,
            };
            // Volumetric share for the predictor: S (Δu·m_h)/r, exact with Σ q S b⊗m = Ω I.
            self.face_kin.push((k, area * du.dot(&mh) / r0, area));
        }
    }

    /// Finite strain, after the step: remember this step's gradients and bond vectors.
    pub(super) fn faces_finish(&mut self) {
        if let Some(fs) = self.faces.as_mut() {
            std::mem::swap(&mut fs.f_prev, &mut fs.f_now);
            for (fp, d1) in fs.pairs.iter_mut().zip(&self.pair_list.face_d1) {
                fp.b_prev = *d1;
            }
        }
    }

    /// The pair law in finite-strain scenes (sequential): the face kinematics of
    /// [`Self::faces_prepare`] drive [`update_pair_with`]. `scatter`: each pair adds its terms
    /// of the stress homogenization (before the division by the volume) to its two automata
    /// (bitwise the stress gather's sums, which it replaces).
    pub(super) fn faces_law(&mut self, law: &LawSettings, scatter: bool) {
        let (mut st, mut dm, mut sl) = (0.0, 0.0, 0.0);
        if scatter {
            self.automata.stress.fill(Sym3::default());
        }
        for k in 0..self.pair_list.pairs.len() {
            let p = &mut self.pair_list.pairs[k];
            if p.kind == PairKind::Open {
                self.pair_list.scratch[k].fd = 0.0;
                if let Some(m) = self.pair_list.motion.get_mut(k) {
                    m.heat = 0.0;
                }
                continue;
            }
            let (i, j) = (p.i as usize, p.j as usize);
            let side = |i: usize| {
                let c = &self.coeffs[self.automata.material[i] as usize];
                Side::<D> {
                    g: c.g,
                    d: c.d,
                    dsm: self.automata.dsm[i],
                    pm: c.pm,
                    w: self.automata.w[i],
                }
            };
            let (kin, _, area) = self.face_kin[k];
            let split = p.q_ij / p.r;
            // The face area changes within the step: the work uses the mean of the two ends'
            // forces, S₀ t₀ and S₁ t₁, so the part booked with S₁ t₀ is corrected below.
            let (s_old, t0) = (p.area, (p.sigma_mean(), p.tau_mean()));
            p.area = area;
            let mass = &self.automata.mass;
            let mr = || mass[i] * mass[j] / (mass[i] + mass[j]);
            let mut o = update_pair_with(p, &kin, &side(i), &side(j), mr, law);
            o.stored += 0.5 * (s_old - area) * (t0.0 * kin.dr_work + t0.1.dot(&kin.du_t_work));
            // Keep the split of the bond at the contact point in proportion.
            p.q_ij = split * p.r;
            self.pair_list.scratch[k].fd = o.damping_force;
            if let Some(m) = self.pair_list.motion.get_mut(k) {
                *m = PairMotion {
                    deq: o.strain_increment(kin.r1),
                    dr: kin.dr_work,
                    dut: kin.du_t_work,
                    heat: o.damped + o.slip,
                };
            }
            if p.kind == PairKind::Contact && p.sig_i == 0.0 && p.sig_j == 0.0 {
                p.kind = PairKind::Open;
            } else if scatter {
                let b = arm(
                    p,
                    k,
                    &self.pair_list.face_d1,
                    &self.pair_list.scratch[k],
                    true,
                );
                scatter_pair::<D, false, true, true, true>(
                    p,
                    0.0,
                    &b,
                    &mut [],
                    &mut [],
                    &mut self.automata.stress,
                    0,
                );
            }
            st += o.stored;
            dm += o.damped;
            sl += o.slip;
        }
        self.ledger.stored += st;
        self.ledger.damping += dm;
        self.ledger.friction += sl;
    }
}
