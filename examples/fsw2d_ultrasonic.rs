//! Study A, ultrasonic assistance: porosity over a grid of vibration amplitudes A_us and
//! frequencies ν_us at V_trans = 0.2 m/s, with the displacement amplitude D_us = A_us/(2πν_us),
//! the temperature level and uniformity of the stirred zone and the stress near the pin.
//!
//! ```text
//! cargo run --release --example fsw2d_ultrasonic               # --quick: 5 runs, d = 0.4 mm (~8 min)
//! cargo run --release --example fsw2d_ultrasonic -- --paper    # 4 × 4 grid, d = 0.1 mm, no mass scaling
//! cargo run --release --example fsw2d_ultrasonic -- --amplitudes 0,3 --frequencies 20e3,80e3
//! ```
mod common;
mod fsw_common;

use fsw_common::{Config, R};
use std::fmt::Write as _;

fn main() {
    if let Err(e) = go() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn go() -> R<()> {
    let mut cfg = Config {
        spacing: 4e-4,
        v_trans: 0.2,
        run: common::RunFlags::threads(2),
        ..Config::default()
    };
    let mut amps = vec![0.0, 2.0, 6.3];
    let mut freqs = vec![20e3, 60e3];
    let mut out = "out/fsw2d_ultrasonic".to_string();
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        match k.as_str() {
            "--quick" => {}
            "--paper" => {
                cfg.spacing = 1e-4;
                cfg.mass_scaling = 1.0;
                cfg.travel = 12e-3;
                amps = vec![0.0, 1.0, 3.0, 6.3];
                freqs = vec![20e3, 40e3, 60e3, 80e3];
            }
            "--amplitudes" => amps = fsw_common::list(&k, it.next())?,
            "--frequencies" => freqs = fsw_common::list(&k, it.next())?,
            "--out" => out = it.next().ok_or("--out needs a value")?,
            "--help" | "-h" => {
                println!(
                    "fsw2d_ultrasonic: porosity over (A_us, ν_us) at V_trans = 0.2 m/s\n  --quick (default) A ∈ {{0, 2, 6.3}} m/s × ν ∈ {{20, 60}} kHz at d = 0.4 mm, mass scaling 100\n  --paper           A ∈ {{0, 1, 3, 6.3}} × ν ∈ {{20, 40, 60, 80}} kHz at d = 0.1 mm, no mass scaling\n  --amplitudes LIST (m/s)  --frequencies LIST (Hz)  --out DIR (default out/fsw2d_ultrasonic)\n{}",
                    fsw_common::options_help()
                );
                return Ok(());
            }
            other => {
                if !cfg.option(other, &mut it)? {
                    return Err(format!("unknown option {other}; try --help"));
                }
            }
        }
    }
    if let Some(f) = freqs.iter().find(|&&f| f <= 0.0) {
        return Err(format!("every frequency must be > 0 Hz, got {f}"));
    }
    // (Resumed: the run's own folder.)
    let dir = cfg.run.output(&out)?;
    let mut runs: Vec<(f64, f64)> = Vec::new();
    for &a in &amps {
        if a == 0.0 {
            runs.push((0.0, 0.0));
        } else {
            for &f in &freqs {
                runs.push((a, f));
            }
        }
    }
    let mut table = String::from(
        "a_us_m_s,nu_us_Hz,d_us_m,porosity,intense_share,t_peak_K,t_zone_mean_K,t_zone_std_K,von_mises_near_pin_Pa,torque_Nm,kinetic_ratio,wall_s\n",
    );
    let mut by_freq: Vec<(f64, Vec<(f64, f64)>)> = freqs.iter().map(|&f| (f, Vec::new())).collect();
    let mut base = None;
    for (k, &(a, f)) in runs.iter().enumerate() {
        let c = Config {
            us_amplitude: a,
            us_frequency: if f > 0.0 { f } else { cfg.us_frequency },
            ..cfg.clone()
        };
        let label = format!(
            "A = {a} m/s, ν = {:.0} kHz ({}/{})",
            f / 1e3,
            k + 1,
            runs.len()
        );
        let vtk_dir = if a == 0.0 {
            dir.join("vtk_none")
        } else {
            dir.join(format!("vtk_a{a}_f{:.0}k", f / 1e3))
        };
        let (weld, wall) = fsw_common::run(&c, Some((&vtk_dir, 5)), &label)?;
        let m = weld.metrics(&c.plates()).map_err(|e| e.to_string())?;
        print!("{}", fsw_common::summary(&c, &weld, &m, wall));
        let (tm, ts, vm) = fsw_common::zone_stats(&c, &weld);
        let por = m.porosity.map(|p| p.0).unwrap_or(f64::NAN);
        let d_us = if a == 0.0 {
            0.0
        } else {
            a / (2.0 * std::f64::consts::PI * f)
        };
        let _ = writeln!(table, "{a},{f},{d_us:.4e},{por:.5},{:.5},{:.2},{tm:.2},{ts:.2},{vm:.4e},{:.4e},{:.3e},{wall:.1}", m.mass_transfer.intense_share, m.peak.value, m.mean_loads.torque, m.kinetic_ratio);
        std::fs::write(dir.join("ultrasonic.csv"), &table).map_err(|e| e.to_string())?;
        let prefix = if a == 0.0 {
            "none_".to_string()
        } else {
            format!("a{a}_f{:.0}k_", f / 1e3)
        };
        fsw_common::pictures(&c, &weld, &dir, &prefix)?;
        if a == 0.0 {
            base = Some(por);
        } else if let Some(e) = by_freq.iter_mut().find(|e| e.0 == f) {
            e.1.push((a, por));
        }
    }
    let palette = [
        (200, 30, 30),
        (230, 130, 20),
        (30, 140, 60),
        (30, 80, 200),
        (120, 40, 160),
    ];
    let labels: Vec<String> = by_freq
        .iter()
        .map(|(f, _)| format!("ν_us = {:.0} kHz", f / 1e3))
        .collect();
    let series: Vec<common::Series> = by_freq
        .iter()
        .enumerate()
        .map(|(k, (_, pts))| {
            let mut p = pts.clone();
            if let Some(b) = base {
                p.insert(0, (0.0, b));
            }
            common::Series {
                label: labels[k].as_str(),
                points: p,
                color: palette[k % palette.len()],
                thin: false,
            }
        })
        .collect();
    common::line_plot(
        &dir.join("porosity_grid.png"),
        "Weld porosity with ultrasonic assistance, V_trans = 0.2 m/s",
        "velocity amplitude A_us (m/s)",
        "porosity",
        &series,
    )?;
    println!(
        "wrote {}: ultrasonic.csv, porosity_grid.png, *_temperature.png, *_plates.png …",
        dir.display()
    );
    Ok(())
}
