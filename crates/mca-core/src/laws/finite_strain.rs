//! Finite strain: faces that follow the deformation (docs/theory.md §6, "Nanson").
//!
//! With fixed volumes and face areas and the face normal taken along the bond, the
//! homogenization identity `Σ q S n⊗n = Ω I` drifts by O(ε) with the strain ε (docs/theory.md
//! §6). Here each automaton's deformation gradient `F_i` is fitted to its bonds
//! (`F = (Σ d⊗d₀)(Σ d₀⊗d₀)⁻¹`), its volume is `Ω = J Ω₀`, and each bonded pair's face follows
//! Nanson's formula `S m = J F̄⁻ᵀ S₀ m₀` with `F̄ = ½(F_i + F_j)`. The pair's normal `n` is then the
//! face normal `m`, distinct from the bond direction `b`: tractions are decomposed on the face, the
//! arm of the homogenization and of the torques is `q b`, and the identity `Σ q S b⊗m = Ω I` holds
//! exactly for affine deformation. The pair kinematics that drive the law are the relative
//! displacement of the contact points `Δu` plus the correction `r Δε̄ (m_h − b_h)` that turns the
//! bond's `Δε b` into the face's `Δε m` (`Δε̄` the mean incremental strain of the two automata),
//! so the traction increment is `2G Δε·m + λ tr Δε m` exactly for affine increments.

use crate::dim::{Dim, Linear};
use nalgebra::Matrix3;

/// Per-pair finite-strain data.
#[derive(Clone, Copy, Debug, Default)]
pub struct FacePair<D: Dim> {
    /// Reference bond vector d₀ (m); zero for pairs whose face does not follow (contacts).
    pub d_ref: D::Vector,
    /// Reference face area S₀ (m²).
    pub s0: f64,
    /// Bond vector at the end of the previous step (m).
    pub b_prev: D::Vector,
}

/// Per-automaton finite-strain data.
#[derive(Clone, Debug, Default)]
pub struct FaceState<D: Dim> {
    /// Pair data, aligned with the pair list.
    pub pairs: Vec<FacePair<D>>,
    /// `(Σ d₀⊗d₀)⁻¹` per automaton (1/m², 3×3; zz = 1 in 2D).
    pub a_inv: Vec<Matrix3<f64>>,
    /// Deformation gradient at the end of the previous step (dimensionless).
    pub f_prev: Vec<Matrix3<f64>>,
    /// Deformation gradient now (dimensionless).
    pub f_now: Vec<Matrix3<f64>>,
    /// Incremental strain of this step (dimensionless).
    pub deps: Vec<Matrix3<f64>>,
    /// Reference volumes Ω₀ (m³).
    pub omega0: Vec<f64>,
}

/// Outer product of two vectors as a 3×3 matrix (2D: zero z row/column).
pub fn outer<D: Dim>(a: &D::Vector, b: &D::Vector) -> Matrix3<f64> {
    let (a, b) = (D::to3(a), D::to3(b));
    Matrix3::from_fn(|r, c| a[r] * b[c])
}

/// `M v` for a 3×3 matrix and a D-vector.
pub fn apply<D: Dim>(m: &Matrix3<f64>, v: &D::Vector) -> D::Vector {
    let v3 = D::to3(v);
    let mut o = [0.0; 3];
    for r in 0..3 {
        o[r] = m[(r, 0)] * v3[0] + m[(r, 1)] * v3[1] + m[(r, 2)] * v3[2];
    }
    D::vec(o)
}

/// The matrix with the 2D out-of-plane entry set to 1 (identity in z).
pub fn embed(mut m: Matrix3<f64>, dim: usize) -> Matrix3<f64> {
    if dim == 2 {
        m[(2, 2)] = 1.0;
    }
    m
}

/// Inverse, or the identity for a singular matrix (an automaton with too few bonds).
pub fn inverse_or_identity(m: &Matrix3<f64>) -> Matrix3<f64> {
    m.try_inverse().unwrap_or_else(Matrix3::identity)
}

impl<D: Dim> FacePair<D> {
    /// A pair whose face follows the deformation from reference bond `d_ref` and area `s0`.
    pub fn bonded(d_ref: D::Vector, s0: f64) -> Self {
        FacePair {
            d_ref,
            s0,
            b_prev: d_ref,
        }
    }
    /// A contact: its face does not follow.
    pub fn contact(d: D::Vector, s0: f64) -> Self {
        FacePair {
            d_ref: D::zero(),
            s0,
            b_prev: d,
        }
    }
    /// Whether the face follows the deformation.
    pub fn follows(&self) -> bool {
        self.d_ref.norm2() > 0.0
    }
}

/// Face area and unit normal of a bonded pair for the mean deformation gradient `f` (Nanson).
pub fn face<D: Dim>(f: &Matrix3<f64>, fp: &FacePair<D>) -> (f64, D::Vector) {
    let j = f.determinant();
    let fit = inverse_or_identity(f).transpose();
    let m0 = fp.d_ref * (1.0 / fp.d_ref.norm2().sqrt());
    let sm = apply::<D>(&fit, &m0) * (j * fp.s0);
    let s = sm.norm2().sqrt();
    (s, sm * (1.0 / s))
}

/// Symmetric part of a 3×3 matrix.
pub fn sym(m: &Matrix3<f64>) -> Matrix3<f64> {
    (m + m.transpose()) * 0.5
}

/// Normalized sum of two unit vectors (their bisector).
pub fn bisector<D: Dim>(a: &D::Vector, b: &D::Vector) -> D::Vector {
    let s = *a + *b;
    s * (1.0 / s.norm2().sqrt())
}

crate::codec_struct!([D: Dim] FacePair<D> { d_ref, s0, b_prev });
crate::codec_struct!([D: Dim] FaceState<D> { pairs, a_inv, f_prev, f_now, deps, omega0 });
