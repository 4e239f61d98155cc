//! E7: with internal forces only, linear momentum is conserved to round-off.
use crate::common;
use mca::prelude::*;

fn case<D: Dim>() {
    let d = 1e-3;
    let packing = common::packing::<D>();
    let n = if D::N == 2 {
        [10.0, 10.0, 1.0]
    } else {
        [5.0, 5.0, 5.0]
    };
    let mut sim = Simulation::new(
        common::block::<D>(Material::duralumin_d16(), packing, d, n)
            .build()
            .unwrap(),
        Settings::default(),
    )
    .unwrap();
    let mut s = 7u64;
    let mut rnd = || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut scale = 0.0;
    for i in 0..sim.len() {
        let v = D::vec([rnd(), rnd(), rnd()]);
        scale += sim.masses()[i] * v.norm2().sqrt();
        sim.set_velocity(i, v).unwrap();
        sim.set_angular_velocity(i, D::ang([100.0 * rnd(), 100.0 * rnd(), 100.0 * rnd()]))
            .unwrap();
    }
    let p0 = sim.momentum();
    sim.run_steps(2000).unwrap();
    let dp = (sim.momentum() - p0).norm2().sqrt() / scale;
    println!(
        "E7 {}: N = {}, 2000 steps, |Δp|/Σm|v| = {dp:.2e}",
        common::name::<D>(),
        sim.len()
    );
    assert!(dp < 1e-13, "{dp}");
}

#[test]
fn d2() {
    case::<D2>();
}
#[test]
fn d3() {
    case::<D3>();
}
