use super::*;

impl<D: Dim> Simulation<D> {
    /// Half kick of the free automata by `h` (s); returns the kinetic energy after it (J) and
    /// `Σ |F|²/m + |T|²/J` over the automata it kicked (W/s, for the ledger's Verlet term) —
    /// both 0 unless `SUMS` (the step's first half kick needs neither). `DRIFT`: each kicked
    /// automaton then drifts by `dt` (s) in the same pass, `x += v Δt` and its orientation by
    /// `ω Δt` with the velocities just kicked (one pass over the automata instead of two), and
    /// the third value is the largest squared displacement since the last neighbour build (m²).
    pub(super) fn kick<const SUMS: bool, const DRIFT: bool>(
        &mut self,
        h: f64,
        dt: f64,
    ) -> (f64, f64, f64) {
        let ld = self.settings.local_damping;
        let has_ext = !self.automata.f_ext.is_empty();
        let has_field = !self.automata.f_field.is_empty();
        // The thermal model's dissipation per automaton, written only with local damping.
        let n = self.automata.x.len();
        let heat = self
            .heat
            .as_mut()
            .filter(|_| ld > 0.0)
            .map(|h| &mut h.dissipated[..]);
        type Job<'a, V, W, R> = (
            usize,
            (
                ((&'a mut [V], &'a mut [W]), Option<&'a mut [f64]>),
                (Option<&'a mut [V]>, Option<&'a mut [R]>),
            ),
        );
        let (f, f_ext, f_field, torque) = (
            &self.automata.f,
            &self.automata.f_ext,
            &self.automata.f_field,
            &self.automata.torque,
        );
        let x_build = &self.x_build;
        let (kind, mass, inv_mass, inertia) = (
            &self.automata.kind,
            &self.automata.mass,
            &self.automata.inv_mass,
            &self.automata.inertia,
        );
        let asleep = self.sleep.as_ref().map(|s| &s.flags[..]);
        // Per chunk: external work, numerical-damping work, kinetic energy (J), Σ |F|²/m + |T|²/J,
        // the largest squared displacement (m²).
        type Out = [f64; 5];
        let body = |(c, (((vs, ws), mut hd), (xs, rs))): Job<
            '_,
            D::Vector,
            D::Angular,
            D::Rotation,
        >|
         -> Out {
            let (mut w_ext, mut w_num, mut ke, mut f2) = (0.0, 0.0, 0.0, 0.0);
            let mut maxd2: f64 = 0.0;
            // (Both present exactly when `DRIFT`.)
            let mut drift = xs.zip(rs);
            for l in 0..vs.len() {
                let i = c * KICK_CHUNK + l;
                if kind[i] == FREE && crate::sleep::awake(asleep, i) {
                    let mut ft = f[i];
                    let mut fe = D::zero();
                    if has_ext {
                        fe += f_ext[i];
                    }
                    if has_field {
                        fe += f_field[i];
                    }
                    ft += fe;
                    let v0 = vs[l];
                    let mut fd = D::zero();
                    if ld > 0.0 {
                        for k in 0..D::N {
                            fd[k] =
                                -ld * ft[k].abs() * v0[k].signum() * (v0[k] != 0.0) as u8 as f64;
                        }
                    }
                    if SUMS {
                        f2 += f[i].norm2() * inv_mass[i] + torque[i].norm2() / inertia[i];
                    }
                    let v1 = v0 + (ft + fd) * (inv_mass[i] * h);
                    let va = (v0 + v1) * 0.5;
                    if has_ext || has_field {
                        w_ext += fe.dot(&va) * h;
                    }
                    let mut wi = 0.0;
                    if ld > 0.0 {
                        wi -= fd.dot(&va) * h;
                    }
                    vs[l] = v1;
                    let tq = torque[i];
                    let w0 = ws[l];
                    let mut td = D::Angular::default();
                    if ld > 0.0 {
                        // Damp the spin the same way, on the torque's magnitude.
                        let tn = tq.norm2().sqrt();
                        let wn = w0.norm2().sqrt();
                        if wn > 0.0 {
                            td = w0 * (-ld * tn / wn);
                        }
                    }
                    let w1 = w0 + (tq + td) * (h / inertia[i]);
                    if ld > 0.0 {
                        wi -= td.dot(&((w0 + w1) * 0.5)) * h;
                        w_num += wi;
                        if let Some(hd) = hd.as_deref_mut() {
                            hd[l] += wi;
                        }
                    }
                    ws[l] = w1;
                    if let Some((xs, rs)) = drift.as_mut().filter(|_| DRIFT) {
                        xs[l] += v1 * dt;
                        rs[l] = D::rot_advance(&rs[l], &(w1 * dt));
                        maxd2 = maxd2.max((xs[l] - x_build[i]).norm2());
                    }
                }
                if SUMS {
                    ke += 0.5 * (mass[i] * vs[l].norm2() + inertia[i] * ws[l].norm2());
                }
            }
            [w_ext, w_num, ke, f2, maxd2]
        };
        let par = self.pool.is_some();
        let (v, w, sums) = (
            &mut self.automata.v,
            &mut self.automata.w,
            &mut self.ws.sums5,
        );
        let (x, rot) = if DRIFT {
            (
                Some(&mut self.automata.x[..]),
                Some(&mut self.automata.rot[..]),
            )
        } else {
            (None, None)
        };
        exec::run(&self.pool, || {
            if par {
                v.par_chunks_mut(KICK_CHUNK)
                    .zip(w.par_chunks_mut(KICK_CHUNK))
                    .zip(opt_par_chunks(heat, n, KICK_CHUNK))
                    .zip(opt_par_chunks(x, n, KICK_CHUNK).zip(opt_par_chunks(rot, n, KICK_CHUNK)))
                    .enumerate()
                    .map(body)
                    .collect_into_vec(sums)
            } else {
                sums.clear();
                sums.extend(
                    v.chunks_mut(KICK_CHUNK)
                        .zip(w.chunks_mut(KICK_CHUNK))
                        .zip(opt_chunks(heat, KICK_CHUNK))
                        .zip(opt_chunks(x, KICK_CHUNK).zip(opt_chunks(rot, KICK_CHUNK)))
                        .enumerate()
                        .map(body),
                )
            }
        });
        // Summed chunk by chunk in automaton order (the same for any thread count).
        let (mut ke, mut f2, mut maxd2) = (0.0, 0.0, 0.0f64);
        for &[we, wn, k, g, d2] in &self.ws.sums5 {
            self.ledger.external += we;
            self.ledger.numerical += wn;
            ke += k;
            f2 += g;
            maxd2 = maxd2.max(d2);
        }
        (ke, f2, maxd2)
    }

