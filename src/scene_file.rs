//! Scene files: a whole scene — materials, bodies, groups, interfaces, settings — in TOML,
//! validated field by field. Every error names the field (`bodies[1].spacing`, `materials[0]
//! 'D16'.poisson`) and what is allowed; unknown fields are refused (a typo never passes
//! silently); a scene too large for the machine is refused before anything is allocated.
//!
//! ```toml
//! dim = 2
//! thickness = 1e-3                # 2D thickness h (m); plane = "strain" (default) or "stress"
//!
//! [[materials]]
//! name = "D16"
//! preset = "d16-plastic"          # or young (Pa), poisson, density (kg/m³), and optionally
//!                                 # yield_stress, hardening_modulus (Pa), tensile, compressive
//!                                 # (Pa), bond_energy (J/m³)
//! [[bodies]]
//! name = "bar"
//! material = "D16"
//! packing = "hexagonal"           # hexagonal | square (2D), fcc | simple-cubic (3D)
//! spacing = 2.5e-4                # automaton size d (m)
//! region = { box = { min = [0, 0, 0], max = [5e-3, 1e-3, 0] } }
//!
//! [[groups]]
//! name = "left"
//! region = { box = { min = [-1, -1, -1], max = [2e-4, 1, 1] } }
//!
//! [settings]
//! step_fraction = 0.5
//! ```
//!
//! Regions: `box = { min, max }`, `ball = { center, radius }`, `cylinder = { center, axis,
//! radius, half_length }`, `union = [a, b]`, `difference = [a, b]`, `intersection = [a, b]`
//! (coordinates in m).

use crate::core::prelude::*;
use crate::core::{Interface, Scene};
use serde::Deserialize;

/// Largest scene file read (bytes): a scene file describes geometry, never data.
pub const MAX_FILE_BYTES: usize = 1 << 20;

/// A scene file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// 2 or 3.
    pub dim: u8,
    /// 2D: "strain" (default) or "stress".
    #[serde(default)]
    pub plane: Option<String>,
    /// 2D thickness h (m, default 1).
    #[serde(default)]
    pub thickness: Option<f64>,
    /// Materials.
    pub materials: Vec<MaterialFile>,
    /// Bodies.
    pub bodies: Vec<BodyFile>,
    /// Named groups.
    #[serde(default)]
    pub groups: Vec<GroupFile>,
    /// How pairs of bodies meet (default: contact).
    #[serde(default)]
    pub interfaces: Vec<InterfaceFile>,
    /// Simulation settings.
    #[serde(default)]
    pub settings: SettingsFile,
    /// Memory limit (bytes) for the size check (default: what the machine has available).
    #[serde(default)]
    pub memory_limit: Option<f64>,
    /// What to run (for the `scene` example): steps and boundary conditions.
    #[serde(default)]
    pub run: Option<RunFile>,
}

/// A run of the scene: how many steps, which groups are held, which move.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunFile {
    /// Steps to run.
    pub steps: u64,
    /// VTK frames over the run (default 10).
    pub frames: Option<usize>,
    /// Groups held fixed.
    #[serde(default)]
    pub fix: Vec<String>,
    /// Groups moved at a constant velocity.
    #[serde(default)]
    pub moves: Vec<MoveFile>,
}

/// A group moved at a constant velocity (m/s).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MoveFile {
    /// The group.
    pub group: String,
    /// Velocity (m/s).
    pub velocity: [f64; 3],
}

impl RunFile {
    /// Apply the boundary conditions to a simulation of the scene.
    pub fn apply<D: Dim>(&self, sim: &mut Simulation<D>, name: &str) -> Result<()> {
        let group = |g: &str, field: &str, sim: &Simulation<D>| {
            sim.group_id(g)
                .ok_or_else(|| invalid(format!("{name}: {field}: no group named '{g}'")))
        };
        for (k, g) in self.fix.iter().enumerate() {
            let id = group(g, &format!("run.fix[{k}]"), sim)?;
            sim.fix(id)?;
        }
        for (k, m) in self.moves.iter().enumerate() {
            let field = format!("run.moves[{k}]");
            let id = group(&m.group, &format!("{field}.group"), sim)?;
            if m.velocity.iter().any(|v| !v.is_finite()) {
                return Err(invalid(format!("{name}: {field}.velocity: must be finite")));
            }
            sim.prescribe(
                id,
                Motion {
                    velocity: D::vec(m.velocity),
                    angular_velocity: D::Angular::default(),
                    center: D::zero(),
                },
            )?;
        }
        Ok(())
    }
}

