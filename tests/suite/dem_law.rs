//! The DEM thermo-mechanical law (docs/theory.md §8): adhesive equilibrium at δ = γ/K, a damped
//! collision whose lost kinetic energy is exactly the heat made, irreversible switching of a
//! between-plates pair to the welded surface, and clear errors for tables that do not cover the
//! temperatures reached.
use mca::prelude::*;
use mca::thermal::{AdhesionSurface, DemLaw, DemMaterial, DemSystem, Surface};

fn two<D: Dim>(law: DemLaw, gap: f64, plates: [u8; 2]) -> DemSystem<D> {
    let r = 1e-4;
    let x = vec![D::zero(), D::vec([2.0 * r + gap, 0.0, 0.0])];
    DemSystem::<D>::new(
        law,
        x,
        vec![r, r],
        plates.to_vec(),
        DemMaterial::al2017(),
        2.0 * r,
        293.15,
        0.05,
    )
    .unwrap()
}

fn adhesive_equilibrium<D: Dim>() {
    let k = 1e6;
    let gamma0 = 0.5;
    let mut law = DemLaw::illustrative(k, gamma0, 1e-3, 293.15, 800.0).unwrap();
    law.damping = 0.5;
    law.range = 0.05;
    let mut s = two::<D>(law, 0.0, [0, 0]);
    for _ in 0..20000 {
        s.step().unwrap();
    }
    let x = s.positions();
    let delta = 2e-4 - (x[1] - x[0]).norm2().sqrt();
    // Raw material cold: γ_C = γ₀ (heating by damping is a few mK).
    let want = gamma0 / k;
    println!(
        "DEM {}D: adhesive overlap {:.6e} m, γ/K = {:.6e} m",
        D::N,
        delta,
        want
    );
    assert!((delta / want - 1.0).abs() < 1e-3);
}

#[test]
fn d2_adhesive_equilibrium() {
    adhesive_equilibrium::<D2>();
}
#[test]
fn d3_adhesive_equilibrium() {
    adhesive_equilibrium::<D3>();
}

fn collision_heat<D: Dim>() {
    let mut law = DemLaw::illustrative(1e6, 0.0, 1e-3, 293.15, 800.0).unwrap();
    law.damping = 0.3;
    law.friction = 0.0;
    let mut s = two::<D>(law, 1e-6, [0, 1]);
    s.set_velocity(0, D::vec([1.0, 0.0, 0.0])).unwrap();
    s.set_velocity(1, D::vec([-1.0, 0.0, 0.0])).unwrap();
    let ke0 = s.kinetic_energy();
    for _ in 0..4000 {
        s.step().unwrap();
    }
    let ke1 = s.kinetic_energy();
    let (stored, made, out) = s.heat_balance();
    let x = s.positions();
    assert!(
        (x[1] - x[0]).norm2().sqrt() > 2e-4,
        "the particles separated again"
    );
    println!(
        "DEM {}D collision: kinetic {ke0:.6e} → {ke1:.6e} J, heat {stored:.6e} J (made {made:.6e}, \
         out {out:.1e}); restitution {:.3}",
        D::N,
        (ke1 / ke0).sqrt()
    );
    assert!(ke1 < 0.9 * ke0);
    // Energy: what the collision lost is the heat (Verlet: to O(dt²)).
    assert!(((ke0 - ke1) - stored).abs() < 2e-3 * (ke0 - ke1));
    // Ledger to round-off of Σ C T (≈ 1e-2 J here against 1e-8 J of heat): 1e-9 as in H3.
    assert!((stored - (made - out)).abs() < 1e-9 * stored);
}

#[test]
fn d2_collision_heat_is_lost_kinetic_energy() {
    collision_heat::<D2>();
}
#[test]
fn d3_collision_heat_is_lost_kinetic_energy() {
    collision_heat::<D3>();
}

#[test]
fn d2_between_plates_pair_welds_for_good() {
    let law = DemLaw::illustrative(1e6, 0.5, 1e-3, 293.15, 800.0).unwrap();
    let mut s = two::<D2>(law, 0.0, [0, 1]);
    assert_eq!(s.surface_of(0, 1), Some(Surface::B));
    s.step().unwrap();
    assert_eq!(s.surface_of(0, 1), Some(Surface::B), "cold: B below A");
    // Hot: B rises to meet A, the pair switches.
    s.set_temperatures(&[700.0, 700.0]).unwrap();
    s.step().unwrap();
    assert_eq!(s.surface_of(0, 1), Some(Surface::A));
    // Cooled again: it stays welded.
    s.set_temperatures(&[293.15, 293.15]).unwrap();
    for _ in 0..10 {
        s.step().unwrap();
    }
    assert_eq!(s.surface_of(0, 1), Some(Surface::A));
    assert_eq!(s.surface_counts(), (1, 0, 0));
}

#[test]
fn dem_bad_input_is_refused() {
    let law = DemLaw::illustrative(1e6, 0.5, 1e-3, 293.15, 500.0).unwrap();
    let mut s = two::<D2>(law.clone(), 0.0, [0, 0]);
    // The illustrative table covers up to 2 T_melt − T_amb = 706.85 K.
    s.set_temperatures(&[800.0, 800.0]).unwrap();
    let e = s.step().unwrap_err().to_string();
    assert!(
        e.contains("outside the adhesion table") && e.contains("800"),
        "{e}"
    );
    let e = DemSystem::<D2>::new(
        law.clone(),
        vec![D2::zero()],
        vec![-1.0],
        vec![0],
        DemMaterial::al2017(),
        1e-4,
        293.15,
        0.1,
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("radius"), "{e}");
    let e = DemSystem::<D2>::new(
        law,
        vec![D2::zero()],
        vec![1e-4],
        vec![0],
        DemMaterial {
            mass_scaling: 0.5,
            ..DemMaterial::al2017()
        },
        1e-4,
        293.15,
        0.1,
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("mass scaling"), "{e}");
    assert!(AdhesionSurface::new(vec![300.0], vec![0.0, 1.0], vec![1.0, 1.0]).is_err());
}

/// A DEM collision checkpointed mid-way (the pair's surface history and damping in the archive)
/// and continued gives bitwise the run that never stopped.
#[test]
fn d2_dem_restart_is_bitwise() {
    use mca::core::checkpoint::{Reader, Writer};
    let mut law = DemLaw::illustrative(1e6, 0.0, 1e-3, 293.15, 800.0).unwrap();
    law.damping = 0.3;
    let mut a = two::<D2>(law, 1e-6, [0, 1]);
    a.set_velocity(0, D2::vec([1.0, 0.2, 0.0])).unwrap();
    a.set_velocity(1, D2::vec([-1.0, 0.0, 0.0])).unwrap();
    for _ in 0..1500 {
        a.step().unwrap();
    }
    let mut w = Writer::new();
    a.encode(&mut w);
    let bytes = w.finish(&DemSystem::<D2>::checkpoint_kind());
    let mut r = Reader::open(&bytes, &DemSystem::<D2>::checkpoint_kind(), "<mem>").unwrap();
    let mut b = DemSystem::<D2>::decode(&mut r).unwrap();
    r.finish().unwrap();
    for _ in 0..2500 {
        a.step().unwrap();
        b.step().unwrap();
    }
    let enc = |s: &DemSystem<D2>| {
        let mut w = Writer::new();
        s.encode(&mut w);
        w.as_bytes().to_vec()
    };
    assert!(enc(&a) == enc(&b), "the restarted DEM run differs");
    assert!(a.positions() == b.positions() && a.temperatures() == b.temperatures());
}
