use super::*;

/// Settings of a simulation. `Default` gives the recommended values.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Time step (s); `None` uses `step_fraction` × the critical step.
    pub dt: Option<f64>,
    /// Fraction of the critical step used when `dt` is `None` (default 0.5; validation N1 shows
    /// 0.9 is stable, the wave study 1.0 over 20 000 steps, 1.02 blows up). Recommended: the
    /// default — the wave error is set by space up to 0.9 and the E2 bar does not see the step,
    /// while a plastic curve at a fixed number of relaxation steps moves with it (P1: 2e-3 at
    /// 0.5, 7e-3 at 0.9; docs/accuracy.md, study *Time step*); the margin is for spins and
    /// contacts.
    pub step_fraction: f64,
    /// Verlet skin as a fraction of the largest automaton diameter (default 0.2). Recommended: the
    /// default. The contact search is exact at any skin, which sets only the cost — in the 2D
    /// welding scene the search takes 5.9 % of the step at 0.05, 0.9 % at 0.2, 0.5 % at 0.8 —
    /// and the order of new pairs, hence the rounding (docs/accuracy.md, study *Neighbour
    /// search — the Verlet skin*).
    pub skin: f64,
    /// Friction coefficient μ of unbonded contacts (default 0.3).
    pub friction: f64,
    /// Bonded pairs resist relative rotation (default true).
    pub rotational_resistance: bool,
    /// Pair viscous damping, fraction α of critical (default 0, physical dissipation).
    pub pair_damping: f64,
    /// Local numerical damping coefficient (Cundall), 0 ≤ a < 1 (default 0; relaxation stages only).
    pub local_damping: f64,
    /// Parallelism of the step.
    pub parallelism: Parallelism,
    /// In scenes with plasticity, let volumes and the faces of bonds follow the deformation
    /// (Nanson, [`crate::finite_strain`]). Default false for now: it brings the D16 curve within
    /// 3 % to 10 % true strain (validation P1, against +10 % with fixed faces) and its ledger
    /// closes (1.6e-6 of the work in P3), but bars break first at their edges (3D D16 bar at
    /// −17 % of σ_t) and its pair law runs sequentially. Elastic scenes never pay for it.
    pub finite_strain: bool,
    /// Correct the homogenized stress of automata that miss faces (free surfaces, fracture
    /// edges): `σ_i = sym(A_i⁻¹ Σ q S b⊗t)` with the fabric `A_i = Σ q S b⊗m` of the faces it
    /// has, instead of `(1/Ω_i) Σ q S b⊗t` (the two agree where `A_i = Ω_i I`, the interior).
    /// Exact for a homogeneous stress seen through any set of faces that spans the space; an
    /// automaton whose faces do not (det A below 5 % of the isotropic fabric of the same trace)
    /// keeps the uncorrected estimate. Without it a surface automaton reads 71–83 % of the
    /// stress it carries, so it yields late and its bonds break early (docs/theory.md §3).
    /// Default false; costs one more pass over the pairs after each stress gather.
    pub surface_correction: bool,
    /// Mass scaling factor s ≥ 1 (default 1): every automaton's mass and rotational inertia are
    /// multiplied by s, so the critical step grows by √s. The standard shortcut of explicit
    /// quasi-static codes; its cost in accuracy is measured, never assumed (the kinetic to
    /// internal energy ratio is the indicator). Heat capacities stay those of the true mass.
    /// Recommended: ×100 for quasi-static loading and quick welding runs (the D16 curve moves by
    /// 1e-4, weld metrics stay within their scatter, peak temperatures rise about 9 %), not
    /// ×1000, none for vibration studies (docs/accuracy.md, study *Mass scaling*). Loaded in a
    /// fixed number of steps (the quasi-static tension), mass scaling changes the physical time
    /// only: s = 4 reproduces s = 1 bit for bit (study *Resolution and mass scaling*); what it
    /// costs shows where a speed is fixed in m/s (welding).
    pub mass_scaling: f64,
    /// Accept a user step above the critical one (stability studies only; default false, when
    /// such a step is refused with [`McaError::StepTooLarge`]). The computed critical step is
    /// the scheme's limit to within 2 %: the E4 wave runs stable at 1.00 of it over 20 000 steps
    /// and blows up at 1.02 within 71 (docs/accuracy.md, study *Time step*).
    pub allow_supercritical: bool,
    /// The stability guard stops the run when two automata come closer than this fraction of
    /// their contact distance (default 0.3, a 70 % compression no material allows; coarse
    /// welding scenes squeeze pairs under the pin to 0.5; 0 switches the check off).
    pub overlap_limit: f64,
    /// Sleeping regions (default `None`): automata at rest stop being integrated and the pairs
    /// between two of them stop being computed until something reaches them
    /// ([`crate::sleep`]). Not available with `finite_strain`. Recommended: off unless a large
    /// part of the scene is at rest — it pays there (a pulse through a bar at rest runs 1.7–1.8×
    /// faster, its error first order in the threshold), not in the quick welds, whose plates ring
    /// everywhere at tenths of a m/s (docs/accuracy.md, studies *Sleeping regions*).
    pub sleep: Option<Sleep>,
    /// Search for new contact partners only around *exposed* automata (default false: every
    /// automaton): those with fewer intact bonds than their lattice's coordination — free
    /// surfaces, body interfaces, broken bonds. A fully bonded automaton is enclosed by its
    /// bonded shell; a partner it does not already have would have to come from beyond it (the
    /// second neighbours, √2 d away in fcc and simple cubic, √3 d in hexagonal packings, against
    /// a contact reach of d plus the skin), which takes a 15–30 % distortion of the shell
    /// without one bond breaking. Scenes that deform that much with fracture off should keep the
    /// default. In the welding scenes the candidates found are the same as the full search's
    /// (test `fsw_weld::d2_exposed_search_finds_the_same_contacts`; docs/performance.md,
    /// *The welding scenes by stage*).
    pub search_exposed_only: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            dt: None,
            step_fraction: 0.5,
            skin: 0.2,
            friction: 0.3,
            rotational_resistance: true,
            pair_damping: 0.0,
            local_damping: 0.0,
            parallelism: Parallelism::Sequential,
            allow_supercritical: false,
            finite_strain: false,
            surface_correction: false,
            mass_scaling: 1.0,
            overlap_limit: 0.3,
            sleep: None,
            search_exposed_only: false,
        }
    }
}

