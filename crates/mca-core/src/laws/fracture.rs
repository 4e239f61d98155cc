//! Bond breaking by the Drucker–Prager criterion (docs/theory.md §7): the strengths and the
//! breaking laws of a material, the criterion on the contact stress of a bond, and the mode of a
//! break.
//!
//! Smolin et al., *Defence Technology* 14 (2018) 643–656 (the D16 strengths of the welding
//! papers). The per-bond application — the contact stress from the two automata's stresses, the
//! fall of the bonded fraction φ, the events and the energy taken back — is
//! `Simulation`'s breaking pass (`simulation/breaking.rs`).

use crate::dim::Sym3;
use crate::error::{positive, Result};

/// How the bonded fraction φ of a bond falls once the Drucker–Prager criterion is met.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BreakLaw {
    /// φ drops to 0 at once.
    Instantaneous,
    /// Stable crack growth: φ falls by `rate` per unit equivalent strain of the pair while the
    /// criterion holds.
    Stable {
        /// dφ/dε_eq (dimensionless, > 0).
        rate: f64,
    },
    /// Unstable growth: once triggered, a crack crosses the contact at `crack_speed` (m/s), so φ
    /// falls at `crack_speed/ℓ` (ℓ the contact size) whatever the load.
    Unstable {
        /// Crack speed V_crack (m/s).
        crack_speed: f64,
    },
}

/// Drucker–Prager fracture of bonds: tensile strength σ_t and compressive strength σ_c (Pa).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fracture {
    /// Tensile strength σ_t (Pa).
    pub tensile: f64,
    /// Compressive strength σ_c (Pa).
    pub compressive: f64,
    /// Breaking law.
    pub law: BreakLaw,
}

impl Fracture {
    /// Validated strengths and law.
    pub fn new(tensile: f64, compressive: f64, law: BreakLaw) -> Result<Self> {
        positive("tensile strength σ_t (Pa)", tensile)?;
        positive("compressive strength σ_c (Pa)", compressive)?;
        match law {
            BreakLaw::Stable { rate } => {
                positive("breaking rate dφ/dε", rate)?;
            }
            BreakLaw::Unstable { crack_speed } => {
                positive("crack speed V_crack (m/s)", crack_speed)?;
            }
            BreakLaw::Instantaneous => {}
        }
        Ok(Fracture {
            tensile,
            compressive,
            law,
        })
    }
    /// D16 of the FSW papers: σ_t = 800 MPa, σ_c = 700 MPa, instantaneous breaking.
    pub fn d16() -> Self {
        Fracture {
            tensile: 800e6,
            compressive: 700e6,
            law: BreakLaw::Instantaneous,
        }
    }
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

/// The mode of a break by the stress triaxiality `η = σ_m/σ_int` of the contact stress `c` (Pa):
/// uniaxial tension has η = 1/3, pure shear 0, uniaxial compression −1/3; split halfway.
#[inline]
pub fn break_mode(c: &Sym3) -> BreakMode {
    let eta = c.mean() / c.von_mises().max(1e-300);
    if eta > 1.0 / 6.0 {
        BreakMode::Tension
    } else if eta < -1.0 / 6.0 {
        BreakMode::Compression
    } else {
        BreakMode::Shear
    }
}

/// Whether the contact stress `c` (Pa) reaches the Drucker–Prager criterion
/// `σ_eq = ½(a+1) σ_int + (3/2)(a−1) σ_m ≥ σ_c`, with `k = [½(a+1), (3/2)(a−1)]` and σ_c (Pa).
///
/// `σ_int = √J`, `J = (3/2) s:s`. Most bonds are far below the criterion: when `½(a+1)√J` stays
/// below `σ_c − (3/2)(a−1)σ_m` by a relative margin (1e-8) far above the rounding of either side
/// (squared, without the square root), the root could not reach it — so the decision is bitwise
/// that of `k₀ σ_int + k₁ σ_m ≥ σ_c` evaluated in full, which is what is computed otherwise.
#[inline(always)]
pub fn drucker_prager_reached(c: &Sym3, k: [f64; 2], sigma_c: f64) -> bool {
    let y = k[1] * c.mean();
    let jv = 1.5 * c.deviator().ddot_self();
    let room = sigma_c - y;
    let below = room > 1e-6 * y.abs() && k[0] * k[0] * jv < room * room * (1.0 - 1e-8);
    !below && k[0] * jv.sqrt() + y >= sigma_c
}

crate::codec_enum!([] BreakLaw { 0 => Instantaneous, 1 => Stable { rate }, 2 => Unstable { crack_speed } });
crate::codec_struct!([] Fracture { tensile, compressive, law });
crate::codec_enum!([] BreakMode { 0 => Tension, 1 => Shear, 2 => Compression });

#[cfg(test)]
mod tests {
    use super::*;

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
