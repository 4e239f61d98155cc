//! Study A in 3D, welding speed: V_trans from 0.05 to 0.50 m/s at ω = 800 1/s with the
//! cylindrical pin; N_l(S) curves overlaid, their slopes against V_trans, a table and a CSV.
//! The paper: an optimal V_trans exists at this ω (slow and fast both worse).
//!
//! ```text
//! cargo run --release --example fsw3d_speeds                 # --quick: d = 0.8 mm, 5 speeds, ~3 min
//! cargo run --release --example fsw3d_speeds -- --pin pyramid --out out/fsw3d_speeds_pyramid
//! ```
mod common;
mod fsw3d_common;

use fsw3d_common::{Config3, R};

const SPEEDS: [f64; 5] = [0.05, 0.1, 0.2, 0.3, 0.5];

fn main() {
    if let Err(e) = go() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn go() -> R<()> {
    let Some((base, dir)) = fsw3d_common::sweep_args(
        "fsw3d_speeds",
        "out/fsw3d_speeds",
        "V_trans = 0.05 … 0.50 m/s at ω = 800 1/s",
    )?
    else {
        return Ok(());
    };
    let runs: Vec<(String, Config3)> = SPEEDS
        .iter()
        .map(|&v| {
            (
                format!("V = {v} m/s"),
                Config3 {
                    v_trans: v,
                    ..base.clone()
                },
            )
        })
        .collect();
    let f = fsw3d_common::sweep(&dir, "N_l(S) at V_trans = 0.05 … 0.5 m/s (3D)", &runs)?;
    let pts = |g: &dyn Fn(&mca::fsw::Findings3) -> Option<f64>| -> Vec<(f64, f64)> {
        SPEEDS
            .iter()
            .zip(&f)
            .filter_map(|(&v, x)| g(x).map(|y| (v, y)))
            .collect()
    };
    common::line_plot(
        &dir.join("slope_vs_speed.png"),
        "N_l(S) slope while travelling against V_trans (smaller |slope|: better weld)",
        "V_trans (m/s)",
        "−dN_l/dS (pairs/mm)",
        &[common::Series {
            label: "−slope",
            points: pts(&|x| x.slope.map(|s| -s * 1e-3)),
            color: (200, 30, 30),
            thin: false,
        }],
    )?;
    common::line_plot(
        &dir.join("width_vs_speed.png"),
        "Stirred width against V_trans",
        "V_trans (m/s)",
        "stirred width (mm)",
        &[common::Series {
            label: "width",
            points: pts(&|x| Some(x.width * 1e3)),
            color: (30, 90, 200),
            thin: false,
        }],
    )?;
    println!("also slope_vs_speed.png width_vs_speed.png");
    Ok(())
}
