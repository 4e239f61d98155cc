//! The simulation: state of the automata (structure of arrays), the pair list, boundary
//! conditions, and the step pipeline.
//!
//! # Step pipeline (velocity Verlet)
//! 1. **kick**: `v += F/m · Δt/2`, `ω += T/J · Δt/2` (free automata; local damping, external work);
//! 2. **drift**: `x += v Δt`, orientation advanced by `ω Δt`; prescribed motions set exactly;
//! 3. **neighbours**: the contact candidate list is rebuilt if the largest displacement since the
//!    last build exceeds half the Verlet skin;
//! 4. **geometry**: per pair the new separation and its volumetric share `q S Δr / r`;
//!    per automaton the predicted mean-stress increment `Δσ_m = K Δθ`;
//! 5. **pairs**: per pair the many-body law ([`crate::pair::update_pair`]);
//! 6. **gather**: per automaton the force, torque and homogenized stress over its pairs;
//! 7. **kick** again.
//!
//! Steps 4–6 are loops over independent elements (pairs, then automata gathering over their own
//! pairs in a fixed order): the result is bitwise the same for any thread count. On one thread
//! the same sums are taken by fused sweeps instead — the geometry inside the law's sweep
//! (`wave_law`), each pair's gather terms scattered right after its update (`scatter_pair`),
//! the plastic correction, bond breaking and the force scatter in one sweep (`finish_pairs`) —
//! in the same order, by the same operations.

use crate::dim::{Dim, Linear, Sym3};
use crate::energy::EnergyLedger;
use crate::error::{positive, McaError, Result};
use crate::finite_strain::{FacePair, FaceState};
use crate::material::{BreakLaw, LawCoefficients, Material, PlaneMode};
use crate::neighbor::CellGrid;
use crate::order::Permutation;
use crate::pair::{update_pair, update_pair_with, Kinematics, LawSettings, Pair, PairKind, Side};
use crate::scene::{BodyId, GroupId, PeriodicAxis, Scene};
use crate::sleep::{Sleep, SleepState, AWAKE, HELD};
use crate::timestep::CriticalStep;
use rayon::prelude::*;
use std::time::Instant;

/// How the step runs in parallel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Parallelism {
    /// One thread.
    #[default]
    Sequential,
    /// A rayon pool of this many threads (results are bitwise identical to sequential).
    Threads(usize),
}

/// Settings of a simulation. `Default` gives the recommended values.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Time step (s); `None` uses `step_fraction` × the critical step.
    pub dt: Option<f64>,
    /// Fraction of the critical step used when `dt` is `None` (default 0.5; validation N1 shows
    /// 0.9 is stable, the wave study 1.0 over 20 000 steps, 1.02 blows up). Recommended: the
    /// default — the wave error is set by space up to 0.9 and the E2 bar does not see the step,
    /// while a plastic curve at a fixed number of relaxation steps moves with it (P1: 2e-3 at
    /// 0.5, 7e-3 at 0.9; docs/accuracy.md, study *Time step*); the margin is for spins and
    /// contacts.
    pub step_fraction: f64,
    /// Verlet skin as a fraction of the largest automaton diameter (default 0.2). Recommended: the
    /// default. The contact search is exact at any skin, which sets only the cost — in the 2D
    /// welding scene the search takes 5.9 % of the step at 0.05, 0.9 % at 0.2, 0.5 % at 0.8 —
    /// and the order of new pairs, hence the rounding (docs/accuracy.md, study *Neighbour
    /// search — the Verlet skin*).
    pub skin: f64,
    /// Friction coefficient μ of unbonded contacts (default 0.3).
    pub friction: f64,
    /// Bonded pairs resist relative rotation (default true).
    pub rotational_resistance: bool,
    /// Pair viscous damping, fraction α of critical (default 0, physical dissipation).
    pub pair_damping: f64,
    /// Local numerical damping coefficient (Cundall), 0 ≤ a < 1 (default 0; relaxation stages only).
    pub local_damping: f64,
    /// Parallelism of the step.
    pub parallelism: Parallelism,
    /// In scenes with plasticity, let volumes and the faces of bonds follow the deformation
    /// (Nanson, [`crate::finite_strain`]). Default false for now: it brings the D16 curve within
    /// 3 % to 10 % true strain (validation P1, against +10 % with fixed faces) and its ledger
    /// closes (1.6e-6 of the work in P3), but bars break first at their edges (3D D16 bar at
    /// −17 % of σ_t) and its pair law runs sequentially. Elastic scenes never pay for it.
    pub finite_strain: bool,
    /// Correct the homogenized stress of automata that miss faces (free surfaces, fracture
    /// edges): `σ_i = sym(A_i⁻¹ Σ q S b⊗t)` with the fabric `A_i = Σ q S b⊗m` of the faces it
    /// has, instead of `(1/Ω_i) Σ q S b⊗t` (the two agree where `A_i = Ω_i I`, the interior).
    /// Exact for a homogeneous stress seen through any set of faces that spans the space; an
    /// automaton whose faces do not (det A below 5 % of the isotropic fabric of the same trace)
    /// keeps the uncorrected estimate. Without it a surface automaton reads 71–83 % of the
    /// stress it carries, so it yields late and its bonds break early (docs/theory.md §3).
    /// Default false; costs one more pass over the pairs after each stress gather.
    pub surface_correction: bool,
    /// Mass scaling factor s ≥ 1 (default 1): every automaton's mass and rotational inertia are
    /// multiplied by s, so the critical step grows by √s. The standard shortcut of explicit
    /// quasi-static codes; its cost in accuracy is measured, never assumed (the kinetic to
    /// internal energy ratio is the indicator). Heat capacities stay those of the true mass.
    /// Recommended: ×100 for quasi-static loading and quick welding runs (the D16 curve moves by
    /// 1e-4, weld metrics stay within their scatter, peak temperatures rise about 9 %), not
    /// ×1000, none for vibration studies (docs/accuracy.md, study *Mass scaling*). Loaded in a
    /// fixed number of steps (the quasi-static tension), mass scaling changes the physical time
    /// only: s = 4 reproduces s = 1 bit for bit (study *Resolution and mass scaling*); what it
    /// costs shows where a speed is fixed in m/s (welding).
    pub mass_scaling: f64,
    /// Accept a user step above the critical one (stability studies only; default false, when
    /// such a step is refused with [`McaError::StepTooLarge`]). The computed critical step is
    /// the scheme's limit to within 2 %: the E4 wave runs stable at 1.00 of it over 20 000 steps
    /// and blows up at 1.02 within 71 (docs/accuracy.md, study *Time step*).
    pub allow_supercritical: bool,
    /// The stability guard stops the run when two automata come closer than this fraction of
    /// their contact distance (default 0.3, a 70 % compression no material allows; coarse
    /// welding scenes squeeze pairs under the pin to 0.5; 0 switches the check off).
    pub overlap_limit: f64,
    /// Sleeping regions (default `None`): automata at rest stop being integrated and the pairs
    /// between two of them stop being computed until something reaches them
    /// ([`crate::sleep`]). Not available with `finite_strain`. Recommended: off unless a large
    /// part of the scene is at rest — it pays there (a pulse through a bar at rest runs 1.7–1.8×
    /// faster, its error first order in the threshold), not in the quick welds, whose plates ring
    /// everywhere at tenths of a m/s (docs/accuracy.md, studies *Sleeping regions*).
    pub sleep: Option<Sleep>,
    /// Search for new contact partners only around *exposed* automata (default false: every
    /// automaton): those with fewer intact bonds than their lattice's coordination — free
    /// surfaces, body interfaces, broken bonds. A fully bonded automaton is enclosed by its
    /// bonded shell; a partner it does not already have would have to come from beyond it (the
    /// second neighbours, √2 d away in fcc and simple cubic, √3 d in hexagonal packings, against
    /// a contact reach of d plus the skin), which takes a 15–30 % distortion of the shell
    /// without one bond breaking. Scenes that deform that much with fracture off should keep the
    /// default. In the welding scenes the candidates found are the same as the full search's
    /// (test `fsw_weld::d2_exposed_search_finds_the_same_contacts`; docs/performance.md,
    /// *The welding scenes by stage*).
    pub search_exposed_only: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            dt: None,
            step_fraction: 0.5,
            skin: 0.2,
            friction: 0.3,
            rotational_resistance: true,
            pair_damping: 0.0,
            local_damping: 0.0,
            parallelism: Parallelism::Sequential,
            allow_supercritical: false,
            finite_strain: false,
            surface_correction: false,
            mass_scaling: 1.0,
            overlap_limit: 0.3,
            sleep: None,
            search_exposed_only: false,
        }
    }
}

impl Settings {
    fn validate(&self) -> Result<()> {
        if let Some(dt) = self.dt {
            positive("time step Δt (s)", dt)?;
        }
        if !(self.step_fraction > 0.0 && self.step_fraction <= 1.0) {
            return Err(McaError::OutOfRange {
                name: "step fraction",
                value: self.step_fraction,
                allowed: "0 < fraction ≤ 1",
            });
        }
        positive("Verlet skin (fraction of d)", self.skin)?;
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return Err(McaError::OutOfRange {
                name: "friction coefficient μ",
                value: self.friction,
                allowed: "finite and ≥ 0",
            });
        }
        if !(self.pair_damping >= 0.0 && self.pair_damping < 1.0) {
            return Err(McaError::OutOfRange {
                name: "pair damping α",
                value: self.pair_damping,
                allowed: "0 ≤ α < 1",
            });
        }
        if !(self.mass_scaling.is_finite() && self.mass_scaling >= 1.0) {
            return Err(McaError::OutOfRange {
                name: "mass scaling factor",
                value: self.mass_scaling,
                allowed: "finite and ≥ 1",
            });
        }
        if !(self.overlap_limit >= 0.0 && self.overlap_limit < 1.0) {
            return Err(McaError::OutOfRange {
                name: "overlap limit (fraction of the contact distance)",
                value: self.overlap_limit,
                allowed: "0 ≤ limit < 1",
            });
        }
        if !(self.local_damping >= 0.0 && self.local_damping < 1.0) {
            return Err(McaError::OutOfRange {
                name: "local damping",
                value: self.local_damping,
                allowed: "0 ≤ a < 1",
            });
        }
        if let Some(s) = &self.sleep {
            s.validate()?;
            if self.finite_strain {
                return Err(McaError::Invalid(
                    "sleeping regions are not available with finite strain (faces that follow \
                     the deformation are computed for every pair)"
                        .into(),
                ));
            }
        }
        if let Parallelism::Threads(0) = self.parallelism {
            return Err(McaError::OutOfRange {
                name: "thread count",
                value: 0.0,
                allowed: "≥ 1",
            });
        }
        Ok(())
    }
}

/// A prescribed rigid motion of a group: `x(t) = c + V τ + R(W τ)(x_ref − c)`, `τ = t − t_start`,
/// spins set to `W`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion<D: Dim> {
    /// Translation velocity V (m/s).
    pub velocity: D::Vector,
    /// Angular velocity W (rad/s) about `center`.
    pub angular_velocity: D::Angular,
    /// Centre of rotation at the start (m).
    pub center: D::Vector,
}

#[derive(Clone, Debug)]
struct MotionGroup<D: Dim> {
    members: Vec<u32>,
    x_ref: Vec<D::Vector>,
    dx: Vec<D::Vector>,
    motion: Motion<D>,
    t_start: f64,
}

/// Wall-clock seconds spent in each stage of the step since the simulation started.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimes {
    /// Kicks and drift (s).
    pub integrate: f64,
    /// Neighbour search (s).
    pub neighbours: f64,
    /// Pair geometry and mean-stress predictor (s).
    pub geometry: f64,
    /// Pair law (s).
    pub pairs: f64,
    /// Force, torque and stress gather (s).
    pub gather: f64,
    /// The sleep pass and the hold zone of sleeping regions (s; 0 when off).
    pub sleep: f64,
}

impl StageTimes {
    /// Total (s).
    pub fn total(&self) -> f64 {
        self.integrate + self.neighbours + self.geometry + self.pairs + self.gather + self.sleep
    }
}

const FREE: u8 = 0;
const FIXED: u8 = 1;
const MOVED: u8 = 2;

/// Per-pair values of the current step: the new distance and the damping force. (The new
/// separation vector is recomputed where it is needed: 24 B per pair less to store and stream;
/// finite-strain scenes keep it in `face_d1`.)
#[derive(Clone, Copy, Debug, Default)]
struct PairScratch {
    r1: f64,
    fd: f64,
}

/// Per-pair kinematics of the step kept for the passes after the pair law (plastic correction,
/// bond breaking); allocated only in scenes that have them.
#[derive(Clone, Copy, Debug, Default)]
struct PairMotion<D: Dim> {
    /// Equivalent strain increment.
    deq: f64,
    /// Change of distance (m).
    dr: f64,
    /// Tangential relative displacement (m).
    dut: D::Vector,
    /// Mechanical energy the pair dissipated this step (J): viscous damping and friction slip.
    heat: f64,
}

/// How a bond broke, by the stress triaxiality `η = σ_m/σ_int` of the contact when it started:
/// tension `η > 1/6`, compression `η < −1/6`, shear otherwise.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BreakMode {
    /// Normal tension dominates.
    Tension,
    /// Shear dominates.
    Shear,
    /// Normal compression dominates.
    Compression,
}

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

/// Plastic state, allocated only in scenes with a plastic material.
#[derive(Clone, Debug)]
struct PlasticState {
    /// Equivalent plastic strain per automaton.
    ep: Vec<f64>,
    /// Accumulated plastic work density per automaton (J/m³).
    wp: Vec<f64>,
    /// This step's plastic work density increment per automaton (J/m³).
    dwp: Vec<f64>,
    /// This step's affine correction of the pair forces seen from each automaton.
    alpha: Vec<f64>,
    beta: Vec<f64>,
    /// Temperatures (K) for the temperature factor, set by a thermal model (empty: 293.15 K).
    temperature: Vec<f64>,
    /// Total plastic dissipation (J).
    dissipated: f64,
}

/// An external force field for [`Simulation::step_with`]: `(time (s), positions (m),
/// half-step velocities (m/s), forces to fill (N))`.
pub type ExternalField<'a, D> =
    dyn FnMut(f64, &[<D as Dim>::Vector], &[<D as Dim>::Vector], &mut [<D as Dim>::Vector]) + 'a;

/// Mechanical energy dissipated per automaton since the last drain (J), split by origin so a
/// thermal model can apply its Taylor–Quinney fraction to the plastic part only.
#[derive(Clone, Debug, Default)]
pub struct HeatSources {
    /// Plastic work `Δw_p Ω_i` (J).
    pub plastic: Vec<f64>,
    /// Pair viscous damping and contact friction slip (half of each pair's to each automaton),
    /// and local numerical damping (J).
    pub dissipated: Vec<f64>,
}

/// One automaton's outputs in the gather: index, force, torque, stress.
/// The arm of a pair in the homogenization and the torques: the bond direction (the pair normal
/// unless faces follow the deformation).
#[inline(always)]
fn arm<D: Dim>(
    p: &Pair<D>,
    k: usize,
    face_d1: &[D::Vector],
    s: &PairScratch,
    faces: bool,
) -> D::Vector {
    if faces {
        face_d1[k] * (1.0 / s.r1)
    } else {
        p.n
    }
}

/// One side's arm length `q` (m) and traction `σ_side n + τ_side` (Pa) on a pair's face, with the
/// bonded-part weights `(wn, wt)` of a partly broken bond.
#[inline(always)]
fn side_traction<D: Dim>(p: &Pair<D>, side_j: bool, wn: f64, wt: f64) -> (f64, D::Vector) {
    if side_j {
        (p.q_ji(), p.n * (wn * p.sig_j) + p.tau_j * wt)
    } else {
        (p.q_ij, p.n * (wn * p.sig_i) + p.tau_i * wt)
    }
}

type GatherItem<'a, D> = (
    usize,
    (
        (&'a mut <D as Dim>::Vector, &'a mut <D as Dim>::Angular),
        &'a mut Sym3,
    ),
);

/// A chunk of pairs with their scratch and kinematics.
type MotionChunk<'a, D> = (
    (&'a mut [Pair<D>], &'a mut [PairScratch]),
    &'a mut [PairMotion<D>],
);

/// What the pair law reads of the automata in one step.
struct LawContext<'a, D: Dim> {
    x: &'a [D::Vector],
    periodic: [Option<PeriodicAxis>; 3],
    coeffs: &'a [LawCoefficients],
    mat: &'a [u16],
    w: &'a [D::Angular],
    mass: &'a [f64],
    law: &'a LawSettings,
}

/// The geometry of a contact candidate (`Open` pair) at the new separation `d1` (length `r1`,
/// m), for diameters `di`, `dj` (m): it becomes a contact, stress-free where the surfaces met in
/// this step — at the contact distance if it came from outside it (the overlap of this step is
/// not lost), at the start-of-step distance if it was already inside (a bond that broke open in
/// tension, or a contact the many-body term pulled to zero force, while closer than the contact
/// distance: starting such a pair at the contact distance would hand it the elastic energy of
/// an overlap no force ever worked through, and weld–break chatter then pumps energy); or it
/// stays a candidate and keeps its distance at the start of the next step in `r`.
#[inline(always)]
fn open_pair_geometry<D: Dim>(p: &mut Pair<D>, d1: D::Vector, r1: f64, di: f64, dj: f64) {
    let rc = 0.5 * (di + dj);
    let r_free = rc.min(p.r);
    if r1 < r_free {
        p.kind = PairKind::Contact;
        p.reset_stress();
        p.n = d1 * (1.0 / r1);
        p.r = r_free;
        p.q_ij = r_free * di / (di + dj);
    } else {
        p.r = r1;
    }
}

/// Step 4a for one pair: its new separation (minimum image, `per`) from the positions `x` (m),
/// its length into `s.r1`, and a contact candidate's geometry ([`open_pair_geometry`], diameters
/// `diam`).
#[inline(always)]
fn pair_geometry<D: Dim>(
    per: &[Option<PeriodicAxis>; 3],
    x: &[D::Vector],
    diam: &[f64],
    p: &mut Pair<D>,
    s: &mut PairScratch,
) {
    let (i, j) = (p.i as usize, p.j as usize);
    let d1 = Simulation::<D>::min_image(per, x[j] - x[i]);
    let r1 = d1.norm2().sqrt();
    s.r1 = r1;
    if p.kind == PairKind::Open {
        open_pair_geometry(p, d1, r1, diam[i], diam[j]);
    }
}

/// [`pair_geometry`], then (sequential) the pair's two predictor terms added to its automata's
/// sums in `dsm` (m³, before the division by the volume).
#[inline(always)]
fn pair_geometry_scatter<D: Dim>(
    per: &[Option<PeriodicAxis>; 3],
    x: &[D::Vector],
    diam: &[f64],
    p: &mut Pair<D>,
    s: &mut PairScratch,
    dsm: &mut [f64],
) {
    pair_geometry(per, x, diam, p, s);
    if p.kind != PairKind::Open {
        let t = predictor_terms(p, s.r1);
        dsm[p.i as usize] += t[0];
        dsm[p.j as usize] += t[1];
    }
}

/// The minimum image of the separation `d` (m) on the periodic axes `per` — with `PER` false
/// (no periodic axis: the common case, decided once per sweep) `d` itself, and no test per
/// component in the sweep's inner loops.
#[inline(always)]
fn image<D: Dim, const PER: bool>(per: &[Option<PeriodicAxis>; 3], d: D::Vector) -> D::Vector {
    if PER {
        Simulation::<D>::min_image(per, d)
    } else {
        d
    }
}

/// [`pair_geometry_scatter`] for the pairs from `*g` up to `need` (and a little beyond: the
/// geometry may run ahead), batches of active pairs in lanes ([`crate::lanes::geometry`]: the
/// same operations), the predictor terms added to the sums in pair order as the scalar loop adds
/// them.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn geometry_until<D: Dim, const PER: bool>(
    per: &[Option<PeriodicAxis>; 3],
    x: &[D::Vector],
    diam: &[f64],
    pairs: &mut [Pair<D>],
    scratch: &mut [PairScratch],
    dsm: &mut [f64],
    g: &mut usize,
    need: usize,
) {
    const LW: usize = crate::lanes::W;
    while *g < need {
        let k = *g;
        for p in pairs.iter().skip(k + PREFETCH_PAIRS).take(LW) {
            prefetch_pair(p);
        }
        if k + LW <= pairs.len() && pairs[k..k + LW].iter().all(|p| p.kind != PairKind::Open) {
            // The lanes built in registers (each written lane by lane into a struct and then
            // loaded whole, the loads waited for the stores to drain).
            use crate::lanes::{GeometryInputs, L, V};
            use std::array::from_fn;
            let pb = &pairs[k..k + LW];
            let d: [[f64; 3]; LW] = from_fn(|l| {
                let p = &pb[l];
                D::to3(&image::<D, PER>(per, x[p.j as usize] - x[p.i as usize]))
            });
            let gi = GeometryInputs {
                d: V {
                    x: L(from_fn(|l| d[l][0])),
                    y: L(from_fn(|l| d[l][1])),
                    z: L(from_fn(|l| d[l][2])),
                },
                r0: L(from_fn(|l| pb[l].r)),
                q: L(from_fn(|l| pb[l].q_ij)),
                area: L(from_fn(|l| pb[l].area)),
            };
            let (r1, t0, t1) = crate::lanes::geometry(&gi);
            for l in 0..LW {
                let p = &pairs[k + l];
                scratch[k + l].r1 = r1.0[l];
                dsm[p.i as usize] += t0.0[l];
                dsm[p.j as usize] += t1.0[l];
            }
            *g += LW;
        } else {
            pair_geometry_scatter(per, x, diam, &mut pairs[k], &mut scratch[k], dsm);
            *g += 1;
        }
    }
}

/// How far ahead of the geometry's first touch the pairs are prefetched (pairs).
const PREFETCH_PAIRS: usize = 32;

