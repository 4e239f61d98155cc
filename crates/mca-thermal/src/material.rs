//! Thermal properties of a material and thermal softening of its yield stress.

use mca_core::plasticity::TemperatureFactor;
use mca_core::{McaError, Result};
use std::sync::Arc;

/// Thermal properties of one material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThermalMaterial {
    /// Thermal conductivity λ (W/(m·K)).
    pub conductivity: f64,
    /// Specific heat capacity c (J/(kg·K)).
    pub specific_heat: f64,
}

impl ThermalMaterial {
    /// Conductivity λ (W/(m·K)) and specific heat c (J/(kg·K)), validated.
    pub fn new(conductivity: f64, specific_heat: f64) -> Result<Self> {
        let m = ThermalMaterial {
            conductivity,
            specific_heat,
        };
        m.validate()?;
        Ok(m)
    }

    /// Duralumin D16 / AA2024-T3 handbook values: λ = 121 W/(m·K), c = 875 J/(kg·K) (the welding
    /// paper gives none; fsw-scenes.md).
    pub fn d16() -> Self {
        ThermalMaterial {
            conductivity: 121.0,
            specific_heat: 875.0,
        }
    }

    /// Check that λ ≥ 0 and c > 0 are finite (λ = 0 is an insulator).
    pub fn validate(&self) -> Result<()> {
        if !(self.conductivity.is_finite() && self.conductivity >= 0.0) {
            return Err(McaError::OutOfRange {
                name: "thermal conductivity λ (W/(m·K))",
                value: self.conductivity,
                allowed: "finite and ≥ 0",
            });
        }
        if !(self.specific_heat.is_finite() && self.specific_heat > 0.0) {
            return Err(McaError::OutOfRange {
                name: "specific heat capacity c (J/(kg·K))",
                value: self.specific_heat,
                allowed: "finite and > 0",
            });
        }
        Ok(())
    }
}

/// Thermal softening: a factor `f(T)` on the yield stress, `σ_Y(ε_p, T) = f(T) σ_Y(ε_p)`.
#[derive(Clone, Debug, PartialEq)]
pub enum Softening {
    /// Johnson–Cook: `f = 1 − θ^m`, `θ = (T − T_ref)/(T_melt − T_ref)` clamped to [0, 1].
    JohnsonCook {
        /// Reference temperature (K): no softening below it.
        t_ref: f64,
        /// Melting temperature (K): zero strength above it.
        t_melt: f64,
        /// Exponent m (–).
        m: f64,
    },
    /// Piecewise-linear factor through `(T (K), f)` points, T strictly increasing. A temperature
    /// outside the table is an error of the coupling step, never an extrapolation.
    Table(Vec<(f64, f64)>),
}

impl Softening {
    /// Check the parameters.
    pub fn validate(&self) -> Result<()> {
        match self {
            Softening::JohnsonCook { t_ref, t_melt, m } => {
                if !(t_ref.is_finite() && *t_ref >= 0.0) {
                    return Err(McaError::OutOfRange {
                        name: "Johnson–Cook reference temperature (K)",
                        value: *t_ref,
                        allowed: "finite and ≥ 0",
                    });
                }
                if !(t_melt.is_finite() && t_melt > t_ref) {
                    return Err(McaError::OutOfRange {
                        name: "Johnson–Cook melting temperature (K)",
                        value: *t_melt,
                        allowed: "finite and above the reference temperature",
                    });
                }
                if !(m.is_finite() && *m > 0.0) {
                    return Err(McaError::OutOfRange {
                        name: "Johnson–Cook exponent m",
                        value: *m,
                        allowed: "finite and > 0",
                    });
                }
            }
            Softening::Table(pts) => {
                if pts.len() < 2 {
                    return Err(McaError::Invalid(format!(
                        "a softening table needs at least 2 points, got {}",
                        pts.len()
                    )));
                }
                for (k, &(t, f)) in pts.iter().enumerate() {
                    if !(t.is_finite() && t >= 0.0 && f.is_finite() && f >= 0.0) {
                        return Err(McaError::Invalid(format!(
                            "softening table point {k} = ({t}, {f}): temperature (K) and factor \
                             must be finite and ≥ 0"
                        )));
                    }
                    if k > 0 && t <= pts[k - 1].0 {
                        return Err(McaError::Invalid(format!(
                            "softening table temperatures must increase: point {k} at {t} K \
                             follows {} K",
                            pts[k - 1].0
                        )));
                    }
                }
            }
        }
        Ok(())
    }

    /// The temperature range (K) the factor is defined on.
    pub fn range(&self) -> (f64, f64) {
        match self {
            Softening::JohnsonCook { .. } => (0.0, f64::INFINITY),
            Softening::Table(p) => (p[0].0, p[p.len() - 1].0),
        }
    }

    /// The factor at temperature `t` (K); a table is clamped at its ends here (the coupling
    /// refuses temperatures outside it before this is called).
    pub fn factor(&self, t: f64) -> f64 {
        match self {
            Softening::JohnsonCook { t_ref, t_melt, m } => {
                let th = ((t - t_ref) / (t_melt - t_ref)).clamp(0.0, 1.0);
                1.0 - th.powf(*m)
            }
            Softening::Table(p) => {
                if t <= p[0].0 {
                    return p[0].1;
                }
                for w in p.windows(2) {
                    if t <= w[1].0 {
                        let s = (t - w[0].0) / (w[1].0 - w[0].0);
                        return w[0].1 + s * (w[1].1 - w[0].1);
                    }
                }
                p[p.len() - 1].1
            }
        }
    }

    /// The factor as the closure the core's plasticity takes.
    pub fn to_factor(&self) -> TemperatureFactor {
        let s = self.clone();
        Arc::new(move |t| s.factor(t))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn johnson_cook_ends() {
        let s = Softening::JohnsonCook {
            t_ref: 293.0,
            t_melt: 775.0,
            m: 1.5,
        };
        s.validate().unwrap();
        assert_eq!(s.factor(200.0), 1.0);
        assert_eq!(s.factor(900.0), 0.0);
        let mid = s.factor(0.5 * (293.0 + 775.0));
        assert!((mid - (1.0 - 0.5f64.powf(1.5))).abs() < 1e-14);
    }

    #[test]
    fn table_interpolates_and_rejects_bad_points() {
        let s = Softening::Table(vec![(293.0, 1.0), (493.0, 0.8), (693.0, 0.3)]);
        s.validate().unwrap();
        assert!((s.factor(393.0) - 0.9).abs() < 1e-14);
        assert!((s.factor(593.0) - 0.55).abs() < 1e-14);
        assert_eq!(s.range(), (293.0, 693.0));
        assert!(Softening::Table(vec![(300.0, 1.0), (300.0, 0.5)])
            .validate()
            .is_err());
        assert!(Softening::Table(vec![(300.0, 1.0)]).validate().is_err());
        assert!(ThermalMaterial::new(-1.0, 875.0).is_err());
        assert!(ThermalMaterial::new(121.0, 0.0).is_err());
    }
}

mca_core::codec_enum!([] Softening { 0 => JohnsonCook { t_ref, t_melt, m }, 1 => Table(points) });
mca_core::codec_struct!([] ThermalMaterial { conductivity, specific_heat });
