//! The automata's state: one array per quantity, indexed by automaton (a structure of arrays).
//! The field list below is the one place that names every per-automaton array: renumbering
//! ([`Automata::permute`]), the checkpoint codec ([`Automata::encode`], [`Automata::decode`]) and
//! the memory account ([`Automata::memory_bytes`]) are generated from it, so a new array cannot
//! be forgotten by any of them. (The per-automaton state a scene only sometimes has — plastic
//! state, finite-strain faces, heat sources, sleep flags — lives in its own optional blocks.)

use super::*;
use crate::checkpoint::{Codec, Reader, Writer};

macro_rules! automata {
    ($( $(#[$doc:meta])* $name:ident : $ty:ty ),* $(,)?) => {
        /// The per-automaton arrays (structure of arrays; see the module doc).
        pub(super) struct Automata<D: Dim> {
            $( $(#[$doc])* pub(super) $name: Vec<$ty>, )*
        }

        impl<D: Dim> Automata<D> {
            /// Move every array's entries with their automata ([`Permutation::gather`]; an empty
            /// array — a field a scene does not use — stays empty).
            pub(super) fn permute(&mut self, p: &Permutation) {
                $( p.gather(&mut self.$name); )*
            }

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
