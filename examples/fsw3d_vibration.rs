//! Study A in 3D, longitudinal vibration of the pin along the weld: no vibration, one amplitude
//! at a lower and a higher frequency, and amplitudes of 5–100 μm at the higher one; N_l(S)
//! curves, slopes, a table and a CSV. The paper: the vibration helps at the higher of the tried
//! frequencies and hurts at the lower; over 5–100 μm an optimum amplitude exists.
//!
//! ```text
//! cargo run --release --example fsw3d_vibration              # --quick: d = 0.8 mm, 7 runs, ~4 min
//! cargo run --release --example fsw3d_vibration -- --v-trans 0.1
//! ```
mod common;
mod fsw3d_common;

use fsw3d_common::{Config3, R};

/// (displacement amplitude m, frequency Hz); (0, 0) is the run without vibration.
const RUNS: [(f64, f64); 7] = [
    (0.0, 0.0),
    (20e-6, 500.0),
    (20e-6, 2000.0),
    (5e-6, 2000.0),
    (50e-6, 2000.0),
    (100e-6, 2000.0),
    (10e-6, 2000.0),
];

fn main() {
    if let Err(e) = go() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn go() -> R<()> {
    let Some((base, dir)) = fsw3d_common::sweep_args(
        "fsw3d_vibration",
        "out/fsw3d_vibration",
        "longitudinal vibration, 5–100 μm at 500 Hz and 2 kHz",
    )?
    else {
        return Ok(());
    };
    let runs: Vec<(String, Config3)> = RUNS
        .iter()
        .map(|&(a, f)| {
            let label = if a == 0.0 {
                "no vibration".to_string()
            } else {
                format!("{:.0} um at {:.1} kHz", a * 1e6, f / 1e3)
            };
            (
                label,
                Config3 {
                    vib_amplitude: a,
                    vib_frequency: if a == 0.0 { base.vib_frequency } else { f },
                    ..base.clone()
                },
            )
        })
        .collect();
    let f = fsw3d_common::sweep(&dir, "N_l(S) with longitudinal vibration (3D)", &runs)?;
    // Slope against amplitude at the higher frequency (the no-vibration run at 0 μm).
    let mut pts: Vec<(f64, f64)> = RUNS
        .iter()
        .zip(&f)
        .filter(|((a, fr), _)| *a == 0.0 || *fr == 2000.0)
        .filter_map(|((a, _), x)| x.slope.map(|s| (a * 1e6, -s * 1e-3)))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    common::line_plot(
        &dir.join("slope_vs_amplitude.png"),
        "N_l slope against vibration amplitude at 2 kHz (smaller: better)",
        "displacement amplitude (μm)",
        "−dN_l/dS (pairs/mm)",
        &[common::Series {
            label: "−slope",
            points: pts,
            color: (200, 30, 30),
            thin: false,
        }],
    )?;
    println!("also slope_vs_amplitude.png");
    Ok(())
}
