//! P2: pure shear yields at τ_y = σ_y/√3 (3 %). P3: the plastic work of every automaton equals
//! `∫ σ_Y dε_p` of its curve (1e-6), its sum over Ω equals the ledger's plastic dissipation
//! (1e-9), and with plasticity on the ledger closes: external work = kinetic + stored + plastic
//! (+ numerical damping) to 1e-3 of the work, in a gripped bar pulled into plastic flow.
use crate::common;
use mca::prelude::*;

fn pure_shear<D: Dim>() {
    let mut sim = common::periodic_cell::<D>(Material::duralumin_d16_plastic(), PlaneMode::Strain);
    let mut tau_prev = 0.0;
    let mut tau_y = None;
    for _ in 0..4000 {
        sim.deform_periodic(0, 2e-6).unwrap();
        sim.deform_periodic(1, -2e-6).unwrap();
        sim.step().unwrap();
        let n = sim.len() as f64;
        let s = sim
            .stresses()
            .iter()
            .fold(Sym3::default(), |a, s| a.add(&s.scale(1.0 / n)));
        if sim.plastic_strain().iter().any(|&e| e > 0.0) {
            tau_y = Some(tau_prev);
            break;
        }
        tau_prev = 0.5 * (s.xx - s.yy);
    }
    let tau_y = tau_y.expect("yield in pure shear");
    let want = 274e6 / 3f64.sqrt();
    println!(
        "P2 {}: shear stress at first yield {:.2} MPa (σ_y/√3 = {:.2} MPa, {:+.3} %)",
        common::name::<D>(),
        tau_y / 1e6,
        want / 1e6,
        100.0 * (tau_y / want - 1.0)
    );
    assert!((tau_y / want - 1.0).abs() < 0.03);
}

#[test]
fn d2_pure_shear() {
    pure_shear::<D2>();
}
#[test]
fn d3_pure_shear() {
    pure_shear::<D3>();
}

fn work<D: Dim>(finite_strain: bool) {
    let d = 1e-3;
    let packing = common::packing::<D>();
    let mut b = SceneBuilder::<D>::new();
    if D::N == 2 {
        b.plane(PlaneMode::Stress, d).unwrap();
    }
    let mat = Material::duralumin_d16_plastic();
    let (sy, h) = match &mat.plasticity {
        Some(Plasticity {
            hardening:
                Hardening::Bilinear {
                    yield_stress,
                    modulus,
                },
            ..
        }) => (*yield_stress, *modulus),
        _ => unreachable!(),
    };
    let id = b.material(mat);
    let len = 12e-3;
    b.body(
        "bar",
        &Region::cuboid([0.0; 3], [len, 4e-3, 3e-3]),
        &Lattice::new(packing, d).unwrap(),
        id,
    )
    .unwrap();
    let left = b.group("left", &Region::cuboid([-1.0; 3], [0.6 * d, 1.0, 1.0]));
    let right = b.group(
        "right",
        &Region::cuboid([len - 1.5 * d, -1.0, -1.0], [1.0; 3]),
    );
    let mut sim = Simulation::new(
        b.build().unwrap(),
        Settings {
            local_damping: 0.2,
            finite_strain,
            ..Settings::default()
        },
    )
    .unwrap();
    sim.fix(left).unwrap();
    sim.prescribe(
        right,
        Motion {
            velocity: D::vec([2.0, 0.0, 0.0]),
            angular_velocity: D::Angular::default(),
            center: D::zero(),
        },
    )
    .unwrap();
    let vol0 = sim.volumes().to_vec();
    // Pull to about 3 % strain.
    let steps = (0.03 * len / 2.0 / sim.dt()) as u64;
    sim.run_steps(steps).unwrap();
    let ep = sim.plastic_strain();
    let wp = sim.plastic_work_density();
    let mut worst: f64 = 0.0;
    let mut total = 0.0;
    // With faces that follow, Ω changes in the run (Ω = J Ω₀) and the ledger sums Ω Δw_p step by
    // step: it lies between the sums over the smaller and the larger of Ω₀ and Ω (J monotone).
    let (mut lo, mut hi) = (0.0, 0.0);
    for i in 0..sim.len() {
        let want = sy * ep[i] + 0.5 * h * ep[i] * ep[i];
        if want > 0.0 {
            worst = worst.max((wp[i] - want).abs() / want);
        }
        let v = sim.volumes()[i];
        total += wp[i] * v;
        lo += wp[i] * v.min(vol0[i]);
        hi += wp[i] * v.max(vol0[i]);
    }
    let e = sim.energy();
    let plastic_n = ep.iter().filter(|&&x| x > 0.0).count();
    println!(
        "P3 {}{}: {plastic_n} of {} automata plastic, max ε_p {:.4}; max |w_p − ∫σ_Y dε_p|/w_p = {worst:.2e}; Σ Ω w_p = {total:.4e} J vs ledger {:.4e} J; ledger: external {:.4e} J, kinetic {:.3e}, stored {:.4e}, plastic {:.4e}, numerical {:.3e}, imbalance/W {:.2e}",
        common::name::<D>(), if finite_strain { " finite strain" } else { "" }, sim.len(), ep.iter().cloned().fold(0.0, f64::max), e.plastic, e.external, e.kinetic, e.stored, e.plastic, e.numerical, e.relative_imbalance()
    );
    assert!(plastic_n > 0);
    assert!(worst < 1e-6);
    if finite_strain {
        println!(
            "  Σ Ω₀ w_p … Σ Ω w_p bracket: {lo:.6e} … {hi:.6e} J, ledger {:.6e} J",
            e.plastic
        );
        assert!(e.plastic >= lo * (1.0 - 1e-9) && e.plastic <= hi * (1.0 + 1e-9));
    } else {
        assert!((total - e.plastic).abs() <= 1e-9 * total);
    }
    assert!(e.relative_imbalance() < 1e-3);
}

#[test]
fn d2_plastic_work() {
    work::<D2>(false);
}
#[test]
fn d3_plastic_work() {
    work::<D3>(false);
}
/// The same bar with faces that follow the deformation (`Settings::finite_strain`): the ledger
/// books the pair forces' work on the contact points' displacement, not on the face-frame
/// kinematics that drive the law (it missed 1.2 % / 2.9 % of the work when it did).
#[test]
fn d2_plastic_work_finite_strain() {
    work::<D2>(true);
}
#[test]
fn d3_plastic_work_finite_strain() {
    work::<D3>(true);
}
