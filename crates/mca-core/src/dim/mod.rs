//! The dimension seam: everything that differs between 2D and 3D lives here.
//!
//! The solver is written once, generic over `D: Dim`. A [`Dim`] supplies the vector type (positions
//! in m, velocities in m/s, forces in N), the angular type (a scalar in 2D, a 3-vector in 3D: angular
//! velocity in rad/s, torque in N·m) and the few operations that really differ: the generalized
//! cross products, the rotation of pair quantities with the pair, and the embedding of in-plane
//! tensors into the full 3×3 stress.
//!
//! Nothing outside this module names `Vector2` or `Vector3`.

pub mod lane;

use nalgebra::{Vector2, Vector3};
use std::fmt::Debug;
use std::ops::{Add, AddAssign, Index, IndexMut, Mul, MulAssign, Neg, Sub, SubAssign};

/// The seal of [`Dim`]: implemented for [`D2`] and [`D3`] only.
pub(crate) mod sealed {
    pub trait Sealed {}
    impl Sealed for super::D2 {}
    impl Sealed for super::D3 {}
}

/// A family of types indexed by the dimension (`Of<D2>`, `Of<D3>`), for [`Dim::select`]: for
/// instance `fn(&mut T<D>)`, so that a generic function can call a non-generic one written for
/// each dimension.
pub trait PerDim {
    /// The member of the family for dimension `D`.
    type Of<D: Dim>;
}

/// A periodic axis: positions are taken modulo `length` (m) from `origin` (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodicAxis {
    /// Start of the periodic cell (m).
    pub origin: f64,
    /// Length of the periodic cell (m).
    pub length: f64,
}

crate::codec_struct!([] PeriodicAxis { origin, length });

/// Arithmetic shared by the vector and angular types of a dimension.
pub trait Linear:
    Copy
    + Default
    + Debug
    + PartialEq
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Neg<Output = Self>
    + Mul<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign<f64>
    + crate::checkpoint::Codec
{
    /// Inner product.
    fn dot(&self, other: &Self) -> f64;
    /// All components finite (no NaN, no infinity).
    fn is_finite(&self) -> bool;
    /// Squared Euclidean norm.
    fn norm2(&self) -> f64 {
        self.dot(self)
    }
}

impl Linear for f64 {
    #[inline(always)]
    fn dot(&self, other: &Self) -> f64 {
        self * other
    }
    fn is_finite(&self) -> bool {
        f64::is_finite(*self)
    }
}
impl Linear for Vector2<f64> {
    #[inline(always)]
    fn dot(&self, other: &Self) -> f64 {
        self.x * other.x + self.y * other.y
    }
    fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}
impl Linear for Vector3<f64> {
    #[inline(always)]
    fn dot(&self, other: &Self) -> f64 {
        self.x * other.x + self.y * other.y + self.z * other.z
    }
    fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
}

/// A symmetric 3×3 tensor (stress in Pa, strain dimensionless). In 2D the `xz` and `yz`
/// components are zero and `zz` is the out-of-plane component (tracked in plane strain, zero in
/// plane stress).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sym3 {
    /// xx component.
    pub xx: f64,
    /// yy component.
    pub yy: f64,
    /// zz component.
    pub zz: f64,
    /// xy component.
    pub xy: f64,
    /// yz component.
    pub yz: f64,
    /// xz component.
    pub xz: f64,
}

crate::codec_struct!([] Sym3 { xx, yy, zz, xy, yz, xz });

