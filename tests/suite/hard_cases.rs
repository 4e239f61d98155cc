//! Hard cases (validation N5, N6 and more): faults injected into the state stop the run with a
//! typed error naming step, automaton and cause; a 1000× stiffer body hitting a soft one at
//! 10 m/s keeps the energy ledger closed; complete fragmentation, a re-bonding storm and a
//! thermal-softening runaway stay finite and bounded; degenerate scenes build and step; a scene
//! of a million automata builds and steps.
use crate::common;
use mca::prelude::*;
use mca::thermal::{Heat, HeatSettings, Softening, Solver, ThermalMaterial};

fn block_sim<D: Dim>(m: Material, n: f64, settings: Settings) -> Simulation<D> {
    let b = common::block::<D>(m, common::packing::<D>(), 1e-3, [n, n, n]);
    Simulation::new(b.build().unwrap(), settings).unwrap()
}

fn unstable(e: McaError) -> (u64, usize, &'static str, String) {
    match e {
        McaError::Unstable {
            step,
            automaton,
            quantity,
            cause,
            ..
        } => (step, automaton, quantity, cause),
        other => panic!("expected an Unstable error, got {other}"),
    }
}

/// N5: a NaN velocity, a runaway velocity, an automaton teleported far away and two automata
/// pushed into each other: each stops the run at once with the automaton, the quantity and a
/// cause.
fn n5<D: Dim>() {
    let settings = Settings::default();
    let mut sim = block_sim::<D>(Material::duralumin_d16(), 6.0, settings.clone());
    sim.run_steps(10).unwrap();
    sim.set_velocity_raw(7, D::vec([f64::NAN, 0.0, 0.0]))
        .unwrap();
    let (step, i, q, cause) = unstable(sim.step().unwrap_err());
    println!(
        "N5 {} NaN: step {step}, automaton {i}, {q}: {cause}",
        common::name::<D>()
    );
    assert_eq!((step, i), (11, 7));
    assert!(q.contains("position") || q.contains("velocity"), "{q}");
    assert!(cause.contains("critical"), "{cause}");

    let mut sim = block_sim::<D>(Material::duralumin_d16(), 6.0, settings.clone());
    sim.set_velocity(0, D::vec([1e-3, 0.0, 0.0])).unwrap();
    sim.run_steps(10).unwrap();
    sim.set_velocity_raw(5, D::vec([3e4, 0.0, 0.0])).unwrap();
    let e = (0..50)
        .find_map(|_| sim.step().err())
        .expect("runaway detected");
    let (step, i, q, cause) = unstable(e);
    println!(
        "N5 {} runaway: step {step}, automaton {i}, {q}: {cause}",
        common::name::<D>()
    );
    assert!(step <= 12, "detected at step {step}");
    assert!(
        cause.contains("runaway") || cause.contains("overlap"),
        "{cause}"
    );

    let mut sim = block_sim::<D>(Material::duralumin_d16(), 6.0, settings.clone());
    sim.run_steps(5).unwrap();
    sim.set_position_raw(3, D::vec([1.0, 0.0, 0.0])).unwrap();
    let e = (0..200).find_map(|_| sim.step().err()).expect("detected");
    let (step, i, q, cause) = unstable(e);
    println!(
        "N5 {} teleported: step {step}, automaton {i}, {q}: {cause}",
        common::name::<D>()
    );
    assert_eq!(i, 3);
    assert!(cause.contains("left the domain"), "{cause}");

    let mut sim = block_sim::<D>(Material::duralumin_d16(), 6.0, settings);
    sim.run_steps(5).unwrap();
    let p = sim.positions()[0];
    let q0 = sim.positions()[1];
    // Automaton 1 placed at 0.2 of the way from 0: an overlap no material allows.
    sim.set_position_raw(1, p + (q0 - p) * 0.2).unwrap();
    let e = (0..64).find_map(|_| sim.step().err()).expect("detected");
    let (step, i, q, cause) = unstable(e);
    println!(
        "N5 {} overlap: step {step}, automaton {i}, {q}: {cause}",
        common::name::<D>()
    );
    assert!(
        cause.contains("overlap") || cause.contains("runaway"),
        "{cause}"
    );
}

#[test]
fn d2_n5_faults_are_diagnosed() {
    n5::<D2>();
}
#[test]
fn d3_n5_faults_are_diagnosed() {
    n5::<D3>();
}

