//! The welding scene of study A (2D): two duralumin plates butted along the joint line y = 0,
//! a rotating pin in a hole at the joint, the three-stage loading protocol, and the run loop
//! that records the metrics.

use crate::metrics::{BondSeries, PathIntegrator};
use crate::tool::{ContactLaw, Kinematics, PinShape, Tool, ToolLoads};
use mca_core::prelude::*;
use mca_thermal::{Heat, HeatSettings, ThermalMaterial};

/// The two plates and the pin of the 2D scene (study A). Defaults are the published scene;
/// every value not published is marked.
#[derive(Clone, Debug, PartialEq)]
pub struct Plates {
    /// Length along the weld, x (m). Published "10 × 25 mm", ambiguous: read here as the whole
    /// two-plate system 25 mm along the weld by 10 mm across (default 25e-3).
    pub length: f64,
    /// Width across the weld of both plates together, y (m; default 10e-3).
    pub width: f64,
    /// Automaton size d (m). Not published; the quick profile uses 2.5e-4.
    pub spacing: f64,
    /// Pin diameter (m; 3e-3).
    pub pin_diameter: f64,
    /// Distance of the pin centre from the left face x = 0 (m; 8e-3).
    pub pin_start: f64,
    /// Bond the plates across the joint (default false: they only touch, and weld by
    /// micro-welding as they are stirred).
    pub bonded_joint: bool,
    /// Material of both plates (default D16 with plasticity, Drucker–Prager fracture
    /// σ_t = 800 MPa, σ_c = 700 MPa, and re-bonding at W_b = 50 MJ/m³).
    pub material: Material,
}

impl Default for Plates {
    fn default() -> Self {
        Plates {
            length: 25e-3,
            width: 10e-3,
            spacing: 2.5e-4,
            pin_diameter: 3e-3,
            pin_start: 8e-3,
            bonded_joint: false,
            material: Material::duralumin_d16_plastic()
                .with_fracture(Fracture::d16())
                .with_bond_energy(50e6),
        }
    }
}

impl Plates {
    /// Check the geometry: positive finite sizes, at least 8 automata across each plate, and a
    /// pin inside the plates, clear of their faces by two automata.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("plate length (m)", self.length),
            ("plate width (m)", self.width),
            ("automaton size d (m)", self.spacing),
            ("pin diameter (m)", self.pin_diameter),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(McaError::OutOfRange {
                    name,
                    value: v,
                    allowed: "finite and > 0",
                });
            }
        }
        if 0.5 * self.width < 8.0 * self.spacing {
            return Err(McaError::Invalid(format!(
                "each plate ({:.3e} m wide) must be at least 8 automata of {:.3e} m across",
                0.5 * self.width,
                self.spacing
            )));
        }
        let r = 0.5 * self.pin_diameter;
        let clear = r + 2.0 * self.spacing;
        if !(self.pin_start.is_finite()
            && self.pin_start >= clear
            && self.pin_start <= self.length - clear)
            || clear > 0.5 * self.width
        {
            return Err(McaError::Invalid(format!(
                "the pin (diameter {:.3e} m at x = {:.3e} m) must lie inside the plates \
                 ({:.3e} × {:.3e} m) at least two automata from every face, or it overlaps a \
                 held face",
                self.pin_diameter, self.pin_start, self.length, self.width
            )));
        }
        Ok(())
    }
}

/// Face groups of the workpiece (the automata within one row of each outer face).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Faces {
    /// x = 0 face (m), full height.
    pub left: GroupId,
    /// x = length face, full height.
    pub right: GroupId,
    /// y = −width/2 face, without the corners of `left`/`right`.
    pub bottom: GroupId,
    /// y = +width/2 face, without the corners.
    pub top: GroupId,
}

impl Faces {
    /// All four.
    pub fn all(&self) -> [GroupId; 4] {
        [self.left, self.right, self.bottom, self.top]
    }
}

