//! H1 in 2D and 3D: a duralumin slab whose face is held 100 K above the rest. Writes the
//! temperature profile of both conductance models against the analytic erf profile (PNG and
//! CSV), and prints the L2 error of each model, the effective diffusivity each yields, and the
//! explicit (sub-cycled) against the implicit solver.
//!
//! ```text
//! cargo run --release --example heat_conduction            # ~5 s
//! cargo run --release --example heat_conduction -- --out out/heat --layers 120
//! cargo run --release --example heat_conduction -- --resume out/heat   # after a kill
//! ```
//!
//! Each slab run is a case: finished cases are kept in `<out>/checkpoints` and `--resume <out>`
//! runs only the rest (a case killed in the middle runs again from its start).
mod common;

use mca::prelude::*;
use mca::thermal::{ConductanceModel, Heat, HeatSettings, Solver, ThermalMaterial};
use mca_fixtures::heat as hx;
use std::io::Write;
use std::time::Instant;

type R<T> = std::result::Result<T, String>;

const T0: f64 = 293.15;
const T1: f64 = 393.15;

struct Args {
    out: String,
    layers: usize,
    resume: bool,
}

fn parse() -> R<Args> {
    let mut a = Args {
        out: "out/heat_conduction".into(),
        layers: 70,
        resume: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let mut val = || it.next().ok_or(format!("{k} needs a value"));
        match k.as_str() {
            "--out" => a.out = val()?,
            "--resume" => {
                a.out = val()?;
                a.resume = true;
            }
            "--layers" => a.layers = val()?.parse().map_err(|e| format!("--layers: {e}"))?,
            "--help" | "-h" => {
                println!(
                    "options: --out DIR (default out/heat_conduction), --layers N (default 70), \
                     --resume DIR (reuse the finished cases of the run writing to DIR)"
                );
                std::process::exit(0);
            }
            other => return Err(format!("unknown option {other}; try --help")),
        }
    }
    if a.layers < 20 {
        return Err(format!("--layers must be at least 20, got {}", a.layers));
    }
    Ok(a)
}

struct Run {
    x: Vec<f64>,
    t: Vec<f64>,
    time: f64,
    alpha: f64,
    seconds: f64,
    updates: u64,
}

mca::codec_struct!([] Run { x, t, time, alpha, seconds, updates });

fn run_one<D: Dim>(
    done: &mut common::Finished,
    layers: usize,
    model: ConductanceModel,
    solver: Solver,
) -> R<Run> {
    let packing = Packing::close_packed::<D>();
    run_on::<D>(done, packing, layers, model, solver)
}

/// One slab run, a case of the finished-case ledger.
fn run_on<D: Dim>(
    done: &mut common::Finished,
    packing: Packing,
    layers: usize,
    model: ConductanceModel,
    solver: Solver,
) -> R<Run> {
    let name = format!("{}D {packing:?} {model:?} {solver:?}", D::N);
    done.case(&name, || slab_run::<D>(packing, layers, model, solver))
}

fn slab_run<D: Dim>(
    packing: Packing,
    layers: usize,
    model: ConductanceModel,
    solver: Solver,
) -> R<Run> {
    let s = hx::slab_of::<D>(packing, 1e-4, layers).map_err(|e| e.to_string())?;
    let (mut sim, axis) = (s.sim, s.axis);
    let th = ThermalMaterial::d16();
    let alpha = th.conductivity / (sim.materials()[0].density * th.specific_heat);
    // Diffusion length 2√(αt) = length/5: the far end stays at T0.
    let time = (s.length / 10.0).powi(2) / alpha;
    let settings = HeatSettings {
        model,
        solver,
        ..HeatSettings::default()
    };
    let e = |e: McaError| e.to_string();
    let mut heat = Heat::new(&mut sim, &[th], settings).map_err(e)?;
    heat.fix_temperature(&sim, s.face, T1).map_err(e)?;
    let t0 = Instant::now();
    heat.advance(&sim, time).map_err(e)?;
    Ok(Run {
        x: sim.positions().iter().map(|p| p[axis]).collect(),
        t: heat.temperatures().to_vec(),
        time,
        alpha,
        seconds: t0.elapsed().as_secs_f64(),
        updates: heat.updates(),
    })
}

