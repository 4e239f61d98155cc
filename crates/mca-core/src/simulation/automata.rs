//! The automata's state: one array per quantity, indexed by automaton (a structure of arrays).
//! The field list below is the one place that names every per-automaton array: renumbering,
//! appending and dropping automata ([`PerAutomaton`]: ghost automata and migration in a
//! distributed run), the checkpoint codec ([`Automata::encode`], [`Automata::decode`]) and
//! the memory account ([`Automata::memory_bytes`]) are generated from it, so a new array cannot
//! be forgotten by any of them. The per-automaton state a scene only sometimes has — the plastic
//! state, the heat sources, the sleep flags — lives in its own optional blocks, each with its own
//! list ([`PerAutomaton`] too); finite-strain faces are per pair.

use super::*;
use crate::checkpoint::{Codec, Reader, Writer};

macro_rules! automata {
    ($( $(#[$doc:meta])* $name:ident : $ty:ty ),* $(,)?) => {
        /// The per-automaton arrays (structure of arrays; see the module doc).
        pub(super) struct Automata<D: Dim> {
            $( $(#[$doc])* pub(super) $name: Vec<$ty>, )*
        }

        crate::order::per_automaton!([D: Dim] Automata<D> { $( $name ),* });

        impl<D: Dim> Automata<D> {

            /// Bytes held by the arrays (their capacities).
            pub(super) fn memory_bytes(&self) -> usize {
                0 $( + self.$name.capacity() * std::mem::size_of::<$ty>() )*
            }

            /// Write every array, in the list's order; `stress`, when given, in place of the
            /// stored stresses (stresses left to be computed on demand).
            pub(super) fn encode(&self, w: &mut Writer, stress: Option<&Vec<Sym3>>) {
                $(
                    match (stringify!($name), stress) {
                        ("stress", Some(s)) => s.put(w),
                        _ => self.$name.put(w),
                    }
                )*
            }

            /// Read every array, in the list's order.
            pub(super) fn decode(r: &mut Reader<'_>) -> Result<Self> {
                Ok(Automata { $( $name: Codec::get(r)?, )* })
            }
        }
    };
}

automata! {
    /// Positions (m).
    x: D::Vector,
    /// Reference positions, where each automaton was built (m).
    x_ref: D::Vector,
    /// Velocities (m/s; at the half step between the kicks).
    v: D::Vector,
    /// Forces (N).
    f: D::Vector,
    /// Orientations.
    rot: D::Rotation,
    /// Angular velocities (rad/s; a scalar about z in 2D).
    w: D::Angular,
    /// Torques (N·m).
    torque: D::Angular,
    /// Inverse masses (1/kg; 0 for held automata's kicks).
    inv_mass: f64,
    /// Masses (kg, mass scaling included).
    mass: f64,
    /// Rotational inertias (kg·m²).
    inertia: f64,
    /// Volumes Ω (m³; in 2D per unit thickness × thickness).
    volume: f64,
    /// Diameters (m).
    diameter: f64,
    /// Face areas of the automaton's cell (m²).
    face_area: f64,
    /// The packing each automaton was built in.
    packing: crate::packing::Packing,
    /// Material index.
    material: u16,
    /// Body index.
    body: u16,
    /// Index of each automaton in the scene it was built from (changed by
    /// [`Simulation::reorder`]).
    scene_index: u32,
    /// Homogenized stresses (Pa).
    stress: Sym3,
    /// Plane strain's σ_zz history (Pa; empty otherwise).
    szz: f64,
    /// This step's predicted mean-stress increments Δσ_m (Pa).
    dsm: f64,
    /// Free, fixed or moved by a prescribed motion.
    kind: u8,
    /// Applied forces (N).
    f_ext: D::Vector,
    /// Forces of an external field ([`Simulation::step_with`]), recomputed every step (N;
    /// empty until one is used).
    f_field: D::Vector,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::order::PerAutomaton;
    use crate::{Lattice, Material, Packing, Region, SceneBuilder, D2};

    /// Every per-automaton block of a running elastic-plastic scene with heat sources: appending
    /// copies of automata (as ghosts would be) puts exactly their entries at the end, dropping
    /// them gives back the same bytes, and a renumbering followed by its inverse too.
    #[test]
    fn blocks_append_drop_and_renumber_their_automata() {
        let mut b = SceneBuilder::<D2>::new();
        let m = b.material(Material::duralumin_d16_plastic());
        let lat = Lattice::new(Packing::Hexagonal, 1e-3).unwrap();
        b.body("a", &Region::rect(0.0, 0.0, 8e-3, 4e-3), &lat, m)
            .unwrap();
        let mut sim = Simulation::new(b.build().unwrap(), Settings::default()).unwrap();
        sim.enable_heat_sources();
        for i in 0..sim.automata.x.len() {
            let x = sim.automata.x[i];
            sim.set_velocity(i, nalgebra::Vector2::new(0.0, 40.0 * x.x / 8e-3))
                .unwrap();
        }
        for _ in 0..20 {
            sim.step().unwrap();
        }
        sim.settle_stresses();
        let n = sim.automata.x.len();
        let bytes = |sim: &Simulation<D2>| {
            let mut w = Writer::new();
            sim.automata.encode(&mut w, None);
            sim.plastic.put(&mut w);
            sim.heat.put(&mut w);
            w.as_bytes().to_vec()
        };
        let before = bytes(&sim);
        let copy = |bytes: &[u8]| {
            let mut r = Reader::payload(bytes, "test");
            let a = Automata::<D2>::decode(&mut r).unwrap();
            let p: Option<PlasticState> = Codec::get(&mut r).unwrap();
            let h: Option<HeatSources> = Codec::get(&mut r).unwrap();
            (a, p.unwrap(), h.unwrap())
        };
        let (src_a, src_p, src_h) = copy(&before);
        let idx = [5, 0, n - 1, 5];
        sim.automata.extend_from(&src_a, &idx);
        sim.plastic.as_mut().unwrap().extend_from(&src_p, &idx);
        sim.heat.as_mut().unwrap().extend_from(&src_h, &idx);
        assert_eq!(sim.automata.x.len(), n + idx.len());
        assert_eq!(sim.automata.stress.len(), n + idx.len());
        assert!(
            sim.automata.f_field.is_empty(),
            "an unused array stays empty"
        );
        for (k, &i) in idx.iter().enumerate() {
            assert_eq!(sim.automata.x[n + k], src_a.x[i]);
            assert_eq!(sim.automata.stress[n + k], src_a.stress[i]);
            assert_eq!(sim.plastic.as_ref().unwrap().ep[n + k], src_p.ep[i]);
            assert_eq!(sim.heat.as_ref().unwrap().plastic[n + k], src_h.plastic[i]);
        }
        assert_ne!(bytes(&sim), before);
        sim.automata.truncate(n);
        sim.plastic.as_mut().unwrap().truncate(n);
        sim.heat.as_mut().unwrap().truncate(n);
        assert_eq!(bytes(&sim), before);
        let p = crate::Permutation::shuffled(n, 7).unwrap();
        let back = crate::Permutation::from_order(p.rank().to_vec()).unwrap();
        for q in [&p, &back] {
            sim.automata.permute(q);
            sim.plastic.as_mut().unwrap().permute(q);
            sim.heat.as_mut().unwrap().permute(q);
            if q == &p {
                assert_ne!(bytes(&sim), before);
            }
        }
        assert_eq!(bytes(&sim), before);
    }
}
