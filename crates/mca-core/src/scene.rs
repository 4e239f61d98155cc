//! Building a scene: materials, bodies cut out of lattices by regions, bonds, groups, periodicity.
//!
//! ```
//! use mca_core::prelude::*;
//! let mut b = SceneBuilder::<D2>::new();
//! let al = b.material(Material::from_e_nu("Al", 70e9, 0.33, 2700.0)?);
//! let lat = Lattice::new(Packing::Hexagonal, 1e-4)?;
//! let left = b.body("left", &Region::rect(0.0, 0.0, 1e-3, 1e-3), &lat, al)?;
//! let right = b.body("right", &Region::rect(1e-3, 0.0, 2e-3, 1e-3), &lat, al)?;
//! b.interface(left, right, Interface::Contact);
//! let scene = b.build()?;
//! assert_eq!(scene.len(), 2 * scene.body_len(left));
//! # Ok::<(), mca_core::McaError>(())
//! ```

use crate::dim::Dim;
use crate::error::{positive, McaError, Result};
use crate::material::{Material, PlaneMode};
use crate::packing::{Lattice, Packing};
use crate::region::Region;
use std::marker::PhantomData;

/// Index of a material in a scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MaterialId(pub u16);
/// Index of a body (a connected piece of material, e.g. one plate) in a scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BodyId(pub u16);
/// Index of a group of automata (for boundary conditions and output).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct GroupId(pub usize);

/// How two bodies meet.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    /// Neighbours across the interface are bonded: the bodies form one continuous piece.
    Bonded,
    /// Only contact (compression and friction) across the interface.
    Contact,
}

/// One automaton as built (reference state).
#[derive(Clone, Debug, PartialEq)]
pub struct Site {
    /// Position (m).
    pub x: [f64; 3],
    /// Equivalent diameter d (m): the lattice spacing.
    pub diameter: f64,
    /// Volume Ω (m³).
    pub volume: f64,
    /// Face area S (m²) of its lattice.
    pub face_area: f64,
    /// κ = J/(m d²) (dimensionless).
    pub inertia_factor: f64,
    /// Packing it was cut from.
    pub packing: Packing,
    /// Material.
    pub material: MaterialId,
    /// Body.
    pub body: BodyId,
}

/// A bond as built: automata `i < j`, with the contact area (m²).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BondSpec {
    /// First automaton.
    pub i: u32,
    /// Second automaton.
    pub j: u32,
    /// Contact area S (m²).
    pub area: f64,
}

pub use crate::dim::PeriodicAxis;

/// A finished scene: automata, bonds, materials and settings. Hand it to
/// [`crate::Simulation::new`].
#[derive(Clone, Debug)]
pub struct Scene<D: Dim> {
    /// Automata.
    pub sites: Vec<Site>,
    /// Bonds between neighbours.
    pub bonds: Vec<BondSpec>,
    /// Materials, indexed by [`MaterialId`].
    pub materials: Vec<Material>,
    /// Body names, indexed by [`BodyId`].
    pub bodies: Vec<String>,
    /// Named groups of automata.
    pub groups: Vec<(String, Vec<u32>)>,
    /// Periodic axes (x, y, z).
    pub periodic: [Option<PeriodicAxis>; 3],
    /// 2D: plane strain (default) or plane stress.
    pub plane: PlaneMode,
    /// 2D thickness h (m); 1 in 3D.
    pub thickness: f64,
    pub(crate) _d: PhantomData<D>,
}

impl<D: Dim> Scene<D> {
    /// Number of automata.
    pub fn len(&self) -> usize {
        self.sites.len()
    }
    /// Whether the scene has no automata.
    pub fn is_empty(&self) -> bool {
        self.sites.is_empty()
    }
    /// Number of automata in a body.
    pub fn body_len(&self, b: BodyId) -> usize {
        self.sites.iter().filter(|s| s.body == b).count()
    }
    /// The group with this name.
    pub fn group_id(&self, name: &str) -> Option<GroupId> {
        self.groups.iter().position(|g| g.0 == name).map(GroupId)
    }
}

struct BodySpec {
    name: String,
    region: Region,
    lattice: Lattice,
    material: MaterialId,
}

enum GroupSpec {
    Region(Region),
    Body(BodyId),
}

