//! H1: a semi-infinite slab whose face is held at T1 follows `T1 + (T0−T1) erf(x/(2√(αt)))`
//! (L2 error ≤ 1 % of T1 − T0, consistent model), and the seed model's effective diffusivity is
//! reported. H2: the steady state between two walls is linear (0.5 %). H5: explicit conduction
//! far beyond its bound (automatic sub-cycling) and implicit backward Euler agree on H1 (0.5 %),
//! and so does the super-cycled thermo-mechanical coupling. 2D hexagonal, 3D fcc.
use crate::common;
use mca::prelude::*;
use mca::thermal::{ConductanceModel, Heat, HeatSettings, Solver, ThermalMaterial};
use mca_fixtures::heat as hx;

const T0: f64 = 293.15;
const T1: f64 = 393.15;
/// Lattice planes of the H1 slab.
const LAYERS: usize = 70;

fn slab<D: Dim>(d: f64, layers: usize) -> (Simulation<D>, GroupId, GroupId, f64) {
    let s = hx::slab::<D>(d, layers).unwrap();
    (s.sim, s.face, s.far, s.length)
}

fn axis<D: Dim>() -> usize {
    if D::N == 2 {
        1
    } else {
        0
    }
}

fn coords<D: Dim>(sim: &Simulation<D>) -> Vec<f64> {
    sim.positions().iter().map(|p| p[axis::<D>()]).collect()
}

fn diffusivity<D: Dim>(sim: &Simulation<D>) -> f64 {
    let m = ThermalMaterial::d16();
    m.conductivity / (sim.materials()[0].density * m.specific_heat)
}

fn erf_error<D: Dim>(sim: &Simulation<D>, t: &[f64], alpha: f64, time: f64) -> f64 {
    hx::slab_error(&coords(sim), t, time, alpha, T0, T1)
}

fn run_h1<D: Dim>(model: ConductanceModel, solver: Solver, chunks: usize) -> (f64, f64, Vec<f64>) {
    let (mut sim, face, _, length) = slab::<D>(1e-4, LAYERS);
    let alpha = diffusivity(&sim);
    // Diffusion length 2√(αt) = length/5: the far end stays at T0.
    let time = (length / 10.0).powi(2) / alpha;
    let settings = HeatSettings {
        model,
        solver,
        ..HeatSettings::default()
    };
    let mut heat = Heat::new(&mut sim, &[ThermalMaterial::d16()], settings).unwrap();
    heat.fix_temperature(&sim, face, T1).unwrap();
    for _ in 0..chunks {
        heat.advance(&sim, time / chunks as f64).unwrap();
    }
    let t = heat.temperatures().to_vec();
    (erf_error(&sim, &t, alpha, time), time, t)
}

fn fit_alpha<D: Dim>(t: &[f64], time: f64) -> (f64, f64) {
    let (sim, _, _, _) = slab::<D>(1e-4, LAYERS);
    hx::fit_diffusivity(&coords(&sim), t, time, diffusivity(&sim), T0, T1)
}

fn h1<D: Dim>() {
    let (err, _, _) = run_h1::<D>(
        ConductanceModel::Consistent,
        Solver::Explicit { safety: 0.9 },
        1,
    );
    println!(
        "H1 {} consistent: L2 error {:.3e} of T1 − T0",
        common::name::<D>(),
        err
    );
    assert!(err < 0.01, "H1 consistent L2 error {err}");
    let (err_seed, time, t) =
        run_h1::<D>(ConductanceModel::Seed, Solver::Explicit { safety: 0.9 }, 1);
    let (sim, _, _, _) = slab::<D>(1e-4, LAYERS);
    let (a_eff, resid) = fit_alpha::<D>(&t, time);
    println!(
        "H1 {} seed: L2 error {:.3e} against λ/(ρc); effective α = {:.4e} m²/s = {:.3} λ/(ρc) \
         (fit residual {:.2e})",
        common::name::<D>(),
        err_seed,
        a_eff,
        a_eff / diffusivity(&sim),
        resid
    );
    // The seed model is diffusive (an erf profile fits it) but with its own α.
    assert!(resid < 0.01, "seed profile is not an erf: residual {resid}");
    // And the fit recovers the consistent model's α (the fit itself is checked).
    let (_, _, tc) = run_h1::<D>(
        ConductanceModel::Consistent,
        Solver::Explicit { safety: 0.9 },
        1,
    );
    let (a_c, _) = fit_alpha::<D>(&tc, time);
    println!(
        "H1 {} consistent fitted α / (λ/(ρc)) = {:.4}",
        common::name::<D>(),
        a_c / diffusivity(&sim)
    );
    assert!((a_c / diffusivity(&sim) - 1.0).abs() < 0.02);
}

#[test]
fn d2_h1_slab() {
    h1::<D2>();
}
#[test]
fn d3_h1_slab() {
    h1::<D3>();
}

