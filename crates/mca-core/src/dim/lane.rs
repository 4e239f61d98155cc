//! The lane types of the vector kernels: one `f64` per pair per quantity for a batch of [`W`]
//! pairs, on `wide::f64x8` (one 512-bit register where the CPU has AVX-512), IEEE operations
//! lane by lane. The kernels themselves are in `crate::lanes`.

use nalgebra::Vector3;
use std::ops::{Add, Mul, Neg, Sub};
use wide::f64x8;

/// Pairs per batch.
pub const W: usize = 8;

/// One quantity of the [`W`] pairs of a batch.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
pub struct L(pub [f64; W]);

impl L {
    /// The lanes as a vector register (`wide::f64x8`: one 512-bit register where the CPU has
    /// AVX-512, two of 256 or four of 128 bits elsewhere; IEEE operations lane by lane in every
    /// case, so the result is the same bits).
    #[inline(always)]
    pub(crate) fn v(self) -> f64x8 {
        f64x8::new(self.0)
    }
    #[inline(always)]
    pub(crate) fn of(x: f64x8) -> L {
        L(x.to_array())
    }
    #[inline(always)]
    pub(crate) fn splat(v: f64) -> L {
        L([v; W])
    }
    #[inline(always)]
    pub(crate) fn sqrt(self) -> L {
        L::of(self.v().sqrt())
    }
    #[inline(always)]
    pub(crate) fn div(self, o: L) -> L {
        L::of(self.v() / o.v())
    }
    /// Whether every lane is below `b` (false for a NaN lane, as `<` is).
    #[inline(always)]
    pub(crate) fn all_below(self, b: f64) -> bool {
        self.v().simd_lt(f64x8::splat(b)).all()
    }
    /// Whether every lane's magnitude is below `b` (false for a NaN lane).
    #[inline(always)]
    pub(crate) fn all_abs_below(self, b: f64) -> bool {
        self.v().abs().simd_lt(f64x8::splat(b)).all()
    }
    /// Lane by lane: `a` where `self` is zero (either sign), `b` elsewhere.
    #[inline(always)]
    pub(crate) fn select_zero(self, a: V, b: V) -> V {
        let zero = self.v().simd_eq(f64x8::ZERO);
        let pick = |a: L, b: L| L::of(zero.select(a.v(), b.v()));
        V {
            x: pick(a.x, b.x),
            y: pick(a.y, b.y),
            z: pick(a.z, b.z),
        }
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for L {
            type Output = L;
            #[inline(always)]
            fn $f(self, o: L) -> L {
                L::of(self.v() $op o.v())
            }
        }
        impl $tr<f64> for L {
            type Output = L;
            #[inline(always)]
            fn $f(self, o: f64) -> L {
                L::of(self.v() $op f64x8::splat(o))
            }
        }
        impl $tr<L> for f64 {
            type Output = L;
            #[inline(always)]
            fn $f(self, o: L) -> L {
                L::of(f64x8::splat(self) $op o.v())
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);

impl Neg for L {
    type Output = L;
    #[inline(always)]
    fn neg(self) -> L {
        L::of(-self.v())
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