/// Builds a [`Scene`] step by step; [`SceneBuilder::build`] validates everything.
pub struct SceneBuilder<D: Dim> {
    materials: Vec<Material>,
    bodies: Vec<BodySpec>,
    interfaces: Vec<(BodyId, BodyId, Interface)>,
    groups: Vec<(String, GroupSpec)>,
    periodic: [Option<PeriodicAxis>; 3],
    plane: PlaneMode,
    thickness: f64,
    overlap_tolerance: f64,
    bond_tolerance: f64,
    error: Option<McaError>,
    memory_limit: Option<f64>,
    _d: PhantomData<D>,
}

/// A generous estimate of the memory an automaton needs in a running simulation (bytes): its own
/// state and its share of the pair list, scratch and adjacency, `400 + 150 Z` for coordination
/// number `Z`, with room for contacts: above what [`crate::Simulation::memory_bytes`] reports
/// for elastic and elastic-plastic blocks (docs/performance.md, *Memory*). [`SceneBuilder`]
/// uses it to refuse a scene the machine cannot hold.
pub fn bytes_per_automaton(packing: crate::packing::Packing) -> f64 {
    400.0 + 150.0 * packing.coordination() as f64
}

/// Memory the machine can give (bytes): `MemAvailable` of `/proc/meminfo`, or 8 GiB where that
/// cannot be read.
pub fn available_memory() -> f64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("MemAvailable:"))
                .and_then(|v| v.split_whitespace().next()?.parse::<f64>().ok())
        })
        .map(|kib| kib * 1024.0)
        .unwrap_or(8.0 * 1024.0 * 1024.0 * 1024.0)
}

impl<D: Dim> Default for SceneBuilder<D> {
    fn default() -> Self {
        Self::new()
    }
}

impl<D: Dim> SceneBuilder<D> {
    /// An empty builder: plane strain, thickness 1 m (2D), no periodicity.
    pub fn new() -> Self {
        SceneBuilder {
            materials: Vec::new(),
            bodies: Vec::new(),
            interfaces: Vec::new(),
            groups: Vec::new(),
            periodic: [None; 3],
            plane: PlaneMode::Strain,
            thickness: 1.0,
            overlap_tolerance: 1e-3,
            bond_tolerance: 1e-3,
            error: None,
            memory_limit: None,
            _d: PhantomData,
        }
    }

    /// Add a material; returns its id.
    pub fn material(&mut self, m: Material) -> MaterialId {
        self.materials.push(m);
        MaterialId((self.materials.len() - 1) as u16)
    }

    /// 2D only: plane strain or plane stress, and the thickness h (m).
    pub fn plane(&mut self, mode: PlaneMode, thickness: f64) -> Result<&mut Self> {
        positive("2D thickness h (m)", thickness)?;
        self.plane = mode;
        self.thickness = thickness;
        Ok(self)
    }

    /// Make axis `axis` (0 = x, 1 = y, 2 = z) periodic over `[origin, origin + length)` (m).
    /// Bodies should tile the periodic cell with their lattice (the length must be a lattice period).
    pub fn periodic(&mut self, axis: usize, origin: f64, length: f64) -> Result<&mut Self> {
        if axis >= D::N {
            return Err(McaError::BadIndex {
                what: "periodic axis",
                index: axis,
                len: D::N,
            });
        }
        crate::error::finite("periodic origin (m)", origin)?;
        positive("periodic length (m)", length)?;
        self.periodic[axis] = Some(PeriodicAxis { origin, length });
        Ok(self)
    }

    /// Cut a body out of `lattice` with `region`, made of `material`. Neighbours inside the body are
    /// bonded. Returns the body id.
    pub fn body(
        &mut self,
        name: &str,
        region: &Region,
        lattice: &Lattice,
        material: MaterialId,
    ) -> Result<BodyId> {
        if lattice.packing.dim() != D::N {
            return Err(McaError::Invalid(format!(
                "body '{name}': packing {:?} is {}D but the scene is {}D",
                lattice.packing,
                lattice.packing.dim(),
                D::N
            )));
        }
        if material.0 as usize >= self.materials.len() {
            return Err(McaError::BadIndex {
                what: "material",
                index: material.0 as usize,
                len: self.materials.len(),
            });
        }
        if region.bounds(D::N).is_none() {
            return Err(McaError::Invalid(format!(
                "body '{name}': the region is unbounded"
            )));
        }
        self.bodies.push(BodySpec {
            name: name.to_string(),
            region: region.clone(),
            lattice: lattice.clone(),
            material,
        });
        Ok(BodyId((self.bodies.len() - 1) as u16))
    }

