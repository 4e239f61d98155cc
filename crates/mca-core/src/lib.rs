//! # mca-core
//!
//! The core of the movable cellular automaton (MCA) method: automata, bonded and unbonded pairs,
//! the many-body elastic interaction law, and velocity-Verlet time integration — one generic
//! implementation for 2D and 3D (see [`dim`]).
//!
//! Physics: Psakhie, Shilko, Smolin et al., *Frattura ed Integrità Strutturale* 24 (2013) 26–59;
//! Smolin et al., *Defence Technology* 14 (2018) 643–656. The project's `docs/theory.md` states
//! the formulation as implemented, with every choice.
//!
//! Units are SI throughout; tension is positive.
#![warn(missing_docs)]

pub mod checkpoint;
pub mod dim;
pub mod energy;
pub mod error;
pub mod exec;
pub mod laws;
pub mod material;
pub mod neighbor;
pub mod order;
pub mod output;
pub mod packing;
pub mod pair;
pub mod region;
pub mod scene;
pub mod simulation;
pub mod sleep;

pub use exec::lanes;
pub use laws::{finite_strain, plasticity};
pub use simulation::timestep;

pub use dim::{Dim, Linear, Sym3, D2, D3};
pub use energy::EnergyLedger;
pub use error::{McaError, Result};
pub use material::{BreakLaw, Fracture, LawCoefficients, Material, PlaneMode};
pub use order::Permutation;
pub use packing::{Lattice, Packing};
pub use pair::{Pair, PairKind};
pub use plasticity::{Hardening, Plasticity};
pub use region::Region;
pub use scene::{BodyId, GroupId, Interface, MaterialId, Scene, SceneBuilder};
pub use simulation::{
    BondEvent, BreakMode, EventKind, Exec, ExternalField, HeatSources, Kernel, Motion, Parallelism,
    Settings, Simulation, StageTimes, StepPlan, Stresses,
};
pub use sleep::Sleep;
pub use timestep::{lattice_critical_step, CriticalStep};

/// Everything a typical user needs, in one import.
pub mod prelude {
    pub use crate::dim::{Dim, Linear, Sym3, D2, D3};
    pub use crate::error::{McaError, Result};
    pub use crate::laws::plasticity::{Hardening, Plasticity};
    pub use crate::material::{BreakLaw, Fracture, Material, PlaneMode};
    pub use crate::packing::{Lattice, Packing};
    pub use crate::pair::{Pair, PairKind};
    pub use crate::region::Region;
    pub use crate::scene::{BodyId, GroupId, Interface, MaterialId, Scene, SceneBuilder};
    pub use crate::simulation::{
        BondEvent, BreakMode, EventKind, Motion, Parallelism, Settings, Simulation,
    };
    pub use crate::sleep::Sleep;
}
