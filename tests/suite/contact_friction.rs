//! C1: a block pressed on another across a flat unbonded interface (square / simple cubic packing,
//! so every contact is normal to it: the hexagonal and fcc interfaces interlock) and dragged
//! sideways slides with interface shear τ = μ σ_n (2 %), and the energy ledger, with the friction
//! slip work as one of its accounts, closes. C2: two blocks pressed together elastically do not weld; pressed beyond
//! yield with plastic work ≥ W_b they do, and the weld then carries tension.
use crate::common;
use mca::prelude::*;

fn two_blocks<D: Dim>(
    mat: Material,
    friction: f64,
    flat: bool,
) -> (Simulation<D>, GroupId, GroupId, f64) {
    let d = 1e-3;
    let packing = match (flat, D::N) {
        (true, 2) => Packing::Square,
        (true, _) => Packing::SimpleCubic,
        _ => common::packing::<D>(),
    };
    let per = packing.cell_periods(d);
    let mut b = SceneBuilder::<D>::new();
    let m = b.material(mat);
    let lat = Lattice::new(packing, d).unwrap();
    let w = 12.0 * per[0];
    let h = 3.0 * per[1];
    let depth = if D::N == 3 { 3.0 * per[2] } else { 1.0 };
    let lo = b
        .body(
            "bottom",
            &Region::cuboid(
                [-0.1 * d, -0.1 * d, -0.1 * d],
                [w - 0.1 * d, h - 0.1 * d, depth - 0.1 * d],
            ),
            &lat,
            m,
        )
        .unwrap();
    let hi = b
        .body(
            "top",
            &Region::cuboid(
                [-0.1 * d, h - 0.1 * d, -0.1 * d],
                [w - 0.1 * d, 2.0 * h - 0.1 * d, depth - 0.1 * d],
            ),
            &lat,
            m,
        )
        .unwrap();
    b.interface(lo, hi, Interface::Contact);
    let base = b.group("base", &Region::cuboid([-1.0; 3], [1.0, 0.2 * d, 1.0]));
    let row = if flat { per[1] } else { 0.5 * per[1] };
    let grip = b.group(
        "grip",
        &Region::cuboid([-1.0, 2.0 * h - 0.1 * d - 1.1 * row, -1.0], [1.0; 3]),
    );
    if D::N == 3 {
        b.periodic(2, -0.1 * d, depth).unwrap();
    }
    b.periodic(0, -0.1 * d, w).unwrap();
    let sim = Simulation::new(
        b.build().unwrap(),
        Settings {
            friction,
            local_damping: 0.3,
            ..Settings::default()
        },
    )
    .unwrap();
    (sim, base, grip, h - 0.1 * d - 0.5 * row)
}

fn sliding<D: Dim>() {
    let mu = 0.3;
    let (mut sim, base, grip, y_if) = two_blocks::<D>(Material::duralumin_d16(), mu, true);
    sim.fix(base).unwrap();
    // Press down by 1e-6 m, then drag along x at 1 m/s with the grip's height held.
    sim.prescribe(
        grip,
        Motion {
            velocity: D::vec([0.0, -0.5, 0.0]),
            angular_velocity: D::Angular::default(),
            center: D::zero(),
        },
    )
    .unwrap();
    let n_press = (2e-6 / sim.dt()) as u64;
    sim.run_steps(n_press).unwrap();
    sim.prescribe(
        grip,
        Motion {
            velocity: D::vec([1.0, 0.0, 0.0]),
            angular_velocity: D::Angular::default(),
            center: D::zero(),
        },
    )
    .unwrap();
    let n_slide = (10e-6 / sim.dt()) as u64;
    sim.run_steps(n_slide).unwrap();
    // In the contacts' own frame: Σ S|τ̄| over Σ S|σ̄| of the interface contacts.
    let (mut sn, mut st) = (0.0, 0.0);
    for p in sim.pairs().iter().filter(|p| p.kind == PairKind::Contact) {
        sn += p.area * p.sigma_mean().abs();
        st += p.area * p.tau_mean().norm2().sqrt();
    }
    let ratio = st / sn;
    // Across the interface plane (the contacts have tilted by the slide over their size).
    let f = sim.force_across(1, y_if);
    let e = sim.energy();
    println!("C1 {}: contact frame τ/σ_n = {ratio:.5} (μ = {mu}, {:+.3} %); across the plane |F_x/F_y| = {:.4}; friction work {:.3e} J, ledger imbalance {:.2e}",
        common::name::<D>(), 100.0 * (ratio / mu - 1.0), (f[0] / f[1]).abs(), e.friction, e.relative_imbalance());
    assert!(f[1] < 0.0, "the interface must be in compression");
    assert!((ratio / mu - 1.0).abs() < 0.02);
    assert!(e.friction > 0.0);
    assert!(e.relative_imbalance() < 1e-3);
}

#[test]
fn d2_sliding() {
    sliding::<D2>();
}
#[test]
fn d3_sliding() {
    sliding::<D3>();
}

fn welding<D: Dim>(press: f64) -> (u64, f64) {
    // W_b = 2 MJ/m³ (D16: 50 MJ/m³, reached at ε_p ≈ 0.15): the mechanism at a compression a unit
    // test can afford.
    let mat = Material::duralumin_d16_plastic().with_bond_energy(2e6);
    let (mut sim, base, grip, y_if) = two_blocks::<D>(mat, 0.3, false);
    sim.fix(base).unwrap();
    let v = 2.0;
    sim.prescribe(
        grip,
        Motion {
            velocity: D::vec([0.0, -v, 0.0]),
            angular_velocity: D::Angular::default(),
            center: D::zero(),
        },
    )
    .unwrap();
    sim.run_steps((press / v / sim.dt()) as u64).unwrap();
    let formed = sim.formed_count();
    // Now pull the grip back up: a weld carries tension across the interface.
    sim.prescribe(
        grip,
        Motion {
            velocity: D::vec([0.0, v, 0.0]),
            angular_velocity: D::Angular::default(),
            center: D::zero(),
        },
    )
    .unwrap();
    let mut max_tension: f64 = 0.0;
    for _ in 0..(2.0 * press / v / sim.dt()) as u64 {
        sim.step().unwrap();
        max_tension = max_tension.max(sim.force_across(1, y_if)[1]);
    }
    (formed, max_tension)
}

fn press_and_weld<D: Dim>() {
    // Elastic: a compression of 2e-6 m over 3 rows stays far below yield.
    let (f_el, t_el) = welding::<D>(2e-6);
    // Beyond yield: 0.3 mm of compression (about 3 %) drives the blocks into plastic flow.
    let (f_pl, t_pl) = welding::<D>(0.3e-3);
    println!("C2 {}: elastic press: {f_el} bonds formed, max tension across the interface {t_el:.3e} N; plastic press: {f_pl} bonds formed, max tension {t_pl:.3e} N",
        common::name::<D>());
    assert_eq!(f_el, 0);
    assert!(t_el <= 0.0);
    assert!(f_pl > 0);
    assert!(t_pl > 0.0);
}

#[test]
fn d2_weld() {
    press_and_weld::<D2>();
}
#[test]
fn d3_weld() {
    press_and_weld::<D3>();
}
