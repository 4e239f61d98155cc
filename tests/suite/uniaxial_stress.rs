//! E2: uniaxial stress in a bar periodic along the load and free laterally: E and ν of the
//! interior match the input for ν ∈ {0, 0.2, 0.32, 0.45} within 1 % (2D plane strain: the
//! in-plane E/(1−ν²), ν/(1−ν); plane stress: E, ν). The block-level E from the transmitted force
//! is reported (no surface correction: the surface automata miss faces).
use crate::common;
use mca::prelude::*;

fn case<D: Dim>(plane: PlaneMode) {
    let d = 1e-3;
    let e = 72e9;
    let packing = common::packing::<D>();
    let lat = Lattice::new(packing, d).unwrap();
    let period = packing.cell_periods(d)[0];
    let reps = if D::N == 2 { 4.0 } else { 2.0 };
    let mut worst: f64 = 0.0;
    for nu in [0.0, 0.2, 0.32, 0.45] {
        let m = Material::from_e_nu("m", e, nu, 2780.0).unwrap();
        let r = common::uniaxial::<D>(m, lat.clone(), reps * period, 13.0 * d, plane, 1e-4);
        let (et, nut) = common::effective_e_nu::<D>(e, nu, plane);
        let ee = r.e_interior / et - 1.0;
        let en = r.nu_interior - nut;
        println!(
            "E2 {} {plane:?} ν = {nu}: N = {}, interior E = {:.4} GPa (target {:.4}, error {:+.3} %), \
             ν = {:.4} (target {:.4}, error {:+.4}), block-level E = {:.4} GPa ({:+.2} %)",
            common::name::<D>(), r.n, r.e_interior / 1e9, et / 1e9, 100.0 * ee, r.nu_interior, nut, en,
            r.e_block / 1e9, 100.0 * (r.e_block / et - 1.0)
        );
        worst = worst
            .max(ee.abs())
            .max((en / nut.max(0.01)).abs().min(en.abs() / 0.01));
        assert!(ee.abs() < 0.01, "E error {ee}");
        assert!(en.abs() < 0.01 * nut.max(0.1), "ν error {en}");
    }
    println!(
        "E2 {} {plane:?}: worst relative error {worst:.2e}",
        common::name::<D>()
    );
}

#[test]
fn d2_plane_strain() {
    case::<D2>(PlaneMode::Strain);
}
#[test]
fn d2_plane_stress() {
    case::<D2>(PlaneMode::Stress);
}
#[test]
fn d3() {
    case::<D3>(PlaneMode::Strain);
}
