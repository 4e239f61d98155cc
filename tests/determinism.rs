//! N3: the same scene gives bitwise the same state for 1, 2 and 4 threads (two bodies in
//! contact, pulled apart and pushed together, so contacts open and close).
mod common;
use mca::prelude::*;

fn run<D: Dim>(par: Parallelism) -> (Vec<D::Vector>, Vec<Sym3>, f64) {
    let d = 1e-3;
    let packing = common::packing::<D>();
    let mut b = SceneBuilder::<D>::new();
    let m = b.material(Material::duralumin_d16());
    let lat = Lattice::new(packing, d).unwrap();
    b.body("a", &Region::cuboid([0.0; 3], [6e-3, 6e-3, 4e-3]), &lat, m)
        .unwrap();
    b.body(
        "b",
        &Region::cuboid([6e-3, 0.0, 0.0], [12e-3, 6e-3, 4e-3]),
        &lat,
        m,
    )
    .unwrap();
    let left = b.group("left", &Region::cuboid([-1.0; 3], [0.5e-3, 1.0, 1.0]));
    let right = b.group("right", &Region::cuboid([11.0e-3, -1.0, -1.0], [1.0; 3]));
    let mut sim = Simulation::new(
        b.build().unwrap(),
        Settings {
            parallelism: par,
            ..Settings::default()
        },
    )
    .unwrap();
    sim.fix(left).unwrap();
    sim.prescribe(
        right,
        Motion {
            velocity: D::vec([-2.0, 0.3, 0.1]),
            angular_velocity: D::Angular::default(),
            center: D::zero(),
        },
    )
    .unwrap();
    sim.run_steps(500).unwrap();
    sim.prescribe(
        right,
        Motion {
            velocity: D::vec([1.0, 0.0, 0.0]),
            angular_velocity: D::Angular::default(),
            center: D::zero(),
        },
    )
    .unwrap();
    sim.run_steps(500).unwrap();
    (
        sim.positions().to_vec(),
        sim.stresses().to_vec(),
        sim.energy().stored,
    )
}

fn case<D: Dim>() {
    let a = run::<D>(Parallelism::Sequential);
    for t in [1, 2, 4] {
        let b = run::<D>(Parallelism::Threads(t));
        assert!(a.0 == b.0, "positions differ with {t} threads");
        assert!(a.1 == b.1, "stresses differ with {t} threads");
        assert_eq!(a.2.to_bits(), b.2.to_bits());
    }
    println!(
        "N3 {}: 1000 steps bitwise identical for sequential, 1, 2 and 4 threads",
        common::name::<D>()
    );
}

#[test]
fn d2() {
    case::<D2>();
}
#[test]
fn d3() {
    case::<D3>();
}
