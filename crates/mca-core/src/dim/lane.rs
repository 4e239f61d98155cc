//! The lane types of the vector kernels: one `f64` per pair per quantity for a batch of [`W`]
//! pairs, IEEE operations lane by lane — no fused multiply-add, correctly rounded division and
//! square root — so every instruction set gives the same bits. The kernels themselves are in
//! `crate::exec::lanes`, which compiles its kernel for AVX-512, AVX2 and baseline x86-64 and picks
//! one at run time (`crate::exec::Isa`).
//!
//! Two implementations of the same operations, chosen when the crate is compiled: where the
//! build's own target has AVX2 (`-C target-cpu=native` on such a CPU, as in this workspace), the
//! lanes are `wide::f64x8` registers (the fastest code measured); elsewhere (a crate built without
//! CPU flags) they are plain arrays, whose element-wise loops the compiler vectorizes for the
//! instruction set of the kernel copy it inlines into — `wide` would pick its 128-bit SSE2 code in
//! every copy, its choice being made per crate at compile time.

use nalgebra::Vector3;
use std::ops::{Add, Mul, Neg, Sub};

/// Pairs per batch.
pub const W: usize = 8;

/// One quantity of the [`W`] pairs of a batch.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
pub struct L(pub [f64; W]);

/// The lane operations on `wide` registers (builds whose target has AVX2).
#[cfg(target_feature = "avx2")]
mod ops {
    use super::L;
    use wide::f64x8;
    #[inline(always)]
    fn v(a: L) -> f64x8 {
        f64x8::new(a.0)
    }
    #[inline(always)]
    fn of(x: f64x8) -> L {
        L(x.to_array())
    }
    #[inline(always)]
    pub fn add(a: L, b: L) -> L {
        of(v(a) + v(b))
    }
    #[inline(always)]
    pub fn sub(a: L, b: L) -> L {
        of(v(a) - v(b))
    }
    #[inline(always)]
    pub fn mul(a: L, b: L) -> L {
        of(v(a) * v(b))
    }
    #[inline(always)]
    pub fn div(a: L, b: L) -> L {
        of(v(a) / v(b))
    }
    #[inline(always)]
    pub fn neg(a: L) -> L {
        of(-v(a))
    }
    #[inline(always)]
    pub fn sqrt(a: L) -> L {
        of(v(a).sqrt())
    }
    #[inline(always)]
    pub fn all_below(a: L, b: f64) -> bool {
        v(a).simd_lt(f64x8::splat(b)).all()
    }
    #[inline(always)]
    pub fn all_abs_below(a: L, b: f64) -> bool {
        v(a).abs().simd_lt(f64x8::splat(b)).all()
    }
    /// Lane by lane `x` where `c` is zero (either sign), `y` elsewhere.
    #[inline(always)]
    pub fn select_zero(c: L, x: L, y: L) -> L {
        of(v(c).simd_eq(f64x8::ZERO).select(v(x), v(y)))
    }
}

/// The lane operations on arrays (builds whose target lacks AVX2: vectorized per kernel copy).
#[cfg(not(target_feature = "avx2"))]
mod ops {
    use super::{L, W};
    #[inline(always)]
    fn zip(a: L, b: L, f: impl Fn(f64, f64) -> f64) -> L {
        L(std::array::from_fn(|k| f(a.0[k], b.0[k])))
    }
    #[inline(always)]
    pub fn add(a: L, b: L) -> L {
        zip(a, b, |a, b| a + b)
    }
    #[inline(always)]
    pub fn sub(a: L, b: L) -> L {
        zip(a, b, |a, b| a - b)
    }
    #[inline(always)]
    pub fn mul(a: L, b: L) -> L {
        zip(a, b, |a, b| a * b)
    }
    #[inline(always)]
    pub fn div(a: L, b: L) -> L {
        zip(a, b, |a, b| a / b)
    }
    #[inline(always)]
    pub fn neg(a: L) -> L {
        L(a.0.map(|a| -a))
    }
    #[inline(always)]
    pub fn sqrt(a: L) -> L {
        L(a.0.map(f64::sqrt))
    }
    #[inline(always)]
    pub fn all_below(a: L, b: f64) -> bool {
        a.0.iter().fold(true, |all, &x| all & (x < b))
    }
    #[inline(always)]
    pub fn all_abs_below(a: L, b: f64) -> bool {
        a.0.iter().fold(true, |all, &x| all & (x.abs() < b))
    }
    /// Lane by lane `x` where `c` is zero (either sign), `y` elsewhere.
    #[inline(always)]
    pub fn select_zero(c: L, x: L, y: L) -> L {
        L(std::array::from_fn(|k| {
            if c.0[k] == 0.0 {
                x.0[k]
            } else {
                y.0[k]
            }
        }))
    }
    const _: () = assert!(W == 8);
}

