//! N3: the same scene gives bitwise the same state for 1, 2 and 4 threads (two bodies in
//! contact, pulled apart and pushed together, so contacts open and close).
use crate::common;
use mca::prelude::*;

/// Two bonded D16 blocks of `w × w × 4 mm` side by side along x (automata 1 mm apart), with
/// the groups `left` (the first block's outer face) and `right` (the second block from `x =
/// right_from`, m).
fn two_blocks<D: Dim>(
    par: Parallelism,
    w: f64,
    right_from: f64,
) -> (Simulation<D>, GroupId, GroupId) {
    let d = 1e-3;
    let packing = common::packing::<D>();
    let mut b = SceneBuilder::<D>::new();
    let m = b.material(Material::duralumin_d16());
    let lat = Lattice::new(packing, d).unwrap();
    b.body("a", &Region::cuboid([0.0; 3], [w, w, 4e-3]), &lat, m)
        .unwrap();
    b.body(
        "b",
        &Region::cuboid([w, 0.0, 0.0], [2.0 * w, w, 4e-3]),
        &lat,
        m,
    )
    .unwrap();
    let left = b.group("left", &Region::cuboid([-1.0; 3], [0.5e-3, 1.0, 1.0]));
    let right = b.group("right", &Region::cuboid([right_from, -1.0, -1.0], [1.0; 3]));
    let sim = Simulation::new(
        b.build().unwrap(),
        Settings {
            parallelism: par,
            ..Settings::default()
        },
    )
    .unwrap();
    (sim, left, right)
}

fn run<D: Dim>(par: Parallelism) -> (Vec<D::Vector>, Vec<Sym3>, f64) {
    let (mut sim, left, right) = two_blocks::<D>(par, 6e-3, 11.0e-3);
    sim.fix(left).unwrap();
    sim.prescribe(
        right,
        Motion {
            velocity: D::vec([-2.0, 0.3, 0.1]),
            angular_velocity: D::Angular::default(),
            center: D::zero(),
        },
    )
    .unwrap();
    sim.run_steps(500).unwrap();
    sim.prescribe(
        right,
        Motion {
            velocity: D::vec([1.0, 0.0, 0.0]),
            angular_velocity: D::Angular::default(),
            center: D::zero(),
        },
    )
    .unwrap();
    sim.run_steps(500).unwrap();
    (
        sim.positions().to_vec(),
        sim.stresses().to_vec(),
        sim.energy().stored,
    )
}

fn case<D: Dim>() {
    let a = run::<D>(Parallelism::Sequential);
    for t in [1, 2, 4] {
        let b = run::<D>(Parallelism::Threads(t));
        assert!(a.0 == b.0, "positions differ with {t} threads");
        assert!(a.1 == b.1, "stresses differ with {t} threads");
        assert_eq!(a.2.to_bits(), b.2.to_bits());
    }
    println!(
        "N3 {}: 1000 steps bitwise identical for sequential, 1, 2 and 4 threads",
        common::name::<D>()
    );
}

#[test]
fn d2() {
    case::<D2>();
}
#[test]
fn d3() {
    case::<D3>();
}

/// N3 with fracture and re-bonding on: two plastic, breakable, weldable blocks pressed together
/// then torn apart; the whole state (checkpoint bytes) and the event list, in order, are the
/// same for sequential, 1, 2 and 4 threads.
fn events_run<D: Dim>(par: Parallelism, finite_strain: bool) -> (Vec<u8>, Vec<BondEvent>) {
    let (mut sim, right) = common::weldable_blocks::<D>(Settings {
        parallelism: par,
        finite_strain,
        ..Settings::default()
    });
    for v in [-3.0, 3.0] {
        sim.prescribe(right, common::moving::<D>([v, 0.5, 0.0]))
            .unwrap();
        sim.run_steps(1200).unwrap();
    }
    assert!(sim.formed_count() > 0 && sim.broken_count() > 0);
    let events = sim.events().to_vec();
    sim.set_parallelism(Parallelism::Sequential).unwrap();
    (sim.checkpoint(), events)
}

