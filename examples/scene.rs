//! Run a scene file (TOML, see `mca::scene_file`): build it (every field validated, a scene too
//! large for the machine refused before allocating), apply its `[run]` boundary conditions,
//! step it with a progress bar, write a VTK series for ParaView, an energy CSV and checkpoints;
//! `--resume DIR` continues a run from its newest complete checkpoint.
//!
//! ```text
//! cargo run --release --example scene -- examples/scenes/notched_bar.toml
//! cargo run --release --example scene -- examples/scenes/notched_bar.toml --resume out/scene
//! ```
mod common;

use mca::core::checkpoint::{CheckpointDir, Codec, Schedule};
use mca::prelude::*;
use mca::scene_file::{self, Built, RunFile};
use std::path::Path;

type R<T> = std::result::Result<T, String>;

fn main() {
    if let Err(e) = go() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn go() -> R<()> {
    let mut file = None;
    let mut out = "out/scene".to_string();
    let mut resume = false;
    let mut every: Option<u64> = None;
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        match k.as_str() {
            "--out" => out = it.next().ok_or("--out needs a value")?,
            "--resume" => {
                out = it.next().ok_or("--resume needs a folder")?;
                resume = true;
            }
            "--checkpoint-every" => {
                let n: u64 = it
                    .next()
                    .ok_or("--checkpoint-every needs a value")?
                    .parse()
                    .map_err(|e| format!("--checkpoint-every: {e}"))?;
                if n == 0 {
                    return Err("--checkpoint-every must be ≥ 1".into());
                }
                every = Some(n);
            }
            "--help" | "-h" => {
                println!(
                    "scene FILE.toml [--out DIR] [--checkpoint-every N] [--resume DIR]\n  runs \
                     the scene file's [run] section; see the docs of mca::scene_file"
                );
                return Ok(());
            }
            f if !f.starts_with("--") && file.is_none() => file = Some(f.to_string()),
            other => return Err(format!("unknown option {other}; try --help")),
        }
    }
    let file = file.ok_or("give a scene file (try --help)")?;
    let e = |e: McaError| e.to_string();
    let path = Path::new(&file);
    let text = std::fs::read_to_string(path).map_err(|err| format!("{file}: {err}"))?;
    let parsed = scene_file::parse(&text, &file).map_err(e)?;
    let run = parsed
        .run
        .clone()
        .ok_or(format!("{file}: no [run] section: nothing to run"))?;
    let dir = common::output_dir(&out)?;
    match parsed.build(&file).map_err(e)? {
        Built::D2(scene, settings) => {
            go_dim(scene, settings, &run, &file, &text, &dir, resume, every)
        }
        Built::D3(scene, settings) => {
            go_dim(scene, settings, &run, &file, &text, &dir, resume, every)
        }
    }
}

fn go_dim<D: Dim>(
    scene: Scene<D>,
    settings: Settings,
    run: &RunFile,
    file: &str,
    text: &str,
    dir: &Path,
    resume: bool,
    every: Option<u64>,
) -> R<()> {
    let e = |e: McaError| e.to_string();
    let ck_dir = dir.join("checkpoints");
    // The run checkpoint: the scene file's text (a resume must run the same file), the VTK
    // series and the simulation.
    let kind = format!("scene-run<D{}>", D::N);
    let latest = if resume {
        common::resume(&ck_dir, &kind, text, |r| {
            let vtk: mca::core::output::vtk::VtkSeries = Codec::get(r)?;
            Ok((vtk, Simulation::<D>::decode(r, &[])?))
        })?
    } else {
        None
    };
    let resumed = latest.is_some();
    let (mut sim, mut vtk) = match latest {
        Some(((vtk, sim), _)) => (sim, vtk),
        None => {
            let mut sim =
                Simulation::new(scene, settings).map_err(|err| format!("{file}: {err}"))?;
            run.apply(&mut sim, file).map_err(e)?;
            let vtk = mca::core::output::vtk::VtkSeries::new(dir.join("vtk"), "scene", true)
                .map_err(e)?;
            (sim, vtk)
        }
    };
    let mut ck = CheckpointDir::new(
        &ck_dir,
        2,
        Schedule {
            every_steps: every,
            every_seconds: Some(300.0),
        },
    )
    .map_err(e)?;
    let frames = run.frames.unwrap_or(10).max(1) as u64;
    let frame_every = (run.steps / frames).max(1);
    // On resume, keep the rows the interrupted run wrote up to the checkpoint (one every
    // `frame_every` steps), then append.
    let csv_path = dir.join("energy.csv");
    let n_keep = if sim.steps() >= run.steps {
        usize::MAX
    } else {
        (sim.steps() / frame_every) as usize
    };
    let kept: Vec<String> = match (resumed, std::fs::read_to_string(&csv_path)) {
        (true, Ok(old)) => old
            .lines()
            .skip(1)
            .take(n_keep)
            .map(str::to_string)
            .collect(),
        _ => Vec::new(),
    };
    let mut csv = mca::core::output::csv::CsvSeries::create(
        &csv_path,
        &[
            "time_s",
            "kinetic_J",
            "stored_J",
            "external_J",
            "plastic_J",
            "bonded_pairs",
            "broken_bonds",
        ],
    )
    .map_err(e)?;
    for l in &kept {
        let row: Vec<f64> = l.split(',').filter_map(|v| v.parse().ok()).collect();
        csv.row(&row).map_err(e)?;
    }
    println!(
        "{file}: {} automata, {} bonded pairs, dt = {:.3e} s, {} steps",
        sim.len(),
        sim.bonded_count(),
        sim.dt(),
        run.steps
    );
    let pb = common::progress(run.steps, "scene");
    while sim.steps() < run.steps {
        sim.step().map_err(e)?;
        let k = sim.steps();
        if k % frame_every == 0 || k == run.steps {
            vtk.write(&sim).map_err(e)?;
            let en = sim.energy();
            csv.row(&[
                sim.time(),
                en.kinetic,
                en.stored,
                en.external,
                en.plastic,
                sim.bonded_count() as f64,
                sim.broken_count() as f64,
            ])
            .map_err(e)?;
        }
        if ck.due(k) || k == run.steps {
            let mut w = common::payload(text);
            vtk.put(&mut w);
            sim.encode(&mut w);
            ck.write(k, &w.finish(&kind)).map_err(e)?;
        }
        if k % 500 == 0 {
            pb.set_position(k);
        }
    }
    pb.finish_and_clear();
    let en = sim.energy();
    println!(
        "done: {} steps, t = {:.4e} s; bonded {} (broken {}, formed {}); energy: external \
         {:.4e} J, stored {:.4e} J, kinetic {:.4e} J, plastic {:.4e} J\nstate fingerprint {:016x}\nwrote {}: vtk/scene.pvd (with bonds) energy.csv checkpoints/",
        sim.steps(),
        sim.time(),
        sim.bonded_count(),
        sim.broken_count(),
        sim.formed_count(),
        en.external,
        en.stored,
        en.kinetic,
        en.plastic,
        sim.fingerprint(),
        dir.display()
    );
    Ok(())
}
