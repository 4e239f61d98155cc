//! A pair of automata: its state (docs/theory.md §1–§2).
//!
//! A pair `(i, j)`, `i < j`, keeps the specific forces (force per contact area, Pa) **seen from
//! each side**: normal `σ_i(j)`, `σ_j(i)` and tangential `τ_i(j)`, `τ_j(i)` (vectors ⟂ `n`, both
//! stored in the orientation of `n = n_ij`, so that the traction on `i` is `σ_i n + τ_i`). The force
//! applied to the pair is the mean of the two sides. The law that advances it is
//! [`crate::laws::many_body`].

use crate::dim::Dim;

/// What a pair is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PairKind {
    /// Continuous material: tension, compression, shear and relative rotation.
    Bonded,
    /// Two surfaces in contact: compression and friction only.
    Contact,
    /// A contact candidate (within the Verlet skin) that does not touch.
    Open,
}

/// A pair of automata with its history.
#[derive(Clone, Copy, Debug)]
pub struct Pair<D: Dim> {
    /// First automaton (`i < j`).
    pub i: u32,
    /// Second automaton.
    pub j: u32,
    /// What the pair is.
    pub kind: PairKind,
    /// Unit vector from `i` to `j` at the last update.
    pub n: D::Vector,
    /// Distance (m) at the last update.
    pub r: f64,
    /// Distance (m) from the centre of `i` to the contact point.
    pub q_ij: f64,
    /// Contact area S (m²); per unit thickness × thickness in 2D.
    pub area: f64,
    /// Normal specific force seen from `i` (Pa, tension positive).
    pub sig_i: f64,
    /// Normal specific force seen from `j` (Pa).
    pub sig_j: f64,
    /// Tangential specific force seen from `i` (Pa), ⟂ `n`.
    pub tau_i: D::Vector,
    /// Tangential specific force seen from `j` (Pa), ⟂ `n`, in the orientation of `n_ij`.
    pub tau_j: D::Vector,
    /// Moment of resistance to relative rotation acting on `i` (N·m); `−moment` acts on `j`.
    pub moment: D::Angular,
    /// One history slot whose meaning follows `kind`: for a bonded pair the bonded fraction φ of
    /// the contact area (1 intact, falls while the bond breaks; see [`Pair::phi`]); for a contact
    /// the plastic work density (J/m³) accumulated while compressed at yield, toward welding
    /// (see [`Pair::weld_work`]).
    pub aux: f64,
    /// An unstable crack is crossing the contact (φ falls at `V_crack/ℓ` whatever the load).
    pub crack: bool,
}

impl<D: Dim> Pair<D> {
    /// A stress-free pair at distance `r` (m) along `n`, split at the contact point in proportion
    /// to the diameters `d_i`, `d_j` (m).
    pub fn new(
        i: u32,
        j: u32,
        kind: PairKind,
        n: D::Vector,
        r: f64,
        d_i: f64,
        d_j: f64,
        area: f64,
    ) -> Self {
        let q_ij = r * d_i / (d_i + d_j);
        Pair {
            i,
            j,
            kind,
            n,
            r,
            q_ij,
            area,
            sig_i: 0.0,
            sig_j: 0.0,
            tau_i: D::zero(),
            tau_j: D::zero(),
            moment: D::Angular::default(),
            aux: if kind == PairKind::Bonded { 1.0 } else { 0.0 },
            crack: false,
        }
    }

    /// Distance (m) from the centre of `j` to the contact point: `r − q_ij`.
    #[inline(always)]
    pub fn q_ji(&self) -> f64 {
        self.r - self.q_ij
    }

    /// Bonded fraction φ of a bonded pair (dimensionless, in [0, 1]; 1 for any other kind).
    #[inline(always)]
    pub fn phi(&self) -> f64 {
        if self.kind == PairKind::Bonded {
            self.aux
        } else {
            1.0
        }
    }

    /// Plastic work density (J/m³) a contact has accumulated toward welding (0 for other kinds).
    pub fn weld_work(&self) -> f64 {
        if self.kind == PairKind::Contact {
            self.aux
        } else {
            0.0
        }
    }

    /// Weights of the normal and tangential specific forces in the force and the stress: a
    /// partly broken bond (φ < 1) carries tension and shear on its bonded part only, compression
    /// on its whole area.
    #[inline(always)]
    pub fn weights(&self) -> (f64, f64) {
        let phi = self.phi();
        if phi < 1.0 {
            (if self.sigma_mean() > 0.0 { phi } else { 1.0 }, phi)
        } else {
            (1.0, 1.0)
        }
    }

    /// Normal specific force applied to the pair, `σ̄ = (σ_i(j) + σ_j(i))/2` (Pa).
    pub fn sigma_mean(&self) -> f64 {
        0.5 * (self.sig_i + self.sig_j)
    }
    /// Tangential specific force applied to the pair, `τ̄` (Pa).
    pub fn tau_mean(&self) -> D::Vector {
        (self.tau_i + self.tau_j) * 0.5
    }
    /// Force (N) on `i` from `j` (without damping); `j` feels the opposite.
    pub fn force(&self) -> D::Vector {
        let (wn, wt) = self.weights();
        (self.n * (wn * self.sigma_mean()) + self.tau_mean() * wt) * self.area
    }
    /// Whether the pair is bonded.
    pub fn is_bonded(&self) -> bool {
        self.kind == PairKind::Bonded
    }
    /// Whether the pair transmits force now.
    pub fn is_active(&self) -> bool {
        self.kind != PairKind::Open
    }
    /// The same pair seen from the other end: `(i, j) → (j, i)`, `n → −n`, the two sides'
    /// forces exchanged. The tangential forces are stored in the orientation of `n`, so they
    /// change sign as they change sides; the moment on the first automaton is the opposite of
    /// the old one. The force on each automaton is unchanged.
    pub fn flipped(&self) -> Self {
        Pair {
            i: self.j,
            j: self.i,
            kind: self.kind,
            n: -self.n,
            r: self.r,
            q_ij: self.q_ji(),
            area: self.area,
            sig_i: self.sig_j,
            sig_j: self.sig_i,
            tau_i: -self.tau_j,
            tau_j: -self.tau_i,
            moment: -self.moment,
            aux: self.aux,
            crack: self.crack,
        }
    }
    pub(crate) fn reset_stress(&mut self) {
        self.sig_i = 0.0;
        self.sig_j = 0.0;
        self.tau_i = D::zero();
        self.tau_j = D::zero();
        self.moment = D::Angular::default();
    }
}

crate::codec_enum!([] PairKind { 0 => Bonded, 1 => Contact, 2 => Open });
crate::codec_struct!([D: Dim] Pair<D> { i, j, kind, n, r, q_ij, area, sig_i, sig_j, tau_i, tau_j, moment, aux, crack });
