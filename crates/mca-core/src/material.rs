//! Materials: isotropic elastic constants and density, validated.

use crate::error::{positive, McaError, Result};
pub use crate::laws::fracture::{BreakLaw, Fracture};

/// An isotropic elastic material.
///
/// Built from Young's modulus and Poisson's ratio ([`Material::from_e_nu`]) or from the bulk and
/// shear moduli ([`Material::from_k_g`]); both validate their input.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Name, used in messages and output.
    pub name: String,
    /// Bulk modulus K (Pa).
    pub bulk: f64,
    /// Shear modulus G (Pa).
    pub shear: f64,
    /// Density ρ (kg/m³).
    pub density: f64,
    /// Plastic behaviour (`None`: elastic).
    pub plasticity: Option<crate::laws::plasticity::Plasticity>,
    /// Bond breaking (`None`: bonds never break).
    pub fracture: Option<Fracture>,
    /// Bond formation (micro-welding): the bond energy `W_b` (J/m³) an unbonded pair compressed at
    /// yield must accumulate in plastic work to weld (`None`: no re-bonding). D16: 50 MJ/m³.
    pub bond_energy: Option<f64>,
}

impl Material {
    /// From Young's modulus `e` (Pa), Poisson's ratio `nu` (−1 < ν < 0.5) and density (kg/m³).
    pub fn from_e_nu(name: &str, e: f64, nu: f64, density: f64) -> Result<Self> {
        positive("Young's modulus E (Pa)", e)?;
        if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
            return Err(McaError::OutOfRange {
                name: "Poisson's ratio ν",
                value: nu,
                allowed: "−1 < ν < 0.5",
            });
        }
        positive("density ρ (kg/m³)", density)?;
        Ok(Material {
            name: name.to_string(),
            bulk: e / (3.0 * (1.0 - 2.0 * nu)),
            shear: e / (2.0 * (1.0 + nu)),
            density,
            plasticity: None,
            fracture: None,
            bond_energy: None,
        })
    }

    /// From bulk modulus `k` (Pa), shear modulus `g` (Pa) and density (kg/m³).
    pub fn from_k_g(name: &str, k: f64, g: f64, density: f64) -> Result<Self> {
        positive("bulk modulus K (Pa)", k)?;
        positive("shear modulus G (Pa)", g)?;
        positive("density ρ (kg/m³)", density)?;
        Ok(Material {
            name: name.to_string(),
            bulk: k,
            shear: g,
            density,
            plasticity: None,
            fracture: None,
            bond_energy: None,
        })
    }

    /// Duralumin D16 of the friction-stir-welding papers: G = 27.27 GPa, K = 66.67 GPa,
    /// ρ = 2780 kg/m³ (handbook value for AA2024, not published with the FSW study).
    pub fn duralumin_d16() -> Self {
        Material {
            name: "D16".into(),
            bulk: 66.67e9,
            shear: 27.27e9,
            density: 2780.0,
            plasticity: None,
            fracture: None,
            bond_energy: None,
        }
    }

    /// Duralumin D16 with its plastic response function (docs/theory.md §6): yield 274 MPa, linear
    /// hardening to σ_t = 800 MPa at total uniaxial strain 0.15, i.e. `H = 526 MPa / ε_p(σ_t)`
    /// with `ε_p(σ_t) = 0.15 − σ_t/E ≈ 0.1389`, `H ≈ 3.79 GPa`.
    pub fn duralumin_d16_plastic() -> Self {
        let mut m = Self::duralumin_d16();
        let ep_t = 0.15 - 800e6 / m.young();
        m.plasticity = Some(crate::laws::plasticity::Plasticity {
            hardening: crate::laws::plasticity::Hardening::Bilinear {
                yield_stress: 274e6,
                modulus: (800e6 - 274e6) / ep_t,
            },
            temperature_factor: None,
            thermal_curves: None,
        });
        m
    }

    /// This material with bond formation at plastic work `w_b` (J/m³).
    pub fn with_bond_energy(mut self, w_b: f64) -> Self {
        self.bond_energy = Some(w_b);
        self
    }

    /// This material with bond breaking.
    pub fn with_fracture(mut self, f: Fracture) -> Self {
        self.fracture = Some(f);
        self
    }

    /// This material with plasticity.
    pub fn with_plasticity(mut self, p: crate::laws::plasticity::Plasticity) -> Self {
        self.plasticity = Some(p);
        self
    }

    /// Young's modulus E = 9KG/(3K + G) (Pa).
    pub fn young(&self) -> f64 {
        9.0 * self.bulk * self.shear / (3.0 * self.bulk + self.shear)
    }
    /// Poisson's ratio ν = (3K − 2G)/(2(3K + G)) (dimensionless).
    pub fn poisson(&self) -> f64 {
        (3.0 * self.bulk - 2.0 * self.shear) / (2.0 * (3.0 * self.bulk + self.shear))
    }
    /// Lamé's first parameter λ = K − 2G/3 (Pa).
    pub fn lame(&self) -> f64 {
        self.bulk - 2.0 * self.shear / 3.0
    }
    /// P-wave modulus K + 4G/3 (Pa).
    pub fn p_modulus(&self) -> f64 {
        self.bulk + 4.0 * self.shear / 3.0
    }
    /// Longitudinal wave speed `c_p = √((K + 4G/3)/ρ)` (m/s).
    pub fn c_p(&self) -> f64 {
        (self.p_modulus() / self.density).sqrt()
    }
    /// Shear wave speed `c_s = √(G/ρ)` (m/s).
    pub fn c_s(&self) -> f64 {
        (self.shear / self.density).sqrt()
    }
}

