//! Friction stir welding of two D16 duralumin plates in 2D (study A of fsw-scenes.md): a rigid
//! disc pin rotating at ω travels along the joint at V_trans, optionally with an ultrasonic
//! vibration. Writes pictures (material by plate of origin with pores, temperature, equivalent
//! plastic strain, bonded state, N_l(S), tool loads, mass transfer), CSV tables and a VTK series
//! for ParaView, and prints the welding metrics.
//!
//! ```text
//! cargo run --release --example fsw2d                       # --quick (default), ~3 min on 2 cores
//! cargo run --release --example fsw2d -- --v-trans 0.2 --us-amplitude 2 --us-frequency 40e3
//! cargo run --release --example fsw2d -- --paper            # the published scene, hours
//! cargo run --release --example fsw2d -- --help
//! ```
mod common;
mod fsw_common;

use fsw_common::{Config, R};
use std::fmt::Write as _;

fn usage() -> String {
    format!(
        "fsw2d: 2D friction stir welding of D16 plates (study A)
options:
  --quick               coarse run (default): d = 0.25 mm, mass scaling 100, 5 mm travel, 2 threads
  --paper               the published scene: d = 0.1 mm, no mass scaling, 12 mm travel (hours)
{}
  --frames N            VTK frames over the run (default 20)
  --out DIR             output folder (default out/fsw2d)",
        fsw_common::options_help()
    )
}

fn main() {
    if let Err(e) = go() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn go() -> R<()> {
    let mut cfg = Config {
        run: common::RunFlags::threads(2),
        ..Config::default()
    };
    let (mut out, mut frames, mut profile) = ("out/fsw2d".to_string(), 20usize, "quick");
    let mut it = std::env::args().skip(1);
    let mut given = Vec::new();
    while let Some(k) = it.next() {
        match k.as_str() {
            "--quick" => profile = "quick",
            "--paper" => profile = "paper",
            "--out" => out = it.next().ok_or("--out needs a value")?,
            "--frames" => {
                frames = it
                    .next()
                    .ok_or("--frames needs a value")?
                    .parse()
                    .map_err(|e| format!("--frames: {e}"))?
            }
            "--help" | "-h" => {
                println!("{}", usage());
                return Ok(());
            }
            other => {
                if !cfg.option(other, &mut it)? {
                    return Err(format!("unknown option {other}\n{}", usage()));
                }
                given.push(other.to_string());
            }
        }
    }
    if profile == "paper" {
        // The profile's values, unless given explicitly.
        let set = |k: &str| given.iter().any(|g| g == k);
        if !set("--spacing") {
            cfg.spacing = 1e-4;
        }
        if !set("--mass-scaling") {
            cfg.mass_scaling = 1.0;
        }
        if !set("--travel") {
            cfg.travel = 12e-3;
        }
    }
    if cfg.v_trans <= 0.0 {
        return Err(format!("--v-trans must be > 0 m/s, got {}", cfg.v_trans));
    }
    // The output folder is checked before anything is computed.
    // (Resumed: the run's own folder.)
    let dir = cfg.run.output(&out)?;
    let plates = cfg.plates();
    println!(
        "fsw2d --{profile}: d = {:.3e} m, mass scaling ×{}, V_trans = {} m/s, ω = {:.1} rad/s, travel {:.3e} m",
        cfg.spacing, cfg.mass_scaling, cfg.v_trans, cfg.omega, cfg.travel
    );
    let (weld, wall) = fsw_common::run(&cfg, Some((&dir.join("vtk"), frames)), "welding")?;
    let m = weld.metrics(&plates).map_err(|e| e.to_string())?;
    let text = fsw_common::summary(&cfg, &weld, &m, wall);
    print!("{text}");
    std::fs::write(dir.join("summary.txt"), &text).map_err(|e| e.to_string())?;
    let mut csv = String::from(
        "path_m,bonded_pairs,torque_Nm,force_x_N,force_y_N,power_W,t_max_K,kinetic_to_stored\n",
    );
    for s in &weld.samples {
        let _ = writeln!(
            csv,
            "{:.6e},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.3},{:.4e}",
            s.path,
            s.bonded,
            s.loads.torque,
            s.loads.force[0],
            s.loads.force[1],
            s.loads.power,
            s.t_max,
            s.kinetic_ratio
        );
    }
    std::fs::write(dir.join("samples.csv"), csv).map_err(|e| e.to_string())?;
    let mut csv = String::from("d_over_L_lo,d_over_L_hi,count\n");
    for (lo, hi, c) in &m.mass_transfer.bins {
        let _ = writeln!(csv, "{lo:.3},{hi:.3},{c}");
    }
    std::fs::write(dir.join("mass_transfer.csv"), csv).map_err(|e| e.to_string())?;
    let mut csv = String::from("y_m,fraction_of_plate_y_gt_0,count\n");
    for (y, f, c) in &m.mixing_profile {
        let _ = writeln!(csv, "{y:.6e},{f:.4},{c}");
    }
    std::fs::write(dir.join("mixing_profile.csv"), csv).map_err(|e| e.to_string())?;
    let mut files = fsw_common::pictures(&cfg, &weld, &dir, "")?;
    let series = |f: &dyn Fn(&mca::fsw::Sample) -> f64| -> Vec<(f64, f64)> {
        weld.samples.iter().map(|s| (s.path * 1e3, f(s))).collect()
    };
    common::line_plot(
        &dir.join("nl_s.png"),
        "N_l(S): bonded pairs against the pin path",
        "pin path S (mm)",
        "bonded pairs",
        &[common::Series {
            label: "N_l",
            points: series(&|s| s.bonded as f64),
            color: (200, 30, 30),
            thin: false,
        }],
    )?;
    common::line_plot(
        &dir.join("tool_loads.png"),
        "Tool loads (per 2D thickness)",
        "pin path S (mm)",
        "torque (mN·m), power (W)",
        &[
            common::Series {
                label: "torque on the tool (mN·m)",
                points: series(&|s| s.loads.torque * 1e3),
                color: (30, 80, 200),
                thin: false,
            },
            common::Series {
                label: "power (W)",
                points: series(&|s| s.loads.power),
                color: (200, 30, 30),
                thin: false,
            },
        ],
    )?;
    common::line_plot(
        &dir.join("mass_transfer.png"),
        "Mass transfer: automata by integral displacement",
        "integral displacement / pin circumference",
        "automata per 0.05 bin",
        &[common::Series {
            label: "welding stage",
            points: m
                .mass_transfer
                .bins
                .iter()
                .map(|&(lo, hi, c)| (0.5 * (lo + hi), c as f64))
                .collect(),
            color: (30, 120, 60),
            thin: false,
        }],
    )?;
    files.extend(["nl_s.png", "tool_loads.png", "mass_transfer.png"].map(String::from));
    println!(
        "wrote {}: {}, summary.txt, samples.csv, mass_transfer.csv, mixing_profile.csv, vtk/fsw2d.pvd",
        dir.display(),
        files.join(" ")
    );
    Ok(())
}
