//! Bad input gets a typed error naming the bad value and the allowed range; never a panic.
use mca::prelude::*;

fn msg<T>(r: Result<T>) -> String {
    match r {
        Ok(_) => panic!("bad input was accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn materials() {
    for (e, nu, rho, want) in [
        (72e9, 0.5, 2700.0, "−1 < ν < 0.5"),
        (72e9, -1.2, 2700.0, "−1 < ν < 0.5"),
        (-1.0, 0.3, 2700.0, "Young's modulus"),
        (72e9, 0.3, 0.0, "density"),
        (f64::NAN, 0.3, 2700.0, "NaN"),
    ] {
        let m = msg(Material::from_e_nu("x", e, nu, rho));
        println!("{m}");
        assert!(m.contains(want), "{m}");
    }
    assert!(msg(Material::from_k_g("x", 1e9, -2.0, 1.0)).contains("shear modulus"));
}

#[test]
fn scene_builder() {
    assert!(msg(Lattice::new(Packing::Fcc, 0.0)).contains("spacing"));
    assert!(msg(Lattice::new(Packing::Fcc, f64::NAN)).contains("NaN"));
    let mut b = SceneBuilder::<D2>::new();
    assert!(b.plane(PlaneMode::Stress, -1.0).is_err());
    let m = b.material(Material::duralumin_d16());
    let lat3 = Lattice::new(Packing::Fcc, 1e-3).unwrap();
    assert!(msg(b.body("a", &Region::rect(0.0, 0.0, 1e-2, 1e-2), &lat3, m)).contains("3D"));
    let lat = Lattice::new(Packing::Hexagonal, 1e-3).unwrap();
    assert!(msg(b.body(
        "a",
        &Region::rect(0.0, 0.0, 1e-2, 1e-2),
        &lat,
        MaterialId(7)
    ))
    .contains("material index 7"));
    // An empty region.
    b.body(
        "tiny",
        &Region::rect(0.2e-3, 0.2e-3, 0.3e-3, 0.3e-3),
        &lat,
        m,
    )
    .unwrap();
    let e = msg(b.build());
    println!("{e}");
    assert!(e.contains("tiny"));
    // Overlapping bodies.
    let mut b = SceneBuilder::<D2>::new();
    let m = b.material(Material::duralumin_d16());
    b.body("a", &Region::rect(0.0, 0.0, 5e-3, 5e-3), &lat, m)
        .unwrap();
    b.body(
        "b",
        &Region::rect(0.0, 0.0, 5e-3, 5e-3),
        &lat.clone().with_origin([0.1e-3, 0.0, 0.0]),
        m,
    )
    .unwrap();
    let e = msg(b.build());
    println!("{e}");
    assert!(e.contains("overlap"));
    // NaN in a region makes an empty or unbounded body, never a panic.
    let mut b = SceneBuilder::<D2>::new();
    let m = b.material(Material::duralumin_d16());
    assert!(
        b.body("n", &Region::rect(0.0, 0.0, f64::NAN, 1e-3), &lat, m)
            .is_err()
            || b.build().is_err()
    );
    // A material with fields set by hand is validated at simulation start.
    let mut b = SceneBuilder::<D2>::new();
    let m = b.material(Material {
        name: "bad".into(),
        bulk: 1e9,
        shear: -1.0,
        density: 1.0,
        plasticity: None,
        fracture: None,
        bond_energy: None,
    });
    b.body("a", &Region::rect(0.0, 0.0, 5e-3, 5e-3), &lat, m)
        .unwrap();
    assert!(msg(Simulation::new(b.build().unwrap(), Settings::default())).contains("shear"));
}

#[test]
fn fracture_parameters() {
    for (t, c, law, want) in [
        (-800e6, 700e6, BreakLaw::Instantaneous, "tensile strength"),
        (800e6, 0.0, BreakLaw::Instantaneous, "compressive strength"),
        (
            800e6,
            700e6,
            BreakLaw::Stable { rate: -1.0 },
            "breaking rate",
        ),
        (
            800e6,
            700e6,
            BreakLaw::Unstable {
                crack_speed: f64::NAN,
            },
            "crack speed",
        ),
    ] {
        let e = msg(Fracture::new(t, c, law));
        println!("{e}");
        assert!(e.contains(want), "{e}");
        let mut b = SceneBuilder::<D2>::new();
        let m = b.material(Material::duralumin_d16().with_fracture(Fracture {
            tensile: t,
            compressive: c,
            law,
        }));
        b.body(
            "a",
            &Region::rect(0.0, 0.0, 5e-3, 5e-3),
            &Lattice::new(Packing::Hexagonal, 1e-3).unwrap(),
            m,
        )
        .unwrap();
        assert!(msg(Simulation::new(b.build().unwrap(), Settings::default())).contains(want));
    }
}

#[test]
fn bond_energy() {
    for (w, plastic, want) in [
        (-1.0, true, "bond energy"),
        (f64::NAN, true, "bond energy"),
        (50e6, false, "needs plasticity"),
    ] {
        let mut m = Material::duralumin_d16().with_bond_energy(w);
        if plastic {
            m = Material::duralumin_d16_plastic().with_bond_energy(w);
        }
        let mut b = SceneBuilder::<D3>::new();
        let id = b.material(m);
        b.body(
            "a",
            &Region::cuboid([0.0; 3], [5e-3; 3]),
            &Lattice::new(Packing::Fcc, 1e-3).unwrap(),
            id,
        )
        .unwrap();
        let e = msg(Simulation::new(b.build().unwrap(), Settings::default()));
        println!("{e}");
        assert!(e.contains(want), "{e}");
    }
}

#[test]
fn plastic_materials() {
    for (h, want) in [
        (
            Hardening::Perfect {
                yield_stress: -274e6,
            },
            "yield stress",
        ),
        (
            Hardening::Bilinear {
                yield_stress: 274e6,
                modulus: -1.0,
            },
            "hardening modulus",
        ),
        (
            Hardening::Table {
                points: vec![(0.0, 274e6), (0.1, 500e6), (0.05, 600e6)],
            },
            "not increasing",
        ),
        (
            Hardening::Table {
                points: vec![(0.01, 274e6), (0.1, 500e6)],
            },
            "start at plastic strain 0",
        ),
    ] {
        let e = msg(Plasticity::new(h.clone()));
        println!("{e}");
        assert!(e.contains(want), "{e}");
        // Set by hand on a material: refused when the simulation starts.
        let mut b = SceneBuilder::<D2>::new();
        let m = b.material(Material::duralumin_d16().with_plasticity(Plasticity {
            hardening: h,
            temperature_factor: None,
            thermal_curves: None,
        }));
        b.body(
            "a",
            &Region::rect(0.0, 0.0, 5e-3, 5e-3),
            &Lattice::new(Packing::Hexagonal, 1e-3).unwrap(),
            m,
        )
        .unwrap();
        assert!(msg(Simulation::new(b.build().unwrap(), Settings::default())).contains(want));
    }
}

#[test]
fn settings_and_boundary_conditions() {
    let lat = Lattice::new(Packing::Hexagonal, 1e-3).unwrap();
    let build = || {
        let mut b = SceneBuilder::<D2>::new();
        let m = b.material(Material::duralumin_d16());
        b.body("a", &Region::rect(0.0, 0.0, 5e-3, 5e-3), &lat, m)
            .unwrap();
        b.group("left", &Region::rect(-1.0, -1.0, 1e-3, 1.0));
        b.build().unwrap()
    };
    for s in [
        Settings {
            dt: Some(-1.0),
            ..Settings::default()
        },
        Settings {
            dt: Some(f64::NAN),
            ..Settings::default()
        },
        Settings {
            step_fraction: 1.5,
            ..Settings::default()
        },
        Settings {
            friction: -0.1,
            ..Settings::default()
        },
        Settings {
            pair_damping: 1.0,
            ..Settings::default()
        },
        Settings {
            local_damping: -0.1,
            ..Settings::default()
        },
        Settings {
            parallelism: Parallelism::Threads(0),
            ..Settings::default()
        },
        Settings {
            dt: Some(1.0),
            ..Settings::default()
        },
    ] {
        let e = msg(Simulation::new(build(), s));
        println!("{e}");
    }
    let mut sim = Simulation::new(build(), Settings::default()).unwrap();
    assert!(msg(sim.fix(GroupId(9))).contains("group index 9"));
    let g = sim.group_id("left").unwrap();
    assert!(sim
        .apply_force(g, mca::core::dim::D2::vec([f64::INFINITY, 0.0, 0.0]))
        .is_err());
    assert!(sim.set_velocity(10_000, D2::zero()).is_err());
    assert!(sim.deform_periodic(0, 0.1).is_err());
}

#[test]
fn uniaxial_stress_experiment() {
    use mca_fixtures::experiments::{uniaxial_stress, UniaxialSetup};
    let d = 1e-3;
    let lattice = Lattice::new(Packing::Hexagonal, d).unwrap();
    let setup = |width: f64, strain: f64| UniaxialSetup {
        lattice: lattice.clone(),
        length: Packing::Hexagonal.cell_periods(d)[0] * 4.0,
        width,
        plane: PlaneMode::Stress,
        strain,
        step_fraction: 0.5,
    };
    let m = || Material::from_e_nu("m", 72e9, 0.32, 2780.0).unwrap();
    for (s, want) in [
        (setup(6e-3, 1e-4), "at least 6 are needed"),
        (setup(-1.0, 1e-4), "width must be a positive length"),
        (setup(12e-3, f64::NAN), "strain must be finite"),
        (setup(12e-3, 0.0), "non-zero"),
    ] {
        let e = msg(uniaxial_stress::<D2>(m(), &s));
        println!("{e}");
        assert!(e.contains(want), "{e}");
    }
}
