//! Friction stir welding of two D16 duralumin plates in 2D (study A of fsw-scenes.md): a rigid
//! disc pin rotating at ω travels along the joint at V_trans, optionally with an ultrasonic
//! vibration. Writes pictures (material by plate of origin with pores, temperature, equivalent
//! plastic strain, bonded state, N_l(S), tool loads, mass transfer), CSV tables and a VTK series
//! for ParaView, and prints the welding metrics.
//!
//! ```text
//! cargo run --release --example fsw2d                       # --quick (default), a few minutes
//! cargo run --release --example fsw2d -- --v-trans 0.2 --us-amplitude 2 --us-frequency 40e3
//! cargo run --release --example fsw2d -- --paper            # the published scene, hours
//! cargo run --release --example fsw2d -- --help
//! ```
mod common;

use mca::fsw::metrics::{self, WeldRegion};
use mca::fsw::{ContactLaw, Kinematics, Plates, Protocol, Stage, Ultrasonic, Weld};
use mca::prelude::*;
use mca::thermal::HeatSettings;
use std::fmt::Write as _;
use std::path::Path;

type R<T> = std::result::Result<T, String>;

#[derive(Clone, Debug)]
struct Args {
    profile: &'static str,
    out: String,
    v_trans: f64,
    omega: f64,
    us_amplitude: f64,
    us_frequency: f64,
    us_across: bool,
    spacing: f64,
    mass_scaling: f64,
    travel: f64,
    threads: usize,
    frames: usize,
    adiabatic: bool,
    all_heat: bool,
}

fn usage() -> &'static str {
    "fsw2d: 2D friction stir welding of D16 plates (study A)
options:
  --quick               coarse run in a few minutes (default): d = 0.25 mm, mass scaling 100, 5 mm travel
  --paper               published scene: d = 0.1 mm, no mass scaling, 12 mm travel (hours)
  --v-trans V           welding speed (m/s, default 0.4)
  --omega W             pin angular velocity (rad/s, default 1600π)
  --us-amplitude A      ultrasonic velocity amplitude (m/s, default 0: none)
  --us-frequency F      ultrasonic frequency (Hz, default 40e3)
  --us-across           vibrate across the weld instead of along it
  --spacing D           automaton size (m), overrides the profile
  --mass-scaling S      mass scaling factor ≥ 1, overrides the profile
  --travel L            pin travel (m), overrides the profile
  --no-conduction       each automaton keeps its heat (the paper's setting)
  --all-heat            heat also from pin friction, damping and contact friction (default:
                        plastic work only, as in the paper)
  --threads N           worker threads (default 1; results are identical for any N)
  --frames N            VTK frames over the run (default 20)
  --out DIR             output folder (default out/fsw2d)"
}

fn parse() -> R<Args> {
    let mut a = Args {
        profile: "quick",
        out: "out/fsw2d".into(),
        v_trans: 0.4,
        omega: 1600.0 * std::f64::consts::PI,
        us_amplitude: 0.0,
        us_frequency: 40e3,
        us_across: false,
        spacing: f64::NAN,
        mass_scaling: f64::NAN,
        travel: f64::NAN,
        threads: 1,
        frames: 20,
        adiabatic: false,
        all_heat: false,
    };
    let mut it = std::env::args().skip(1);
    let num = |k: &str, v: Option<String>| -> R<f64> {
        let v = v.ok_or(format!("{k} needs a value"))?;
        let x: f64 = v.parse().map_err(|e| format!("{k} {v}: {e}"))?;
        if !x.is_finite() {
            return Err(format!("{k} must be finite, got {v}"));
        }
        Ok(x)
    };
    while let Some(k) = it.next() {
        match k.as_str() {
            "--quick" => a.profile = "quick",
            "--paper" => a.profile = "paper",
            "--v-trans" => a.v_trans = num(&k, it.next())?,
            "--omega" => a.omega = num(&k, it.next())?,
            "--us-amplitude" => a.us_amplitude = num(&k, it.next())?,
            "--us-frequency" => a.us_frequency = num(&k, it.next())?,
            "--us-across" => a.us_across = true,
            "--spacing" => a.spacing = num(&k, it.next())?,
            "--mass-scaling" => a.mass_scaling = num(&k, it.next())?,
            "--travel" => a.travel = num(&k, it.next())?,
            "--no-conduction" => a.adiabatic = true,
            "--all-heat" => a.all_heat = true,
            "--threads" => a.threads = num(&k, it.next())? as usize,
            "--frames" => a.frames = num(&k, it.next())? as usize,
            "--out" => a.out = it.next().ok_or("--out needs a value")?,
            "--help" | "-h" => {
                println!("{}", usage());
                std::process::exit(0);
            }
            other => return Err(format!("unknown option {other}\n{}", usage())),
        }
    }
    let (d, s, l) = match a.profile {
        "paper" => (1e-4, 1.0, 12e-3),
        _ => (2.5e-4, 100.0, 5e-3),
    };
    if a.spacing.is_nan() {
        a.spacing = d;
    }
    if a.mass_scaling.is_nan() {
        a.mass_scaling = s;
    }
    if a.travel.is_nan() {
        a.travel = l;
    }
    if a.v_trans <= 0.0 {
        return Err(format!("--v-trans must be > 0 m/s, got {}", a.v_trans));
    }
    if a.threads == 0 {
        return Err("--threads must be at least 1".into());
    }
    Ok(a)
}

