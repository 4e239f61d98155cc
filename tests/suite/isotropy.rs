//! E3: the uniaxial-stress test loaded along different lattice directions gives the same E
//! (3D fcc [100], [110], [111]; 2D hexagonal 0°, 13.9° (the lattice direction nearest 15° with a
//! short period, (3a₁ + a₂)) and 30°), within 1 %.
use crate::common;
use mca::prelude::*;

const D: f64 = 1e-3;

fn check<Dm: Dim>(label: &str, lat: Lattice, length: f64, e_target: f64, m: &Material) -> f64 {
    let r = common::uniaxial::<Dm>(m.clone(), lat, length, 13.0 * D, PlaneMode::Stress, 1e-4);
    let err = r.e_interior / e_target - 1.0;
    println!(
        "E3 {} {label}: N = {}, interior E = {:.4} GPa ({:+.3} %), ν = {:.4}, block-level E = {:.4} GPa",
        common::name::<Dm>(), r.n, r.e_interior / 1e9, 100.0 * err, r.nu_interior, r.e_block / 1e9
    );
    err
}

#[test]
fn d3_directions() {
    let m = Material::duralumin_d16();
    let e = m.young();
    let base = Lattice::new(Packing::Fcc, D).unwrap();
    let a = 2f64.sqrt() * D;
    let cases = [
        ("[100]", base.clone(), 2.0 * a),
        (
            "[110]",
            base.clone()
                .oriented_3d([1.0, 1.0, 0.0], [-1.0, 1.0, 0.0])
                .unwrap(),
            3.0 * D,
        ),
        (
            "[111]",
            base.clone()
                .oriented_3d([1.0, 1.0, 1.0], [-1.0, 1.0, 0.0])
                .unwrap(),
            2.0 * 6f64.sqrt() * D,
        ),
    ];
    for (label, lat, len) in cases {
        let err = check::<D3>(label, lat, len, e, &m);
        assert!(err.abs() < 0.01, "{label}: {err}");
    }
}

#[test]
fn d2_directions() {
    let m = Material::duralumin_d16();
    let e = m.young();
    let base = Lattice::new(Packing::Hexagonal, D).unwrap();
    let cases = [
        ("0°", base.clone(), 4.0 * D),
        (
            "13.9°",
            base.clone().rotated_2d(-(3f64.sqrt() / 2.0 / 3.5).atan()),
            13f64.sqrt() * D,
        ),
        (
            "30°",
            base.clone().rotated_2d(-std::f64::consts::PI / 6.0),
            2.0 * 3f64.sqrt() * D,
        ),
    ];
    for (label, lat, len) in cases {
        let err = check::<D2>(label, lat, len, e, &m);
        assert!(err.abs() < 0.01, "{label}: {err}");
    }
}