/// Ask the memory system for the cache lines of pair `p` (a hint, no load: the first touch of
/// each pair in a step otherwise waits on memory). Three fields 64 B apart cover the 160 B of a
/// 3D pair whatever its alignment.
#[inline(always)]
fn prefetch_pair<D: Dim>(p: &Pair<D>) {
    #[cfg(target_arch = "x86_64")]
    {
        safe_arch::prefetch_t0(&p.n);
        safe_arch::prefetch_t0(&p.tau_i);
        safe_arch::prefetch_t0(&p.i);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

/// Step 4b's finish for automaton `i`: `Δσ_m = K_m Σ q S Δr/r / Ω` (Pa) from its summed
/// predictor terms `sum` (m³), with its material's `K_m` and its volume Ω (m³).
#[inline(always)]
fn predictor_increment(
    coeffs: &[LawCoefficients],
    mat: &[u16],
    vol: &[f64],
    i: usize,
    sum: f64,
) -> f64 {
    coeffs[mat[i] as usize].k_m * sum / vol[i]
}

/// A pair's terms `q S Δr/r` (m³) of the mean-stress predictor of its first and second
/// automaton at the new distance `r1` (m); a contact candidate adds +0 (a bitwise no-op to the
/// sums, which start at +0 and so can never be −0).
#[inline(always)]
fn predictor_terms<D: Dim>(p: &Pair<D>, r1: f64) -> [f64; 2] {
    if p.kind == PairKind::Open {
        [0.0; 2]
    } else {
        [
            p.q_ij * p.area * (r1 - p.r) / p.r,
            p.q_ji() * p.area * (r1 - p.r) / p.r,
        ]
    }
}

/// A pair's terms of the gather (step 6), scattered to its two automata right after its law
/// step: the force on `i` (N, with the damping force `fd` along `n`) and its opposite on `j`,
/// the torques (N·m), and both sides' `q S n ⊗ t` (N·m, the stress before the division by the
/// volume). The operations are the gather's, and a sequential loop over the pairs adds each
/// automaton's terms in its adjacency order (pair order), so the sums are bitwise the gather's.
/// `FORCE`: the forces and torques; `STRESS`: the stresses; `PARTIAL`: weigh a partly broken
/// bond; `FACES`: finite-strain faces, whose arm `b` (the unit bond vector, [`arm`]) differs from
/// the face normal `n` (without faces `b` is not read).
#[inline(always)]
pub(crate) fn scatter_pair<
    D: Dim,
    const FORCE: bool,
    const STRESS: bool,
    const PARTIAL: bool,
    const FACES: bool,
>(
    p: &Pair<D>,
    fd: f64,
    b: &D::Vector,
    f: &mut [D::Vector],
    torque: &mut [D::Angular],
    stress: &mut [Sym3],
) {
    let (i, j) = (p.i as usize, p.j as usize);
    let (wn, wt) = if PARTIAL { p.weights() } else { (1.0, 1.0) };
    let b = if FACES { b } else { &p.n };
    if FORCE {
        let tau = p.tau_mean() * (wt * p.area);
        let force = p.n * (wn * p.sigma_mean() * p.area + fd) + tau;
        let arm = if FACES {
            D::cross_ab(b, &force)
        } else {
            D::cross_ab(&p.n, &tau)
        };
        f[i] += force;
        torque[i] += arm * p.q_ij + p.moment;
        f[j] -= force;
        torque[j] += arm * p.q_ji() - p.moment;
    }
    if STRESS {
        for (k, side_j) in [(i, false), (j, true)] {
            let (q, tr) = side_traction(p, side_j, wn, wt);
            D::add_sym_outer(&mut stress[k], q * p.area, b, &tr);
        }
    }
}

/// One pair's step of the law (step 5 of the pipeline); returns its stored, damped and slip
/// energies (J).
#[inline(always)]
fn law_step<D: Dim, const MOTION: bool>(
    c: &LawContext<'_, D>,
    p: &mut Pair<D>,
    s: &mut PairScratch,
    m: Option<&mut PairMotion<D>>,
    dsm: [f64; 2],
) -> [f64; 3] {
    if p.kind == PairKind::Open {
        s.fd = 0.0;
        if let Some(m) = m {
            m.heat = 0.0;
        }
        return [0.0; 3];
    }
    let side = |i: usize, dsm: f64| {
        let k = &c.coeffs[c.mat[i] as usize];
        Side::<D> {
            g: k.g,
            d: k.d,
            dsm,
            pm: k.pm,
            w: c.w[i],
        }
    };
    let (i, j) = (p.i as usize, p.j as usize);
    let mr = || c.mass[i] * c.mass[j] / (c.mass[i] + c.mass[j]);
    let r0 = p.r;
    // The new separation, as the geometry pass computed it (bitwise: the same expression).
    let d1 = Simulation::<D>::min_image(&c.periodic, c.x[j] - c.x[i]);
    let o = update_pair(p, d1, s.r1, &side(i, dsm[0]), &side(j, dsm[1]), mr, c.law);
    s.fd = o.damping_force;
    if !MOTION {
    } else if let Some(m) = m {
        *m = PairMotion {
            deq: o.strain_increment(r0),
            dr: o.dr,
            dut: o.du_t,
            heat: o.damped + o.slip,
        };
    }
    if p.kind == PairKind::Contact && p.sig_i == 0.0 && p.sig_j == 0.0 {
        // Separated: back to a candidate.
        p.kind = PairKind::Open;
    }
    [o.stored, o.damped, o.slip]
}

/// The lane kernel's inputs for the batch `pairs` (scratch `scratch`, the predicted
/// mean-stress increments `dsm` of their finished automata) written into `inp`: separations,
/// distances, spins and both sides' coefficients, as [`law_step`] reads them. (Filled in place:
/// returned by value, the 1.2 kB of lanes went through `memcpy`, 6 % of the 3D step.)
#[inline(always)]
fn lane_inputs<D: Dim, const PER: bool>(
    c: &LawContext<'_, D>,
    dsm: &[f64],
    pairs: &[Pair<D>],
    scratch: &[PairScratch],
    inp: &mut crate::lanes::Inputs,
) {
    use crate::lanes::{L, W};
    use std::array::from_fn;
    // (Called with batches of exactly `W`; the kernel refuses a batch of any other length.)
    let (Some(pairs), Some(scratch)) = (pairs.first_chunk::<W>(), scratch.first_chunk::<W>())
    else {
        return;
    };
    // Each quantity's lanes built in registers and stored whole (written lane by lane, the
    // kernel's vector loads of them waited for the stores to drain).
    let i: [usize; W] = from_fn(|l| pairs[l].i as usize);
    let j: [usize; W] = from_fn(|l| pairs[l].j as usize);
    let d1 = from_fn(|l| image::<D, PER>(&c.periodic, c.x[j[l]] - c.x[i[l]]));
    D::set_lane_motion(inp, &d1, &from_fn(|l| c.w[i[l]]), &from_fn(|l| c.w[j[l]]));
    inp.r1 = L(from_fn(|l| scratch[l].r1));
    if let [k] = c.coeffs {
        // One material: its coefficients in every lane, no look-up per automaton.
        (inp.gi, inp.gj) = (L([k.g; W]), L([k.g; W]));
        (inp.di, inp.dj) = (L([k.d; W]), L([k.d; W]));
        (inp.pmi, inp.pmj) = (L([k.pm; W]), L([k.pm; W]));
    } else {
        let ki: [&LawCoefficients; W] = from_fn(|l| &c.coeffs[c.mat[i[l]] as usize]);
        let kj: [&LawCoefficients; W] = from_fn(|l| &c.coeffs[c.mat[j[l]] as usize]);
        inp.gi = L(from_fn(|l| ki[l].g));
        inp.gj = L(from_fn(|l| kj[l].g));
        inp.di = L(from_fn(|l| ki[l].d));
        inp.dj = L(from_fn(|l| kj[l].d));
        inp.pmi = L(from_fn(|l| ki[l].pm));
        inp.pmj = L(from_fn(|l| kj[l].pm));
    }
    inp.dsmi = L(from_fn(|l| dsm[i[l]]));
    inp.dsmj = L(from_fn(|l| dsm[j[l]]));
    if c.law.damping > 0.0 {
        let m = c.mass;
        inp.mr = L(from_fn(|l| m[i[l]] * m[j[l]] / (m[i[l]] + m[j[l]])));
    }
}

/// Pairs per chunk of the energy reduction: fixed, so sums are the same for any thread count.
const CHUNK: usize = 2048;

/// Automata per chunk of the radial return (fixed: its dissipation sums the same for any thread
/// count).
const RETURN_CHUNK: usize = 1024;

/// A quiet automaton whose partners are not all quiet yet looks at them again every this many
/// steps (sleeping regions).
const SLEEP_CHECK: u32 = 16;

/// Automata per chunk of the kick and the drift.
const KICK_CHUNK: usize = 2048;

/// An optional per-automaton array in chunks of `size`, or `None` for every chunk: to zip with
/// the other arrays of a chunked loop over the automata (which sets the number of chunks).
fn opt_chunks<T>(v: Option<&mut [T]>, size: usize) -> impl Iterator<Item = Option<&mut [T]>> {
    v.into_iter()
        .flat_map(move |v| v.chunks_mut(size))
        .map(Some)
        .chain(std::iter::repeat_with(|| None))
}

/// [`opt_chunks`] for the pool: `n` values (the length of the arrays it is zipped with).
fn opt_par_chunks<T: Send>(
    v: Option<&mut [T]>,
    n: usize,
    size: usize,
) -> impl IndexedParallelIterator<Item = Option<&mut [T]>> {
    match v {
        Some(v) => rayon::iter::Either::Left(v.par_chunks_mut(size).map(Some)),
        None => rayon::iter::Either::Right((0..n.div_ceil(size)).into_par_iter().map(|_| None)),
    }
}

/// Merge the candidates `fresh` of a neighbour rebuild into the pair list `pairs`, both sorted
/// by `(i, j)`, in place: bonded pairs stay, old contacts and candidates stay (with their
/// history) if they are candidates again and go otherwise, new candidates come in. `fresh` is
/// left with the new ones.
fn merge_pairs<D: Dim>(pairs: &mut Vec<Pair<D>>, fresh: &mut Vec<Pair<D>>) {
    let key = |p: &Pair<D>| ((p.i as u64) << 32) | p.j as u64;
    // Compact both lists forward: drop the old unbonded pairs that are not candidates any
    // more, and the candidates that are already pairs.
    let (mut w, mut wf, mut b) = (0, 0, 0);
    for a in 0..pairs.len() {
        let ka = key(&pairs[a]);
        while b < fresh.len() && key(&fresh[b]) < ka {
            fresh[wf] = fresh[b];
            wf += 1;
            b += 1;
        }
        let again = b < fresh.len() && key(&fresh[b]) == ka;
        if again {
            b += 1;
        }
        if again || pairs[a].is_bonded() {
            pairs[w] = pairs[a];
            w += 1;
        }
    }
    while b < fresh.len() {
        fresh[wf] = fresh[b];
        wf += 1;
        b += 1;
    }
    pairs.truncate(w);
    fresh.truncate(wf);
    // Merge from the back (the keys are disjoint now).
    let Some(&filler) = fresh.first() else {
        return;
    };
    pairs.resize(w + wf, filler);
    let (mut i, mut j, mut k) = (w, wf, w + wf);
    while j > 0 {
        k -= 1;
        if i > 0 && key(&pairs[i - 1]) > key(&fresh[j - 1]) {
            pairs[k] = pairs[i - 1];
            i -= 1;
        } else {
            pairs[k] = fresh[j - 1];
            j -= 1;
        }
    }
}

/// Reusable buffers of the step's chunked loops (one result per chunk, merged in chunk order):
/// a step allocates nothing once they have their size.
/// The neighbour rebuild's buffers too.
#[derive(Default)]
struct Workspace<D: Dim> {
    sums3: Vec<[f64; 3]>,
    sums5: Vec<[f64; 5]>,
    sums1: Vec<f64>,
    breaks: Vec<BreakChunk>,
    points: Vec<[f64; 3]>,
    row: Vec<u32>,
    fill: Vec<u32>,
    fresh: Vec<Pair<D>>,
    /// Per automaton: searched for new contact partners ([`Settings::search_exposed_only`]).
    exposed: Vec<bool>,
    /// Per pair: its two terms of the mean-stress predictor (the parallel step).
    terms: Vec<[f64; 2]>,
    /// Per material: the Drucker–Prager coefficients of bond breaking ([`BreakContext`]).
    criterion: Vec<[f64; 2]>,
    /// Per automaton `x`: the number of pairs whose first automaton is ≤ `x` ([`pair_blocks`];
    /// empty when the pairs are not sorted by (i, j)).
    block_end: Vec<u32>,
}

/// The stresses of a scene whose step does not read them (elastic, no finite-strain faces, no
/// sleeping regions): the step leaves them to be homogenized from the pairs when they are read
/// ([`Simulation::stresses`]), by the gather's operations in its order — bitwise what the step
/// would have computed. One buffer moves between the eager array, the spare and this step's
/// cache, so neither a step nor a read allocates once it has its size.
#[derive(Default)]
struct StressOnDemand {
    /// The step left the stresses to be computed when read (the eager array is not current).
    stale: bool,
    /// This step's stresses, once read.
    cache: std::sync::OnceLock<Vec<Sym3>>,
    /// The buffer the next read computes into.
    spare: std::sync::Mutex<Vec<Sym3>>,
}

/// For pairs sorted by (i, j) with `i < j`, `out[x]` = the number of pairs whose first automaton
/// is ≤ `x`, for `n` automata: every pair that touches `x` lies below it. Left empty when the
/// pairs are not so sorted (the sequential step then runs its passes one after the other).
fn pair_blocks<D: Dim>(pairs: &[Pair<D>], n: usize, out: &mut Vec<u32>) {
    out.clear();
    let sorted = pairs
        .windows(2)
        .all(|w| (w[0].i, w[0].j) < (w[1].i, w[1].j))
        && pairs.iter().all(|p| p.i < p.j && (p.j as usize) < n);
    if !sorted {
        return;
    }
    out.resize(n, 0);
    for p in pairs {
        out[p.i as usize] += 1;
    }
    for x in 1..n {
        out[x] += out[x - 1];
    }
}

/// The partners of automaton `k` over its pairs, in adjacency order.
fn partners<'a, D: Dim>(
    adj: &'a [u32],
    start: &[u32],
    pairs: &'a [Pair<D>],
    k: usize,
) -> impl Iterator<Item = usize> + 'a {
    adj[start[k] as usize..start[k + 1] as usize]
        .iter()
        .map(move |&e| {
            let p = &pairs[(e >> 1) as usize];
            (if e & 1 == 0 { p.j } else { p.i }) as usize
        })
}

/// Whether the contact stress `c` (Pa) reaches the Drucker–Prager criterion
/// `σ_eq = ½(a+1) σ_int + (3/2)(a−1) σ_m ≥ σ_c`, with `k = [½(a+1), (3/2)(a−1)]` and σ_c (Pa).
///
/// `σ_int = √J`, `J = (3/2) s:s`. Most bonds are far below the criterion: when `½(a+1)√J` stays
/// below `σ_c − (3/2)(a−1)σ_m` by a relative margin (1e-8) far above the rounding of either side
/// (squared, without the square root), the root could not reach it — so the decision is bitwise
/// that of `k₀ σ_int + k₁ σ_m ≥ σ_c` evaluated in full, which is what is computed otherwise.
#[inline(always)]
fn drucker_prager_reached(c: &Sym3, k: [f64; 2], sigma_c: f64) -> bool {
    let y = k[1] * c.mean();
    let jv = 1.5 * c.deviator().ddot_self();
    let room = sigma_c - y;
    let below = room > 1e-6 * y.abs() && k[0] * k[0] * jv < room * room * (1.0 - 1e-8);
    !below && k[0] * jv.sqrt() + y >= sigma_c
}

/// What bond breaking and bond formation read of the automata in one step.
struct BreakContext<'a, D: Dim> {
    stress: &'a [Sym3],
    materials: &'a [Material],
    material: &'a [u16],
    motion: &'a [PairMotion<D>],
    w: &'a [D::Angular],
    plastic: Option<&'a PlasticState>,
    thickness: f64,
    dt: f64,
    /// Number of the step being taken and the time at its end (s), for the events.
    step: u64,
    time: f64,
    /// Sleep flags of the step ([`SleepState::view`]).
    sleep: Option<&'a [u8]>,
    /// Per material, the Drucker–Prager coefficients `[½(a+1), (3/2)(a−1)]`, `a = σ_c/σ_t`
    /// (0 for a material without fracture).
    criterion: &'a [[f64; 2]],
}

/// One chunk's share of bond breaking and formation.
#[derive(Default)]
struct BreakChunk {
    /// Work taken back from `stored` (J).
    back: f64,
    broken: u64,
    formed: u64,
    events: Vec<BondEvent>,
}

impl<D: Dim> BreakContext<'_, D> {
    fn event(&self, p: &Pair<D>, kind: EventKind) -> BondEvent {
        BondEvent {
            step: self.step,
            time: self.time,
            i: p.i,
            j: p.j,
            kind,
        }
    }

    /// Breaking of bond `k` (or formation, for a contact).
    #[inline]
    fn pair(&self, k: usize, pk: &mut Pair<D>, out: &mut BreakChunk) {
        if !pk.crack && !crate::sleep::active(self.sleep, pk.i, pk.j) {
            // Both ends asleep: no stress or plastic work changed (a running crack still grows).
            return;
        }
        if pk.kind == PairKind::Contact {
            self.weld(pk, out);
            return;
        }
        if pk.kind != PairKind::Bonded {
            return;
        }
        let (i, j) = (pk.i as usize, pk.j as usize);
        let (ki, kj) = (self.material[i] as usize, self.material[j] as usize);
        let (fr, kf) = match (&self.materials[ki].fracture, &self.materials[kj].fracture) {
            (Some(a), Some(b)) => {
                if a.tensile <= b.tensile {
                    (a, self.criterion[ki])
                } else {
                    (b, self.criterion[kj])
                }
            }
            (Some(a), None) => (a, self.criterion[ki]),
            (None, Some(b)) => (b, self.criterion[kj]),
            (None, None) => return,
        };
        let r = pk.r;
        let sc = self.stress[i]
            .scale(pk.q_ji() / r)
            .add(&self.stress[j].scale(pk.q_ij / r));
        // The face carries the bonded part's own specific forces (the bridge that breaks).
        let tp = pk.n * pk.sigma_mean() + pk.tau_mean();
        let diff = tp - D::tensor_dot(&sc, &pk.n);
        let mut c = sc;
        D::add_sym_outer(&mut c, 2.0, &diff, &pk.n);
        D::add_sym_outer(&mut c, -diff.dot(&pk.n), &pk.n, &pk.n);
        let over = drucker_prager_reached(&c, kf, fr.compressive);
        if !over && !pk.crack && pk.aux != 0.0 {
            // Nothing changes (no breaking step, no running crack, not fully broken).
            return;
        }
        let p = *pk;
        let mut q = p;
        let before = q.aux;
        match fr.law {
            BreakLaw::Instantaneous => {
                if over {
                    q.aux = 0.0;
                }
            }
            BreakLaw::Stable { rate } => {
                if over {
                    q.aux = (q.aux - rate * self.motion[k].deq).max(0.0);
                }
            }
            BreakLaw::Unstable { crack_speed } => {
                if over {
                    q.crack = true;
                }
                if q.crack {
                    let l = if D::N == 2 {
                        q.area / self.thickness
                    } else {
                        q.area.sqrt()
                    };
                    q.aux = (q.aux - crack_speed / l * self.dt).max(0.0);
                }
            }
        }
        if q.aux != before && before == 1.0 || q.aux == 0.0 {
            // Mode by the stress triaxiality η = σ_m/σ_int of the contact: uniaxial
            // tension has η = 1/3, pure shear 0, uniaxial compression −1/3; split halfway.
            let eta = c.mean() / c.von_mises().max(1e-300);
            let mode = if eta > 1.0 / 6.0 {
                BreakMode::Tension
            } else if eta < -1.0 / 6.0 {
                BreakMode::Compression
            } else {
                BreakMode::Shear
            };
            if before == 1.0 && q.aux < 1.0 {
                out.events
                    .push(self.event(&p, EventKind::BreakStarted(mode)));
            }
            if q.aux == 0.0 {
                out.events.push(self.event(&p, EventKind::Broken(mode)));
                out.broken += 1;
                // Fully broken: a contact if compressed, otherwise a candidate.
                q.aux = 0.0;
                q.crack = false;
                q.moment = D::Angular::default();
                if q.sigma_mean() < 0.0 {
                    q.kind = PairKind::Contact;
                } else {
                    q.kind = PairKind::Open;
                    q.reset_stress();
                }
            }
        }
        if q.aux != before {
            let (wn0, wt0) = p.weights();
            let (wn1, wt1) = q.weights();
            let m = &self.motion[k];
            out.back += 0.5
                * p.area
                * ((wn0 * p.sigma_mean() - wn1 * q.sigma_mean()) * m.dr
                    + (p.tau_mean() * wt0 - q.tau_mean() * wt1).dot(&m.dut));
            // The moment of resistance to rotation, dropped on a full break: its work was
            // booked as −(M₀ + M₁)·Δφ/2 with Δφ = (ω_i − ω_j)Δt at mid-step.
            let dphi = (self.w[i] - self.w[j]) * self.dt;
            out.back -= 0.5 * (p.moment - q.moment).dot(&dphi);
        }
        *pk = q;
    }

    /// Bond formation (formulation §6): an unbonded pair compressed to yield (`|σ̄| ≥ σ_Y` of
    /// the weaker side) accumulates the mean plastic work density of its two automata; at the
    /// bond energy `W_b` it becomes a bond with its current (compressive) forces, free to carry
    /// tension.
    #[inline]
    fn weld(&self, p: &mut Pair<D>, out: &mut BreakChunk) {
        let Some(pl) = self.plastic else {
            return;
        };
        let (i, j) = (p.i as usize, p.j as usize);
        let (mi, mj) = (
            &self.materials[self.material[i] as usize],
            &self.materials[self.material[j] as usize],
        );
        let (Some(wi), Some(wj)) = (mi.bond_energy, mj.bond_energy) else {
            return;
        };
        let yield_of = |m: &Material, e: f64| {
            m.plasticity
                .as_ref()
                .map(|pp| pp.hardening.yield_stress(e))
                .unwrap_or(f64::INFINITY)
        };
        let sy = yield_of(mi, pl.ep[i]).min(yield_of(mj, pl.ep[j]));
        let s = p.sigma_mean();
        if s < 0.0 && -s >= sy {
            p.aux += 0.5 * (pl.dwp[i] + pl.dwp[j]);
            if p.aux >= wi.max(wj) {
                p.kind = PairKind::Bonded;
                p.aux = 1.0;
                p.crack = false;
                p.moment = D::Angular::default();
                out.formed += 1;
                out.events.push(self.event(p, EventKind::Bonded));
            }
        }
    }
}

/// A running simulation of a scene.
pub struct Simulation<D: Dim> {
    // Scene data.
    materials: Vec<Material>,
    coeffs: Vec<LawCoefficients>,
    bodies: Vec<String>,
    groups: Vec<(String, Vec<u32>)>,
    periodic: [Option<PeriodicAxis>; 3],
    plane: PlaneMode,
    thickness: f64,
    settings: Settings,
    // Automata (structure of arrays).
    x: Vec<D::Vector>,
    x_ref: Vec<D::Vector>,
    v: Vec<D::Vector>,
    f: Vec<D::Vector>,
    rot: Vec<D::Rotation>,
    w: Vec<D::Angular>,
    torque: Vec<D::Angular>,
    inv_mass: Vec<f64>,
    mass: Vec<f64>,
    inertia: Vec<f64>,
    volume: Vec<f64>,
    diameter: Vec<f64>,
    face_area: Vec<f64>,
    packing: Vec<crate::packing::Packing>,
    material: Vec<u16>,
    body: Vec<u16>,
    /// Index of each automaton in the scene it was built from (changed by
    /// [`Simulation::reorder`]).
    scene_index: Vec<u32>,
    stress: Vec<Sym3>,
    szz: Vec<f64>,
    dsm: Vec<f64>,
    kind: Vec<u8>,
    f_ext: Vec<D::Vector>,
    /// Forces of an external field ([`Simulation::step_with`]), recomputed every step (N).
    f_field: Vec<D::Vector>,
    plastic: Option<PlasticState>,
    faces: Option<FaceState<D>>,
    /// Dissipated energy per automaton since the last drain, for a thermal model; allocated
    /// only when one asks for it ([`Simulation::enable_heat_sources`]).
    heat: Option<HeatSources>,
    face_kin: Vec<(Kinematics<D>, f64, f64)>,
    fracture: bool,
    events: Vec<BondEvent>,
    broken: u64,
    formed: u64,
    // Pairs.
    pairs: Vec<Pair<D>>,
    scratch: Vec<PairScratch>,
    /// The new separation vector of each pair (m), kept only in finite-strain scenes.
    face_d1: Vec<D::Vector>,
    motion: Vec<PairMotion<D>>,
    adj_start: Vec<u32>,
    adj: Vec<u32>,
    // Neighbour search.
    grid: CellGrid,
    x_build: Vec<D::Vector>,
    max_disp2: f64,
    rebuilds: u64,
    /// The box automata may not leave (m): the scene's bounding box at creation grown on every
    /// side by its largest extent or 100 automaton sizes, whichever is larger.
    domain: [[f64; 3]; 2],
    // Boundary conditions.
    motions: Vec<MotionGroup<D>>,
    forces: Vec<(Vec<u32>, D::Vector)>,
    // Clock.
    time: f64,
    steps: u64,
    dt: f64,
    critical: Option<CriticalStep>,
    ledger: EnergyLedger,
    reaction_work: f64,
    cell_deformed: bool,
    times: StageTimes,
    ws: Workspace<D>,
    /// The stresses when the step leaves them to be computed on demand.
    on_demand: StressOnDemand,
    /// Sleeping regions ([`Settings::sleep`]); `None` when off.
    sleep: Option<SleepState>,
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
}

impl<D: Dim> Simulation<D> {
    /// Start a simulation of `scene`. Computes the critical time step of the scene (formulation §7)
    /// and refuses a user step above it.
    pub fn new(scene: Scene<D>, settings: Settings) -> Result<Self> {
        D::new_simulation(scene, settings)
    }

    fn new_impl(scene: Scene<D>, settings: Settings) -> Result<Self> {
        let mut sim = Self::unchecked(scene, settings)?;
        let mut crit = crate::timestep::scene_critical_step(&sim)?;
        if sim.settings.mass_scaling != 1.0 {
            crit.dt *= sim.settings.mass_scaling.sqrt();
            crit.mode = format!("{}, mass scaled ×{}", crit.mode, sim.settings.mass_scaling);
        }
        let dt = match sim.settings.dt {
            Some(dt) => {
                if dt > crit.dt && !sim.settings.allow_supercritical {
                    return Err(McaError::StepTooLarge {
                        dt,
                        critical: crit.dt,
                        mode: crit.mode.clone(),
                        fraction: Settings::default().step_fraction,
                    });
                }
                dt
            }
            None => sim.settings.step_fraction * crit.dt,
        };
        sim.dt = dt;
        sim.critical = Some(crit);
        Ok(sim)
    }

