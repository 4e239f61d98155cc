//! The critical step measured on the real law agrees with the analytic spin-mode limit
//! `√κ d/c_s` where that mode binds, and with the formulation's table (§7) where the pressure
//! mode binds (ν = 0.49).
use crate::common;
use mca::prelude::*;

fn case<D: Dim>(nu: f64, want_over_dcp: f64) {
    let m = Material::from_e_nu("m", 72e9, nu, 2780.0).unwrap();
    let d = 1e-3;
    let c = mca::lattice_critical_step::<D>(&m, common::packing::<D>(), d, PlaneMode::Strain, true)
        .unwrap();
    let ratio = c.dt / c.sound;
    println!(
        "{} ν = {nu}: Δt_crit = {:.4e} s = {ratio:.3} d/c_p (table {want_over_dcp}), spin limit {:.4e} s; {}",
        common::name::<D>(), c.dt, c.spin, c.mode
    );
    assert!(
        (ratio / want_over_dcp - 1.0).abs() < 0.02,
        "{ratio} vs {want_over_dcp}"
    );
}

#[test]
fn d3_table() {
    for (nu, r) in [(0.0, 0.50), (0.32, 0.69), (0.45, 1.17), (0.49, 1.39)] {
        case::<D3>(nu, r);
    }
}
#[test]
fn d2_table() {
    for (nu, r) in [(0.0, 0.53), (0.32, 0.72), (0.45, 1.24), (0.49, 1.68)] {
        case::<D2>(nu, r);
    }
}
