//! H3: adiabatic, sources only — every joule the mechanical ledger dissipates (plastic work,
//! pair damping, contact friction, numerical damping) becomes heat, `Σ C_i ΔT_i = Σ Q` to 1e-9.
//! H4: adiabatic plastic deformation of D16 — `ΔT = β ∫ σ_Y dε_p / (ρ c)` per automaton (1 %).
//! Bad input gets clear errors.
use crate::common;
use mca::prelude::*;
use mca::thermal::{Heat, HeatSettings, Softening, Solver, ThermalMaterial};

fn cell<D: Dim>(settings: Settings) -> Simulation<D> {
    common::periodic_cell_with::<D>(
        Material::duralumin_d16_plastic(),
        PlaneMode::Strain,
        settings,
    )
}

fn h3<D: Dim>() {
    // Shear with a perturbed velocity field, pair damping and local damping: plastic work,
    // damping and numerical dissipation all at once.
    let settings = Settings {
        pair_damping: 0.2,
        local_damping: 0.3,
        ..Settings::default()
    };
    let mut sim = cell::<D>(settings);
    for i in 0..sim.len() {
        let mut v = D::zero();
        v[0] = 0.3 * ((i * 7919) % 13) as f64 - 1.8;
        sim.set_velocity(i, v).unwrap();
    }
    let mut heat = Heat::new(&mut sim, &[ThermalMaterial::d16()], HeatSettings::default()).unwrap();
    for _ in 0..3000 {
        sim.deform_periodic(0, 3e-5).unwrap();
        sim.deform_periodic(1, -3e-5).unwrap();
        sim.step().unwrap();
        heat.couple(&mut sim).unwrap();
    }
    heat.flush(&sim).unwrap();
    let mech = sim.energy();
    let l = heat.ledger();
    let dissipated = mech.plastic + mech.damping + mech.friction + mech.numerical;
    println!(
        "H3 {}: plastic {:.6e} J, damping {:.6e} J, numerical {:.6e} J; heat stored {:.6e} J, \
         imbalance {:.2e} (rel), heat − dissipated {:.2e} (rel)",
        common::name::<D>(),
        mech.plastic,
        mech.damping,
        mech.numerical,
        l.stored,
        l.imbalance() / l.stored,
        (l.plastic + l.dissipation - dissipated) / dissipated
    );
    assert!(mech.plastic > 0.0 && mech.damping > 0.0 && mech.numerical > 0.0);
    assert!(l.imbalance().abs() <= 1e-9 * l.stored);
    assert!((l.plastic + l.dissipation - dissipated).abs() <= 1e-9 * dissipated);
    assert_eq!(l.boundary, 0.0);
}

#[test]
fn d2_h3_adiabatic_sources() {
    h3::<D2>();
}
#[test]
fn d3_h3_adiabatic_sources() {
    h3::<D3>();
}

/// Friction slip work at unbonded contacts becomes heat too: a block sliding on another.
#[test]
fn d2_h3_friction_heat() {
    let d = 1e-3;
    let mut b = SceneBuilder::<D2>::new();
    b.plane(PlaneMode::Strain, d).unwrap();
    let m = b.material(Material::duralumin_d16());
    let lat = Lattice::new(Packing::Square, d).unwrap();
    let lower = b
        .body(
            "lower",
            &Region::cuboid([0.0, 0.0, 0.0], [12.0 * d, 2.5 * d, 1.0]),
            &lat,
            m,
        )
        .unwrap();
    let upper = b
        .body(
            "upper",
            &Region::cuboid([2.0 * d, 2.9 * d, 0.0], [8.0 * d, 5.5 * d, 1.0]),
            &lat,
            m,
        )
        .unwrap();
    b.interface(lower, upper, Interface::Contact);
    let base = b.group(
        "base",
        &Region::cuboid([-1.0, -1.0, -1.0], [1.0, 0.5 * d, 1.0]),
    );
    let top = b.group(
        "top",
        &Region::cuboid([-1.0, 5.0 * d, -1.0], [1.0, 1.0, 1.0]),
    );
    let mut sim = Simulation::new(b.build().unwrap(), Settings::default()).unwrap();
    sim.fix(base).unwrap();
    sim.prescribe(
        top,
        Motion {
            velocity: D2::vec([1.0, -0.2, 0.0]),
            angular_velocity: Default::default(),
            center: D2::zero(),
        },
    )
    .unwrap();
    let mut heat = Heat::new(&mut sim, &[ThermalMaterial::d16()], HeatSettings::default()).unwrap();
    for _ in 0..4000 {
        sim.step().unwrap();
        heat.couple(&mut sim).unwrap();
    }
    heat.flush(&sim).unwrap();
    let mech = sim.energy();
    let l = heat.ledger();
    println!(
        "H3 friction: slip work {:.4e} J, heat {:.4e} J, imbalance {:.2e} (rel)",
        mech.friction,
        l.dissipation,
        l.imbalance() / l.stored
    );
    assert!(mech.friction > 0.0);
    assert!(
        (l.dissipation - mech.friction - mech.damping - mech.numerical).abs()
            <= 1e-9 * l.dissipation
    );
    assert!(l.imbalance().abs() <= 1e-9 * l.stored);
}

