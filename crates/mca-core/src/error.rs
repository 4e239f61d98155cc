//! Typed errors. Every constructor and builder returns one of these instead of panicking; the
//! message names the bad value and the allowed range.

use thiserror::Error;

/// Errors of the MCA core.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum McaError {
    /// A parameter is outside its allowed range.
    #[error("{name} = {value} is out of range: {allowed}")]
    OutOfRange {
        /// Name of the parameter (with its unit).
        name: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// A region selected no automata.
    #[error("region {what} contains no lattice site: it is empty or smaller than one automaton")]
    EmptyRegion {
        /// Which region (body name or group name).
        what: String,
    },
    /// Two automata overlap at creation.
    #[error(
        "automata {i} and {j} overlap at creation: distance {distance:.6e} m is below {limit:.6e} m \
         (the contact distance minus the tolerance)"
    )]
    Overlap {
        /// First automaton.
        i: usize,
        /// Second automaton.
        j: usize,
        /// Their distance (m).
        distance: f64,
        /// The smallest distance allowed (m).
        limit: f64,
    },
    /// The time step asked for is above the stability limit.
    #[error(
        "time step {dt:.4e} s is above the critical {critical:.4e} s ({mode}); use at most \
         {critical:.4e} s (the default is {fraction} of it)"
    )]
    StepTooLarge {
        /// The requested step (s).
        dt: f64,
        /// The critical step (s).
        critical: f64,
        /// What sets the critical step.
        mode: String,
        /// Default safety fraction (dimensionless, of the critical step).
        fraction: f64,
    },
    /// An index is out of range (an automaton, a group, a material).
    #[error("{what} index {index} is out of range (there are {len})")]
    BadIndex {
        /// What the index refers to.
        what: &'static str,
        /// The index.
        index: usize,
        /// How many there are.
        len: usize,
    },
    /// An input is inconsistent in a way that is not a single number out of range.
    #[error("invalid input: {0}")]
    Invalid(String),
    /// The simulation went numerically wrong.
    #[error("unstable at step {step}: {quantity} of automaton {automaton} is {value:e}; {cause}")]
    Unstable {
        /// Step number.
        step: u64,
        /// Automaton index.
        automaton: usize,
        /// What went wrong (position, velocity, ...).
        quantity: &'static str,
        /// Its value.
        value: f64,
        /// A likely cause.
        cause: String,
    },
    /// A scene would need more memory than allowed.
    #[error(
        "{what} would make the scene about {automata:.3e} automata, ~{bytes:.3e} bytes, more \
         than the {limit:.3e} bytes available: coarsen the spacing or shrink the region (or raise \
         the limit with SceneBuilder::memory_limit)"
    )]
    TooLarge {
        /// What was being added.
        what: String,
        /// Estimated automata of the scene.
        automata: f64,
        /// Estimated memory (bytes).
        bytes: f64,
        /// The limit (bytes).
        limit: f64,
    },
    /// A checkpoint cannot be read: not a checkpoint, truncated, corrupted, or of another kind.
    #[error("checkpoint {path}: {message}")]
    Checkpoint {
        /// The file (or `<memory>`).
        path: String,
        /// What is wrong with it.
        message: String,
    },
    /// A checkpoint written in another format version.
    #[error(
        "checkpoint {path} is in format version {found}, this build of mca reads version \
         {supported} only (written by {producer}); resume it with the mca version that wrote it"
    )]
    CheckpointVersion {
        /// The file.
        path: String,
        /// Its format version.
        found: u32,
        /// The version this build reads.
        supported: u32,
        /// The library that wrote it, as recorded in the file.
        producer: String,
    },
    /// Writing output failed.
    #[error("cannot write {path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The OS message.
        message: String,
    },
}

/// Result type of the crate.
pub type Result<T> = std::result::Result<T, McaError>;

/// Check that `value` is finite and strictly positive.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(McaError::OutOfRange {
            name,
            value,
            allowed: "finite and > 0",
        })
    }
}

/// Check that `value` is finite.
pub(crate) fn finite(name: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(McaError::OutOfRange {
            name,
            value,
            allowed: "finite",
        })
    }
}
