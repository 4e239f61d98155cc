//! Study A in 3D, pin shape: cylinder, cone, two square pyramids, cone and cylinder with fins,
//! and (an extension the paper did not have) the cylinder with a turning shoulder; N_l(S)
//! curves, stirred width and through-thickness displacement side by side. The paper: the
//! pyramid gives a wider weld (its diagonal sets the width) and better stirring; fins barely move
//! material through the thickness without a shoulder.
//!
//! ```text
//! cargo run --release --example fsw3d_pins                   # --quick: d = 0.8 mm, 7 pins, ~4 min
//! ```
mod common;
mod fsw3d_common;

use fsw3d_common::{Config3, PINS, R};

fn main() {
    if let Err(e) = go() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn go() -> R<()> {
    let Some((base, dir)) = fsw3d_common::sweep_args(
        "fsw3d_pins",
        "out/fsw3d_pins",
        "the seven pin shapes at V_trans = 0.3 m/s, ω = 800 1/s",
    )?
    else {
        return Ok(());
    };
    let runs: Vec<(String, Config3)> = PINS
        .iter()
        .map(|&p| {
            (
                p.to_string(),
                Config3 {
                    pin: p.into(),
                    ..base.clone()
                },
            )
        })
        .collect();
    fsw3d_common::sweep(&dir, "N_l(S) for the pin shapes (3D)", &runs)?;
    Ok(())
}
