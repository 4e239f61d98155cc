//! P1: quasi-static uniaxial tension of duralumin D16 (3D bar; 2D plane-stress strip) against the
//! bilinear curve (274 MPa yield, linear to 800 MPa at ε = 0.15), true stress against true strain,
//! with faces that follow the deformation (`Settings::finite_strain`): the elastic slope and the
//! 0.2 % offset yield of the interior within 3 %; σ at true strain 0.05 and 0.10 within 3 % in the
//! interior and from the transmitted force; plastic volume change ≈ 0 (below 2e-3 at 0.10).
//!
//! Known gap: the force-based elastic slope of the 3D bar 13 d wide is 4.6 % low (2D: 1.6 %): the
//! free-surface stiffness deficit measured in E2 (∝ d/W, docs/theory.md §3). Without
//! `finite_strain` the hardening branch is too steep (+10 % at 0.10 in the 3D interior); those
//! figures are printed too. Fracture near σ_t with `Settings::surface_correction`: below.
use crate::common;
use mca::prelude::*;

fn target(e: f64, strain: f64) -> f64 {
    let m = Material::duralumin_d16_plastic();
    m.plasticity
        .expect("plastic")
        .hardening
        .uniaxial_stress(e, strain)
}

fn case<D: Dim>(finite_strain: bool) {
    let setup = mca_fixtures::experiments::TensionSetup {
        max_strain: 0.10,
        increments: 2000,
        relax: 10,
        finite_strain,
        ..Default::default()
    };
    run_case::<D>(&setup, false);
}

/// The P1 figures of `setup`'s bar; asserted with finite strain (the block-level elastic slope
/// too if `block_slope`).
fn run_case<D: Dim>(setup: &mca_fixtures::experiments::TensionSetup, block_slope: bool) {
    let finite_strain = setup.finite_strain;
    let m = Material::duralumin_d16_plastic();
    let e = m.young();
    let k = m.bulk;
    let samples =
        mca_fixtures::experiments::periodic_bar_tension::<D>(m, setup, |_, _| {}).unwrap();
    let tag = format!(
        "{}, {:.0} d wide{}",
        if finite_strain {
            "finite strain"
        } else {
            "fixed faces"
        },
        setup.width / setup.spacing,
        if setup.surface_correction {
            ", surface correction"
        } else {
            ""
        }
    );
    let at = |s: f64| {
        let k = samples.iter().position(|x| x.strain >= s - 1e-9).unwrap();
        samples[k]
    };
    // Elastic slope at true strain 0.002 (below yield, 274/72000 = 3.8e-3).
    let s0 = at(0.002);
    let slope = s0.stress_interior / s0.strain;
    let slope_f = s0.stress_force / s0.strain;
    // Yield: where the interior curve departs from the elastic line by 0.2 % offset.
    let yield_i = samples
        .iter()
        .find(|x| x.strain - x.stress_interior / e > 0.002)
        .map(|x| x.stress_interior)
        .unwrap();
    let yield_t = target(e, 0.002 + 274e6 / e);
    println!("P1 {} ({tag}): elastic slope interior {:.2} GPa ({:+.2} %), by force {:.2} GPa ({:+.2} %); 0.2 % offset yield interior {:.1} MPa (target {:.1}, {:+.2} %)",
        common::name::<D>(), slope / 1e9, 100.0 * (slope / e - 1.0), slope_f / 1e9, 100.0 * (slope_f / e - 1.0),
        yield_i / 1e6, yield_t / 1e6, 100.0 * (yield_i / yield_t - 1.0));
    let mut worst: f64 = 0.0;
    let mut vol: f64 = 0.0;
    for s in [0.05, 0.10] {
        let x = at(s);
        let t = target(e, x.strain);
        let (ei, ef) = (x.stress_interior / t - 1.0, x.stress_force / t - 1.0);
        let plastic_vol = x.volumetric - 3.0 * x.mean_stress / (3.0 * k);
        println!("P1 {} ({tag}): true strain {:.4}: σ interior {:.1} MPa ({:+.2} %), by force {:.1} MPa ({:+.2} %), target {:.1} MPa; plastic volume change {:+.2e}",
            common::name::<D>(), x.strain, x.stress_interior / 1e6, 100.0 * ei, x.stress_force / 1e6, 100.0 * ef, t / 1e6, plastic_vol);
        worst = worst.max(ei.abs()).max(ef.abs());
        vol = vol.max(plastic_vol.abs());
    }
    if !finite_strain {
        return;
    }
    assert!((slope / e - 1.0).abs() < 0.03, "elastic slope {slope}");
    if block_slope {
        assert!(
            (slope_f / e - 1.0).abs() < 0.03,
            "block elastic slope {slope_f}"
        );
    }
    assert!((yield_i / yield_t - 1.0).abs() < 0.03, "yield {yield_i}");
    assert!(worst < 0.03, "hardening branch off by {worst}");
    // ≈ 0: a fifth of the fixed-faces drift (1e-2) at most. In 2D the measure takes the strip's
    // thickness stretch equal to its width stretch, which the model only approximates.
    assert!(vol < 2e-3, "plastic volume change {vol}");
}