/// The built 2D workpiece: the simulation, each automaton's plate of origin (0: y < 0, 1: y > 0)
/// and the face groups.
pub struct Workpiece {
    /// The simulation of both plates.
    pub sim: Simulation<D2>,
    /// Plate of origin per automaton (0: the y < 0 plate, 1: the y > 0 plate).
    pub plate: Vec<u8>,
    /// Face groups.
    pub faces: Faces,
    /// Pin centre at the start (m).
    pub pin_centre: [f64; 3],
}

/// Build the two plates of the 2D scene (plane strain, thickness h = d) with a hole for the pin.
pub fn two_plates_2d(plates: &Plates, settings: Settings) -> Result<Workpiece> {
    plates.validate()?;
    let d = plates.spacing;
    let row = 0.5 * 3f64.sqrt() * d;
    let (l, w) = (plates.length, plates.width);
    let r = 0.5 * plates.pin_diameter;
    let centre = [plates.pin_start, 0.0, 0.0];
    let mut b = SceneBuilder::<D2>::new();
    b.plane(PlaneMode::Strain, d)?;
    let m = b.material(plates.material.clone());
    // Rows at y = ±(k + 1/2)·row: the joint line falls between two rows, one neighbour
    // distance apart, so the plates touch without overlapping.
    let lattice = Lattice::new(Packing::Hexagonal, d)?.with_origin([0.0, 0.5 * row, 0.0]);
    let hole = Region::ball(centre, r + 0.5 * d);
    let lo = b.body(
        "plate y<0",
        &Region::rect(-0.01 * d, -0.5 * w, l, 0.0).minus(hole.clone()),
        &lattice,
        m,
    )?;
    let hi = b.body(
        "plate y>0",
        &Region::rect(-0.01 * d, 0.0, l, 0.5 * w).minus(hole),
        &lattice,
        m,
    )?;
    b.interface(
        lo,
        hi,
        if plates.bonded_joint {
            Interface::Bonded
        } else {
            Interface::Contact
        },
    );
    let edge = 0.8 * d;
    let faces = Faces {
        left: b.group("left", &Region::rect(-1.0, -1.0, edge, 1.0)),
        right: b.group(
            "right",
            &Region::rect(l - d - edge + 0.5 * d, -1.0, 1.0, 1.0),
        ),
        bottom: b.group(
            "bottom",
            &Region::rect(edge, -1.0, l - d - edge + 0.5 * d, -0.5 * w + row),
        ),
        top: b.group(
            "top",
            &Region::rect(edge, 0.5 * w - row, l - d - edge + 0.5 * d, 1.0),
        ),
    };
    let sim = Simulation::new(b.build()?, settings)?;
    let plate: Vec<u8> = (0..sim.len())
        .map(|i| if sim.body_of(i) == lo { 0 } else { 1 })
        .collect();
    // The plates must touch across the joint.
    let touching = sim
        .pairs()
        .iter()
        .any(|p| plate[p.i as usize] != plate[p.j as usize]);
    let near = (0..sim.len()).any(|i| {
        plate[i] == 0
            && (0..sim.len()).any(|j| {
                plate[j] == 1 && (sim.positions()[i] - sim.positions()[j]).norm() < 1.01 * d
            })
    });
    if !(touching || near) {
        return Err(McaError::Invalid(
            "the two plates do not touch across the joint line".into(),
        ));
    }
    Ok(Workpiece {
        sim,
        plate,
        faces,
        pin_centre: centre,
    })
}

/// The three-stage loading protocol of study A. Durations and the pre-compression are not
/// published.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Protocol {
    /// Stage 1: hydrostatic compression strain of the system by the faces (–; 1e-3).
    pub compression: f64,
    /// Stage 1 duration (s; 20 μs), the pin already rotating.
    pub compression_time: f64,
    /// Stage 2: faces held, relaxation towards equilibrium (s; 20 μs).
    pub hold_time: f64,
    /// Stage 3: pin travel along the weld (m; 2 mm in the quick profile).
    pub travel: f64,
}