fn run<D: Dim>(a: &Args, done: &mut common::Finished, out: &std::path::Path) -> R<()> {
    let explicit = Solver::Explicit { safety: 0.9 };
    let cons = run_one::<D>(done, a.layers, ConductanceModel::Consistent, explicit)?;
    let seed = run_one::<D>(done, a.layers, ConductanceModel::Seed, explicit)?;
    let imp = run_one::<D>(
        done,
        a.layers,
        ConductanceModel::Consistent,
        Solver::Implicit {
            dt: cons.time / 200.0,
        },
    )?;
    let (alpha, time) = (cons.alpha, cons.time);
    let err = |r: &Run| hx::slab_error(&r.x, &r.t, time, alpha, T0, T1);
    let fit = |r: &Run| hx::fit_diffusivity(&r.x, &r.t, time, alpha, T0, T1);
    let packing = if D::N == 2 { "hexagonal" } else { "fcc" };
    println!(
        "{}D {packing}, {} automata, λ/(ρc) = {alpha:.4e} m²/s, t = {time:.4e} s",
        D::N,
        cons.x.len()
    );
    for (name, r) in [
        ("consistent (explicit)", &cons),
        ("seed (explicit)", &seed),
        ("consistent (implicit, 200 steps)", &imp),
    ] {
        let (af, resid) = fit(r);
        println!(
            "  {name:34} L2 error {:.3e} of T1 − T0; effective α = {:.4e} m²/s = {:.3} λ/(ρc) \
             (fit residual {:.1e}); {:.3} s",
            err(r),
            af,
            af / alpha,
            resid,
            r.seconds
        );
    }
    let _ = imp.updates;
    // The effective diffusivity of both models on each packing of the dimension.
    let packings: &[Packing] = if D::N == 2 {
        &[Packing::Hexagonal, Packing::Square]
    } else {
        &[Packing::Fcc, Packing::SimpleCubic]
    };
    for &p in packings {
        for model in [ConductanceModel::Consistent, ConductanceModel::Seed] {
            let r = run_on::<D>(done, p, a.layers, model, explicit)?;
            let (af, resid) = hx::fit_diffusivity(&r.x, &r.t, r.time, r.alpha, T0, T1);
            println!(
                "  {:?} packing, {:?} model: effective α = {:.4} λ/(ρc) (fit residual {:.1e})",
                p,
                model,
                af / r.alpha,
                resid
            );
        }
    }
    // CSV: x, analytic, consistent, seed.
    let csv = out.join(format!("profile_{}d.csv", D::N));
    let mut f = std::fs::File::create(&csv).map_err(|e| format!("{}: {e}", csv.display()))?;
    writeln!(f, "x_m,analytic_K,consistent_K,seed_K").map_err(|e| e.to_string())?;
    let mut order: Vec<usize> = (0..cons.x.len()).collect();
    order.sort_by(|&i, &j| cons.x[i].total_cmp(&cons.x[j]));
    for &i in &order {
        let x = cons.x[i];
        writeln!(
            f,
            "{x:.6e},{:.6},{:.6},{:.6}",
            hx::slab_profile(x, time, alpha, T0, T1),
            cons.t[i],
            seed.t[i]
        )
        .map_err(|e| e.to_string())?;
    }
    let pts = |r: &Run| -> Vec<(f64, f64)> {
        let mut last = f64::NAN;
        order
            .iter()
            .filter_map(|&i| {
                // One point per lattice plane.
                if (r.x[i] - last).abs() < 1e-9 {
                    return None;
                }
                last = r.x[i];
                Some((r.x[i] * 1e3, r.t[i] - T0))
            })
            .collect()
    };
    let xmax = cons.x.iter().cloned().fold(0.0, f64::max);
    let exact: Vec<(f64, f64)> = (0..=300)
        .map(|k| {
            let x = xmax * k as f64 / 300.0;
            (x * 1e3, hx::slab_profile(x, time, alpha, T0, T1) - T0)
        })
        .collect();
    let png = out.join(format!("profile_{}d.png", D::N));
    common::line_plot(
        &png,
        &format!("H1 slab, {}D {packing}: face held 100 K above", D::N),
        "distance from the held face (mm)",
        "temperature rise (K)",
        &[
            common::Series {
                label: "analytic erf, α = λ/(ρc)",
                points: exact,
                color: (0, 0, 0),
                thin: true,
            },
            common::Series {
                label: "consistent conductance",
                points: pts(&cons),
                color: (200, 30, 30),
                thin: false,
            },
            common::Series {
                label: "seed model (4 R² surface)",
                points: pts(&seed),
                color: (30, 80, 200),
                thin: false,
            },
        ],
    )?;
    println!("  wrote {} and {}", png.display(), csv.display());
    Ok(())
}

fn main() {
    let go = || -> R<()> {
        let a = parse()?;
        let out = common::output_dir(&a.out)?;
        let key = format!("heat_conduction layers {}", a.layers);
        let mut done = common::Finished::open(&out, "heat_conduction cases", &key, a.resume)?;
        run::<D2>(&a, &mut done, &out)?;
        run::<D3>(&a, &mut done, &out)?;
        Ok(())
    };
    if let Err(e) = go() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
