//! Quasi-static uniaxial tension of duralumin D16 to fracture: the MCA stress–strain curve
//! (interior and block-level) against the material's bilinear target, as CSV and PNG, with the
//! yield stress, the stresses at 5 % and 10 % true strain, the fracture stress and their errors.
//!
//! ```text
//! cargo run --release --example duralumin_tension               # 3D fcc bar, about 4 minutes
//! cargo run --release --example duralumin_tension -- --dim 2    # 2D plane-stress strip, 20 s
//! options: --out DIR (default out/duralumin_tension_{2d,3d}) --width W_in_d (21 in 3D, 13 in 2D)
//!          --increments N (3000)
//!          --fixed-faces (faces and volumes at their reference values, the pre-Nanson model)
//!          --no-surface-correction (surface automata read their stress as (1/Ω) Σ q S b⊗t)
//! ```
mod common;
use mca::prelude::*;
use mca_fixtures::experiments::{TensionRun, TensionSample, TensionSetup};
use std::io::Write;

type R<T> = std::result::Result<T, String>;

struct Args {
    dim: usize,
    out: Option<String>,
    width: f64,
    increments: usize,
    finite_strain: bool,
    surface_correction: bool,
    resume: bool,
    every: Option<u64>,
}

fn parse() -> R<Args> {
    let mut a = Args {
        dim: 3,
        out: None,
        width: 0.0,
        increments: 3000,
        finite_strain: true,
        surface_correction: true,
        resume: false,
        every: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let mut v = || it.next().ok_or(format!("{k} needs a value"));
        match k.as_str() {
            "--dim" => a.dim = v()?.parse().map_err(|e| format!("--dim: {e}"))?,
            "--out" => a.out = Some(v()?),
            "--fixed-faces" => a.finite_strain = false,
            "--no-surface-correction" => a.surface_correction = false,
            "--resume" => {
                a.out = Some(v()?);
                a.resume = true;
            }
            "--checkpoint-every" => {
                let n: u64 = v()?
                    .parse()
                    .map_err(|e| format!("--checkpoint-every: {e}"))?;
                if n == 0 {
                    return Err("--checkpoint-every must be ≥ 1 increment".into());
                }
                a.every = Some(n);
            }
            "--width" => a.width = v()?.parse().map_err(|e| format!("--width: {e}"))?,
            "--increments" => {
                a.increments = v()?.parse().map_err(|e| format!("--increments: {e}"))?
            }
            "-h" | "--help" => {
                println!("duralumin_tension [--dim 2|3] [--out DIR] [--width W (automata; 21 in 3D, 13 in 2D)] [--increments N] [--fixed-faces] [--no-surface-correction]\n  [--checkpoint-every N (increments; default every 300 s and at the end)] [--resume DIR]");
                std::process::exit(0);
            }
            _ => return Err(format!("unknown argument {k}")),
        }
    }
    if a.dim != 2 && a.dim != 3 {
        return Err(format!("--dim must be 2 or 3, got {}", a.dim));
    }
    if a.width == 0.0 {
        // P1 by both measures needs the block-level stiffness deficit of the free surfaces
        // (∝ d/W) under 3 %: 21 automata in 3D (−2.1 %), 13 in 2D (−2.0 %).
        a.width = if a.dim == 3 { 21.0 } else { 13.0 };
    }
    if !(a.width >= 7.0 && a.width.is_finite()) {
        return Err(format!(
            "--width must be at least 7 automata (an interior 3 d from each face), got {}",
            a.width
        ));
    }
    if a.increments < 100 {
        return Err(format!(
            "--increments must be at least 100, got {}",
            a.increments
        ));
    }
    Ok(a)
}