fn h4<D: Dim>() {
    let beta = 0.9;
    let mut sim = cell::<D>(Settings::default());
    let settings = HeatSettings {
        taylor_quinney: beta,
        solver: Solver::Implicit { dt: 1e-6 },
        ..HeatSettings::default()
    };
    let mut heat = Heat::new(&mut sim, &[ThermalMaterial::d16()], settings).unwrap();
    for _ in 0..4000 {
        sim.deform_periodic(0, 1.5e-5).unwrap();
        sim.step().unwrap();
        heat.couple(&mut sim).unwrap();
    }
    heat.flush(&sim).unwrap();
    let mat = Material::duralumin_d16_plastic();
    let Some(Plasticity {
        hardening: Hardening::Bilinear {
            yield_stress,
            modulus,
        },
        ..
    }) = mat.plasticity
    else {
        panic!("D16 preset is bilinear");
    };
    let rho_c = mat.density * ThermalMaterial::d16().specific_heat;
    let mut worst: f64 = 0.0;
    let mut mean_dt = 0.0;
    for (i, &t) in heat.temperatures().iter().enumerate() {
        let ep = sim.plastic_strain()[i];
        assert!(ep > 0.01, "automaton {i} barely yielded: ε_p = {ep}");
        let w = yield_stress * ep + 0.5 * modulus * ep * ep;
        let want = beta * w / rho_c;
        let got = t - 293.15;
        worst = worst.max((got / want - 1.0).abs());
        mean_dt += got / sim.len() as f64;
    }
    println!(
        "H4 {}: mean ΔT {:.3} K at ε_p ≈ {:.4}; largest relative error against β∫σ_Y dε_p/(ρc) {:.2e}",
        common::name::<D>(),
        mean_dt,
        sim.plastic_strain()[0],
        worst
    );
    assert!(worst < 0.01);
}

#[test]
fn d2_h4_adiabatic_plastic_heating() {
    h4::<D2>();
}
#[test]
fn d3_h4_adiabatic_plastic_heating() {
    h4::<D3>();
}

#[test]
fn bad_input_is_refused_with_a_message() {
    let mut sim = cell::<D2>(Settings::default());
    let msg = |r: mca::Result<Heat<D2>>| r.err().map(|e| e.to_string()).unwrap_or_default();
    let e = msg(Heat::new(
        &mut sim,
        &[ThermalMaterial {
            conductivity: -1.0,
            specific_heat: 875.0,
        }],
        HeatSettings::default(),
    ));
    assert!(e.contains("conductivity"), "{e}");
    let e = msg(Heat::new(
        &mut sim,
        &[ThermalMaterial {
            conductivity: 121.0,
            specific_heat: 0.0,
        }],
        HeatSettings::default(),
    ));
    assert!(e.contains("specific heat"), "{e}");
    let e = msg(Heat::new(
        &mut sim,
        &[ThermalMaterial::d16()],
        HeatSettings {
            taylor_quinney: 1.2,
            ..HeatSettings::default()
        },
    ));
    assert!(e.contains("Taylor–Quinney") && e.contains("1.2"), "{e}");
    let e = msg(Heat::new(&mut sim, &[], HeatSettings::default()));
    assert!(e.contains("one per material"), "{e}");
    let e = msg(Heat::new(
        &mut sim,
        &[ThermalMaterial::d16()],
        HeatSettings {
            solver: Solver::ExplicitFixed { dt: 1.0 },
            ..HeatSettings::default()
        },
    ));
    assert!(
        e.contains("above the critical") && e.contains("heat"),
        "{e}"
    );
    // A softening table that does not cover the temperatures reached.
    let mut heat = Heat::new(&mut sim, &[ThermalMaterial::d16()], HeatSettings::default()).unwrap();
    heat.soften(
        &mut sim,
        0,
        Softening::Table(vec![(300.0, 1.0), (600.0, 0.5)]),
    )
    .unwrap();
    sim.step().unwrap();
    let e = heat.couple(&mut sim).unwrap_err().to_string();
    assert!(
        e.contains("outside the softening table") && e.contains("293.15"),
        "{e}"
    );
}