/// A material.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialFile {
    /// Name, referred to by bodies.
    pub name: String,
    /// "d16" (elastic duralumin), "d16-plastic" (with its hardening, fracture and bond energy).
    pub preset: Option<String>,
    /// Young's modulus E (Pa).
    pub young: Option<f64>,
    /// Poisson's ratio ν (dimensionless).
    pub poisson: Option<f64>,
    /// Density ρ (kg/m³).
    pub density: Option<f64>,
    /// Yield stress σ_y (Pa): makes the material plastic (bilinear).
    pub yield_stress: Option<f64>,
    /// Plastic hardening modulus H (Pa, default 0).
    pub hardening_modulus: Option<f64>,
    /// Tensile strength σ_t (Pa): with `compressive`, Drucker–Prager fracture (instantaneous).
    pub tensile: Option<f64>,
    /// Compressive strength σ_c (Pa).
    pub compressive: Option<f64>,
    /// Bond energy W_b (J/m³): re-bonding of contacts.
    pub bond_energy: Option<f64>,
}

/// A body.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyFile {
    /// Name.
    pub name: String,
    /// Material name.
    pub material: String,
    /// "hexagonal", "square", "fcc", "simple-cubic".
    pub packing: String,
    /// Automaton size d (m).
    pub spacing: f64,
    /// Lattice origin (m, default 0).
    #[serde(default)]
    pub origin: Option<[f64; 3]>,
    /// The region.
    pub region: RegionFile,
}

/// A group of automata.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroupFile {
    /// Name.
    pub name: String,
    /// The automata inside this region…
    pub region: Option<RegionFile>,
    /// …or all automata of this body.
    pub body: Option<String>,
}

/// How two bodies meet.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InterfaceFile {
    /// First body.
    pub a: String,
    /// Second body.
    pub b: String,
    /// "bonded" or "contact".
    pub kind: String,
}

/// A region (coordinates in m).
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum RegionFile {
    /// Axis-aligned box.
    Box {
        /// Lower corner (m).
        min: [f64; 3],
        /// Upper corner (m).
        max: [f64; 3],
    },
    /// Sphere (disc in 2D).
    Ball {
        /// Centre (m).
        center: [f64; 3],
        /// Radius (m).
        radius: f64,
    },
    /// Cylinder.
    Cylinder {
        /// Centre (m).
        center: [f64; 3],
        /// Axis direction (normalized on use).
        axis: [f64; 3],
        /// Radius (m).
        radius: f64,
        /// Half its length (m).
        half_length: f64,
    },
    /// Union of two regions.
    Union(Box<RegionFile>, Box<RegionFile>),
    /// The first minus the second.
    Difference(Box<RegionFile>, Box<RegionFile>),
    /// Both.
    Intersection(Box<RegionFile>, Box<RegionFile>),
}

/// Settings (all optional; defaults of [`Settings`]).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettingsFile {
    /// Time step (s).
    pub dt: Option<f64>,
    /// Fraction of the critical step.
    pub step_fraction: Option<f64>,
    /// Verlet skin (fraction of d).
    pub skin: Option<f64>,
    /// Friction coefficient μ of contacts (dimensionless).
    pub friction: Option<f64>,
    /// Pair viscous damping α (fraction of critical, dimensionless).
    pub pair_damping: Option<f64>,
    /// Local numerical damping coefficient a (Cundall; dimensionless, 0 ≤ a < 1).
    pub local_damping: Option<f64>,
    /// Mass scaling factor s (dimensionless, ≥ 1).
    pub mass_scaling: Option<f64>,
    /// Worker threads (1: sequential).
    pub threads: Option<usize>,
}