impl Default for Protocol {
    fn default() -> Self {
        Protocol {
            compression: 1e-3,
            compression_time: 20e-6,
            hold_time: 20e-6,
            travel: 2e-3,
        }
    }
}

/// Stage of the protocol.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// Hydrostatic compression with the pin rotating.
    Compression,
    /// Faces held, relaxation.
    Hold,
    /// The pin travels.
    Welding,
    /// Travel complete.
    Done,
}

/// One sample of the welding record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Pin path S (m).
    pub path: f64,
    /// Bonded pairs.
    pub bonded: usize,
    /// Tool loads at that step.
    pub loads: ToolLoads,
    /// Peak temperature (K).
    pub t_max: f64,
    /// Kinetic over stored elastic energy (–): the quasi-static indicator under mass scaling.
    pub kinetic_ratio: f64,
}

/// A welding run: workpiece, tool, heat, protocol and the records.
pub struct Weld {
    /// The workpiece.
    pub work: Workpiece,
    /// The tool.
    pub tool: Tool<D2>,
    /// The heat model.
    pub heat: Heat<D2>,
    /// The protocol.
    pub protocol: Protocol,
    /// Integral displacement over the welding stage (m).
    pub path: PathIntegrator,
    /// `N_l(S)`.
    pub bonds: BondSeries,
    /// Samples over the welding stage.
    pub samples: Vec<Sample>,
    /// Turn half of the slip work at the pin surface into heat of the automata (default false:
    /// in study A the only heat source is plastic work).
    pub tool_friction_heat: bool,
    stage: Stage,
    stage_end: f64,
    weld_start: f64,
    v_trans: f64,
}

