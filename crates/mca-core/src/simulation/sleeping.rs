use super::*;

impl<D: Dim> Simulation<D> {
    /// The half kick a sleeper missed, given as it wakes: at rest it had `v_{n−½} = 0`, so
    /// velocity Verlet's `v_n = F_n Δt/(2m)` (and the spin alike), the state of an automaton
    /// that has been at rest under its load. Returns the kinetic energy it adds and the work of
    /// the applied and field forces in it (J).
    pub(super) fn wake_kick(&mut self, i: usize) -> (f64, f64) {
        let h = 0.5 * self.dt;
        let mut fe = D::zero();
        if !self.automata.f_ext.is_empty() {
            fe += self.automata.f_ext[i];
        }
        if !self.automata.f_field.is_empty() {
            fe += self.automata.f_field[i];
        }
        self.automata.v[i] = (self.automata.f[i] + fe) * (self.automata.inv_mass[i] * h);
        self.automata.w[i] = self.automata.torque[i] * (h / self.automata.inertia[i]);
        let ke = 0.5
            * (self.automata.mass[i] * self.automata.v[i].norm2()
                + self.automata.inertia[i] * self.automata.w[i].norm2());
        (ke, fe.dot(&self.automata.v[i]) * 0.5 * h)
    }

    /// The sleep pass at the end of a step ([`crate::sleep`]): quiet automata fall asleep,
    /// disturbed sleepers wake. Returns the change of kinetic energy it made (J): what falling
    /// asleep removed (booked as numerical) and what the wake kicks gave.
    pub(super) fn sleep_update(&mut self) -> f64 {
        let (Some(cfg), Some(sl)) = (self.settings.sleep, self.sleep.as_mut()) else {
            return 0.0;
        };
        let vs2 = cfg.speed * cfg.speed;
        let alpha = self.plastic.as_ref().map(|p| &p.alpha[..]);
        let (has_ext, has_field) = (
            !self.automata.f_ext.is_empty(),
            !self.automata.f_field.is_empty(),
        );
        let (kind, f, f_ext, f_field) = (
            &self.automata.kind,
            &self.automata.f,
            &self.automata.f_ext,
            &self.automata.f_field,
        );
        let (diameter, inv_mass) = (&self.automata.diameter, &self.automata.inv_mass);
        let dt = self.dt;
        type Job<'a, V, W> = (
            usize,
            (
                (
                    (
                        ((&'a mut [u8], &'a mut [u32]), &'a mut [[f64; 3]]),
                        &'a mut [[f64; 3]],
                    ),
                    &'a mut [V],
                ),
                &'a mut [W],
            ),
        );
        let jobs: Vec<Job<'_, D::Vector, D::Angular>> = sl
            .flags
            .chunks_mut(KICK_CHUNK)
            .zip(sl.quiet.chunks_mut(KICK_CHUNK))
            .zip(sl.load0.chunks_mut(KICK_CHUNK))
            .zip(sl.drift.chunks_mut(KICK_CHUNK))
            .zip(self.automata.v.chunks_mut(KICK_CHUNK))
            .zip(self.automata.w.chunks_mut(KICK_CHUNK))
            .enumerate()
            .collect();
        // Per chunk: automata asleep, automata that woke or stopped being moved, automata
        // quiet long enough to sleep.
        type Out = (usize, Vec<u32>, Vec<u32>);
        let body = |(c, (((((flags, quiet), load0), drift), v), w)): Job<
            '_,
            D::Vector,
            D::Angular,
        >|
         -> Out {
            let (mut asleep, mut changed, mut ready) = (0, Vec::new(), Vec::new());
            for l in 0..flags.len() {
                let i = c * KICK_CHUNK + l;
                let was = flags[l] & AWAKE != 0;
                let now = match kind[i] {
                    MOVED => true,
                    FIXED => false,
                    _ => {
                        let mut ft = f[i];
                        if has_ext {
                            ft += f_ext[i];
                        }
                        let pushed = has_field && f_field[i].norm2() > 0.0;
                        if pushed {
                            ft += f_field[i];
                        }
                        let held = flags[l] & HELD != 0 || pushed;
                        if was {
                            let r = 0.5 * diameter[i];
                            let speed = v[l].norm2() + w[l].norm2() * r * r;
                            if !held && speed < vs2 {
                                quiet[l] += 1;
                                // Falls asleep below if its partners are quiet too
                                // (checked every `SLEEP_CHECK` steps once it is ready).
                                if quiet[l] >= cfg.quiet_steps
                                    && (quiet[l] - cfg.quiet_steps) % SLEEP_CHECK == 0
                                {
                                    ready.push(i as u32);
                                }
                                true
                            } else {
                                quiet[l] = 0;
                                true
                            }
                        } else {
                            let flowed = alpha.is_some_and(|a| a[i] < 1.0 - 1e-9);
                            // The velocity the change of load would have given it (m/s).
                            let u = D::vec(drift[l]) + (ft - D::vec(load0[l])) * (dt * inv_mass[i]);
                            drift[l] = D::to3(&u);
                            held || flowed || u.norm2() > vs2
                        }
                    }
                };
                if now != was {
                    flags[l] ^= AWAKE;
                    quiet[l] = 0;
                    changed.push(i as u32);
                }
                if !now && kind[i] == FREE {
                    asleep += 1;
                }
            }
            (asleep, changed, ready)
        };
        let par = self.pool.is_some();
        let outs: Vec<Out> = exec::run(&self.pool, || {
            if par {
                jobs.into_par_iter().map(body).collect()
            } else {
                jobs.into_iter().map(body).collect()
            }
        });
        // Merged chunk by chunk in automaton order (the same for any thread count).
        let (mut asleep, mut changed, mut ready) = (0, Vec::new(), Vec::new());
        for (a, c, r) in outs {
            asleep += a;
            changed.extend(c);
            ready.extend(r);
        }
        // Regions sleep, not lone automata: one whose partners are all quiet as long (or at
        // rest already) falls asleep — in automaton order. A lone quiet automaton among moving
        // ones would save no pair (its pairs stay active) and only freeze its vibration.
        let mut removed = 0.0;
        for &iu in &ready {
            let i = iu as usize;
            let calm = partners(
                &self.pair_list.adj,
                &self.pair_list.adj_start,
                &self.pair_list.pairs,
                i,
            )
            .all(|k| sl.flags[k] & AWAKE == 0 || sl.quiet[k] >= cfg.quiet_steps);
            if !calm {
                continue;
            }
            // Its leapfrog kinetic energy `½ m v_{n−½}·v_{n+½}`: the kinetic account with its
            // Verlet term, which it leaves.
            removed += 0.5
                * (self.automata.mass[i] * self.automata.v[i].norm2()
                    + self.automata.inertia[i] * self.automata.w[i].norm2())
                - 0.125
                    * dt
                    * dt
                    * (self.automata.f[i].norm2() * self.automata.inv_mass[i]
                        + self.automata.torque[i].norm2() / self.automata.inertia[i]);
            self.automata.v[i] = D::zero();
            self.automata.w[i] = D::Angular::default();
            let mut ft = self.automata.f[i];
            if has_ext {
                ft += self.automata.f_ext[i];
            }
            sl.load0[i] = D::to3(&ft);
            sl.drift[i] = [0.0; 3];
            sl.flags[i] &= !AWAKE;
            sl.quiet[i] = 0;
            changed.push(iu);
            asleep += 1;
        }
        sl.asleep = asleep;
        sl.all_pairs = false;
        if !changed.is_empty() {
            let (adj, start, pairs) = (
                &self.pair_list.adj,
                &self.pair_list.adj_start,
                &self.pair_list.pairs,
            );
            sl.relive_around(&changed, |k| partners(adj, start, pairs, k));
        }
        sl.removed += removed;
        self.ledger.numerical += removed;
        let mut added = 0.0;
        for &i in &changed {
            let i = i as usize;
            if self.automata.kind[i] == FREE && self.sleep.as_ref().unwrap().flags[i] & AWAKE != 0 {
                let (ke, we) = self.wake_kick(i);
                added += ke;
                self.ledger.external += we;
            }
        }
        added - removed
    }

