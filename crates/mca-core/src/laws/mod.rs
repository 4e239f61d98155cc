//! The constitutive laws, one per file, each stateless: it reads its coefficients and the state it
//! is given and returns the new state, with the paper it implements and the `docs/theory.md`
//! section that states it. How the step runs them (loops, threads, lanes) is `Simulation`'s
//! business; the lane kernel (`crate::lanes`) is a second execution of [`many_body`], tested
//! bitwise against it.
//!
//! | file | law |
//! |---|---|
//! | [`many_body`] | the many-body elastic pair law, rotational resistance, pair damping (§2) |
//! | [`contact`] | unbonded contact: the unilateral condition, Amontons friction, the slip work (§2, §7) |
//! | [`plasticity`] | hardening curves, thermal softening, Wilkins' radial return (§6) |
//! | [`fracture`] | Drucker–Prager bond breaking: strengths, breaking laws, the criterion, the mode (§7) |
//! | [`welding`] | bond formation by plastic work (micro-welding; §7) |
//! | [`homogenization`] | an automaton's stress from its faces' tractions, the surface correction (§3) |
//! | [`finite_strain`] | faces and volumes that follow the deformation (Nanson; §6) |

pub mod contact;
pub mod finite_strain;
pub mod fracture;
pub mod homogenization;
pub mod many_body;
pub mod plasticity;
pub mod welding;
