//! VTK XML output that ParaView opens: one `.vtu` unstructured grid per frame (automata as
//! vertices, optionally bonds as lines) and a `.pvd` collection indexing the frames by time.
//!
//! Point data written: `velocity` (m/s), `displacement` (m), `angular_velocity` (rad/s),
//! `stress` (Pa, 6 components xx yy zz xy yz xz), `mean_stress` (Pa), `von_mises` (Pa),
//! `body` (id), `bonds` (bonded pairs of the automaton), `diameter` (m), and with plasticity
//! `plastic_strain` and `plastic_work` (J/m³). Cell data on bond lines:
//! `normal_stress` (Pa), `shear_stress` (Pa).

use crate::dim::{Dim, Linear};
use crate::error::{McaError, Result};
use crate::simulation::Simulation;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn io_err(p: &Path, e: std::io::Error) -> McaError {
    McaError::Io {
        path: p.display().to_string(),
        message: e.to_string(),
    }
}

pub use crate::checkpoint::write_atomic;

fn data_array(out: &mut String, name: &str, comps: usize, values: impl Iterator<Item = f64>) {
    let _ = write!(
        out,
        "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"ascii\">"
    );
    for v in values {
        let _ = write!(out, "{v:e} ");
    }
    out.push_str("</DataArray>\n");
}

/// Render the current state of `sim` as a VTK XML unstructured grid (text).
pub fn vtu_string<D: Dim>(sim: &Simulation<D>, with_bonds: bool) -> String {
    vtu_string_with(sim, with_bonds, &[])
}