    /// Build without computing the critical step (used by the critical-step probe itself).
    pub(crate) fn unchecked(scene: Scene<D>, settings: Settings) -> Result<Self> {
        D::unchecked_simulation(scene, settings)
    }

    fn unchecked_impl(scene: Scene<D>, settings: Settings) -> Result<Self> {
        settings.validate()?;
        for m in &scene.materials {
            Material::from_k_g(&m.name, m.bulk, m.shear, m.density)?;
            if let Some(p) = &m.plasticity {
                p.hardening.validate()?;
            }
            if let Some(f) = &m.fracture {
                crate::material::Fracture::new(f.tensile, f.compressive, f.law)?;
            }
            if let Some(w) = m.bond_energy {
                if !(w.is_finite() && w >= 0.0) {
                    return Err(McaError::OutOfRange {
                        name: "bond energy W_b (J/m³)",
                        value: w,
                        allowed: "finite and ≥ 0",
                    });
                }
                if m.plasticity.is_none() {
                    return Err(McaError::Invalid(format!(
                        "material '{}': bond formation needs plasticity (the bond forms from plastic work)",
                        m.name
                    )));
                }
            }
        }
        let n = scene.sites.len();
        let plane = scene.plane;
        let coeffs: Vec<LawCoefficients> = scene
            .materials
            .iter()
            .map(|m| LawCoefficients::new(m, D::N, plane))
            .collect();
        let mut x = Vec::with_capacity(n);
        let mut mass = Vec::with_capacity(n);
        let mut inertia = Vec::with_capacity(n);
        for s in &scene.sites {
            x.push(D::vec(s.x));
            let m =
                scene.materials[s.material.0 as usize].density * s.volume * settings.mass_scaling;
            mass.push(m);
            inertia.push(s.inertia_factor * m * s.diameter * s.diameter);
        }
        let track_zz = D::N == 2 && plane == PlaneMode::Strain;
        let pool = make_pool(settings.parallelism)?;
        let finite_strain = settings.finite_strain;
        let mut sim = Simulation {
            materials: scene.materials.clone(),
            coeffs,
            bodies: scene.bodies.clone(),
            groups: scene.groups.clone(),
            periodic: scene.periodic,
            plane,
            thickness: scene.thickness,
            settings,
            x_ref: x.clone(),
            x_build: x.clone(),
            x,
            v: vec![D::zero(); n],
            f: vec![D::zero(); n],
            rot: vec![D::rot_identity(); n],
            w: vec![D::Angular::default(); n],
            torque: vec![D::Angular::default(); n],
            inv_mass: mass.iter().map(|m| 1.0 / m).collect(),
            mass,
            inertia,
            volume: scene.sites.iter().map(|s| s.volume).collect(),
            diameter: scene.sites.iter().map(|s| s.diameter).collect(),
            face_area: scene.sites.iter().map(|s| s.face_area).collect(),
            packing: scene.sites.iter().map(|s| s.packing).collect(),
            material: scene.sites.iter().map(|s| s.material.0).collect(),
            body: scene.sites.iter().map(|s| s.body.0).collect(),
            scene_index: (0..n as u32).collect(),
            stress: vec![Sym3::default(); n],
            szz: if track_zz { vec![0.0; n] } else { Vec::new() },
            dsm: vec![0.0; n],
            kind: vec![FREE; n],
            f_ext: Vec::new(),
            f_field: Vec::new(),
            plastic: if scene.materials.iter().any(|m| m.plasticity.is_some()) {
                Some(PlasticState {
                    ep: vec![0.0; n],
                    wp: vec![0.0; n],
                    dwp: vec![0.0; n],
                    alpha: vec![1.0; n],
                    beta: vec![0.0; n],
                    temperature: Vec::new(),
                    dissipated: 0.0,
                })
            } else {
                None
            },
            faces: if finite_strain && scene.materials.iter().any(|m| m.plasticity.is_some()) {
                Some(FaceState::default())
            } else {
                None
            },
            face_kin: Vec::new(),
            fracture: scene
                .materials
                .iter()
                .any(|m| m.fracture.is_some() || m.bond_energy.is_some()),
            events: Vec::new(),
            broken: 0,
            formed: 0,
            pairs: Vec::new(),
            heat: None,
            scratch: Vec::new(),
            face_d1: Vec::new(),
            motion: Vec::new(),
            adj_start: Vec::new(),
            adj: Vec::new(),
            grid: CellGrid::default(),
            max_disp2: 0.0,
            rebuilds: 0,
            domain: [[f64::NEG_INFINITY; 3], [f64::INFINITY; 3]],
            motions: Vec::new(),
            forces: Vec::new(),
            time: 0.0,
            steps: 0,
            dt: 0.0,
            critical: None,
            ledger: EnergyLedger::default(),
            reaction_work: 0.0,
            cell_deformed: false,
            times: StageTimes::default(),
            ws: Workspace::default(),
            on_demand: StressOnDemand::default(),
            sleep: None,
            pool,
        };
        if sim.settings.sleep.is_some() {
            sim.sleep = Some(SleepState::new(n));
        }
        sim.set_domain();
        let mut pairs = Vec::with_capacity(scene.bonds.len());
        for b in &scene.bonds {
            let d: D::Vector = sim.separation(b.i as usize, b.j as usize);
            let r = d.norm2().sqrt();
            pairs.push(Pair::new(
                b.i,
                b.j,
                PairKind::Bonded,
                d * (1.0 / r),
                r,
                sim.diameter[b.i as usize],
                sim.diameter[b.j as usize],
                b.area,
            ));
        }
        sim.pairs = pairs;
        if let Some(f) = sim.faces.as_mut() {
            // Mark the first build: faces come from the reference bonds.
            f.pairs.clear();
        }
        // The contact search reads the bonded pairs from the adjacency lists.
        sim.rebuild_adjacency();
        sim.rebuild_contacts();
        if sim.faces.is_some() {
            sim.init_faces();
        }
        Ok(sim)
    }

    // ----- geometry helpers -------------------------------------------------------------

    #[inline(always)]
    fn min_image(periodic: &[Option<PeriodicAxis>; 3], mut d: D::Vector) -> D::Vector {
        for k in 0..D::N {
            if let Some(p) = periodic[k] {
                d[k] -= p.length * (d[k] / p.length).round();
            }
        }
        d
    }

    /// Separation `x_j − x_i` (m), minimum image on periodic axes.
    pub fn separation(&self, i: usize, j: usize) -> D::Vector {
        Self::min_image(&self.periodic, self.x[j] - self.x[i])
    }

    fn skin_length(&self) -> f64 {
        self.settings.skin * self.diameter.iter().cloned().fold(0.0, f64::max)
    }

    /// Rebuild the list of contact candidates (automata closer than the contact distance plus the
    /// skin that are not bonded), keeping the history of contacts that persist.
    fn rebuild_contacts(&mut self) {
        D::rebuild_contacts(self)
    }

    fn rebuild_contacts_impl(&mut self) {
        let t0 = Instant::now();
        let n = self.x.len();
        let skin = self.skin_length();
        let dmax = self.diameter.iter().cloned().fold(0.0, f64::max);
        // (Buffers from the workspace: a rebuild allocates nothing once they have their size.)
        let mut pts = std::mem::take(&mut self.ws.points);
        pts.clear();
        pts.extend(self.x.iter().map(|p| D::to3(p)));
        self.grid.build(&pts, dmax + skin, D::N, &self.periodic);
        self.ws.points = pts;
        // Bonded neighbours are excluded: the bonded partners j > i of i, from the adjacency
        // lists (the pair list's membership changes only here).
        let (adj, start, pairs) = (&self.adj, &self.adj_start, &self.pairs);
        let bonded_to = |i: usize, j: u32| {
            adj[start[i] as usize..start[i + 1] as usize]
                .iter()
                .any(|&e| {
                    let p = &pairs[(e >> 1) as usize];
                    e & 1 == 0 && p.j == j && p.is_bonded()
                })
        };
        let mut fresh = std::mem::take(&mut self.ws.fresh);
        fresh.clear();
        let mut row = std::mem::take(&mut self.ws.row);
        // Who is searched around: everyone, or (`search_exposed_only`) the automata with fewer
        // intact bonds than their lattice's coordination. A pair is a candidate when either end
        // is searched; it is collected once, from its lower searched end.
        let mut exposed = std::mem::take(&mut self.ws.exposed);
        exposed.clear();
        let selective = self.settings.search_exposed_only;
        if selective {
            exposed.extend((0..n).map(|i| {
                let bonds = adj[start[i] as usize..start[i + 1] as usize]
                    .iter()
                    .filter(|&&e| pairs[(e >> 1) as usize].is_bonded())
                    .count();
                bonds < self.packing[i].coordination()
            }));
        }
        let mut sorted = true;
        for i in 0..n {
            if selective && !exposed[i] {
                continue;
            }
            row.clear();
            let xi = self.x[i];
            let di = self.diameter[i];
            let per = self.periodic;
            let x = &self.x;
            let diam = &self.diameter;
            let ex = &exposed;
            self.grid.for_each_near(i, D::N, &per, |j| {
                // Above i: found here. Below i: found here only if j is not searched itself.
                let take = j > i || (selective && j < i && !ex[j]);
                if take {
                    let (a, b) = (i.min(j), i.max(j));
                    if !bonded_to(a, b as u32) {
                        let d = Self::min_image(&per, x[j] - xi);
                        let rc = 0.5 * (di + diam[j]) + skin;
                        if d.norm2() < rc * rc {
                            row.push(j as u32);
                        }
                    }
                }
            });
            row.sort_unstable();
            for &j in &row {
                let (a, b) = (i.min(j as usize), i.max(j as usize));
                if a < i {
                    sorted = false;
                }
                let d = self.separation(a, b);
                let r = d.norm2().sqrt();
                fresh.push(Pair::new(
                    a as u32,
                    b as u32,
                    PairKind::Open,
                    d * (1.0 / r),
                    r,
                    self.diameter[a],
                    self.diameter[b],
                    self.face_area[a].min(self.face_area[b]),
                ));
            }
        }
        self.ws.exposed = exposed;
        if !sorted {
            fresh.sort_unstable_by_key(|p| ((p.i as u64) << 32) | p.j as u64);
        }
        // Merge: bonded pairs stay; contacts that persist keep their history.
        self.ws.row = row;
        if self.faces.is_none() {
            merge_pairs(&mut self.pairs, &mut fresh);
        } else {
            let old_kept = std::mem::take(&mut self.pairs);
            let key = |p: &Pair<D>| ((p.i as u64) << 32) | p.j as u64;
            let mut merged = Vec::with_capacity(old_kept.len() + fresh.len());
            let (mut a, mut b) = (0, 0);
            let old_faces = self.faces.as_mut().map(|f| std::mem::take(&mut f.pairs));
            let mut faces = Vec::new();
            let contact_face = |p: &Pair<D>| FacePair::contact(p.n * p.r, p.area);
            while a < old_kept.len() || b < fresh.len() {
                let ka = old_kept.get(a).map(key).unwrap_or(u64::MAX);
                let kb = fresh.get(b).map(key).unwrap_or(u64::MAX);
                if ka < kb {
                    if old_kept[a].is_bonded() {
                        merged.push(old_kept[a]);
                        if let Some(fp) = old_faces.as_ref().and_then(|o| o.get(a)) {
                            faces.push(*fp);
                        }
                    }
                    a += 1;
                } else if kb < ka {
                    merged.push(fresh[b]);
                    faces.push(contact_face(&fresh[b]));
                    b += 1;
                } else {
                    merged.push(old_kept[a]);
                    if let Some(fp) = old_faces.as_ref().and_then(|o| o.get(a)) {
                        faces.push(*fp);
                    }
                    a += 1;
                    b += 1;
                }
            }
            self.pairs = merged;
            if let Some(f) = self.faces.as_mut() {
                if old_faces.as_ref().is_some_and(|o| o.is_empty()) && !old_kept.is_empty() {
                    // First build: faces of the bonds from their reference geometry.
                    faces = self
                        .pairs
                        .iter()
                        .map(|p| {
                            if p.is_bonded() {
                                FacePair::bonded(p.n * p.r, p.area)
                            } else {
                                contact_face(p)
                            }
                        })
                        .collect();
                }
                f.pairs = faces;
            }
        }
        self.ws.fresh = fresh;
        self.rebuild_adjacency();
        if let Some(sl) = self.sleep.as_mut() {
            sl.relive_all(self.pairs.iter().map(|p| (p.i, p.j)));
            sl.all_pairs = true;
        }
        self.x_build.clone_from(&self.x);
        self.max_disp2 = 0.0;
        self.rebuilds += 1;
        self.times.neighbours += t0.elapsed().as_secs_f64();
    }

    /// Renumber the automata along a Morton (Z-order) curve of their present positions, on
    /// cells one automaton size wide, so that automata close in space are close in memory
    /// (formulation-neutral: the state is the same, only its numbering and the order of the
    /// floating-point sums change). Returns the permutation applied, for the caller's own
    /// per-automaton arrays ([`Permutation::apply`]). Deterministic: it depends on the
    /// positions only. See [`Simulation::permute`] for what follows the automata.
    ///
    /// When it pays: the step reads both automata of every pair, and a scene whose numbering
    /// is scattered in space (assembled from points, or stirred for long) misses the cache on
    /// those reads; lattice packings are built in an order that is already local (docs/
    /// performance.md, *Spatial ordering*, measures both).
    pub fn reorder(&mut self) -> Result<Permutation> {
        let pts: Vec<[f64; 3]> = self.x.iter().map(|p| D::to3(p)).collect();
        let cell = self.diameter.iter().cloned().fold(0.0, f64::max);
        let perm = Permutation::morton(&pts, cell, D::N)?;
        self.permute(&perm)?;
        Ok(perm)
    }

    /// Renumber the automata by `p` (automaton `p.order()[k]` becomes automaton `k`). Every
    /// per-automaton array moves with its automaton, pairs are renumbered (a pair whose ends
    /// change their order is stored from the other end, with its history converted: see
    /// [`Pair::flipped`]) and sorted again, groups, prescribed motions, applied forces and the
    /// bond event record name the new indices, [`Simulation::scene_indices`] keeps the scene's
    /// numbering, and the contact candidates are searched again. Between two steps only; arrays
    /// the caller keeps per automaton must be reordered by the caller with the same `p`.
    pub fn permute(&mut self, p: &Permutation) -> Result<()> {
        let n = self.x.len();
        if p.len() != n {
            return Err(McaError::Invalid(format!(
                "a permutation of {} automata applied to a simulation of {n}",
                p.len()
            )));
        }
        if p.is_identity() {
            return Ok(());
        }
        // Stresses left to be computed from the pairs: computed before the pairs move.
        self.settle_stresses();
        // Every field is named, so that a new one cannot be forgotten here.
        let Simulation {
            materials: _,
            coeffs: _,
            bodies: _,
            groups,
            periodic: _,
            plane: _,
            thickness: _,
            settings: _,
            x,
            x_ref,
            v,
            f,
            rot,
            w,
            torque,
            inv_mass,
            mass,
            inertia,
            volume,
            diameter,
            face_area,
            packing,
            material,
            body,
            scene_index,
            stress,
            szz,
            dsm,
            kind,
            f_ext,
            f_field,
            plastic,
            faces,
            heat,
            face_kin,
            fracture: _,
            events,
            broken: _,
            formed: _,
            pairs,
            scratch,
            face_d1,
            motion,
            adj_start: _,
            adj: _,
            grid: _,
            x_build,
            max_disp2: _,
            rebuilds: _,
            domain: _,
            motions,
            forces,
            time: _,
            steps: _,
            dt: _,
            critical: _,
            ledger: _,
            reaction_work: _,
            cell_deformed: _,
            times: _,
            ws: _,
            on_demand: _,
            sleep,
            pool: _,
        } = self;
        p.gather(x);
        p.gather(x_ref);
        p.gather(v);
        p.gather(f);
        p.gather(rot);
        p.gather(w);
        p.gather(torque);
        p.gather(inv_mass);
        p.gather(mass);
        p.gather(inertia);
        p.gather(volume);
        p.gather(diameter);
        p.gather(face_area);
        p.gather(packing);
        p.gather(material);
        p.gather(body);
        p.gather(scene_index);
        p.gather(stress);
        p.gather(szz);
        p.gather(dsm);
        p.gather(kind);
        p.gather(f_ext);
        p.gather(f_field);
        p.gather(x_build);
        if let Some(ps) = plastic.as_mut() {
            p.gather(&mut ps.ep);
            p.gather(&mut ps.wp);
            p.gather(&mut ps.dwp);
            p.gather(&mut ps.alpha);
            p.gather(&mut ps.beta);
            p.gather(&mut ps.temperature);
        }
        if let Some(h) = heat.as_mut() {
            p.gather(&mut h.plastic);
            p.gather(&mut h.dissipated);
        }
        if let Some(sl) = sleep.as_mut() {
            p.gather(&mut sl.flags);
            p.gather(&mut sl.quiet);
            p.gather(&mut sl.load0);
            p.gather(&mut sl.drift);
        }
        for (_, members) in groups.iter_mut() {
            p.renumber(members)?;
        }
        for g in motions.iter_mut() {
            p.renumber(&mut g.members)?;
        }
        for (members, _) in forces.iter_mut() {
            p.renumber(members)?;
        }
        let rank = p.rank();
        for e in events.iter_mut() {
            let (i, j) = (rank[e.i as usize], rank[e.j as usize]);
            (e.i, e.j) = (i.min(j), i.max(j));
        }
        // Pairs: renumber, store each from its lower end, sort by (i, j) again. Per-pair arrays
        // aligned with the list follow; the ones rebuilt every step are emptied.
        let mut flipped = vec![false; pairs.len()];
        for (q, fl) in pairs.iter_mut().zip(flipped.iter_mut()) {
            let (i, j) = (rank[q.i as usize], rank[q.j as usize]);
            q.i = i;
            q.j = j;
            if i > j {
                *q = q.flipped();
                *fl = true;
            }
        }
        for (m, &fl) in motion.iter_mut().zip(&flipped) {
            if fl {
                m.dut = -m.dut;
            }
        }
        if let Some(fs) = faces.as_mut() {
            for (q, &fl) in fs.pairs.iter_mut().zip(&flipped) {
                if fl {
                    q.d_ref = -q.d_ref;
                    q.b_prev = -q.b_prev;
                }
            }
        }
        let mut by_key: Vec<u32> = (0..pairs.len() as u32).collect();
        by_key.sort_unstable_by_key(|&k| {
            let q = &pairs[k as usize];
            ((q.i as u64) << 32) | q.j as u64
        });
        let pair_order = Permutation::from_order(by_key)?;
        pair_order.gather(pairs);
        pair_order.gather(scratch);
        pair_order.gather(motion);
        if let Some(fs) = faces.as_mut() {
            pair_order.gather(&mut fs.pairs);
            p.gather(&mut fs.a_inv);
            p.gather(&mut fs.f_prev);
            p.gather(&mut fs.f_now);
            p.gather(&mut fs.deps);
            p.gather(&mut fs.omega0);
        }
        face_kin.clear();
        face_d1.clear();
        // The adjacency (which the search reads the bonded partners from) and the grid name
        // automata: rebuild both.
        self.rebuild_adjacency();
        self.rebuild_contacts();
        Ok(())
    }

    /// Index of each automaton in the scene it was built from: the identity until
    /// [`Simulation::reorder`] or [`Simulation::permute`] renumbers the automata.
    pub fn scene_indices(&self) -> &[u32] {
        &self.scene_index
    }

    fn rebuild_adjacency(&mut self) {
        let n = self.x.len();
        let count = &mut self.adj_start;
        count.clear();
        count.resize(n + 1, 0);
        for p in &self.pairs {
            count[p.i as usize + 1] += 1;
            count[p.j as usize + 1] += 1;
        }
        for k in 0..n {
            count[k + 1] += count[k];
        }
        let fill = &mut self.ws.fill;
        fill.clone_from(count);
        let adj = &mut self.adj;
        adj.clear();
        adj.resize(2 * self.pairs.len(), 0);
        for (k, p) in self.pairs.iter().enumerate() {
            adj[fill[p.i as usize] as usize] = (k as u32) << 1;
            fill[p.i as usize] += 1;
            adj[fill[p.j as usize] as usize] = ((k as u32) << 1) | 1;
            fill[p.j as usize] += 1;
        }
        pair_blocks(&self.pairs, n, &mut self.ws.block_end);
        self.scratch
            .resize(self.pairs.len(), PairScratch::default());
        if self.plastic.is_some() || self.fracture || self.heat.is_some() {
            self.motion.resize(self.pairs.len(), PairMotion::default());
        }
    }

    // ----- the step ----------------------------------------------------------------------

    fn run<R: Send>(
        pool: &Option<std::sync::Arc<rayon::ThreadPool>>,
        f: impl FnOnce() -> R + Send,
    ) -> R {
        match pool {
            Some(p) => p.install(f),
            None => f(),
        }
    }

    /// Advance one time step.
    pub fn step(&mut self) -> Result<()> {
        self.step_inner(None)
    }

    /// One step with an external force field (a rigid tool, say): after the drift, `field`
    /// receives the time at the end of the step (s), the new positions (m), the half-step
    /// velocities (m/s) and a zeroed force per automaton (N) to fill. Its forces act like applied
    /// forces (their work is external work in the ledger) until the next call.
    pub fn step_with(&mut self, field: &mut ExternalField<'_, D>) -> Result<()> {
        if self.f_field.is_empty() {
            self.f_field = vec![D::zero(); self.x.len()];
        }
        self.step_inner(Some(field))
    }

    fn step_inner(&mut self, field: Option<&mut ExternalField<'_, D>>) -> Result<()> {
        // With a pool, each half of the step runs inside it (one hand-over to the pool per
        // half instead of one per stage; the stages' own `install` then runs in place). The
        // external field, the caller's closure, runs between them on the caller's thread.
        let pool = self.pool.clone();
        match &pool {
            Some(p) => p.install(|| D::step_motion(self))?,
            None => D::step_motion(self)?,
        }
        if let Some(f) = field {
            let dt = self.dt;
            self.f_field.fill(D::zero());
            f(self.time + dt, &self.x, &self.v, &mut self.f_field);
            if let Some(i) = self.f_field.iter().position(|f| !f.is_finite()) {
                return Err(McaError::Unstable {
                    step: self.steps + 1,
                    automaton: i,
                    quantity: "external field force (N)",
                    value: self.f_field[i].norm2().sqrt(),
                    cause: "the external field (tool) returned a non-finite force".into(),
                });
            }
        }
        match &pool {
            Some(p) => p.install(|| D::step_forces(self)),
            None => D::step_forces(self),
        }
    }

    /// The first half of a step: half kick, drift, the contact search when due.
    fn step_motion(&mut self) -> Result<()> {
        let dt = self.dt;
        let t0 = Instant::now();
        let (_, _, free_d2) = self.kick::<false, true>(0.5 * dt, dt);
        self.drift_groups(dt, free_d2);
        self.times.integrate += t0.elapsed().as_secs_f64();
        let skin = self.skin_length();
        if self.max_disp2 > 0.25 * skin * skin {
            self.rebuild_contacts();
            self.check_domain()?;
            self.check_overlaps()?;
        } else if self.steps % 64 == 63 {
            self.check_overlaps()?;
        }
        Ok(())
    }

