use super::*;

impl<D: Dim> Simulation<D> {
    /// Renumber the automata along a Morton (Z-order) curve of their present positions, on
    /// cells one automaton size wide, so that automata close in space are close in memory
    /// (formulation-neutral: the state is the same, only its numbering and the order of the
    /// floating-point sums change). Returns the permutation applied, for the caller's own
    /// per-automaton arrays ([`Permutation::apply`]). Deterministic: it depends on the
    /// positions only. See [`Simulation::permute`] for what follows the automata.
    ///
    /// When it pays: the step reads both automata of every pair, and a scene whose numbering
    /// is scattered in space (assembled from points, or stirred for long) misses the cache on
    /// those reads; lattice packings are built in an order that is already local (docs/
    /// performance.md, *Spatial ordering*, measures both).
    pub fn reorder(&mut self) -> Result<Permutation> {
        let pts: Vec<[f64; 3]> = self.automata.x.iter().map(|p| D::to3(p)).collect();
        let cell = self.automata.diameter.iter().cloned().fold(0.0, f64::max);
        let perm = Permutation::morton(&pts, cell, D::N)?;
        self.permute(&perm)?;
        Ok(perm)
    }

    /// Renumber the automata by `p` (automaton `p.order()[k]` becomes automaton `k`). Every
    /// per-automaton array moves with its automaton, pairs are renumbered (a pair whose ends
    /// change their order is stored from the other end, with its history converted: see
    /// [`Pair::flipped`]) and sorted again, groups, prescribed motions, applied forces and the
    /// bond event record name the new indices, [`Simulation::scene_indices`] keeps the scene's
    /// numbering, and the contact candidates are searched again. Between two steps only; arrays
    /// the caller keeps per automaton must be reordered by the caller with the same `p`.
    pub fn permute(&mut self, p: &Permutation) -> Result<()> {
        let n = self.automata.x.len();
        if p.len() != n {
            return Err(McaError::Invalid(format!(
                "a permutation of {} automata applied to a simulation of {n}",
                p.len()
            )));
        }
        if p.is_identity() {
            return Ok(());
        }
        // Stresses left to be computed from the pairs: computed before the pairs move.
        self.settle_stresses();
        // Every field is named, so that a new one cannot be forgotten here.
        let Simulation {
            materials: _,
            coeffs: _,
            bodies: _,
            groups,
            periodic: _,
            plane: _,
            thickness: _,
            settings: _,
            automata,
            plastic,
            faces,
            heat,
            face_kin,
            fracture: _,
            events,
            broken: _,
            formed: _,
            pair_list:
                PairList {
                    pairs,
                    scratch,
                    face_d1,
                    motion,
                    adj_start: _,
                    adj: _,
                },
            grid: _,
            x_build,
            max_disp2: _,
            rebuilds: _,
            domain: _,
            motions,
            forces,
            time: _,
            steps: _,
            dt: _,
            critical: _,
            ledger: _,
            reaction_work: _,
            cell_deformed: _,
            times: _,
            ws: _,
            on_demand: _,
            sleep,
            pool: _,
            plan_override: _,
        } = self;
        automata.permute(p);
        p.gather(x_build);
        if let Some(ps) = plastic.as_mut() {
            ps.permute(p);
        }
        if let Some(h) = heat.as_mut() {
            h.permute(p);
        }
        if let Some(sl) = sleep.as_mut() {
            sl.permute(p);
        }
        for (_, members) in groups.iter_mut() {
            p.renumber(members)?;
        }
        for g in motions.iter_mut() {
            p.renumber(&mut g.members)?;
        }
        for (members, _) in forces.iter_mut() {
            p.renumber(members)?;
        }
        let rank = p.rank();
        for e in events.iter_mut() {
            let (i, j) = (rank[e.i as usize], rank[e.j as usize]);
            (e.i, e.j) = (i.min(j), i.max(j));
        }
        // Pairs: renumber, store each from its lower end, sort by (i, j) again. Per-pair arrays
        // aligned with the list follow; the ones rebuilt every step are emptied.
        let mut flipped = vec![false; pairs.len()];
        for (q, fl) in pairs.iter_mut().zip(flipped.iter_mut()) {
            let (i, j) = (rank[q.i as usize], rank[q.j as usize]);
            q.i = i;
            q.j = j;
            if i > j {
                *q = q.flipped();
                *fl = true;
            }
        }
        for (m, &fl) in motion.iter_mut().zip(&flipped) {
            if fl {
                m.dut = -m.dut;
            }
        }
        if let Some(fs) = faces.as_mut() {
            for (q, &fl) in fs.pairs.iter_mut().zip(&flipped) {
                if fl {
                    q.d_ref = -q.d_ref;
                    q.b_prev = -q.b_prev;
                }
            }
        }
        let mut by_key: Vec<u32> = (0..pairs.len() as u32).collect();
        by_key.sort_unstable_by_key(|&k| {
            let q = &pairs[k as usize];
            ((q.i as u64) << 32) | q.j as u64
        });
        let pair_order = Permutation::from_order(by_key)?;
        pair_order.gather(pairs);
        pair_order.gather(scratch);
        pair_order.gather(motion);
        if let Some(fs) = faces.as_mut() {
            pair_order.gather(&mut fs.pairs);
            p.gather(&mut fs.a_inv);
            p.gather(&mut fs.f_prev);
            p.gather(&mut fs.f_now);
            p.gather(&mut fs.deps);
            p.gather(&mut fs.omega0);
        }
        face_kin.clear();
        face_d1.clear();
        // The adjacency (which the search reads the bonded partners from) and the grid name
        // automata: rebuild both.
        self.rebuild_adjacency();
        self.rebuild_contacts();
        Ok(())
    }

    /// Index of each automaton in the scene it was built from: the identity until
    /// [`Simulation::reorder`] or [`Simulation::permute`] renumbers the automata.
    pub fn scene_indices(&self) -> &[u32] {
        &self.automata.scene_index
    }
}
