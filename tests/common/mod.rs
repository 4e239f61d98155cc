//! Shared builders for the validation tests.
#![allow(dead_code)]

use mca::prelude::*;

/// The packing of each dimension used by default in the tests.
pub fn packing<D: Dim>() -> Packing {
    if D::N == 2 {
        Packing::Hexagonal
    } else {
        Packing::Fcc
    }
}

/// Name of the dimension for printing.
pub fn name<D: Dim>() -> &'static str {
    if D::N == 2 {
        "2D"
    } else {
        "3D"
    }
}

/// A block `[0, n_k d)` in each direction, of one material.
pub fn block<D: Dim>(m: Material, packing: Packing, d: f64, n: [f64; 3]) -> SceneBuilder<D> {
    let mut b = SceneBuilder::<D>::new();
    let id = b.material(m);
    let lat = Lattice::new(packing, d).unwrap();
    let hi = [n[0] * d, n[1] * d, if D::N == 3 { n[2] * d } else { 1.0 }];
    let r = Region::cuboid([-0.01 * d, -0.01 * d, -0.01 * d], hi);
    b.body("block", &r, &lat, id).unwrap();
    b
}

/// Automata whose bond count equals the full coordination of the packing.
pub fn interior<D: Dim>(sim: &Simulation<D>, z: usize) -> Vec<usize> {
    sim.bond_counts()
        .iter()
        .enumerate()
        .filter(|(_, &c)| c as usize == z)
        .map(|(i, _)| i)
        .collect()
}

/// Least-squares slope of `y` against `x`.
pub fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}