/// Thermal softening: the flow stress follows `f(T) σ_Y(ε_p)` at the automata's temperature.
#[test]
fn d3_softening_lowers_the_flow_stress() {
    let jc = Softening::JohnsonCook {
        t_ref: 293.15,
        t_melt: 775.0,
        m: 1.0,
    };
    let mut sim = cell::<D3>(Settings::default());
    let mut heat = Heat::new(
        &mut sim,
        &[ThermalMaterial::d16()],
        HeatSettings {
            initial_temperature: 500.0,
            ..HeatSettings::default()
        },
    )
    .unwrap();
    heat.soften(&mut sim, 0, jc.clone()).unwrap();
    for _ in 0..1500 {
        sim.deform_periodic(0, 2e-5).unwrap();
        sim.step().unwrap();
        heat.couple(&mut sim).unwrap();
    }
    let n = sim.len() as f64;
    let s = common::mean_tensor(&sim);
    let t = heat.temperatures().iter().sum::<f64>() / n;
    let ep = sim.plastic_strain().iter().sum::<f64>() / n;
    let Some(Plasticity {
        hardening:
            Hardening::Bilinear {
                yield_stress: sy,
                modulus: hm,
            },
        ..
    }) = Material::duralumin_d16_plastic().plasticity
    else {
        panic!("D16 preset is bilinear");
    };
    let want = jc.factor(t) * (sy + hm * ep);
    let got = s.xx - s.yy;
    println!(
        "softening: T = {t:.1} K, ε_p = {ep:.4}, flow stress {:.1} MPa, f(T) σ_Y(ε_p) = {:.1} MPa",
        got / 1e6,
        want / 1e6
    );
    assert!(ep > 0.005);
    assert!((got / want - 1.0).abs() < 0.02);
}

/// Thermal softening by hardening curves at two temperatures (not separable: the hot curve has
/// its own hardening): the flow stress follows the curve interpolated at the automata's
/// temperature and plastic strain.
#[test]
fn d3_tabulated_yield_in_strain_and_temperature() {
    use mca::core::plasticity::ThermalCurves;
    let cold = Hardening::Bilinear {
        yield_stress: 274e6,
        modulus: 3.6e9,
    };
    let hot = Hardening::Table {
        points: vec![(0.0, 120e6), (0.01, 140e6), (0.2, 150e6)],
    };
    let curves = ThermalCurves::new(vec![(293.15, cold), (700.0, hot)]).unwrap();
    let mut sim = cell::<D3>(Settings::default());
    let mut heat = Heat::new(
        &mut sim,
        &[ThermalMaterial::d16()],
        HeatSettings {
            initial_temperature: 450.0,
            ..HeatSettings::default()
        },
    )
    .unwrap();
    heat.soften_curves(&mut sim, 0, curves.clone()).unwrap();
    for _ in 0..1500 {
        sim.deform_periodic(0, 2e-5).unwrap();
        sim.step().unwrap();
        heat.couple(&mut sim).unwrap();
    }
    let n = sim.len() as f64;
    let s = common::mean_tensor(&sim);
    let t = heat.temperatures().iter().sum::<f64>() / n;
    let ep = sim.plastic_strain().iter().sum::<f64>() / n;
    let want = curves.yield_stress(ep, t);
    let got = s.xx - s.yy;
    println!(
        "σ_Y(ε_p, T) table: T = {t:.1} K, ε_p = {ep:.4}, flow stress {:.1} MPa, table {:.1} MPa",
        got / 1e6,
        want / 1e6
    );
    assert!(ep > 0.005);
    assert!((got / want - 1.0).abs() < 0.02);
    // Beyond the curves' range: refused at the coupling step.
    let e = ThermalCurves::new(vec![(300.0, Hardening::Perfect { yield_stress: 1e8 })]);
    assert!(e.is_err());
}