impl Sym3 {
    /// Isotropic tensor `p I`.
    pub fn iso(p: f64) -> Self {
        Sym3 {
            xx: p,
            yy: p,
            zz: p,
            ..Default::default()
        }
    }
    /// Trace.
    pub fn trace(&self) -> f64 {
        self.xx + self.yy + self.zz
    }
    /// Mean value `tr/3` (Pa for a stress).
    pub fn mean(&self) -> f64 {
        self.trace() / 3.0
    }
    /// Deviator `s = σ − (tr σ/3) I`.
    pub fn deviator(&self) -> Self {
        let m = self.mean();
        Sym3 {
            xx: self.xx - m,
            yy: self.yy - m,
            zz: self.zz - m,
            ..*self
        }
    }
    /// `s : s` of this tensor (Frobenius inner product with itself).
    pub fn ddot_self(&self) -> f64 {
        self.xx * self.xx
            + self.yy * self.yy
            + self.zz * self.zz
            + 2.0 * (self.xy * self.xy + self.yz * self.yz + self.xz * self.xz)
    }
    /// Von Mises equivalent `√(3/2 s:s)` (Pa for a stress).
    pub fn von_mises(&self) -> f64 {
        (1.5 * self.deviator().ddot_self()).sqrt()
    }
    /// Component `(a, b)` with indices 0..3.
    pub fn get(&self, a: usize, b: usize) -> f64 {
        match (a.min(b), a.max(b)) {
            (0, 0) => self.xx,
            (1, 1) => self.yy,
            (2, 2) => self.zz,
            (0, 1) => self.xy,
            (1, 2) => self.yz,
            (0, 2) => self.xz,
            _ => 0.0,
        }
    }
    /// Scaled copy.
    pub fn scale(&self, s: f64) -> Self {
        Sym3 {
            xx: self.xx * s,
            yy: self.yy * s,
            zz: self.zz * s,
            xy: self.xy * s,
            yz: self.yz * s,
            xz: self.xz * s,
        }
    }
    /// Sum.
    pub fn add(&self, o: &Self) -> Self {
        Sym3 {
            xx: self.xx + o.xx,
            yy: self.yy + o.yy,
            zz: self.zz + o.zz,
            xy: self.xy + o.xy,
            yz: self.yz + o.yz,
            xz: self.xz + o.xz,
        }
    }
    /// All components finite.
    pub fn is_finite(&self) -> bool {
        [self.xx, self.yy, self.zz, self.xy, self.yz, self.xz]
            .iter()
            .all(|c| c.is_finite())
    }
    /// The six components in the order xx, yy, zz, xy, yz, xz.
    pub fn to_array(&self) -> [f64; 6] {
        [self.xx, self.yy, self.zz, self.xy, self.yz, self.xz]
    }
}