fn h2<D: Dim>(solver: Solver) {
    let (mut sim, face, far, length) = slab::<D>(1e-4, 30);
    let alpha = diffusivity(&sim);
    let settings = HeatSettings {
        solver,
        ..HeatSettings::default()
    };
    let mut heat = Heat::new(&mut sim, &[ThermalMaterial::d16()], settings).unwrap();
    heat.fix_temperature(&sim, face, T1).unwrap();
    heat.fix_temperature(&sim, far, T0).unwrap();
    // Ten diffusion times over the length.
    heat.advance(&sim, 10.0 * length * length / alpha).unwrap();
    let mut worst: f64 = 0.0;
    for (x, &t) in sim.positions().iter().zip(heat.temperatures()) {
        let want = T1 + (T0 - T1) * x[axis::<D>()] / length;
        worst = worst.max((t - want).abs() / (T1 - T0));
    }
    println!(
        "H2 {} {:?}: largest deviation from the linear profile {:.3e}",
        common::name::<D>(),
        solver,
        worst
    );
    assert!(worst < 0.005);
    let l = heat.ledger();
    assert!(l.imbalance().abs() <= 1e-9 * l.boundary.abs().max(l.stored.abs()));
}

#[test]
fn d2_h2_steady_implicit() {
    h2::<D2>(Solver::Implicit { dt: 0.05 });
}
#[test]
fn d3_h2_steady_implicit() {
    h2::<D3>(Solver::Implicit { dt: 0.05 });
}
#[test]
fn d2_h2_steady_explicit() {
    h2::<D2>(Solver::Explicit { safety: 0.9 });
}

fn h5<D: Dim>() {
    // Explicit: one call over the whole interval, sub-cycled automatically far beyond its bound.
    let (e_exp, _, t_exp) = run_h1::<D>(
        ConductanceModel::Consistent,
        Solver::Explicit { safety: 0.9 },
        1,
    );
    // Implicit: 400 backward-Euler steps.
    let (sim, _, _, length) = slab::<D>(1e-4, LAYERS);
    let time = (length / 10.0).powi(2) / diffusivity(&sim);
    let (e_imp, _, t_imp) = run_h1::<D>(
        ConductanceModel::Consistent,
        Solver::Implicit { dt: time / 400.0 },
        1,
    );
    let diff = (t_exp
        .iter()
        .zip(&t_imp)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / t_exp.len() as f64)
        .sqrt()
        / (T1 - T0);
    println!(
        "H5 {}: explicit L2 {:.3e}, implicit L2 {:.3e}, explicit vs implicit {:.3e}",
        common::name::<D>(),
        e_exp,
        e_imp,
        diff
    );
    assert!(diff < 0.005);
    assert!(e_imp < 0.01);
}

#[test]
fn d2_h5_explicit_vs_implicit() {
    h5::<D2>();
}
#[test]
fn d3_h5_explicit_vs_implicit() {
    h5::<D3>();
}

/// The implicit solver keeps its symbolic factorization while the graph does not change, and
/// its numeric one while the matrix does not change.
#[test]
fn implicit_reuses_factorizations() {
    let (mut sim, face, _, _) = slab::<D2>(1e-4, 20);
    let settings = HeatSettings {
        solver: Solver::Implicit { dt: 1e-4 },
        ..HeatSettings::default()
    };
    let mut heat = Heat::new(&mut sim, &[ThermalMaterial::d16()], settings).unwrap();
    heat.fix_temperature(&sim, face, T1).unwrap();
    for _ in 0..5 {
        heat.advance(&sim, 1e-4).unwrap();
    }
    assert_eq!(heat.factorizations(), (1, 1));
}

/// Super-cycling: the coupled path (conduction every k mechanical steps) follows the same
/// profile as conduction alone over the same time.
#[test]
fn d2_h5_coupled_supercycling() {
    let (mut sim, face, _, _) = slab::<D2>(1e-4, 20);
    let mut alone = {
        let (mut s2, f2, _, _) = slab::<D2>(1e-4, 20);
        let mut h = Heat::new(&mut s2, &[ThermalMaterial::d16()], HeatSettings::default()).unwrap();
        h.fix_temperature(&s2, f2, T1).unwrap();
        (s2, h)
    };
    let mut heat = Heat::new(&mut sim, &[ThermalMaterial::d16()], HeatSettings::default()).unwrap();
    heat.fix_temperature(&sim, face, T1).unwrap();
    let steps = 20000;
    for _ in 0..steps {
        sim.step().unwrap();
        heat.couple(&mut sim).unwrap();
    }
    heat.flush(&sim).unwrap();
    let time = sim.time();
    alone.1.advance(&alone.0, time).unwrap();
    let diff = heat
        .temperatures()
        .iter()
        .zip(alone.1.temperatures())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f64, f64::max)
        / (T1 - T0);
    println!(
        "H5 coupled: {} mechanical steps ({:.3e} s) in {} conduction updates; largest \
         difference to conduction alone {:.3e}",
        steps,
        time,
        heat.updates(),
        diff
    );
    assert!(
        heat.updates() < steps / 10,
        "conduction was not super-cycled"
    );
    assert!(diff < 0.005);
    assert!(heat.temperatures().iter().any(|&t| t > T0 + 1.0));
}
