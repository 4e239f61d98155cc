//! E4: a longitudinal standing wave in a confined bar (periodic in every direction: uniaxial
//! strain) oscillates at `ω = c_p k`, `c_p = √((K + 4G/3)/ρ)`: within 2 % at ≥ 20 automata a
//! wavelength, with an error that falls as `(d/λ)²`.
use crate::common;
use mca::prelude::*;

use mca_fixtures::experiments::{confined_wave_speed, standing_wave};

/// Measured wave speed (m/s) for a wavelength of `cells` lattice periods along x.
fn wave_speed<D: Dim>(m: &Material, cells: usize) -> (f64, f64) {
    confined_wave_speed::<D>(m, 1e-3, cells, Settings::default()).unwrap()
}

fn case<D: Dim>() {
    let m = Material::duralumin_d16();
    let cp = m.c_p();
    let base = if D::N == 2 { 20 } else { 15 };
    let (c1, l1) = wave_speed::<D>(&m, base);
    let (c2, l2) = wave_speed::<D>(&m, 2 * base);
    let (e1, e2) = (c1 / cp - 1.0, c2 / cp - 1.0);
    let order = (e1.abs() / e2.abs()).ln() / (l2 / l1).ln();
    println!(
        "E4 {}: c_p = {cp:.2} m/s; λ = {l1:.1} d: c = {c1:.2} m/s ({:+.3} %); λ = {l2:.1} d: c = {c2:.2} m/s ({:+.3} %); observed order {order:.2}",
        common::name::<D>(), 100.0 * e1, 100.0 * e2
    );
    assert!(e1.abs() < 0.02 && e2.abs() < 0.02);
    assert!(order > 1.7 && order < 2.3, "order {order}");
}

#[test]
fn d2() {
    case::<D2>();
}
#[test]
fn d3() {
    case::<D3>();
}

/// The free thin bar: periodic along x only, free laterally; a long wavelength against the width.
fn free_bar_speed<D: Dim>(width_d: f64, cells: usize) -> (f64, f64) {
    let d = 1e-3;
    let packing = common::packing::<D>();
    let per = packing.cell_periods(d);
    let lambda = per[0] * cells as f64;
    let mut b = SceneBuilder::<D>::new();
    if D::N == 2 {
        b.plane(PlaneMode::Stress, d).unwrap();
    }
    b.periodic(0, 0.0, lambda).unwrap();
    let m = Material::duralumin_d16();
    let c0 = (m.young() / m.density).sqrt();
    let id = b.material(m);
    let w = width_d * d;
    let lat = Lattice {
        origin: [0.0, 0.37 * d, 0.41 * d],
        ..Lattice::new(packing, d).unwrap()
    };
    b.body(
        "bar",
        &Region::cuboid([-d, 0.0, 0.0], [lambda + d, w, w]),
        &lat,
        id,
    )
    .unwrap();
    let mut sim = Simulation::new(b.build().unwrap(), Settings::default()).unwrap();
    (standing_wave(&mut sim, lambda).unwrap(), c0)
}

/// E4, free thin bar: `√(E/ρ)` within 2 % in 2D plane stress (strip 13 d wide, λ = 200 d). In 3D
/// the same bar is printed, not asserted: with no surface correction its block-level E is 5.6 %
/// low (E2), so its rod speed is about 3 % low — reported as a gap in docs/validation.md.
#[test]
fn free_thin_bar() {
    let (c2, c0) = free_bar_speed::<D2>(13.0, 200);
    println!(
        "E4 free bar 2D (13 d wide, λ = 200 d): c = {c2:.1} m/s, √(E/ρ) = {c0:.1} m/s ({:+.2} %)",
        100.0 * (c2 / c0 - 1.0)
    );
    let (c3, _) = free_bar_speed::<D3>(9.0, 100);
    println!("E4 free bar 3D (9 d wide, λ = 141 d): c = {c3:.1} m/s ({:+.2} %) [not asserted: surface softening]", 100.0 * (c3 / c0 - 1.0));
    assert!((c2 / c0 - 1.0).abs() < 0.02);
}
