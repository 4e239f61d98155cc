//! The energy ledger (J). Every term is accumulated independently, so the balance
//! `external = kinetic + stored + damping + friction + numerical` is a real check of the
//! integrator and of the law, not an identity.

/// Energy accounts of a simulation (all in J).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyLedger {
    /// Kinetic energy, translational and rotational, now.
    pub kinetic: f64,
    /// Elastic energy stored in the pairs: the accumulated work of the pair forces on the pair
    /// displacements (trapezoidal rule, with the forces the automata felt: a radial return or a
    /// break at the end of a step is taken out of the step's trapezoid), less what friction,
    /// damping and plastic flow dissipated. A bond that breaks keeps here the elastic energy it
    /// held at the break: it is released (fracture does not give it back to the motion), so
    /// after fragmentation `stored` is the elastic energy of the intact pairs plus the energy
    /// the broken bonds took with them.
    pub stored: f64,
    /// Work done on the system from outside: applied forces, prescribed motions (grips), and the
    /// initial kinetic energy given by the user. The deformation of a periodic cell by
    /// [`crate::Simulation::deform_periodic`] is not counted.
    pub external: f64,
    /// Dissipated by pair viscous damping (physical: heat).
    pub damping: f64,
    /// Dissipated by friction slip at unbonded contacts (heat).
    pub friction: f64,
    /// Dissipated by plastic flow, `Σ Ω ∫ σ_Y dε_p` (heat with β = 1).
    pub plastic: f64,
    /// Removed by local numerical damping (not heat; relaxation stages only).
    pub numerical: f64,
    /// The velocity-Verlet term `−Σ Δt² (|F|²/m + |T|²/J)/8` (J), which turns the kinetic energy
    /// into the leapfrog form `½ m v_{n−½}·v_{n+½}`: the kinetic energy that the trapezoidal work
    /// of the forces changes exactly. It is O(Δt²) and bounded; without it the balance carries a
    /// bounded oscillation of that size.
    pub verlet: f64,
}

impl EnergyLedger {
    /// `external − (kinetic + stored + damping + friction + numerical)` (J): zero for a closed
    /// ledger.
    pub fn imbalance(&self) -> f64 {
        self.external
            - (self.kinetic
                + self.verlet
                + self.stored
                + self.plastic
                + self.damping
                + self.friction
                + self.numerical)
    }
    /// Imbalance relative to the largest account (dimensionless).
    pub fn relative_imbalance(&self) -> f64 {
        let scale = [
            self.external.abs(),
            self.kinetic,
            self.stored.abs(),
            self.plastic,
            self.damping,
            self.friction,
            self.numerical,
        ]
        .into_iter()
        .fold(0.0, f64::max);
        if scale > 0.0 {
            self.imbalance().abs() / scale
        } else {
            0.0
        }
    }
}

crate::codec_struct!([] EnergyLedger { kinetic, stored, external, damping, friction, plastic, numerical, verlet });
