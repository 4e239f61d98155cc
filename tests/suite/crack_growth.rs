//! F2: the bonded fraction φ of one pair follows the breaking laws exactly: unstable growth
//! (φ falls by V_crack Δt/ℓ every step once triggered, whatever the load) and stable growth
//! (φ falls by rate × Δε_eq while the criterion holds). F3: a bar pulled apart to complete
//! separation conserves momentum to round-off, and no broken pair carries tension.
use crate::common;
use mca::prelude::*;

fn pair_scene(law: BreakLaw) -> (Simulation<D3>, GroupId) {
    let d = 1e-3;
    let mut b = SceneBuilder::<D3>::new();
    let m = b.material(
        Material::duralumin_d16().with_fracture(Fracture::new(800e6, 700e6, law).unwrap()),
    );
    let lat = Lattice::new(Packing::SimpleCubic, d).unwrap();
    b.body(
        "pair",
        &Region::cuboid([-0.1 * d; 3], [1.5 * d, 0.5 * d, 0.5 * d]),
        &lat,
        m,
    )
    .unwrap();
    let right = b.group("right", &Region::cuboid([0.5 * d, -1.0, -1.0], [1.0; 3]));
    let left = b.group("left", &Region::cuboid([-1.0; 3], [0.5 * d, 1.0, 1.0]));
    let mut sim = Simulation::new(b.build().unwrap(), Settings::default()).unwrap();
    assert_eq!(sim.len(), 2);
    sim.fix(left).unwrap();
    (sim, right)
}

#[test]
fn unstable_law_is_linear_in_time() {
    let v = 300.0;
    let (mut sim, right) = pair_scene(BreakLaw::Unstable { crack_speed: v });
    sim.prescribe(
        right,
        Motion {
            velocity: D3::vec([2.0, 0.0, 0.0]),
            angular_velocity: D3::zero(),
            center: D3::zero(),
        },
    )
    .unwrap();
    let l = sim.pairs()[0].area.sqrt();
    let mut k_trigger = None;
    let mut worst: f64 = 0.0;
    for k in 0..200_000u64 {
        sim.step().unwrap();
        if k_trigger.is_none() && !sim.events().is_empty() {
            k_trigger = Some(k);
            // Stop pulling: the unstable crack runs on whatever the load.
            sim.prescribe(
                right,
                Motion {
                    velocity: D3::zero(),
                    angular_velocity: D3::zero(),
                    center: D3::zero(),
                },
            )
            .unwrap();
        }
        if let Some(k0) = k_trigger {
            let p = sim.pairs()[0];
            if p.kind != PairKind::Bonded {
                break;
            }
            let want = 1.0 - (k - k0 + 1) as f64 * v * sim.dt() / l;
            worst = worst.max((p.phi() - want).abs());
        }
    }
    let k0 = k_trigger.expect("the bond must start to break");
    let ev = sim.take_events();
    println!("F2 unstable: triggered at step {k0}, broken after {} steps (ℓ/(V Δt) = {:.1}); max |φ − φ_law| = {worst:.2e}; events {:?}",
        ev.last().unwrap().step - ev[0].step, l / (v * sim.dt()), ev.iter().map(|e| e.kind).collect::<Vec<_>>());
    assert!(worst < 1e-12);
    assert!(matches!(
        ev.last().unwrap().kind,
        EventKind::Broken(BreakMode::Tension)
    ));
    // Fully broken in tension: no force.
    assert_eq!(sim.pairs()[0].kind, PairKind::Open);
}

#[test]
fn stable_law_follows_the_strain() {
    let rate = 50.0;
    let (mut sim, right) = pair_scene(BreakLaw::Stable { rate });
    sim.prescribe(
        right,
        Motion {
            velocity: D3::vec([2.0, 0.0, 0.0]),
            angular_velocity: D3::zero(),
            center: D3::zero(),
        },
    )
    .unwrap();
    let mut want = 1.0;
    let mut started = false;
    let mut worst: f64 = 0.0;
    let mut r_prev = sim.separation(0, 1)[0];
    for _ in 0..400_000u64 {
        sim.step().unwrap();
        let r = sim.separation(0, 1)[0];
        if started || !sim.events().is_empty() {
            started = true;
            want = (want - rate * (r - r_prev) / r_prev).max(0.0);
            let p = sim.pairs()[0];
            if p.kind != PairKind::Bonded {
                break;
            }
            worst = worst.max((p.phi() - want).abs());
        }
        r_prev = r;
    }
    assert!(started);
    println!(
        "F2 stable: φ followed 1 − rate Σ Δε to {worst:.2e}; {} events",
        sim.events().len()
    );
    assert!(worst < 1e-12);
}

fn separation<D: Dim>() {
    let d = 1e-3;
    let packing = common::packing::<D>();
    let mut b = SceneBuilder::<D>::new();
    let m = b.material(Material::duralumin_d16().with_fracture(Fracture::d16()));
    b.body(
        "bar",
        &Region::cuboid([0.0; 3], [12e-3, 4e-3, 3e-3]),
        &Lattice::new(packing, d).unwrap(),
        m,
    )
    .unwrap();
    let mut sim = Simulation::new(b.build().unwrap(), Settings::default()).unwrap();
    for i in 0..sim.len() {
        let x = sim.positions()[i][0];
        sim.set_velocity(i, D::vec([if x < 6e-3 { -40.0 } else { 40.0 }, 0.0, 0.0]))
            .unwrap();
    }
    let p0 = sim.momentum();
    let scale: f64 = sim.masses().iter().map(|m| m * 40.0).sum();
    let mut worst_p: f64 = 0.0;
    let mut worst_t: f64 = 0.0;
    for _ in 0..3000 {
        sim.step().unwrap();
        worst_p = worst_p.max((sim.momentum() - p0).norm2().sqrt() / scale);
        for p in sim.pairs().iter().filter(|p| !p.is_bonded()) {
            worst_t = worst_t.max(p.sigma_mean());
        }
    }
    let broken = sim.broken_count();
    // The two halves fly apart: nothing holds them.
    let xs: Vec<f64> = sim.positions().iter().map(|p| p[0]).collect();
    println!("F3 {}: {broken} bonds broken, |Δp|/Σm|v| = {worst_p:.2e}, max σ̄ of unbonded pairs {worst_t:.2e} Pa, span {:.2} mm",
        common::name::<D>(), (xs.iter().cloned().fold(f64::MIN, f64::max) - xs.iter().cloned().fold(f64::MAX, f64::min)) * 1e3);
    assert!(broken > 0);
    assert!(worst_p < 1e-13);
    assert!(worst_t <= 0.0);
}

#[test]
fn d2_separation() {
    separation::<D2>();
}
#[test]
fn d3_separation() {
    separation::<D3>();
}