/// [`vtu_string`] with extra point fields `(name, one value per automaton)` — temperature (K),
/// integral displacement (m), whatever a scene adds. Fields of the wrong length are skipped.
pub fn vtu_string_with<D: Dim>(
    sim: &Simulation<D>,
    with_bonds: bool,
    extra: &[(&str, &[f64])],
) -> String {
    let n = sim.len();
    let bonds: Vec<_> = if with_bonds {
        sim.pairs().iter().filter(|p| p.is_bonded()).collect()
    } else {
        Vec::new()
    };
    let ncell = n + bonds.len();
    let mut s = String::with_capacity(n * 300);
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n");
    let _ = writeln!(
        s,
        "<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{ncell}\">"
    );
    s.push_str("<Points>\n");
    data_array(
        &mut s,
        "Points",
        3,
        sim.positions().iter().flat_map(|x| D::to3(x)),
    );
    s.push_str("</Points>\n<PointData Scalars=\"von_mises\" Vectors=\"velocity\">\n");
    data_array(
        &mut s,
        "velocity",
        3,
        sim.velocities().iter().flat_map(|v| D::to3(v)),
    );
    data_array(
        &mut s,
        "displacement",
        3,
        sim.positions()
            .iter()
            .zip(sim.reference_positions())
            .flat_map(|(x, x0)| D::to3(&(*x - *x0))),
    );
    data_array(
        &mut s,
        "angular_velocity",
        3,
        sim.angular_velocities().iter().flat_map(|w| D::ang3(w)),
    );
    data_array(
        &mut s,
        "stress",
        6,
        sim.stresses().iter().flat_map(|t| t.to_array()),
    );
    data_array(&mut s, "mean_stress", 1, (0..n).map(|i| sim.mean_stress(i)));
    data_array(&mut s, "von_mises", 1, (0..n).map(|i| sim.von_mises(i)));
    data_array(&mut s, "body", 1, (0..n).map(|i| sim.body_of(i).0 as f64));
    // Which automaton of the scene each point is: points keep it when the simulation renumbers
    // them (Simulation::reorder), so a ParaView filter can follow one automaton through a series.
    data_array(
        &mut s,
        "scene_index",
        1,
        sim.scene_indices().iter().map(|&k| k as f64),
    );
    data_array(
        &mut s,
        "bonds",
        1,
        sim.bond_counts().into_iter().map(|c| c as f64),
    );
    data_array(&mut s, "diameter", 1, sim.diameters().iter().cloned());
    if !sim.plastic_strain().is_empty() {
        data_array(
            &mut s,
            "plastic_strain",
            1,
            sim.plastic_strain().iter().cloned(),
        );
        data_array(
            &mut s,
            "plastic_work",
            1,
            sim.plastic_work_density().iter().cloned(),
        );
    }
    for (name, values) in extra {
        if values.len() == n {
            data_array(&mut s, name, 1, values.iter().cloned());
        }
    }
    s.push_str("</PointData>\n<CellData>\n");
    data_array(
        &mut s,
        "normal_stress",
        1,
        (0..n)
            .map(|_| 0.0)
            .chain(bonds.iter().map(|p| p.sigma_mean())),
    );
    data_array(
        &mut s,
        "shear_stress",
        1,
        (0..n)
            .map(|_| 0.0)
            .chain(bonds.iter().map(|p| p.tau_mean().norm2().sqrt())),
    );
    s.push_str(
        "</CellData>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">",
    );
    for i in 0..n {
        let _ = write!(s, "{i} ");
    }
    for p in &bonds {
        let _ = write!(s, "{} {} ", p.i, p.j);
    }
    s.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">");
    for i in 0..n {
        let _ = write!(s, "{} ", i + 1);
    }
    for (k, _) in bonds.iter().enumerate() {
        let _ = write!(s, "{} ", n + 2 * (k + 1));
    }
    s.push_str("</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">");
    for _ in 0..n {
        s.push_str("1 ");
    }
    for _ in &bonds {
        s.push_str("3 ");
    }
    s.push_str("</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    s
}

/// A series of VTK frames in a folder, indexed by a `.pvd` file rewritten after every frame.
pub struct VtkSeries {
    dir: PathBuf,
    name: String,
    frames: Vec<(f64, String)>,
    with_bonds: bool,
}

impl VtkSeries {
    /// A series `name` in folder `dir` (created if missing). `with_bonds` writes bonds as lines.
    pub fn new(dir: impl AsRef<Path>, name: &str, with_bonds: bool) -> Result<Self> {
        let dir = dir.as_ref().to_path_buf();
        std::fs::create_dir_all(&dir).map_err(|e| io_err(&dir, e))?;
        Ok(VtkSeries {
            dir,
            name: name.to_string(),
            frames: Vec::new(),
            with_bonds,
        })
    }
    /// Write the current state as the next frame; returns the path of the `.vtu`.
    pub fn write<D: Dim>(&mut self, sim: &Simulation<D>) -> Result<PathBuf> {
        self.write_with(sim, &[])
    }

    /// Write a frame with extra point fields (see [`vtu_string_with`]).
    pub fn write_with<D: Dim>(
        &mut self,
        sim: &Simulation<D>,
        extra: &[(&str, &[f64])],
    ) -> Result<PathBuf> {
        let file = format!("{}_{:05}.vtu", self.name, self.frames.len());
        let path = self.dir.join(&file);
        write_atomic(
            &path,
            vtu_string_with(sim, self.with_bonds, extra).as_bytes(),
        )?;
        self.frames.push((sim.time(), file));
        let mut pvd = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\">\n<Collection>\n");
        for (t, f) in &self.frames {
            let _ = writeln!(pvd, "<DataSet timestep=\"{t:e}\" part=\"0\" file=\"{f}\"/>");
        }
        pvd.push_str("</Collection>\n</VTKFile>\n");
        write_atomic(&self.dir.join(format!("{}.pvd", self.name)), pvd.as_bytes())?;
        Ok(path)
    }
}

/// The series' folder, name, frames written and bond setting, so a resumed run continues the
/// numbering and the `.pvd` index where its checkpoint left them.
impl crate::checkpoint::Codec for VtkSeries {
    fn put(&self, w: &mut crate::checkpoint::Writer) {
        self.dir.display().to_string().put(w);
        self.name.put(w);
        self.frames.put(w);
        self.with_bonds.put(w);
    }
    fn get(r: &mut crate::checkpoint::Reader<'_>) -> Result<Self> {
        use crate::checkpoint::Codec;
        let dir: String = Codec::get(r)?;
        Ok(VtkSeries {
            dir: PathBuf::from(dir),
            name: Codec::get(r)?,
            frames: Codec::get(r)?,
            with_bonds: Codec::get(r)?,
        })
    }
}
