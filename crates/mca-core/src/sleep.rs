//! Sleeping regions: automata at rest stop being integrated, and the pairs between two of them
//! stop being computed, until something reaches them ([`crate::Settings::sleep`]).
//!
//! # The rule (docs/theory.md §10)
//! A free automaton is *quiet* in a step when its speed, with its spin at its surface, is under
//! the threshold, `|v|² + (|ω| d/2)² < v_s²`, no external field (the tool) pushes it, and the
//! caller does not hold it awake ([`crate::Simulation::hold_awake`]: the FSW run holds a zone
//! around the pin). After `n` quiet steps in a row, once all its partners are quiet as long (or
//! asleep; looked at again every 16 steps), it falls asleep — regions sleep, not lone automata,
//! which would save no pair and only freeze their vibration. Its velocity and spin are set to
//! zero (the kinetic energy this removes, under `½ m v_s²` per automaton, goes to the ledger's
//! `numerical` account), its load `F₀` (pair and applied forces) is recorded, and it is no
//! longer kicked or drifted. An automaton that vibrates under `v_s` at angular
//! frequency `ω` is frozen within `v_s/ω` of its mean position, with the load `F₀` of that
//! offset: the error sleeping makes, a frozen share of the vibration. The law reaches two rings in a step: an
//! automaton that moves changes the length of its pairs, so the mean-stress increment `Δσ_m` of
//! its partners, which enters all *their* pairs. So an automaton is *live* when it is awake or
//! has an awake partner (its `Δσ_m` may be nonzero), a pair is *active* when one of its ends is
//! live, and an automaton is *gathered* when it is live or has a live partner (one of its pairs
//! may have changed). The pair stages (geometry, law, breaking and welding) skip the inactive
//! pairs — nothing in them changes — and the gathers (force, torque, stress, surface
//! correction) skip the automata not gathered, whose pairs did not change: the step computes
//! exactly what the step of the bar that never slept would, save the sleepers' sub-threshold
//! motion. The radial return runs everywhere (softening by heat acts on sleepers too).
//!
//! A sleeper wakes when it is held, when the field pushes it, when the radial return makes it
//! flow, or when the change of its load since it fell asleep has given it — had it been awake —
//! the threshold speed: `|u| > v_s`, `u = Σ (F − F₀) Δt/m` over the steps asleep. Its active
//! pairs are updated every step, so an awake automaton that moves near it changes its load; a
//! sustained change wakes it within `m v_s/|F − F₀|`, a vibration of its neighbours (zero
//! mean) does not. A sleeper woken at the end of a step is given the half kick it missed, so it enters the next
//! step in the state of an automaton that was at rest under its load (the ledger stays closed).
//!
//! What this drops, and what the studies measure (tests `sleeping::`, docs/accuracy.md,
//! *Sleeping regions*): the motion under `v_s` of the sleepers.

use crate::error::{McaError, Result};

/// Sleeping-region thresholds ([`crate::Settings::sleep`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sleep {
    /// Speed threshold v_s (m/s): an automaton sleeps after `quiet_steps` steps in a row under
    /// it, and wakes when the change of its load would have brought it to it.
    pub speed: f64,
    /// Quiet steps before an automaton falls asleep (≥ 1).
    pub quiet_steps: u32,
}

impl Sleep {
    /// Thresholds `speed` (m/s) and `quiet_steps`, validated.
    pub fn new(speed: f64, quiet_steps: u32) -> Result<Self> {
        let s = Sleep { speed, quiet_steps };
        s.validate()?;
        Ok(s)
    }

    pub(crate) fn validate(&self) -> Result<()> {
        if !(self.speed.is_finite() && self.speed > 0.0) {
            return Err(McaError::OutOfRange {
                name: "sleep speed threshold v_s (m/s)",
                value: self.speed,
                allowed: "finite and > 0",
            });
        }
        if self.quiet_steps == 0 {
            return Err(McaError::OutOfRange {
                name: "sleep quiet steps",
                value: 0.0,
                allowed: "≥ 1",
            });
        }
        Ok(())
    }
}

crate::codec_struct!([] Sleep { speed, quiet_steps });

/// Integrated: a free automaton awake, or a prescribed one.
pub(crate) const AWAKE: u8 = 1;
/// Its pairs are computed: awake, or with an awake partner.
pub(crate) const LIVE: u8 = 2;
/// Held awake by the caller this step.
pub(crate) const HELD: u8 = 4;
/// Gathered: live, or with a live partner.
pub(crate) const GATHER: u8 = 8;

/// Per-automaton sleep state.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct SleepState {
    /// `AWAKE | LIVE | GATHER | HELD` bits per automaton.
    pub flags: Vec<u8>,
    /// Quiet steps in a row per automaton.
    pub quiet: Vec<u32>,
    /// Each sleeper's load when it fell asleep, F₀ (N; x, y, z).
    pub load0: Vec<[f64; 3]>,
    /// Each sleeper's velocity from the change of its load since, `u = Σ (F − F₀) Δt/m` (m/s).
    pub drift: Vec<[f64; 3]>,
    /// Compute every pair's geometry in the next step (the pair list was rebuilt: the per-pair
    /// scratch no longer matches the pairs).
    pub all_pairs: bool,
    /// Free automata asleep now.
    pub asleep: usize,
    /// Kinetic energy removed by falling asleep since the start (J).
    pub removed: f64,
}

crate::codec_struct!([] SleepState { flags, quiet, load0, drift, all_pairs, asleep, removed });
crate::order::per_automaton!([] SleepState { flags, quiet, load0, drift });