fn events_case<D: Dim>(finite_strain: bool) {
    let (a, ea) = events_run::<D>(Parallelism::Sequential, finite_strain);
    for t in [1, 2, 4] {
        let (b, eb) = events_run::<D>(Parallelism::Threads(t), finite_strain);
        assert!(ea == eb, "events differ with {t} threads");
        assert!(a == b, "state differs with {t} threads");
    }
    let formed = ea.iter().filter(|e| e.kind == EventKind::Bonded).count();
    println!(
        "N3 {}{} with fracture and re-bonding: {} events ({formed} welds), state and events \
         bitwise identical for sequential, 1, 2 and 4 threads",
        common::name::<D>(),
        if finite_strain {
            " (faces following the deformation)"
        } else {
            ""
        },
        ea.len()
    );
}

#[test]
fn d2_with_fracture_and_rebonding() {
    events_case::<D2>(false);
}
#[test]
fn d3_with_fracture_and_rebonding() {
    events_case::<D3>(false);
}
/// The same with finite-strain faces: the sequential face law scatters the stresses and the
/// pass after the radial return the forces, with the face arm; the pool gathers them.
#[test]
fn d2_finite_strain_with_fracture_and_rebonding() {
    events_case::<D2>(true);
}
#[test]
fn d3_finite_strain_with_fracture_and_rebonding() {
    events_case::<D3>(true);
}

/// `Settings::search_exposed_only` in the scene of N3 with fracture and re-bonding (contacts
/// across the interface, bonds broken and formed): the same positions, stresses and events as
/// the search around every automaton.
fn exposed_search_case<D: Dim>() {
    let run = |exposed: bool| {
        let (mut sim, right) = common::weldable_blocks::<D>(Settings {
            search_exposed_only: exposed,
            ..Settings::default()
        });
        for v in [-3.0, 3.0] {
            sim.prescribe(right, common::moving::<D>([v, 0.5, 0.0]))
                .unwrap();
            sim.run_steps(1200).unwrap();
        }
        sim
    };
    let (a, b) = (run(false), run(true));
    assert!(a.formed_count() > 0 && a.broken_count() > 0 && a.neighbour_builds() > 2);
    assert!(a.positions() == b.positions(), "positions differ");
    assert!(a.stresses() == b.stresses(), "stresses differ");
    assert!(a.events() == b.events(), "events differ");
    println!(
        "{}: exposed-only search, {} rebuilds, {} events: bitwise the full search's state",
        common::name::<D>(),
        b.neighbour_builds(),
        b.events().len()
    );
}

#[test]
fn d2_exposed_search_is_the_full_search() {
    exposed_search_case::<D2>();
}
#[test]
fn d3_exposed_search_is_the_full_search() {
    exposed_search_case::<D3>();
}

/// Plasticity without fracture (two plastic blocks pressed and sheared: contacts slide, the
/// material yields): the sequential step, whose pair law scatters the stresses and whose pair
/// correction scatters the forces, against the pool's gathers — bitwise the same state.
fn plastic_case<D: Dim>(finite_strain: bool) {
    let run = |par: Parallelism| {
        let m = Material::duralumin_d16().with_plasticity(
            Plasticity::new(Hardening::Perfect {
                yield_stress: 100e6,
            })
            .unwrap(),
        );
        let n = if D::N == 2 { 10.0 } else { 5.0 };
        let settings = Settings {
            parallelism: par,
            finite_strain,
            ..Settings::default()
        };
        let (mut sim, _, right) = common::pressed_blocks::<D>(m, n, settings);
        for v in [[-3.0, 0.5, 0.2], [-1.0, 2.0, -0.5]] {
            sim.prescribe(right, common::moving::<D>(v)).unwrap();
            sim.run_steps(300).unwrap();
        }
        let yielded = sim.plastic_strain().iter().filter(|&&e| e > 0.0).count();
        sim.set_parallelism(Parallelism::Sequential).unwrap();
        (sim.checkpoint(), yielded)
    };
    let (a, yielded) = run(Parallelism::Sequential);
    assert!(yielded > 0, "the blocks must yield");
    for t in [1, 2] {
        let (b, _) = run(Parallelism::Threads(t));
        assert!(a == b, "plastic state differs with {t} threads");
    }
    println!(
        "{} plastic blocks pressed and sheared{} ({yielded} automata yielded): state bitwise \
         identical for sequential, 1 and 2 threads",
        common::name::<D>(),
        if finite_strain {
            ", faces following the deformation"
        } else {
            ""
        }
    );
}

