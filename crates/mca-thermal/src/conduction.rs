//! Pair conductances and the two conduction updates (explicit, implicit backward Euler).
//!
//! Heat flows through every bonded or contact pair: `Q̇_ij = g_ij (T_j − T_i)`, antisymmetric,
//! so the heat inside the body is conserved to round-off by both updates.

use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{Argsort, Pair as Idx, SparseColMat, SymbolicSparseColMat};
use faer::{Mat, Side};
use mca_core::{Dim, McaError, PairKind, Result, Simulation};

/// How the conductance of a pair is computed (docs/theory.md §8).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ConductanceModel {
    /// Two-point flux through the contact face, the two halves in series:
    /// `g_ij = S_ij / (q_ij/λ_i + q_ji/λ_j)` (W/K). On a Voronoi packing
    /// `Σ_j S_ij r_ij = 2 d Ω_i`, so a uniform gradient carries exactly the continuum flux: the
    /// diffusivity is `λ/(ρc)`.
    #[default]
    Consistent,
    /// The first seed's model (Richard et al.): a `2R_m × 2R_m` transmission surface over the
    /// distance `R_m` (the mean radius), `g_ij = 4 λ_ij R_m` in 3D and `2 λ_ij h` in 2D (a
    /// `2R_m × h` surface), `λ_ij` the harmonic mean. Each automaton keeps its own capacity
    /// `m_i c_i` (the seed's pair-equivalent `ρ_ij c_ij V_ij` coincides with it for equal
    /// materials and would not conserve heat otherwise). Its diffusivity is not `λ/(ρc)`: the
    /// `heat_conduction` example measures it per packing.
    Seed,
}

/// A conducting pair: automata and conductance (W/K).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Link {
    pub i: u32,
    pub j: u32,
    pub g: f64,
}

/// The conductances of all pairs that conduct now (bonded, partly broken or in contact).
/// `lambda` is per automaton (W/(m·K)); `contact_factor` scales unbonded contacts.
pub(crate) fn links<D: Dim>(
    sim: &Simulation<D>,
    lambda: &[f64],
    model: ConductanceModel,
    contact_factor: f64,
    out: &mut Vec<Link>,
) {
    out.clear();
    let diam = sim.diameters();
    let h = sim.thickness();
    for p in sim.pairs() {
        let w = match p.kind {
            PairKind::Open => continue,
            PairKind::Bonded => {
                let phi = p.phi();
                phi + (1.0 - phi) * contact_factor
            }
            PairKind::Contact => contact_factor,
        };
        if w == 0.0 {
            continue;
        }
        let (i, j) = (p.i as usize, p.j as usize);
        let (li, lj) = (lambda[i], lambda[j]);
        let g = match model {
            ConductanceModel::Consistent => {
                if li == 0.0 || lj == 0.0 {
                    0.0
                } else {
                    p.area / (p.q_ij / li + p.q_ji() / lj)
                }
            }
            ConductanceModel::Seed => {
                let lm = if li + lj > 0.0 {
                    2.0 * li * lj / (li + lj)
                } else {
                    0.0
                };
                let rm = 0.25 * (diam[i] + diam[j]);
                if D::N == 3 {
                    4.0 * lm * rm
                } else {
                    2.0 * lm * h
                }
            }
        };
        if g > 0.0 {
            out.push(Link {
                i: p.i,
                j: p.j,
                g: w * g,
            });
        }
    }
}

/// Backward Euler on `(C + h (L + H)) T⁺ = C T + h (g T_fixed + H T_amb)` over the free automata,
/// with the symbolic Cholesky factorization kept while the conducting-pair graph (and the set of
/// fixed automata) does not change, and the numeric one while the matrix does not change.
#[derive(Default)]
pub(crate) struct Implicit {
    /// Free-automaton index of each automaton (`u32::MAX` when fixed).
    free: Vec<u32>,
    /// The free–free links of the pattern, in the order of the matrix entries.
    pattern: Vec<(u32, u32)>,
    symbolic: Option<(
        SymbolicSparseColMat<usize>,
        Argsort<usize>,
        SymbolicLlt<usize>,
    )>,
    values: Vec<f64>,
    numeric: Option<Llt<usize, f64>>,
    /// How many symbolic analyses were made (W/O a graph change there is one).
    pub symbolic_builds: u64,
    /// How many numeric factorizations were made.
    pub numeric_builds: u64,
}

/// What the implicit step needs of the heat model.
pub(crate) struct System<'a> {
    pub cap: &'a [f64],
    pub fixed: &'a [bool],
    pub conv: &'a [f64],
    pub t_amb: &'a [f64],
    pub links: &'a [Link],
}