impl Weld {
    /// Set up a run: the workpiece, a disc pin at its hole rotating at `omega` (rad/s) that will
    /// travel at `v_trans` (m/s, with optional ultrasonic vibration) once stages 1–2 are over,
    /// and the heat model (D16 handbook values; `heat` settings).
    pub fn new(
        work: Workpiece,
        plates: &Plates,
        mut kin: Kinematics,
        law: ContactLaw,
        protocol: Protocol,
        heat: HeatSettings,
    ) -> Result<Self> {
        kin.validate()?;
        if !(kin.v_trans.is_finite() && kin.v_trans > 0.0) {
            return Err(McaError::OutOfRange {
                name: "welding speed V_trans (m/s)",
                value: kin.v_trans,
                allowed: "finite and > 0",
            });
        }
        for (name, v) in [
            ("stage 1 compression strain", protocol.compression),
            ("stage 1 duration (s)", protocol.compression_time),
            ("stage 2 duration (s)", protocol.hold_time),
            ("pin travel (m)", protocol.travel),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(McaError::OutOfRange {
                    name,
                    value: v,
                    allowed: "finite and ≥ 0",
                });
            }
        }
        if protocol.travel > plates.length - plates.pin_start - 0.5 * plates.pin_diameter {
            return Err(McaError::Invalid(format!(
                "a travel of {:.3e} m takes the pin out of the plates (it starts {:.3e} m from \
                 the left of a {:.3e} m plate)",
                protocol.travel, plates.pin_start, plates.length
            )));
        }
        let v_trans = kin.v_trans;
        kin.start = f64::INFINITY;
        let tool = Tool::new(
            &work.sim,
            PinShape::disc(plates.pin_diameter),
            work.pin_centre,
            kin,
            law,
        )?;
        tool.check_clear_of(&work.sim, &work.faces.all())?;
        let mut work = work;
        let n = work.sim.len();
        let heat = Heat::new(&mut work.sim, &[ThermalMaterial::d16()], heat)?;
        let mut w = Weld {
            work,
            tool,
            heat,
            protocol,
            path: PathIntegrator::new(n),
            bonds: BondSeries::new(),
            samples: Vec::new(),
            tool_friction_heat: false,
            stage: Stage::Compression,
            stage_end: protocol.compression_time,
            weld_start: f64::INFINITY,
            v_trans,
        };
        w.start_compression()?;
        Ok(w)
    }

    fn start_compression(&mut self) -> Result<()> {
        let sim = &mut self.work.sim;
        let f = self.work.faces;
        let t = self.protocol.compression_time.max(sim.dt());
        let x: Vec<[f64; 3]> = sim.positions().iter().map(D2::to3).collect();
        let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
        for p in &x {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let half = [0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1])];
        let rate = self.protocol.compression / t;
        let mv = |vx: f64, vy: f64| Motion {
            velocity: D2::vec([vx, vy, 0.0]),
            angular_velocity: Default::default(),
            center: D2::zero(),
        };
        sim.prescribe(f.left, mv(rate * half[0], 0.0))?;
        sim.prescribe(f.right, mv(-rate * half[0], 0.0))?;
        sim.prescribe(f.bottom, mv(0.0, rate * half[1]))?;
        sim.prescribe(f.top, mv(0.0, -rate * half[1]))?;
        Ok(())
    }

    /// The current stage.
    pub fn stage(&self) -> Stage {
        self.stage
    }

    /// Total steps the protocol takes (an estimate for progress bars).
    pub fn total_steps(&self) -> u64 {
        let t = self.protocol.compression_time
            + self.protocol.hold_time
            + self.protocol.travel / self.v_trans;
        (t / self.work.sim.dt()).ceil() as u64
    }

    /// Time the welding stage started (s; infinite before).
    pub fn weld_start(&self) -> f64 {
        self.weld_start
    }

    /// Pin path S so far (m).
    pub fn pin_path(&self) -> f64 {
        self.tool.kinematics().path(self.work.sim.time())
    }

    /// One mechanical step with the tool, heat coupling and records; moves through the stages.
    pub fn step(&mut self) -> Result<Stage> {
        if self.stage == Stage::Done {
            return Ok(Stage::Done);
        }
        let sim = &mut self.work.sim;
        self.tool.step(sim)?;
        let q = self.tool.take_heat();
        if self.tool_friction_heat {
            self.heat.add_heat(&q)?;
        }
        self.heat.couple(sim)?;
        let t = sim.time();
        if self.stage == Stage::Welding {
            self.path
                .add(
                    &sim.velocities()
                        .iter()
                        .map(|v| [v[0], v[1]])
                        .collect::<Vec<_>>(),
                    sim.dt(),
                )
                .map_err(|e| McaError::Invalid(e.to_string()))?;
        }
        if t >= self.stage_end {
            match self.stage {
                Stage::Compression => {
                    for g in self.work.faces.all() {
                        sim.fix(g)?;
                    }
                    self.stage = Stage::Hold;
                    self.stage_end = t + self.protocol.hold_time;
                }
                Stage::Hold => {
                    let mut kin = *self.tool.kinematics();
                    kin.start = t;
                    kin.v_trans = self.v_trans;
                    self.tool.set_kinematics(t, kin)?;
                    self.stage = Stage::Welding;
                    self.weld_start = t;
                    self.stage_end = t + self.protocol.travel / self.v_trans;
                }
                Stage::Welding => {
                    self.heat.flush(sim)?;
                    self.stage = Stage::Done;
                }
                Stage::Done => {}
            }
        }
        Ok(self.stage)
    }

    /// Record a sample of `N_l(S)`, the loads, the peak temperature and the energy ratio.
    pub fn record(&mut self) -> Result<()> {
        let sim = &self.work.sim;
        let s = self.pin_path();
        let bonded = sim.bonded_count();
        self.bonds
            .push(s, bonded as f64)
            .map_err(|e| McaError::Invalid(e.to_string()))?;
        let e = sim.energy();
        let t_max = self
            .heat
            .temperatures()
            .iter()
            .cloned()
            .fold(f64::MIN, f64::max);
        self.samples.push(Sample {
            path: s,
            bonded,
            loads: self.tool.loads(),
            t_max,
            kinetic_ratio: if e.stored > 0.0 {
                e.kinetic / e.stored
            } else {
                f64::INFINITY
            },
        });
        Ok(())
    }
}