#[test]
fn d2_plane_stress() {
    case::<D2>(true);
}
#[test]
fn d3() {
    case::<D3>(true);
}
/// The 3D bar 21 automata wide with the surface correction (the example's default): every P1
/// figure within 3 % by both measures, the block-level elastic slope included (its free-surface
/// deficit falls as d/W: −4.9 % at 13 d uncorrected).
#[test]
fn d3_wide_bar_by_both_measures() {
    let setup = mca_fixtures::experiments::TensionSetup {
        width: 21e-3,
        max_strain: 0.10,
        increments: 2000,
        relax: 10,
        surface_correction: true,
        ..Default::default()
    };
    run_case::<D3>(&setup, true);
}
#[test]
fn fixed_faces_gap_is_printed() {
    case::<D2>(false);
    case::<D3>(false);
}

/// Fracture near σ_t: the D16 bar (Drucker–Prager, σ_t = 800 MPa) pulled to fracture with the
/// surface correction (`Settings::surface_correction`) breaks where the target curve reaches
/// σ_t (true strain 0.15) at a peak block stress within 6 % of σ_t, in a bar 13 automata wide
/// whose block-level measure reads 2–4 % low (the free-surface stiffness deficit, ∝ d/W).
/// Without the correction the bars break at their edges first (3D −17 %, 2D −7 %).
fn fracture<D: Dim>(surface_correction: bool) -> (f64, f64) {
    let m = Material::duralumin_d16_plastic().with_fracture(Fracture::d16());
    let setup = mca_fixtures::experiments::TensionSetup {
        max_strain: 0.20,
        increments: 2000,
        relax: 10,
        surface_correction,
        ..Default::default()
    };
    let samples =
        mca_fixtures::experiments::periodic_bar_tension::<D>(m, &setup, |_, _| {}).unwrap();
    let peak = samples
        .iter()
        .map(|s| s.stress_force)
        .fold(f64::MIN, f64::max);
    let first = samples.iter().find(|s| s.broken > 0).map(|s| s.strain);
    println!(
        "P1 {} fracture (surface correction {surface_correction}): peak block stress {:.1} MPa ({:+.2} % of σ_t), first break at true strain {:?}",
        common::name::<D>(),
        peak / 1e6,
        100.0 * (peak / 800e6 - 1.0),
        first
    );
    (peak, first.unwrap_or(f64::NAN))
}

#[test]
fn d2_fracture_near_sigma_t() {
    let (peak, first) = fracture::<D2>(true);
    assert!((peak / 800e6 - 1.0).abs() < 0.06, "peak {peak}");
    assert!(first > 0.14, "first break at {first}");
}
#[test]
fn d3_fracture_near_sigma_t() {
    let (peak, first) = fracture::<D3>(true);
    assert!((peak / 800e6 - 1.0).abs() < 0.06, "peak {peak}");
    assert!(first > 0.14, "first break at {first}");
}