/// N6: a body 1000× stiffer than D16 hits a D16 block at 10 m/s; the step is set by the stiff
/// material; the ledger closes to 1e-3 through impact and rebound.
fn n6<D: Dim>() {
    let d = 1e-3;
    let mut b = SceneBuilder::<D>::new();
    if D::N == 2 {
        b.plane(PlaneMode::Strain, d).unwrap();
    }
    let soft = b.material(Material::duralumin_d16());
    let hard = b.material(Material::from_k_g("tool", 66.67e12, 27.27e12, 2780.0).unwrap());
    let lat = Lattice::new(common::packing::<D>(), d).unwrap();
    // Each body a whole number of lattice periods long; the tool's lattice is the soft one's
    // shifted by that length plus a gap of 0.02 d, so the bodies meet after 20 μm.
    let p = common::packing::<D>().cell_periods(d)[0];
    let l = (if D::N == 2 { 8.0 } else { 4.0 }) * p;
    let n = if D::N == 2 { 8.0 } else { 5.0 };
    let z = if D::N == 3 { n * d } else { 1.0 };
    let lo = [-0.01 * d; 3];
    b.body(
        "soft",
        &Region::cuboid(lo, [l - 0.01 * d, n * d, z]),
        &lat,
        soft,
    )
    .unwrap();
    let gap = 0.02 * d;
    let lat2 = lat.clone().with_origin([l + gap, 0.0, 0.0]);
    b.body(
        "tool",
        &Region::cuboid([l + 0.01 * d, lo[1], lo[2]], [2.0 * l, n * d, z]),
        &lat2,
        hard,
    )
    .unwrap();
    let tool = b.group("tool", &Region::cuboid([l, -1.0, -1.0], [1.0; 3]));
    let mut sim = Simulation::new(b.build().unwrap(), Settings::default()).unwrap();
    let members = sim.group(tool).unwrap().to_vec();
    for &i in &members {
        sim.set_velocity(i as usize, D::vec([-10.0, 0.0, 0.0]))
            .unwrap();
    }
    let mut worst: f64 = 0.0;
    let mut touched = false;
    for _ in 0..60 {
        sim.run_steps(100).unwrap();
        worst = worst.max(sim.energy().relative_imbalance());
        touched |= sim.energy().stored > 1e-3 * sim.energy().external;
    }
    let e = sim.energy();
    println!(
        "N6 {}: {} automata, dt = {:.3e} s ({}), 6000 steps: external {:.4e} J, stored {:.3e} J, \
         kinetic {:.4e} J, worst relative imbalance {worst:.2e}",
        common::name::<D>(),
        sim.len(),
        sim.dt(),
        sim.critical_step()
            .map(|c| c.mode.clone())
            .unwrap_or_default(),
        e.external,
        e.stored,
        e.kinetic
    );
    assert!(touched, "the bodies met");
    assert!(worst < 1e-3, "{worst}");
}

#[test]
fn d2_n6_stiff_impact() {
    n6::<D2>();
}
#[test]
fn d3_n6_stiff_impact() {
    n6::<D3>();
}