    /// The second half of a step: forces, the second half kick, sleeping, the checks.
    fn step_forces(&mut self) -> Result<()> {
        let dt = self.dt;
        self.compute_forces(dt);
        let t1 = Instant::now();
        self.finish_motions();
        let (ke, f2, _) = self.kick::<true, false>(0.5 * dt, dt);
        let ts = Instant::now();
        let ke = ke + self.sleep_update();
        let t_sleep = ts.elapsed().as_secs_f64();
        self.times.sleep += t_sleep;
        self.times.integrate -= t_sleep;
        // Σ |F|²/m + |T|²/J over the free automata awake: summed by the kick, unless the sleep
        // pass has just changed who is awake.
        let f2 = if self.sleep.is_some() {
            self.force_norm2()
        } else {
            f2
        };
        self.ledger.verlet = -0.125 * dt * dt * f2;
        self.time += dt;
        self.steps += 1;
        self.ledger.kinetic = ke;
        self.times.integrate += t1.elapsed().as_secs_f64();
        if !ke.is_finite() {
            return Err(self.diagnose_nonfinite());
        }
        let scale = self.ledger.external.abs();
        // Round-off kinetic energy at the very start (contacts touching at zero overlap) is not
        // a runaway: the check starts above the energy of every automaton moving at 1 nm/s.
        // (Summed only when the cheap tests fire: not a pass over the automata every step.)
        if !self.cell_deformed
            && scale > 0.0
            && ke > 1e2 * scale
            && ke > 0.5e-18 * self.mass.iter().sum::<f64>()
        {
            let (i, v) = self.fastest();
            return Err(McaError::Unstable {
                step: self.steps,
                automaton: i,
                quantity: "speed (m/s)",
                value: v,
                cause: format!(
                    "runaway kinetic energy {ke:.3e} J against {scale:.3e} J of work put in; {}",
                    self.step_hint()
                ),
            });
        }
        Ok(())
    }

    /// The half kick a sleeper missed, given as it wakes: at rest it had `v_{n−½} = 0`, so
    /// velocity Verlet's `v_n = F_n Δt/(2m)` (and the spin alike), the state of an automaton
    /// that has been at rest under its load. Returns the kinetic energy it adds and the work of
    /// the applied and field forces in it (J).
    fn wake_kick(&mut self, i: usize) -> (f64, f64) {
        let h = 0.5 * self.dt;
        let mut fe = D::zero();
        if !self.f_ext.is_empty() {
            fe += self.f_ext[i];
        }
        if !self.f_field.is_empty() {
            fe += self.f_field[i];
        }
        self.v[i] = (self.f[i] + fe) * (self.inv_mass[i] * h);
        self.w[i] = self.torque[i] * (h / self.inertia[i]);
        let ke = 0.5 * (self.mass[i] * self.v[i].norm2() + self.inertia[i] * self.w[i].norm2());
        (ke, fe.dot(&self.v[i]) * 0.5 * h)
    }

    /// The sleep pass at the end of a step ([`crate::sleep`]): quiet automata fall asleep,
    /// disturbed sleepers wake. Returns the change of kinetic energy it made (J): what falling
    /// asleep removed (booked as numerical) and what the wake kicks gave.
    fn sleep_update(&mut self) -> f64 {
        let (Some(cfg), Some(sl)) = (self.settings.sleep, self.sleep.as_mut()) else {
            return 0.0;
        };
        let vs2 = cfg.speed * cfg.speed;
        let alpha = self.plastic.as_ref().map(|p| &p.alpha[..]);
        let (has_ext, has_field) = (!self.f_ext.is_empty(), !self.f_field.is_empty());
        let (kind, f, f_ext, f_field) = (&self.kind, &self.f, &self.f_ext, &self.f_field);
        let (diameter, inv_mass) = (&self.diameter, &self.inv_mass);
        let dt = self.dt;
        type Job<'a, V, W> = (
            usize,
            (
                (
                    (
                        ((&'a mut [u8], &'a mut [u32]), &'a mut [[f64; 3]]),
                        &'a mut [[f64; 3]],
                    ),
                    &'a mut [V],
                ),
                &'a mut [W],
            ),
        );
        let jobs: Vec<Job<'_, D::Vector, D::Angular>> = sl
            .flags
            .chunks_mut(KICK_CHUNK)
            .zip(sl.quiet.chunks_mut(KICK_CHUNK))
            .zip(sl.load0.chunks_mut(KICK_CHUNK))
            .zip(sl.drift.chunks_mut(KICK_CHUNK))
            .zip(self.v.chunks_mut(KICK_CHUNK))
            .zip(self.w.chunks_mut(KICK_CHUNK))
            .enumerate()
            .collect();
        // Per chunk: automata asleep, automata that woke or stopped being moved, automata
        // quiet long enough to sleep.
        type Out = (usize, Vec<u32>, Vec<u32>);
        let body = |(c, (((((flags, quiet), load0), drift), v), w)): Job<
            '_,
            D::Vector,
            D::Angular,
        >|
         -> Out {
            let (mut asleep, mut changed, mut ready) = (0, Vec::new(), Vec::new());
            for l in 0..flags.len() {
                let i = c * KICK_CHUNK + l;
                let was = flags[l] & AWAKE != 0;
                let now = match kind[i] {
                    MOVED => true,
                    FIXED => false,
                    _ => {
                        let mut ft = f[i];
                        if has_ext {
                            ft += f_ext[i];
                        }
                        let pushed = has_field && f_field[i].norm2() > 0.0;
                        if pushed {
                            ft += f_field[i];
                        }
                        let held = flags[l] & HELD != 0 || pushed;
                        if was {
                            let r = 0.5 * diameter[i];
                            let speed = v[l].norm2() + w[l].norm2() * r * r;
                            if !held && speed < vs2 {
                                quiet[l] += 1;
                                // Falls asleep below if its partners are quiet too
                                // (checked every `SLEEP_CHECK` steps once it is ready).
                                if quiet[l] >= cfg.quiet_steps
                                    && (quiet[l] - cfg.quiet_steps) % SLEEP_CHECK == 0
                                {
                                    ready.push(i as u32);
                                }
                                true
                            } else {
                                quiet[l] = 0;
                                true
                            }
                        } else {
                            let flowed = alpha.is_some_and(|a| a[i] < 1.0 - 1e-9);
                            // The velocity the change of load would have given it (m/s).
                            let u = D::vec(drift[l]) + (ft - D::vec(load0[l])) * (dt * inv_mass[i]);
                            drift[l] = D::to3(&u);
                            held || flowed || u.norm2() > vs2
                        }
                    }
                };
                if now != was {
                    flags[l] ^= AWAKE;
                    quiet[l] = 0;
                    changed.push(i as u32);
                }
                if !now && kind[i] == FREE {
                    asleep += 1;
                }
            }
            (asleep, changed, ready)
        };
        let par = self.pool.is_some();
        let outs: Vec<Out> = Self::run(&self.pool, || {
            if par {
                jobs.into_par_iter().map(body).collect()
            } else {
                jobs.into_iter().map(body).collect()
            }
        });
        // Merged chunk by chunk in automaton order (the same for any thread count).
        let (mut asleep, mut changed, mut ready) = (0, Vec::new(), Vec::new());
        for (a, c, r) in outs {
            asleep += a;
            changed.extend(c);
            ready.extend(r);
        }
        // Regions sleep, not lone automata: one whose partners are all quiet as long (or at
        // rest already) falls asleep — in automaton order. A lone quiet automaton among moving
        // ones would save no pair (its pairs stay active) and only freeze its vibration.
        let mut removed = 0.0;
        for &iu in &ready {
            let i = iu as usize;
            let calm = partners(&self.adj, &self.adj_start, &self.pairs, i)
                .all(|k| sl.flags[k] & AWAKE == 0 || sl.quiet[k] >= cfg.quiet_steps);
            if !calm {
                continue;
            }
            // Its leapfrog kinetic energy `½ m v_{n−½}·v_{n+½}`: the kinetic account with its
            // Verlet term, which it leaves.
            removed += 0.5
                * (self.mass[i] * self.v[i].norm2() + self.inertia[i] * self.w[i].norm2())
                - 0.125
                    * dt
                    * dt
                    * (self.f[i].norm2() * self.inv_mass[i]
                        + self.torque[i].norm2() / self.inertia[i]);
            self.v[i] = D::zero();
            self.w[i] = D::Angular::default();
            let mut ft = self.f[i];
            if has_ext {
                ft += self.f_ext[i];
            }
            sl.load0[i] = D::to3(&ft);
            sl.drift[i] = [0.0; 3];
            sl.flags[i] &= !AWAKE;
            sl.quiet[i] = 0;
            changed.push(iu);
            asleep += 1;
        }
        sl.asleep = asleep;
        sl.all_pairs = false;
        if !changed.is_empty() {
            let (adj, start, pairs) = (&self.adj, &self.adj_start, &self.pairs);
            sl.relive_around(&changed, |k| partners(adj, start, pairs, k));
        }
        sl.removed += removed;
        self.ledger.numerical += removed;
        let mut added = 0.0;
        for &i in &changed {
            let i = i as usize;
            if self.kind[i] == FREE && self.sleep.as_ref().unwrap().flags[i] & AWAKE != 0 {
                let (ke, we) = self.wake_kick(i);
                added += ke;
                self.ledger.external += we;
            }
        }
        added - removed
    }

    /// Hold awake, from now until the next call, the automata for which `inside(x)` is true
    /// (positions in m), and wake those of them asleep: a zone around a tool that moves, say.
    /// Does nothing without sleeping regions ([`Settings::sleep`]).
    pub fn hold_awake(&mut self, inside: impl Fn(&D::Vector) -> bool) {
        let t0 = Instant::now();
        let Some(sl) = self.sleep.as_mut() else {
            return;
        };
        let mut changed: Vec<u32> = Vec::new();
        for (i, x) in self.x.iter().enumerate() {
            if inside(x) {
                sl.flags[i] |= HELD;
                if sl.flags[i] & AWAKE == 0 && self.kind[i] == FREE {
                    sl.flags[i] |= AWAKE;
                    sl.quiet[i] = 0;
                    changed.push(i as u32);
                }
            } else {
                sl.flags[i] &= !HELD;
            }
        }
        if !changed.is_empty() {
            sl.asleep -= changed.len();
            let (adj, start, pairs) = (&self.adj, &self.adj_start, &self.pairs);
            sl.relive_around(&changed, |k| partners(adj, start, pairs, k));
        }
        for &i in &changed {
            let (_, we) = self.wake_kick(i as usize);
            self.ledger.external += we;
        }
        self.times.sleep += t0.elapsed().as_secs_f64();
    }

    /// Free automata asleep now (0 without sleeping regions).
    pub fn asleep_count(&self) -> usize {
        self.sleep.as_ref().map_or(0, |s| s.asleep)
    }

    /// Is automaton `i` a free automaton asleep now? (False without sleeping regions.)
    pub fn is_asleep(&self, i: usize) -> bool {
        self.sleep
            .as_ref()
            .is_some_and(|s| self.kind.get(i) == Some(&FREE) && s.flags[i] & AWAKE == 0)
    }

    /// Kinetic energy removed by automata falling asleep since the start (J; part of the
    /// ledger's `numerical` account).
    pub fn sleep_energy(&self) -> f64 {
        self.sleep.as_ref().map_or(0.0, |s| s.removed)
    }

