//! Study A, welding regime: the sweep of the welding speed V_trans at ω = 1600π rad/s. For each
//! speed: porosity, the intense-transfer share, mixing, asymmetry, the temperature peak and the
//! tool loads (a table and plots against V_trans and V_rot/V_trans), the mass-transfer
//! histograms, and the structure pictures of each run.
//!
//! ```text
//! cargo run --release --example fsw2d_regimes                 # --quick: 5 speeds, d = 0.4 mm (~6 min)
//! cargo run --release --example fsw2d_regimes -- --paper      # 7 speeds, d = 0.1 mm, no mass scaling
//! cargo run --release --example fsw2d_regimes -- --speeds 0.1,0.4,1.0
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
        run: common::RunFlags::threads(2),
        ..Config::default()
    };
    let mut speeds = vec![0.1, 0.2, 0.4, 0.6, 1.0];
    let mut out = "out/fsw2d_regimes".to_string();
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        match k.as_str() {
            "--quick" => {}
            "--paper" => {
                cfg.spacing = 1e-4;
                cfg.mass_scaling = 1.0;
                cfg.travel = 12e-3;
                speeds = vec![0.05, 0.1, 0.2, 0.4, 0.6, 0.84, 1.0];
            }
            "--speeds" => speeds = fsw_common::list(&k, it.next())?,
            "--out" => out = it.next().ok_or("--out needs a value")?,
            "--help" | "-h" => {
                println!(
                    "fsw2d_regimes: the V_trans sweep of study A\n  --quick (default) 5 speeds at d = 0.4 mm, mass scaling 100, 5 mm travel\n  --paper 7 speeds at d = 0.1 mm, no mass scaling, 12 mm travel\n  --speeds LIST         V_trans values (m/s)\n  --out DIR             (default out/fsw2d_regimes)\n{}",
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
    if let Some(v) = speeds.iter().find(|&&v| v <= 0.0) {
        return Err(format!("every speed must be > 0 m/s, got {v}"));
    }
    // (Resumed: the run's own folder.)
    let dir = cfg.run.output(&out)?;
    let r_pin = 0.5 * cfg.plates().pin_diameter;
    let mut table = String::from(
        "v_trans_m_s,v_rot_over_v_trans,porosity,intense_share,transferred,vibration_floor,sampled_intense_share,sampled_floor,mixing_index,width_advancing_m,width_retreating_m,t_peak_K,peak_along,peak_across,t_zone_mean_K,t_zone_std_K,nl_slope_per_m,torque_Nm,power_W,kinetic_ratio,wall_s\n",
    );
    let mut rows = Vec::new();
    let mut hist = Vec::new();
    for (k, &v) in speeds.iter().enumerate() {
        let c = Config {
            v_trans: v,
            ..cfg.clone()
        };
        let (weld, wall) = fsw_common::run(
            &c,
            Some((&dir.join(format!("vtk_v{v:.2}")), 5)),
            &format!("V = {v} m/s ({}/{})", k + 1, speeds.len()),
        )?;
        let m = weld.metrics(&c.plates()).map_err(|e| e.to_string())?;
        let text = fsw_common::summary(&c, &weld, &m, wall);
        print!("{text}");
        let (tm, ts, _) = fsw_common::zone_stats(&c, &weld);
        let por = m.porosity.map(|p| p.0).unwrap_or(f64::NAN);
        let _ = writeln!(
            table,
            "{v},{:.3},{:.5},{:.5},{},{:.4},{:.5},{:.4},{:.4},{:.4e},{:.4e},{:.2},{},{},{:.2},{:.2},{:.4e},{:.4e},{:.4e},{:.3e},{:.1}",
            c.omega * r_pin / v,
            por,
            m.mass_transfer.intense_share,
            m.mass_transfer.counted,
            m.vibration_floor,
            m.sampled_transfer.intense_share,
            m.sampled_floor,
            m.mixing_index,
            m.stirred.advancing,
            m.stirred.retreating,
            m.peak.value,
            m.peak_side.0,
            m.peak_side.1,
            tm,
            ts,
            m.nl_slope.unwrap_or(f64::NAN),
            m.mean_loads.torque,
            m.mean_loads.power,
            m.kinetic_ratio,
            wall
        );
        fsw_common::pictures(&c, &weld, &dir, &format!("v{v:.2}_"))?;
        rows.push((
            v,
            c.omega * r_pin / v,
            por,
            m.mass_transfer.intense_share,
            m.peak.value,
            tm,
        ));
        hist.push((
            v,
            m.mass_transfer
                .bins
                .iter()
                .map(|&(lo, hi, n)| (0.5 * (lo + hi), n as f64))
                .collect::<Vec<_>>(),
        ));
        std::fs::write(dir.join("regimes.csv"), &table).map_err(|e| e.to_string())?;
    }
    let palette = [
        (200, 30, 30),
        (230, 130, 20),
        (30, 140, 60),
        (30, 80, 200),
        (120, 40, 160),
        (90, 90, 90),
        (0, 170, 170),
    ];
    let s = |label: &'static str, pts: Vec<(f64, f64)>, c: usize| common::Series {
        label,
        points: pts,
        color: palette[c % palette.len()],
        thin: false,
    };
    common::line_plot(
        &dir.join("porosity_vs_v.png"),
        "Weld porosity against the welding speed",
        "V_trans (m/s)",
        "porosity",
        &[s("porosity", rows.iter().map(|r| (r.0, r.2)).collect(), 0)],
    )?;
    common::line_plot(
        &dir.join("porosity_vs_ratio.png"),
        "Weld porosity against V_rot / V_trans",
        "V_rot / V_trans",
        "porosity",
        &[s("porosity", rows.iter().map(|r| (r.1, r.2)).collect(), 0)],
    )?;
    common::line_plot(
        &dir.join("intense_vs_v.png"),
        "Share of automata in intense mass transfer (d ≥ L_tool/2)",
        "V_trans (m/s)",
        "share of all automata",
        &[s(
            "intense share",
            rows.iter().map(|r| (r.0, r.3)).collect(),
            3,
        )],
    )?;
    common::line_plot(
        &dir.join("temperature_vs_v.png"),
        "Temperature of the stirred zone",
        "V_trans (m/s)",
        "K",
        &[
            s("peak", rows.iter().map(|r| (r.0, r.4)).collect(), 0),
            s(
                "mean of the stirred zone",
                rows.iter().map(|r| (r.0, r.5)).collect(),
                3,
            ),
        ],
    )?;
    let labels: Vec<String> = hist.iter().map(|(v, _)| format!("V = {v} m/s")).collect();
    let series: Vec<common::Series> = hist
        .iter()
        .enumerate()
        .map(|(k, (_, pts))| common::Series {
            label: labels[k].as_str(),
            points: pts.clone(),
            color: palette[k % palette.len()],
            thin: false,
        })
        .collect();
    common::line_plot(
        &dir.join("mass_transfer.png"),
        "Mass transfer histograms",
        "integral displacement / pin circumference",
        "automata per 0.05 bin",
        &series,
    )?;
    println!("wrote {}: regimes.csv, porosity_vs_v.png, porosity_vs_ratio.png, intense_vs_v.png, temperature_vs_v.png, mass_transfer.png, v*_plates.png …, vtk_v*/fsw2d.pvd", dir.display());
    Ok(())
}