fn main() {
    if let Err(e) = parse().and_then(|a| run(&a)) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run(a: &Args) -> R<()> {
    let e = |e: McaError| e.to_string();
    // The output folder is checked before anything is computed.
    let out = common::output_dir(&a.out)?;
    let plates = Plates {
        spacing: a.spacing,
        ..Plates::default()
    };
    let settings = Settings {
        mass_scaling: a.mass_scaling,
        pair_damping: 0.1,
        parallelism: if a.threads > 1 {
            Parallelism::Threads(a.threads)
        } else {
            Parallelism::Sequential
        },
        ..Settings::default()
    };
    let work = mca::fsw::two_plates_2d(&plates, settings).map_err(e)?;
    let kin = Kinematics {
        omega: a.omega,
        v_trans: a.v_trans,
        start: 0.0,
        ultrasonic: (a.us_amplitude != 0.0).then_some(Ultrasonic {
            amplitude: a.us_amplitude,
            frequency: a.us_frequency,
            across: a.us_across,
        }),
    };
    let protocol = Protocol {
        travel: a.travel,
        ..Protocol::default()
    };
    let heat = HeatSettings {
        dissipation_heat: a.all_heat,
        solver: if a.adiabatic {
            mca::thermal::Solver::None
        } else {
            mca::thermal::Solver::Explicit { safety: 0.9 }
        },
        ..HeatSettings::default()
    };
    let mut weld =
        Weld::new(work, &plates, kin, ContactLaw::default(), protocol, heat).map_err(e)?;
    weld.tool_friction_heat = a.all_heat;
    let n = weld.work.sim.len();
    let total = weld.total_steps();
    println!(
        "fsw2d --{}: {} automata (d = {:.3e} m), dt = {:.3e} s (mass scaling ×{}), {} steps; \
         V_trans = {} m/s, ω = {:.1} rad/s (V_rot/V_trans = {:.1}){}",
        a.profile,
        n,
        a.spacing,
        weld.work.sim.dt(),
        a.mass_scaling,
        total,
        a.v_trans,
        a.omega,
        a.omega * 0.5 * plates.pin_diameter / a.v_trans,
        match kin.ultrasonic {
            Some(u) => format!(
                "; ultrasonic A = {} m/s, ν = {} Hz, D_us = {:.3e} m",
                u.amplitude,
                u.frequency,
                u.displacement()
            ),
            None => String::new(),
        }
    );
    let mut vtk =
        mca::core::output::vtk::VtkSeries::new(out.join("vtk"), "fsw2d", false).map_err(e)?;
    let frame_every = (total / a.frames.max(1) as u64).max(1);
    let record_every = (total / 400).max(1);
    let pb = common::progress(total, "welding");
    let t0 = std::time::Instant::now();
    let mut k = 0u64;
    loop {
        let stage = weld.step().map_err(e)?;
        k += 1;
        if stage == Stage::Welding && k % record_every == 0 {
            weld.record().map_err(e)?;
        }
        if k % frame_every == 0 || stage == Stage::Done {
            let t = weld.heat.temperatures().to_vec();
            let plate: Vec<f64> = weld.work.plate.iter().map(|&p| p as f64).collect();
            vtk.write_with(
                &weld.work.sim,
                &[
                    ("temperature", &t),
                    ("plate", &plate),
                    ("integral_displacement", weld.path.distances()),
                ],
            )
            .map_err(e)?;
        }
        if k % 200 == 0 {
            pb.set_position(k.min(total));
            pb.set_message(format!("{:?}", stage));
        }
        if stage == Stage::Done {
            break;
        }
    }
    pb.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    println!(
        "  {} steps in {:.1} s ({:.2e} automaton-steps/s)",
        k,
        wall,
        (k as f64 * n as f64) / wall
    );
    report(a, &weld, &plates, &out, wall)
}

fn report(a: &Args, weld: &Weld, plates: &Plates, out: &Path, wall: f64) -> R<()> {
    let sim = &weld.work.sim;
    let n = sim.len();
    let d = plates.spacing;
    let r_pin = 0.5 * plates.pin_diameter;
    let pin = weld.tool.centre(sim.time());
    let xy: Vec<(f64, f64)> = sim.positions().iter().map(|p| (p[0], p[1])).collect();
    let centres: Vec<[f64; 2]> = xy.iter().map(|&(x, y)| [x, y]).collect();
    let radii: Vec<f64> = sim.diameters().iter().map(|d| 0.5 * d).collect();
    let m = |e: metrics::MetricError| e.to_string();
    // Porosity: the band |y| < R behind the pin, from past the start hole to the pin's wake.
    let x_lo = plates.pin_start + r_pin + d;
    let x_hi = pin[0] - r_pin - d;
    let cell = d / 8.0;
    let porosity = if x_hi > x_lo + 2.0 * d {
        let region = WeldRegion::new([x_lo, -r_pin], [x_hi, r_pin]).map_err(m)?;
        let now = metrics::solid_fraction(&centres, &radii, &region, cell).map_err(m)?;
        // The intact packing, measured the same way in the reference configuration far from
        // the pin.
        let reference: Vec<[f64; 2]> = sim
            .reference_positions()
            .iter()
            .map(|p| [p[0], p[1]])
            .collect();
        let w = x_hi - x_lo;
        let x_ref = plates.length - 2.0 * d - w;
        let intact_region = WeldRegion::new([x_ref, -r_pin], [x_ref + w, r_pin]).map_err(m)?;
        let intact =
            metrics::solid_fraction(&reference, &radii, &intact_region, cell).map_err(m)?;
        Some((metrics::porosity(now, intact).map_err(m)?, x_lo, x_hi))
    } else {
        None
    };
    let l_tool = std::f64::consts::PI * plates.pin_diameter;
    let mt = metrics::mass_transfer(weld.path.distances(), l_tool, 0.05).map_err(m)?;
    let (x_mix_lo, x_mix_hi) = match porosity {
        Some((_, lo, hi)) => (lo, hi),
        None => (plates.pin_start, pin[0]),
    };
    let profile = metrics::mixing_profile(
        &centres,
        &weld.work.plate,
        1,
        (x_mix_lo, x_mix_hi),
        0,
        (-2.0 * r_pin, 2.0 * r_pin, 24),
    )
    .map_err(m)?;
    let mixing = metrics::mixing_index(&profile);
    let reference: Vec<[f64; 2]> = sim
        .reference_positions()
        .iter()
        .map(|p| [p[0], p[1]])
        .collect();
    let width = metrics::stirred_width(
        &reference,
        weld.path.distances(),
        0.15 * l_tool,
        0.0,
        1,
        weld.tool.advancing_sign(),
        0.95,
    )
    .map_err(m)?;
    let temps = weld.heat.temperatures();
    let peak = metrics::temperature_peak(temps, &centres, [pin[0], pin[1]]).map_err(m)?;
    let side = metrics::side_of(peak.offset, 0, 1, weld.tool.advancing_sign());
    let slope = weld
        .bonds
        .slope_after(plates.pin_diameter.min(0.5 * a.travel));
    let ledger = weld.heat.ledger();
    let mech = sim.energy();
    let loads_mean = {
        let s = &weld.samples;
        let k = s.len().max(1) as f64;
        let half = &s[s.len() / 2..];
        let kh = half.len().max(1) as f64;
        (
            half.iter().map(|x| x.loads.torque).sum::<f64>() / kh,
            half.iter().map(|x| x.loads.power).sum::<f64>() / kh,
            half.iter().map(|x| x.loads.force[0]).sum::<f64>() / kh,
            half.iter().map(|x| x.loads.force[1]).sum::<f64>() / kh,
            s.iter().map(|x| x.kinetic_ratio).fold(0.0, f64::max) / k * k,
        )
    };
    let mut txt = String::new();
    let _ = writeln!(txt, "fsw2d --{} (V_trans = {} m/s, ω = {:.2} rad/s, V_rot/V_trans = {:.2}, d = {:.3e} m, mass scaling ×{}, {} automata, travel {:.3e} m, wall {:.1} s)", a.profile, a.v_trans, a.omega, a.omega * r_pin / a.v_trans, d, a.mass_scaling, n, a.travel, wall);
    match porosity {
        Some((p, lo, hi)) => {
            let _ = writeln!(
                txt,
                "weld porosity (|y| < R, x in [{:.2}, {:.2}] mm, raster d/8): {:.4}",
                lo * 1e3,
                hi * 1e3,
                p
            );
        }
        None => {
            let _ = writeln!(
                txt,
                "weld porosity: travel too short for a weld region behind the pin"
            );
        }
    }
    let _ = writeln!(
        txt,
        "mass transfer: {} automata with d/L_tool > 0.15, intense (≥ 0.5) {} = {:.4} of all {}",
        mt.counted, mt.intense, mt.intense_share, n
    );
    let _ = writeln!(
        txt,
        "mixing index across the weld (0 unmixed, 1 fully mixed): {:.4}",
        mixing
    );
    let _ = writeln!(txt, "stirred zone width (95 % quantile, d ≥ 0.15 L_tool): advancing {:.3} mm, retreating {:.3} mm", width.advancing * 1e3, width.retreating * 1e3);
    let _ = writeln!(
        txt,
        "peak temperature {:.1} K at ({:+.3}, {:+.3}) mm from the pin centre: {} the pin, {} side",
        peak.value,
        peak.offset[0] * 1e3,
        peak.offset[1] * 1e3,
        side.0,
        side.1
    );
    let _ = writeln!(
        txt,
        "bonded pairs: {} now; N_l(S) slope over the second half {:?} pairs/m",
        sim.bonded_count(),
        slope.map(|s| (s * 1e3).round() / 1e3)
    );
    let _ = writeln!(txt, "tool loads over the second half: torque {:.4e} N·m, power {:.4e} W, force ({:.3e}, {:.3e}) N per {:.3e} m of thickness", loads_mean.0, loads_mean.1, loads_mean.2, loads_mean.3, sim.thickness());
    let _ = writeln!(
        txt,
        "largest kinetic/stored energy ratio while welding: {:.3e}",
        loads_mean.4
    );
    let _ = writeln!(txt, "bonds broken {} / formed {}; heat: plastic {:.4e} J, dissipation {:.4e} J, tool friction {:.4e} J, imbalance {:.1e} J; mechanical plastic work {:.4e} J", sim.broken_count(), sim.formed_count(), ledger.plastic, ledger.dissipation, ledger.external, ledger.imbalance(), mech.plastic);
    print!("{txt}");
    std::fs::write(out.join("summary.txt"), &txt).map_err(|e| e.to_string())?;
    // Tables.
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
    std::fs::write(out.join("samples.csv"), csv).map_err(|e| e.to_string())?;
    let mut csv = String::from("d_over_L_lo,d_over_L_hi,count\n");
    for (lo, hi, c) in &mt.bins {
        let _ = writeln!(csv, "{lo:.3},{hi:.3},{c}");
    }
    std::fs::write(out.join("mass_transfer.csv"), csv).map_err(|e| e.to_string())?;
    let mut csv = String::from("y_m,fraction_of_plate_y_gt_0,count\n");
    for (y, f, c) in &profile {
        let _ = writeln!(csv, "{y:.6e},{f:.4},{c}");
    }
    std::fs::write(out.join("mixing_profile.csv"), csv).map_err(|e| e.to_string())?;
    // Pictures.
    let window = (0.0, plates.length, -0.5 * plates.width, 0.5 * plates.width);
    let decor = |legend: Vec<(String, (u8, u8, u8))>, bar: Option<(f64, f64, &'static str)>| {
        common::MapDecor {
            circles: vec![(pin[0], pin[1], r_pin)],
            legend,
            colorbar: bar,
        }
    };
    let draw_r = 0.6 * d;
    let plate_colors: Vec<(u8, u8, u8)> = weld
        .work
        .plate
        .iter()
        .map(|&p| {
            if p == 0 {
                (40, 90, 200)
            } else {
                (235, 140, 30)
            }
        })
        .collect();
    common::disc_map(
        &out.join("plates.png"),
        &format!(
            "Material by plate of origin, V_trans = {} m/s (white: pores)",
            a.v_trans
        ),
        &xy,
        &plate_colors,
        draw_r,
        window,
        &decor(
            vec![
                ("plate y < 0".into(), (40, 90, 200)),
                ("plate y > 0".into(), (235, 140, 30)),
            ],
            None,
        ),
    )?;
    let (tlo, thi) = temps
        .iter()
        .fold((f64::MAX, f64::MIN), |a, &t| (a.0.min(t), a.1.max(t)));
    let thi = thi.max(tlo + 1.0);
    let tc: Vec<_> = temps
        .iter()
        .map(|&t| common::colormap((t - tlo) / (thi - tlo)))
        .collect();
    common::disc_map(
        &out.join("temperature.png"),
        "Temperature (K)",
        &xy,
        &tc,
        draw_r,
        window,
        &decor(vec![], Some((tlo, thi, "T (K)"))),
    )?;
    let ep = sim.plastic_strain();
    let ep_hi = ep.iter().cloned().fold(1e-6, f64::max);
    let ec: Vec<_> = ep.iter().map(|&e| common::colormap(e / ep_hi)).collect();
    common::disc_map(
        &out.join("plastic_strain.png"),
        "Equivalent plastic strain (von Mises)",
        &xy,
        &ec,
        draw_r,
        window,
        &decor(vec![], Some((0.0, ep_hi, "ε_p"))),
    )?;
    let counts = sim.bond_counts();
    let bc: Vec<_> = counts
        .iter()
        .map(|&c| common::colormap(c as f64 / 6.0))
        .collect();
    common::disc_map(
        &out.join("bonds.png"),
        "Bonded neighbours per automaton (6 = intact, 0 = loose)",
        &xy,
        &bc,
        draw_r,
        window,
        &decor(vec![], Some((0.0, 6.0, "bonds"))),
    )?;
    let series = |f: &dyn Fn(&mca::fsw::Sample) -> f64| -> Vec<(f64, f64)> {
        weld.samples.iter().map(|s| (s.path * 1e3, f(s))).collect()
    };
    common::line_plot(
        &out.join("nl_s.png"),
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
        &out.join("tool_loads.png"),
        "Tool loads",
        "pin path S (mm)",
        "torque (mN·m) and power (W)",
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
        &out.join("mass_transfer.png"),
        "Mass transfer: automata by integral displacement",
        "integral displacement / pin circumference",
        "automata",
        &[common::Series {
            label: "count per 0.05 bin",
            points: mt
                .bins
                .iter()
                .map(|&(lo, hi, c)| (0.5 * (lo + hi), c as f64))
                .collect(),
            color: (30, 120, 60),
            thin: false,
        }],
    )?;
    println!("  wrote {}: plates.png temperature.png plastic_strain.png bonds.png nl_s.png tool_loads.png mass_transfer.png, summary.txt samples.csv mass_transfer.csv mixing_profile.csv, vtk/fsw2d.pvd", out.display());
    Ok(())
}
