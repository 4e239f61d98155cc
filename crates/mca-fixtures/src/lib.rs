//! # mca-fixtures
//!
//! The validation fixtures of the workspace: the standard numerical experiments shared by the
//! test suite, the examples and the benches of the root package `mca` (a dev-dependency there).
//! Not a user API and not published: its items change with the tests that use them.
//!
//! - [`experiments`]: the mechanical ones — the E2 uniaxial-stress bar, the periodic-bar tension
//!   test (checkpointable), the standing and confined waves, the pulse through a bar at rest.
//! - [`heat`]: the H1/H2 slab, the error function, the diffusivity fit.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod experiments;
pub mod heat;
