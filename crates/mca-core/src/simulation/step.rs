use super::*;

impl<D: Dim> Simulation<D> {
    // ----- the step ----------------------------------------------------------------------

    /// Advance one time step.
    pub fn step(&mut self) -> Result<()> {
        self.step_inner(None)
    }

    /// One step with an external force field (a rigid tool, say): after the drift, `field`
    /// receives the time at the end of the step (s), the new positions (m), the half-step
    /// velocities (m/s) and a zeroed force per automaton (N) to fill. Its forces act like applied
    /// forces (their work is external work in the ledger) until the next call.
    pub fn step_with(&mut self, field: &mut ExternalField<'_, D>) -> Result<()> {
        if self.automata.f_field.is_empty() {
            self.automata.f_field = vec![D::zero(); self.automata.x.len()];
        }
        self.step_inner(Some(field))
    }

    pub(super) fn step_inner(&mut self, field: Option<&mut ExternalField<'_, D>>) -> Result<()> {
        // With a pool, each half of the step runs inside it (one hand-over to the pool per
        // half instead of one per stage; the stages' own `install` then runs in place). The
        // external field, the caller's closure, runs between them on the caller's thread.
        let pool = self.pool.clone();
        match &pool {
            Some(p) => p.install(|| monomorphic::step_motion::<D>(self))?,
            None => monomorphic::step_motion::<D>(self)?,
        }
        if let Some(f) = field {
            let dt = self.dt;
            self.automata.f_field.fill(D::zero());
            f(
                self.time + dt,
                &self.automata.x,
                &self.automata.v,
                &mut self.automata.f_field,
            );
            if let Some(i) = self.automata.f_field.iter().position(|f| !f.is_finite()) {
                return Err(McaError::Unstable {
                    step: self.steps + 1,
                    automaton: i,
                    quantity: "external field force (N)",
                    value: self.automata.f_field[i].norm2().sqrt(),
                    cause: "the external field (tool) returned a non-finite force".into(),
                });
            }
        }
        match &pool {
            Some(p) => p.install(|| monomorphic::step_forces::<D>(self)),
            None => monomorphic::step_forces::<D>(self),
        }
    }

    /// The first half of a step: half kick, drift, the contact search when due.
    pub(super) fn step_motion(&mut self) -> Result<()> {
        let dt = self.dt;
        let t0 = Instant::now();
        let (_, _, free_d2) = self.kick::<false, true>(0.5 * dt, dt);
        self.drift_groups(dt, free_d2);
        self.times.integrate += t0.elapsed().as_secs_f64();
        let skin = self.skin_length();
        if self.max_disp2 > 0.25 * skin * skin {
            self.rebuild_contacts();
            self.check_domain()?;
            self.check_overlaps()?;
        } else if self.steps % 64 == 63 {
            self.check_overlaps()?;
        }
        Ok(())
    }

    /// The second half of a step: forces, the second half kick, sleeping, the ledger, the checks.
    pub(super) fn step_forces(&mut self) -> Result<()> {
        let dt = self.dt;
        self.compute_forces(dt); // steps 4–6: `forces.rs`
        let t1 = Instant::now();
        self.finish_motions(); // the reaction work of prescribed groups: `integrate.rs`
        let (ke, f2, _) = self.kick::<true, false>(0.5 * dt, dt); // `integrate.rs`
        let ke = ke + self.sleep_stage(); // sleeping regions: `sleeping.rs`
        self.close_ledger(ke, f2); // and the clock
        self.times.integrate += t1.elapsed().as_secs_f64();
        self.check_energy(ke) // the stability guard: `guard.rs`
    }

    /// The sleep pass, timed apart from the integration; returns the kinetic energy it adds (J).
    fn sleep_stage(&mut self) -> f64 {
        let ts = Instant::now();
        let ke = self.sleep_update();
        let t_sleep = ts.elapsed().as_secs_f64();
        self.times.sleep += t_sleep;
        self.times.integrate -= t_sleep;
        ke
    }

    /// The step's kinetic energy `ke` (J) and Verlet term from `f2 = Σ |F|²/m + |T|²/J` (W/s)
    /// into the ledger; the clock advances.
    fn close_ledger(&mut self, ke: f64, f2: f64) {
        let dt = self.dt;
        // Σ |F|²/m + |T|²/J over the free automata awake: summed by the kick, unless the sleep
        // pass has just changed who is awake.
        let f2 = if self.sleep.is_some() {
            self.force_norm2()
        } else {
            f2
        };
        self.ledger.verlet = -0.125 * dt * dt * f2;
        self.time += dt;
        self.steps += 1;
        self.ledger.kinetic = ke;
    }

    /// Advance `n` steps.
    pub fn run_steps(&mut self, n: u64) -> Result<()> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// Steps 4–6 of the pipeline: pair geometry, mean-stress predictor, pair law, gather.
    pub(super) fn compute_forces(&mut self, dt: f64) {
        monomorphic::compute_forces::<D>(self, dt)
    }
}