impl SleepState {
    /// Everyone awake and live.
    pub fn new(n: usize) -> Self {
        SleepState {
            flags: vec![AWAKE | LIVE | GATHER; n],
            quiet: vec![0; n],
            load0: vec![[0.0; 3]; n],
            drift: vec![[0.0; 3]; n],
            all_pairs: true,
            asleep: 0,
            removed: 0.0,
        }
    }

    /// The flags the pair and gather stages read this step, or `None` when they must visit
    /// everything.
    pub fn view(&self) -> Option<&[u8]> {
        if self.all_pairs {
            None
        } else {
            Some(&self.flags)
        }
    }

    /// Recompute every automaton's `LIVE` and `GATHER` bits from the `AWAKE` bits over the
    /// pairs `(i, j)`.
    pub fn relive_all(&mut self, pairs: impl Iterator<Item = (u32, u32)> + Clone) {
        for (from, to) in [(AWAKE, LIVE), (LIVE, GATHER)] {
            for f in &mut self.flags {
                *f = if *f & from != 0 { *f | to } else { *f & !to };
            }
            for (i, j) in pairs.clone() {
                let (i, j) = (i as usize, j as usize);
                if (self.flags[i] | self.flags[j]) & from != 0 {
                    self.flags[i] |= to;
                    self.flags[j] |= to;
                }
            }
        }
    }

    /// Recompute the `LIVE` and `GATHER` bits around the automata whose `AWAKE` bit changed
    /// (`LIVE` of them and their partners, `GATHER` one ring farther); `partners(i)` lists the
    /// partners of `i`.
    pub fn relive_around<P: Fn(usize) -> I, I: Iterator<Item = usize>>(
        &mut self,
        changed: &[u32],
        partners: P,
    ) {
        let set = |k: usize, flags: &mut [u8], from: u8, to: u8| {
            if flags[k] & from != 0 || partners(k).any(|j| flags[j] & from != 0) {
                flags[k] |= to;
            } else {
                flags[k] &= !to;
            }
        };
        let mut ring: Vec<usize> = changed.iter().map(|&c| c as usize).collect();
        for (from, to) in [(AWAKE, LIVE), (LIVE, GATHER)] {
            let mut next = ring.clone();
            for &c in &ring {
                next.extend(partners(c));
            }
            next.sort_unstable();
            next.dedup();
            for &k in &next {
                set(k, &mut self.flags, from, to);
            }
            ring = next;
        }
    }
}

/// Is a pair between `i` and `j` computed this step (`flags` from [`SleepState::view`])?
#[inline(always)]
pub(crate) fn active(flags: Option<&[u8]>, i: u32, j: u32) -> bool {
    match flags {
        None => true,
        Some(f) => (f[i as usize] | f[j as usize]) & LIVE != 0,
    }
}

/// May automaton `i`'s mean-stress increment be nonzero this step?
#[inline(always)]
pub(crate) fn live(flags: Option<&[u8]>, i: usize) -> bool {
    match flags {
        None => true,
        Some(f) => f[i] & LIVE != 0,
    }
}

/// Is automaton `i` gathered this step?
#[inline(always)]
pub(crate) fn gathered(flags: Option<&[u8]>, i: usize) -> bool {
    match flags {
        None => true,
        Some(f) => f[i] & GATHER != 0,
    }
}

/// Is automaton `i` integrated this step?
#[inline(always)]
pub(crate) fn awake(flags: Option<&[u8]>, i: usize) -> bool {
    match flags {
        None => true,
        Some(f) => f[i] & AWAKE != 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_thresholds_are_refused() {
        assert!(Sleep::new(0.0, 10).is_err());
        assert!(Sleep::new(f64::NAN, 10).is_err());
        assert!(Sleep::new(1e-3, 0).is_err());
        assert!(Sleep::new(1e-3, 1).is_ok());
    }

    #[test]
    fn live_follows_awake_partners() {
        // A chain 0–1–2–3; 0 awake, the rest asleep.
        let pairs = [(0u32, 1u32), (1, 2), (2, 3)];
        let mut s = SleepState::new(4);
        for k in 1..4 {
            s.flags[k] = 0;
        }
        s.relive_all(pairs.iter().copied());
        let bits = |s: &SleepState, b: u8| s.flags.iter().map(|f| f & b != 0).collect::<Vec<_>>();
        assert_eq!(bits(&s, LIVE), [true, true, false, false]);
        assert_eq!(bits(&s, GATHER), [true, true, true, false]);
        assert!(active(Some(&s.flags), 1, 2) && !active(Some(&s.flags), 2, 3));
        // 3 wakes: all live and gathered, incrementally as from scratch.
        s.flags[3] |= AWAKE;
        let partners = |k: usize| {
            pairs
                .iter()
                .filter_map(move |&(i, j)| match () {
                    _ if i as usize == k => Some(j as usize),
                    _ if j as usize == k => Some(i as usize),
                    _ => None,
                })
                .collect::<Vec<_>>()
                .into_iter()
        };
        s.relive_around(&[3], partners);
        let mut t = s.clone();
        t.relive_all(pairs.iter().copied());
        assert_eq!(s.flags, t.flags);
        assert_eq!(bits(&s, LIVE), [true, true, true, true]);
        assert_eq!(bits(&s, GATHER), [true, true, true, true]);
        // 0 falls asleep: 0 and 1 are no longer live; 1 is still gathered (2 is live).
        s.flags[0] &= !AWAKE;
        s.relive_around(&[0], partners);
        let mut t = s.clone();
        t.relive_all(pairs.iter().copied());
        assert_eq!(s.flags, t.flags);
        assert_eq!(bits(&s, LIVE), [false, false, true, true]);
        assert_eq!(bits(&s, GATHER), [false, true, true, true]);
    }
}
