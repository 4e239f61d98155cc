//! # mca — movable cellular automata
//!
//! A particle method for solids: each automaton is a small piece of material; pairs of automata
//! are bonded (continuous material) or in contact; a many-body interaction law makes the ensemble
//! an isotropic elastic continuum for any Poisson ratio. One generic code path serves 2D and 3D.
//!
//! This facade re-exports the workspace crates: [`core`] (automata, pairs, the law, integration).
#![warn(missing_docs)]
#![forbid(unsafe_code)]
#![doc = include_str!("../README.md")]

pub use mca_core as core;
pub use mca_core::*;
pub use mca_fsw as fsw;
pub use mca_thermal as thermal;

pub mod scene_file;
