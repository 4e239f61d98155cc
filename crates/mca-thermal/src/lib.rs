//! # mca-thermal
//!
//! Heat for movable cellular automata (docs/theory.md §8): temperature per automaton, heat from the
//! mechanical energy the core dissipates (plastic work, contact friction, damping), conduction
//! through bonded and contact pairs (explicit with automatic super-/sub-cycling against the
//! mechanical step, or implicit backward Euler with a sparse Cholesky factorization kept while
//! the pair graph does not change), boundaries (fixed temperature, convection, adiabatic by
//! default), a heat ledger, and thermal softening fed back into the yield stress.
//!
//! A scene without heat never builds a [`Heat`] and pays nothing.
//!
//! ```
//! use mca_core::prelude::*;
//! use mca_thermal::{Heat, HeatSettings, ThermalMaterial};
//!
//! # fn main() -> mca_core::Result<()> {
//! let mut b = SceneBuilder::<D3>::new();
//! let m = b.material(Material::duralumin_d16());
//! let lattice = Lattice::new(Packing::SimpleCubic, 1e-4)?;
//! b.body("bar", &Region::cuboid([0.0; 3], [2e-3, 4e-4, 4e-4]), &lattice, m)?;
//! let hot = b.group("hot", &Region::cuboid([-1e-5; 3], [5e-5, 1e-3, 1e-3]));
//! let mut sim = Simulation::new(b.build()?, Settings::default())?;
//! let mut heat = Heat::new(&mut sim, &[ThermalMaterial::d16()], HeatSettings::default())?;
//! heat.fix_temperature(&sim, hot, 400.0)?;
//! heat.advance(&sim, 1e-3)?; // 1 ms of conduction
//! assert!(heat.temperatures().iter().all(|t| (293.15..=400.0).contains(t)));
//! # Ok(())
//! # }
//! ```
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod conduction;
pub mod dem;
mod heat;
mod material;

pub use conduction::ConductanceModel;
pub use dem::{AdhesionSurface, CohesionClass, DemLaw, DemMaterial, DemSystem, DemTool, Surface};
pub use heat::{Heat, HeatLedger, HeatSettings, Solver};
pub use material::{Softening, ThermalMaterial};
