//! A step allocates nothing once the scene runs (performance issue: a reusable workspace): the
//! allocations made on the stepping thread are counted (`allocation-counter`: a counting global
//! allocator for this test binary, per thread).
use crate::common;
use mca::prelude::*;
/// Allocations on this thread over `n` steps, after `warm` steps that size the buffers.
fn count<D: Dim>(sim: &mut Simulation<D>, warm: u64, n: u64) -> u64 {
    sim.run_steps(warm).unwrap();
    allocation_counter::measure(|| sim.run_steps(n).unwrap()).count_total
}

fn block<D: Dim>(plastic: bool, parallelism: Parallelism) -> Simulation<D> {
    let m = if plastic {
        Material::duralumin_d16_plastic().with_fracture(Fracture::d16())
    } else {
        Material::from_e_nu("elastic", 70e9, 0.3, 2700.0).unwrap()
    };
    let mut b = common::block::<D>(m, common::packing::<D>(), 1e-3, [12.0, 10.0, 6.0]);
    let left = b.group("left", &Region::cuboid([-1.0; 3], [0.5e-3, 1.0, 1.0]));
    let settings = Settings {
        parallelism,
        ..Settings::default()
    };
    let mut sim = Simulation::new(b.build().unwrap(), settings).unwrap();
    sim.prescribe(left, common::moving::<D>([-5.0, 1.0, 0.5]))
        .unwrap();
    sim
}

fn case<D: Dim>() {
    for par in [Parallelism::Sequential, Parallelism::Threads(2)] {
        for plastic in [false, true] {
            let mut sim = block::<D>(plastic, par);
            let n = count(&mut sim, 20, 50);
            println!(
                "{}: {} block, {} automata, {par:?}: {n} allocations in 50 steps",
                common::name::<D>(),
                if plastic {
                    "D16 (plastic, fracture)"
                } else {
                    "elastic"
                },
                sim.len()
            );
            // On the stepping thread: the pool's own queue allocates a block now and then
            // (rayon), and the chunks run on its threads, which this count does not see.
            if par == Parallelism::Sequential {
                assert_eq!(n, 0, "a sequential step allocated");
            }
        }
    }
    // Two bodies pushed into each other: contacts form, the Verlet list is rebuilt.
    let (mut sim, _, right) =
        common::pressed_blocks::<D>(Material::duralumin_d16(), 8.0, Settings::default());
    sim.prescribe(right, common::moving::<D>([-20.0, 5.0, 0.0]))
        .unwrap();
    let builds = sim.neighbour_builds();
    let n = count(&mut sim, 20, 200);
    println!(
        "{}: pressed blocks, {} automata, {} rebuilds: {n} allocations in 200 steps",
        common::name::<D>(),
        sim.len(),
        sim.neighbour_builds() - builds
    );
    assert_eq!(n, 0, "a step with contacts and rebuilds allocated");
}

/// The short 2D weld: the tool's contact forces, friction heat, conduction and softening each
/// step, contacts forming and bonds breaking under the pin.
#[test]
fn a_weld_step_allocates_nothing() {
    use mca::fsw::Stage;
    let (mut weld, _) = common::short_weld_2d(1, 2e-3);
    // Into the welding stage, and 200 steps of it to size the buffers.
    while weld.step().unwrap() != Stage::Welding {}
    for _ in 0..200 {
        weld.step().unwrap();
    }
    let (broken, builds) = (
        weld.work.sim.broken_count(),
        weld.work.sim.neighbour_builds(),
    );
    let n = 1000;
    let info = allocation_counter::measure(|| {
        for _ in 0..n {
            assert_eq!(weld.step().unwrap(), Stage::Welding);
        }
    });
    println!(
        "2D weld: {} allocations ({} bytes) in {n} welding steps ({} bonds broken, {} rebuilds)",
        info.count_total,
        info.bytes_total,
        weld.work.sim.broken_count() - broken,
        weld.work.sim.neighbour_builds() - builds
    );
    // What is left is the amortized growth of the lists a run keeps (the bond event record,
    // the tool's contact list when more automata touch the pin than before): each doubles its
    // capacity when full, so a few allocations per thousand steps, not per step (13 per step
    // before the workspace).
    assert!(
        (info.count_total as f64) <= 2.0 * (n as f64).log2(),
        "{} allocations in {n} steps: more than the growth of the kept lists",
        info.count_total
    );
}

#[test]
fn a_step_allocates_nothing_2d() {
    case::<D2>();
}

#[test]
fn a_step_allocates_nothing_3d() {
    case::<D3>();
}
