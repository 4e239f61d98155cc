//! The DEM thermo-mechanical law of the first FSW model (docs/theory.md §8): discs/spheres with a
//! pairwise contact force
//!
//! `F = K δ − γ(T, U) + 2α √(K M_ij) δ̇` (repulsive positive, along the line of centres)
//!
//! — linear repulsion on the interpenetration δ (> 0 when overlapping), an adhesion γ that depends
//! on the pair's temperature T and accumulated displacement U and acts up to a separation of
//! `range × (R_i + R_j)`, and viscous damping whose power `2α√(K M_ij) δ̇²` is heat — plus Coulomb
//! friction `μ K δ` on the tangential slip (regularized by a viscous stick force), whose work is
//! heat too. Heat is conducted through interacting pairs with the seed model (`4 λ R_m`, 2D:
//! `2 λ h`), explicitly. A rigid rotating disc/cylinder tool stirs the particles.
//!
//! Adhesion follows three user-supplied surfaces ([`AdhesionSurface`], tabulated in T and U):
//! **A**, stirred/welded material; **B**, contacts between particles of different plates (zero when
//! cold, rising with T until it meets A, then A for good); **C**, contacts inside one plate's raw
//! material (falling with T to where it meets A, then A for good). Switching to A is irreversible
//! and remembered per pair even when the pair separates. `U_ij` is the mean of the two particles'
//! stirring displacements `U_i = ∫|v_i − v̄_i| dt` (m), `v̄_i` the mean velocity of its
//! interacting neighbours: how much the material around the contact has been stirred (a rigid
//! motion of the block does not count). A temperature outside the tables is an error, never an extrapolation; U beyond the
//! last column uses the last column (the surfaces saturate).

use mca_core::neighbor::all_pairs_within;
use mca_core::{Dim, Linear, McaError, Result};
use std::collections::HashMap;

/// An adhesion force γ(T, U) (N) tabulated on a grid, bilinear in between.
#[derive(Clone, Debug, PartialEq)]
pub struct AdhesionSurface {
    t: Vec<f64>,
    u: Vec<f64>,
    values: Vec<f64>,
}

impl AdhesionSurface {
    /// Temperatures `t` (K) and displacements `u` (m), both strictly increasing, and
    /// `values[k·u.len() + l] = γ(t_k, u_l)` (N, ≥ 0).
    pub fn new(t: Vec<f64>, u: Vec<f64>, values: Vec<f64>) -> Result<Self> {
        let increasing = |v: &[f64]| {
            v.len() >= 2 && v.windows(2).all(|w| w[1] > w[0]) && v.iter().all(|x| x.is_finite())
        };
        if !increasing(&t) {
            return Err(McaError::Invalid(format!(
                "adhesion table temperatures must be ≥ 2 finite increasing values (K), got {t:?}"
            )));
        }
        if !increasing(&u) {
            return Err(McaError::Invalid(format!(
                "adhesion table displacements must be ≥ 2 finite increasing values (m), got {u:?}"
            )));
        }
        if values.len() != t.len() * u.len() {
            return Err(McaError::Invalid(format!(
                "adhesion table has {} values for {} × {} grid points",
                values.len(),
                t.len(),
                u.len()
            )));
        }
        if let Some(v) = values.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
            return Err(McaError::OutOfRange {
                name: "adhesion force γ (N)",
                value: *v,
                allowed: "finite and ≥ 0",
            });
        }
        Ok(AdhesionSurface { t, u, values })
    }

    /// From a function on a grid.
    pub fn from_fn(t: Vec<f64>, u: Vec<f64>, f: impl Fn(f64, f64) -> f64) -> Result<Self> {
        let values = t
            .iter()
            .flat_map(|&ti| u.iter().map(move |&ul| (ti, ul)))
            .map(|(ti, ul)| f(ti, ul))
            .collect();
        Self::new(t, u, values)
    }

    /// The temperature range covered (K).
    pub fn range(&self) -> (f64, f64) {
        (self.t[0], self.t[self.t.len() - 1])
    }

    fn locate(axis: &[f64], x: f64) -> (usize, f64) {
        let n = axis.len();
        if x <= axis[0] {
            return (0, 0.0);
        }
        if x >= axis[n - 1] {
            return (n - 2, 1.0);
        }
        let k = axis.partition_point(|&a| a <= x) - 1;
        (k, (x - axis[k]) / (axis[k + 1] - axis[k]))
    }

    /// γ(T, U) (N). A temperature outside the table is an error.
    pub fn value(&self, t: f64, u: f64) -> Result<f64> {
        let (lo, hi) = self.range();
        if !(t >= lo && t <= hi) {
            return Err(McaError::Invalid(format!(
                "temperature {t:.2} K is outside the adhesion table ({lo} K to {hi} K): extend \
                 the table to the temperatures the weld reaches"
            )));
        }
        let (k, a) = Self::locate(&self.t, t);
        let (l, b) = Self::locate(&self.u, u.max(self.u[0]));
        let nu = self.u.len();
        let v = |k: usize, l: usize| self.values[k * nu + l];
        Ok((1.0 - a) * ((1.0 - b) * v(k, l) + b * v(k, l + 1))
            + a * ((1.0 - b) * v(k + 1, l) + b * v(k + 1, l + 1)))
    }
}