/// A parsed and built scene file.
pub enum Built {
    /// A 2D scene.
    D2(Scene<D2>, Settings),
    /// A 3D scene.
    D3(Scene<D3>, Settings),
}

fn invalid(msg: String) -> McaError {
    McaError::Invalid(msg)
}

/// Parse TOML text (`name` labels messages) into a [`SceneFile`], refusing oversized input.
pub fn parse(text: &str, name: &str) -> Result<SceneFile> {
    if text.len() > MAX_FILE_BYTES {
        return Err(invalid(format!(
            "{name}: {} bytes is more than a scene file may hold ({MAX_FILE_BYTES})",
            text.len()
        )));
    }
    toml::from_str(text).map_err(|e| invalid(format!("{name}: {e}")))
}

/// Read, parse and build a scene file.
pub fn load(path: &std::path::Path) -> Result<Built> {
    let meta = std::fs::metadata(path).map_err(|e| McaError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    if meta.len() > MAX_FILE_BYTES as u64 {
        return Err(invalid(format!(
            "{}: {} bytes is more than a scene file may hold ({MAX_FILE_BYTES})",
            path.display(),
            meta.len()
        )));
    }
    let text = std::fs::read_to_string(path).map_err(|e| McaError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    let name = path.display().to_string();
    parse(&text, &name)?.build(&name)
}

impl SceneFile {
    /// Validate every field and build the scene and its settings.
    pub fn build(&self, name: &str) -> Result<Built> {
        let settings = self.settings.build(name)?;
        match self.dim {
            2 => Ok(Built::D2(self.scene::<D2>(name)?, settings)),
            3 => Ok(Built::D3(self.scene::<D3>(name)?, settings)),
            d => Err(invalid(format!("{name}: dim = {d}: allowed 2 or 3"))),
        }
    }

    fn scene<D: Dim>(&self, name: &str) -> Result<Scene<D>> {
        let ctx = |field: String| move |e: McaError| invalid(format!("{name}: {field}: {e}"));
        let mut b = SceneBuilder::<D>::new();
        if let Some(limit) = self.memory_limit {
            b.memory_limit(limit).map_err(ctx("memory_limit".into()))?;
        }
        if D::N == 2 {
            let mode = match self.plane.as_deref() {
                None | Some("strain") => PlaneMode::Strain,
                Some("stress") => PlaneMode::Stress,
                Some(o) => {
                    return Err(invalid(format!(
                        "{name}: plane = \"{o}\": allowed \"strain\" or \"stress\""
                    )))
                }
            };
            b.plane(mode, self.thickness.unwrap_or(1.0))
                .map_err(ctx("thickness".into()))?;
        } else if self.plane.is_some() || self.thickness.is_some() {
            return Err(invalid(format!(
                "{name}: plane and thickness are 2D settings, this scene is 3D"
            )));
        }
        if self.materials.is_empty() {
            return Err(invalid(format!(
                "{name}: materials: at least one is needed"
            )));
        }
        let mut mats = Vec::new();
        for (k, m) in self.materials.iter().enumerate() {
            let field = format!("materials[{k}] '{}'", m.name);
            if mats.iter().any(|(n, _)| n == &m.name) {
                return Err(invalid(format!("{name}: {field}: the name is used twice")));
            }
            let mat = m.build().map_err(ctx(field))?;
            mats.push((m.name.clone(), b.material(mat)));
        }
        if self.bodies.is_empty() {
            return Err(invalid(format!("{name}: bodies: at least one is needed")));
        }
        let mut bodies = Vec::new();
        for (k, body) in self.bodies.iter().enumerate() {
            let field = format!("bodies[{k}] '{}'", body.name);
            let mat = mats
                .iter()
                .find(|(n, _)| n == &body.material)
                .map(|(_, id)| *id)
                .ok_or_else(|| {
                    invalid(format!(
                        "{name}: {field}.material: no material named '{}'",
                        body.material
                    ))
                })?;
            let packing = match body.packing.as_str() {
                "hexagonal" => Packing::Hexagonal,
                "square" => Packing::Square,
                "fcc" => Packing::Fcc,
                "simple-cubic" => Packing::SimpleCubic,
                o => {
                    return Err(invalid(format!(
                        "{name}: {field}.packing = \"{o}\": allowed hexagonal, square (2D), \
                         fcc, simple-cubic (3D)"
                    )))
                }
            };
            let mut lat =
                Lattice::new(packing, body.spacing).map_err(ctx(format!("{field}.spacing")))?;
            if let Some(o) = body.origin {
                if o.iter().any(|x| !x.is_finite()) {
                    return Err(invalid(format!("{name}: {field}.origin: must be finite")));
                }
                lat = lat.with_origin(o);
            }
            let region = body
                .region
                .build()
                .map_err(ctx(format!("{field}.region")))?;
            let id = b.body(&body.name, &region, &lat, mat).map_err(ctx(field))?;
            bodies.push((body.name.clone(), id));
        }
        let body_id = |n: &str, field: &str| {
            bodies
                .iter()
                .find(|(b, _)| b == n)
                .map(|(_, id)| *id)
                .ok_or_else(|| invalid(format!("{name}: {field}: no body named '{n}'")))
        };
        for (k, g) in self.groups.iter().enumerate() {
            let field = format!("groups[{k}] '{}'", g.name);
            match (&g.region, &g.body) {
                (Some(r), None) => {
                    let region = r.build().map_err(ctx(format!("{field}.region")))?;
                    b.group(&g.name, &region);
                }
                (None, Some(body)) => {
                    let id = body_id(body, &format!("{field}.body"))?;
                    b.group_of_body(&g.name, id);
                }
                _ => {
                    return Err(invalid(format!(
                        "{name}: {field}: give either region or body"
                    )))
                }
            }
        }
        for (k, i) in self.interfaces.iter().enumerate() {
            let field = format!("interfaces[{k}]");
            let a = body_id(&i.a, &format!("{field}.a"))?;
            let c = body_id(&i.b, &format!("{field}.b"))?;
            let kind = match i.kind.as_str() {
                "bonded" => Interface::Bonded,
                "contact" => Interface::Contact,
                o => {
                    return Err(invalid(format!(
                        "{name}: {field}.kind = \"{o}\": allowed bonded or contact"
                    )))
                }
            };
            b.interface(a, c, kind);
        }
        b.build().map_err(|e| invalid(format!("{name}: {e}")))
    }
}

impl MaterialFile {
    fn build(&self) -> Result<Material> {
        let elastic = [self.young, self.poisson, self.density];
        let mut m = match self.preset.as_deref() {
            Some(p) => {
                if elastic.iter().any(|x| x.is_some()) {
                    return Err(invalid(format!(
                        "preset = \"{p}\" sets young, poisson and density: give one or the other"
                    )));
                }
                let mut m = match p {
                    "d16" => Material::duralumin_d16(),
                    "d16-plastic" => Material::duralumin_d16_plastic(),
                    o => {
                        return Err(invalid(format!(
                            "preset = \"{o}\": allowed \"d16\" or \"d16-plastic\""
                        )))
                    }
                };
                m.name = self.name.clone();
                m
            }
            None => match elastic {
                [Some(e), Some(nu), Some(rho)] => Material::from_e_nu(&self.name, e, nu, rho)?,
                _ => {
                    let missing: Vec<&str> = ["young", "poisson", "density"]
                        .iter()
                        .zip(elastic)
                        .filter(|(_, v)| v.is_none())
                        .map(|(n, _)| *n)
                        .collect();
                    return Err(invalid(format!(
                        "missing {} (or give a preset)",
                        missing.join(", ")
                    )));
                }
            },
        };
        if let Some(sy) = self.yield_stress {
            let h = self.hardening_modulus.unwrap_or(0.0);
            let hard = if h == 0.0 {
                Hardening::Perfect { yield_stress: sy }
            } else {
                Hardening::Bilinear {
                    yield_stress: sy,
                    modulus: h,
                }
            };
            m = m.with_plasticity(Plasticity::new(hard)?);
        } else if self.hardening_modulus.is_some() {
            return Err(invalid(
                "hardening_modulus without yield_stress: give the yield stress".into(),
            ));
        }
        match (self.tensile, self.compressive) {
            (Some(t), Some(c)) => {
                m = m.with_fracture(Fracture::new(t, c, BreakLaw::Instantaneous)?);
            }
            (None, None) => {}
            _ => {
                return Err(invalid(
                    "tensile and compressive strengths go together: give both".into(),
                ))
            }
        }
        if let Some(w) = self.bond_energy {
            if !(w.is_finite() && w > 0.0) {
                return Err(McaError::OutOfRange {
                    name: "bond_energy W_b (J/m³)",
                    value: w,
                    allowed: "finite and > 0",
                });
            }
            m = m.with_bond_energy(w);
        }
        Ok(m)
    }
}

impl RegionFile {
    fn build(&self) -> Result<Region> {
        self.build_depth(0)
    }

    fn build_depth(&self, depth: usize) -> Result<Region> {
        if depth > 32 {
            return Err(invalid("regions nested more than 32 deep".into()));
        }
        let fin = |what: &str, v: &[f64]| {
            if v.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err(invalid(format!("{what}: every coordinate must be finite")))
            }
        };
        let pos = |what: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(McaError::OutOfRange {
                    name: what,
                    value: v,
                    allowed: "finite and > 0",
                })
            }
        };
        Ok(match self {
            RegionFile::Box { min, max } => {
                fin("box.min", min)?;
                fin("box.max", max)?;
                if (0..3).any(|k| max[k] < min[k]) {
                    return Err(invalid(format!(
                        "box: max {max:?} is below min {min:?} on some axis"
                    )));
                }
                Region::cuboid(*min, *max)
            }
            RegionFile::Ball { center, radius } => {
                fin("ball.center", center)?;
                pos("ball.radius (m)", *radius)?;
                Region::ball(*center, *radius)
            }
            RegionFile::Cylinder {
                center,
                axis,
                radius,
                half_length,
            } => {
                fin("cylinder.center", center)?;
                fin("cylinder.axis", axis)?;
                pos("cylinder.radius (m)", *radius)?;
                pos("cylinder.half_length (m)", *half_length)?;
                let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
                if !(n > 0.0 && n.is_finite()) {
                    return Err(invalid("cylinder.axis: must be a non-zero vector".into()));
                }
                Region::Cylinder {
                    center: *center,
                    axis: [axis[0] / n, axis[1] / n, axis[2] / n],
                    radius: *radius,
                    half_length: *half_length,
                }
            }
            RegionFile::Union(a, b) => a.build_depth(depth + 1)?.union(b.build_depth(depth + 1)?),
            RegionFile::Difference(a, b) => {
                a.build_depth(depth + 1)?.minus(b.build_depth(depth + 1)?)
            }
            RegionFile::Intersection(a, b) => a
                .build_depth(depth + 1)?
                .intersect(b.build_depth(depth + 1)?),
        })
    }
}

impl SettingsFile {
    fn build(&self, name: &str) -> Result<Settings> {
        let d = Settings::default();
        let threads = match self.threads {
            None | Some(1) => Parallelism::Sequential,
            Some(0) => {
                return Err(invalid(format!(
                    "{name}: settings.threads = 0: allowed ≥ 1"
                )))
            }
            Some(t) if t > 1024 => {
                return Err(invalid(format!(
                    "{name}: settings.threads = {t}: allowed 1 to 1024"
                )))
            }
            Some(t) => Parallelism::Threads(t),
        };
        Ok(Settings {
            dt: self.dt,
            step_fraction: self.step_fraction.unwrap_or(d.step_fraction),
            skin: self.skin.unwrap_or(d.skin),
            friction: self.friction.unwrap_or(d.friction),
            pair_damping: self.pair_damping.unwrap_or(d.pair_damping),
            local_damping: self.local_damping.unwrap_or(d.local_damping),
            mass_scaling: self.mass_scaling.unwrap_or(d.mass_scaling),
            parallelism: threads,
            ..d
        })
    }
}
