//! E6: free undamped vibration of a bonded block for 1e5 steps: the energy ledger closes,
//! external work = kinetic + stored elastic, to 1e-3 of the work (the stored energy is
//! accumulated independently from the pair forces, so this checks the law and the integrator).
use crate::common;
use mca::prelude::*;

fn case<D: Dim>() {
    let d = 1e-3;
    let m = Material::duralumin_d16();
    let packing = common::packing::<D>();
    let n = if D::N == 2 {
        [8.0, 8.0, 1.0]
    } else {
        [4.0, 4.0, 4.0]
    };
    let mut sim = Simulation::new(
        common::block::<D>(m, packing, d, n).build().unwrap(),
        Settings::default(),
    )
    .unwrap();
    let l = n[0] * d;
    for i in 0..sim.len() {
        let x = D::to3(&sim.positions()[i]);
        let v = D::vec([
            0.5 * (std::f64::consts::PI * x[0] / l).sin(),
            0.3 * (std::f64::consts::PI * x[0] / l).cos() * (x[1] / l),
            0.2 * (x[0] / l - 0.5),
        ]);
        sim.set_velocity(i, v).unwrap();
        sim.set_angular_velocity(i, D::ang([30.0, -20.0, 50.0 * (x[1] / l - 0.5)]))
            .unwrap();
    }
    let w = sim.energy().external;
    let mut worst: f64 = 0.0;
    let mut min_ke = f64::MAX;
    for _ in 0..1000 {
        sim.run_steps(100).unwrap();
        let e = sim.energy();
        worst = worst.max(e.imbalance().abs() / w);
        min_ke = min_ke.min(e.kinetic / w);
    }
    let e = sim.energy();
    println!(
        "E6 {}: N = {}, {} steps: W = {w:.4e} J, kinetic {:.4e} J, stored {:.4e} J, max |imbalance|/W = {worst:.2e} (kinetic fell to {:.2} of W)",
        common::name::<D>(), sim.len(), sim.steps(), e.kinetic, e.stored, min_ke
    );
    assert_eq!(sim.steps(), 100_000);
    // Energy really went back and forth between the accounts.
    assert!(min_ke < 0.9);
    assert!(worst < 1e-3, "{worst}");
}

#[test]
fn d2() {
    case::<D2>();
}
#[test]
fn d3() {
    case::<D3>();
}