/// A rigid pin (mca-fsw's tool, penalty contact with damping and Coulomb friction, turning at
/// 2000 rad/s) driven at 10 m/s into a plastic, breakable D16 block held at its back face until
/// it is one automaton size deep: no blow-up, no guard fired, the pin in contact at the end, the ledger closed (the
/// tool's forces are external work).
fn pin_impact<D: Dim>() {
    use mca::fsw::{ContactLaw, Kinematics, PinShape, Tool};
    let d = 1e-3;
    let n = if D::N == 2 { 12.0 } else { 6.0 };
    let m = Material::duralumin_d16_plastic().with_fracture(Fracture::d16());
    let mut b = common::block::<D>(m, common::packing::<D>(), d, [n, n, n]);
    // The back face held: the block takes the impact instead of flying off.
    let back = b.group(
        "back",
        &Region::cuboid([(n - 1.5) * d, -1.0, -1.0], [1.0; 3]),
    );
    let mut sim = Simulation::new(b.build().unwrap(), Settings::default()).unwrap();
    sim.fix(back).unwrap();
    let r = 1e-3;
    let gap = 0.05 * d;
    let kin = Kinematics {
        omega: 2000.0,
        v_trans: 10.0,
        start: 0.0,
        plunge: None,
        ultrasonic: None,
    };
    let centre = [-(0.5 * d + r + gap), 0.5 * n * d, 0.5 * n * d];
    let mut tool = Tool::new(
        &sim,
        PinShape::disc(2.0 * r),
        centre,
        kin,
        ContactLaw::default(),
    )
    .unwrap();
    let steps = ((gap + d) / (10.0 * sim.dt())).ceil() as usize;
    let mut most = 0;
    for _ in 0..steps {
        tool.step(&mut sim).unwrap();
        most = most.max(tool.loads().contacts);
    }
    let e = sim.energy();
    let loads = tool.loads();
    println!(
        "pin impact {}: {steps} steps at {:.3e} s, pin 1 d deep, {} contacts (most {most}), \
         force {:.3e} N, kinetic/external {:.3}, plastic/external {:.3}, relative imbalance {:.2e}",
        common::name::<D>(),
        sim.dt(),
        loads.contacts,
        loads.force[0],
        e.kinetic / e.external,
        e.plastic / e.external,
        e.relative_imbalance()
    );
    assert!(loads.contacts > 0 && most >= loads.contacts);
    assert!(loads.force[0] < 0.0, "the block pushes the pin back");
    assert!(sim.positions().iter().all(|p| p.is_finite()));
    assert!(e.plastic > 0.0, "the impact yields the block");
    assert!(e.relative_imbalance() < 1e-3, "{e:?}");
}

#[test]
fn d2_rigid_pin_impact_at_10_m_per_s() {
    pin_impact::<D2>();
}
#[test]
fn d3_rigid_pin_impact_at_10_m_per_s() {
    pin_impact::<D3>();
}

/// Complete fragmentation: a weak bar under a fast uniform expansion loses every bond; the run
/// stays finite, no energy is created (kinetic ≤ work put in) and the ledger closes to 1e-3
/// although each bond opens within about one step (the pairs move farther per step than their
/// elastic stretch at the break: the break's end-force drop must be taken out of the trapezoid).
fn fragmentation<D: Dim>() {
    let m = Material::duralumin_d16()
        .with_fracture(Fracture::new(10e6, 30e6, BreakLaw::Instantaneous).unwrap());
    let mut sim = block_sim::<D>(m, 6.0, Settings::default());
    let bonds0 = sim.bonded_count();
    let c = sim.positions().iter().fold(D::zero(), |a, p| a + *p) * (1.0 / sim.len() as f64);
    for i in 0..sim.len() {
        let v = (sim.positions()[i] - c) * 1e3; // 1e3 1/s
        sim.set_velocity(i, v).unwrap();
    }
    sim.run_steps(3000).unwrap();
    let e = sim.energy();
    println!(
        "fragmentation {}: bonds {bonds0} → {}, broken {}; kinetic/external {:.6}, stored {:.3e} J \
         (relative imbalance {:.2e})",
        common::name::<D>(),
        sim.bonded_count(),
        sim.broken_count(),
        e.kinetic / e.external,
        e.stored,
        e.relative_imbalance()
    );
    assert_eq!(sim.bonded_count(), 0);
    assert!(sim.positions().iter().all(|p| p.is_finite()));
    assert!(e.kinetic <= e.external * (1.0 + 1e-12));
    assert!(e.relative_imbalance() < 1e-3, "{e:?}");
}

#[test]
fn d2_complete_fragmentation() {
    fragmentation::<D2>();
}
#[test]
fn d3_complete_fragmentation() {
    fragmentation::<D3>();
}

/// A re-bonding storm: two soft plastic blocks pressed together with a tiny bond energy weld
/// along their whole interface within a few steps; the run stays stable and the ledger closed.
fn storm<D: Dim>() {
    let n = if D::N == 2 { 12.0 } else { 6.0 };
    let m = Material::duralumin_d16()
        .with_plasticity(Plasticity::new(Hardening::Perfect { yield_stress: 20e6 }).unwrap())
        .with_bond_energy(1e-3);
    let (mut sim, _, right) = common::pressed_blocks::<D>(m, n, Settings::default());
    sim.prescribe(right, common::moving::<D>([-5.0, 0.0, 0.0]))
        .unwrap();
    let mut most = 0usize;
    for _ in 0..1500 {
        sim.step().unwrap();
        let ev = sim.take_events();
        most = most.max(ev.iter().filter(|e| e.kind == EventKind::Bonded).count());
    }
    let e = sim.energy();
    println!(
        "re-bonding storm {}: {} formed, at most {most} in one step; relative imbalance {:.2e}",
        common::name::<D>(),
        sim.formed_count(),
        e.relative_imbalance()
    );
    assert!(most >= 3, "{most}");
    assert!(sim.formed_count() >= 6);
    assert!(e.relative_imbalance() < 1e-2);
}

