//! Spatial ordering (performance issue: "periodic spatial reordering of automata and pairs"):
//! renumbering the automata mid-run changes the numbering and the order of the floating-point
//! sums, nothing else; it is deterministic, survives a checkpoint, and a Morton order brings the
//! two ends of each pair close in memory.
use crate::common;
use mca::prelude::*;
use mca::Permutation;

/// A reproducible shuffle of `n` indices.
fn shuffle(n: usize, seed: u64) -> Permutation {
    Permutation::shuffled(n, seed).unwrap()
}

/// Two plastic blocks pushed into each other then sheared: contacts form and slide, the
/// material yields. `renumber` is applied between the two halves of the run.
fn pressed_run<D: Dim>(renumber: impl FnOnce(&mut Simulation<D>)) -> Simulation<D> {
    let m = Material::duralumin_d16().with_plasticity(
        Plasticity::new(Hardening::Perfect {
            yield_stress: 100e6,
        })
        .unwrap(),
    );
    let n = if D::N == 2 { 10.0 } else { 5.0 };
    let (mut sim, _, right) = common::pressed_blocks::<D>(m, n, Settings::default());
    sim.prescribe(right, common::moving::<D>([-3.0, 0.5, 0.2]))
        .unwrap();
    sim.run_steps(400).unwrap();
    renumber(&mut sim);
    sim.prescribe(right, common::moving::<D>([-1.0, 2.0, -0.5]))
        .unwrap();
    sim.run_steps(400).unwrap();
    sim
}

fn contacts<D: Dim>(sim: &Simulation<D>) -> usize {
    sim.pairs()
        .iter()
        .filter(|p| p.kind == PairKind::Contact)
        .count()
}

/// Largest difference between `a` and `b` (`a` numbered as in the scene, `b` renumbered),
/// relative to the largest magnitude of `a`.
fn rel_diff(a: &[f64], b: &[f64], b_scene: &[u32], width: usize) -> f64 {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut worst = 0.0f64;
    for (k, &s) in b_scene.iter().enumerate() {
        for c in 0..width {
            worst = worst.max((a[s as usize * width + c] - b[k * width + c]).abs());
        }
    }
    worst / scale
}

fn same_physics<D: Dim>() {
    let plain = pressed_run::<D>(|_| {});
    let shuffled = pressed_run::<D>(|sim| {
        let p = shuffle(sim.len(), 7);
        let before = contacts(sim);
        sim.permute(&p).unwrap();
        assert_eq!(contacts(sim), before, "the shuffle changed the contacts");
        assert_eq!(sim.scene_indices(), p.order());
    });
    assert!(contacts(&plain) > 0, "the blocks never touched");
    let flat = |v: &[D::Vector]| -> Vec<f64> {
        v.iter()
            .flat_map(|x| (0..D::N).map(move |k| x[k]))
            .collect()
    };
    let disp = |sim: &Simulation<D>| -> Vec<f64> {
        sim.positions()
            .iter()
            .zip(sim.reference_positions())
            .flat_map(|(x, r)| (0..D::N).map(move |k| x[k] - r[k]))
            .collect()
    };
    let stress = |sim: &Simulation<D>| -> Vec<f64> {
        sim.stresses()
            .iter()
            .flat_map(|s| [s.xx, s.yy, s.zz, s.xy, s.yz, s.xz])
            .collect()
    };
    let order = shuffled.scene_indices();
    let dx = rel_diff(&disp(&plain), &disp(&shuffled), order, D::N);
    let dv = rel_diff(
        &flat(plain.velocities()),
        &flat(shuffled.velocities()),
        order,
        D::N,
    );
    let ds = rel_diff(&stress(&plain), &stress(&shuffled), order, 6);
    let dp = rel_diff(plain.plastic_strain(), shuffled.plastic_strain(), order, 1);
    let (ea, eb) = (plain.energy(), shuffled.energy());
    let de = ((ea.stored - eb.stored) / ea.stored).abs();
    println!(
        "{}: shuffled after 400 of 800 steps ({} automata, {} contacts, max plastic strain \
         {:.3e}): relative differences displacement {dx:.1e}, velocity {dv:.1e}, stress \
         {ds:.1e}, plastic strain {dp:.1e}, stored energy {de:.1e}",
        common::name::<D>(),
        plain.len(),
        contacts(&plain),
        plain.plastic_strain().iter().fold(0.0f64, |m, &v| m.max(v)),
    );
    // Rounding of sums taken in another order, grown over 400 steps: far below any physical
    // difference (a wrongly converted pair history shows at 1e-2 and above).
    for (what, d) in [
        ("displacement", dx),
        ("velocity", dv),
        ("stress", ds),
        ("plastic strain", dp),
        ("stored energy", de),
    ] {
        assert!(d < 1e-8, "{what} differs by {d:e} after the shuffle");
    }
}

#[test]
fn d2_a_shuffle_mid_run_changes_only_rounding() {
    same_physics::<D2>();
}
#[test]
fn d3_a_shuffle_mid_run_changes_only_rounding() {
    same_physics::<D3>();
}