impl Implicit {
    /// One backward-Euler step of length `h` (s) on `t` (K); returns the heat that entered
    /// through the boundaries (J).
    pub fn step(&mut self, sys: &System<'_>, h: f64, t: &mut [f64]) -> Result<f64> {
        let n = t.len();
        // The pattern: free automata, free–free links.
        let mut free = Vec::with_capacity(n);
        let mut nf = 0u32;
        for &f in sys.fixed {
            if f {
                free.push(u32::MAX);
            } else {
                free.push(nf);
                nf += 1;
            }
        }
        let mut pattern = Vec::with_capacity(sys.links.len());
        for l in sys.links {
            let (a, b) = (free[l.i as usize], free[l.j as usize]);
            if a != u32::MAX && b != u32::MAX {
                pattern.push((a.max(b), a.min(b)));
            }
        }
        let nf = nf as usize;
        if nf == 0 {
            return Ok(0.0);
        }
        if self.symbolic.is_none() || pattern != self.pattern || free != self.free {
            let mut idx: Vec<Idx<usize, usize>> = (0..nf).map(|k| Idx::new(k, k)).collect();
            idx.extend(
                pattern
                    .iter()
                    .map(|&(r, c)| Idx::new(r as usize, c as usize)),
            );
            let (sym, argsort) = SymbolicSparseColMat::try_new_from_indices(nf, nf, &idx)
                .map_err(|e| McaError::Invalid(format!("heat matrix pattern: {e:?}")))?;
            let llt = SymbolicLlt::try_new(sym.as_ref(), Side::Lower)
                .map_err(|e| McaError::Invalid(format!("heat matrix analysis: {e:?}")))?;
            self.symbolic = Some((sym, argsort, llt));
            self.pattern = pattern;
            self.free = free;
            self.numeric = None;
            self.symbolic_builds += 1;
        }
        // Values in entry order: diagonal, then the links.
        let mut values = vec![0.0; nf + self.pattern.len()];
        let mut rhs = Mat::<f64>::zeros(nf, 1);
        let mut k = nf;
        for i in 0..n {
            let a = self.free[i];
            if a != u32::MAX {
                values[a as usize] = sys.cap[i] + h * sys.conv[i];
                rhs[(a as usize, 0)] = sys.cap[i] * t[i] + h * sys.conv[i] * sys.t_amb[i];
            }
        }
        for l in sys.links {
            let (a, b) = (self.free[l.i as usize], self.free[l.j as usize]);
            let hg = h * l.g;
            match (a != u32::MAX, b != u32::MAX) {
                (true, true) => {
                    values[a as usize] += hg;
                    values[b as usize] += hg;
                    values[k] = -hg;
                    k += 1;
                }
                (true, false) => {
                    values[a as usize] += hg;
                    rhs[(a as usize, 0)] += hg * t[l.j as usize];
                }
                (false, true) => {
                    values[b as usize] += hg;
                    rhs[(b as usize, 0)] += hg * t[l.i as usize];
                }
                (false, false) => {}
            }
        }
        let (sym, argsort, llt_sym) = self.symbolic.as_ref().expect("analysed above");
        if self.numeric.is_none() || values != self.values {
            let mat = SparseColMat::new_from_argsort(sym.clone(), argsort, &values)
                .map_err(|e| McaError::Invalid(format!("heat matrix: {e:?}")))?;
            let llt = Llt::try_new_with_symbolic(llt_sym.clone(), mat.as_ref(), Side::Lower)
                .map_err(|e| {
                    McaError::Invalid(format!(
                        "heat matrix is not positive definite ({e:?}): a capacity or \
                         conductance is not positive"
                    ))
                })?;
            self.numeric = Some(llt);
            self.values = values;
            self.numeric_builds += 1;
        }
        use faer::prelude::Solve;
        self.numeric
            .as_ref()
            .expect("factorized above")
            .solve_in_place(&mut rhs);
        // New temperatures and the heat that came in through the boundaries, consistent with
        // the update: Σ C ΔT = h Σ_boundary links g (T_f − T⁺) + h Σ H (T_amb − T⁺).
        let mut q_in = 0.0;
        for i in 0..n {
            let a = self.free[i];
            if a != u32::MAX {
                t[i] = rhs[(a as usize, 0)];
                q_in += h * sys.conv[i] * (sys.t_amb[i] - t[i]);
            }
        }
        for l in sys.links {
            let (fi, fj) = (sys.fixed[l.i as usize], sys.fixed[l.j as usize]);
            if fi != fj {
                let (free_end, fixed_end) = if fi { (l.j, l.i) } else { (l.i, l.j) };
                q_in += h * l.g * (t[fixed_end as usize] - t[free_end as usize]);
            }
        }
        Ok(q_in)
    }
}

/// One forward-Euler step of length `h` (s); returns the heat that entered through the
/// boundaries (J). `flux` is scratch of the automata's length.
pub(crate) fn explicit_step(sys: &System<'_>, h: f64, t: &mut [f64], flux: &mut [f64]) -> f64 {
    flux.fill(0.0);
    for l in sys.links {
        let q = l.g * (t[l.j as usize] - t[l.i as usize]);
        flux[l.i as usize] += q;
        flux[l.j as usize] -= q;
    }
    let mut q_in = 0.0;
    for i in 0..t.len() {
        if sys.fixed[i] {
            // What flows into a held automaton leaves the body there.
            q_in -= h * flux[i];
        } else {
            let c = sys.conv[i] * (sys.t_amb[i] - t[i]);
            q_in += h * c;
            t[i] += h * (flux[i] + c) / sys.cap[i];
        }
    }
    q_in
}

/// The explicit stability bound `min_i C_i / (Σ_j g_ij + H_i)` over the free automata (s);
/// infinite when nothing conducts.
pub(crate) fn stable_step(sys: &System<'_>, sum: &mut [f64]) -> f64 {
    sum.copy_from_slice(sys.conv);
    for l in sys.links {
        sum[l.i as usize] += l.g;
        sum[l.j as usize] += l.g;
    }
    let mut dt = f64::INFINITY;
    for i in 0..sum.len() {
        if !sys.fixed[i] && sum[i] > 0.0 {
            dt = dt.min(sys.cap[i] / sum[i]);
        }
    }
    dt
}

mca_core::codec_enum!([] ConductanceModel { 0 => Consistent, 1 => Seed });
mca_core::codec_struct!([] Link { i, j, g });
