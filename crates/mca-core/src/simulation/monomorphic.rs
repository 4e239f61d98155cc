//! The solver's heavy entry points as non-generic functions, one per dimension, compiled once
//! here: a generic function is compiled in every crate that calls it, and the solver is large
//! (each example, test and downstream binary used to compile its own copy of the step, most of
//! its build time). The generic methods of [`Simulation`] call the function of their dimension
//! through [`Dim::select`]; a new heavy entry point of the solver belongs here too.

use super::{Result, Settings, Simulation, Sym3};
use crate::checkpoint::{Reader, Writer};
use crate::dim::{Dim, PerDim, D2, D3};
use crate::laws::plasticity::TemperatureFactor;
use crate::Scene;

/// One entry point: its function type for each dimension ([`PerDim`]), the generic caller,
/// and the two non-generic bodies.
macro_rules! entry_point {
    ($family:ident, $name:ident, fn($($arg:ident: $ty:ty),*) -> $ret:ty) => {
        pub(super) struct $family;
        impl PerDim for $family {
            type Of<D: Dim> = fn($($ty),*) -> $ret;
        }
        /// The entry point of dimension `D`.
        #[inline(always)]
        pub(super) fn $name<D: Dim>($($arg: $ty),*) -> $ret {
            D::select::<$family>(d2::$name, d3::$name)($($arg),*)
        }
    };
}

entry_point!(
    New,
    new_simulation,
    fn(scene: Scene<D>, settings: Settings) -> Result<Simulation<D>>
);
entry_point!(
    Unchecked,
    unchecked_simulation,
    fn(scene: Scene<D>, settings: Settings) -> Result<Simulation<D>>
);
entry_point!(
    StepMotion,
    step_motion,
    fn(sim: &mut Simulation<D>) -> Result<()>
);
entry_point!(
    StepForces,
    step_forces,
    fn(sim: &mut Simulation<D>) -> Result<()>
);
entry_point!(
    Decode,
    decode_simulation,
    fn(r: &mut Reader<'_>, factors: &[(usize, TemperatureFactor)]) -> Result<Simulation<D>>
);
entry_point!(
    ComputeForces,
    compute_forces,
    fn(sim: &mut Simulation<D>, dt: f64) -> ()
);
entry_point!(Rebuild, rebuild_contacts, fn(sim: &mut Simulation<D>) -> ());
entry_point!(
    Homogenize,
    homogenize_into,
    fn(sim: &Simulation<D>, out: &mut Vec<Sym3>) -> ()
);
entry_point!(
    Encode,
    encode_simulation,
    fn(sim: &Simulation<D>, w: &mut Writer, canonical: bool) -> ()
);

/// The bodies of the entry points for dimension `$d`.
macro_rules! bodies {
    ($m:ident, $d:ty) => {
        mod $m {
            use super::*;
            #[inline(never)]
            pub fn new_simulation(scene: Scene<$d>, settings: Settings) -> Result<Simulation<$d>> {
                Simulation::new_impl(scene, settings)
            }
            #[inline(never)]
            pub fn unchecked_simulation(
                scene: Scene<$d>,
                settings: Settings,
            ) -> Result<Simulation<$d>> {
                Simulation::unchecked_impl(scene, settings)
            }
            #[inline(never)]
            pub fn step_motion(sim: &mut Simulation<$d>) -> Result<()> {
                sim.step_motion()
            }
            #[inline(never)]
            pub fn step_forces(sim: &mut Simulation<$d>) -> Result<()> {
                sim.step_forces()
            }
            #[inline(never)]
            pub fn decode_simulation(
                r: &mut Reader<'_>,
                factors: &[(usize, TemperatureFactor)],
            ) -> Result<Simulation<$d>> {
                Simulation::decode_impl(r, factors)
            }
            #[inline(never)]
            pub fn compute_forces(sim: &mut Simulation<$d>, dt: f64) {
                sim.compute_forces_impl(dt)
            }
            #[inline(never)]
            pub fn rebuild_contacts(sim: &mut Simulation<$d>) {
                sim.rebuild_contacts_impl()
            }
            #[inline(never)]
            pub fn homogenize_into(sim: &Simulation<$d>, out: &mut Vec<Sym3>) {
                sim.homogenize_into_impl(out)
            }
            #[inline(never)]
            pub fn encode_simulation(sim: &Simulation<$d>, w: &mut Writer, canonical: bool) {
                sim.encode_with(w, canonical)
            }
        }
    };
}
bodies!(d2, D2);
bodies!(d3, D3);