    /// How bodies `a` and `b` meet (default: [`Interface::Contact`]).
    pub fn interface(&mut self, a: BodyId, b: BodyId, kind: Interface) -> &mut Self {
        self.interfaces.push((a.min(b), a.max(b), kind));
        self
    }

    /// The memory (bytes) a scene may need before [`SceneBuilder::build`] refuses it with
    /// [`McaError::TooLarge`] (default: the memory available on the machine, see
    /// [`available_memory`]). Checked from the bodies' bounding boxes before any automaton is
    /// made.
    pub fn memory_limit(&mut self, bytes: f64) -> Result<&mut Self> {
        positive("memory limit (bytes)", bytes)?;
        self.memory_limit = Some(bytes);
        Ok(self)
    }

    /// A named group: the automata inside `region` (of any body).
    pub fn group(&mut self, name: &str, region: &Region) -> GroupId {
        self.groups
            .push((name.to_string(), GroupSpec::Region(region.clone())));
        GroupId(self.groups.len() - 1)
    }

    /// A named group: all automata of a body.
    pub fn group_of_body(&mut self, name: &str, body: BodyId) -> GroupId {
        self.groups.push((name.to_string(), GroupSpec::Body(body)));
        GroupId(self.groups.len() - 1)
    }

    /// Relative tolerance on the distance below which two new automata count as overlapping
    /// (default 1e-3 of the contact distance).
    pub fn overlap_tolerance(&mut self, tol: f64) -> Result<&mut Self> {
        positive("overlap tolerance", tol)?;
        self.overlap_tolerance = tol;
        Ok(self)
    }

    fn wrap(&self, x: &mut [f64; 3]) {
        for k in 0..D::N {
            if let Some(p) = self.periodic[k] {
                x[k] = p.origin + (x[k] - p.origin).rem_euclid(p.length);
            }
        }
    }

    fn min_image(&self, d: &mut [f64; 3]) {
        for k in 0..D::N {
            if let Some(p) = self.periodic[k] {
                d[k] -= p.length * (d[k] / p.length).round();
            }
        }
    }

    /// Refuse, before any automaton is made, a scene the machine cannot hold: an upper bound on
    /// each body's automata from its bounding box (clipped to the periodic cell on periodic
    /// axes) times [`bytes_per_automaton`], against the memory limit.
    fn check_size(&self) -> Result<()> {
        let limit = self.memory_limit.unwrap_or_else(available_memory);
        let (mut total, mut bytes) = (0.0, 0.0);
        for b in &self.bodies {
            let (lo, hi) = b.region.bounds(D::N).expect("checked when added");
            let d = b.lattice.spacing;
            let mut vol = 1.0;
            for k in 0..D::N {
                let ext = match self.periodic[k] {
                    Some(p) => p.length.min((hi[k] - lo[k]).max(0.0) + d),
                    None => (hi[k] - lo[k]).max(0.0) + d,
                };
                vol *= ext;
            }
            // Per unit thickness in 2D, where `vol` is an area.
            let count = vol / b.lattice.packing.cell_volume(d, 1.0);
            if !count.is_finite() {
                return Err(McaError::Invalid(format!(
                    "body '{}': region bounds and spacing give no finite automaton count",
                    b.name
                )));
            }
            total += count;
            bytes += count * bytes_per_automaton(b.lattice.packing);
            if bytes > limit {
                return Err(McaError::TooLarge {
                    what: format!("body '{}'", b.name),
                    automata: total,
                    bytes,
                    limit,
                });
            }
        }
        Ok(())
    }