#[test]
fn d2_rebonding_storm() {
    storm::<D2>();
}
#[test]
fn d3_rebonding_storm() {
    storm::<D3>();
}

/// Thermal runaway bounded: a plastic cell sheared hard, all plastic work to heat, no
/// conduction, Johnson–Cook softening to zero strength at 320 K (unsoftened it passes 330 K):
/// heating stops at the melting
/// temperature instead of running away.
#[test]
fn d2_thermal_softening_runaway_is_bounded() {
    // Perfectly plastic, so every cycle yields (hardening would make the cycles elastic).
    let m = Material::duralumin_d16().with_plasticity(
        Plasticity::new(Hardening::Perfect {
            yield_stress: 274e6,
        })
        .unwrap(),
    );
    let mut sim = common::periodic_cell::<D2>(m, PlaneMode::Strain);
    let mut heat = Heat::new(
        &mut sim,
        &[ThermalMaterial::d16()],
        HeatSettings {
            solver: Solver::None,
            ..HeatSettings::default()
        },
    )
    .unwrap();
    let t_melt = 320.0;
    heat.soften(
        &mut sim,
        0,
        Softening::JohnsonCook {
            t_ref: 293.15,
            t_melt,
            m: 1.0,
        },
    )
    .unwrap();
    // Cyclic stretching, ±2 % strain: plastic work every cycle, no net deformation.
    let mut t_max: f64 = 0.0;
    for k in 0..60_000u64 {
        let rate = if (k / 1000 + 1) % 2 == 0 { 2e-5 } else { -2e-5 };
        sim.deform_periodic(0, rate).unwrap();
        sim.step().unwrap();
        heat.couple(&mut sim).unwrap();
        t_max = heat.temperatures().iter().fold(t_max, |a, &t| a.max(t));
    }
    println!("thermal runaway: peak {t_max:.1} K with zero strength at {t_melt} K");
    assert!(t_max > 310.0, "it heated ({t_max} K)");
    assert!(t_max.is_finite() && t_max < t_melt + 1.0, "{t_max}");
}

/// Degenerate scenes: one automaton, two, a line, bodies without bonds — build and step, or a
/// typed error, never a panic.
fn degenerate<D: Dim>() {
    let d = 1e-3;
    let lat = Lattice::new(common::packing::<D>(), d).unwrap();
    let make = |regions: &[Region]| {
        let mut b = SceneBuilder::<D>::new();
        let id = b.material(Material::duralumin_d16_plastic());
        for (k, r) in regions.iter().enumerate() {
            b.body(&format!("b{k}"), r, &lat, id)?;
        }
        let mut sim = Simulation::new(b.build()?, Settings::default())?;
        if !sim.is_empty() {
            sim.set_velocity(0, D::vec([1.0, 0.5, 0.2]))?;
        }
        sim.run_steps(200)?;
        Ok::<_, McaError>((sim.len(), sim.bonded_count()))
    };
    let tiny = |c: [f64; 3]| Region::ball(c, 0.1 * d);
    let one = make(&[tiny([0.0; 3])]).unwrap();
    assert_eq!(one, (1, 0));
    // Neighbours lie along x in the hexagonal lattice, along (1, 1, 0) in fcc.
    let dir = if D::N == 2 {
        [1.0, 0.0, 0.0]
    } else {
        [0.5f64.sqrt(), 0.5f64.sqrt(), 0.0]
    };
    let segment = |k: f64| {
        if D::N == 2 {
            Region::cuboid([-0.1 * d, -0.1 * d, -1.0], [(k + 0.1) * d, 0.1 * d, 1.0])
        } else {
            Region::Cylinder {
                center: [0.5 * k * d * dir[0], 0.5 * k * d * dir[1], 0.0],
                axis: dir,
                radius: 0.1 * d,
                half_length: (0.5 * k + 0.1) * d,
            }
        }
    };
    let two = make(&[segment(1.0)]).unwrap();
    assert_eq!(two, (2, 1));
    let line = make(&[segment(9.0)]).unwrap();
    assert_eq!(line, (10, 9));
    // Two one-automaton bodies: no bonds at all, they meet as a contact.
    let apart = make(&[tiny([0.0; 3]), tiny([d * dir[0], d * dir[1], 0.0])]).unwrap();
    assert_eq!(apart, (2, 0));
    // An empty region is an error that says so.
    let e = make(&[tiny([0.5 * d, 0.5 * d, 0.5 * d])]).unwrap_err();
    assert!(e.to_string().contains("contains no lattice site"), "{e}");
    println!(
        "degenerate {}: one, two, a line, unbonded bodies: all step",
        common::name::<D>()
    );
}