/// The dimension of a scene: [`D2`] or [`D3`]. Sealed: the solver is written for these two.
pub trait Dim: sealed::Sealed + Copy + Clone + Default + Debug + Send + Sync + 'static {
    /// `two` in 2D, `three` in 3D: a compile-time switch between values of a type that depends
    /// on the dimension ([`PerDim`]). The solver uses it to call its entry points compiled once
    /// per dimension, in this crate, instead of a generic copy in every calling crate.
    fn select<F: PerDim>(two: F::Of<D2>, three: F::Of<D3>) -> F::Of<Self>;
    /// Number of spatial dimensions (2 or 3).
    const N: usize;
    /// A spatial vector (m, m/s, N, ... depending on use).
    type Vector: Linear + Index<usize, Output = f64> + IndexMut<usize>;
    /// An angular quantity: a scalar about z in 2D, a 3-vector in 3D (rad, rad/s, N·m).
    type Angular: Linear;
    /// Orientation of an automaton: an angle (rad) in 2D, a unit quaternion in 3D.
    type Rotation: Copy + Debug + Send + Sync + 'static + crate::checkpoint::Codec;

    /// The zero vector.
    fn zero() -> Self::Vector {
        Self::Vector::default()
    }
    /// A vector from up to three components (extra ones are ignored in 2D).
    fn vec(c: [f64; 3]) -> Self::Vector;
    /// The three components (z = 0 in 2D).
    fn to3(v: &Self::Vector) -> [f64; 3];
    /// An angular quantity from a 3-vector (2D keeps the z component).
    fn ang(c: [f64; 3]) -> Self::Angular;
    /// The angular quantity as a 3-vector (2D: `[0, 0, w]`).
    fn ang3(a: &Self::Angular) -> [f64; 3];
    /// `ω × a`: the velocity of a point at `a` on a body spinning at `ω`.
    fn cross_wa(w: &Self::Angular, a: &Self::Vector) -> Self::Vector;
    /// `a × b`: the moment of force `b` at arm `a`.
    fn cross_ab(a: &Self::Vector, b: &Self::Vector) -> Self::Angular;
    /// Component of an angular quantity along a unit vector `n` (the twist about a pair axis;
    /// always 0 in 2D, where no rotation turns about an in-plane axis).
    fn twist_about(a: &Self::Angular, n: &Self::Vector) -> f64;
    /// The rotation carried by a pair in one step: its axis turned from `n0` to `n1` (minimal
    /// rotation) and twisted by `twist` (rad) about `n1`. Identity-cheap in 2D.
    type PairRotation: Copy;
    /// Build the rotation of a pair whose axis turned from `n0` to `n1` and twisted by `twist`.
    fn pair_rotation(n0: &Self::Vector, n1: &Self::Vector, twist: f64) -> Self::PairRotation;
    /// Apply a pair rotation to a vector.
    fn rotate_vector(r: &Self::PairRotation, v: &Self::Vector) -> Self::Vector;
    /// Apply a pair rotation to an angular quantity (identity in 2D).
    fn rotate_angular(r: &Self::PairRotation, a: &Self::Angular) -> Self::Angular;
    /// Apply a pair rotation to a vector perpendicular to the old axis `n0` (a tangential force):
    /// the cheaper form `τ − (τ·n1)/(1 + n0·n1) (n0 + n1)` of the minimal rotation, then the twist.
    fn rotate_tangent(r: &Self::PairRotation, t: &Self::Vector) -> Self::Vector;
    /// Rotate a vector `v` carried by a pair whose axis turned from `n0` to `n1` and twisted by
    /// `twist` (rad) about `n1`.
    fn carry(v: &Self::Vector, n0: &Self::Vector, n1: &Self::Vector, twist: f64) -> Self::Vector {
        Self::rotate_vector(&Self::pair_rotation(n0, n1, twist), v)
    }
    /// Identity orientation.
    fn rot_identity() -> Self::Rotation;
    /// Advance an orientation by the rotation vector `w dt` (rad).
    fn rot_advance(r: &Self::Rotation, w_dt: &Self::Angular) -> Self::Rotation;
    /// Orientation as a rotation vector (axis × angle, rad), for output.
    fn rot_vector(r: &Self::Rotation) -> [f64; 3];
    /// Rotate a vector by the rotation vector `phi` (axis × angle, rad).
    fn rotate(v: &Self::Vector, phi: &Self::Angular) -> Self::Vector;
    /// `Σ w a ⊗ b`, symmetrized, added to a tensor (used by the homogenization).
    fn add_sym_outer(t: &mut Sym3, w: f64, a: &Self::Vector, b: &Self::Vector);
    /// `t · n` for a symmetric tensor and a vector (the traction on a face of normal `n`).
    fn tensor_dot(t: &Sym3, n: &Self::Vector) -> Self::Vector;
    /// Whether this dimension has the lane kernel of the bonded elastic law
    /// ([`crate::lanes`]): 3D.
    const LANES: bool = false;
    /// A batch's separations `d1` (m) and both automata's spins `wi`, `wj` (rad/s), lane `k`
    /// for pair `k`, into the kernel's inputs.
    #[inline(always)]
    fn set_lane_motion(
        _inp: &mut lane::Inputs,
        _d1: &[Self::Vector; lane::W],
        _wi: &[Self::Angular; lane::W],
        _wj: &[Self::Angular; lane::W],
    ) {
    }
}

/// Two dimensions: the xy plane, with a thickness along z (plane strain or plane stress).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct D2;
/// Three dimensions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct D3;

impl Dim for D2 {
    #[inline(always)]
    fn select<F: PerDim>(two: F::Of<D2>, _three: F::Of<D3>) -> F::Of<D2> {
        two
    }
    const N: usize = 2;
    type Vector = Vector2<f64>;
    type Angular = f64;
    type Rotation = f64;