    /// Advance `n` steps.
    pub fn run_steps(&mut self, n: u64) -> Result<()> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// The guard's domain: the bounding box now, grown by its extent or 100 automaton sizes.
    fn set_domain(&mut self) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in &self.x {
            let c = D::to3(p);
            for k in 0..D::N {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        let dmax = self.diameter.iter().fold(0.0f64, |a, &d| a.max(d));
        let ext = (0..D::N).fold(0.0f64, |a, k| a.max(hi[k] - lo[k]));
        let margin = ext.max(100.0 * dmax);
        for k in 0..3 {
            if k < D::N && self.periodic[k].is_none() && lo[k] <= hi[k] {
                self.domain[0][k] = lo[k] - margin;
                self.domain[1][k] = hi[k] + margin;
            } else {
                self.domain[0][k] = f64::NEG_INFINITY;
                self.domain[1][k] = f64::INFINITY;
            }
        }
    }

    /// Automata far outside the scene: an automaton flung away is a numerical failure (or a
    /// boundary condition that throws it), never physics the run can continue with.
    fn check_domain(&self) -> Result<()> {
        let [lo, hi] = self.domain;
        for (i, p) in self.x.iter().enumerate() {
            let c = D::to3(p);
            if let Some(k) = (0..D::N).find(|&k| c[k] < lo[k] || c[k] > hi[k]) {
                return Err(McaError::Unstable {
                    step: self.steps + 1,
                    automaton: i,
                    quantity: ["x (m)", "y (m)", "z (m)"][k],
                    value: c[k],
                    cause: format!(
                        "the automaton left the domain [{:.3e}, {:.3e}] m on that axis (the \
                         scene's extent grown by its size); a body was flung away by a too large \
                         force or velocity; {}",
                        lo[k],
                        hi[k],
                        self.step_hint()
                    ),
                });
            }
        }
        Ok(())
    }

    /// Pairs closer than `overlap_limit` of their contact distance: a compression no material
    /// allows.
    fn check_overlaps(&self) -> Result<()> {
        let limit = self.settings.overlap_limit;
        if limit == 0.0 {
            return Ok(());
        }
        for p in &self.pairs {
            let (i, j) = (p.i as usize, p.j as usize);
            let contact = 0.5 * (self.diameter[i] + self.diameter[j]);
            if p.kind != PairKind::Open && p.r < limit * contact {
                return Err(McaError::Unstable {
                    step: self.steps + 1,
                    automaton: i,
                    quantity: "pair distance (m)",
                    value: p.r,
                    cause: format!(
                        "automata {i} and {j} overlap: distance {:.3e} m is below {limit} of their \
                         contact distance {:.3e} m; likely a too large step or a load faster than \
                         the material can carry; {}",
                        p.r,
                        contact,
                        self.step_hint()
                    ),
                });
            }
        }
        Ok(())
    }

    fn step_hint(&self) -> String {
        match &self.critical {
            Some(c) => format!(
                "time step {:.3e} s against the critical {:.3e} s ({})",
                self.dt, c.dt, c.mode
            ),
            None => format!("time step {:.3e} s", self.dt),
        }
    }

    fn fastest(&self) -> (usize, f64) {
        let mut best = (0, 0.0);
        for (i, v) in self.v.iter().enumerate() {
            let s = v.norm2().sqrt();
            if s.is_nan() || s > best.1 {
                best = (i, s);
            }
        }
        best
    }

    fn diagnose_nonfinite(&self) -> McaError {
        let hint = self.step_hint();
        // Quantity by quantity in the order of the step, so the automaton named is where the
        // fault started (a NaN velocity spreads to the neighbours' forces within the step).
        let found = (0..self.x.len())
            .find(|&i| !self.x[i].is_finite())
            .map(|i| (i, "position (m)", self.x[i][0]))
            .or_else(|| {
                (0..self.x.len())
                    .find(|&i| !self.v[i].is_finite())
                    .map(|i| (i, "velocity (m/s)", self.v[i].norm2().sqrt()))
            })
            .or_else(|| {
                (0..self.x.len())
                    .find(|&i| !self.w[i].is_finite())
                    .map(|i| (i, "angular velocity (rad/s)", self.w[i].norm2().sqrt()))
            })
            .or_else(|| {
                (0..self.x.len())
                    .find(|&i| !self.f[i].is_finite())
                    .map(|i| (i, "force (N)", self.f[i].norm2().sqrt()))
            });
        match found {
            Some((i, q, val)) => McaError::Unstable {
                step: self.steps,
                automaton: i,
                quantity: q,
                value: val,
                cause: format!("a non-finite value appeared; {hint}"),
            },
            None => McaError::Unstable {
                step: self.steps,
                automaton: 0,
                quantity: "kinetic energy (J)",
                value: f64::NAN,
                cause: hint,
            },
        }
    }

    /// `Σ |F|²/m + |T|²/J` over free automata (W/s... in J/s²).
    fn force_norm2(&self) -> f64 {
        let mut s = 0.0;
        let asleep = self.sleep.as_ref().map(|s| &s.flags[..]);
        for i in 0..self.x.len() {
            if self.kind[i] == FREE && crate::sleep::awake(asleep, i) {
                s +=
                    self.f[i].norm2() * self.inv_mass[i] + self.torque[i].norm2() / self.inertia[i];
            }
        }
        s
    }

    /// Half kick of the free automata by `h` (s); returns the kinetic energy after it (J) and
    /// `Σ |F|²/m + |T|²/J` over the automata it kicked (W/s, for the ledger's Verlet term) —
    /// both 0 unless `SUMS` (the step's first half kick needs neither). `DRIFT`: each kicked
    /// automaton then drifts by `dt` (s) in the same pass, `x += v Δt` and its orientation by
    /// `ω Δt` with the velocities just kicked (one pass over the automata instead of two), and
    /// the third value is the largest squared displacement since the last neighbour build (m²).
    fn kick<const SUMS: bool, const DRIFT: bool>(&mut self, h: f64, dt: f64) -> (f64, f64, f64) {
        let ld = self.settings.local_damping;
        let has_ext = !self.f_ext.is_empty();
        let has_field = !self.f_field.is_empty();
        // The thermal model's dissipation per automaton, written only with local damping.
        let n = self.x.len();
        let heat = self
            .heat
            .as_mut()
            .filter(|_| ld > 0.0)
            .map(|h| &mut h.dissipated[..]);
        type Job<'a, V, W, R> = (
            usize,
            (
                ((&'a mut [V], &'a mut [W]), Option<&'a mut [f64]>),
                (Option<&'a mut [V]>, Option<&'a mut [R]>),
            ),
        );
        let (f, f_ext, f_field, torque) = (&self.f, &self.f_ext, &self.f_field, &self.torque);
        let x_build = &self.x_build;
        let (kind, mass, inv_mass, inertia) =
            (&self.kind, &self.mass, &self.inv_mass, &self.inertia);
        let asleep = self.sleep.as_ref().map(|s| &s.flags[..]);
        // Per chunk: external work, numerical-damping work, kinetic energy (J), Σ |F|²/m + |T|²/J,
        // the largest squared displacement (m²).
        type Out = [f64; 5];
        let body = |(c, (((vs, ws), mut hd), (xs, rs))): Job<
            '_,
            D::Vector,
            D::Angular,
            D::Rotation,
        >|
         -> Out {
            let (mut w_ext, mut w_num, mut ke, mut f2) = (0.0, 0.0, 0.0, 0.0);
            let mut maxd2: f64 = 0.0;
            // (Both present exactly when `DRIFT`.)
            let mut drift = xs.zip(rs);
            for l in 0..vs.len() {
                let i = c * KICK_CHUNK + l;
                if kind[i] == FREE && crate::sleep::awake(asleep, i) {
                    let mut ft = f[i];
                    let mut fe = D::zero();
                    if has_ext {
                        fe += f_ext[i];
                    }
                    if has_field {
                        fe += f_field[i];
                    }
                    ft += fe;
                    let v0 = vs[l];
                    let mut fd = D::zero();
                    if ld > 0.0 {
                        for k in 0..D::N {
                            fd[k] =
                                -ld * ft[k].abs() * v0[k].signum() * (v0[k] != 0.0) as u8 as f64;
                        }
                    }
                    if SUMS {
                        f2 += f[i].norm2() * inv_mass[i] + torque[i].norm2() / inertia[i];
                    }
                    let v1 = v0 + (ft + fd) * (inv_mass[i] * h);
                    let va = (v0 + v1) * 0.5;
                    if has_ext || has_field {
                        w_ext += fe.dot(&va) * h;
                    }
                    let mut wi = 0.0;
                    if ld > 0.0 {
                        wi -= fd.dot(&va) * h;
                    }
                    vs[l] = v1;
                    let tq = torque[i];
                    let w0 = ws[l];
                    let mut td = D::Angular::default();
                    if ld > 0.0 {
                        // Damp the spin the same way, on the torque's magnitude.
                        let tn = tq.norm2().sqrt();
                        let wn = w0.norm2().sqrt();
                        if wn > 0.0 {
                            td = w0 * (-ld * tn / wn);
                        }
                    }
                    let w1 = w0 + (tq + td) * (h / inertia[i]);
                    if ld > 0.0 {
                        wi -= td.dot(&((w0 + w1) * 0.5)) * h;
                        w_num += wi;
                        if let Some(hd) = hd.as_deref_mut() {
                            hd[l] += wi;
                        }
                    }
                    ws[l] = w1;
                    if let Some((xs, rs)) = drift.as_mut().filter(|_| DRIFT) {
                        xs[l] += v1 * dt;
                        rs[l] = D::rot_advance(&rs[l], &(w1 * dt));
                        maxd2 = maxd2.max((xs[l] - x_build[i]).norm2());
                    }
                }
                if SUMS {
                    ke += 0.5 * (mass[i] * vs[l].norm2() + inertia[i] * ws[l].norm2());
                }
            }
            [w_ext, w_num, ke, f2, maxd2]
        };
        let par = self.pool.is_some();
        let (v, w, sums) = (&mut self.v, &mut self.w, &mut self.ws.sums5);
        let (x, rot) = if DRIFT {
            (Some(&mut self.x[..]), Some(&mut self.rot[..]))
        } else {
            (None, None)
        };
        Self::run(&self.pool, || {
            if par {
                v.par_chunks_mut(KICK_CHUNK)
                    .zip(w.par_chunks_mut(KICK_CHUNK))
                    .zip(opt_par_chunks(heat, n, KICK_CHUNK))
                    .zip(opt_par_chunks(x, n, KICK_CHUNK).zip(opt_par_chunks(rot, n, KICK_CHUNK)))
                    .enumerate()
                    .map(body)
                    .collect_into_vec(sums)
            } else {
                sums.clear();
                sums.extend(
                    v.chunks_mut(KICK_CHUNK)
                        .zip(w.chunks_mut(KICK_CHUNK))
                        .zip(opt_chunks(heat, KICK_CHUNK))
                        .zip(opt_chunks(x, KICK_CHUNK).zip(opt_chunks(rot, KICK_CHUNK)))
                        .enumerate()
                        .map(body),
                )
            }
        });
        // Summed chunk by chunk in automaton order (the same for any thread count).
        let (mut ke, mut f2, mut maxd2) = (0.0, 0.0, 0.0f64);
        for &[we, wn, k, g, d2] in &self.ws.sums5 {
            self.ledger.external += we;
            self.ledger.numerical += wn;
            ke += k;
            f2 += g;
            maxd2 = maxd2.max(d2);
        }
        (ke, f2, maxd2)
    }

    /// The drift of the prescribed groups by `dt` (s) (the free automata drift in the first half
    /// kick's pass, [`Simulation::kick`]), given the free automata's largest squared displacement
    /// since the last neighbour build `free_d2` (m²).
    fn drift_groups(&mut self, dt: f64, free_d2: f64) {
        let mut maxd2 = free_d2.max(self.max_disp2);
        let t1 = self.time + dt;
        let mut react = 0.0;
        for g in &mut self.motions {
            let tau = t1 - g.t_start;
            let m = g.motion;
            for (k, &iu) in g.members.iter().enumerate() {
                let i = iu as usize;
                let rel = D::rotate(&(g.x_ref[k] - m.center), &(m.angular_velocity * tau));
                let xn = m.center + m.velocity * tau + rel;
                let dx = xn - self.x[i];
                let ke0 =
                    0.5 * (self.mass[i] * self.v[i].norm2() + self.inertia[i] * self.w[i].norm2());
                react -=
                    0.5 * (self.f[i].dot(&dx) + self.torque[i].dot(&(m.angular_velocity * dt)));
                g.dx[k] = dx;
                self.x[i] = xn;
                self.v[i] = m.velocity + D::cross_wa(&m.angular_velocity, &rel);
                self.w[i] = m.angular_velocity;
                self.rot[i] = D::rot_advance(&self.rot[i], &(m.angular_velocity * dt));
                let ke1 =
                    0.5 * (self.mass[i] * self.v[i].norm2() + self.inertia[i] * self.w[i].norm2());
                react += ke1 - ke0;
                let dd = (self.x[i] - self.x_build[i]).norm2();
                if dd > maxd2 {
                    maxd2 = dd;
                }
            }
        }
        self.reaction_work = react;
        self.max_disp2 = maxd2;
    }

    fn finish_motions(&mut self) {
        let dt = self.dt;
        let mut react = self.reaction_work;
        for g in &self.motions {
            for (k, &iu) in g.members.iter().enumerate() {
                let i = iu as usize;
                react -= 0.5
                    * (self.f[i].dot(&g.dx[k])
                        + self.torque[i].dot(&(g.motion.angular_velocity * dt)));
            }
        }
        self.ledger.external += react;
        self.reaction_work = 0.0;
    }

    /// Steps 4–6 of the pipeline: pair geometry, mean-stress predictor, pair law, gather.
    fn compute_forces(&mut self, dt: f64) {
        D::compute_forces(self, dt)
    }

    fn compute_forces_impl(&mut self, dt: f64) {
        let t0 = Instant::now();
        let elastic = self.plastic.is_none() && !self.fracture;
        // Nothing in the step reads the stresses of an elastic scene without faces or sleeping
        // regions: they are computed when read ([`StressOnDemand`]).
        let on_demand = elastic && self.faces.is_none() && self.sleep.is_none();
        if on_demand {
            self.defer_stresses();
        } else {
            self.settle_stresses();
        }
        let per = self.periodic;
        let x = &self.x;
        let diam = &self.diameter;
        let par = self.pool.is_some();
        let fused = !par && self.faces.is_none();
        // Sleeping regions: the pairs and automata the stages visit (`None`: all). Held out of
        // `self` through the pair law (finite strain, which borrows `self`, never sleeps).
        let sleep = self.sleep.take();
        let sl = sleep.as_ref().and_then(SleepState::view);
        // With a pool (no faces, every pair computed): the geometry pass also leaves each
        // pair's two terms of the predictor in the workspace, so that the predictor gathers
        // 16 B per pair instead of reading the pairs themselves through the adjacency (on two
        // cores that gather cost as much as the whole sequential fused pass).
        let lean = par && self.faces.is_none() && sl.is_none();
        // Sequential with every pair computed, no faces and the pairs sorted by (i, j) (always,
        // unless a caller broke it): the geometry and the predictor run inside the law's sweep,
        // just ahead of it, and the law scatters the gather's terms (`wave_law`).
        let all = sl.is_none();
        let scatter = fused && all && self.ws.block_end.len() == self.x.len();
        // Finite-strain faces (whose law is sequential), sequential, with plasticity or
        // fracture: the face law scatters the stresses (the elastic face path gathers).
        let face_scatter = self.faces.is_some() && !par && all && !elastic;
        // 4a. geometry per pair.
        {
            let pairs = &mut self.pairs;
            let scratch = &mut self.scratch;
            let terms = &mut self.ws.terms;
            if lean {
                terms.resize(pairs.len(), [0.0; 2]);
            }
            let geometry =
                |(p, s): (&mut Pair<D>, &mut PairScratch)| pair_geometry(&per, x, diam, p, s);
            if scatter {
                // (Sequential, every pair: the law's sweep computes the geometry.)
            } else if fused {
                // Sequential: each pair scatters its share of the predictor (4b) to its two
                // automata while its geometry is in cache. The adjacency lists are in pair
                // order, so every automaton sums the same terms in the same order as the
                // gather below: bitwise the same Δσ_m, one pass over the pairs fewer.
                let dsm = &mut self.dsm;
                dsm.fill(0.0);
                let mut scatter = |p: &mut Pair<D>, s: &mut PairScratch| {
                    pair_geometry_scatter(&per, x, diam, p, s, dsm)
                };
                // (Sleeping regions: inactive pairs are skipped in a loop of their own.)
                match sl {
                    None => {
                        for (p, s) in pairs.iter_mut().zip(scratch.iter_mut()) {
                            scatter(p, s);
                        }
                    }
                    Some(_) => {
                        for (p, s) in pairs.iter_mut().zip(scratch.iter_mut()) {
                            if crate::sleep::active(sl, p.i, p.j) {
                                scatter(p, s);
                            }
                        }
                    }
                }
            } else {
                let asleep = |(p, s): (&mut Pair<D>, &mut PairScratch)| {
                    if crate::sleep::active(sl, p.i, p.j) {
                        geometry((p, s));
                    }
                };
                Self::run(&self.pool, || match (par, sl.is_some()) {
                    _ if lean => pairs
                        .par_iter_mut()
                        .zip(scratch.par_iter_mut())
                        .zip(terms.par_iter_mut())
                        .for_each(|((p, s), t)| {
                            geometry((&mut *p, &mut *s));
                            *t = predictor_terms(p, s.r1);
                        }),
                    (true, false) => pairs
                        .par_iter_mut()
                        .zip(scratch.par_iter_mut())
                        .for_each(geometry),
                    (true, true) => pairs
                        .par_iter_mut()
                        .zip(scratch.par_iter_mut())
                        .for_each(asleep),
                    (false, false) => pairs.iter_mut().zip(scratch.iter_mut()).for_each(geometry),
                    (false, true) => pairs.iter_mut().zip(scratch.iter_mut()).for_each(asleep),
                });
            }
        }
        if self.faces.is_some() {
            // (Finite strain: the separation vectors, as the geometry computed them.)
            let (pairs, x) = (&self.pairs, &self.x);
            self.face_d1.clear();
            self.face_d1.extend(
                pairs
                    .iter()
                    .map(|p| Self::min_image(&per, x[p.j as usize] - x[p.i as usize])),
            );
            self.faces_prepare(dt);
        }
        // 4b. mean-stress predictor per automaton: Δσ_m = k_m Δθ, Δθ = Σ q S Δr/r / Ω.
        {
            let face_kin = &self.face_kin;
            let faces = !face_kin.is_empty();
            let pairs = &self.pairs;
            let scratch = &self.scratch;
            let adj = &self.adj;
            let start = &self.adj_start;
            let vol = &self.volume;
            let mat = &self.material;
            let coeffs = &self.coeffs;
            // Surface correction with faces that follow: an automaton whose bonded faces do not
            // close its cell (reference fabric Σ (q/r) S₀ d₀⊗d₀/|d₀| ≠ Ω₀ I) takes its volumetric
            // increment from its fitted strain increment, tr Δε (exact for any spanning set of
            // bonds), instead of the pair sum (which is exact only for a closed cell).
            let surface = if faces && self.settings.surface_correction {
                self.faces.as_ref()
            } else {
                None
            };
            let body = |(i, dsm): (usize, &mut f64)| {
                if !crate::sleep::live(sl, i) {
                    *dsm = 0.0;
                    return;
                }
                let mut s = 0.0;
                let mut a0 = [[0.0f64; 3]; 3];
                for &e in &adj[start[i] as usize..start[i + 1] as usize] {
                    let k = (e >> 1) as usize;
                    let p = &pairs[k];
                    if p.kind == PairKind::Open {
                        continue;
                    }
                    let q = if e & 1 == 0 { p.q_ij } else { p.q_ji() };
                    if faces {
                        s += q * face_kin[k].1;
                        if let Some(fs) = surface {
                            let fp = &fs.pairs[k];
                            if p.kind == PairKind::Bonded && fp.follows() {
                                let d0 = D::to3(&fp.d_ref);
                                let l0 = fp.d_ref.norm2().sqrt();
                                let w = q / p.r * fp.s0 / l0;
                                for (r, row) in a0.iter_mut().enumerate() {
                                    for (c, x) in row.iter_mut().enumerate() {
                                        *x += w * d0[r] * d0[c];
                                    }
                                }
                            }
                        }
                    } else {
                        s += q * p.area * (scratch[k].r1 - p.r) / p.r;
                    }
                }
                let km = coeffs[mat[i] as usize].k_m;
                if let Some(fs) = surface {
                    let om = fs.omega0[i];
                    let closed = (0..D::N).all(|r| {
                        (0..D::N).all(|c| {
                            let id = if r == c { om } else { 0.0 };
                            (a0[r][c] - id).abs() <= 1e-6 * om
                        })
                    });
                    let de = &fs.deps[i];
                    if !closed && *de != nalgebra::Matrix3::zeros() {
                        *dsm = km * (0..D::N).map(|r| de[(r, r)]).sum::<f64>();
                        return;
                    }
                }
                *dsm = predictor_increment(coeffs, mat, vol, i, s);
            };
            // The lean parallel gather: the terms the geometry pass left in the workspace.
            let terms = &self.ws.terms;
            let lean_body = |(i, dsm): (usize, &mut f64)| {
                let mut s = 0.0;
                for &e in &adj[start[i] as usize..start[i + 1] as usize] {
                    s += terms[(e >> 1) as usize][(e & 1) as usize];
                }
                *dsm = predictor_increment(coeffs, mat, vol, i, s);
            };
            let dsm = &mut self.dsm;
            Self::run(&self.pool, || {
                if scatter {
                } else if fused {
                    for (i, d) in dsm.iter_mut().enumerate() {
                        *d = predictor_increment(coeffs, mat, vol, i, *d);
                    }
                } else if lean {
                    dsm.par_iter_mut().enumerate().for_each(lean_body)
                } else if par {
                    dsm.par_iter_mut().enumerate().for_each(body)
                } else {
                    dsm.iter_mut().enumerate().for_each(body)
                }
            });
        }
        let t1 = Instant::now();
        self.times.geometry += (t1 - t0).as_secs_f64();
        // 5. pair law.
        {
            let law = LawSettings {
                partial_bonds: self.fracture,
                dt,
                friction: self.settings.friction,
                rotational_resistance: self.settings.rotational_resistance,
                thickness_2d: if D::N == 2 { self.thickness } else { 0.0 },
                damping: self.settings.pair_damping,
            };
            if self.faces.is_some() {
                self.faces_law(&law, face_scatter);
            }
            let coeffs = &self.coeffs;
            let mat = &self.material;
            let dsm = &self.dsm;
            let w = &self.w;
            let mass = &self.mass;
            let ctx = LawContext {
                x: &self.x,
                periodic: self.periodic,
                coeffs,
                mat,
                w,
                mass,
                law: &law,
            };
            // The lane kernel of the bonded elastic law where the dimension has it and no bond
            // can be partly broken (`lanes`; scenes with per-pair kinematics run `chunk_motion`).
            let lanes = D::LANES && !law.partial_bonds && crate::lanes::enabled();
            let update =
                |p: &mut Pair<D>, s: &mut PairScratch, m: Option<&mut PairMotion<D>>| match m {
                    Some(m) => law_step::<D, true>(
                        &ctx,
                        p,
                        s,
                        Some(m),
                        [dsm[p.i as usize], dsm[p.j as usize]],
                    ),
                    None => law_step::<D, false>(
                        &ctx,
                        p,
                        s,
                        None,
                        [dsm[p.i as usize], dsm[p.j as usize]],
                    ),
                };
            // Sleeping regions: an inactive pair (both ends at rest) does not change. The test
            // sits in a loop of its own, so a scene without sleeping runs the plain loop.
            let chunk = |(pc, sc): (&mut [Pair<D>], &mut [PairScratch])| -> [f64; 3] {
                let mut acc = [0.0; 3];
                let mut add = |o: [f64; 3]| {
                    acc[0] += o[0];
                    acc[1] += o[1];
                    acc[2] += o[2];
                };
                match sl {
                    None if lanes => {
                        // Batches of bonded pairs in lanes (bitwise `update`); a batch the kernel
                        // leaves runs pair by pair.
                        const LW: usize = crate::lanes::W;
                        let mut inp = crate::lanes::Inputs::default();
                        let (mut k, mut scalar_until) = (0, 0);
                        while k < pc.len() {
                            if k >= scalar_until && k + LW <= pc.len() {
                                let (pb, sb) = (&mut pc[k..k + LW], &mut sc[k..k + LW]);
                                lane_inputs::<D, true>(&ctx, dsm, pb, sb, &mut inp);
                                if let Some(o) = D::bonded_lanes(pb, &inp, &law, false) {
                                    for (l, s) in sb.iter_mut().enumerate() {
                                        s.fd = o.fd.0[l];
                                        add([o.stored.0[l], o.damped.0[l], 0.0]);
                                    }
                                    k += LW;
                                    continue;
                                }
                                scalar_until = k + LW;
                            }
                            add(update(&mut pc[k], &mut sc[k], None));
                            k += 1;
                        }
                    }
                    None => {
                        for (p, s) in pc.iter_mut().zip(sc.iter_mut()) {
                            add(update(p, s, None));
                        }
                    }
                    Some(_) => {
                        for (p, s) in pc.iter_mut().zip(sc.iter_mut()) {
                            if crate::sleep::active(sl, p.i, p.j) {
                                add(update(p, s, None));
                            } else {
                                s.fd = 0.0;
                            }
                        }
                    }
                }
                acc
            };
            let chunk_motion = |((pc, sc), mc): MotionChunk<'_, D>| -> [f64; 3] {
                let mut acc = [0.0; 3];
                let mut add = |o: [f64; 3]| {
                    acc[0] += o[0];
                    acc[1] += o[1];
                    acc[2] += o[2];
                };
                let triples = pc.iter_mut().zip(sc.iter_mut()).zip(mc.iter_mut());
                match sl {
                    None => {
                        for ((p, s), m) in triples {
                            add(update(p, s, Some(m)));
                        }
                    }
                    Some(_) => {
                        for ((p, s), m) in triples {
                            if crate::sleep::active(sl, p.i, p.j) {
                                add(update(p, s, Some(m)));
                            } else {
                                s.fd = 0.0;
                                *m = PairMotion::default();
                            }
                        }
                    }
                }
                acc
            };
            let pairs = &mut self.pairs;
            let scratch = &mut self.scratch;
            let motion = &mut self.motion;
            let with_motion = !motion.is_empty();
            let skip = self.faces.is_some();
            let sums = &mut self.ws.sums3;
            sums.clear();
            Self::run(&self.pool, || match (par, with_motion) {
                // Sequential, every pair computed, no faces: `wave_law` below, where each pair
                // scatters its terms of the gather to its two automata right after its update,
                // while it is in cache (`scatter_pair`: bitwise the gather's sums) — elastic
                // scenes their forces and stresses, scenes with plasticity or fracture their
                // stresses (the forces follow the radial return and bond breaking).
                _ if skip || scatter => {}
                (true, true) => pairs
                    .par_chunks_mut(CHUNK)
                    .zip(scratch.par_chunks_mut(CHUNK))
                    .zip(motion.par_chunks_mut(CHUNK))
                    .map(chunk_motion)
                    .collect_into_vec(sums),
                (true, false) => pairs
                    .par_chunks_mut(CHUNK)
                    .zip(scratch.par_chunks_mut(CHUNK))
                    .map(chunk)
                    .collect_into_vec(sums),
                (false, true) => sums.extend(
                    pairs
                        .chunks_mut(CHUNK)
                        .zip(scratch.chunks_mut(CHUNK))
                        .zip(motion.chunks_mut(CHUNK))
                        .map(chunk_motion),
                ),
                (false, false) => sums.extend(
                    pairs
                        .chunks_mut(CHUNK)
                        .zip(scratch.chunks_mut(CHUNK))
                        .map(chunk),
                ),
            });
            if scatter {
                self.wave_law(&law, !on_demand);
            }
            // Energy accounts, summed chunk by chunk in pair order (deterministic).
            for c in &self.ws.sums3 {
                self.ledger.stored += c[0];
                self.ledger.damping += c[1];
                self.ledger.friction += c[2];
            }
            if let Some(h) = self.heat.as_mut() {
                // Each pair's dissipation, split equally between its two automata.
                // (Scenes with heat keep the per-pair kinematics, `motion`.)
                for (p, m) in self.pairs.iter().zip(&self.motion) {
                    if m.heat != 0.0 {
                        h.dissipated[p.i as usize] += 0.5 * m.heat;
                        h.dissipated[p.j as usize] += 0.5 * m.heat;
                    }
                }
            }
        }
        self.sleep = sleep;
        let t2 = Instant::now();
        self.times.pairs += (t2 - t1).as_secs_f64();
        // 6. gather per automaton; with plasticity, stress first, the radial return, the
        // correction of the pair forces, then forces.
        // Plane strain without the surface correction: σ_zz is set in the same sweep as the
        // division by Ω below (it only overwrites the zz the scatter left at 0).
        let zz_now =
            (scatter || face_scatter) && !self.settings.surface_correction && !self.szz.is_empty();
        if on_demand {
            // (The stresses are computed when read: plane strain's σ_zz history advances —
            // in the law's sweep when it ran.)
            if !scatter {
                self.plane_strain_zz(false);
            }
        } else if scatter || face_scatter {
            // The law scattered the stress sums (and, elastic, the forces): divide by Ω (and,
            // `zz_now`, Δσ_zz = D Δσ_m as `plane_strain_zz`).
            let (coeffs, mat, dsm, szz) = (&self.coeffs, &self.material, &self.dsm, &mut self.szz);
            for (i, (s, v)) in self.stress.iter_mut().zip(&self.volume).enumerate() {
                *s = s.scale(1.0 / v);
                if zz_now {
                    szz[i] += coeffs[mat[i] as usize].d * dsm[i];
                    s.zz = szz[i];
                }
            }
        }
        if on_demand {
            if !scatter {
                self.gather::<true, false, false, false>();
            }
        } else if elastic {
            if !scatter {
                self.gather::<true, true, false, false>();
            }
            self.surface_correct();
            if !zz_now {
                self.plane_strain_zz(true);
            }
        } else {
            if scatter || face_scatter {
            } else if self.faces.is_some() {
                self.gather::<false, true, true, true>();
            } else {
                self.gather::<false, true, true, false>();
            }
            self.surface_correct();
            if !zz_now {
                self.plane_strain_zz(true);
            }
            self.radial_return();
            // Sequential with every pair computed: the pass that corrects the pairs and breaks
            // bonds also scatters the forces.
            let fuse = !par && all;
            self.finish_pairs(dt, fuse);
            if fuse {
            } else if self.faces.is_some() {
                self.gather::<true, false, true, true>();
            } else {
                self.gather::<true, false, true, false>();
            }
        }
        if self.faces.is_some() {
            self.faces_finish();
        }
        self.times.gather += t2.elapsed().as_secs_f64();
    }

    /// Steps 4–5 of the sequential step in one sweep over the pairs: their geometry and
    /// mean-stress predictor (4) run just ahead of the pair law (5), far enough that both
    /// automata of the pair being updated have every predictor term summed. The pairs are sorted
    /// by (i, j), so automaton `x` is complete once every pair whose first automaton is ≤ `x`
    /// has had its geometry (`block_end[x]` pairs: one lattice layer ahead in a spatially
    /// ordered scene). The law then scatters its terms of the gather (`scatter_pair`). Every sum
    /// is taken in the order of the separate passes, by the same operations — bitwise the same
    /// state — but each pair is read once per step, while in cache, instead of twice.
    /// `homogenize`: scatter the stresses too (otherwise the forces only, [`StressOnDemand`]).
    fn wave_law(&mut self, law: &LawSettings, homogenize: bool) {
        if self.periodic.iter().all(Option::is_none) {
            self.wave_law_in::<false>(law, homogenize)
        } else {
            self.wave_law_in::<true>(law, homogenize)
        }
    }

    /// [`Self::wave_law`] with (`PER`) or without periodic axes.
    fn wave_law_in<const PER: bool>(&mut self, law: &LawSettings, homogenize: bool) {
        let per = self.periodic;
        let elastic = self.plastic.is_none() && !self.fracture;
        let (x, diam, coeffs, mat, vol) = (
            &self.x,
            &self.diameter,
            &self.coeffs,
            &self.material,
            &self.volume,
        );
        let ctx = LawContext {
            x,
            periodic: per,
            coeffs,
            mat,
            w: &self.w,
            mass: &self.mass,
            law,
        };
        let (block_end, sums) = (&self.ws.block_end, &mut self.ws.sums3);
        let (pairs, scratch, motion, dsm) = (
            &mut self.pairs,
            &mut self.scratch,
            &mut self.motion,
            &mut self.dsm,
        );
        let (f, torque, stress) = (&mut self.f, &mut self.torque, &mut self.stress);
        // Stresses on demand: plane strain's σ_zz history advances as each Δσ_m is finished
        // (`plane_strain_zz`'s operation; the eager path sets it with the division by Ω).
        let szz = if homogenize {
            &mut [][..]
        } else {
            &mut self.szz[..]
        };
        sums.clear();
        if elastic {
            f.fill(D::zero());
            torque.fill(D::Angular::default());
        }
        if homogenize {
            stress.fill(Sym3::default());
        }
        dsm.fill(0.0);
        let with_motion = !motion.is_empty();
        let (np, n) = (pairs.len(), x.len());
        // Δσ_m = K_m Σ q S Δr/r / Ω of an automaton whose terms are all summed (as 4b).
        let mut finish = |dsm: &mut [f64], i: usize| {
            dsm[i] = predictor_increment(coeffs, mat, vol, i, dsm[i]);
            if !szz.is_empty() {
                szz[i] += coeffs[mat[i] as usize].d * dsm[i];
            }
        };
        // Next pair for the geometry, next automaton whose predictor is finished.
        let (mut g, mut fin) = (0usize, 0usize);
        // The lane kernel of the bonded elastic law, where the dimension has it and the scene
        // needs nothing else of the law (bitwise the scalar law: `lanes`).
        let lanes = D::LANES && elastic && !with_motion && crate::lanes::enabled();
        const LW: usize = crate::lanes::W;
        let mut inp = crate::lanes::Inputs::default();
        for k0 in (0..np).step_by(CHUNK) {
            let mut acc = [0.0; 3];
            let k1 = (k0 + CHUNK).min(np);
            let mut k = k0;
            // A batch the kernel left to the scalar law runs pair by pair up to here.
            let mut scalar_until = k0;
            while k < k1 {
                if lanes && k >= scalar_until && k + LW <= k1 {
                    let mut need = k + 1;
                    for m in k..k + LW {
                        need = need.max((block_end[pairs[m].j as usize] as usize).max(m + 1));
                    }
                    geometry_until::<D, PER>(&per, x, diam, pairs, scratch, dsm, &mut g, need);
                    while fin < n && block_end[fin] as usize <= g {
                        finish(dsm, fin);
                        fin += 1;
                    }
                    let (pb, sb) = (&pairs[k..k + LW], &scratch[k..k + LW]);
                    lane_inputs::<D, PER>(&ctx, dsm, pb, sb, &mut inp);
                    if let Some(o) = D::bonded_lanes(&mut pairs[k..k + LW], &inp, law, true) {
                        for l in 0..LW {
                            let (p, s) = (&pairs[k + l], &mut scratch[k + l]);
                            s.fd = o.fd.0[l];
                            acc[0] += o.stored.0[l];
                            acc[1] += o.damped.0[l];
                            // (A bond slips nothing: the scalar path's +0 to acc[2] is a no-op.)
                            // The forces and torques the kernel computed as `scatter_pair`
                            // does, added in its order.
                            let (i, j) = (p.i as usize, p.j as usize);
                            let force = D::vec(o.force.get(l).into());
                            f[i] += force;
                            torque[i] += D::ang(o.torque_i.get(l).into());
                            f[j] -= force;
                            torque[j] += D::ang(o.torque_j.get(l).into());
                            if homogenize {
                                scatter_pair::<D, false, true, false, false>(
                                    p, s.fd, &p.n, f, torque, stress,
                                );
                            }
                        }
                        k += LW;
                        continue;
                    }
                    scalar_until = k + LW;
                }
                let need = (block_end[pairs[k].j as usize] as usize).max(k + 1);
                geometry_until::<D, PER>(&per, x, diam, pairs, scratch, dsm, &mut g, need);
                while fin < n && block_end[fin] as usize <= g {
                    finish(dsm, fin);
                    fin += 1;
                }
                let (p, s) = (&mut pairs[k], &mut scratch[k]);
                let ds = [dsm[p.i as usize], dsm[p.j as usize]];
                let o = if with_motion {
                    law_step::<D, true>(&ctx, p, s, Some(&mut motion[k]), ds)
                } else {
                    law_step::<D, false>(&ctx, p, s, None, ds)
                };
                acc[0] += o[0];
                acc[1] += o[1];
                acc[2] += o[2];
                k += 1;
                if p.kind == PairKind::Open {
                    continue;
                }
                if elastic && !homogenize {
                    scatter_pair::<D, true, false, false, false>(p, s.fd, &p.n, f, torque, stress);
                } else if elastic {
                    scatter_pair::<D, true, true, false, false>(p, s.fd, &p.n, f, torque, stress);
                } else {
                    scatter_pair::<D, false, true, true, false>(p, s.fd, &p.n, f, torque, stress);
                }
            }
            sums.push(acc);
        }
        while fin < n {
            finish(dsm, fin);
            fin += 1;
        }
    }

    /// Per-automaton reference data of the finite-strain faces.
    fn init_faces(&mut self) {
        use crate::finite_strain::{embed, inverse_or_identity, outer};
        let n = self.x.len();
        let mut a = vec![nalgebra::Matrix3::<f64>::zeros(); n];
        let f = self.faces.as_mut().expect("faces on");
        for (p, fp) in self.pairs.iter().zip(&f.pairs) {
            if fp.follows() {
                let o = outer::<D>(&fp.d_ref, &fp.d_ref);
                a[p.i as usize] += o;
                a[p.j as usize] += o;
            }
        }
        f.a_inv = a
            .iter()
            .map(|m| inverse_or_identity(&embed(*m, D::N)))
            .collect();
        f.f_prev = vec![nalgebra::Matrix3::identity(); n];
        f.f_now = vec![nalgebra::Matrix3::identity(); n];
        f.deps = vec![nalgebra::Matrix3::zeros(); n];
        f.omega0 = self.volume.clone();
    }