#[test]
fn d2_degenerate_scenes() {
    degenerate::<D2>();
}
#[test]
fn d3_degenerate_scenes() {
    degenerate::<D3>();
}

/// A scene of a million automata (3D fcc) builds and steps.
#[test]
fn d3_a_million_automata_build_and_step() {
    let t0 = std::time::Instant::now();
    let b = common::block::<D3>(
        Material::duralumin_d16(),
        Packing::Fcc,
        1e-3,
        [79.5, 79.5, 110.5],
    );
    let mut sim = Simulation::new(
        b.build().unwrap(),
        Settings {
            parallelism: Parallelism::Threads(2),
            ..Settings::default()
        },
    )
    .unwrap();
    let built = t0.elapsed().as_secs_f64();
    sim.set_velocity(0, D3::vec([1.0, 0.0, 0.0])).unwrap();
    sim.run_steps(3).unwrap();
    println!(
        "{} automata, {} bonds: built in {built:.1} s, 3 steps in {:.1} s, {:.0} MB",
        sim.len(),
        sim.bonded_count(),
        t0.elapsed().as_secs_f64() - built,
        sim.memory_bytes() as f64 / 1e6
    );
    assert!(sim.len() >= 1_000_000);
    assert!(sim.energy().kinetic.is_finite());
}

/// Weld–break chatter: with a vanishing bond energy and a fracture stress below the yield
/// stress, pairs pressed at yield weld and break again step after step (thousands of events for
/// a few hundred automata), then a fast tear (8 m/s) pulls the blocks apart. The run must stay
/// stable and the ledger closed: a pair that breaks open while closer than the contact distance
/// must not come back as a contact loaded by an overlap no force worked through (the first
/// version did, and in 2D pumped the kinetic energy a hundredfold until the guard stopped it).
fn chatter<D: Dim>() {
    let n = if D::N == 2 { 12.0 } else { 6.0 };
    let m = Material::duralumin_d16()
        .with_plasticity(Plasticity::new(Hardening::Perfect { yield_stress: 20e6 }).unwrap())
        .with_fracture(Fracture::new(10e6, 30e6, BreakLaw::Instantaneous).unwrap())
        .with_bond_energy(1e-3);
    let (mut sim, _, right) = common::pressed_blocks::<D>(m, n, Settings::default());
    sim.prescribe(right, common::moving::<D>([-5.0, 0.0, 0.0]))
        .unwrap();
    sim.run_steps(1500).unwrap();
    sim.prescribe(right, common::moving::<D>([8.0, 0.0, 0.0]))
        .unwrap();
    sim.run_steps(3000).unwrap();
    let e = sim.energy();
    println!(
        "chatter {}: {} automata, {} formed, {} broken; kinetic/external {:.3}, relative \
         imbalance {:.2e}",
        common::name::<D>(),
        sim.len(),
        sim.formed_count(),
        sim.broken_count(),
        e.kinetic / e.external,
        e.relative_imbalance()
    );
    assert!(
        sim.formed_count() > 2 * sim.len() as u64,
        "chatter happened"
    );
    assert!(e.kinetic < e.external);
    assert!(e.relative_imbalance() < 1e-3, "{e:?}");
}

#[test]
fn d2_weld_break_chatter_creates_no_energy() {
    chatter::<D2>();
}
#[test]
fn d3_weld_break_chatter_creates_no_energy() {
    chatter::<D3>();
}
