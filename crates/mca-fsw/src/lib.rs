//! # mca-fsw
//!
//! Friction stir welding with movable cellular automata: the welding metrics of the published
//! studies (porosity, mass transfer, `N_l(S)`, mixing, asymmetry, temperature peak).
#![warn(missing_docs)]

pub mod metrics;