    /// Finite strain, before the law: each automaton's deformation gradient, volume and
    /// incremental strain; each pair's face (Nanson) and the kinematics that drive the law.
    fn faces_prepare(&mut self, dt: f64) {
        use crate::finite_strain::{apply, bisector, embed, face, outer, sym};
        let Some(fs) = self.faces.as_mut() else {
            return;
        };
        let n = self.x.len();
        // Fit over the bonds the automaton has now (broken bonds drop out of the fit).
        let mut b = vec![nalgebra::Matrix3::<f64>::zeros(); n];
        let mut a = vec![nalgebra::Matrix3::<f64>::zeros(); n];
        for (p, (fp, d1)) in self.pairs.iter().zip(fs.pairs.iter().zip(&self.face_d1)) {
            if fp.follows() && p.kind == PairKind::Bonded {
                let o = outer::<D>(d1, &fp.d_ref);
                b[p.i as usize] += o;
                b[p.j as usize] += o;
                let r = outer::<D>(&fp.d_ref, &fp.d_ref);
                a[p.i as usize] += r;
                a[p.j as usize] += r;
            }
        }
        let plane_stress = D::N == 2 && self.plane == PlaneMode::Stress;
        for i in 0..n {
            let ai = embed(a[i], D::N);
            // Too few bonds to span the space (a fragment edge): keep the last gradient.
            let det_ref = 1.0 / fs.a_inv[i].determinant();
            let Some(ainv) = ai
                .try_inverse()
                .filter(|_| ai.determinant().abs() > 1e-3 * det_ref.abs())
            else {
                fs.deps[i] = nalgebra::Matrix3::zeros();
                fs.f_now[i] = fs.f_prev[i];
                continue;
            };
            let mut f = embed(b[i], D::N) * ainv;
            if plane_stress {
                // The thickness follows from plastic incompressibility and the elastic volume
                // change tr σ/(3K): λ_z = (1 + (σ_xx + σ_yy)/(3K)) / det F_plane.
                let k = self.materials[self.material[i] as usize].bulk;
                let s = &self.stress[i];
                f[(2, 2)] = (1.0 + (s.xx + s.yy) / (3.0 * k)) / f.determinant();
            }
            let f = if f.determinant() > 0.0 && f[(2, 2)] > 0.0 {
                f
            } else {
                fs.f_prev[i]
            };
            let mid = (f + fs.f_prev[i]) * 0.5;
            let l = (f - fs.f_prev[i]) * crate::finite_strain::inverse_or_identity(&mid);
            fs.deps[i] = sym(&l);
            fs.f_now[i] = f;
            self.volume[i] = fs.omega0[i] * f.determinant();
        }
        self.face_kin.clear();
        for (k, (p, (fp, s))) in self
            .pairs
            .iter()
            .zip(fs.pairs.iter().zip(&self.scratch))
            .enumerate()
        {
            let (i, j) = (p.i as usize, p.j as usize);
            let d1 = self.face_d1[k];
            let r1 = s.r1;
            let b1 = d1 * (1.0 / r1);
            let r0 = fp.b_prev.norm2().sqrt();
            let b0 = fp.b_prev * (1.0 / r0);
            let bh = bisector::<D>(&b0, &b1);
            let du = (d1 - fp.b_prev)
                - D::cross_wa(
                    &((self.w[i] * p.q_ij + self.w[j] * (r0 - p.q_ij)) * dt),
                    &bh,
                );
            let (area, m1, ueff) = if fp.follows() && p.kind == PairKind::Bonded {
                let fbar = (fs.f_now[i] + fs.f_now[j]) * 0.5;
                let (area, m1) = face::<D>(&fbar, fp);
                let mh = bisector::<D>(&p.n, &m1);
                let de = (fs.deps[i] + fs.deps[j]) * 0.5;
                (area, m1, du + apply::<D>(&de, &(mh - bh)) * r0)
            } else {
                (p.area, if p.kind == PairKind::Open { p.n } else { b1 }, du)
            };
            let mh = bisector::<D>(&p.n, &m1);
            let dr = ueff.dot(&m1);
            let drw = du.dot(&m1);
            let k = Kinematics {
                n1: m1,
                nh: mh,
                r1,
                dr,
                du_t: ueff - m1 * dr,
                dr_work: drw,
                du_t_work: du - m1 * drw,
            };
            // Volumetric share for the predictor: S (Δu·m_h)/r, exact with Σ q S b⊗m = Ω I.
            self.face_kin.push((k, area * du.dot(&mh) / r0, area));
        }
    }

    /// Finite strain, after the step: remember this step's gradients and bond vectors.
    fn faces_finish(&mut self) {
        if let Some(fs) = self.faces.as_mut() {
            std::mem::swap(&mut fs.f_prev, &mut fs.f_now);
            for (fp, d1) in fs.pairs.iter_mut().zip(&self.face_d1) {
                fp.b_prev = *d1;
            }
        }
    }

    /// The pair law in finite-strain scenes (sequential): the face kinematics of
    /// [`Self::faces_prepare`] drive [`update_pair_with`]. `scatter`: each pair adds its terms
    /// of the stress homogenization (before the division by the volume) to its two automata
    /// (bitwise the stress gather's sums, which it replaces).
    fn faces_law(&mut self, law: &LawSettings, scatter: bool) {
        let (mut st, mut dm, mut sl) = (0.0, 0.0, 0.0);
        if scatter {
            self.stress.fill(Sym3::default());
        }
        for k in 0..self.pairs.len() {
            let p = &mut self.pairs[k];
            if p.kind == PairKind::Open {
                self.scratch[k].fd = 0.0;
                if let Some(m) = self.motion.get_mut(k) {
                    m.heat = 0.0;
                }
                continue;
            }
            let (i, j) = (p.i as usize, p.j as usize);
            let side = |i: usize| {
                let c = &self.coeffs[self.material[i] as usize];
                Side::<D> {
                    g: c.g,
                    d: c.d,
                    dsm: self.dsm[i],
                    pm: c.pm,
                    w: self.w[i],
                }
            };
            let (kin, _, area) = self.face_kin[k];
            let split = p.q_ij / p.r;
            // The face area changes within the step: the work uses the mean of the two ends'
            // forces, S₀ t₀ and S₁ t₁, so the part booked with S₁ t₀ is corrected below.
            let (s_old, t0) = (p.area, (p.sigma_mean(), p.tau_mean()));
            p.area = area;
            let mass = &self.mass;
            let mr = || mass[i] * mass[j] / (mass[i] + mass[j]);
            let mut o = update_pair_with(p, &kin, &side(i), &side(j), mr, law);
            o.stored += 0.5 * (s_old - area) * (t0.0 * kin.dr_work + t0.1.dot(&kin.du_t_work));
            // Keep the split of the bond at the contact point in proportion.
            p.q_ij = split * p.r;
            self.scratch[k].fd = o.damping_force;
            if let Some(m) = self.motion.get_mut(k) {
                *m = PairMotion {
                    deq: o.strain_increment(kin.r1),
                    dr: kin.dr_work,
                    dut: kin.du_t_work,
                    heat: o.damped + o.slip,
                };
            }
            if p.kind == PairKind::Contact && p.sig_i == 0.0 && p.sig_j == 0.0 {
                p.kind = PairKind::Open;
            } else if scatter {
                let b = arm(p, k, &self.face_d1, &self.scratch[k], true);
                scatter_pair::<D, false, true, true, true>(
                    p,
                    0.0,
                    &b,
                    &mut [],
                    &mut [],
                    &mut self.stress,
                );
            }
            st += o.stored;
            dm += o.damped;
            sl += o.slip;
        }
        self.ledger.stored += st;
        self.ledger.damping += dm;
        self.ledger.friction += sl;
    }

    /// Plane strain: σ_zz follows Δσ_zz = D Δσ_m (tracked in `szz`; written into the stresses
    /// `into_stress`).
    fn plane_strain_zz(&mut self, into_stress: bool) {
        if !self.szz.is_empty() {
            for i in 0..self.x.len() {
                let c = &self.coeffs[self.material[i] as usize];
                self.szz[i] += c.d * self.dsm[i];
                if into_stress {
                    self.stress[i].zz = self.szz[i];
                }
            }
        }
    }

