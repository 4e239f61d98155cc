use super::*;

/// Settings of a simulation. `Default` gives the recommended values.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Time step (s); `None` uses `step_fraction` × the critical step.
    pub dt: Option<f64>,
    /// Fraction of the critical step used when `dt` is `None` (dimensionless, 0 < fraction ≤ 1,
    /// default 0.5). Recommended: the default. Up to 0.9 the wave error is set by space and an
    /// elastic bar does not see the step, but a plastic curve loaded at a fixed number of
    /// relaxation steps moves with it; the margin below the limit is for spins and contacts
    /// (docs/accuracy.md, study *Time step*; docs/validation.md, N1).
    pub step_fraction: f64,
    /// Verlet skin as a fraction of the largest automaton diameter (dimensionless, > 0, default
    /// 0.2). Recommended: the default. The contact search is exact at any skin: the skin sets
    /// only the search's cost and the order in which new pairs enter the list, hence the rounding
    /// (docs/accuracy.md, study *Neighbour search — the Verlet skin*).
    pub skin: f64,
    /// Friction coefficient μ of unbonded contacts (dimensionless, ≥ 0, default 0.3).
    pub friction: f64,
    /// Bonded pairs resist relative rotation (default true).
    pub rotational_resistance: bool,
    /// Pair viscous damping, fraction α of critical (dimensionless, 0 ≤ α < 1, default 0;
    /// physical dissipation, booked as damping in the ledger).
    pub pair_damping: f64,
    /// Local numerical damping coefficient a (Cundall; dimensionless, 0 ≤ a < 1, default 0). For
    /// relaxation stages only: it is not physical and its work is booked as numerical.
    pub local_damping: f64,
    /// Parallelism of the step.
    pub parallelism: Parallelism,
    /// In scenes with plasticity, let volumes and the faces of bonds follow the deformation
    /// (Nanson, [`crate::finite_strain`]; docs/theory.md §6). Default false. Use it for plastic
    /// curves to large strain: with fixed faces the homogenization drifts with the strain, with
    /// this it follows the target curve and the ledger stays closed (docs/validation.md, P1 and
    /// P3). Without [`Settings::surface_correction`] bars then break first at their edges
    /// (docs/validation.md, P1, *Fracture near σ_t*). Its pair law runs sequentially; elastic
    /// scenes never pay for it.
    pub finite_strain: bool,
    /// Correct the homogenized stress of automata that miss faces (free surfaces, fracture
    /// edges): `σ_i = sym(A_i⁻¹ Σ q S b⊗t)` with the fabric `A_i = Σ q S b⊗m` of the faces it
    /// has, instead of `(1/Ω_i) Σ q S b⊗t` (the two agree where `A_i = Ω_i I`, the interior).
    /// Exact for a homogeneous stress seen through any set of faces that spans the space; an
    /// automaton whose faces do not (det A below 5 % of the isotropic fabric of the same trace)
    /// keeps the uncorrected estimate. Without it a surface automaton reads only part of the
    /// stress it carries, so it yields late and its bonds break early (docs/theory.md §3;
    /// docs/validation.md, E2 and P1, *Fracture near σ_t*). Use it where surfaces yield or break.
    /// Default false; costs one more pass over the pairs after each stress gather.
    pub surface_correction: bool,
    /// Mass scaling factor s (dimensionless, finite, ≥ 1, default 1): every automaton's mass and
    /// rotational inertia are multiplied by s, so the critical step grows by √s. The standard
    /// shortcut of explicit quasi-static codes; the kinetic to internal energy ratio is the
    /// indicator of what it costs. Heat capacities stay those of the true mass. Recommended:
    /// ×100 for quasi-static loading and quick welding runs, not ×1000, none for vibration
    /// studies (the wave speed falls as √s). Loaded in a fixed number of steps (a quasi-static
    /// tension), mass scaling changes the physical time only; what it costs shows where a speed
    /// is fixed in m/s (welding). docs/accuracy.md, studies *Resolution and mass scaling — D16
    /// tension* and *Mass scaling — the 2D welding scene*, and *Recommended defaults*.
    pub mass_scaling: f64,
    /// Accept a user step above the critical one (stability studies only; default false, when
    /// such a step is refused with [`McaError::StepTooLarge`]). The computed critical step is
    /// where velocity Verlet loses stability on the lattice (docs/accuracy.md, study *Time
    /// step*; docs/validation.md, N2).
    pub allow_supercritical: bool,
    /// The stability guard stops the run when two automata come closer than this fraction of
    /// their contact distance (dimensionless, 0 ≤ limit < 1, default 0.3: a 70 % compression no
    /// material allows; 0 switches the check off). Coarse welding scenes squeeze pairs under the
    /// pin to about half their contact distance, so keep the limit below 0.5 there
    /// (docs/reliability.md, *The stability guard* and *Hard cases*).
    pub overlap_limit: f64,
    /// Sleeping regions (default `None`): automata at rest stop being integrated and the pairs
    /// between two of them stop being computed until something reaches them
    /// ([`crate::sleep`]). Not available with `finite_strain`. Recommended: off unless a large
    /// part of the scene is at rest. It pays there, with an error first order in the speed
    /// threshold; it does not in the welding scenes, whose plates ring everywhere at tenths of
    /// a m/s (docs/accuracy.md, studies *Sleeping regions* and *Recommended defaults*).
    pub sleep: Option<Sleep>,
    /// Search for new contact partners only around *exposed* automata (default false: every
    /// automaton): those with fewer intact bonds than their lattice's coordination — free
    /// surfaces, body interfaces, broken bonds. A fully bonded automaton is enclosed by its
    /// bonded shell; a partner it does not already have would have to come from beyond it (the
    /// second neighbours, √2 d away in fcc and simple cubic, √3 d in hexagonal packings, against
    /// a contact reach of d plus the skin), which takes a 15–30 % distortion of the shell
    /// without one bond breaking. Scenes that deform that much with fracture off should keep the
    /// default (docs/theory.md §1). In the welding scenes the candidates found are the same as
    /// the full search's (test `fsw_weld::d2_exposed_search_finds_the_same_contacts`); what it
    /// saves is in docs/performance.md, *The welding scenes by stage*.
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
