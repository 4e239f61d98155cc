use super::*;

impl<D: Dim> Simulation<D> {
    /// The kind recorded in this simulation's checkpoints (`Simulation<D2>` or `Simulation<D3>`).
    pub fn checkpoint_kind() -> String {
        format!("Simulation<D{}>", D::N)
    }

    /// A complete checkpoint of the simulation (see [`crate::checkpoint`] for the format):
    /// restoring it with [`Simulation::restore`] and stepping gives bitwise the state of the
    /// run that never stopped. Write it with [`crate::checkpoint::write_atomic`].
    ///
    /// A temperature factor set by [`Simulation::set_temperature_factor`] is a function and is
    /// not stored: restore such a simulation with [`Simulation::decode`] and the factor (the
    /// thermal model's own checkpoint does this for its softening laws).
    pub fn checkpoint(&self) -> Vec<u8> {
        let mut w = crate::checkpoint::Writer::new();
        self.encode(&mut w);
        w.finish(&Self::checkpoint_kind())
    }

    /// Restore a simulation from [`Simulation::checkpoint`]'s bytes. Refuses a file of another
    /// format version, another dimension, a damaged file, and one whose materials had a
    /// temperature factor (use [`Simulation::decode`]).
    pub fn restore(bytes: &[u8]) -> Result<Self> {
        let mut r = crate::checkpoint::Reader::open(bytes, &Self::checkpoint_kind(), "<memory>")?;
        let sim = Self::decode(&mut r, &[])?;
        r.finish()?;
        Ok(sim)
    }

    /// Append the whole state to a checkpoint payload (for composite checkpoints: a weld writes
    /// its simulation, heat model and tool into one file).
    pub fn encode(&self, w: &mut crate::checkpoint::Writer) {
        monomorphic::encode_simulation::<D>(self, w, false)
    }

    /// The state as [`Simulation::encode`] writes it, with the thread count left out: equal for
    /// runs that differ only in their parallelism (results do not depend on it).
    pub fn encode_canonical(&self, w: &mut crate::checkpoint::Writer) {
        monomorphic::encode_simulation::<D>(self, w, true)
    }

    /// FNV-1a of [`Simulation::encode_canonical`]: two runs with the same fingerprint are in
    /// bitwise the same state.
    pub fn fingerprint(&self) -> u64 {
        let mut w = crate::checkpoint::Writer::new();
        self.encode_canonical(&mut w);
        crate::checkpoint::fnv1a(w.as_bytes())
    }

    pub(super) fn encode_with(&self, w: &mut crate::checkpoint::Writer, canonical: bool) {
        use crate::checkpoint::Codec;
        let Simulation {
            materials,
            coeffs,
            bodies,
            groups,
            periodic,
            plane,
            thickness,
            settings,
            automata,
            plastic,
            faces,
            heat,
            face_kin,
            fracture,
            events,
            broken,
            formed,
            pair_list,
            grid,
            x_build,
            max_disp2,
            rebuilds,
            domain,
            motions,
            forces,
            time,
            steps,
            dt,
            critical,
            ledger,
            reaction_work,
            cell_deformed,
            times: _,
            ws: _,
            on_demand,
            sleep,
            pool: _,
            plan_override: _,
        } = self;
        (D::N as u8).put(w);
        materials.put(w);
        let factors: Vec<bool> = materials
            .iter()
            .map(|m| {
                m.plasticity
                    .as_ref()
                    .is_some_and(|p| p.temperature_factor.is_some())
            })
            .collect();
        factors.put(w);
        coeffs.put(w);
        bodies.put(w);
        groups.put(w);
        periodic.put(w);
        plane.put(w);
        thickness.put(w);
        if canonical {
            Settings {
                parallelism: Parallelism::Sequential,
                ..settings.clone()
            }
            .put(w);
        } else {
            settings.put(w);
        }
        // (The stresses computed from the pairs if the step left them to be read on demand.)
        let lazy = on_demand.stale.then(|| self.stresses().to_vec());
        automata.encode(w, lazy.as_ref());
        plastic.put(w);
        faces.put(w);
        heat.put(w);
        face_kin.put(w);
        fracture.put(w);
        events.put(w);
        broken.put(w);
        formed.put(w);
        pair_list.encode(w);
        grid.put(w);
        x_build.put(w);
        max_disp2.put(w);
        rebuilds.put(w);
        domain.put(w);
        motions.put(w);
        forces.put(w);
        time.put(w);
        steps.put(w);
        dt.put(w);
        critical.put(w);
        ledger.put(w);
        reaction_work.put(w);
        cell_deformed.put(w);
        sleep.put(w);
        // Wall-clock stage times are not state: equal states give equal checkpoint bytes.
    }

    /// Read a simulation written by [`Simulation::encode`]. `factors` gives back the temperature
    /// factors `(material, factor)` of the materials that had one; a missing or unexpected one
    /// is refused. The thread pool is started from the stored parallelism (change it with
    /// [`Simulation::set_parallelism`]: results do not depend on it).
    pub fn decode(
        r: &mut crate::checkpoint::Reader<'_>,
        factors: &[(usize, crate::laws::plasticity::TemperatureFactor)],
    ) -> Result<Self> {
        monomorphic::decode_simulation::<D>(r, factors)
    }