    /// Per automaton over its pairs: the force and torque (`FORCE`) and the homogenized
    /// stress `σ_i = (1/Ω_i) Σ q S n ⊗ (σ_i n + τ_i)` (`STRESS`); `PARTIAL` weighs partly broken
    /// bonds (scenes with fracture). Const parameters, so each variant is compiled without the
    /// branches of the others.
    fn gather<const FORCE: bool, const STRESS: bool, const PARTIAL: bool, const FACES: bool>(
        &mut self,
    ) {
        let (want_force, want_stress) = (FORCE, STRESS);
        let par = self.pool.is_some();
        let pairs = &self.pairs;
        let scratch = &self.scratch;
        let face_d1 = &self.face_d1[..];
        let adj = &self.adj;
        let start = &self.adj_start;
        let vol = &self.volume;
        let sl = self.sleep.as_ref().and_then(SleepState::view);
        let body = |(i, ((f, t), s)): GatherItem<'_, D>| {
            if !crate::sleep::gathered(sl, i) {
                // None of its pairs changed: force, torque and stress stand.
                return;
            }
            let mut fi = D::zero();
            let mut ti = D::Angular::default();
            let mut si = Sym3::default();
            for &e in &adj[start[i] as usize..start[i + 1] as usize] {
                let k = (e >> 1) as usize;
                let p = &pairs[k];
                if p.kind == PairKind::Open {
                    continue;
                }
                let side_j = e & 1 == 1;
                let (wn, wt) = if PARTIAL { p.weights() } else { (1.0, 1.0) };
                let b = arm(p, k, face_d1, &scratch[k], FACES);
                if want_force {
                    let tau = p.tau_mean() * (wt * p.area);
                    let force = p.n * (wn * p.sigma_mean() * p.area + scratch[k].fd) + tau;
                    let arm = if FACES {
                        D::cross_ab(&b, &force)
                    } else {
                        D::cross_ab(&p.n, &tau)
                    };
                    if side_j {
                        fi -= force;
                        ti += arm * p.q_ji() - p.moment;
                    } else {
                        fi += force;
                        ti += arm * p.q_ij + p.moment;
                    }
                }
                if want_stress {
                    let (q, tr) = side_traction(p, side_j, wn, wt);
                    D::add_sym_outer(&mut si, q * p.area, &b, &tr);
                }
            }
            if want_force {
                *f = fi;
                *t = ti;
            }
            if want_stress {
                *s = si.scale(1.0 / vol[i]);
            }
        };
        let f = &mut self.f;
        let torque = &mut self.torque;
        let stress = &mut self.stress;
        // Forces only: the stress array is not touched (it is empty while the stresses are
        // computed on demand).
        let forces = |(i, (f, t)): (usize, (&mut D::Vector, &mut D::Angular))| {
            body((i, ((f, t), &mut Sym3::default())))
        };
        Self::run(&self.pool, || {
            if !want_stress {
                if par {
                    f.par_iter_mut()
                        .zip(torque.par_iter_mut())
                        .enumerate()
                        .for_each(forces)
                } else {
                    f.iter_mut()
                        .zip(torque.iter_mut())
                        .enumerate()
                        .for_each(forces)
                }
            } else if par {
                f.par_iter_mut()
                    .zip(torque.par_iter_mut())
                    .zip(stress.par_iter_mut())
                    .enumerate()
                    .for_each(body)
            } else {
                f.iter_mut()
                    .zip(torque.iter_mut())
                    .zip(stress.iter_mut())
                    .enumerate()
                    .for_each(body)
            }
        });
    }

    /// Leave this step's stresses to be computed when read ([`StressOnDemand`]): the eager array's
    /// buffer (or the last step's cache) becomes the spare the next read computes into.
    fn defer_stresses(&mut self) {
        let od = &mut self.on_demand;
        let spare = od
            .spare
            .get_mut()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if !od.stale {
            *spare = std::mem::take(&mut self.stress);
            od.stale = true;
        } else if let Some(v) = od.cache.take() {
            *spare = v;
        }
    }

    /// Make the stress array current: stresses left to be computed on demand are computed (or
    /// taken from this step's cache) into it.
    fn settle_stresses(&mut self) {
        if !self.on_demand.stale {
            return;
        }
        let out = match self.on_demand.cache.take() {
            Some(v) => v,
            None => {
                let mut v = std::mem::take(
                    self.on_demand
                        .spare
                        .get_mut()
                        .unwrap_or_else(std::sync::PoisonError::into_inner),
                );
                self.homogenize_into(&mut v);
                v
            }
        };
        self.stress = out;
        self.on_demand.stale = false;
    }

    /// The homogenized stresses of the pairs' current state into `out`, as the step of an elastic
    /// scene without faces or sleeping regions computes them: the gather (in adjacency order, the
    /// law's scatter order), the surface correction, plane strain's σ_zz.
    fn homogenize_into(&self, out: &mut Vec<Sym3>) {
        D::homogenize_into(self, out)
    }

    fn homogenize_into_impl(&self, out: &mut Vec<Sym3>) {
        out.clear();
        out.resize(self.x.len(), Sym3::default());
        let (pairs, adj, start, vol) = (&self.pairs, &self.adj, &self.adj_start, &self.volume);
        let body = |(i, s): (usize, &mut Sym3)| {
            let mut si = Sym3::default();
            for &e in &adj[start[i] as usize..start[i + 1] as usize] {
                let p = &pairs[(e >> 1) as usize];
                if p.kind == PairKind::Open {
                    continue;
                }
                let (q, tr) = side_traction(p, e & 1 == 1, 1.0, 1.0);
                D::add_sym_outer(&mut si, q * p.area, &p.n, &tr);
            }
            *s = si.scale(1.0 / vol[i]);
        };
        let par = self.pool.is_some();
        Self::run(&self.pool, || {
            if par {
                out.par_iter_mut().enumerate().for_each(body)
            } else {
                out.iter_mut().enumerate().for_each(body)
            }
        });
        self.surface_correct_into(out);
        for (s, &z) in out.iter_mut().zip(&self.szz) {
            s.zz = z;
        }
    }

    /// The surface correction of the homogenized stress ([`Settings::surface_correction`]):
    /// `σ_i = sym(A_i⁻¹ T_i)`, `A_i = Σ q S b⊗m`, `T_i = Σ q S b⊗t` over the faces `i` has (the
    /// in-plane block in 2D). For a homogeneous σ, `t = σ m` and `T = A σ`, so this recovers σ
    /// from any set of faces that spans the space; where `A_i = Ω_i I` (interior) the gather's
    /// value is kept bitwise.
    fn surface_correct(&mut self) {
        let mut stress = std::mem::take(&mut self.stress);
        self.surface_correct_into(&mut stress);
        self.stress = stress;
    }

    /// [`Simulation::surface_correct`] of the stresses `stress`.
    fn surface_correct_into(&self, stress: &mut [Sym3]) {
        if !self.settings.surface_correction {
            return;
        }
        let n = D::N;
        let faces = self.faces.is_some();
        let fracture = self.fracture;
        let (pairs, scratch, face_d1, adj, start, vol) = (
            &self.pairs,
            &self.scratch,
            &self.face_d1[..],
            &self.adj,
            &self.adj_start,
            &self.volume,
        );
        let sl = self.sleep.as_ref().and_then(SleepState::view);
        let body = |(i, st): (usize, &mut Sym3)| {
            if !crate::sleep::gathered(sl, i) {
                return;
            }
            let mut a = [[0.0f64; 3]; 3];
            let mut t = [[0.0f64; 3]; 3];
            for &e in &adj[start[i] as usize..start[i + 1] as usize] {
                let k = (e >> 1) as usize;
                let p = &pairs[k];
                if p.kind == PairKind::Open {
                    continue;
                }
                let side_j = e & 1 == 1;
                let (wn, wt) = if fracture { p.weights() } else { (1.0, 1.0) };
                let b = arm(p, k, face_d1, &scratch[k], faces);
                let (q, tr) = side_traction(p, side_j, wn, wt);
                let (b3, m3, t3) = (D::to3(&b), D::to3(&p.n), D::to3(&tr));
                let w = q * p.area;
                for r in 0..n {
                    for c in 0..n {
                        a[r][c] += w * b3[r] * m3[c];
                        t[r][c] += w * b3[r] * t3[c];
                    }
                }
            }
            let om = vol[i];
            let mut dev: f64 = 0.0;
            let mut tr_a = 0.0;
            for r in 0..n {
                tr_a += a[r][r];
                for c in 0..n {
                    let id = if r == c { om } else { 0.0 };
                    dev = dev.max((a[r][c] - id).abs());
                }
            }
            if dev <= 1e-9 * om {
                return;
            }
            // det and inverse of the n×n block.
            let (det, inv) = if n == 2 {
                let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
                let mut inv = [[0.0; 3]; 3];
                inv[0][0] = a[1][1] / det;
                inv[0][1] = -a[0][1] / det;
                inv[1][0] = -a[1][0] / det;
                inv[1][1] = a[0][0] / det;
                (det, inv)
            } else {
                let m = nalgebra::Matrix3::from_fn(|r, c| a[r][c]);
                let det = m.determinant();
                let inv = m.try_inverse().unwrap_or_else(nalgebra::Matrix3::zeros);
                (det, [0, 1, 2].map(|r| [0, 1, 2].map(|c| inv[(r, c)])))
            };
            let iso = (tr_a / n as f64).powi(n as i32);
            if det.is_nan() || det <= 0.05 * iso {
                return;
            }
            let mut sg = [[0.0; 3]; 3];
            for r in 0..n {
                for c in 0..n {
                    sg[r][c] = (0..n).map(|k| inv[r][k] * t[k][c]).sum();
                }
            }
            st.xx = sg[0][0];
            st.yy = sg[1][1];
            st.xy = 0.5 * (sg[0][1] + sg[1][0]);
            if n == 3 {
                st.zz = sg[2][2];
                st.yz = 0.5 * (sg[1][2] + sg[2][1]);
                st.xz = 0.5 * (sg[0][2] + sg[2][0]);
            }
        };
        let par = self.pool.is_some();
        Self::run(&self.pool, || {
            if par {
                stress.par_iter_mut().enumerate().for_each(body)
            } else {
                stress.iter_mut().enumerate().for_each(body)
            }
        });
    }

    /// Wilkins' radial return of every plastic automaton (formulation §4). Sets the affine
    /// correction `σ_side ← α σ_side + β`, `τ_side ← α τ_side` of its pair forces. In plane stress
    /// the return is repeated with the elastic removal of the σ_zz it creates until the state is
    /// on the yield surface with σ_zz = 0.
    fn radial_return(&mut self) {
        let Some(pl) = self.plastic.as_mut() else {
            return;
        };
        let plane_stress = D::N == 2 && self.plane == PlaneMode::Stress;
        let n = self.x.len();
        let PlasticState {
            ep,
            wp,
            dwp,
            alpha,
            beta,
            temperature,
            ..
        } = pl;
        let temperature = &*temperature;
        // The optional per-automaton outputs, chunked alike (none where absent).
        let szz = Some(&mut self.szz[..]).filter(|z| !z.is_empty());
        let heat = self.heat.as_mut().map(|h| &mut h.plastic[..]);
        type Job<'a> = (
            usize,
            (
                (
                    (
                        (
                            ((&'a mut [Sym3], &'a mut [f64]), &'a mut [f64]),
                            &'a mut [f64],
                        ),
                        &'a mut [f64],
                    ),
                    &'a mut [f64],
                ),
                (Option<&'a mut [f64]>, Option<&'a mut [f64]>),
            ),
        );
        let materials = &self.materials;
        let material = &self.material;
        let volume = &self.volume;
        let body = |(c, ((((((stress, ep), wp), dwp), alpha), beta), (mut szz, mut heat))): Job<
            '_,
        >|
         -> f64 {
            let mut dissipated = 0.0;
            for l in 0..stress.len() {
                let i = c * RETURN_CHUNK + l;
                let mat = &materials[material[i] as usize];
                let Some(p) = mat.plasticity.as_ref() else {
                    alpha[l] = 1.0;
                    beta[l] = 0.0;
                    continue;
                };
                let g = mat.shear;
                let temp = temperature.get(i).copied().unwrap_or(293.15);
                let tf = match &p.temperature_factor {
                    Some(f) => f(temp),
                    None => 1.0,
                };
                dwp[l] = 0.0;
                let mut s = stress[l];
                let (mut al, mut be) = (1.0, 0.0);
                let lam = mat.lame();
                let zz_coupling = lam / (lam + 2.0 * g);
                for _ in 0..if plane_stress { 12 } else { 1 } {
                    let r = match &p.thermal_curves {
                        Some(tc) => crate::plasticity::radial_return_with(
                            |e| tc.segment(e, temp),
                            s.von_mises(),
                            ep[l],
                            g,
                        ),
                        None => crate::plasticity::radial_return(
                            &p.hardening,
                            s.von_mises(),
                            ep[l],
                            g,
                            tf,
                        ),
                    };
                    if r.dep == 0.0 {
                        break;
                    }
                    ep[l] += r.dep;
                    wp[l] += r.work;
                    dwp[l] += r.work;
                    dissipated += r.work * volume[i];
                    if let Some(h) = heat.as_deref_mut() {
                        h[l] += r.work * volume[i];
                    }
                    let m = s.mean();
                    let dev = s.deviator().scale(r.factor);
                    s = dev.add(&Sym3::iso(m));
                    al *= r.factor;
                    be = be * r.factor + m * (1.0 - r.factor);
                    if plane_stress {
                        // Remove the σ_zz the return created by an elastic ε_zz: in-plane
                        // Δσ = −σ_zz λ/(λ + 2G), isotropic in the plane.
                        let c = -s.zz * zz_coupling;
                        s.xx += c;
                        s.yy += c;
                        s.zz = 0.0;
                        be += c;
                    }
                }
                if let Some(z) = szz.as_deref_mut() {
                    z[l] = s.zz;
                }
                stress[l] = s;
                alpha[l] = al;
                beta[l] = be;
            }
            dissipated
        };
        let par = self.pool.is_some();
        let (stress, sums) = (&mut self.stress, &mut self.ws.sums1);
        Self::run(&self.pool, || {
            if par {
                stress
                    .par_chunks_mut(RETURN_CHUNK)
                    .zip(ep.par_chunks_mut(RETURN_CHUNK))
                    .zip(wp.par_chunks_mut(RETURN_CHUNK))
                    .zip(dwp.par_chunks_mut(RETURN_CHUNK))
                    .zip(alpha.par_chunks_mut(RETURN_CHUNK))
                    .zip(beta.par_chunks_mut(RETURN_CHUNK))
                    .zip(opt_par_chunks(szz, n, RETURN_CHUNK).zip(opt_par_chunks(
                        heat,
                        n,
                        RETURN_CHUNK,
                    )))
                    .enumerate()
                    .map(body)
                    .collect_into_vec(sums)
            } else {
                sums.clear();
                sums.extend(
                    stress
                        .chunks_mut(RETURN_CHUNK)
                        .zip(ep.chunks_mut(RETURN_CHUNK))
                        .zip(wp.chunks_mut(RETURN_CHUNK))
                        .zip(dwp.chunks_mut(RETURN_CHUNK))
                        .zip(alpha.chunks_mut(RETURN_CHUNK))
                        .zip(beta.chunks_mut(RETURN_CHUNK))
                        .zip(opt_chunks(szz, RETURN_CHUNK).zip(opt_chunks(heat, RETURN_CHUNK)))
                        .enumerate()
                        .map(body),
                )
            }
        });
        // Summed chunk by chunk in automaton order (the same for any thread count).
        let dissipated = self.ws.sums1.iter().fold(0.0, |a, x| a + x);
        pl.dissipated += dissipated;
        self.ledger.plastic += dissipated;
        self.ledger.stored -= dissipated;
    }

    /// The passes over the pairs after the radial return (step 6 of the pipeline):
    ///
    /// 1. **Plastic correction** (scenes with plasticity): each automaton's radial return applied
    ///    to its side of every pair. The step's stored work was booked with the trial forces at
    ///    its end; the return happens at fixed geometry after it, so half the drop of the end
    ///    force times the step's displacement is taken back (the trapezoid then uses the forces
    ///    the automata actually felt).
    /// 2. **Drucker–Prager bond breaking** (scenes with fracture, formulation §5): the contact
    ///    stress (the two automata's tensors interpolated to the contact point, with the pair's
    ///    own traction on the face) is checked against `σ_eq = ½(a+1)σ_int + (3/2)(a−1)σ_m ≥ σ_c`,
    ///    `a = σ_c/σ_t`; the bonded fraction φ then falls by the material's breaking law, and
    ///    contacts compressed to yield accumulate plastic work toward a bond (§6). Events are
    ///    recorded in pair order. The break happens at fixed geometry after the step's work was
    ///    booked with the pair's end force, so, as in 1, half the drop of the end force times
    ///    the step's displacement is taken back. (Without it a bond that opens within one step —
    ///    a fast tear moves a pair farther in a step than its elastic stretch at the break —
    ///    leaves half its last force's work booked and the ledger open by several per cent.)
    /// 3. `fuse` (sequential, every pair computed): each pair, once corrected and checked, also
    ///    scatters its force and torques to its two automata in the same pass (`scatter_pair`,
    ///    with the face arm in finite-strain scenes): bitwise the force gather's sums, which it
    ///    replaces — one pass over the pairs instead of three. Otherwise the caller gathers.
    ///
    /// The pairs are visited in fixed chunks (in parallel when the simulation has a pool and
    /// `fuse` is off); each chunk's ledger corrections, events and counts are merged in chunk
    /// order — all of the corrections' first, then the breaks' — so the events come in pair
    /// order and every sum is the same for any thread count, fused or not.
    fn finish_pairs(&mut self, dt: f64, fuse: bool) {
        let plastic = self.plastic.as_ref();
        let fracture = self.fracture;
        if plastic.is_none() && !fracture {
            return;
        }
        self.ws.criterion.clear();
        self.ws
            .criterion
            .extend(self.materials.iter().map(|m| match &m.fracture {
                Some(fr) => {
                    let a = fr.compressive / fr.tensile;
                    [0.5 * (a + 1.0), 1.5 * (a - 1.0)]
                }
                None => [0.0; 2],
            }));
        let ctx = BreakContext::<D> {
            criterion: &self.ws.criterion,
            stress: &self.stress,
            materials: &self.materials,
            material: &self.material,
            motion: &self.motion,
            w: &self.w,
            plastic,
            thickness: self.thickness,
            dt,
            step: self.steps + 1,
            time: self.time + dt,
            sleep: self.sleep.as_ref().and_then(SleepState::view),
        };
        let ab = plastic.map(|pl| (&pl.alpha[..], &pl.beta[..]));
        let correct = |(pc, sc): (&mut [Pair<D>], &[PairMotion<D>])| -> f64 {
            let Some((alpha, beta)) = ab else {
                return 0.0;
            };
            let mut back = 0.0;
            for (p, s) in pc.iter_mut().zip(sc) {
                if p.kind == PairKind::Open {
                    continue;
                }
                let (i, j) = (p.i as usize, p.j as usize);
                if alpha[i] == 1.0 && alpha[j] == 1.0 {
                    continue;
                }
                let (s0, t0) = (p.sigma_mean(), p.tau_mean());
                if alpha[i] != 1.0 {
                    p.sig_i = alpha[i] * p.sig_i + beta[i];
                    p.tau_i *= alpha[i];
                }
                if alpha[j] != 1.0 {
                    p.sig_j = alpha[j] * p.sig_j + beta[j];
                    p.tau_j *= alpha[j];
                }
                let (wn, wt) = p.weights();
                back += 0.5
                    * p.area
                    * (wn * (s0 - p.sigma_mean()) * s.dr + wt * (t0 - p.tau_mean()).dot(&s.dut));
            }
            back
        };
        // Each chunk's results go to its own buffer, kept from step to step (its event list
        // keeps its capacity: breaking allocates nothing once sized either).
        let brk = |(c, (pc, out)): (usize, (&mut [Pair<D>], &mut BreakChunk))| {
            out.back = 0.0;
            out.broken = 0;
            out.formed = 0;
            out.events.clear();
            for (l, p) in pc.iter_mut().enumerate() {
                ctx.pair(c * CHUNK + l, p, out);
            }
        };
        let par = self.pool.is_some();
        let faces = self.faces.is_some();
        let motion = &self.motion;
        let (pairs, backs, outs) = (&mut self.pairs, &mut self.ws.sums1, &mut self.ws.breaks);
        if fracture {
            outs.resize_with(pairs.len().div_ceil(CHUNK), BreakChunk::default);
        }
        if fuse {
            let (f, torque) = (&mut self.f, &mut self.torque);
            let (fd, face_d1) = (&self.scratch, &self.face_d1[..]);
            f.fill(D::zero());
            torque.fill(D::Angular::default());
            backs.clear();
            for (c, (pc, sc)) in pairs
                .chunks_mut(CHUNK)
                .zip(motion.chunks(CHUNK))
                .enumerate()
            {
                if plastic.is_some() {
                    backs.push(correct((&mut *pc, sc)));
                }
                if fracture {
                    brk((c, (&mut *pc, &mut outs[c])));
                }
                for (l, p) in pc.iter().enumerate() {
                    if p.kind == PairKind::Open {
                        continue;
                    }
                    let k = c * CHUNK + l;
                    if faces {
                        let b = arm(p, k, face_d1, &fd[k], true);
                        scatter_pair::<D, true, false, true, true>(
                            p,
                            fd[k].fd,
                            &b,
                            f,
                            torque,
                            &mut [],
                        );
                    } else {
                        scatter_pair::<D, true, false, true, false>(
                            p,
                            fd[k].fd,
                            &p.n,
                            f,
                            torque,
                            &mut [],
                        );
                    }
                }
            }
        } else {
            Self::run(&self.pool, || {
                if plastic.is_some() {
                    if par {
                        pairs
                            .par_chunks_mut(CHUNK)
                            .zip(motion.par_chunks(CHUNK))
                            .map(correct)
                            .collect_into_vec(backs)
                    } else {
                        backs.clear();
                        backs.extend(
                            pairs
                                .chunks_mut(CHUNK)
                                .zip(motion.chunks(CHUNK))
                                .map(correct),
                        )
                    }
                }
                if fracture {
                    if par {
                        pairs
                            .par_chunks_mut(CHUNK)
                            .zip(outs.par_iter_mut())
                            .enumerate()
                            .for_each(brk)
                    } else {
                        pairs
                            .chunks_mut(CHUNK)
                            .zip(outs.iter_mut())
                            .enumerate()
                            .for_each(brk)
                    }
                }
            });
        }
        if plastic.is_some() {
            for &b in &self.ws.sums1 {
                self.ledger.stored -= b;
            }
        }
        if fracture {
            for o in &mut self.ws.breaks {
                self.ledger.stored -= o.back;
                self.broken += o.broken;
                self.formed += o.formed;
                self.events.extend_from_slice(&o.events);
            }
        }
    }

    // ----- boundary conditions -------------------------------------------------------------

    fn members(&self, g: GroupId) -> Result<Vec<u32>> {
        self.groups
            .get(g.0)
            .map(|m| m.1.clone())
            .ok_or(McaError::BadIndex {
                what: "group",
                index: g.0,
                len: self.groups.len(),
            })
    }

    fn release_members(&mut self, members: &[u32]) {
        for g in &mut self.motions {
            let keep: Vec<bool> = g.members.iter().map(|m| !members.contains(m)).collect();
            let mut k = 0;
            g.members.retain(|_| {
                k += 1;
                keep[k - 1]
            });
            let mut k = 0;
            g.x_ref.retain(|_| {
                k += 1;
                keep[k - 1]
            });
            g.dx.truncate(g.members.len());
        }
        self.motions.retain(|g| !g.members.is_empty());
        for &i in members {
            self.kind[i as usize] = FREE;
        }
    }

    /// Fix a group in place (zero velocity and spin).
    pub fn fix(&mut self, g: GroupId) -> Result<()> {
        let m = self.members(g)?;
        self.release_members(&m);
        for &i in &m {
            let i = i as usize;
            self.kind[i] = FIXED;
            self.ledger.external -=
                0.5 * (self.mass[i] * self.v[i].norm2() + self.inertia[i] * self.w[i].norm2());
            self.v[i] = D::zero();
            self.w[i] = D::Angular::default();
        }
        Ok(())
    }

    /// Prescribe a rigid motion for a group from now on (positions, velocities and spins are set
    /// every step; the work the grip does is counted as external work).
    pub fn prescribe(&mut self, g: GroupId, motion: Motion<D>) -> Result<()> {
        if !(motion.velocity.is_finite()
            && motion.angular_velocity.is_finite()
            && motion.center.is_finite())
        {
            return Err(McaError::Invalid(format!(
                "prescribed motion has a non-finite component: {motion:?}"
            )));
        }
        let m = self.members(g)?;
        self.release_members(&m);
        let x_ref = m.iter().map(|&i| self.x[i as usize]).collect();
        for &i in &m {
            self.kind[i as usize] = MOVED;
        }
        if let Some(sl) = self.sleep.as_mut() {
            // Moved from the next step on: awake now, so their pairs are computed in it.
            let woken: Vec<u32> = m
                .iter()
                .copied()
                .filter(|&i| sl.flags[i as usize] & AWAKE == 0)
                .collect();
            for &i in &woken {
                sl.flags[i as usize] |= AWAKE;
            }
            let (adj, start, pairs) = (&self.adj, &self.adj_start, &self.pairs);
            sl.relive_around(&woken, |k| partners(adj, start, pairs, k));
        }
        self.motions.push(MotionGroup {
            dx: vec![D::zero(); m.len()],
            members: m,
            x_ref,
            motion,
            t_start: self.time,
        });
        Ok(())
    }

    /// Release a group: its automata move freely again.
    pub fn release(&mut self, g: GroupId) -> Result<()> {
        let m = self.members(g)?;
        self.release_members(&m);
        Ok(())
    }

    /// Apply a total force `force` (N), shared equally by the automata of a group, from now on
    /// (replacing an earlier force on the same group).
    pub fn apply_force(&mut self, g: GroupId, force: D::Vector) -> Result<()> {
        if !force.is_finite() {
            return Err(McaError::Invalid(format!(
                "applied force {force:?} is not finite"
            )));
        }
        let m = self.members(g)?;
        if self.f_ext.is_empty() {
            self.f_ext = vec![D::zero(); self.x.len()];
        }
        if let Some(k) = self.forces.iter().position(|(mm, _)| *mm == m) {
            let old = self.forces[k].1 * (1.0 / m.len() as f64);
            for &i in &m {
                self.f_ext[i as usize] -= old;
            }
            self.forces.remove(k);
        }
        let per = force * (1.0 / m.len() as f64);
        for &i in &m {
            self.f_ext[i as usize] += per;
        }
        self.forces.push((m, force));
        Ok(())
    }

    /// Apply a traction `t` (Pa) over an area `area` (m²) to a group: a total force `t·area`.
    pub fn apply_traction(&mut self, g: GroupId, traction: D::Vector, area: f64) -> Result<()> {
        positive("traction area (m²)", area)?;
        self.apply_force(g, traction * area)
    }

    /// Stretch a periodic axis by `strain` (dimensionless): the cell length and every automaton's
    /// coordinate along it are scaled by `1 + strain` about the cell origin (an affine remap).
    pub fn deform_periodic(&mut self, axis: usize, strain: f64) -> Result<()> {
        let p = self
            .periodic
            .get(axis)
            .copied()
            .flatten()
            .ok_or_else(|| McaError::Invalid(format!("axis {axis} is not periodic")))?;
        if !(strain.is_finite() && strain > -0.5 && strain < 0.5) {
            return Err(McaError::OutOfRange {
                name: "periodic strain increment",
                value: strain,
                allowed: "−0.5 < ε < 0.5",
            });
        }
        let s = 1.0 + strain;
        self.cell_deformed = true;
        for x in &mut self.x {
            x[axis] = p.origin + (x[axis] - p.origin) * s;
        }
        for g in &mut self.motions {
            for x in &mut g.x_ref {
                x[axis] = p.origin + (x[axis] - p.origin) * s;
            }
        }
        self.periodic[axis] = Some(PeriodicAxis {
            origin: p.origin,
            length: p.length * s,
        });
        Ok(())
    }

    // ----- state access ----------------------------------------------------------------------

    /// Number of automata.
    pub fn len(&self) -> usize {
        self.x.len()
    }
    /// Whether there are no automata.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Time step Δt (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// The critical step of the scene and what sets it.
    pub fn critical_step(&self) -> Option<&CriticalStep> {
        self.critical.as_ref()
    }
    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Positions (m).
    pub fn positions(&self) -> &[D::Vector] {
        &self.x
    }
    /// Positions at creation (m).
    pub fn reference_positions(&self) -> &[D::Vector] {
        &self.x_ref
    }
    /// Velocities (m/s).
    pub fn velocities(&self) -> &[D::Vector] {
        &self.v
    }
    /// Angular velocities (rad/s; a scalar about z in 2D).
    pub fn angular_velocities(&self) -> &[D::Angular] {
        &self.w
    }
    /// Orientations (rad in 2D; unit quaternions in 3D).
    pub fn orientations(&self) -> &[D::Rotation] {
        &self.rot
    }
    /// Internal forces (N) from the last step.
    pub fn forces(&self) -> &[D::Vector] {
        &self.f
    }
    /// Torques (N·m) from the last step.
    pub fn torques(&self) -> &[D::Angular] {
        &self.torque
    }
    /// Stress tensors (Pa), homogenized from the pairs (formulation §3); in 2D plane strain with
    /// the tracked σ_zz. A scene whose step does not read them (elastic, without finite-strain
    /// faces or sleeping regions) has them computed here from the pairs' current state, the
    /// first time they are read after a step: bitwise the values the step would have computed,
    /// at the cost of one gather over the pairs per step in which they are read.
    pub fn stresses(&self) -> &[Sym3] {
        let od = &self.on_demand;
        if !od.stale {
            return &self.stress;
        }
        od.cache.get_or_init(|| {
            let mut out = std::mem::take(
                &mut *od
                    .spare
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner),
            );
            self.homogenize_into(&mut out);
            out
        })
    }
    /// Mean stress `tr σ/3` of automaton `i` (Pa); in plane stress `(σ_xx + σ_yy)/2`.
    pub fn mean_stress(&self, i: usize) -> f64 {
        let s = &self.stresses()[i];
        if D::N == 2 && self.plane == PlaneMode::Stress {
            0.5 * (s.xx + s.yy)
        } else {
            s.mean()
        }
    }
    /// Von Mises stress of automaton `i` (Pa).
    pub fn von_mises(&self, i: usize) -> f64 {
        self.stresses()[i].von_mises()
    }
    /// Equivalent plastic strain of each automaton (empty in a scene without plasticity).
    pub fn plastic_strain(&self) -> &[f64] {
        self.plastic
            .as_ref()
            .map(|p| p.ep.as_slice())
            .unwrap_or(&[])
    }
    /// Accumulated plastic work density of each automaton (J/m³; empty without plasticity).
    pub fn plastic_work_density(&self) -> &[f64] {
        self.plastic
            .as_ref()
            .map(|p| p.wp.as_slice())
            .unwrap_or(&[])
    }
    /// Set the temperature (K) of every automaton for temperature-dependent yield (the thermal
    /// crate's hook); ignored in a scene without plasticity.
    pub fn set_temperatures(&mut self, t: &[f64]) -> Result<()> {
        if t.len() != self.x.len() {
            return Err(McaError::Invalid(format!(
                "{} temperatures for {} automata",
                t.len(),
                self.x.len()
            )));
        }
        if let Some(p) = self.plastic.as_mut() {
            p.temperature.clear();
            p.temperature.extend_from_slice(t);
        }
        Ok(())
    }
    /// Masses (kg).
    pub fn masses(&self) -> &[f64] {
        &self.mass
    }
    /// Moments of inertia (kg·m²).
    pub fn inertias(&self) -> &[f64] {
        &self.inertia
    }
    /// Start recording the dissipated mechanical energy of every automaton (for a thermal
    /// model). Costs one pass over the pairs per step; scenes without heat never pay it.
    pub fn enable_heat_sources(&mut self) {
        if self.heat.is_none() {
            let n = self.x.len();
            self.heat = Some(HeatSources {
                plastic: vec![0.0; n],
                dissipated: vec![0.0; n],
            });
            self.motion.resize(self.pairs.len(), PairMotion::default());
        }
    }

    /// The energy dissipated per automaton since the last [`Self::clear_heat_sources`], if
    /// recording is on.
    pub fn heat_sources(&self) -> Option<&HeatSources> {
        self.heat.as_ref()
    }

    /// Reset the recorded heat sources to zero (a thermal model calls this once it has taken
    /// them).
    pub fn clear_heat_sources(&mut self) {
        if let Some(h) = self.heat.as_mut() {
            h.plastic.fill(0.0);
            h.dissipated.fill(0.0);
        }
    }

    /// Install (or remove, with `None`) the temperature factor on the yield stress of material
    /// `material` (thermal softening; the thermal crate builds the factor).
    pub fn set_temperature_factor(
        &mut self,
        material: usize,
        factor: Option<crate::plasticity::TemperatureFactor>,
    ) -> Result<()> {
        self.plasticity_mut(material, "a temperature factor on its yield stress")?
            .temperature_factor = factor;
        Ok(())
    }

    /// The plasticity of material `material`, or an error naming `what` needs it.
    fn plasticity_mut(
        &mut self,
        material: usize,
        what: &str,
    ) -> Result<&mut crate::plasticity::Plasticity> {
        let len = self.materials.len();
        let m = self.materials.get_mut(material).ok_or(McaError::BadIndex {
            what: "material",
            index: material,
            len,
        })?;
        let name = m.name.clone();
        m.plasticity.as_mut().ok_or_else(|| {
            McaError::Invalid(format!(
                "material '{name}' is elastic: {what} needs plasticity"
            ))
        })
    }

    /// Install (or remove) hardening curves by temperature `σ_Y(ε_p, T)` on material `material`.
    pub fn set_thermal_curves(
        &mut self,
        material: usize,
        curves: Option<crate::plasticity::ThermalCurves>,
    ) -> Result<()> {
        self.plasticity_mut(material, "hardening curves by temperature")?
            .thermal_curves = curves;
        Ok(())
    }

    /// Whether any material's yield stress depends on temperature (a thermal model then feeds
    /// its temperatures back with [`Self::set_temperatures`]).
    pub fn temperature_dependent(&self) -> bool {
        self.materials.iter().any(|m| {
            m.plasticity
                .as_ref()
                .is_some_and(|p| p.temperature_factor.is_some() || p.thermal_curves.is_some())
        })
    }

    /// Volumes Ω (m³).
    pub fn volumes(&self) -> &[f64] {
        &self.volume
    }
    /// Diameters d (m).
    pub fn diameters(&self) -> &[f64] {
        &self.diameter
    }
    /// Packing each automaton was cut from.
    pub fn packings(&self) -> &[crate::packing::Packing] {
        &self.packing
    }
    /// Body of automaton `i`.
    pub fn body_of(&self, i: usize) -> BodyId {
        BodyId(self.body[i])
    }
    /// Body names.
    pub fn body_names(&self) -> &[String] {
        &self.bodies
    }
    /// Materials.
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }
    /// Material index of each automaton.
    pub fn material_of(&self, i: usize) -> usize {
        self.material[i] as usize
    }
    /// Members of a group.
    pub fn group(&self, g: GroupId) -> Result<&[u32]> {
        self.groups
            .get(g.0)
            .map(|m| m.1.as_slice())
            .ok_or(McaError::BadIndex {
                what: "group",
                index: g.0,
                len: self.groups.len(),
            })
    }
    /// The group with this name.
    pub fn group_id(&self, name: &str) -> Option<GroupId> {
        self.groups.iter().position(|g| g.0 == name).map(GroupId)
    }
    /// All pairs (bonded, in contact, and open candidates).
    pub fn pairs(&self) -> &[Pair<D>] {
        &self.pairs
    }
    /// Bond events since the last call (breaking started, broken, formed), in order.
    pub fn take_events(&mut self) -> Vec<BondEvent> {
        std::mem::take(&mut self.events)
    }
    /// Bond events recorded and not yet taken.
    pub fn events(&self) -> &[BondEvent] {
        &self.events
    }
    /// Bonds broken since the start.
    pub fn broken_count(&self) -> u64 {
        self.broken
    }
    /// Bonds formed (welded) since the start.
    pub fn formed_count(&self) -> u64 {
        self.formed
    }
    /// Number of bonded pairs.
    pub fn bonded_count(&self) -> usize {
        self.pairs.iter().filter(|p| p.is_bonded()).count()
    }
    /// Number of bonded pairs of each automaton.
    pub fn bond_counts(&self) -> Vec<u32> {
        let mut c = vec![0u32; self.x.len()];
        for p in self.pairs.iter().filter(|p| p.is_bonded()) {
            c[p.i as usize] += 1;
            c[p.j as usize] += 1;
        }
        c
    }
    /// The energy ledger (J).
    pub fn energy(&self) -> EnergyLedger {
        self.ledger
    }
    /// Kinetic energy now (J).
    pub fn kinetic_energy(&self) -> f64 {
        self.ledger.kinetic
    }
    /// Total linear momentum (kg·m/s).
    pub fn momentum(&self) -> D::Vector {
        let mut p = D::zero();
        for i in 0..self.x.len() {
            p += self.v[i] * self.mass[i];
        }
        p
    }
    /// Total internal force on a group (N): minus the reaction of a grip holding it.
    pub fn group_force(&self, g: GroupId) -> Result<D::Vector> {
        let mut f = D::zero();
        for &i in self.group(g)? {
            f += self.f[i as usize];
        }
        Ok(f)
    }
    /// Force (N) that the material above the plane `x[axis] = at` (m) exerts on the material
    /// below it, summed over the pairs that cross the plane.
    pub fn force_across(&self, axis: usize, at: f64) -> D::Vector {
        let mut f = D::zero();
        for p in self.pairs.iter().filter(|p| p.is_active()) {
            let (i, j) = (p.i as usize, p.j as usize);
            let xi = self.x[i][axis];
            let xj = xi + self.separation(i, j)[axis];
            let wrap = |x: f64| match self.periodic.get(axis).copied().flatten() {
                Some(pa) => pa.origin + (x - pa.origin).rem_euclid(pa.length),
                None => x,
            };
            let at_w = wrap(at);
            // Bring the plane next to i's image.
            let mut plane = at_w;
            if let Some(pa) = self.periodic.get(axis).copied().flatten() {
                plane += pa.length * ((xi - at_w) / pa.length).round();
            }
            if xi < plane && xj >= plane {
                f += p.force();
            } else if xj < plane && xi >= plane {
                f -= p.force();
            }
        }
        f
    }
    /// Periodic axes now.
    pub fn periodic(&self) -> &[Option<PeriodicAxis>; 3] {
        &self.periodic
    }
    /// Wall-clock time spent per stage (s).
    pub fn stage_times(&self) -> StageTimes {
        self.times
    }
    /// Bytes of memory held by the simulation's arrays (automata with their plastic, heat-source
    /// and finite-strain state, pairs, adjacency, scratch,
    /// neighbour grid), from their capacities.
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        let v = size_of::<D::Vector>();
        let a = size_of::<D::Angular>();
        let n = self.x.capacity();
        n * (5 * v + 2 * a + size_of::<D::Rotation>() + size_of::<Sym3>())
            + (self.mass.capacity() + self.inv_mass.capacity() + self.inertia.capacity())
                * size_of::<f64>()
            + (self.volume.capacity() + self.diameter.capacity() + self.face_area.capacity())
                * size_of::<f64>()
            + (self.szz.capacity() + self.dsm.capacity()) * size_of::<f64>()
            + self.material.capacity() * 2
            + self.body.capacity() * 2
            + self.scene_index.capacity() * 4
            + self.kind.capacity()
            + self.packing.capacity()
            + (self.f_ext.capacity() + self.f_field.capacity()) * v
            + self.plastic.as_ref().map_or(0, |p| {
                (p.ep.capacity()
                    + p.wp.capacity()
                    + p.dwp.capacity()
                    + p.alpha.capacity()
                    + p.beta.capacity()
                    + p.temperature.capacity())
                    * size_of::<f64>()
            })
            + self.heat.as_ref().map_or(0, |h| {
                (h.plastic.capacity() + h.dissipated.capacity()) * size_of::<f64>()
            })
            + self.faces.as_ref().map_or(0, |f| {
                f.pairs.capacity() * size_of::<FacePair<D>>()
                    + (f.a_inv.capacity() + f.f_prev.capacity() + f.f_now.capacity())
                        * size_of::<nalgebra::Matrix3<f64>>()
                    + f.deps.capacity() * size_of::<nalgebra::Matrix3<f64>>()
                    + f.omega0.capacity() * size_of::<f64>()
            })
            + self.face_kin.capacity() * size_of::<(Kinematics<D>, f64, f64)>()
            + self.pairs.capacity() * size_of::<Pair<D>>()
            + self.scratch.capacity() * size_of::<PairScratch>()
            + self.face_d1.capacity() * v
            + self.motion.capacity() * size_of::<PairMotion<D>>()
            + (self.adj.capacity() + self.adj_start.capacity()) * 4
            + self.x_build.capacity() * v
            + self.grid.memory_bytes()
            + self.ws.terms.capacity() * 16
            + self.sleep.as_ref().map_or(0, |s| {
                s.flags.capacity()
                    + s.quiet.capacity() * 4
                    + (s.load0.capacity() + s.drift.capacity()) * 24
            })
    }

    /// Number of neighbour-list builds so far.
    pub fn neighbour_builds(&self) -> u64 {
        self.rebuilds
    }
    /// 2D plane mode.
    pub fn plane_mode(&self) -> PlaneMode {
        self.plane
    }
    /// 2D thickness h (m); 1 in 3D.
    pub fn thickness(&self) -> f64 {
        self.thickness
    }
    /// The settings in use.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Set the velocity of automaton `i` (m/s). The kinetic energy given is booked as external work.
    pub fn set_velocity(&mut self, i: usize, v: D::Vector) -> Result<()> {
        self.check_index(i)?;
        if !v.is_finite() {
            return Err(McaError::Invalid(format!("velocity {v:?} is not finite")));
        }
        let m = self.mass[i];
        self.ledger.external += 0.5 * m * (v.norm2() - self.v[i].norm2());
        self.ledger.kinetic += 0.5 * m * (v.norm2() - self.v[i].norm2());
        self.v[i] = v;
        Ok(())
    }
    /// Set the angular velocity of automaton `i` (rad/s); booked as external work.
    pub fn set_angular_velocity(&mut self, i: usize, w: D::Angular) -> Result<()> {
        self.check_index(i)?;
        if !w.is_finite() {
            return Err(McaError::Invalid(format!(
                "angular velocity {w:?} is not finite"
            )));
        }
        let j = self.inertia[i];
        self.ledger.external += 0.5 * j * (w.norm2() - self.w[i].norm2());
        self.ledger.kinetic += 0.5 * j * (w.norm2() - self.w[i].norm2());
        self.w[i] = w;
        Ok(())
    }
    /// Overwrite the position of automaton `i` (m) without booking energy (for tests of the
    /// stability guard and for corrupt-state experiments).
    pub fn set_position_raw(&mut self, i: usize, x: D::Vector) -> Result<()> {
        self.check_index(i)?;
        self.x[i] = x;
        Ok(())
    }
    /// Overwrite the velocity of automaton `i` (m/s) without booking energy (fault injection).
    pub fn set_velocity_raw(&mut self, i: usize, v: D::Vector) -> Result<()> {
        self.check_index(i)?;
        self.v[i] = v;
        Ok(())
    }
    fn check_index(&self, i: usize) -> Result<()> {
        if i < self.x.len() {
            Ok(())
        } else {
            Err(McaError::BadIndex {
                what: "automaton",
                index: i,
                len: self.x.len(),
            })
        }
    }

    // ----- linear probe for the critical step -------------------------------------------------

    /// Forces and torques after displacing every automaton by `u` (m) and turning it by `phi`
    /// (rad) from the stress-free reference state, with all history reset. Linear in small `u`.
    pub(crate) fn probe(
        &mut self,
        u: &[D::Vector],
        phi: &[D::Angular],
    ) -> (Vec<D::Vector>, Vec<D::Angular>) {
        for (k, p) in self.pairs.iter_mut().enumerate() {
            let d = Self::min_image(
                &self.periodic,
                self.x_ref[p.j as usize] - self.x_ref[p.i as usize],
            );
            let r = d.norm2().sqrt();
            let (di, dj) = (self.diameter[p.i as usize], self.diameter[p.j as usize]);
            *p = Pair::new(p.i, p.j, p.kind, d * (1.0 / r), r, di, dj, p.area);
            let _ = k;
        }
        for i in 0..self.x.len() {
            self.x[i] = self.x_ref[i] + u[i];
            self.w[i] = phi[i];
        }
        if !self.szz.is_empty() {
            self.szz.iter_mut().for_each(|z| *z = 0.0);
        }
        self.compute_forces(1.0);
        (self.f.clone(), self.torque.clone())
    }
}

