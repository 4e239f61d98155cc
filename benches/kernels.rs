//! Criterion benchmarks of the contact kernels, in 2D and 3D: the pair update (normal +
//! tangential + rotation; in 3D also 8 pairs at a time in lanes), and the stages of a full step on a bonded block (geometry and
//! mean-stress predictor, pair law, force/stress gather) for N = 1e4 and 1e5, elastic and
//! elastic-plastic, one and two threads, plus the neighbour rebuild.
//!
//! `cargo bench --bench kernels` (all, ~3 min), `cargo bench --bench kernels -- step_3d` (some)
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use mca::core::laws::many_body::{update_pair, LawSettings, Side};
use mca::core::pair::{Pair, PairKind};
use mca::prelude::*;
use std::hint::black_box;

fn pair_update<D: Dim>(c: &mut Criterion) {
    let d = 1e-3;
    let mut n = [0.0; 3];
    n[0] = 0.8;
    n[1] = 0.6;
    let n0 = D::vec(n);
    let p0 = Pair::<D>::new(0, 1, PairKind::Bonded, n0, d, d, d, 0.35 * d * d);
    let mut e = [0.0; 3];
    e[0] = 1e-7;
    e[1] = -2e-7;
    e[2] = 0.5e-7;
    let d1 = n0 * d + D::vec(e);
    let r1 = d1.norm2().sqrt();
    let side = Side::<D> {
        g: 27e9,
        d: 0.6,
        dsm: 1e5,
        pm: 100e9,
        w: D::ang([10.0, -20.0, 30.0]),
    };
    let law = LawSettings {
        dt: 1e-8,
        friction: 0.3,
        rotational_resistance: true,
        thickness_2d: if D::N == 2 { d } else { 0.0 },
        damping: 0.0,
        partial_bonds: false,
    };
    let name = format!("pair_update_{}d_x1000", D::N);
    c.bench_function(&name, |b| {
        b.iter_batched_ref(
            || vec![p0; 1000],
            |ps| {
                for p in ps.iter_mut() {
                    black_box(update_pair(
                        p,
                        black_box(d1),
                        r1,
                        &side,
                        &side,
                        || 1.0,
                        &law,
                    ));
                }
            },
            BatchSize::SmallInput,
        )
    });
}

/// The same 1000 3D pair updates as `pair_update_3d_x1000`, in batches of 8 through the lane
/// kernel (`mca::core::lanes::bonded_3d`, bitwise the scalar law).
fn pair_update_lanes(c: &mut Criterion) {
    use mca::core::lanes::{bonded_3d, Inputs, W};
    let d = 1e-3;
    let n0 = D3::vec([0.8, 0.6, 0.0]);
    let p0 = Pair::<D3>::new(0, 1, PairKind::Bonded, n0, d, d, d, 0.35 * d * d);
    let d1 = n0 * d + D3::vec([1e-7, -2e-7, 0.5e-7]);
    let r1 = d1.norm2().sqrt();
    let w = D3::ang([10.0, -20.0, 30.0]);
    let mut inp = Inputs::default();
    for k in 0..W {
        inp.set_motion(k, &d1, r1, &w, &w);
        inp.gi.0[k] = 27e9;
        inp.gj.0[k] = 27e9;
        inp.di.0[k] = 0.6;
        inp.dj.0[k] = 0.6;
        inp.dsmi.0[k] = 1e5;
        inp.dsmj.0[k] = 1e5;
        inp.pmi.0[k] = 100e9;
        inp.pmj.0[k] = 100e9;
        inp.mr.0[k] = 1.0;
    }
    let law = LawSettings {
        dt: 1e-8,
        friction: 0.3,
        rotational_resistance: true,
        thickness_2d: 0.0,
        damping: 0.0,
        partial_bonds: false,
    };
    c.bench_function("pair_update_3d_lanes_x1000", |b| {
        b.iter_batched_ref(
            || vec![p0; 1000],
            |ps| {
                for batch in ps.chunks_exact_mut(W) {
                    black_box(bonded_3d(batch, black_box(&inp), &law, true, false).is_some());
                }
            },
            BatchSize::SmallInput,
        )
    });
}