impl L {
    #[inline(always)]
    pub(crate) fn splat(v: f64) -> L {
        L([v; W])
    }
    #[inline(always)]
    pub(crate) fn sqrt(self) -> L {
        ops::sqrt(self)
    }
    #[inline(always)]
    pub(crate) fn div(self, o: L) -> L {
        ops::div(self, o)
    }
    /// Whether every lane is below `b` (false for a NaN lane, as `<` is).
    #[inline(always)]
    pub(crate) fn all_below(self, b: f64) -> bool {
        ops::all_below(self, b)
    }
    /// Whether every lane's magnitude is below `b` (false for a NaN lane).
    #[inline(always)]
    pub(crate) fn all_abs_below(self, b: f64) -> bool {
        ops::all_abs_below(self, b)
    }
    /// Lane by lane: `a` where `self` is zero (either sign), `b` elsewhere.
    #[inline(always)]
    pub(crate) fn select_zero(self, a: V, b: V) -> V {
        V {
            x: ops::select_zero(self, a.x, b.x),
            y: ops::select_zero(self, a.y, b.y),
            z: ops::select_zero(self, a.z, b.z),
        }
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident) => {
        impl $tr for L {
            type Output = L;
            #[inline(always)]
            fn $f(self, o: L) -> L {
                ops::$f(self, o)
            }
        }
        impl $tr<f64> for L {
            type Output = L;
            #[inline(always)]
            fn $f(self, o: f64) -> L {
                ops::$f(self, L::splat(o))
            }
        }
        impl $tr<L> for f64 {
            type Output = L;
            #[inline(always)]
            fn $f(self, o: L) -> L {
                ops::$f(L::splat(self), o)
            }
        }
    };
}
lane_op!(Add, add);
lane_op!(Sub, sub);
lane_op!(Mul, mul);

impl Neg for L {
    type Output = L;
    #[inline(always)]
    fn neg(self) -> L {
        ops::neg(self)
    }
}

/// A 3-vector of the [`W`] pairs of a batch.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V {
    /// x components.
    pub x: L,
    /// y components.
    pub y: L,
    /// z components.
    pub z: L,
}