    fn vec(c: [f64; 3]) -> Self::Vector {
        Vector2::new(c[0], c[1])
    }
    fn to3(v: &Self::Vector) -> [f64; 3] {
        [v.x, v.y, 0.0]
    }
    fn ang(c: [f64; 3]) -> f64 {
        c[2]
    }
    fn ang3(a: &f64) -> [f64; 3] {
        [0.0, 0.0, *a]
    }
    #[inline(always)]
    fn cross_wa(w: &f64, a: &Self::Vector) -> Self::Vector {
        Vector2::new(-w * a.y, w * a.x)
    }
    #[inline(always)]
    fn cross_ab(a: &Self::Vector, b: &Self::Vector) -> f64 {
        a.x * b.y - a.y * b.x
    }
    #[inline(always)]
    fn twist_about(_a: &f64, _n: &Self::Vector) -> f64 {
        0.0
    }
    type PairRotation = (f64, f64);
    #[inline(always)]
    fn pair_rotation(n0: &Self::Vector, n1: &Self::Vector, _twist: f64) -> (f64, f64) {
        // Minimal rotation n0 -> n1 in the plane: cosine n0·n1, sine n0 × n1.
        (n0.x * n1.x + n0.y * n1.y, n0.x * n1.y - n0.y * n1.x)
    }
    #[inline(always)]
    fn rotate_vector(r: &(f64, f64), v: &Self::Vector) -> Self::Vector {
        let (c, s) = *r;
        Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
    }
    #[inline(always)]
    fn rotate_angular(_r: &(f64, f64), a: &f64) -> f64 {
        *a
    }
    #[inline(always)]
    fn rotate_tangent(r: &(f64, f64), t: &Self::Vector) -> Self::Vector {
        Self::rotate_vector(r, t)
    }
    fn rot_identity() -> f64 {
        0.0
    }
    fn rot_advance(r: &f64, w_dt: &f64) -> f64 {
        r + w_dt
    }
    fn rot_vector(r: &f64) -> [f64; 3] {
        [0.0, 0.0, *r]
    }
    fn rotate(v: &Self::Vector, phi: &f64) -> Self::Vector {
        let (s, c) = phi.sin_cos();
        Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
    }
    #[inline(always)]
    fn add_sym_outer(t: &mut Sym3, w: f64, a: &Self::Vector, b: &Self::Vector) {
        t.xx += w * a.x * b.x;
        t.yy += w * a.y * b.y;
        t.xy += 0.5 * w * (a.x * b.y + a.y * b.x);
    }
    fn tensor_dot(t: &Sym3, n: &Self::Vector) -> Self::Vector {
        Vector2::new(t.xx * n.x + t.xy * n.y, t.xy * n.x + t.yy * n.y)
    }
}

/// The 3D pair rotation: minimal rotation `n0 → n1` (axis `a = n0 × n1`, cosine `c`,
/// `k = 1/(1 + c)`) followed by a twist of sine `st`, cosine `ct` about `n1`.
#[derive(Clone, Copy, Debug)]
pub struct PairRotation3 {
    a: Vector3<f64>,
    c: f64,
    k: f64,
    n1: Vector3<f64>,
    s: Vector3<f64>,
    st: f64,
    ct: f64,
}

/// For the cosine `c = n0·n1` of the angle a pair axis turned in one step: `(1/(1 + c),
/// 1/√(2 + 2c))`, the factors of the minimal rotation and of the mid-step normal
/// `n_h = (n0 + n1)/|n0 + n1|`. By series in `u = (1 − c)/2` for the tiny angles of a step
/// (error below 1e-17 for u < 1e-4), exactly otherwise.
#[inline(always)]
pub fn half_angle(c: f64) -> (f64, f64) {
    let u = 0.5 * (1.0 - c);
    if u < HALF_ANGLE_SERIES {
        (
            0.5 * (1.0 + u * (1.0 + u * (1.0 + u))),
            0.5 * (1.0 + u * (H1 + u * (H2 + u * H3))),
        )
    } else {
        (1.0 / (1.0 + c), 1.0 / (2.0 + 2.0 * c).sqrt())
    }
}

/// The coefficients of [`half_angle`]'s series of `1/√(2 + 2c) = ½(1 + H1 u + H2 u² + H3 u³ + …)`
/// (`1/(1 + c) = ½(1 + u + u² + u³ + …)` has ones), used, operation for operation, by the lane
/// kernel too.
pub(crate) const H1: f64 = 0.5;
/// The range of [`half_angle`]'s series: `u = (1 − c)/2` below it.
pub(crate) const HALF_ANGLE_SERIES: f64 = 1e-4;
/// The range of [`small_sin_cos`]'s series: `|θ|` below it (rad).
pub(crate) const SIN_COS_SERIES: f64 = 1e-2;
pub(crate) const H2: f64 = 0.375;
pub(crate) const H3: f64 = 0.3125;

/// Nested factors of the small-angle series of [`small_sin_cos`] (also used, operation for
/// operation, by the lane kernel `crate::exec::lanes::bonded_3d`): sine `θ(1 − θ²S3(1 − θ²S5(1 − θ²S7)))`,
/// cosine `1 − ½θ²(1 − θ²C4(1 − θ²C6))`.
pub(crate) const S3: f64 = 1.0 / 6.0;
pub(crate) const S5: f64 = 1.0 / 20.0;
pub(crate) const S7: f64 = 1.0 / 42.0;
pub(crate) const C4: f64 = 1.0 / 12.0;
pub(crate) const C6: f64 = 1.0 / 30.0;

