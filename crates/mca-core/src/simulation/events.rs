pub use crate::laws::fracture::BreakMode;
/// What happened to a pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventKind {
    /// The Drucker–Prager criterion was first met (φ starts to fall).
    BreakStarted(BreakMode),
    /// φ reached 0: the pair is now a contact or open.
    Broken(BreakMode),
    /// An unbonded pair welded into a bond.
    Bonded,
}

/// A state change of a pair, in the order the step found it (pair order).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BondEvent {
    /// Step number at which it happened.
    pub step: u64,
    /// Time (s).
    pub time: f64,
    /// First automaton.
    pub i: u32,
    /// Second automaton.
    pub j: u32,
    /// What happened.
    pub kind: EventKind,
}
crate::codec_enum!([] EventKind { 0 => BreakStarted(m), 1 => Broken(m), 2 => Bonded });
crate::codec_struct!([] BondEvent { step, time, i, j, kind });