impl V {
    #[inline(always)]
    pub(crate) fn dot(self, o: V) -> L {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// nalgebra's cross product, operation for operation.
    #[inline(always)]
    pub(crate) fn cross(self, b: V) -> V {
        V {
            x: self.y * b.z - self.z * b.y,
            y: self.z * b.x - self.x * b.z,
            z: self.x * b.y - self.y * b.x,
        }
    }
    #[inline(always)]
    pub(crate) fn set(&mut self, k: usize, v: &Vector3<f64>) {
        self.x.0[k] = v.x;
        self.y.0[k] = v.y;
        self.z.0[k] = v.z;
    }
    /// The lanes of `W` vectors, lane `k` from `v[k]` (built in registers and stored whole:
    /// lanes written one by one into memory and then loaded as a vector wait for the stores).
    #[inline(always)]
    pub fn gather(v: &[Vector3<f64>; W]) -> V {
        V {
            x: L(std::array::from_fn(|k| v[k].x)),
            y: L(std::array::from_fn(|k| v[k].y)),
            z: L(std::array::from_fn(|k| v[k].z)),
        }
    }
    /// Lane `k`.
    #[inline(always)]
    pub fn get(&self, k: usize) -> Vector3<f64> {
        Vector3::new(self.x.0[k], self.y.0[k], self.z.0[k])
    }
}

impl Add for V {
    type Output = V;
    #[inline(always)]
    fn add(self, o: V) -> V {
        V {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}
impl Sub for V {
    type Output = V;
    #[inline(always)]
    fn sub(self, o: V) -> V {
        V {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}
impl Mul<L> for V {
    type Output = V;
    #[inline(always)]
    fn mul(self, s: L) -> V {
        V {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
}
impl Mul<f64> for V {
    type Output = V;
    #[inline(always)]
    fn mul(self, s: f64) -> V {
        V {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
}

/// What the law reads of a batch's automata, lane `k` for pair `k`: the new separation
/// `d1 = x_j − x_i` (m) and its length `r1` (m), both sides' shear modulus `g` (Pa), many-body
/// coefficient `d` (dimensionless), predicted mean-stress increment `dsm` (Pa), P-wave modulus
/// `pm` (Pa) and spin `w` (rad/s), and the pair's reduced mass `mr` (kg, read only with damping).
#[derive(Clone, Copy, Debug, Default)]
pub struct Inputs {
    /// `d1` (m).
    pub d1: V,
    /// |d1| (m).
    pub r1: L,
    /// Spin of i (rad/s).
    pub wi: V,
    /// Spin of j (rad/s).
    pub wj: V,
    /// G of i (Pa).
    pub gi: L,
    /// G of j (Pa).
    pub gj: L,
    /// Many-body coefficient D of i (dimensionless).
    pub di: L,
    /// Many-body coefficient D of j (dimensionless).
    pub dj: L,
    /// Δσ_m of i (Pa).
    pub dsmi: L,
    /// Δσ_m of j (Pa).
    pub dsmj: L,
    /// K + 4G/3 of i (Pa).
    pub pmi: L,
    /// K + 4G/3 of j (Pa).
    pub pmj: L,
    /// Reduced mass m_i m_j/(m_i + m_j) (kg).
    pub mr: L,
}

impl Inputs {
    /// Lane `k`'s separation, its length and the spins of its two automata.
    #[inline(always)]
    pub fn set_motion(
        &mut self,
        k: usize,
        d1: &Vector3<f64>,
        r1: f64,
        wi: &Vector3<f64>,
        wj: &Vector3<f64>,
    ) {
        self.d1.set(k, d1);
        self.r1.0[k] = r1;
        self.wi.set(k, wi);
        self.wj.set(k, wj);
    }
}

/// What the law gives of a batch beyond the pairs' new state: the viscous damping force (N) along
/// `n`, the stored and the damped energy of the step (J), lane `k` for pair `k`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Outputs {
    /// Damping force on i along n (N).
    pub fd: L,
    /// Elastic energy stored in the step (J).
    pub stored: L,
    /// Energy dissipated by the pair damping (J).
    pub damped: L,
    /// Force on i from j (N; j feels the opposite), `n (σ̄ S + fd) + τ̄ S`, with `forces`.
    pub force: V,
    /// Torque on i (N·m), `q_ij n × τ̄ S + M`, with `forces`.
    pub torque_i: V,
    /// Torque on j (N·m), `q_ji n × τ̄ S − M`, with `forces`.
    pub torque_j: V,
    /// Change of distance Δr in the step (m).
    pub dr: L,
    /// Tangential displacement Δu_t in the step (m).
    pub du_t: V,
    /// With `motion`: the equivalent strain increment `√(Δr² + |Δu_t|²/3)/r₀`, as `law_step`
    /// records it.
    pub deq: L,
    /// With `motion`: the heat dissipated in the step (J; the damping's — a bond slips nothing).
    pub heat: L,
}

/// What the geometry of a batch of [`W`] pairs reads: the new separation `d = x_j − x_i` (m; in
/// 2D with z = 0), the distance at the start of the step `r0` (m), the arm `q_ij` (m) and the
/// contact area (m²).
#[derive(Clone, Copy, Debug, Default)]
pub struct GeometryInputs {
    /// `x_j − x_i` (m).
    pub d: V,
    /// Distance at the start of the step (m).
    pub r0: L,
    /// Distance from the centre of i to the contact point (m).
    pub q: L,
    /// Contact area S (m²).
    pub area: L,
}