/// `(sin θ, cos θ)`, by Taylor series for the small angles of one step (error < 1e-16 for
/// |θ| < 1e-2), by the library function otherwise.
#[inline(always)]
fn small_sin_cos(t: f64) -> (f64, f64) {
    if t.abs() < SIN_COS_SERIES {
        let t2 = t * t;
        (
            t * (1.0 - t2 * S3 * (1.0 - t2 * S5 * (1.0 - t2 * S7))),
            1.0 - 0.5 * t2 * (1.0 - t2 * C4 * (1.0 - t2 * C6)),
        )
    } else {
        t.sin_cos()
    }
}

#[inline(always)]
fn rodrigues(v: &Vector3<f64>, axis: &Vector3<f64>, angle: f64) -> Vector3<f64> {
    let (s, c) = angle.sin_cos();
    v * c + axis.cross(v) * s + axis * (axis.dot(v) * (1.0 - c))
}

impl Dim for D3 {
    #[inline(always)]
    fn select<F: PerDim>(_two: F::Of<D2>, three: F::Of<D3>) -> F::Of<D3> {
        three
    }
    const N: usize = 3;
    type Vector = Vector3<f64>;
    type Angular = Vector3<f64>;
    type Rotation = nalgebra::UnitQuaternion<f64>;

    fn vec(c: [f64; 3]) -> Self::Vector {
        Vector3::new(c[0], c[1], c[2])
    }
    fn to3(v: &Self::Vector) -> [f64; 3] {
        [v.x, v.y, v.z]
    }
    fn ang(c: [f64; 3]) -> Self::Angular {
        Vector3::new(c[0], c[1], c[2])
    }
    fn ang3(a: &Self::Angular) -> [f64; 3] {
        [a.x, a.y, a.z]
    }
    #[inline(always)]
    fn cross_wa(w: &Self::Angular, a: &Self::Vector) -> Self::Vector {
        w.cross(a)
    }
    #[inline(always)]
    fn cross_ab(a: &Self::Vector, b: &Self::Vector) -> Self::Angular {
        a.cross(b)
    }
    #[inline(always)]
    fn twist_about(a: &Self::Angular, n: &Self::Vector) -> f64 {
        a.dot(n)
    }
    type PairRotation = PairRotation3;
    #[inline(always)]
    fn pair_rotation(n0: &Self::Vector, n1: &Self::Vector, twist: f64) -> PairRotation3 {
        let (st, ct) = small_sin_cos(twist);
        let c = n0.dot(n1);
        PairRotation3 {
            a: n0.cross(n1),
            c,
            k: half_angle(c).0,
            n1: *n1,
            s: n0 + n1,
            st,
            ct,
        }
    }
    #[inline(always)]
    fn rotate_vector(r: &PairRotation3, v: &Self::Vector) -> Self::Vector {
        // Minimal rotation taking n0 to n1 (about a = n0 × n1), valid for any vector:
        // R v = c v + a × v + a (a·v)/(1 + c); then the twist about n1 (Rodrigues).
        let w = v * r.c + r.a.cross(v) + r.a * (r.a.dot(v) * r.k);
        if r.st == 0.0 {
            w
        } else {
            w * r.ct + r.n1.cross(&w) * r.st + r.n1 * (r.n1.dot(&w) * (1.0 - r.ct))
        }
    }
    #[inline(always)]
    fn rotate_angular(r: &PairRotation3, a: &Self::Angular) -> Self::Angular {
        Self::rotate_vector(r, a)
    }
    #[inline(always)]
    fn rotate_tangent(r: &PairRotation3, t: &Self::Vector) -> Self::Vector {
        // Minimal rotation of a vector ⟂ n0, then the twist of a vector ⟂ n1.
        let w = t - r.s * (t.dot(&r.n1) * r.k);
        if r.st == 0.0 {
            w
        } else {
            w * r.ct + r.n1.cross(&w) * r.st
        }
    }
    fn rot_identity() -> Self::Rotation {
        nalgebra::UnitQuaternion::identity()
    }
    #[inline]
    fn rot_advance(r: &Self::Rotation, w_dt: &Self::Angular) -> Self::Rotation {
        let t2 = w_dt.norm_squared();
        if t2 < 1e-4 {
            // The rotation of angle θ = |w dt| < 1e-2 of one step by Taylor series (error
            // < 1e-20): cos(θ/2) and sin(θ/2)/θ without the library's sin/cos.
            let c = 1.0 - t2 / 8.0 * (1.0 - t2 / 48.0 * (1.0 - t2 / 120.0));
            let s = 0.5 * (1.0 - t2 / 24.0 * (1.0 - t2 / 80.0 * (1.0 - t2 / 168.0)));
            let q = nalgebra::Quaternion::new(c, s * w_dt.x, s * w_dt.y, s * w_dt.z);
            nalgebra::UnitQuaternion::new_unchecked(q) * r
        } else {
            nalgebra::UnitQuaternion::from_scaled_axis(*w_dt) * r
        }
    }
    fn rot_vector(r: &Self::Rotation) -> [f64; 3] {
        let v = r.scaled_axis();
        [v.x, v.y, v.z]
    }
    fn rotate(v: &Self::Vector, phi: &Self::Angular) -> Self::Vector {
        let a = phi.norm();
        if a == 0.0 {
            *v
        } else {
            rodrigues(v, &(phi / a), a)
        }
    }
    #[inline(always)]
    fn add_sym_outer(t: &mut Sym3, w: f64, a: &Self::Vector, b: &Self::Vector) {
        t.xx += w * a.x * b.x;
        t.yy += w * a.y * b.y;
        t.zz += w * a.z * b.z;
        t.xy += 0.5 * w * (a.x * b.y + a.y * b.x);
        t.yz += 0.5 * w * (a.y * b.z + a.z * b.y);
        t.xz += 0.5 * w * (a.x * b.z + a.z * b.x);
    }
    fn tensor_dot(t: &Sym3, n: &Self::Vector) -> Self::Vector {
        Vector3::new(
            t.xx * n.x + t.xy * n.y + t.xz * n.z,
            t.xy * n.x + t.yy * n.y + t.yz * n.z,
            t.xz * n.x + t.yz * n.y + t.zz * n.z,
        )
    }
    const LANES: bool = true;
    #[inline(always)]
    fn set_lane_motion(
        inp: &mut lane::Inputs,
        d1: &[Self::Vector; lane::W],
        wi: &[Self::Angular; lane::W],
        wj: &[Self::Angular; lane::W],
    ) {
        inp.d1 = lane::V::gather(d1);
        inp.wi = lane::V::gather(wi);
        inp.wj = lane::V::gather(wj);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn carry_maps_n0_to_n1_and_keeps_tangency() {
        let n0 = Vector3::new(1.0, 0.2, -0.1).normalize();
        let n1 = Vector3::new(0.9, 0.35, 0.05).normalize();
        let mut t = Vector3::new(0.3, -0.5, 1.0);
        t -= n0 * t.dot(&n0);
        let c = D3::carry(&t, &n0, &n1, 0.3);
        assert!(c.dot(&n1).abs() < 1e-14);
        assert!((c.norm() - t.norm()).abs() < 1e-14);
        assert!((D3::carry(&n0, &n0, &n1, 0.0) - n1).norm() < 1e-14);
        let m0 = Vector2::new(1.0, 0.0);
        let m1 = Vector2::new(0.6, 0.8);
        assert!((D2::carry(&m0, &m0, &m1, 0.0) - m1).norm() < 1e-15);
    }

    #[test]
    fn small_step_rotation_matches_the_library() {
        let r0 = nalgebra::UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -1.2, 0.7));
        for &a in &[0.0, 1e-9, 1e-5, 3e-3, 9.9e-3, 1.2e-2, 0.5] {
            let w = Vector3::new(0.6, -0.48, 0.64) * a;
            let ours = D3::rot_advance(&r0, &w);
            let lib = nalgebra::UnitQuaternion::from_scaled_axis(w) * r0;
            let d = (ours.coords - lib.coords).norm();
            assert!(d < 4e-16, "angle {a}: {d:e}");
            assert!((ours.coords.norm() - 1.0).abs() < 4e-16);
        }
    }

    #[test]
    fn von_mises_of_uniaxial_stress_is_the_stress() {
        let s = Sym3 {
            xx: 5.0,
            ..Default::default()
        };
        assert!((s.von_mises() - 5.0).abs() < 1e-14);
    }
}