/// The scene of N3 with fracture and re-bonding, reordered every 600 steps; a checkpoint is
/// taken 300 steps after a reorder.
fn reordered_events_run<D: Dim>(par: Parallelism, restore_at: Option<u64>) -> (Vec<u8>, usize) {
    let (mut sim, right) = common::weldable_blocks::<D>(Settings {
        parallelism: par,
        ..Settings::default()
    });
    // Shuffled at the start, so that the reorders have something to do.
    sim.permute(&shuffle(sim.len(), 11)).unwrap();
    let mut moved = 0;
    for v in [-3.0, 3.0] {
        sim.prescribe(right, common::moving::<D>([v, 0.5, 0.0]))
            .unwrap();
        for _ in 0..2 {
            sim.run_steps(300).unwrap();
            if restore_at == Some(sim.steps()) {
                sim = Simulation::restore(&sim.checkpoint()).unwrap();
                sim.set_parallelism(par).unwrap();
            }
            sim.run_steps(300).unwrap();
            let p = sim.reorder().unwrap();
            moved += p
                .order()
                .iter()
                .enumerate()
                .filter(|(k, &o)| *k as u32 != o)
                .count();
        }
    }
    assert!(sim.formed_count() > 0 && sim.broken_count() > 0);
    sim.set_parallelism(Parallelism::Sequential).unwrap();
    (sim.checkpoint(), moved)
}

fn reorder_deterministic<D: Dim>() {
    let (a, moved) = reordered_events_run::<D>(Parallelism::Sequential, None);
    assert!(moved > 0, "the reorders moved nothing");
    for t in [1, 2] {
        let (b, _) = reordered_events_run::<D>(Parallelism::Threads(t), None);
        assert!(a == b, "reordered state differs with {t} threads");
    }
    let (c, _) = reordered_events_run::<D>(Parallelism::Sequential, Some(900));
    assert!(a == c, "reordered state differs after a checkpoint restore");
    println!(
        "{}: fracture and re-bonding, shuffled then reordered 4 times ({moved} automata moved): \
         bitwise the same for sequential, 1 and 2 threads and across a checkpoint",
        common::name::<D>()
    );
}

#[test]
fn d2_reordering_is_deterministic_and_checkpointed() {
    reorder_deterministic::<D2>();
}
#[test]
fn d3_reordering_is_deterministic_and_checkpointed() {
    reorder_deterministic::<D3>();
}

/// Distances in memory |i − j| between the two ends of the bonded pairs: their median and the
/// share of the pairs within `window` automata.
fn gaps<D: Dim>(sim: &Simulation<D>, window: u32) -> (f64, f64) {
    let mut g: Vec<u32> = sim.pairs().iter().map(|p| p.j.abs_diff(p.i)).collect();
    g.sort_unstable();
    let near = g.iter().filter(|&&d| d <= window).count();
    (g[g.len() / 2] as f64, near as f64 / g.len() as f64)
}

fn morton_locality<D: Dim>() {
    let m = Material::from_e_nu("elastic", 70e9, 0.3, 2700.0).unwrap();
    let size = if D::N == 2 {
        [120.0, 100.0, 1.0]
    } else {
        [24.0, 20.0, 16.0]
    };
    let b = common::block::<D>(m, common::packing::<D>(), 1e-3, size);
    let mut sim = Simulation::new(b.build().unwrap(), Settings::default()).unwrap();
    let w = 64;
    let lattice = gaps(&sim, w);
    sim.permute(&shuffle(sim.len(), 3)).unwrap();
    let shuffled = gaps(&sim, w);
    sim.reorder().unwrap();
    let morton = gaps(&sim, w);
    for p in sim.pairs() {
        assert!(
            p.i < p.j,
            "pair ({}, {}) not stored from its lower end",
            p.i,
            p.j
        );
    }
    println!(
        "{}: {} automata, |i − j| over the bonds (median; share within {w}): lattice order \
         {:.0}, {:.3}; shuffled {:.0}, {:.3}; Morton {:.0}, {:.3}",
        common::name::<D>(),
        sim.len(),
        lattice.0,
        lattice.1,
        shuffled.0,
        shuffled.1,
        morton.0,
        morton.1
    );
    // The curve keeps partners within a few cells: more of them near in memory than the
    // lattice's row-by-row order (whose neighbours across a row or plane are a row or plane
    // apart), and far more than a random order.
    assert!(shuffled.1 < 0.05, "the shuffle left the order local");
    assert!(
        morton.1 > lattice.1,
        "Morton order less local than the lattice's"
    );
    assert!(morton.1 > 10.0 * shuffled.1, "Morton order not local");
}

#[test]
fn d2_morton_order_brings_partners_close() {
    morton_locality::<D2>();
}
#[test]
fn d3_morton_order_brings_partners_close() {
    morton_locality::<D3>();
}

#[test]
fn a_permutation_of_the_wrong_size_is_refused() {
    let m = Material::from_e_nu("elastic", 70e9, 0.3, 2700.0).unwrap();
    let b = common::block::<D2>(m, common::packing::<D2>(), 1e-3, [6.0, 5.0, 1.0]);
    let mut sim = Simulation::new(b.build().unwrap(), Settings::default()).unwrap();
    let err = sim
        .permute(&Permutation::identity(sim.len() + 1))
        .unwrap_err();
    println!("{err}");
    assert!(err.to_string().contains("applied to a simulation of"));
    assert!(Permutation::from_order(vec![1, 1, 0]).is_err());
}
