//! Study A in 3D: two D16 fcc plates 6.5 × 18 × 2.5 mm, a cylindrical pin without shoulder,
//! non-crossable top and bottom surfaces, the other lateral faces held; rotation alone for some
//! revolutions at ω = 800 1/s, then translation. Writes `N_l(S)` (the number of bonded pairs
//! against the pin path) as CSV and PNG, top-view and cross-section pictures coloured by plate
//! of origin and by initial position across the thickness (the paper's tracer view), the
//! temperature, and a VTK series.
//!
//! Axes: the weld runs along x here (the paper's y), the plates sit side by side in y, z is the
//! thickness.
//!
//! ```text
//! cargo run --release --example fsw3d                       # --quick (default): d = 0.6 mm, ~2 min
//! cargo run --release --example fsw3d -- --paper            # d = 0.1 mm, 5 revolutions, no mass scaling
//! ```
mod common;

use mca::fsw::{two_plates_3d, ContactLaw, Kinematics, PinShape, Plates3, Protocol, Stage, Weld};
use mca::prelude::*;
use mca::thermal::HeatSettings;
use std::fmt::Write as _;

type R<T> = std::result::Result<T, String>;

fn main() {
    if let Err(e) = go() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn go() -> R<()> {
    let (mut d, mut s, mut revs, mut travel, mut v, mut omega, mut threads) =
        (6e-4, 1000.0, 1.0, 4e-3, 0.3, 800.0, 2usize);
    let mut out = "out/fsw3d".to_string();
    let mut pin = "cylinder".to_string();
    let mut it = std::env::args().skip(1);
    let num = |k: &str, v: Option<String>| -> R<f64> {
        let v = v.ok_or(format!("{k} needs a value"))?;
        let x: f64 = v.parse().map_err(|e| format!("{k} {v}: {e}"))?;
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(format!("{k} must be finite and > 0, got {v}"))
        }
    };
    while let Some(k) = it.next() {
        match k.as_str() {
            "--quick" => {}
            "--paper" => {
                d = 1e-4;
                s = 1.0;
                revs = 5.0;
                travel = 10e-3;
            }
            "--spacing" => d = num(&k, it.next())?,
            "--mass-scaling" => s = num(&k, it.next())?,
            "--revolutions" => revs = num(&k, it.next())?,
            "--travel" => travel = num(&k, it.next())?,
            "--v-trans" => v = num(&k, it.next())?,
            "--omega" => omega = num(&k, it.next())?,
            "--threads" => threads = num(&k, it.next())? as usize,
            "--out" => out = it.next().ok_or("--out needs a value")?,
            "--pin" => pin = it.next().ok_or("--pin needs a value")?,
            "--help" | "-h" => {
                println!("fsw3d: study A in 3D\n  --quick (default) d = 0.6 mm, mass scaling 1000, 1 revolution, 4 mm at 0.3 m/s\n  --paper d = 0.1 mm, no mass scaling, 5 revolutions, 10 mm\n  --spacing D --mass-scaling S --revolutions N --travel L --v-trans V (m/s) --omega W (1/s, 800) --threads N --out DIR\n  --pin cylinder|cone|pyramid|pyramid-wide|cone-wings|cylinder-wings (dimensions not published: see docs/fsw.md)");
                return Ok(());
            }
            other => return Err(format!("unknown option {other}; try --help")),
        }
    }
    let dir = common::output_dir(&out)?;
    // Pin shapes (the paper gives them by name only): the cylinder of radius 1.5 mm; a cone
    // from 0.75 mm at the bottom to 1.5 mm at the top; square pyramids of half-width 1.06 mm
    // (diagonal 3 mm) and 1.5 mm, tapering to 0.6 of it at the bottom; and cone or cylinder
    // cores with 3 fins 0.3 mm thick reaching 1.8 mm.
    let t3 = Plates3::default().thickness;
    let shape = match pin.as_str() {
        "cylinder" => None,
        "cone" => Some(PinShape::Cone { r_bottom: 0.75e-3, r_top: 1.5e-3, bottom: 0.0, top: t3 }),
        "pyramid" => Some(PinShape::Pyramid { half_bottom: 0.64e-3, half_top: 1.06e-3, bottom: 0.0, top: t3 }),
        "pyramid-wide" => Some(PinShape::Pyramid { half_bottom: 0.9e-3, half_top: 1.5e-3, bottom: 0.0, top: t3 }),
        "cone-wings" => Some(PinShape::Winged { r_bottom: 0.75e-3, r_top: 1.5e-3, bottom: 0.0, top: t3, wings: 3, reach: 1.8e-3, thickness: 0.3e-3 }),
        "cylinder-wings" => Some(PinShape::Winged { r_bottom: 1.5e-3, r_top: 1.5e-3, bottom: 0.0, top: t3, wings: 3, reach: 1.8e-3, thickness: 0.3e-3 }),
        other => return Err(format!("unknown --pin {other}: cylinder, cone, pyramid, pyramid-wide, cone-wings or cylinder-wings")),
    };
    let plates = Plates3 {
        spacing: d,
        pin_shape: shape,
        ..Plates3::default()
    };
    let settings = Settings {
        mass_scaling: s,
        pair_damping: 0.1,
        parallelism: if threads > 1 {
            Parallelism::Threads(threads)
        } else {
            Parallelism::Sequential
        },
        ..Settings::default()
    };
    let e = |e: McaError| e.to_string();
    let work = two_plates_3d(&plates, settings).map_err(e)?;
    let n = work.sim.len();
    let z_ref: Vec<f64> = work.sim.positions().iter().map(|p| p[2]).collect();
    let kin = Kinematics {
        omega,
        v_trans: v,
        start: 0.0,
        plunge: None,
        ultrasonic: None,
    };
    // Stage 1 is rotation alone while the held faces press the plates onto the pin (a
    // compression of 1e-3, as in 2D: the plates are cut with a hole that just clears the pin);
    // stage 2 is skipped.
    let protocol = Protocol {
        compression: 1e-3,
        compression_time: revs * 2.0 * std::f64::consts::PI / omega,
        hold_time: 0.0,
        travel,
    };
    let heat = HeatSettings {
        dissipation_heat: false,
        ..HeatSettings::default()
    };
    let mut weld = Weld::new(work, kin, ContactLaw::default(), protocol, heat).map_err(e)?;
    let total = weld.total_steps();
    println!(
        "fsw3d: {n} automata (d = {d:.3e} m, mass scaling ×{s}), dt = {:.3e} s, {total} steps; ω = {omega} 1/s for {revs} revolution(s), then {travel:.3e} m at {v} m/s",
        weld.work.sim.dt()
    );
    let mut vtk =
        mca::core::output::vtk::VtkSeries::new(dir.join("vtk"), "fsw3d", false).map_err(e)?;
    let frame_every = (total / 10).max(1);
    let record_every = (total / 300).max(1);
    let pb = common::progress(total, "3D weld");
    let t0 = std::time::Instant::now();
    let mut k = 0u64;
    let mut nl: Vec<(f64, f64, usize)> = Vec::new();
    loop {
        let stage = weld.step().map_err(e)?;
        k += 1;
        if k % record_every == 0 || stage == Stage::Done {
            nl.push((
                weld.work.sim.time(),
                weld.pin_path(),
                weld.work.sim.bonded_count(),
            ));
            if stage == Stage::Welding {
                weld.record().map_err(e)?;
            }
        }
        if k % frame_every == 0 || stage == Stage::Done {
            let t = weld.heat.temperatures().to_vec();
            let plate: Vec<f64> = weld.work.plate.iter().map(|&p| p as f64).collect();
            vtk.write_with(
                &weld.work.sim,
                &[
                    ("temperature", &t),
                    ("plate", &plate),
                    ("z_initial", &z_ref),
                ],
            )
            .map_err(e)?;
        }
        if k % 200 == 0 {
            pb.set_position(k.min(total));
            pb.set_message(format!("{stage:?}"));
        }
        if stage == Stage::Done {
            break;
        }
    }
    pb.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    let sim = &weld.work.sim;
    // N_l(S): the initial drop (during rotation alone) and the slope while travelling.
    let n0 = nl.first().map(|x| x.2).unwrap_or(0);
    let at_start = nl
        .iter()
        .rev()
        .find(|x| x.1 == 0.0)
        .map(|x| x.2)
        .unwrap_or(n0);
    let slope = weld.bonds.slope_after(0.25 * travel);
    let mut csv = String::from("time_s,path_m,bonded_pairs\n");
    for (t, p, b) in &nl {
        let _ = writeln!(csv, "{t:.6e},{p:.6e},{b}");
    }
    std::fs::write(dir.join("nl_s.csv"), csv).map_err(|e| e.to_string())?;
    common::line_plot(
        &dir.join("nl_s.png"),
        "N_l(S): bonded pairs against the pin path (3D)",
        "pin path S (mm)",
        "bonded pairs",
        &[common::Series {
            label: "N_l",
            points: nl
                .iter()
                .filter(|x| x.1 > 0.0)
                .map(|x| (x.1 * 1e3, x.2 as f64))
                .collect(),
            color: (200, 30, 30),
            thin: false,
        }],
    )?;
    // Pictures.
    let pin = weld.tool.centre(sim.time());
    let r_pin = plates
        .pin_shape
        .map(|s| s.radius())
        .unwrap_or(plates.pin_radius);
    let pos: Vec<[f64; 3]> = sim.positions().iter().map(|p| [p[0], p[1], p[2]]).collect();
    let plate_c = |p: u8| {
        if p == 0 {
            (40, 90, 200)
        } else {
            (235, 140, 30)
        }
    };
    // Top view: the upper layer (automata within one spacing of the top).
    let zmax = pos.iter().map(|p| p[2]).fold(f64::MIN, f64::max);
    let top: Vec<usize> = (0..n).filter(|&i| pos[i][2] > zmax - 0.75 * d).collect();
    let decor = |bar: Option<(f64, f64, &'static str)>,
                 labels: Option<(&'static str, &'static str)>,
                 circle: bool| common::MapDecor {
        circles: if circle {
            vec![(pin[0], pin[1], r_pin)]
        } else {
            vec![]
        },
        legend: if bar.is_none() {
            vec![
                ("plate y < 0".into(), (40, 90, 200)),
                ("plate y > 0".into(), (235, 140, 30)),
            ]
        } else {
            vec![]
        },
        colorbar: bar,
        labels,
    };
    let window_top = (0.0, plates.length, -plates.width, plates.width);
    common::disc_map(
        &dir.join("top_plates.png"),
        "Top view: material by plate of origin (white: pores)",
        &top.iter()
            .map(|&i| (pos[i][0], pos[i][1]))
            .collect::<Vec<_>>(),
        &top.iter()
            .map(|&i| plate_c(weld.work.plate[i]))
            .collect::<Vec<_>>(),
        0.6 * d,
        window_top,
        &decor(None, None, true),
    )?;
    let temps = weld.heat.temperatures();
    let (tlo, thi) = temps
        .iter()
        .fold((f64::MAX, f64::MIN), |a, &t| (a.0.min(t), a.1.max(t)));
    let thi = thi.max(tlo + 1.0);
    common::disc_map(
        &dir.join("top_temperature.png"),
        "Top view: temperature (K)",
        &top.iter()
            .map(|&i| (pos[i][0], pos[i][1]))
            .collect::<Vec<_>>(),
        &top.iter()
            .map(|&i| common::colormap((temps[i] - tlo) / (thi - tlo)))
            .collect::<Vec<_>>(),
        0.6 * d,
        window_top,
        &decor(Some((tlo, thi, "T (K)")), None, true),
    )?;
    // Cross-section across the weld, half-way along the path travelled.
    let xc = plates.pin_start + 0.5 * travel;
    let slab: Vec<usize> = (0..n)
        .filter(|&i| (pos[i][0] - xc).abs() < 0.5 * d)
        .collect();
    let window_cut = (
        -plates.width,
        plates.width,
        -0.5e-3,
        plates.thickness + 0.5e-3,
    );
    let yz: Vec<(f64, f64)> = slab.iter().map(|&i| (pos[i][1], pos[i][2])).collect();
    let labels = Some(("y across the weld (mm)", "z through the thickness (mm)"));
    common::disc_map(
        &dir.join("section_plates.png"),
        &format!("Cross-section at x = {:.1} mm: plate of origin", xc * 1e3),
        &yz,
        &slab
            .iter()
            .map(|&i| plate_c(weld.work.plate[i]))
            .collect::<Vec<_>>(),
        0.6 * d,
        window_cut,
        &decor(None, labels, false),
    )?;
    common::disc_map(
        &dir.join("section_tracer.png"),
        &format!(
            "Cross-section at x = {:.1} mm: initial height (tracer)",
            xc * 1e3
        ),
        &yz,
        &slab
            .iter()
            .map(|&i| common::colormap(z_ref[i] / plates.thickness))
            .collect::<Vec<_>>(),
        0.6 * d,
        window_cut,
        &decor(
            Some((0.0, plates.thickness * 1e3, "z₀ (mm)")),
            labels,
            false,
        ),
    )?;
    let mut txt = String::new();
    let _ = writeln!(
        txt,
        "fsw3d: {n} automata, d = {d:.3e} m, mass scaling ×{s}, {k} steps in {wall:.1} s"
    );
    let _ = writeln!(txt, "bonded pairs: {n0} at the start, {at_start} after {revs} revolution(s) of rotation alone (initial drop {}), {} at the end", n0 as i64 - at_start as i64, sim.bonded_count());
    let _ = writeln!(
        txt,
        "N_l(S) slope while travelling: {} pairs/m",
        slope.map(|x| format!("{x:.4e}")).unwrap_or("–".into())
    );
    let _ = writeln!(
        txt,
        "bonds broken {} / formed {}; peak temperature {thi:.1} K; tool torque (last) {:.4e} N·m",
        sim.broken_count(),
        sim.formed_count(),
        weld.tool.loads().torque
    );
    print!("{txt}");
    std::fs::write(dir.join("summary.txt"), &txt).map_err(|e| e.to_string())?;
    println!("wrote {}: nl_s.png nl_s.csv top_plates.png top_temperature.png section_plates.png section_tracer.png summary.txt vtk/fsw3d.pvd", dir.display());
    Ok(())
}