/// The parameters of the law.
#[derive(Clone, Debug, PartialEq)]
pub struct DemLaw {
    /// Repulsion stiffness K (N/m).
    pub stiffness: f64,
    /// Damping ratio α (–).
    pub damping: f64,
    /// Friction coefficient μ (–).
    pub friction: f64,
    /// Adhesion acts up to a separation `range × (R_i + R_j)` (–).
    pub range: f64,
    /// Stirred / welded material.
    pub a: AdhesionSurface,
    /// Contacts between particles of different plates.
    pub b: AdhesionSurface,
    /// Contacts inside one plate's raw material.
    pub c: AdhesionSurface,
}

impl DemLaw {
    /// A documented illustrative default (the seed gives the surfaces only as a figure). With
    /// `γ₀` the cold raw adhesion (N), `θ = (T − T_amb)/(T_melt − T_amb)` and `s = 1 − e^{−U/U₀}`:
    /// A = γ₀ (1 − 0.8θ)(0.6 + 0.8 s) — falls with T, rises with U to 1.4 γ₀ cold;
    /// B = 1.6 γ₀ θ — zero cold, rising with T; C = γ₀ (1 − 0.9θ) — falls with T.
    /// Tabulated over T ∈ [T_amb, 2T_melt − T_amb] (21 points; θ clamped to 1 above T_melt) and
    /// U ∈ [0, 5U₀] (11 points).
    pub fn illustrative(
        stiffness: f64,
        gamma0: f64,
        u0: f64,
        t_amb: f64,
        t_melt: f64,
    ) -> Result<Self> {
        if !(t_melt > t_amb && t_amb > 0.0 && gamma0 >= 0.0 && u0 > 0.0) {
            return Err(McaError::Invalid(format!(
                "illustrative adhesion needs 0 < T_amb < T_melt, γ₀ ≥ 0, U₀ > 0; got T_amb = \
                 {t_amb}, T_melt = {t_melt}, γ₀ = {gamma0}, U₀ = {u0}"
            )));
        }
        let t: Vec<f64> = (0..=20)
            .map(|k| t_amb + 2.0 * (t_melt - t_amb) * k as f64 / 20.0)
            .collect();
        let u: Vec<f64> = (0..=10).map(|k| 5.0 * u0 * k as f64 / 10.0).collect();
        let th = |t: f64| ((t - t_amb) / (t_melt - t_amb)).clamp(0.0, 1.0);
        Ok(DemLaw {
            stiffness,
            damping: 0.3,
            friction: 0.3,
            range: 0.05,
            a: AdhesionSurface::from_fn(t.clone(), u.clone(), |t, u| {
                gamma0 * (1.0 - 0.8 * th(t)) * (0.6 + 0.8 * (1.0 - (-u / u0).exp()))
            })?,
            b: AdhesionSurface::from_fn(t.clone(), u.clone(), |t, _| 1.6 * gamma0 * th(t))?,
            c: AdhesionSurface::from_fn(t, u, |t, _| gamma0 * (1.0 - 0.9 * th(t)))?,
        })
    }

    /// Check the scalar parameters.
    pub fn validate(&self) -> Result<()> {
        for (name, v, pos) in [
            ("DEM stiffness K (N/m)", self.stiffness, true),
            ("DEM damping ratio α", self.damping, false),
            ("DEM friction μ", self.friction, false),
            ("DEM adhesion range", self.range, false),
        ] {
            if !(v.is_finite() && (v > 0.0 || (!pos && v == 0.0))) {
                return Err(McaError::OutOfRange {
                    name,
                    value: v,
                    allowed: if pos {
                        "finite and > 0"
                    } else {
                        "finite and ≥ 0"
                    },
                });
            }
        }
        Ok(())
    }
}

/// Which adhesion surface a pair follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Surface {
    /// Stirred / welded (A).
    A,
    /// Between plates, not yet welded (B).
    B,
    /// Raw material of one plate (C).
    C,
}

/// The cohesion class of a particle for the cohesion map: the mean adhesion of its interacting
/// pairs against the cold raw adhesion `γ_C(T_amb, 0)`, ±5 %.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CohesionClass {
    /// Within 5 % of the cold raw adhesion.
    Raw,
    /// Weaker than raw.
    Weaker,
    /// Harder than raw.
    Harder,
}

/// A rigid disc (2D) or cylinder about z (3D) stirring the particles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DemTool {
    /// Centre (m).
    pub centre: [f64; 3],
    /// Radius (m).
    pub radius: f64,
    /// Angular velocity about +z (rad/s).
    pub omega: f64,
    /// Translation velocity (m/s).
    pub velocity: [f64; 3],
    /// Temperature (K), held: the tool exchanges heat through contact with conductance
    /// `f × (4 λ R_i` in 3D, `2 λ h` in 2D`)`.
    pub temperature: f64,
    /// The factor f (–; 0: an adiabatic tool).
    pub conductance_factor: f64,
}

