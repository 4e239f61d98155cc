//! P4: cyclic pure shear beyond yield, reversed three times, below fracture: isotropic hardening —
//! each reversal yields again at |τ| = σ_Y(ε_p)/√3 of the plastic strain reached (no drift of the
//! yield-surface centre, within 3 %). The spurious mean stress the finite-strain drift creates in
//! this volume-preserving loading is printed (about 2.5 % of the shear stress at 1.6 % strain).
use crate::common;
use mca::prelude::*;

fn case<D: Dim>() {
    let mat = Material::duralumin_d16_plastic();
    let curve = mat.plasticity.clone().unwrap().hardening;
    let mut sim = common::periodic_cell::<D>(mat, PlaneMode::Strain);
    let n = sim.len() as f64;
    let tau = |sim: &Simulation<D>| {
        let s = sim
            .stresses()
            .iter()
            .fold(Sym3::default(), |a, s| a.add(&s.scale(1.0 / n)));
        (0.5 * (s.xx - s.yy), s.mean())
    };
    let step = 4e-6;
    let mut worst: f64 = 0.0;
    let mut dir = 1.0;
    let mut mean_drift: f64 = 0.0;
    // Half-cycles of 3000 increments (±1.2 % strain amplitude per axis).
    for half in 0..4 {
        let incs = if half == 0 { 1500 } else { 3000 };
        let mut ep_prev = sim.plastic_strain()[0];
        let mut tau_prev = tau(&sim).0;
        let mut found = false;
        for _ in 0..incs {
            sim.deform_periodic(0, dir * step).unwrap();
            sim.deform_periodic(1, -dir * step).unwrap();
            sim.step().unwrap();
            let (t, m) = tau(&sim);
            mean_drift = mean_drift.max(m.abs() / 1e6);
            let ep = sim.plastic_strain()[0];
            if !found && half > 0 && ep > ep_prev {
                // Re-yield after the reversal: at the yield stress of the strain reached.
                let want = curve.yield_stress(ep_prev) / 3f64.sqrt();
                let err = tau_prev.abs() / want - 1.0;
                println!("P4 {} reversal {half}: re-yield at |τ| = {:.2} MPa, σ_Y(ε_p = {ep_prev:.4})/√3 = {:.2} MPa ({:+.2} %)",
                    common::name::<D>(), tau_prev.abs() / 1e6, want / 1e6, 100.0 * err);
                worst = worst.max(err.abs());
                found = true;
            }
            ep_prev = ep;
            tau_prev = t;
        }
        assert!(half == 0 || found, "no re-yield in half-cycle {half}");
        dir = -dir;
    }
    println!(
        "P4 {}: max |σ_m| over the cycles {mean_drift:.3} MPa",
        common::name::<D>()
    );
    assert!(worst < 0.03);
}

#[test]
fn d2() {
    case::<D2>();
}
#[test]
fn d3() {
    case::<D3>();
}