fn make_pool(parallelism: Parallelism) -> Result<Option<std::sync::Arc<rayon::ThreadPool>>> {
    Ok(match parallelism {
        Parallelism::Sequential => None,
        Parallelism::Threads(t) => Some(std::sync::Arc::new(
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .map_err(|e| McaError::Invalid(format!("cannot start {t} threads: {e}")))?,
        )),
    })
}

// ----- checkpoints ---------------------------------------------------------------------------

crate::codec_enum!([] Parallelism { 0 => Sequential, 1 => Threads(t) });
crate::codec_struct!([] Settings {
    dt, step_fraction, skin, friction, rotational_resistance, pair_damping, local_damping,
    parallelism, finite_strain, surface_correction, mass_scaling, allow_supercritical,
    overlap_limit, sleep, search_exposed_only,
});
crate::codec_struct!([D: Dim] Motion<D> { velocity, angular_velocity, center });
crate::codec_struct!([D: Dim] MotionGroup<D> { members, x_ref, dx, motion, t_start });
crate::codec_struct!([] StageTimes { integrate, neighbours, geometry, pairs, gather, sleep });
crate::codec_struct!([] PairScratch { r1, fd });
crate::codec_struct!([D: Dim] PairMotion<D> { deq, dr, dut, heat });
crate::codec_enum!([] BreakMode { 0 => Tension, 1 => Shear, 2 => Compression });
crate::codec_enum!([] EventKind { 0 => BreakStarted(m), 1 => Broken(m), 2 => Bonded });
crate::codec_struct!([] BondEvent { step, time, i, j, kind });
crate::codec_struct!([] PlasticState { ep, wp, dwp, alpha, beta, temperature, dissipated });
crate::codec_struct!([] HeatSources { plastic, dissipated });

impl<D: Dim> Simulation<D> {
    /// The kind recorded in this simulation's checkpoints (`Simulation<D2>` or `Simulation<D3>`).
    pub fn checkpoint_kind() -> String {
        format!("Simulation<D{}>", D::N)
    }

    /// A complete checkpoint of the simulation (see [`crate::checkpoint`] for the format):
    /// restoring it with [`Simulation::restore`] and stepping gives bitwise the state of the
    /// run that never stopped. Write it with [`crate::checkpoint::write_atomic`].
    ///
    /// A temperature factor set by [`Simulation::set_temperature_factor`] is a function and is
    /// not stored: restore such a simulation with [`Simulation::decode`] and the factor (the
    /// thermal model's own checkpoint does this for its softening laws).
    pub fn checkpoint(&self) -> Vec<u8> {
        let mut w = crate::checkpoint::Writer::new();
        self.encode(&mut w);
        w.finish(&Self::checkpoint_kind())
    }

    /// Restore a simulation from [`Simulation::checkpoint`]'s bytes. Refuses a file of another
    /// format version, another dimension, a damaged file, and one whose materials had a
    /// temperature factor (use [`Simulation::decode`]).
    pub fn restore(bytes: &[u8]) -> Result<Self> {
        let mut r = crate::checkpoint::Reader::open(bytes, &Self::checkpoint_kind(), "<memory>")?;
        let sim = Self::decode(&mut r, &[])?;
        r.finish()?;
        Ok(sim)
    }

    /// Append the whole state to a checkpoint payload (for composite checkpoints: a weld writes
    /// its simulation, heat model and tool into one file).
    pub fn encode(&self, w: &mut crate::checkpoint::Writer) {
        D::encode_simulation(self, w, false)
    }

    /// The state as [`Simulation::encode`] writes it, with the thread count left out: equal for
    /// runs that differ only in their parallelism (results do not depend on it).
    pub fn encode_canonical(&self, w: &mut crate::checkpoint::Writer) {
        D::encode_simulation(self, w, true)
    }

    /// FNV-1a of [`Simulation::encode_canonical`]: two runs with the same fingerprint are in
    /// bitwise the same state.
    pub fn fingerprint(&self) -> u64 {
        let mut w = crate::checkpoint::Writer::new();
        self.encode_canonical(&mut w);
        crate::checkpoint::fnv1a(w.as_bytes())
    }

    fn encode_with(&self, w: &mut crate::checkpoint::Writer, canonical: bool) {
        use crate::checkpoint::Codec;
        let Simulation {
            materials,
            coeffs,
            bodies,
            groups,
            periodic,
            plane,
            thickness,
            settings,
            x,
            x_ref,
            v,
            f,
            rot,
            w: spin,
            torque,
            inv_mass,
            mass,
            inertia,
            volume,
            diameter,
            face_area,
            packing,
            material,
            body,
            scene_index,
            stress,
            szz,
            dsm,
            kind,
            f_ext,
            f_field,
            plastic,
            faces,
            heat,
            face_kin,
            fracture,
            events,
            broken,
            formed,
            pairs,
            scratch,
            face_d1: _,
            motion,
            adj_start,
            adj,
            grid,
            x_build,
            max_disp2,
            rebuilds,
            domain,
            motions,
            forces,
            time,
            steps,
            dt,
            critical,
            ledger,
            reaction_work,
            cell_deformed,
            times: _,
            ws: _,
            on_demand,
            sleep,
            pool: _,
        } = self;
        (D::N as u8).put(w);
        materials.put(w);
        let factors: Vec<bool> = materials
            .iter()
            .map(|m| {
                m.plasticity
                    .as_ref()
                    .is_some_and(|p| p.temperature_factor.is_some())
            })
            .collect();
        factors.put(w);
        coeffs.put(w);
        bodies.put(w);
        groups.put(w);
        periodic.put(w);
        plane.put(w);
        thickness.put(w);
        if canonical {
            Settings {
                parallelism: Parallelism::Sequential,
                ..settings.clone()
            }
            .put(w);
        } else {
            settings.put(w);
        }
        x.put(w);
        x_ref.put(w);
        v.put(w);
        f.put(w);
        rot.put(w);
        spin.put(w);
        torque.put(w);
        inv_mass.put(w);
        mass.put(w);
        inertia.put(w);
        volume.put(w);
        diameter.put(w);
        face_area.put(w);
        packing.put(w);
        material.put(w);
        body.put(w);
        scene_index.put(w);
        // (Computed from the pairs if the step left them to be read on demand.)
        if on_demand.stale {
            self.stresses().to_vec().put(w);
        } else {
            stress.put(w);
        }
        szz.put(w);
        dsm.put(w);
        kind.put(w);
        f_ext.put(w);
        f_field.put(w);
        plastic.put(w);
        faces.put(w);
        heat.put(w);
        face_kin.put(w);
        fracture.put(w);
        events.put(w);
        broken.put(w);
        formed.put(w);
        pairs.put(w);
        scratch.put(w);
        motion.put(w);
        adj_start.put(w);
        adj.put(w);
        grid.put(w);
        x_build.put(w);
        max_disp2.put(w);
        rebuilds.put(w);
        domain.put(w);
        motions.put(w);
        forces.put(w);
        time.put(w);
        steps.put(w);
        dt.put(w);
        critical.put(w);
        ledger.put(w);
        reaction_work.put(w);
        cell_deformed.put(w);
        sleep.put(w);
        // Wall-clock stage times are not state: equal states give equal checkpoint bytes.
    }

    /// Read a simulation written by [`Simulation::encode`]. `factors` gives back the temperature
    /// factors `(material, factor)` of the materials that had one; a missing or unexpected one
    /// is refused. The thread pool is started from the stored parallelism (change it with
    /// [`Simulation::set_parallelism`]: results do not depend on it).
    pub fn decode(
        r: &mut crate::checkpoint::Reader<'_>,
        factors: &[(usize, crate::plasticity::TemperatureFactor)],
    ) -> Result<Self> {
        D::decode_simulation(r, factors)
    }

    fn decode_impl(
        r: &mut crate::checkpoint::Reader<'_>,
        factors: &[(usize, crate::plasticity::TemperatureFactor)],
    ) -> Result<Self> {
        use crate::checkpoint::Codec;
        let dim = u8::get(r)?;
        if dim as usize != D::N {
            return Err(r.bad(&format!("holds a {dim}D simulation, restored as {}D", D::N)));
        }
        let mut materials: Vec<Material> = Codec::get(r)?;
        let had: Vec<bool> = Codec::get(r)?;
        if had.len() != materials.len() {
            return Err(r.bad("temperature-factor flags do not match the materials"));
        }
        for (k, m) in materials.iter_mut().enumerate() {
            let given = factors.iter().rev().find(|(i, _)| *i == k);
            match (had[k], given) {
                (true, Some((_, f))) => {
                    if let Some(p) = m.plasticity.as_mut() {
                        p.temperature_factor = Some(f.clone());
                    }
                }
                (true, None) => {
                    return Err(r.bad(&format!(
                        "material {k} ('{}') had a temperature factor (a function, not stored): \
                         restore through the thermal model's checkpoint, or pass the factor to \
                         Simulation::decode",
                        m.name
                    )))
                }
                (false, Some(_)) => {
                    return Err(r.bad(&format!(
                        "a temperature factor was given for material {k} ('{}'), which had none",
                        m.name
                    )))
                }
                (false, None) => {}
            }
        }
        let mut sim = Simulation {
            materials,
            coeffs: Codec::get(r)?,
            bodies: Codec::get(r)?,
            groups: Codec::get(r)?,
            periodic: Codec::get(r)?,
            plane: Codec::get(r)?,
            thickness: Codec::get(r)?,
            settings: Codec::get(r)?,
            x: Codec::get(r)?,
            x_ref: Codec::get(r)?,
            v: Codec::get(r)?,
            f: Codec::get(r)?,
            rot: Codec::get(r)?,
            w: Codec::get(r)?,
            torque: Codec::get(r)?,
            inv_mass: Codec::get(r)?,
            mass: Codec::get(r)?,
            inertia: Codec::get(r)?,
            volume: Codec::get(r)?,
            diameter: Codec::get(r)?,
            face_area: Codec::get(r)?,
            packing: Codec::get(r)?,
            material: Codec::get(r)?,
            body: Codec::get(r)?,
            scene_index: Codec::get(r)?,
            stress: Codec::get(r)?,
            szz: Codec::get(r)?,
            dsm: Codec::get(r)?,
            kind: Codec::get(r)?,
            f_ext: Codec::get(r)?,
            f_field: Codec::get(r)?,
            plastic: Codec::get(r)?,
            faces: Codec::get(r)?,
            heat: Codec::get(r)?,
            face_kin: Codec::get(r)?,
            fracture: Codec::get(r)?,
            events: Codec::get(r)?,
            broken: Codec::get(r)?,
            formed: Codec::get(r)?,
            pairs: Codec::get(r)?,
            scratch: Codec::get(r)?,
            face_d1: Vec::new(),
            motion: Codec::get(r)?,
            adj_start: Codec::get(r)?,
            adj: Codec::get(r)?,
            grid: Codec::get(r)?,
            x_build: Codec::get(r)?,
            max_disp2: Codec::get(r)?,
            rebuilds: Codec::get(r)?,
            domain: Codec::get(r)?,
            motions: Codec::get(r)?,
            forces: Codec::get(r)?,
            time: Codec::get(r)?,
            steps: Codec::get(r)?,
            dt: Codec::get(r)?,
            critical: Codec::get(r)?,
            ledger: Codec::get(r)?,
            reaction_work: Codec::get(r)?,
            cell_deformed: Codec::get(r)?,
            times: StageTimes::default(),
            ws: Workspace::default(),
            on_demand: StressOnDemand::default(),
            sleep: Codec::get(r)?,
            pool: None,
        }
        .checked(r)?;
        pair_blocks(&sim.pairs, sim.x.len(), &mut sim.ws.block_end);
        sim.set_parallelism(sim.settings.parallelism)?;
        Ok(sim)
    }

    /// Cross-check the lengths of a decoded state, so a damaged file can never index out of
    /// bounds later.
    fn checked(self, r: &crate::checkpoint::Reader<'_>) -> Result<Self> {
        let n = self.x.len();
        let per_automaton = [
            self.x_ref.len(),
            self.v.len(),
            self.f.len(),
            self.rot.len(),
            self.w.len(),
            self.torque.len(),
            self.inv_mass.len(),
            self.mass.len(),
            self.inertia.len(),
            self.volume.len(),
            self.diameter.len(),
            self.face_area.len(),
            self.packing.len(),
            self.material.len(),
            self.body.len(),
            self.scene_index.len(),
            self.stress.len(),
            self.dsm.len(),
            self.kind.len(),
            self.x_build.len(),
        ];
        let np = self.pairs.len();
        let bad_pair = self
            .pairs
            .iter()
            .any(|p| p.i as usize >= n || p.j as usize >= n);
        let bad_material = self
            .material
            .iter()
            .any(|&m| m as usize >= self.materials.len());
        if per_automaton.iter().any(|&l| l != n)
            || bad_pair
            || bad_material
            || self.coeffs.len() != self.materials.len()
            || self.scratch.len() != np
            || !(self.motion.is_empty() || self.motion.len() == np)
            || self.adj_start.len() != n + 1
            || self
                .sleep
                .as_ref()
                .is_some_and(|s| s.flags.len() != n || s.quiet.len() != n)
            || self.sleep.is_some() != self.settings.sleep.is_some()
        {
            return Err(r.bad(
                "inconsistent lengths (automata, pairs, materials): a damaged or foreign file",
            ));
        }
        Ok(self)
    }

    /// Change the parallelism of the step (results are bitwise the same for any thread count).
    pub fn set_parallelism(&mut self, parallelism: Parallelism) -> Result<()> {
        if let Parallelism::Threads(0) = parallelism {
            return Err(McaError::OutOfRange {
                name: "thread count",
                value: 0.0,
                allowed: "≥ 1",
            });
        }
        self.pool = make_pool(parallelism)?;
        self.settings.parallelism = parallelism;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dim::D2;

    /// `pair_blocks` counts the pairs at or below each first automaton, and refuses (empty) a
    /// list not sorted by (i, j) — the sequential step then keeps its separate passes.
    #[test]
    fn pair_blocks_count_pairs_by_first_automaton() {
        let pair = |i, j| {
            Pair::<D2>::new(
                i,
                j,
                PairKind::Bonded,
                nalgebra::Vector2::new(1.0, 0.0),
                1.0,
                1.0,
                1.0,
                1.0,
            )
        };
        let mut out = Vec::new();
        let sorted = [pair(0, 1), pair(0, 3), pair(2, 3), pair(2, 4), pair(3, 4)];
        pair_blocks(&sorted, 6, &mut out);
        assert_eq!(out, vec![2, 2, 4, 5, 5, 5]);
        for bad in [
            vec![pair(0, 3), pair(0, 1)],
            vec![pair(1, 0)],
            vec![pair(0, 1), pair(0, 1)],
            vec![pair(0, 7)],
        ] {
            pair_blocks(&bad, 6, &mut out);
            assert!(
                out.is_empty(),
                "{:?}",
                bad.iter().map(|p| (p.i, p.j)).collect::<Vec<_>>()
            );
        }
        pair_blocks::<D2>(&[], 3, &mut out);
        assert_eq!(out, vec![0, 0, 0]);
    }

    /// The Drucker–Prager decision with the square root skipped where it cannot matter is the
    /// decision of the full expression `½(a+1) σ_int + (3/2)(a−1) σ_m ≥ σ_c` — on random
    /// stresses of every sign and size, and on stresses scaled to within a few ulps of σ_c.
    #[test]
    fn drucker_prager_screen_is_the_full_criterion() {
        let full = |c: &Sym3, k: [f64; 2], sc: f64| k[0] * c.von_mises() + k[1] * c.mean() >= sc;
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut uniform = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let (mut near_over, mut near_below, mut checked) = (0, 0, 0);
        for (sc, st) in [(700e6, 800e6), (300e6, 300e6), (900e6, 300e6), (2e9, 100e6)] {
            let a: f64 = sc / st;
            let k = [0.5 * (a + 1.0), 1.5 * (a - 1.0)];
            for n in 0..20_000 {
                let scale = [1e6, 1e8, 1e9, 5e9][n % 4];
                let mut c = Sym3 {
                    xx: uniform() * scale,
                    yy: uniform() * scale,
                    zz: uniform() * scale,
                    xy: uniform() * scale,
                    yz: uniform() * scale,
                    xz: uniform() * scale,
                };
                if n % 7 == 0 {
                    // Nearly hydrostatic: σ_int small against σ_m.
                    let m = c.xx;
                    c = Sym3 {
                        xx: m,
                        yy: m * (1.0 + 1e-9),
                        zz: m,
                        xy: 1e-6 * m,
                        yz: 0.0,
                        xz: 0.0,
                    };
                }
                assert_eq!(drucker_prager_reached(&c, k, sc), full(&c, k, sc), "{c:?}");
                checked += 1;
                // Along the ray through c, σ_eq is linear in the scale: put it on σ_c.
                let eq = k[0] * c.von_mises() + k[1] * c.mean();
                if eq > 0.0 {
                    let t = sc / eq;
                    for m in -6..=6 {
                        let cm = c.scale(t * (1.0 + m as f64 * f64::EPSILON));
                        let f = full(&cm, k, sc);
                        assert_eq!(drucker_prager_reached(&cm, k, sc), f, "{cm:?}");
                        checked += 1;
                        if f {
                            near_over += 1;
                        } else {
                            near_below += 1;
                        }
                    }
                }
            }
        }
        println!("{checked} stresses, {near_over} reaching and {near_below} missing σ_c by ulps");
        assert!(near_over > 1000 && near_below > 1000);
    }
}

/// The solver's entry points for each dimension as non-generic functions (`dim::sealed`): the
/// step and the constructor are compiled once, here, instead of in every calling crate.
mod monomorphic {
    use super::{Result, Settings, Simulation, Sym3};
    use crate::checkpoint::{Reader, Writer};
    use crate::dim::{sealed::Sealed, D2, D3};
    use crate::plasticity::TemperatureFactor;
    use crate::Scene;

    macro_rules! entry_points {
        ($d:ty) => {
            impl Sealed for $d {
                #[inline(never)]
                fn new_simulation(scene: Scene<$d>, settings: Settings) -> Result<Simulation<$d>> {
                    Simulation::new_impl(scene, settings)
                }
                #[inline(never)]
                fn step_motion(sim: &mut Simulation<$d>) -> Result<()> {
                    sim.step_motion()
                }
                #[inline(never)]
                fn step_forces(sim: &mut Simulation<$d>) -> Result<()> {
                    sim.step_forces()
                }
                #[inline(never)]
                fn decode_simulation(
                    r: &mut Reader<'_>,
                    factors: &[(usize, TemperatureFactor)],
                ) -> Result<Simulation<$d>> {
                    Simulation::decode_impl(r, factors)
                }
                #[inline(never)]
                fn unchecked_simulation(
                    scene: Scene<$d>,
                    settings: Settings,
                ) -> Result<Simulation<$d>> {
                    Simulation::unchecked_impl(scene, settings)
                }
                #[inline(never)]
                fn compute_forces(sim: &mut Simulation<$d>, dt: f64) {
                    sim.compute_forces_impl(dt)
                }
                #[inline(never)]
                fn rebuild_contacts(sim: &mut Simulation<$d>) {
                    sim.rebuild_contacts_impl()
                }
                #[inline(never)]
                fn homogenize_into(sim: &Simulation<$d>, out: &mut Vec<Sym3>) {
                    sim.homogenize_into_impl(out)
                }
                #[inline(never)]
                fn encode_simulation(sim: &Simulation<$d>, w: &mut Writer, canonical: bool) {
                    sim.encode_with(w, canonical)
                }
            }
        };
    }
    entry_points!(D2);
    entry_points!(D3);
}
