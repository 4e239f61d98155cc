use super::*;

impl<D: Dim> Simulation<D> {
    /// Automata far outside the scene: an automaton flung away is a numerical failure (or a
    /// boundary condition that throws it), never physics the run can continue with.
    pub(super) fn check_domain(&self) -> Result<()> {
        let [lo, hi] = self.domain;
        for (i, p) in self.automata.x.iter().enumerate() {
            let c = D::to3(p);
            if let Some(k) = (0..D::N).find(|&k| c[k] < lo[k] || c[k] > hi[k]) {
                return Err(McaError::Unstable {
                    step: self.steps + 1,
                    automaton: i,
                    quantity: ["x (m)", "y (m)", "z (m)"][k],
                    value: c[k],
                    cause: format!(
                        "the automaton left the domain [{:.3e}, {:.3e}] m on that axis (the \
                         scene's extent grown by its size); a body was flung away by a too large \
                         force or velocity; {}",
                        lo[k],
                        hi[k],
                        self.step_hint()
                    ),
                });
            }
        }
        Ok(())
    }

    /// Pairs closer than `overlap_limit` of their contact distance: a compression no material
    /// allows.
    pub(super) fn check_overlaps(&self) -> Result<()> {
        let limit = self.settings.overlap_limit;
        if limit == 0.0 {
            return Ok(());
        }
        for p in &self.pair_list.pairs {
            let (i, j) = (p.i as usize, p.j as usize);
            let contact = 0.5 * (self.automata.diameter[i] + self.automata.diameter[j]);
            if p.kind != PairKind::Open && p.r < limit * contact {
                return Err(McaError::Unstable {
                    step: self.steps + 1,
                    automaton: i,
                    quantity: "pair distance (m)",
                    value: p.r,
                    cause: format!(
                        "automata {i} and {j} overlap: distance {:.3e} m is below {limit} of their \
                         contact distance {:.3e} m; likely a too large step or a load faster than \
                         the material can carry; {}",
                        p.r,
                        contact,
                        self.step_hint()
                    ),
                });
            }
        }
        Ok(())
    }

    pub(super) fn step_hint(&self) -> String {
        match &self.critical {
            Some(c) => format!(
                "time step {:.3e} s against the critical {:.3e} s ({})",
                self.dt, c.dt, c.mode
            ),
            None => format!("time step {:.3e} s", self.dt),
        }
    }

    pub(super) fn fastest(&self) -> (usize, f64) {
        let mut best = (0, 0.0);
        for (i, v) in self.automata.v.iter().enumerate() {
            let s = v.norm2().sqrt();
            if s.is_nan() || s > best.1 {
                best = (i, s);
            }
        }
        best
    }

    pub(super) fn diagnose_nonfinite(&self) -> McaError {
        let hint = self.step_hint();
        // Quantity by quantity in the order of the step, so the automaton named is where the
        // fault started (a NaN velocity spreads to the neighbours' forces within the step).
        let found = (0..self.automata.x.len())
            .find(|&i| !self.automata.x[i].is_finite())
            .map(|i| (i, "position (m)", self.automata.x[i][0]))
            .or_else(|| {
                (0..self.automata.x.len())
                    .find(|&i| !self.automata.v[i].is_finite())
                    .map(|i| (i, "velocity (m/s)", self.automata.v[i].norm2().sqrt()))
            })
            .or_else(|| {
                (0..self.automata.x.len())
                    .find(|&i| !self.automata.w[i].is_finite())
                    .map(|i| {
                        (
                            i,
                            "angular velocity (rad/s)",
                            self.automata.w[i].norm2().sqrt(),
                        )
                    })
            })
            .or_else(|| {
                (0..self.automata.x.len())
                    .find(|&i| !self.automata.f[i].is_finite())
                    .map(|i| (i, "force (N)", self.automata.f[i].norm2().sqrt()))
            });
        match found {
            Some((i, q, val)) => McaError::Unstable {
                step: self.steps,
                automaton: i,
                quantity: q,
                value: val,
                cause: format!("a non-finite value appeared; {hint}"),
            },
            None => McaError::Unstable {
                step: self.steps,
                automaton: 0,
                quantity: "kinetic energy (J)",
                value: f64::NAN,
                cause: hint,
            },
        }
    }

    /// `Σ |F|²/m + |T|²/J` over free automata (W/s... in J/s²).
    pub(super) fn force_norm2(&self) -> f64 {
        let mut s = 0.0;
        let asleep = self.sleep.as_ref().map(|s| &s.flags[..]);
        for i in 0..self.automata.x.len() {
            if self.automata.kind[i] == FREE && crate::sleep::awake(asleep, i) {
                s += self.automata.f[i].norm2() * self.automata.inv_mass[i]
                    + self.automata.torque[i].norm2() / self.automata.inertia[i];
            }
        }
        s
    }

    /// The energy checks of the guard after a step of kinetic energy `ke` (J): a non-finite
    /// state, or a runaway (kinetic energy above 100 times the work put in).
    pub(super) fn check_energy(&self, ke: f64) -> Result<()> {
        if !ke.is_finite() {
            return Err(self.diagnose_nonfinite());
        }
        let scale = self.ledger.external.abs();
        // Round-off kinetic energy at the very start (contacts touching at zero overlap) is not
        // a runaway: the check starts above the energy of every automaton moving at 1 nm/s.
        // (Summed only when the cheap tests fire: not a pass over the automata every step.)
        if !self.cell_deformed
            && scale > 0.0
            && ke > 1e2 * scale
            && ke > 0.5e-18 * self.automata.mass.iter().sum::<f64>()
        {
            let (i, v) = self.fastest();
            return Err(McaError::Unstable {
                step: self.steps,
                automaton: i,
                quantity: "speed (m/s)",
                value: v,
                cause: format!(
                    "runaway kinetic energy {ke:.3e} J against {scale:.3e} J of work put in; {}",
                    self.step_hint()
                ),
            });
        }
        Ok(())
    }
}