/// How a 2D scene treats the out-of-plane direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlaneMode {
    /// ε_zz = 0; σ_zz is tracked as part of the state (the default).
    Strain,
    /// σ_zz = 0.
    Stress,
}

/// The coefficients of the many-body law derived from a material for one dimension/plane mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawCoefficients {
    /// Shear modulus G (Pa).
    pub g: f64,
    /// Modulus of the mean-stress predictor, `Δσ_m = k_m Δθ` (Pa): K in 3D and plane strain,
    /// `λ* + G` in plane stress.
    pub k_m: f64,
    /// The many-body coefficient D (dimensionless): `λ/K` (3D, plane strain) or `λ*/(λ* + G)`
    /// (plane stress).
    pub d: f64,
    /// Whether σ_zz is tracked (2D plane strain).
    pub track_zz: bool,
    /// P-wave modulus K + 4G/3 (Pa), for the pair viscous damping.
    pub pm: f64,
}

impl LawCoefficients {
    /// Coefficients for material `m` in `dim` dimensions (2D uses `plane`).
    pub fn new(m: &Material, dim: usize, plane: PlaneMode) -> Self {
        let g = m.shear;
        if dim == 2 && plane == PlaneMode::Stress {
            let lam = m.lame();
            let lam_star = 2.0 * lam * g / (lam + 2.0 * g);
            LawCoefficients {
                g,
                k_m: lam_star + g,
                d: lam_star / (lam_star + g),
                track_zz: false,
                pm: m.p_modulus(),
            }
        } else {
            LawCoefficients {
                g,
                k_m: m.bulk,
                d: 1.0 - 2.0 * g / (3.0 * m.bulk),
                track_zz: dim == 2,
                pm: m.p_modulus(),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_poisson_ratio_with_range() {
        let e = Material::from_e_nu("x", 70e9, 0.5, 2700.0).unwrap_err();
        assert!(e.to_string().contains("0.5"));
        assert!(Material::from_e_nu("x", 70e9, -1.0, 2700.0).is_err());
        assert!(Material::from_e_nu("x", -1.0, 0.3, 2700.0).is_err());
        assert!(Material::from_e_nu("x", 70e9, f64::NAN, 2700.0).is_err());
        assert!(Material::from_k_g("x", 1e9, 0.0, 2700.0).is_err());
        assert!(Material::from_k_g("x", 1e9, 1e9, -3.0).is_err());
    }

    #[test]
    fn d16_plastic_terms_agree_with_the_published_curve() {
        let m = Material::duralumin_d16_plastic();
        let e = m.young();
        let Some(crate::laws::plasticity::Plasticity {
            hardening:
                crate::laws::plasticity::Hardening::Bilinear {
                    yield_stress,
                    modulus,
                },
            ..
        }) = m.plasticity
        else {
            panic!()
        };
        // Published: 274 MPa yield, 800 MPa at total strain 0.15. Derived: H, tangent modulus.
        let total_strain_at = |s: f64| s / e + (s - yield_stress) / modulus;
        assert!((total_strain_at(800e6) - 0.15).abs() < 1e-12);
        assert!((modulus / 3.79e9 - 1.0).abs() < 2e-3);
        let tangent = e * modulus / (e + modulus);
        assert!((tangent / 3.60e9 - 1.0).abs() < 3e-3, "{tangent}");
        assert!((0.15 - 800e6 / e - 0.1389).abs() < 1e-4);
    }

    #[test]
    fn d16_constants() {
        let m = Material::duralumin_d16();
        assert!((m.young() / 72.0e9 - 1.0).abs() < 2e-3);
        assert!((m.poisson() - 0.320).abs() < 1e-3);
        let b = Material::from_e_nu("b", m.young(), m.poisson(), 2780.0).unwrap();
        assert!((b.bulk / m.bulk - 1.0).abs() < 1e-12);
    }
}

crate::codec_enum!([] PlaneMode { 0 => Strain, 1 => Stress });
crate::codec_struct!([] LawCoefficients { g, k_m, d, track_zz, pm });
crate::codec_struct!([] Material { name, bulk, shear, density, plasticity, fracture, bond_energy });