    /// Validate and build the scene.
    pub fn build(self) -> Result<Scene<D>> {
        if let Some(e) = self.error {
            return Err(e);
        }
        if self.bodies.is_empty() {
            return Err(McaError::Invalid("the scene has no body".into()));
        }
        self.check_size()?;
        let h = if D::N == 2 { self.thickness } else { 1.0 };
        let mut sites: Vec<Site> = Vec::new();
        for (bi, b) in self.bodies.iter().enumerate() {
            let (mut lo, mut hi) = b.region.bounds(D::N).expect("checked when added");
            for k in 0..D::N {
                if let Some(p) = self.periodic[k] {
                    lo[k] = lo[k].max(p.origin);
                    hi[k] = hi[k].min(p.origin + p.length);
                }
            }
            let before = sites.len();
            let d = b.lattice.spacing;
            for mut x in b.lattice.sites_in_box(lo, hi) {
                if !b.region.contains(x, D::N) {
                    continue;
                }
                // In a periodic direction keep one copy: [origin, origin + length).
                let mut skip = false;
                for k in 0..D::N {
                    if let Some(p) = self.periodic[k] {
                        if x[k] < p.origin - 1e-9 * d || x[k] >= p.origin + p.length - 1e-6 * d {
                            skip = true;
                        }
                    }
                }
                if skip {
                    continue;
                }
                self.wrap(&mut x);
                let pk = b.lattice.packing;
                sites.push(Site {
                    x,
                    diameter: d,
                    volume: pk.cell_volume(d, h),
                    face_area: pk.face_area(d, h),
                    inertia_factor: pk.inertia_factor(),
                    packing: pk,
                    material: b.material,
                    body: BodyId(bi as u16),
                });
            }
            if sites.len() == before {
                return Err(McaError::EmptyRegion {
                    what: format!("of body '{}'", b.name),
                });
            }
        }
        if sites.len() > u32::MAX as usize / 2 {
            return Err(McaError::Invalid(format!(
                "{} automata is more than this library indexes",
                sites.len()
            )));
        }
        for (k, s) in sites.iter().enumerate() {
            if !s.x.iter().all(|c| c.is_finite()) {
                return Err(McaError::Invalid(format!(
                    "automaton {k} has a non-finite position {:?}",
                    s.x
                )));
            }
        }
        // Neighbour pairs through a cell grid.
        let dmax = sites.iter().map(|s| s.diameter).fold(0.0, f64::max);
        let cutoff = dmax * (1.0 + self.bond_tolerance);
        let pairs = crate::neighbor::all_pairs_within::<D>(
            &sites.iter().map(|s| s.x).collect::<Vec<_>>(),
            cutoff,
            &self.periodic,
        );
        let interface = |a: BodyId, b: BodyId| {
            self.interfaces
                .iter()
                .rev()
                .find(|(x, y, _)| *x == a.min(b) && *y == a.max(b))
                .map(|t| t.2)
                .unwrap_or(Interface::Contact)
        };
        let mut bonds = Vec::new();
        for (i, j) in pairs {
            let (si, sj) = (&sites[i as usize], &sites[j as usize]);
            let mut dx = [0.0; 3];
            for k in 0..3 {
                dx[k] = sj.x[k] - si.x[k];
            }
            self.min_image(&mut dx);
            let r = (dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]).sqrt();
            let rc = 0.5 * (si.diameter + sj.diameter);
            if r < rc * (1.0 - self.overlap_tolerance) {
                return Err(McaError::Overlap {
                    i: i as usize,
                    j: j as usize,
                    distance: r,
                    limit: rc * (1.0 - self.overlap_tolerance),
                });
            }
            if r > rc * (1.0 + self.bond_tolerance) {
                continue;
            }
            let bonded = si.body == sj.body || interface(si.body, sj.body) == Interface::Bonded;
            if bonded {
                let area = if si.body == sj.body {
                    si.face_area
                } else {
                    si.face_area.min(sj.face_area)
                };
                bonds.push(BondSpec { i, j, area });
            }
        }
        let mut groups = Vec::new();
        for (name, g) in &self.groups {
            let members: Vec<u32> = sites
                .iter()
                .enumerate()
                .filter(|(_, s)| match g {
                    GroupSpec::Region(r) => r.contains(s.x, D::N),
                    GroupSpec::Body(b) => s.body == *b,
                })
                .map(|(k, _)| k as u32)
                .collect();
            if members.is_empty() {
                return Err(McaError::EmptyRegion {
                    what: format!("of group '{name}'"),
                });
            }
            groups.push((name.clone(), members));
        }
        Ok(Scene {
            sites,
            bonds,
            materials: self.materials,
            bodies: self.bodies.into_iter().map(|b| b.name).collect(),
            groups,
            periodic: self.periodic,
            plane: self.plane,
            thickness: h,
            _d: PhantomData,
        })
    }
}

macro_rules! id_codec {
    ($($t:ident($inner:ty)),*) => {$(
        impl crate::checkpoint::Codec for $t {
            fn put(&self, w: &mut crate::checkpoint::Writer) {
                crate::checkpoint::Codec::put(&self.0, w);
            }
            fn get(r: &mut crate::checkpoint::Reader<'_>) -> crate::Result<Self> {
                Ok($t(<$inner as crate::checkpoint::Codec>::get(r)?))
            }
        }
    )*};
}
id_codec!(MaterialId(u16), BodyId(u16), GroupId(usize));