fn run<D: Dim>(a: &Args) -> R<()> {
    let out = common::output_dir(
        a.out
            .as_deref()
            .unwrap_or(&format!("out/duralumin_tension_{}d", D::N)),
    )?;
    let mat = Material::duralumin_d16_plastic().with_fracture(Fracture::d16());
    let e = mat.young();
    let curve = mat.plasticity.clone().expect("plastic").hardening;
    let sy = curve.yield_stress(0.0);
    let target = |strain: f64| curve.uniaxial_stress(e, strain);
    let setup = TensionSetup {
        width: a.width * 1e-3,
        max_strain: 0.20,
        increments: a.increments,
        relax: 10,
        finite_strain: a.finite_strain,
        surface_correction: a.surface_correction,
        ..TensionSetup::default()
    };
    println!(
        "D16 tension, {}D ({}), bar {} automata wide, true strain up to {} in {} increments",
        D::N,
        if D::N == 2 {
            "hexagonal, plane stress"
        } else {
            "fcc"
        },
        a.width,
        setup.max_strain,
        setup.increments
    );
    // Checkpoints between increments into <out>/checkpoints; --resume continues from the newest.
    use mca::core::checkpoint::{CheckpointDir, Schedule};
    let err = |e: McaError| e.to_string();
    let ck_dir = out.join("checkpoints");
    let kind = TensionRun::<D>::checkpoint_kind();
    let key = format!("{}D {setup:?}", D::N);
    let resumed = if a.resume {
        common::resume(&ck_dir, &kind, &key, |r| TensionRun::<D>::decode(r))?
    } else {
        None
    };
    let mut run = match resumed {
        Some((run, _)) => run,
        None => TensionRun::<D>::new(mat, &setup).map_err(err)?,
    };
    let mut ck = CheckpointDir::new(
        &ck_dir,
        2,
        Schedule {
            every_steps: a.every,
            every_seconds: Some(300.0),
        },
    )
    .map_err(err)?;
    let pb = common::progress(setup.increments as u64, "loading");
    while !run.finished() {
        let finished = run.increment().map_err(err)?;
        let k = run.increments_done() as u64;
        pb.set_position(k);
        if finished || ck.due(k) {
            let mut w = common::payload(&key);
            run.encode(&mut w);
            ck.write(k, &w.finish(&kind)).map_err(err)?;
        }
    }
    pb.finish_and_clear();
    let samples: Vec<TensionSample> = run.samples.clone();
    println!("state fingerprint {:016x}", run.sim.fingerprint());
    let csv = out.join("stress_strain.csv");
    let mut f = std::fs::File::create(&csv).map_err(|e| format!("{}: {e}", csv.display()))?;
    writeln!(
        f,
        "true_strain,stress_interior_Pa,stress_block_Pa,target_Pa,broken_bonds,volumetric_strain"
    )
    .map_err(|e| e.to_string())?;
    for s in &samples {
        writeln!(
            f,
            "{:.6e},{:.6e},{:.6e},{:.6e},{},{:.6e}",
            s.strain,
            s.stress_interior,
            s.stress_force,
            target(s.strain),
            s.broken,
            s.volumetric
        )
        .map_err(|e| e.to_string())?;
    }
    let pts = |g: fn(&TensionSample) -> f64| {
        samples
            .iter()
            .map(|s| (s.strain, g(s) / 1e6))
            .collect::<Vec<_>>()
    };
    let tgt: Vec<(f64, f64)> = (0..=200)
        .map(|k| {
            let x = 0.15 * k as f64 / 200.0;
            (x, target(x) / 1e6)
        })
        .collect();
    let png = out.join("stress_strain.png");
    common::line_plot(
        &png,
        &format!("D16 uniaxial tension, MCA {}D", D::N),
        "true strain",
        "true stress (MPa)",
        &[
            common::Series {
                label: "target: 274 MPa yield, 800 MPa at 0.15",
                points: tgt,
                color: (0, 0, 0),
                thin: true,
            },
            common::Series {
                label: "MCA interior",
                points: pts(|s| s.stress_interior),
                color: (200, 30, 30),
                thin: false,
            },
            common::Series {
                label: "MCA block (force / area)",
                points: pts(|s| s.stress_force),
                color: (30, 80, 200),
                thin: false,
            },
        ],
    )?;
    let at = |x: f64| samples.iter().find(|s| s.strain >= x - 1e-9).copied();
    // Elastic slope at true strain 0.002 (below yield, 274/72000 = 3.8e-3), as the P1 test.
    if let Some(s) = at(0.002) {
        let (si, sf) = (s.stress_interior / s.strain, s.stress_force / s.strain);
        println!(
            "elastic slope: interior {:.2} GPa ({:+.2} %), block {:.2} GPa ({:+.2} %), E = {:.2} GPa",
            si / 1e9,
            100.0 * (si / e - 1.0),
            sf / 1e9,
            100.0 * (sf / e - 1.0),
            e / 1e9
        );
    }
    let yield_i = samples
        .iter()
        .find(|s| s.strain - s.stress_interior / e > 0.002)
        .map(|s| s.stress_interior);
    let yt = target(0.002 + sy / e);
    if let Some(y) = yield_i {
        println!(
            "0.2 % offset yield: {:.1} MPa (target {:.1} MPa, {:+.2} %)",
            y / 1e6,
            yt / 1e6,
            100.0 * (y / yt - 1.0)
        );
    }
    for x in [0.05, 0.10] {
        if let Some(s) = at(x) {
            let t = target(s.strain);
            println!("σ at true strain {:.3}: interior {:.1} MPa ({:+.2} %), block {:.1} MPa ({:+.2} %), target {:.1} MPa",
                s.strain, s.stress_interior / 1e6, 100.0 * (s.stress_interior / t - 1.0), s.stress_force / 1e6, 100.0 * (s.stress_force / t - 1.0), t / 1e6);
        }
    }
    let peak = samples
        .iter()
        .cloned()
        .fold(None::<TensionSample>, |b, s| match b {
            Some(b) if b.stress_force >= s.stress_force => Some(b),
            _ => Some(s),
        });
    if let Some(p) = peak {
        let first_break = samples.iter().find(|s| s.broken > 0);
        println!("fracture: peak block stress {:.1} MPa at true strain {:.4} (σ_t = 800 MPa, {:+.2} %); first bond broke at strain {}; {} bonds broken at the end",
            p.stress_force / 1e6, p.strain, 100.0 * (p.stress_force / 800e6 - 1.0),
            first_break.map(|s| format!("{:.4}", s.strain)).unwrap_or("—".into()), samples.last().map(|s| s.broken).unwrap_or(0));
    }
    println!("wrote {} and {}", csv.display(), png.display());
    Ok(())
}

fn main() {
    let r = parse().and_then(|a| {
        if a.dim == 2 {
            run::<D2>(&a)
        } else {
            run::<D3>(&a)
        }
    });
    if let Err(e) = r {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
