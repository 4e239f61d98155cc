//! Study A in 3D: two D16 fcc plates 6.5 × 18 × 2.5 mm, a pin without shoulder, non-crossable
//! top and bottom surfaces, the other lateral faces held; rotation alone for some revolutions at
//! ω = 800 1/s, then translation. Writes `N_l(S)` (the number of bonded pairs against the pin
//! path) as CSV and PNG, top-view and cross-section pictures coloured by plate of origin and by
//! initial position across the thickness (the paper's tracer view), the temperature, a VTK
//! series, and checkpoints (`--resume DIR` continues a run).
//!
//! Axes: the weld runs along x here (the paper's y), the plates sit side by side in y, z is the
//! thickness.
//!
//! ```text
//! cargo run --release --example fsw3d                       # --quick (default): d = 0.6 mm, ~2 min
//! cargo run --release --example fsw3d -- --pin pyramid
//! cargo run --release --example fsw3d -- --paper            # d = 0.1 mm, 5 revolutions, no mass scaling
//! ```
mod common;
mod fsw3d_common;

use fsw3d_common::{Config3, R};

fn main() {
    if let Err(e) = go() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn go() -> R<()> {
    let mut cfg = Config3::default();
    let mut out = "out/fsw3d".to_string();
    let mut frames = 10usize;
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        match k.as_str() {
            "--quick" => {}
            "--paper" => cfg.paper(),
            "--out" => out = it.next().ok_or("--out needs a value")?,
            "--frames" => {
                frames = it
                    .next()
                    .ok_or("--frames needs a value")?
                    .parse()
                    .map_err(|e| format!("--frames: {e}"))?
            }
            "--help" | "-h" => {
                println!(
                    "fsw3d: study A in 3D\n  --quick (default) d = 0.6 mm, mass scaling 1000, 1 \
                     revolution, 4 mm at 0.3 m/s\n  --paper d = 0.1 mm, no mass scaling, 5 \
                     revolutions, 10 mm\n{}\n  --frames N            VTK frames (default 10)\n  \
                     --out DIR             output folder (default out/fsw3d)",
                    fsw3d_common::options_help()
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
    // (Resumed: the run's own folder.)
    let dir = cfg.run.output(&out)?;
    println!(
        "fsw3d: {} pin, d = {:.3e} m, mass scaling ×{}, ω = {} 1/s for {} revolution(s), then \
         {:.3e} m at {} m/s",
        cfg.pin, cfg.spacing, cfg.mass_scaling, cfg.omega, cfg.revolutions, cfg.travel, cfg.v_trans
    );
    let run = fsw3d_common::run(&cfg, Some((&dir.join("vtk"), frames)), "3D weld")?;
    let f = fsw3d_common::findings(&cfg, &run)?;
    std::fs::write(dir.join("nl_s.csv"), fsw3d_common::nl_csv(&run)).map_err(|e| e.to_string())?;
    common::line_plot(
        &dir.join("nl_s.png"),
        "N_l(S): bonded pairs against the pin path (3D)",
        "pin path S (mm)",
        "bonded pairs",
        &[common::Series {
            label: "N_l",
            points: fsw3d_common::nl_series(&run),
            color: (200, 30, 30),
            thin: false,
        }],
    )?;
    let pics = fsw3d_common::pictures(&cfg, &run, &dir, "")?;
    let txt = fsw3d_common::summary(&cfg, &f, &run);
    print!("{txt}");
    std::fs::write(dir.join("summary.txt"), &txt).map_err(|e| e.to_string())?;
    println!(
        "wrote {}: nl_s.png nl_s.csv {} summary.txt vtk/fsw3d.pvd checkpoints/",
        dir.display(),
        pics.join(" ")
    );
    Ok(())
}
