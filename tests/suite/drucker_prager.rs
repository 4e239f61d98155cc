//! F1: Drucker–Prager bond breaking on a small elastic specimen (a fully periodic cell under a
//! homogeneous affine load): bonds start to break in uniaxial tension at σ_t, in uniaxial
//! compression at σ_c, and in pure shear at τ = 2σ_c/((a+1)√3), a = σ_c/σ_t, within 2 %.
use crate::common;
use mca::prelude::*;

/// Load the periodic cell along `dir` (strain increments per axis per unit load) until the first
/// bond starts to break; return the stress component `measure(σ)` of the step before.
fn first_break<D: Dim>(dir: [f64; 3], measure: fn(&Sym3) -> f64) -> (f64, BreakMode) {
    let mat = Material::duralumin_d16().with_fracture(Fracture::d16());
    let mut sim = common::periodic_cell::<D>(mat, PlaneMode::Stress);
    let step = 2e-5;
    let mut prev = 0.0;
    for _ in 0..2000 {
        for k in 0..D::N {
            if dir[k] != 0.0 {
                sim.deform_periodic(k, dir[k] * step).unwrap();
            }
        }
        sim.step().unwrap();
        if let Some(e) = sim.events().first() {
            let EventKind::BreakStarted(mode) = e.kind else {
                panic!("{e:?}")
            };
            return (prev, mode);
        }
        let n = sim.len() as f64;
        let mean = sim
            .stresses()
            .iter()
            .fold(Sym3::default(), |a, s| a.add(&s.scale(1.0 / n)));
        prev = measure(&mean);
    }
    panic!("no bond broke");
}

fn case<D: Dim>() {
    let m = Material::duralumin_d16();
    let nu = m.poisson();
    let (st, sc) = (800e6, 700e6);
    let a = sc / st;
    // Uniaxial stress (3D: lateral −ν; 2D plane stress: lateral −ν).
    let lat = -nu;
    let (t, mt) = first_break::<D>([1.0, lat, if D::N == 3 { lat } else { 0.0 }], |s| s.xx);
    let (c, mc) = first_break::<D>([-1.0, -lat, if D::N == 3 { -lat } else { 0.0 }], |s| -s.xx);
    // Pure shear: principal strains +e, −e (σ = diag(τ, −τ)).
    let (s, ms) = first_break::<D>([1.0, -1.0, 0.0], |s| 0.5 * (s.xx - s.yy));
    let ts = 2.0 * sc / ((a + 1.0) * 3f64.sqrt());
    println!(
        "F1 {}: tension {:.1} MPa (σ_t 800, {:+.2} %, {mt:?}); compression {:.1} MPa (σ_c 700, {:+.2} %, {mc:?}); shear {:.1} MPa (target {:.1}, {:+.2} %, {ms:?})",
        common::name::<D>(), t / 1e6, 100.0 * (t / st - 1.0), c / 1e6, 100.0 * (c / sc - 1.0), s / 1e6, ts / 1e6, 100.0 * (s / ts - 1.0)
    );
    assert!((t / st - 1.0).abs() < 0.02);
    assert!((c / sc - 1.0).abs() < 0.02);
    assert!((s / ts - 1.0).abs() < 0.02);
    assert_eq!(mt, BreakMode::Tension);
    assert_eq!(mc, BreakMode::Compression);
    assert_eq!(ms, BreakMode::Shear);
}

#[test]
fn d2_plane_stress() {
    case::<D2>();
}
#[test]
fn d3() {
    case::<D3>();
}