impl Settings {
    pub(super) fn validate(&self) -> Result<()> {
        if let Some(dt) = self.dt {
            positive("time step Δt (s)", dt)?;
        }
        if !(self.step_fraction > 0.0 && self.step_fraction <= 1.0) {
            return Err(McaError::OutOfRange {
                name: "step fraction",
                value: self.step_fraction,
                allowed: "0 < fraction ≤ 1",
            });
        }
        positive("Verlet skin (fraction of d)", self.skin)?;
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return Err(McaError::OutOfRange {
                name: "friction coefficient μ",
                value: self.friction,
                allowed: "finite and ≥ 0",
            });
        }
        if !(self.pair_damping >= 0.0 && self.pair_damping < 1.0) {
            return Err(McaError::OutOfRange {
                name: "pair damping α",
                value: self.pair_damping,
                allowed: "0 ≤ α < 1",
            });
        }
        if !(self.mass_scaling.is_finite() && self.mass_scaling >= 1.0) {
            return Err(McaError::OutOfRange {
                name: "mass scaling factor",
                value: self.mass_scaling,
                allowed: "finite and ≥ 1",
            });
        }
        if !(self.overlap_limit >= 0.0 && self.overlap_limit < 1.0) {
            return Err(McaError::OutOfRange {
                name: "overlap limit (fraction of the contact distance)",
                value: self.overlap_limit,
                allowed: "0 ≤ limit < 1",
            });
        }
        if !(self.local_damping >= 0.0 && self.local_damping < 1.0) {
            return Err(McaError::OutOfRange {
                name: "local damping",
                value: self.local_damping,
                allowed: "0 ≤ a < 1",
            });
        }
        if let Some(s) = &self.sleep {
            s.validate()?;
            if self.finite_strain {
                return Err(McaError::Invalid(
                    "sleeping regions are not available with finite strain (faces that follow \
                     the deformation are computed for every pair)"
                        .into(),
                ));
            }
        }
        if let Parallelism::Threads(0) = self.parallelism {
            return Err(McaError::OutOfRange {
                name: "thread count",
                value: 0.0,
                allowed: "≥ 1",
            });
        }
        Ok(())
    }
}

// ----- checkpoints ---------------------------------------------------------------------------

crate::codec_struct!([] Settings {
    dt, step_fraction, skin, friction, rotational_resistance, pair_damping, local_damping,
    parallelism, finite_strain, surface_correction, mass_scaling, allow_supercritical,
    overlap_limit, sleep, search_exposed_only,
});
