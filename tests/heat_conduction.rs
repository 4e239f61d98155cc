//! H1: a semi-infinite slab whose face is held at T1 follows `T1 + (T0−T1) erf(x/(2√(αt)))`
//! (L2 error ≤ 1 % of T1 − T0, consistent model), and the seed model's effective diffusivity is
//! reported. H2: the steady state between two walls is linear (0.5 %). H5: explicit conduction
//! far beyond its bound (automatic sub-cycling) and implicit backward Euler agree on H1 (0.5 %),
//! and so does the super-cycled thermo-mechanical coupling. 2D hexagonal, 3D fcc.
mod common;
use mca::prelude::*;
use mca::thermal::{ConductanceModel, Heat, HeatSettings, Solver, ThermalMaterial};

const T0: f64 = 293.15;
const T1: f64 = 393.15;
/// Lattice planes of the H1 slab.
const LAYERS: usize = 70;

/// The axis of the flow: across the rows of the hexagonal packing in 2D, across the (100)
/// planes of fcc in 3D, so that the held faces are planes of automata.
fn axis<D: Dim>() -> usize {
    if D::N == 2 {
        1
    } else {
        0
    }
}

/// Distance between lattice planes along [`axis`] for neighbour distance `d` (m).
fn layer<D: Dim>(d: f64) -> f64 {
    if D::N == 2 {
        0.5 * 3f64.sqrt() * d
    } else {
        d / 2f64.sqrt()
    }
}

/// A slab along [`axis`] of `layers` lattice planes, periodic across (so the flow is
/// one-dimensional), its first plane in a group "face" and its last in a group "far".
/// Returns the simulation, the groups and the length (m).
fn slab<D: Dim>(d: f64, layers: usize) -> (Simulation<D>, GroupId, GroupId, f64) {
    let packing = common::packing::<D>();
    let per = packing.cell_periods(d);
    let a = axis::<D>();
    let h = layer::<D>(d);
    let length = (layers - 1) as f64 * h;
    let mut b = SceneBuilder::<D>::new();
    if D::N == 2 {
        b.plane(PlaneMode::Strain, d).unwrap();
    }
    for k in 0..D::N {
        if k != a {
            b.periodic(k, 0.0, 3.0 * per[k]).unwrap();
        }
    }
    let id = b.material(Material::duralumin_d16());
    let boxed = |lo: f64, hi: f64| {
        let mut min = [-1.0; 3];
        let mut max = [1.0; 3];
        min[a] = lo;
        max[a] = hi;
        Region::cuboid(min, max)
    };
    b.body(
        "slab",
        &boxed(-0.25 * h, length + 0.25 * h),
        &Lattice::new(packing, d).unwrap(),
        id,
    )
    .unwrap();
    let face = b.group("face", &boxed(-h, 0.25 * h));
    let far = b.group("far", &boxed(length - 0.25 * h, length + h));
    let sim = Simulation::new(b.build().unwrap(), Settings::default()).unwrap();
    (sim, face, far, length)
}

fn diffusivity<D: Dim>(sim: &Simulation<D>) -> f64 {
    let m = ThermalMaterial::d16();
    m.conductivity / (sim.materials()[0].density * m.specific_heat)
}

/// Relative L2 error (of T1 − T0) of `t` against the erf profile with diffusivity `alpha`.
fn erf_error<D: Dim>(sim: &Simulation<D>, t: &[f64], alpha: f64, time: f64) -> f64 {
    let (mut s, mut n) = (0.0, 0.0);
    for (x, &ti) in sim.positions().iter().zip(t) {
        let x = x[axis::<D>()];
        if x > 0.0 {
            let e = T1 + (T0 - T1) * erf(x / (2.0 * (alpha * time).sqrt()));
            s += (ti - e).powi(2);
            n += 1.0;
        }
    }
    (s / n).sqrt() / (T1 - T0)
}

/// erf by Abramowitz–Stegun 7.1.26 refined: we use the series/continued fraction of libm via
/// a high-accuracy rational approximation (|error| < 1.2e-7).
fn erf(x: f64) -> f64 {
    // W. J. Cody's rational approximation through erfc for |x| ≥ 0.5, Taylor series below.
    if x.abs() < 0.5 {
        let x2 = x * x;
        let mut term = x;
        let mut sum = x;
        for k in 1..30 {
            term *= -x2 / k as f64;
            sum += term / (2 * k + 1) as f64;
        }
        return 2.0 / std::f64::consts::PI.sqrt() * sum;
    }
    // Continued fraction for erfc (converges well for x ≥ 0.5).
    let z = x.abs();
    let mut f = 0.0;
    for k in (1..200).rev() {
        f = (k as f64 * 0.5) / (z + f);
    }
    let erfc = (-z * z).exp() / std::f64::consts::PI.sqrt() / (z + f);
    (1.0 - erfc).copysign(x)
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

/// Least-squares diffusivity of a profile (golden section on ln α).
fn fit_alpha<D: Dim>(t: &[f64], time: f64) -> (f64, f64) {
    let (sim, _, _, _) = slab::<D>(1e-4, LAYERS);
    let f = |la: f64| erf_error(&sim, t, la.exp(), time);
    let alpha = diffusivity(&sim);
    let (mut a, mut b) = ((alpha / 100.0).ln(), (alpha * 100.0).ln());
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..80 {
        let c = b - g * (b - a);
        let e = a + g * (b - a);
        if f(c) < f(e) {
            b = e;
        } else {
            a = c;
        }
    }
    let la = 0.5 * (a + b);
    (la.exp(), f(la))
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