    /// The drift of the prescribed groups by `dt` (s) (the free automata drift in the first half
    /// kick's pass, [`Simulation::kick`]), given the free automata's largest squared displacement
    /// since the last neighbour build `free_d2` (m²).
    pub(super) fn drift_groups(&mut self, dt: f64, free_d2: f64) {
        let mut maxd2 = free_d2.max(self.max_disp2);
        let t1 = self.time + dt;
        let mut react = 0.0;
        for g in &mut self.motions {
            let tau = t1 - g.t_start;
            let m = g.motion;
            for (k, &iu) in g.members.iter().enumerate() {
                let i = iu as usize;
                let rel = D::rotate(&(g.x_ref[k] - m.center), &(m.angular_velocity * tau));
                let xn = m.center + m.velocity * tau + rel;
                let dx = xn - self.automata.x[i];
                let ke0 = 0.5
                    * (self.automata.mass[i] * self.automata.v[i].norm2()
                        + self.automata.inertia[i] * self.automata.w[i].norm2());
                react -= 0.5
                    * (self.automata.f[i].dot(&dx)
                        + self.automata.torque[i].dot(&(m.angular_velocity * dt)));
                g.dx[k] = dx;
                self.automata.x[i] = xn;
                self.automata.v[i] = m.velocity + D::cross_wa(&m.angular_velocity, &rel);
                self.automata.w[i] = m.angular_velocity;
                self.automata.rot[i] =
                    D::rot_advance(&self.automata.rot[i], &(m.angular_velocity * dt));
                let ke1 = 0.5
                    * (self.automata.mass[i] * self.automata.v[i].norm2()
                        + self.automata.inertia[i] * self.automata.w[i].norm2());
                react += ke1 - ke0;
                let dd = (self.automata.x[i] - self.x_build[i]).norm2();
                if dd > maxd2 {
                    maxd2 = dd;
                }
            }
        }
        self.reaction_work = react;
        self.max_disp2 = maxd2;
    }

    pub(super) fn finish_motions(&mut self) {
        let dt = self.dt;
        let mut react = self.reaction_work;
        for g in &self.motions {
            for (k, &iu) in g.members.iter().enumerate() {
                let i = iu as usize;
                react -= 0.5
                    * (self.automata.f[i].dot(&g.dx[k])
                        + self.automata.torque[i].dot(&(g.motion.angular_velocity * dt)));
            }
        }
        self.ledger.external += react;
        self.reaction_work = 0.0;
    }
}