#[test]
fn d2_plastic_scatter_is_the_gather() {
    plastic_case::<D2>(false);
}
#[test]
fn d3_plastic_scatter_is_the_gather() {
    plastic_case::<D3>(false);
}
#[test]
fn d2_finite_strain_plastic_scatter_is_the_gather() {
    plastic_case::<D2>(true);
}
#[test]
fn d3_finite_strain_plastic_scatter_is_the_gather() {
    plastic_case::<D3>(true);
}

/// Mass scaling at a fixed number of steps is an exact invariance of the step: with masses ×4
/// and the step ×2 (powers of two, so every scaled product is exact) the quasi-static P1 tension
/// through yield gives bitwise the unscaled samples, positions and stresses, and velocities of
/// exactly half. (docs/accuracy.md, study *Resolution and mass scaling*: the changes at other
/// factors are rounding, not inertia.)
#[test]
fn mass_scaling_by_four_is_bitwise_the_unscaled_run() {
    use mca_fixtures::experiments::{TensionRun, TensionSetup};
    let run = |s: f64| {
        let setup = TensionSetup {
            spacing: 1e-3,
            width: 10e-3,
            max_strain: 0.008,
            increments: 80,
            relax: 10,
            mass_scaling: s,
            ..TensionSetup::default()
        };
        let mut r = TensionRun::<D2>::new(Material::duralumin_d16_plastic(), &setup).unwrap();
        while !r.increment().unwrap() {}
        r
    };
    let (a, b) = (run(1.0), run(4.0));
    assert_eq!(b.sim.dt(), 2.0 * a.sim.dt(), "the step grows by √4 exactly");
    assert!(
        a.sim.plastic_strain().iter().any(|&e| e > 1e-3),
        "the bar must flow plastically for the check to cover plasticity"
    );
    assert_eq!(a.samples, b.samples, "tension samples");
    assert_eq!(a.sim.positions(), b.sim.positions(), "positions");
    assert_eq!(a.sim.stresses(), b.sim.stresses(), "stresses");
    let half: Vec<_> = a.sim.velocities().iter().map(|v| v * 0.5).collect();
    assert_eq!(half, b.sim.velocities(), "velocities: exactly half");
    println!(
        "mass scaling ×4 at fixed steps: {} samples, σ = {:.3} MPa at {:.4} strain, bitwise the unscaled run",
        a.samples.len(),
        a.samples.last().unwrap().stress_interior / 1e6,
        a.samples.last().unwrap().strain
    );
}