/// Material of the particles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DemMaterial {
    /// Density ρ (kg/m³).
    pub density: f64,
    /// Specific heat c (J/(kg·K)).
    pub specific_heat: f64,
    /// Conductivity λ (W/(m·K)).
    pub conductivity: f64,
    /// Mass scaling factor s ≥ 1 on the inertia only (heat capacities stay true).
    pub mass_scaling: f64,
}

impl DemMaterial {
    /// Al 2017-T451 handbook values: ρ = 2790 kg/m³, c = 873 J/(kg·K), λ = 134 W/(m·K).
    pub fn al2017() -> Self {
        DemMaterial {
            density: 2790.0,
            specific_heat: 873.0,
            conductivity: 134.0,
            mass_scaling: 1.0,
        }
    }
}

/// Particles under the DEM law, with heat.
pub struct DemSystem<D: Dim> {
    law: DemLaw,
    /// Positions (m), velocities (m/s).
    x: Vec<D::Vector>,
    v: Vec<D::Vector>,
    f: Vec<D::Vector>,
    m: Vec<f64>,
    r: Vec<f64>,
    plate: Vec<u8>,
    fixed: Vec<bool>,
    t: Vec<f64>,
    cap: Vec<f64>,
    u: Vec<f64>,
    lambda: f64,
    thickness: f64,
    /// States of pairs that left the candidate list (switching to A is remembered).
    surface: HashMap<u64, PairState>,
    /// Candidate pairs (sorted) and their states, aligned.
    pairs: Vec<(u32, u32)>,
    states: Vec<Option<PairState>>,
    x_build: Vec<D::Vector>,
    skin: f64,
    dt: f64,
    time: f64,
    steps: u64,
    tool: Option<DemTool>,
    heat_in: f64,
    heat_out: f64,
    /// Heat made by damping, inter-particle friction and tool friction (J).
    heat_parts: [f64; 3],
    reference_heat: f64,
    /// Mean adhesion of each particle's interacting pairs at the last step (N).
    gamma_mean: Vec<f64>,
    gamma_raw: f64,
    contacts_searched: u64,
    scratch: Scratch<D>,
}

/// The per-step work arrays of [`DemSystem::step`].
struct Scratch<D: Dim> {
    q: Vec<f64>,
    gsum: Vec<f64>,
    gcount: Vec<u32>,
    vsum: Vec<D::Vector>,
    t0: Vec<f64>,
    flux: Vec<f64>,
}

impl<D: Dim> Default for Scratch<D> {
    fn default() -> Self {
        Scratch {
            q: Vec::new(),
            gsum: Vec::new(),
            gcount: Vec::new(),
            vsum: Vec::new(),
            t0: Vec::new(),
            flux: Vec::new(),
        }
    }
}

impl<D: Dim> Scratch<D> {
    fn reset(&mut self, n: usize, t: &[f64]) {
        for v in [&mut self.q, &mut self.gsum, &mut self.flux] {
            v.clear();
            v.resize(n, 0.0);
        }
        self.gcount.clear();
        self.gcount.resize(n, 0);
        self.vsum.clear();
        self.vsum.resize(n, D::zero());
        self.t0.clear();
        self.t0.extend_from_slice(t);
    }
}

