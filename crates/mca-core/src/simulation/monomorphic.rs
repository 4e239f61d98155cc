//! The solver's entry points for each dimension as non-generic functions (`dim::sealed`): the
//! step and the constructor are compiled once, here, instead of in every calling crate.

use super::{Result, Settings, Simulation, Sym3};
use crate::checkpoint::{Reader, Writer};
use crate::dim::{sealed::Sealed, D2, D3};
use crate::plasticity::TemperatureFactor;
use crate::Scene;

macro_rules! entry_points {
    ($d:ty) => {
        impl Sealed for $d {
            #[inline(never)]
            fn new_simulation(scene: Scene<$d>, settings: Settings) -> Result<Simulation<$d>> {
                Simulation::new_impl(scene, settings)
            }
            #[inline(never)]
            fn step_motion(sim: &mut Simulation<$d>) -> Result<()> {
                sim.step_motion()
            }
            #[inline(never)]
            fn step_forces(sim: &mut Simulation<$d>) -> Result<()> {
                sim.step_forces()
            }
            #[inline(never)]
            fn decode_simulation(
                r: &mut Reader<'_>,
                factors: &[(usize, TemperatureFactor)],
            ) -> Result<Simulation<$d>> {
                Simulation::decode_impl(r, factors)
            }
            #[inline(never)]
            fn unchecked_simulation(
                scene: Scene<$d>,
                settings: Settings,
            ) -> Result<Simulation<$d>> {
                Simulation::unchecked_impl(scene, settings)
            }
            #[inline(never)]
            fn compute_forces(sim: &mut Simulation<$d>, dt: f64) {
                sim.compute_forces_impl(dt)
            }
            #[inline(never)]
            fn rebuild_contacts(sim: &mut Simulation<$d>) {
                sim.rebuild_contacts_impl()
            }
            #[inline(never)]
            fn homogenize_into(sim: &Simulation<$d>, out: &mut Vec<Sym3>) {
                sim.homogenize_into_impl(out)
            }
            #[inline(never)]
            fn encode_simulation(sim: &Simulation<$d>, w: &mut Writer, canonical: bool) {
                sim.encode_with(w, canonical)
            }
        }
    };
}
entry_points!(D2);
entry_points!(D3);