/// An elastic scene's step leaves the stresses to be computed when they are read (nothing in it
/// reads them). Two elastic blocks pressed and sheared in contact (2D plane strain, with the
/// surface correction): the stresses read on demand — after every step, or only at the end, on
/// one thread or two — are bitwise those of the same run with a sleeping-region setting no
/// automaton ever reaches, whose step homogenizes the stresses itself; positions likewise. The
/// check can fail: a difference of one rounding in any stress component fails it.
fn on_demand_case<D: Dim>() {
    use mca::core::sleep::Sleep;
    let run = |eager: bool, read_every_step: bool, par: Parallelism| {
        let settings = Settings {
            parallelism: par,
            surface_correction: true,
            sleep: eager.then(|| Sleep::new(1e-30, u32::MAX).unwrap()),
            ..Settings::default()
        };
        let n = if D::N == 2 { 10.0 } else { 5.0 };
        let (mut sim, _, right) =
            common::pressed_blocks::<D>(Material::duralumin_d16(), n, settings);
        let mut peak: f64 = 0.0;
        for v in [[-3.0, 0.5, 0.2], [-1.0, 2.0, -0.5]] {
            sim.prescribe(right, common::moving::<D>(v)).unwrap();
            for _ in 0..300 {
                sim.step().unwrap();
                if read_every_step {
                    peak = (0..sim.len())
                        .map(|i| sim.von_mises(i))
                        .fold(peak, f64::max);
                }
            }
        }
        (sim.positions().to_vec(), sim.stresses().to_vec(), peak)
    };
    let eager = run(true, false, Parallelism::Sequential);
    let max_vm = eager.1.iter().map(|s| s.von_mises()).fold(0.0, f64::max);
    assert!(max_vm > 1e6, "the blocks must be loaded: {max_vm:.3e} Pa");
    for (every, par) in [
        (false, Parallelism::Sequential),
        (true, Parallelism::Sequential),
        (false, Parallelism::Threads(2)),
        (true, Parallelism::Threads(2)),
    ] {
        let lazy = run(false, every, par);
        assert!(
            lazy.0 == eager.0,
            "positions differ ({par:?}, read every step {every})"
        );
        assert!(
            lazy.1 == eager.1,
            "stresses differ ({par:?}, read every step {every})"
        );
        if every {
            assert!(
                lazy.2 >= max_vm,
                "the reads during the run saw the end state"
            );
        }
    }
    println!(
        "{} elastic blocks pressed and sheared: stresses on demand (read every step or at the end, \
         1 or 2 threads) bitwise the step's own; max von Mises {:.2} MPa",
        common::name::<D>(),
        max_vm / 1e6
    );
}

#[test]
fn d2_stresses_on_demand_are_the_steps_own() {
    on_demand_case::<D2>();
}
#[test]
fn d3_stresses_on_demand_are_the_steps_own() {
    on_demand_case::<D3>();
}

/// Positions (m), spins (rad/s), stresses (Pa) and the stored energy (J) at the end of a run.
type LanesState = (Vec<[f64; 3]>, Vec<[f64; 3]>, Vec<Sym3>, f64);

/// Two bonded blocks, one gripped and one turned and dragged against it (so bonded pairs stretch,
/// shear and twist, and contacts open and close across the interface), 600 steps; with
/// `scalar_law` the scene records its heat sources, which keeps every pair's kinematics and so
/// runs the scalar pair law (`update_pair`) instead of the lane kernel.
fn lanes_run(par: Parallelism, scalar_law: bool) -> LanesState {
    let (mut sim, left, right) = two_blocks::<D3>(par, 5e-3, 9.0e-3);
    if scalar_law {
        sim.enable_heat_sources();
    }
    sim.fix(left).unwrap();
    sim.prescribe(
        right,
        Motion {
            velocity: D3::vec([-1.5, 0.4, 0.2]),
            angular_velocity: D3::ang([40.0, 15.0, -25.0]),
            center: D3::vec([9.5e-3, 2.5e-3, 2e-3]),
        },
    )
    .unwrap();
    sim.run_steps(600).unwrap();
    (
        sim.positions().iter().map(D3::to3).collect(),
        sim.angular_velocities().iter().map(D3::ang3).collect(),
        sim.stresses().to_vec(),
        sim.energy().stored,
    )
}

/// The 3D law's lane kernel (`mca_core::lanes::bonded_3d`, batches of 8 bonded pairs) in a whole
/// scene: positions, spins, stresses and the stored energy bitwise those of the scalar law, on
/// one thread (the law's sweep) and on two (the pool's chunks).
#[test]
fn d3_law_in_lanes_is_the_scalar_law() {
    for par in [Parallelism::Sequential, Parallelism::Threads(2)] {
        let lanes = lanes_run(par, false);
        let scalar = lanes_run(par, true);
        assert!(lanes.0 == scalar.0, "positions differ ({par:?})");
        assert!(lanes.1 == scalar.1, "spins differ ({par:?})");
        assert!(lanes.2 == scalar.2, "stresses differ ({par:?})");
        assert_eq!(
            lanes.3.to_bits(),
            scalar.3.to_bits(),
            "stored energy ({par:?})"
        );
    }
    println!("3D law in lanes: 600 steps bitwise the scalar law, sequential and 2 threads");
}