    /// Hold awake, from now until the next call, the automata for which `inside(x)` is true
    /// (positions in m), and wake those of them asleep: a zone around a tool that moves, say.
    /// Does nothing without sleeping regions ([`Settings::sleep`]).
    pub fn hold_awake(&mut self, inside: impl Fn(&D::Vector) -> bool) {
        let t0 = Instant::now();
        let Some(sl) = self.sleep.as_mut() else {
            return;
        };
        let mut changed: Vec<u32> = Vec::new();
        for (i, x) in self.automata.x.iter().enumerate() {
            if inside(x) {
                sl.flags[i] |= HELD;
                if sl.flags[i] & AWAKE == 0 && self.automata.kind[i] == FREE {
                    sl.flags[i] |= AWAKE;
                    sl.quiet[i] = 0;
                    changed.push(i as u32);
                }
            } else {
                sl.flags[i] &= !HELD;
            }
        }
        if !changed.is_empty() {
            sl.asleep -= changed.len();
            let (adj, start, pairs) = (
                &self.pair_list.adj,
                &self.pair_list.adj_start,
                &self.pair_list.pairs,
            );
            sl.relive_around(&changed, |k| partners(adj, start, pairs, k));
        }
        for &i in &changed {
            let (_, we) = self.wake_kick(i as usize);
            self.ledger.external += we;
        }
        self.times.sleep += t0.elapsed().as_secs_f64();
    }

    /// Free automata asleep now (0 without sleeping regions).
    pub fn asleep_count(&self) -> usize {
        self.sleep.as_ref().map_or(0, |s| s.asleep)
    }

    /// Is automaton `i` a free automaton asleep now? (False without sleeping regions.)
    pub fn is_asleep(&self, i: usize) -> bool {
        self.sleep
            .as_ref()
            .is_some_and(|s| self.automata.kind.get(i) == Some(&FREE) && s.flags[i] & AWAKE == 0)
    }

    /// Kinetic energy removed by automata falling asleep since the start (J; part of the
    /// ledger's `numerical` account).
    pub fn sleep_energy(&self) -> f64 {
        self.sleep.as_ref().map_or(0.0, |s| s.removed)
    }
}
