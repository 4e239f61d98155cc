use super::*;

impl<D: Dim> Simulation<D> {
    // ----- boundary conditions -------------------------------------------------------------

    pub(super) fn members(&self, g: GroupId) -> Result<Vec<u32>> {
        self.groups
            .get(g.0)
            .map(|m| m.1.clone())
            .ok_or(McaError::BadIndex {
                what: "group",
                index: g.0,
                len: self.groups.len(),
            })
    }

    pub(super) fn release_members(&mut self, members: &[u32]) {
        for g in &mut self.motions {
            let keep: Vec<bool> = g.members.iter().map(|m| !members.contains(m)).collect();
            let mut k = 0;
            g.members.retain(|_| {
                k += 1;
                keep[k - 1]
            });
            let mut k = 0;
            g.x_ref.retain(|_| {
                k += 1;
                keep[k - 1]
            });
            g.dx.truncate(g.members.len());
        }
        self.motions.retain(|g| !g.members.is_empty());
        for &i in members {
            self.automata.kind[i as usize] = FREE;
        }
    }

    /// Fix a group in place (zero velocity and spin).
    pub fn fix(&mut self, g: GroupId) -> Result<()> {
        let m = self.members(g)?;
        self.release_members(&m);
        for &i in &m {
            let i = i as usize;
            self.automata.kind[i] = FIXED;
            self.ledger.external -= 0.5
                * (self.automata.mass[i] * self.automata.v[i].norm2()
                    + self.automata.inertia[i] * self.automata.w[i].norm2());
            self.automata.v[i] = D::zero();
            self.automata.w[i] = D::Angular::default();
        }
        Ok(())
    }

    /// Prescribe a rigid motion for a group from now on (positions, velocities and spins are set
    /// every step; the work the grip does is counted as external work).
    pub fn prescribe(&mut self, g: GroupId, motion: Motion<D>) -> Result<()> {
        if !(motion.velocity.is_finite()
            && motion.angular_velocity.is_finite()
            && motion.center.is_finite())
        {
            return Err(McaError::Invalid(format!(
                "prescribed motion has a non-finite component: {motion:?}"
            )));
        }
        let m = self.members(g)?;
        self.release_members(&m);
        let x_ref = m.iter().map(|&i| self.automata.x[i as usize]).collect();
        for &i in &m {
            self.automata.kind[i as usize] = MOVED;
        }
        if let Some(sl) = self.sleep.as_mut() {
            // Moved from the next step on: awake now, so their pairs are computed in it.
            let woken: Vec<u32> = m
                .iter()
                .copied()
                .filter(|&i| sl.flags[i as usize] & AWAKE == 0)
                .collect();
            for &i in &woken {
                sl.flags[i as usize] |= AWAKE;
            }
            let (adj, start, pairs) = (
                &self.pair_list.adj,
                &self.pair_list.adj_start,
                &self.pair_list.pairs,
            );
            sl.relive_around(&woken, |k| partners(adj, start, pairs, k));
        }
        self.motions.push(MotionGroup {
            dx: vec![D::zero(); m.len()],
            members: m,
            x_ref,
            motion,
            t_start: self.time,
        });
        Ok(())
    }

    /// Release a group: its automata move freely again.
    pub fn release(&mut self, g: GroupId) -> Result<()> {
        let m = self.members(g)?;
        self.release_members(&m);
        Ok(())
    }

    /// Apply a total force `force` (N), shared equally by the automata of a group, from now on
    /// (replacing an earlier force on the same group).
    pub fn apply_force(&mut self, g: GroupId, force: D::Vector) -> Result<()> {
        if !force.is_finite() {
            return Err(McaError::Invalid(format!(
                "applied force {force:?} is not finite"
            )));
        }
        let m = self.members(g)?;
        if self.automata.f_ext.is_empty() {
            self.automata.f_ext = vec![D::zero(); self.automata.x.len()];
        }
        if let Some(k) = self.forces.iter().position(|(mm, _)| *mm == m) {
            let old = self.forces[k].1 * (1.0 / m.len() as f64);
            for &i in &m {
                self.automata.f_ext[i as usize] -= old;
            }
            self.forces.remove(k);
        }
        let per = force * (1.0 / m.len() as f64);
        for &i in &m {
            self.automata.f_ext[i as usize] += per;
        }
        self.forces.push((m, force));
        Ok(())
    }

    /// Apply a traction `t` (Pa) over an area `area` (m²) to a group: a total force `t·area`.
    pub fn apply_traction(&mut self, g: GroupId, traction: D::Vector, area: f64) -> Result<()> {
        positive("traction area (m²)", area)?;
        self.apply_force(g, traction * area)
    }

    /// Stretch a periodic axis by `strain` (dimensionless): the cell length and every automaton's
    /// coordinate along it are scaled by `1 + strain` about the cell origin (an affine remap).
    pub fn deform_periodic(&mut self, axis: usize, strain: f64) -> Result<()> {
        let p = self
            .periodic
            .get(axis)
            .copied()
            .flatten()
            .ok_or_else(|| McaError::Invalid(format!("axis {axis} is not periodic")))?;
        if !(strain.is_finite() && strain > -0.5 && strain < 0.5) {
            return Err(McaError::OutOfRange {
                name: "periodic strain increment",
                value: strain,
                allowed: "−0.5 < ε < 0.5",
            });
        }
        let s = 1.0 + strain;
        self.cell_deformed = true;
        for x in &mut self.automata.x {
            x[axis] = p.origin + (x[axis] - p.origin) * s;
        }
        for g in &mut self.motions {
            for x in &mut g.x_ref {
                x[axis] = p.origin + (x[axis] - p.origin) * s;
            }
        }
        self.periodic[axis] = Some(PeriodicAxis {
            origin: p.origin,
            length: p.length * s,
        });
        Ok(())
    }
}
