//! E4: a longitudinal standing wave in a confined bar (periodic in every direction: uniaxial
//! strain) oscillates at `ω = c_p k`, `c_p = √((K + 4G/3)/ρ)`: within 2 % at ≥ 20 automata a
//! wavelength, with an error that falls as `(d/λ)²`.
mod common;
use mca::prelude::*;

/// Measured wave speed (m/s) for a wavelength of `cells` lattice periods along x.
fn wave_speed<D: Dim>(m: &Material, cells: usize) -> (f64, f64) {
    let d = 1e-3;
    let packing = common::packing::<D>();
    let per = packing.cell_periods(d);
    let lambda = per[0] * cells as f64;
    let mut b = SceneBuilder::<D>::new();
    b.periodic(0, 0.0, lambda).unwrap();
    b.periodic(1, 0.0, 2.0 * per[1]).unwrap();
    if D::N == 3 {
        b.periodic(2, 0.0, 2.0 * per[2]).unwrap();
    }
    let id = b.material(m.clone());
    let lat = Lattice::new(packing, d).unwrap();
    b.body(
        "bar",
        &Region::cuboid([-d; 3], [lambda + d, 3.0 * per[1], 3.0 * per[2] + d]),
        &lat,
        id,
    )
    .unwrap();
    let mut sim = Simulation::new(b.build().unwrap(), Settings::default()).unwrap();
    let k = 2.0 * std::f64::consts::PI / lambda;
    let amp = 1e-3;
    let x0: Vec<f64> = sim.positions().iter().map(|p| p[0]).collect();
    for i in 0..sim.len() {
        let mut v = D::zero();
        v[0] = amp * (k * x0[i]).sin();
        sim.set_velocity(i, v).unwrap();
    }
    let mode = |sim: &Simulation<D>| -> f64 {
        sim.velocities()
            .iter()
            .zip(&x0)
            .map(|(v, x)| v[0] * (k * x).sin())
            .sum()
    };
    let mut prev = mode(&sim);
    let mut crossings = Vec::new();
    while crossings.len() < 5 {
        let t0 = sim.time();
        sim.step().unwrap();
        let a = mode(&sim);
        if a.signum() != prev.signum() {
            crossings.push(t0 + sim.dt() * prev / (prev - a));
        }
        prev = a;
    }
    let period = (crossings[4] - crossings[0]) / 2.0;
    let c = 2.0 * std::f64::consts::PI / period / k;
    (c, lambda / d)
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
