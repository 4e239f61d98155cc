//! E1: for every interior automaton of every packing, `Σ_j q_ij S_ij n_ij ⊗ n_ij = Ω_i I` to 1e-12.
use crate::common;
use mca::prelude::*;

fn case<D: Dim>(packing: Packing) {
    let d = 1e-3;
    let m = Material::duralumin_d16();
    let sim = Simulation::new(
        common::block::<D>(m, packing, d, [7.0; 3]).build().unwrap(),
        Settings::default(),
    )
    .unwrap();
    let inner = common::interior(&sim, packing.coordination());
    assert!(!inner.is_empty());
    let mut worst: f64 = 0.0;
    for &i in &inner {
        let mut t = Sym3::default();
        for p in sim.pairs().iter().filter(|p| p.is_bonded()) {
            let q = if p.i as usize == i {
                p.q_ij
            } else if p.j as usize == i {
                p.q_ji()
            } else {
                continue;
            };
            D::add_sym_outer(&mut t, q * p.area, &p.n, &p.n);
        }
        let om = sim.volumes()[i];
        for a in 0..D::N {
            for b in 0..D::N {
                let want = if a == b { om } else { 0.0 };
                worst = worst.max((t.get(a, b) - want).abs() / om);
            }
        }
    }
    println!(
        "E1 {} {packing:?}: {} interior automata, max |Σ qS n⊗n − Ω I|/Ω = {worst:.2e}",
        common::name::<D>(),
        inner.len()
    );
    assert!(worst < 1e-12, "{worst}");
}

#[test]
fn hexagonal() {
    case::<D2>(Packing::Hexagonal);
}
#[test]
fn square() {
    case::<D2>(Packing::Square);
}
#[test]
fn fcc() {
    case::<D3>(Packing::Fcc);
}
#[test]
fn simple_cubic() {
    case::<D3>(Packing::SimpleCubic);
}
