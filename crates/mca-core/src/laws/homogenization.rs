//! Homogenization: an automaton's stress tensor from the tractions its pairs carry on its faces,
//! and the optional surface correction (docs/theory.md §3).
//!
//! `σ_i = (1/Ω_i) Σ_j q_ij S_ij b_ij ⊗ t_ij` (symmetrized), with `q_ij` the distance from the centre
//! of `i` to the face (m), `S_ij` the face area (m²), `b_ij` the bond direction (the pair normal, or
//! the face arm when faces follow the deformation, §6) and `t_ij = σ_i(j) n_ij + τ_i(j)` the
//! traction of `i`'s side (Pa); plane strain's `σ_zz` is tracked apart. Surface automata miss
//! faces; the surface correction (`Settings::surface_correction`) solves `σ_i = sym(A_i⁻¹ T_i)`
//! with `A_i = Σ q S b⊗m`, which recovers a homogeneous stress through any set of faces that spans
//! the space and keeps the plain estimate bitwise in the interior, where `A_i = Ω_i I`.
//!
//! Validated here on closed-form cells (a homogeneous stress read back through a full cell and a
//! cell missing faces); the block-level figures are in `docs/validation.md` (E2, P1).

use crate::dim::{Dim, Sym3};
use crate::pair::Pair;

/// One side's arm length `q` (m) and traction `σ_side n + τ_side` (Pa) on a pair's face, with the
/// bonded-part weights `(wn, wt)` of a partly broken bond (1 for an intact bond or a contact).
#[inline(always)]
pub fn side_traction<D: Dim>(p: &Pair<D>, side_j: bool, wn: f64, wt: f64) -> (f64, D::Vector) {
    if side_j {
        (p.q_ji(), p.n * (wn * p.sig_j) + p.tau_j * wt)
    } else {
        (p.q_ij, p.n * (wn * p.sig_i) + p.tau_i * wt)
    }
}

/// Add one face's term `q S sym(b ⊗ t)` (arm length `q`, m; face area `area`, m²; bond direction
/// `b`; traction `t`, Pa) to the sum `s` (N·m).
#[inline(always)]
pub fn add_face<D: Dim>(s: &mut Sym3, q: f64, area: f64, b: &D::Vector, t: &D::Vector) {
    D::add_sym_outer(s, q * area, b, t);
}

/// The stress (Pa) of a face sum `s` (N·m) over the automaton's volume `volume` (m³).
#[inline(always)]
pub fn per_volume(s: Sym3, volume: f64) -> Sym3 {
    s.scale(1.0 / volume)
}

/// The sums of the surface correction over one automaton's faces: the fabric `A = Σ q S b⊗m`
/// (m³) and `T = Σ q S b⊗t` (N·m), in the first `n` rows and columns (`n` = 2 or 3).
#[derive(Clone, Copy, Debug, Default)]
pub struct SurfaceSums {
    a: [[f64; 3]; 3],
    t: [[f64; 3]; 3],
}

impl SurfaceSums {
    /// Add one face: weight `w = q S` (m³), bond direction `b`, face normal `m`, traction `t` (Pa),
    /// as 3-vectors (z = 0 in 2D).
    #[inline(always)]
    pub fn add(&mut self, n: usize, w: f64, b: &[f64; 3], m: &[f64; 3], t: &[f64; 3]) {
        for r in 0..n {
            for c in 0..n {
                self.a[r][c] += w * b[r] * m[c];
                self.t[r][c] += w * b[r] * t[c];
            }
        }
    }

    /// Write `sym(A⁻¹ T)` into `st` (its in-plane block in 2D, `n` = 2: σ_zz is left as it is)
    /// for an automaton of volume `volume` (m³), unless the fabric is `Ω I` (an interior
    /// automaton: the plain estimate is exact and kept bitwise) or its faces do not span the
    /// space (`det A` below 5 % of the isotropic fabric of the same trace: the plain estimate is
    /// kept). Returns whether it wrote.
    pub fn correct(&self, n: usize, volume: f64, st: &mut Sym3) -> bool {
        let (a, t, om) = (&self.a, &self.t, volume);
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
            return false;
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
            return false;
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
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A homogeneous stress σ on the six faces of a unit cube cell (edge a, arm a/2, area a²):
    /// `t = σ m`. The plain estimate reads σ exactly (the fabric is `Ω I`); with the +z face
    /// missing it reads half of σ_zz, and the corrected estimate reads σ again.
    #[test]
    fn homogeneous_stress_through_a_cube_cell_with_and_without_a_face() {
        let s = [[30e6, 5e6, -2e6], [5e6, -10e6, 7e6], [-2e6, 7e6, 20e6]];
        let a = 1e-3;
        let (w, vol) = (0.5 * a * a * a, a * a * a);
        let normals: [[f64; 3]; 6] = [
            [1., 0., 0.],
            [-1., 0., 0.],
            [0., 1., 0.],
            [0., -1., 0.],
            [0., 0., 1.],
            [0., 0., -1.],
        ];
        let traction = |m: &[f64; 3]| [0, 1, 2].map(|r| (0..3).map(|c| s[r][c] * m[c]).sum());
        let read = |skip_top: bool| {
            let mut plain = Sym3::default();
            let mut sums = SurfaceSums::default();
            for m in normals.iter().filter(|m| !(skip_top && m[2] == 1.0)) {
                let t: [f64; 3] = traction(m);
                let (mv, tv) = (nalgebra::Vector3::from(*m), nalgebra::Vector3::from(t));
                add_face::<crate::D3>(&mut plain, 0.5 * a, a * a, &mv, &tv);
                sums.add(3, w, m, m, &t);
            }
            let plain = per_volume(plain, vol);
            let mut corrected = plain;
            let wrote = sums.correct(3, vol, &mut corrected);
            (plain, corrected, wrote)
        };
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * 30e6;
        let (plain, corrected, wrote) = read(false);
        assert!(
            !wrote,
            "the full cell's fabric is Ω I: the plain estimate stands"
        );
        assert_eq!(plain, corrected);
        for (got, want) in [
            (plain.xx, s[0][0]),
            (plain.yy, s[1][1]),
            (plain.zz, s[2][2]),
            (plain.xy, s[0][1]),
            (plain.yz, s[1][2]),
            (plain.xz, s[0][2]),
        ] {
            assert!(close(got, want), "{got} vs {want}");
        }
        let (plain, corrected, wrote) = read(true);
        assert!(wrote);
        assert!(
            close(plain.zz, 0.5 * s[2][2]),
            "missing face: σ_zz read at half"
        );
        for (got, want) in [
            (corrected.xx, s[0][0]),
            (corrected.yy, s[1][1]),
            (corrected.zz, s[2][2]),
            (corrected.xy, s[0][1]),
            (corrected.yz, s[1][2]),
            (corrected.xz, s[0][2]),
        ] {
            assert!(close(got, want), "corrected {got} vs {want}");
        }
    }

    /// Faces that do not span the space (only ±x): the plain estimate is kept.
    #[test]
    fn faces_that_do_not_span_keep_the_plain_estimate() {
        let mut sums = SurfaceSums::default();
        for m in [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]] {
            sums.add(2, 0.5, &m, &m, &[m[0] * 1e6, 0.0, 0.0]);
        }
        let mut st = Sym3 {
            xx: 1.0,
            ..Sym3::default()
        };
        assert!(!sums.correct(2, 1.0, &mut st));
        assert_eq!(st.xx, 1.0);
    }
}
