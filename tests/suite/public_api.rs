//! A downstream crate's view: build a two-body 3D scene, fix one end, pull the other, step, and
//! read fields, ledger and output through public items only.
use mca::prelude::*;

#[test]
fn build_run_inspect() -> Result<()> {
    let d = 0.5e-3;
    let mut b = SceneBuilder::<D3>::new();
    let al = b.material(Material::from_e_nu("Al", 70e9, 0.33, 2700.0)?);
    let lat = Lattice::new(Packing::Fcc, d)?;
    let a = b.body("a", &Region::cuboid([0.0; 3], [3e-3, 2e-3, 2e-3]), &lat, al)?;
    let c = b.body(
        "b",
        &Region::cuboid([3e-3, 0.0, 0.0], [6e-3, 2e-3, 2e-3]),
        &lat,
        al,
    )?;
    b.interface(a, c, Interface::Bonded);
    let left = b.group("left", &Region::cuboid([-1.0; 3], [0.4e-3, 1.0, 1.0]));
    let right = b.group("right", &Region::cuboid([5.6e-3, -1.0, -1.0], [1.0; 3]));
    let scene = b.build()?;
    let mut sim = Simulation::new(scene, Settings::default())?;
    sim.fix(left)?;
    sim.prescribe(
        right,
        Motion {
            velocity: D3::vec([0.05, 0.0, 0.0]),
            angular_velocity: D3::ang([0.0; 3]),
            center: D3::zero(),
        },
    )?;
    sim.run_steps(400)?;
    let crit = sim.critical_step().expect("computed");
    assert!(sim.dt() <= crit.dt);
    let f = sim.group_force(right)?;
    // Pulled: the material pulls the grip back (negative x).
    assert!(f[0] < 0.0, "{f:?}");
    let i = sim.len() / 2;
    let s = sim.stresses()[i];
    assert!(s.xx > 0.0 && sim.von_mises(i) > 0.0 && sim.mean_stress(i).is_finite());
    assert!(sim.bond_counts().iter().all(|&c| c <= 12));
    assert_eq!(sim.body_names(), &["a".to_string(), "b".to_string()]);
    let e = sim.energy();
    assert!(e.external > 0.0 && e.relative_imbalance() < 1e-3, "{e:?}");
    println!(
        "public API: N = {}, Δt = {:.3e} s ({}), grip force {:.3} N, ledger imbalance {:.2e}",
        sim.len(),
        sim.dt(),
        crit.mode,
        f[0],
        e.relative_imbalance()
    );
    Ok(())
}