    pub(super) fn decode_impl(
        r: &mut crate::checkpoint::Reader<'_>,
        factors: &[(usize, crate::laws::plasticity::TemperatureFactor)],
    ) -> Result<Self> {
        use crate::checkpoint::Codec;
        let dim = u8::get(r)?;
        if dim as usize != D::N {
            return Err(r.bad(&format!("holds a {dim}D simulation, restored as {}D", D::N)));
        }
        let mut materials: Vec<Material> = Codec::get(r)?;
        let had: Vec<bool> = Codec::get(r)?;
        if had.len() != materials.len() {
            return Err(r.bad("temperature-factor flags do not match the materials"));
        }
        for (k, m) in materials.iter_mut().enumerate() {
            let given = factors.iter().rev().find(|(i, _)| *i == k);
            match (had[k], given) {
                (true, Some((_, f))) => {
                    if let Some(p) = m.plasticity.as_mut() {
                        p.temperature_factor = Some(f.clone());
                    }
                }
                (true, None) => {
                    return Err(r.bad(&format!(
                        "material {k} ('{}') had a temperature factor (a function, not stored): \
                         restore through the thermal model's checkpoint, or pass the factor to \
                         Simulation::decode",
                        m.name
                    )))
                }
                (false, Some(_)) => {
                    return Err(r.bad(&format!(
                        "a temperature factor was given for material {k} ('{}'), which had none",
                        m.name
                    )))
                }
                (false, None) => {}
            }
        }
        let mut sim = Simulation {
            materials,
            coeffs: Codec::get(r)?,
            bodies: Codec::get(r)?,
            groups: Codec::get(r)?,
            periodic: Codec::get(r)?,
            plane: Codec::get(r)?,
            thickness: Codec::get(r)?,
            settings: Codec::get(r)?,
            automata: Automata::decode(r)?,
            plastic: Codec::get(r)?,
            faces: Codec::get(r)?,
            heat: Codec::get(r)?,
            face_kin: Codec::get(r)?,
            fracture: Codec::get(r)?,
            events: Codec::get(r)?,
            broken: Codec::get(r)?,
            formed: Codec::get(r)?,
            pair_list: PairList::decode(r)?,
            grid: Codec::get(r)?,
            x_build: Codec::get(r)?,
            max_disp2: Codec::get(r)?,
            rebuilds: Codec::get(r)?,
            domain: Codec::get(r)?,
            motions: Codec::get(r)?,
            forces: Codec::get(r)?,
            time: Codec::get(r)?,
            steps: Codec::get(r)?,
            dt: Codec::get(r)?,
            critical: Codec::get(r)?,
            ledger: Codec::get(r)?,
            reaction_work: Codec::get(r)?,
            cell_deformed: Codec::get(r)?,
            times: StageTimes::default(),
            ws: Workspace::default(),
            on_demand: StressOnDemand::default(),
            sleep: Codec::get(r)?,
            pool: None,
            plan_override: None,
        }
        .checked(r)?;
        pair_blocks(
            &sim.pair_list.pairs,
            sim.automata.x.len(),
            &mut sim.ws.block_end,
        );
        sim.set_parallelism(sim.settings.parallelism)?;
        Ok(sim)
    }

    /// Cross-check the lengths of a decoded state, so a damaged file can never index out of
    /// bounds later.
    pub(super) fn checked(self, r: &crate::checkpoint::Reader<'_>) -> Result<Self> {
        let n = self.automata.x.len();
        let per_automaton = [
            self.automata.x_ref.len(),
            self.automata.v.len(),
            self.automata.f.len(),
            self.automata.rot.len(),
            self.automata.w.len(),
            self.automata.torque.len(),
            self.automata.inv_mass.len(),
            self.automata.mass.len(),
            self.automata.inertia.len(),
            self.automata.volume.len(),
            self.automata.diameter.len(),
            self.automata.face_area.len(),
            self.automata.packing.len(),
            self.automata.material.len(),
            self.automata.body.len(),
            self.automata.scene_index.len(),
            self.automata.stress.len(),
            self.automata.dsm.len(),
            self.automata.kind.len(),
            self.x_build.len(),
        ];
        let np = self.pair_list.pairs.len();
        let bad_pair = self
            .pair_list
            .pairs
            .iter()
            .any(|p| p.i as usize >= n || p.j as usize >= n);
        let bad_material = self
            .automata
            .material
            .iter()
            .any(|&m| m as usize >= self.materials.len());
        if per_automaton.iter().any(|&l| l != n)
            || bad_pair
            || bad_material
            || self.coeffs.len() != self.materials.len()
            || self.pair_list.scratch.len() != np
            || !(self.pair_list.motion.is_empty() || self.pair_list.motion.len() == np)
            || self.pair_list.adj_start.len() != n + 1
            || self
                .sleep
                .as_ref()
                .is_some_and(|s| s.flags.len() != n || s.quiet.len() != n)
            || self.sleep.is_some() != self.settings.sleep.is_some()
        {
            return Err(r.bad(
                "inconsistent lengths (automata, pairs, materials): a damaged or foreign file",
            ));
        }
        Ok(self)
    }
}
