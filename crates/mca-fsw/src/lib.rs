//! # mca-fsw
//!
//! Friction stir welding with movable cellular automata: the rigid tool ([`tool`]), the welding
//! scene of the published MCA study and its loading protocol ([`weld`]), and the metrics the
//! papers report ([`metrics`]: porosity, mass transfer, `N_l(S)`, mixing, asymmetry,
//! temperature peak).
#![warn(missing_docs)]

pub mod metrics;
pub mod tool;
pub mod weld;

pub use tool::{
    ContactLaw, Kinematics, PinShape, Plunge, Shoulder, Slip, Tool, ToolLoads, ToolThermal,
    Ultrasonic,
};
pub use weld::{
    two_plates_2d, two_plates_3d, Faces, Plates, Plates3, Protocol, Sample, Stage, Weld,
    WeldMetrics, Workpiece,
};
