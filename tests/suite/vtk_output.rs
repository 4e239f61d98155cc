//! VTK output is read back by an independent reader (meshio, the Python library ParaView users
//! script with) and gives the simulation's own numbers: point count, bonds as lines, positions,
//! stress and von Mises fields, bond counts, body ids, and the `.pvd` time index.
use crate::common;
use mca::output::vtk::VtkSeries;
use mca::prelude::*;
use std::process::Command;

fn case<D: Dim>() {
    let d = 1e-3;
    let packing = common::packing::<D>();
    let mut b = SceneBuilder::<D>::new();
    let m = b.material(Material::duralumin_d16());
    let lat = Lattice::new(packing, d).unwrap();
    let l = b
        .body(
            "left",
            &Region::cuboid([0.0; 3], [3e-3, 4e-3, 3e-3]),
            &lat,
            m,
        )
        .unwrap();
    let r = b
        .body(
            "right",
            &Region::cuboid([3e-3, 0.0, 0.0], [6e-3, 4e-3, 3e-3]),
            &lat,
            m,
        )
        .unwrap();
    b.interface(l, r, Interface::Bonded);
    let mut sim = Simulation::new(b.build().unwrap(), Settings::default()).unwrap();
    for i in 0..sim.len() {
        let x = D::to3(&sim.positions()[i]);
        sim.set_velocity(i, D::vec([x[0] * 100.0, 0.0, 0.0]))
            .unwrap();
    }
    let dir = std::env::temp_dir().join(format!(
        "mca_vtk_{}_{}",
        common::name::<D>(),
        std::process::id()
    ));
    let mut series = VtkSeries::new(&dir, "state", true).unwrap();
    series.write(&sim).unwrap();
    sim.run_steps(20).unwrap();
    // Renumbered backwards before the second frame: each point carries its scene index.
    let n = sim.len() as u32;
    sim.permute(&mca::Permutation::from_order((0..n).rev().collect()).unwrap())
        .unwrap();
    series.write(&sim).unwrap();
    let out = Command::new("python3")
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/vtk_readback.py"
        ))
        .arg(dir.join("state.pvd"))
        .output();
    let out = match out {
        Ok(o) if o.status.success() => String::from_utf8(o.stdout).unwrap(),
        Ok(o) => {
            let err = String::from_utf8_lossy(&o.stderr);
            if std::env::var("CI").is_err() && err.contains("No module named 'meshio'") {
                eprintln!("SKIPPED: meshio is not installed (pip install meshio); CI installs it");
                return;
            }
            panic!("independent reader failed: {err}");
        }
        Err(e) => panic!("python3 not available: {e}"),
    };
    let get = |k: &str| -> f64 {
        out.lines()
            .find_map(|l| l.strip_prefix(&format!("{k} ")))
            .unwrap_or_else(|| panic!("{k} missing in {out}"))
            .parse()
            .unwrap()
    };
    let n = sim.len() as f64;
    let x_sum: f64 = sim.positions().iter().map(|p| p[0]).sum();
    let vm: f64 = (0..sim.len()).map(|i| sim.von_mises(i)).sum();
    let sxx: f64 = sim.stresses().iter().map(|s| s.xx).sum();
    println!(
        "VTK {}: meshio read {} points, {} lines, von Mises sum {:.6e} Pa (simulation {vm:.6e})",
        common::name::<D>(),
        get("points"),
        get("lines"),
        get("von_mises_sum")
    );
    assert_eq!(get("frames"), 2.0);
    assert!((get("time") - sim.time()).abs() <= 1e-6 * sim.time());
    assert_eq!(get("points"), n);
    assert_eq!(get("vertices"), n);
    assert_eq!(get("lines"), sim.bonded_count() as f64);
    assert!((get("x_sum") - x_sum).abs() <= 1e-9 * x_sum.abs());
    assert!(vm > 0.0 && (get("von_mises_sum") - vm).abs() <= 1e-9 * vm);
    assert!((get("stress_xx_sum") - sxx).abs() <= 1e-9 * sxx.abs());
    assert_eq!(get("bonds_sum"), 2.0 * sim.bonded_count() as f64);
    assert_eq!(get("body_max"), 1.0);
    assert_eq!(get("scene_index_first"), n - 1.0);
    assert_eq!(get("scene_index_sum"), n * (n - 1.0) / 2.0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn d2() {
    case::<D2>();
}
#[test]
fn d3() {
    case::<D3>();
}