impl<D: Dim> DemSystem<D> {
    /// Particles at `x` (m) with radii `r` (m) and plate of origin, of material `mat`, at
    /// temperature `t0` (K); 2D discs have thickness `thickness` (m). The time step is `fraction`
    /// of `√(m_min/K)` (0.2 is safe).
    pub fn new(
        law: DemLaw,
        x: Vec<D::Vector>,
        r: Vec<f64>,
        plate: Vec<u8>,
        mat: DemMaterial,
        thickness: f64,
        t0: f64,
        fraction: f64,
    ) -> Result<Self> {
        let DemMaterial {
            density,
            specific_heat,
            conductivity,
            mass_scaling,
        } = mat;
        if !(mass_scaling.is_finite() && mass_scaling >= 1.0) {
            return Err(McaError::OutOfRange {
                name: "mass scaling factor",
                value: mass_scaling,
                allowed: "finite and ≥ 1",
            });
        }
        law.validate()?;
        let n = x.len();
        if n == 0 || r.len() != n || plate.len() != n {
            return Err(McaError::Invalid(format!(
                "{} positions, {} radii and {} plate ids: give one of each per particle",
                n,
                r.len(),
                plate.len()
            )));
        }
        for (name, v) in [
            ("density ρ (kg/m³)", density),
            ("specific heat c (J/(kg·K))", specific_heat),
            ("thickness (m)", thickness),
            ("initial temperature (K)", t0),
            ("time step fraction", fraction),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(McaError::OutOfRange {
                    name,
                    value: v,
                    allowed: "finite and > 0",
                });
            }
        }
        if !(conductivity.is_finite() && conductivity >= 0.0) {
            return Err(McaError::OutOfRange {
                name: "thermal conductivity λ (W/(m·K))",
                value: conductivity,
                allowed: "finite and ≥ 0",
            });
        }
        if let Some(bad) = r.iter().find(|r| !(r.is_finite() && **r > 0.0)) {
            return Err(McaError::OutOfRange {
                name: "particle radius (m)",
                value: *bad,
                allowed: "finite and > 0",
            });
        }
        let (ta, _) = law.c.range();
        let gamma_raw = law.c.value(ta, 0.0)?;
        let m: Vec<f64> = r
            .iter()
            .map(|&ri| {
                if D::N == 2 {
                    density * std::f64::consts::PI * ri * ri * thickness
                } else {
                    density * 4.0 / 3.0 * std::f64::consts::PI * ri * ri * ri
                }
            })
            .collect();
        let cap: Vec<f64> = m.iter().map(|m| m * specific_heat).collect();
        let m: Vec<f64> = m.iter().map(|m| m * mass_scaling).collect();
        let m_min = m.iter().cloned().fold(f64::INFINITY, f64::min);
        let dt = fraction * (m_min / law.stiffness).sqrt();
        let r_max = r.iter().cloned().fold(0.0, f64::max);
        let mut s = DemSystem {
            x: x.clone(),
            v: vec![D::zero(); n],
            f: vec![D::zero(); n],
            m,
            r,
            plate,
            fixed: vec![false; n],
            t: vec![t0; n],
            reference_heat: cap.iter().map(|c| c * t0).sum(),
            cap,
            u: vec![0.0; n],
            lambda: conductivity,
            thickness,
            surface: HashMap::new(),
            pairs: Vec::new(),
            states: Vec::new(),
            x_build: x,
            skin: 0.5 * r_max,
            dt,
            time: 0.0,
            steps: 0,
            tool: None,
            heat_in: 0.0,
            heat_out: 0.0,
            heat_parts: [0.0; 3],
            gamma_mean: vec![0.0; n],
            gamma_raw,
            contacts_searched: 0,
            scratch: Scratch::default(),
            law,
        };
        s.search();
        // Pairs touching at the start: raw inside a plate, B across plates.
        for (k, &(i, j)) in s.pairs.clone().iter().enumerate() {
            if s.gap(i as usize, j as usize) <= s.law.range * (s.r[i as usize] + s.r[j as usize]) {
                let kind = if s.plate[i as usize] == s.plate[j as usize] {
                    Surface::C
                } else {
                    Surface::B
                };
                let delta = -s.gap(i as usize, j as usize);
                s.states[k] = Some(PairState {
                    surface: kind,
                    delta,
                    damping: 0.0,
                });
            }
        }
        Ok(s)
    }

    fn gap(&self, i: usize, j: usize) -> f64 {
        (self.x[j] - self.x[i]).norm2().sqrt() - self.r[i] - self.r[j]
    }

    fn search(&mut self) {
        let pts: Vec<[f64; 3]> = self.x.iter().map(D::to3).collect();
        let r_max = self.r.iter().cloned().fold(0.0, f64::max);
        let cutoff = 2.0 * r_max * (1.0 + self.law.range) + self.skin;
        for (&(i, j), st) in self.pairs.iter().zip(&self.states) {
            if let Some(st) = st {
                self.surface.insert(key(i, j), *st);
            }
        }
        self.pairs = all_pairs_within::<D>(&pts, cutoff, &[None; 3]);
        self.states = self
            .pairs
            .iter()
            .map(|&(i, j)| self.surface.get(&key(i, j)).copied())
            .collect();
        self.x_build.clone_from(&self.x);
        self.contacts_searched += 1;
    }

    /// Hold particles (a wall): no motion, temperature fixed at `t` (K).
    pub fn hold(&mut self, ids: &[usize], t: f64) -> Result<()> {
        if !(t.is_finite() && t > 0.0) {
            return Err(McaError::OutOfRange {
                name: "wall temperature (K)",
                value: t,
                allowed: "finite and > 0",
            });
        }
        for &i in ids {
            if i >= self.x.len() {
                return Err(McaError::BadIndex {
                    what: "particle",
                    index: i,
                    len: self.x.len(),
                });
            }
            self.reference_heat += self.cap[i] * (t - self.t[i]);
            self.fixed[i] = true;
            self.v[i] = D::zero();
            self.t[i] = t;
        }
        Ok(())
    }

    /// Set every temperature (K), an initial condition (not booked as heat input).
    pub fn set_temperatures(&mut self, t: &[f64]) -> Result<()> {
        if t.len() != self.t.len() || t.iter().any(|t| !(t.is_finite() && *t > 0.0)) {
            return Err(McaError::Invalid(format!(
                "{} temperatures for {} particles, each finite and > 0 K",
                t.len(),
                self.t.len()
            )));
        }
        for i in 0..t.len() {
            self.reference_heat += self.cap[i] * (t[i] - self.t[i]);
        }
        self.t.copy_from_slice(t);
        Ok(())
    }

    /// Set the velocity of particle `i` (m/s).
    pub fn set_velocity(&mut self, i: usize, v: D::Vector) -> Result<()> {
        if i >= self.v.len() || !v.is_finite() {
            return Err(McaError::Invalid(format!(
                "particle {i} (of {}) velocity {v:?} m/s",
                self.v.len()
            )));
        }
        self.v[i] = v;
        Ok(())
    }

    /// Kinetic energy (J, scaled masses).
    pub fn kinetic_energy(&self) -> f64 {
        self.m
            .iter()
            .zip(&self.v)
            .map(|(m, v)| 0.5 * m * v.norm2())
            .sum()
    }

    /// Set (or replace) the tool.
    pub fn set_tool(&mut self, tool: DemTool) -> Result<()> {
        let finite = tool
            .centre
            .iter()
            .chain(&tool.velocity)
            .all(|x| x.is_finite())
            && tool.omega.is_finite();
        let positive = tool.radius.is_finite()
            && tool.radius > 0.0
            && tool.temperature.is_finite()
            && tool.temperature > 0.0
            && tool.conductance_factor.is_finite()
            && tool.conductance_factor >= 0.0;
        if !(finite && positive) {
            return Err(McaError::Invalid(format!(
                "DEM tool must have a positive radius and finite centre, velocity, ω and \
                 temperature: {tool:?}"
            )));
        }
        self.tool = Some(tool);
        Ok(())
    }

    /// One velocity-Verlet step with forces, heat sources, conduction and switching.
    pub fn step(&mut self) -> Result<()> {
        let dt = self.dt;
        for i in 0..self.x.len() {
            if !self.fixed[i] {
                let a = self.f[i] * (0.5 * dt / self.m[i]);
                self.v[i] += a;
                let dx = self.v[i] * dt;
                self.x[i] += dx;
            }
        }
        if let Some(tool) = self.tool.as_mut() {
            for k in 0..3 {
                tool.centre[k] += tool.velocity[k] * dt;
            }
        }
        self.time += dt;
        self.steps += 1;
        let max_d2 = self
            .x
            .iter()
            .zip(&self.x_build)
            .map(|(a, b)| (*a - *b).norm2())
            .fold(0.0, f64::max);
        if max_d2 > 0.25 * self.skin * self.skin {
            self.search();
        }
        self.forces_and_heat(dt)?;
        for i in 0..self.x.len() {
            if !self.fixed[i] {
                let a = self.f[i] * (0.5 * dt / self.m[i]);
                self.v[i] += a;
            }
            if !self.v[i].is_finite() {
                return Err(McaError::Unstable {
                    step: self.steps,
                    automaton: i,
                    quantity: "DEM particle speed (m/s)",
                    value: self.v[i].norm2().sqrt(),
                    cause: format!("time step {:.3e} s; lower the step fraction", self.dt),
                });
            }
        }
        Ok(())
    }

    fn forces_and_heat(&mut self, dt: f64) -> Result<()> {
        let n = self.x.len();
        for f in self.f.iter_mut() {
            *f = D::zero();
        }
        // Per-step work arrays, kept between steps (no allocation in the step).
        let mut work = std::mem::take(&mut self.scratch);
        work.reset(n, &self.t);
        let Scratch {
            q,
            gsum,
            gcount,
            vsum,
            t0,
            flux,
        } = &mut work;
        let k = self.law.stiffness;
        let mu = self.law.friction;
        // Conduction (explicit, seed model) uses the temperatures at the start of the step (t0).
        for idx in 0..self.pairs.len() {
            let (i, j) = self.pairs[idx];
            let (iu, ju) = (i as usize, j as usize);
            let d = self.x[ju] - self.x[iu];
            let dist = d.norm2().sqrt();
            let rs = self.r[iu] + self.r[ju];
            let s = dist - rs;
            let range = self.law.range * rs;
            if s > range || dist == 0.0 {
                continue;
            }
            let nrm = d * (1.0 / dist);
            let delta = -s;
            let state = self.states[idx].get_or_insert(PairState {
                surface: if self.plate[iu] == self.plate[ju] {
                    Surface::C
                } else {
                    Surface::B
                },
                delta,
                damping: 0.0,
            });
            let mut surf = state.surface;
            let tm = 0.5 * (t0[iu] + t0[ju]);
            let um = 0.5 * (self.u[iu] + self.u[ju]);
            let ga = self.law.a.value(tm, um)?;
            let gamma = match surf {
                Surface::A => ga,
                Surface::B => {
                    let g = self.law.b.value(tm, um)?;
                    if g >= ga {
                        surf = Surface::A;
                        ga
                    } else {
                        g
                    }
                }
                Surface::C => {
                    let g = self.law.c.value(tm, um)?;
                    if g <= ga {
                        surf = Surface::A;
                        ga
                    } else {
                        g
                    }
                }
            };
            gsum[iu] += gamma;
            gsum[ju] += gamma;
            gcount[iu] += 1;
            gcount[ju] += 1;
            vsum[iu] += self.v[ju];
            vsum[ju] += self.v[iu];
            let vr = self.v[ju] - self.v[iu];
            let ddot = -vr.dot(&nrm);
            let mij = self.m[iu] * self.m[ju] / (self.m[iu] + self.m[ju]);
            // Damping acts while the particles touch (in the adhesive band outside contact only
            // the adhesion pulls).
            let c = if delta > 0.0 {
                2.0 * self.law.damping * (k * mij).sqrt()
            } else {
                0.0
            };
            let f_rep = if delta > 0.0 { k * delta } else { 0.0 };
            let fnorm = f_rep - gamma + c * ddot;
            let mut fi = nrm * (-fnorm);
            // Damping work is heat: trapezoidal over the overlap change since the last step, so
            // it equals the kinetic energy the damping takes to second order.
            let fd = c * ddot;
            let state = self.states[idx].as_mut().expect("set above");
            let wd = 0.5 * (state.damping + fd) * (delta - state.delta);
            state.surface = surf;
            state.delta = delta;
            state.damping = fd;
            q[iu] += 0.5 * wd;
            q[ju] += 0.5 * wd;
            self.heat_parts[0] += wd;
            // Friction on the tangential slip, while pressed.
            if f_rep > 0.0 && mu > 0.0 {
                let vt = vr - nrm * vr.dot(&nrm);
                let vt_abs = vt.norm2().sqrt();
                if vt_abs > 0.0 {
                    // The viscous stick regularization, capped so that an explicit step cannot
                    // overshoot with all neighbours pulling (a period-2 tangential mode would
                    // otherwise pump energy, invisible at whole steps).
                    let eta = (2.0 * (k * mij).sqrt()).min(0.05 * mij / dt);
                    let ft = (mu * f_rep).min(eta * vt_abs);
                    fi += vt * (ft / vt_abs);
                    q[iu] += 0.5 * ft * vt_abs * dt;
                    q[ju] += 0.5 * ft * vt_abs * dt;
                    self.heat_parts[1] += ft * vt_abs * dt;
                }
            }
            self.f[iu] += fi;
            self.f[ju] -= fi;
            // Seed conduction.
            let rm = 0.5 * rs;
            let g = if D::N == 3 {
                4.0 * self.lambda * rm
            } else {
                2.0 * self.lambda * self.thickness
            };
            let h = g * (t0[ju] - t0[iu]);
            flux[iu] += h;
            flux[ju] -= h;
        }
        if let Some(tool) = self.tool {
            for i in 0..n {
                let p = D::to3(&self.x[i]);
                let rel = [p[0] - tool.centre[0], p[1] - tool.centre[1]];
                let rho = (rel[0] * rel[0] + rel[1] * rel[1]).sqrt();
                let delta = tool.radius + self.r[i] - rho;
                if delta <= 0.0 || rho == 0.0 {
                    continue;
                }
                let nn = [rel[0] / rho, rel[1] / rho];
                let qp = [tool.radius * nn[0], tool.radius * nn[1]];
                let vs = [
                    tool.velocity[0] - tool.omega * qp[1],
                    tool.velocity[1] + tool.omega * qp[0],
                ];
                let vi = D::to3(&self.v[i]);
                let vr = [vi[0] - vs[0], vi[1] - vs[1]];
                let vn = vr[0] * nn[0] + vr[1] * nn[1];
                let c = 2.0 * self.law.damping * (k * self.m[i]).sqrt();
                let fnorm = (k * delta - c * vn).max(0.0);
                let vt = [vr[0] - vn * nn[0], vr[1] - vn * nn[1]];
                let vt_abs = (vt[0] * vt[0] + vt[1] * vt[1]).sqrt();
                let mut fv = [fnorm * nn[0], fnorm * nn[1], 0.0];
                if vt_abs > 0.0 {
                    let eta = (2.0 * (k * self.m[i]).sqrt()).min(0.25 * self.m[i] / dt);
                    let ft = (mu * fnorm).min(eta * vt_abs);
                    fv[0] -= ft * vt[0] / vt_abs;
                    fv[1] -= ft * vt[1] / vt_abs;
                    // Half the slip work heats the particle; the tool keeps the other half.
                    q[i] += 0.5 * ft * vt_abs * dt;
                    self.heat_parts[2] += 0.5 * ft * vt_abs * dt;
                }
                let mut f = D::zero();
                for a in 0..D::N.min(2) {
                    f[a] = fv[a];
                }
                self.f[i] += f;
                // Conduction to the tool.
                let g = if D::N == 3 {
                    4.0 * self.lambda * self.r[i]
                } else {
                    2.0 * self.lambda * self.thickness
                };
                let h = tool.conductance_factor * g * (tool.temperature - t0[i]);
                flux[i] += h;
                self.heat_in += h * dt;
            }
        }
        let mut q_total = 0.0;
        for i in 0..n {
            q_total += q[i];
            if self.fixed[i] {
                self.heat_out += q[i] + flux[i] * dt;
                self.f[i] = D::zero();
            } else {
                self.t[i] += (q[i] + flux[i] * dt) / self.cap[i];
            }
            self.gamma_mean[i] = if gcount[i] > 0 {
                gsum[i] / gcount[i] as f64
            } else {
                0.0
            };
            // Stirring: motion relative to the mean of the interacting neighbours (a rigid
            // motion of the block does not count).
            if gcount[i] > 0 && !self.fixed[i] {
                let rel = self.v[i] - vsum[i] * (1.0 / gcount[i] as f64);
                self.u[i] += rel.norm2().sqrt() * dt;
            }
        }
        self.heat_in += q_total;
        self.scratch = work;
        Ok(())
    }

    /// Heat made so far by pair damping, inter-particle friction and tool friction (J).
    pub fn heat_sources(&self) -> [f64; 3] {
        self.heat_parts
    }

    /// Check the explicit conduction bound `min C_i / Σ g` against the step (s).
    pub fn conduction_bound(&self) -> f64 {
        let g = if D::N == 3 {
            4.0 * self.lambda * self.r.iter().cloned().fold(0.0, f64::max)
        } else {
            2.0 * self.lambda * self.thickness
        };
        let zmax = if D::N == 3 { 12.0 } else { 6.0 };
        self.cap.iter().cloned().fold(f64::INFINITY, f64::min) / (zmax * g)
    }

    /// The time step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Time (s).
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Positions (m).
    pub fn positions(&self) -> &[D::Vector] {
        &self.x
    }
    /// Velocities (m/s).
    pub fn velocities(&self) -> &[D::Vector] {
        &self.v
    }
    /// Radii (m).
    pub fn radii(&self) -> &[f64] {
        &self.r
    }
    /// Temperatures (K).
    pub fn temperatures(&self) -> &[f64] {
        &self.t
    }
    /// Plate of origin per particle.
    pub fn plates(&self) -> &[u8] {
        &self.plate
    }
    /// Stirring displacement `U_i = ∫|v_i − v̄_i| dt` per particle (m).
    pub fn displacements(&self) -> &[f64] {
        &self.u
    }
    /// The tool.
    pub fn tool(&self) -> Option<&DemTool> {
        self.tool.as_ref()
    }
    /// How many contact searches were made.
    pub fn searches(&self) -> u64 {
        self.contacts_searched
    }

    /// Pairs following each surface now: (A, B, C).
    pub fn surface_counts(&self) -> (usize, usize, usize) {
        let mut all = self.surface.clone();
        for (&(i, j), st) in self.pairs.iter().zip(&self.states) {
            if let Some(st) = st {
                all.insert(key(i, j), *st);
            }
        }
        let mut c = (0, 0, 0);
        for s in all.values() {
            match s.surface {
                Surface::A => c.0 += 1,
                Surface::B => c.1 += 1,
                Surface::C => c.2 += 1,
            }
        }
        c
    }

    /// The surface of pair (i, j), if it ever interacted.
    pub fn surface_of(&self, i: usize, j: usize) -> Option<Surface> {
        let (a, b) = (i.min(j) as u32, i.max(j) as u32);
        if let Ok(k) = self.pairs.binary_search(&(a, b)) {
            if let Some(st) = self.states[k] {
                return Some(st.surface);
            }
        }
        self.surface.get(&key(a, b)).map(|s| s.surface)
    }

    /// Cohesion class of every particle (the seed's cohesion map); particles with no
    /// interacting pair are `Weaker`.
    pub fn cohesion_map(&self) -> Vec<CohesionClass> {
        self.gamma_mean
            .iter()
            .map(|&g| {
                if g > 1.05 * self.gamma_raw {
                    CohesionClass::Harder
                } else if g < 0.95 * self.gamma_raw {
                    CohesionClass::Weaker
                } else {
                    CohesionClass::Raw
                }
            })
            .collect()
    }

    /// The particles as VTK XML (`.vtu`, ParaView): points with radius, velocity, temperature,
    /// plate, cohesion class (0 raw, 1 weaker, 2 harder) and stirring displacement.
    pub fn vtu(&self) -> String {
        use std::fmt::Write as _;
        let n = self.x.len();
        let mut s = String::with_capacity(n * 120);
        let _ = write!(
            s,
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" \
             byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"{n}\" \
             NumberOfCells=\"{n}\">\n<Points>\n"
        );
        let array =
            |s: &mut String, name: &str, comps: usize, vals: &mut dyn Iterator<Item = f64>| {
                let _ = write!(
                    s,
                    "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"{comps}\" \
                 format=\"ascii\">"
                );
                for v in vals {
                    let _ = write!(s, "{v:e} ");
                }
                s.push_str("</DataArray>\n");
            };
        array(&mut s, "Points", 3, &mut self.x.iter().flat_map(D::to3));
        s.push_str("</Points>\n<PointData Scalars=\"temperature\">\n");
        array(&mut s, "radius", 1, &mut self.r.iter().copied());
        array(&mut s, "velocity", 3, &mut self.v.iter().flat_map(D::to3));
        array(&mut s, "temperature", 1, &mut self.t.iter().copied());
        array(
            &mut s,
            "plate",
            1,
            &mut self.plate.iter().map(|&p| p as f64),
        );
        let classes = self.cohesion_map();
        array(
            &mut s,
            "cohesion",
            1,
            &mut classes.iter().map(|c| match c {
                CohesionClass::Raw => 0.0,
                CohesionClass::Weaker => 1.0,
                CohesionClass::Harder => 2.0,
            }),
        );
        array(&mut s, "stirring", 1, &mut self.u.iter().copied());
        s.push_str("</PointData>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">");
        for i in 0..n {
            let _ = write!(s, "{i} ");
        }
        s.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">");
        for i in 0..n {
            let _ = write!(s, "{} ", i + 1);
        }
        s.push_str("</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">");
        for _ in 0..n {
            s.push_str("1 ");
        }
        s.push_str("</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
        s
    }

    /// Heat balance (J): `(Σ C_i (T_i − T_i⁰), heat made + brought in by the tool, heat taken by
    /// the held particles)`; the first equals the second minus the third to round-off.
    pub fn heat_balance(&self) -> (f64, f64, f64) {
        let stored: f64 = self
            .cap
            .iter()
            .zip(&self.t)
            .map(|(c, t)| c * t)
            .sum::<f64>()
            - self.reference_heat;
        (stored, self.heat_in, self.heat_out)
    }
}

/// What a pair remembers: its surface, and the overlap (m) and damping force (N) of its last
/// step for the trapezoidal damping work.
#[derive(Clone, Copy, Debug)]
struct PairState {
    surface: Surface,
    delta: f64,
    damping: f64,
}

fn key(i: u32, j: u32) -> u64 {
    ((i.min(j) as u64) << 32) | i.max(j) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn surface_interpolates_and_refuses_temperatures_outside() {
        let s = AdhesionSurface::new(vec![300.0, 500.0], vec![0.0, 1.0], vec![1.0, 3.0, 2.0, 4.0])
            .unwrap();
        assert!((s.value(400.0, 0.5).unwrap() - 2.5).abs() < 1e-15);
        assert!((s.value(300.0, 7.0).unwrap() - 3.0).abs() < 1e-15);
        let e = s.value(600.0, 0.0).unwrap_err().to_string();
        assert!(
            e.contains("outside the adhesion table") && e.contains("600"),
            "{e}"
        );
        assert!(AdhesionSurface::new(vec![300.0, 300.0], vec![0.0, 1.0], vec![0.0; 4]).is_err());
        assert!(AdhesionSurface::new(vec![300.0, 400.0], vec![0.0, 1.0], vec![0.0; 3]).is_err());
        assert!(AdhesionSurface::new(
            vec![300.0, 400.0],
            vec![0.0, 1.0],
            vec![-1.0, 0.0, 0.0, 0.0]
        )
        .is_err());
    }

    #[test]
    fn illustrative_surfaces_have_the_published_shapes() {
        let law = DemLaw::illustrative(1e6, 1.0, 1e-3, 293.0, 800.0).unwrap();
        let (a, b, c) = (&law.a, &law.b, &law.c);
        // A falls with T and rises with U; B is zero cold and rises; C falls with T.
        assert!(a.value(300.0, 0.0).unwrap() > a.value(700.0, 0.0).unwrap());
        assert!(a.value(400.0, 4e-3).unwrap() > a.value(400.0, 0.0).unwrap());
        assert_eq!(b.value(293.0, 0.0).unwrap(), 0.0);
        assert!(b.value(600.0, 0.0).unwrap() > b.value(400.0, 0.0).unwrap());
        assert!(c.value(300.0, 0.0).unwrap() > c.value(700.0, 0.0).unwrap());
        // Raw material and the stirred law meet at some temperature (C → A happens).
        assert!(c.value(293.0, 0.0).unwrap() > a.value(293.0, 0.0).unwrap());
        assert!(c.value(800.0, 0.0).unwrap() < a.value(800.0, 5e-3).unwrap());
    }
}

// ----- checkpoints ---------------------------------------------------------------------------

mca_core::codec_struct!([] AdhesionSurface { t, u, values });
mca_core::codec_struct!([] DemLaw { stiffness, damping, friction, range, a, b, c });
mca_core::codec_enum!([] Surface { 0 => A, 1 => B, 2 => C });
mca_core::codec_struct!([] DemTool { centre, radius, omega, velocity, temperature, conductance_factor });
mca_core::codec_struct!([] PairState { surface, delta, damping });
mca_core::codec_struct!([D: Dim] Scratch<D> { q, gsum, gcount, vsum, t0, flux });
mca_core::codec_struct!([D: Dim] DemSystem<D> {
    law, x, v, f, m, r, plate, fixed, t, cap, u, lambda, thickness, surface, pairs, states,
    x_build, skin, dt, time, steps, tool, heat_in, heat_out, heat_parts, reference_heat,
    gamma_mean, gamma_raw, contacts_searched, scratch,
});

impl<D: Dim> DemSystem<D> {
    /// The kind recorded in DEM checkpoints (`Dem<D2>`, `Dem<D3>`).
    pub fn checkpoint_kind() -> String {
        format!("Dem<D{}>", D::N)
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Append the whole system to a checkpoint payload (format: `mca_core::checkpoint`).
    pub fn encode(&self, w: &mut mca_core::checkpoint::Writer) {
        mca_core::checkpoint::Codec::put(self, w);
    }

    /// Read a system written by [`DemSystem::encode`].
    pub fn decode(r: &mut mca_core::checkpoint::Reader<'_>) -> Result<Self> {
        let s: Self = mca_core::checkpoint::Codec::get(r)?;
        let n = s.x.len();
        if [
            s.v.len(),
            s.f.len(),
            s.m.len(),
            s.r.len(),
            s.plate.len(),
            s.t.len(),
        ]
        .iter()
        .any(|&l| l != n)
            || s.states.len() != s.pairs.len()
            || s.pairs
                .iter()
                .any(|&(i, j)| i as usize >= n || j as usize >= n)
        {
            return Err(r.bad("inconsistent DEM state lengths: a damaged or foreign file"));
        }
        Ok(s)
    }
}
