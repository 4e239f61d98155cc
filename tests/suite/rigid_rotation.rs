//! E5: objectivity. A bonded block whose positions and spins are prescribed as a rigid rotation
//! at tool speed (ω = 1600π rad/s) about a skew axis stays stress-free (σ_int < 1e-6 G over
//! several revolutions), and a pre-stressed block turned the same way carries its stress rotated
//! with it (within 1e-5 of the stress).
use crate::common;
use mca::prelude::*;

const OMEGA: f64 = 1600.0 * std::f64::consts::PI;

fn setup<D: Dim>() -> (Simulation<D>, GroupId) {
    let d = 1e-3;
    let m = Material::duralumin_d16();
    let packing = common::packing::<D>();
    let crit = mca::lattice_critical_step::<D>(&m, packing, d, PlaneMode::Strain, true).unwrap();
    let mut b = common::block::<D>(m, packing, d, [5.0; 3]);
    let all = b.group("all", &Region::cuboid([-1.0; 3], [1.0; 3]));
    let settings = Settings {
        dt: Some(0.25 * crit.dt),
        ..Settings::default()
    };
    (Simulation::new(b.build().unwrap(), settings).unwrap(), all)
}

fn axis<D: Dim>() -> D::Angular {
    let a: [f64; 3] = [0.3, -0.5, 0.81];
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    D::ang([a[0] / n * OMEGA, a[1] / n * OMEGA, a[2] / n * OMEGA])
}

fn centre<D: Dim>(sim: &Simulation<D>) -> D::Vector {
    let mut c = D::zero();
    for x in sim.positions() {
        c += *x;
    }
    c * (1.0 / sim.len() as f64)
}

fn stress_free<D: Dim>() {
    let (mut sim, all) = setup::<D>();
    let g = sim.materials()[0].shear;
    let c = centre(&sim);
    sim.prescribe(
        all,
        Motion {
            velocity: D::zero(),
            angular_velocity: axis::<D>(),
            center: c,
        },
    )
    .unwrap();
    let revs = 3.0;
    let steps = (revs * 2.0 * std::f64::consts::PI / OMEGA / sim.dt()).ceil() as u64;
    let mut worst: f64 = 0.0;
    for s in 0..steps {
        sim.step().unwrap();
        if s % 1000 == 0 || s + 1 == steps {
            for i in 0..sim.len() {
                worst = worst.max(sim.von_mises(i) / g);
            }
        }
    }
    println!(
        "E5 {}: {revs} revolutions in {steps} steps, max σ_int/G = {worst:.2e}",
        common::name::<D>()
    );
    assert!(worst < 1e-6, "{worst}");
}

fn prestressed<D: Dim>() {
    let (mut sim, all) = setup::<D>();
    // An affine pre-strain with shear components, loaded in one step at rest.
    let e = [[1.0, 0.3, 0.2], [0.3, -0.5, 0.1], [0.2, 0.1, 0.7]];
    let c = centre(&sim);
    for i in 0..sim.len() {
        let x = D::to3(&(sim.positions()[i] - c));
        let mut y = [0.0; 3];
        for a in 0..3 {
            y[a] = x[a] + 1e-4 * (0..3).map(|b| e[a][b] * x[b]).sum::<f64>();
        }
        sim.set_position_raw(i, c + D::vec(y)).unwrap();
    }
    sim.prescribe(
        all,
        Motion {
            velocity: D::zero(),
            angular_velocity: D::Angular::default(),
            center: c,
        },
    )
    .unwrap();
    sim.step().unwrap();
    let s0: Vec<Sym3> = sim.stresses().to_vec();
    let scale = s0.iter().map(|s| s.von_mises()).fold(0.0, f64::max);
    let t0 = sim.time();
    sim.prescribe(
        all,
        Motion {
            velocity: D::zero(),
            angular_velocity: axis::<D>(),
            center: c,
        },
    )
    .unwrap();
    let quarter = (0.5 * std::f64::consts::PI / OMEGA / sim.dt()).ceil() as u64;
    sim.run_steps(quarter).unwrap();
    let phi = axis::<D>() * (sim.time() - t0);
    let mut worst: f64 = 0.0;
    for i in 0..sim.len() {
        for k in 0..D::N {
            let mut e = [0.0; 3];
            e[k] = 1.0;
            let ek = D::vec(e);
            let lhs = D::tensor_dot(&sim.stresses()[i], &D::rotate(&ek, &phi));
            let rhs = D::rotate(&D::tensor_dot(&s0[i], &ek), &phi);
            worst = worst.max((lhs - rhs).norm2().sqrt() / scale);
        }
        worst =
            worst.max((sim.stresses()[i].zz - s0[i].zz).abs() * (D::N == 2) as u8 as f64 / scale);
    }
    println!(
        "E5 {}: pre-stressed block (σ_int up to {:.3e} Pa) turned a quarter revolution: max |σ − R σ₀ Rᵀ|/σ = {worst:.2e}",
        common::name::<D>(), scale
    );
    assert!(worst < 1e-5, "{worst}");
}

#[test]
fn d3_stress_free() {
    stress_free::<D3>();
}
#[test]
fn d2_stress_free() {
    stress_free::<D2>();
}
#[test]
fn d3_prestressed() {
    prestressed::<D3>();
}
#[test]
fn d2_prestressed() {
    prestressed::<D2>();
}