/// A bonded block of about `n` automata with a smooth velocity field: elastic D16, or
/// (`plastic`) the full law of a welding run (radial return, Drucker–Prager breaking, contacts).
fn block<D: Dim>(n: usize, plastic: bool, parallelism: Parallelism) -> Simulation<D> {
    let d = 1e-4;
    let packing = if D::N == 2 {
        Packing::Hexagonal
    } else {
        Packing::Fcc
    };
    let side = (n as f64 * packing.cell_volume(d, 1.0)).powf(1.0 / D::N as f64);
    let mut b = SceneBuilder::<D>::new();
    let m = b.material(if plastic {
        Material::duralumin_d16_plastic().with_fracture(Fracture::d16())
    } else {
        Material::duralumin_d16()
    });
    b.body(
        "block",
        &Region::cuboid([0.0; 3], [side; 3]),
        &Lattice::new(packing, d).unwrap(),
        m,
    )
    .unwrap();
    let settings = Settings {
        parallelism,
        ..Settings::default()
    };
    let mut sim = Simulation::new(b.build().unwrap(), settings).unwrap();
    for i in 0..sim.len() {
        let x = D::to3(&sim.positions()[i]);
        sim.set_velocity(
            i,
            D::vec([(x[1] / side * 6.0).sin(), (x[0] / side * 5.0).cos(), 0.3]) * 0.1,
        )
        .unwrap();
    }
    sim.run_steps(3).unwrap();
    sim
}

/// The full step on blocks of 1e4 and 1e5 automata, elastic and elastic-plastic, on one thread
/// and on two (the same state either way: the ratio is the parallel speed-up).
fn full_step<D: Dim>(c: &mut Criterion) {
    for n in [10_000, 100_000] {
        for plastic in [false, true] {
            for threads in [1, 2] {
                let par = if threads == 1 {
                    Parallelism::Sequential
                } else {
                    Parallelism::Threads(threads)
                };
                let mut sim = block::<D>(n, plastic, par);
                let name = format!(
                    "step_{}d_{}_n{}_t{threads}",
                    D::N,
                    if plastic { "plastic" } else { "elastic" },
                    sim.len()
                );
                let t0 = sim.stage_times();
                c.bench_function(&name, |b| b.iter(|| sim.step().unwrap()));
                let t = sim.stage_times();
                let tot = t.total() - t0.total();
                println!(
                    "{name}: share of the step — integrate {:.1} %, neighbours {:.1} %, geometry {:.1} %, pairs {:.1} %, gather {:.1} %",
                    100.0 * (t.integrate - t0.integrate) / tot,
                    100.0 * (t.neighbours - t0.neighbours) / tot,
                    100.0 * (t.geometry - t0.geometry) / tot,
                    100.0 * (t.pairs - t0.pairs) / tot,
                    100.0 * (t.gather - t0.gather) / tot
                );
            }
        }
    }
}

fn neighbour_rebuild<D: Dim>(c: &mut Criterion) {
    let d = 1e-4;
    let packing = if D::N == 2 {
        Packing::Hexagonal
    } else {
        Packing::Fcc
    };
    let side = (10_000f64 * packing.cell_volume(d, 1.0)).powf(1.0 / D::N as f64);
    let pts: Vec<[f64; 3]> = Lattice::new(packing, d)
        .unwrap()
        .sites_in_box([0.0; 3], [side; 3]);
    let name = format!("neighbour_pairs_{}d_n{}", D::N, pts.len());
    c.bench_function(&name, |b| {
        b.iter(|| {
            black_box(mca::core::neighbor::all_pairs_within::<D>(&pts, 1.2 * d, &[None; 3]).len())
        })
    });
}

fn benches(c: &mut Criterion) {
    pair_update::<D2>(c);
    pair_update::<D3>(c);
    pair_update_lanes(c);
    full_step::<D2>(c);
    full_step::<D3>(c);
    neighbour_rebuild::<D2>(c);
    neighbour_rebuild::<D3>(c);
}

criterion_group! {
    name = kernels;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = benches
}
criterion_main!(kernels);
