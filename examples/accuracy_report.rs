//! Speed against error: for each shortcut — coarser automata, longer steps, mass scaling,
//! implicit heat steps — how much error it costs and how much time it saves, on the validation
//! cases and on the welding metrics. Writes `accuracy.md` with tables and PNG plots of error
//! against wall time, the machine and the command in the header, to `--out DIR` (default
//! `target/accuracy_report/`, figures beside it); only `--write-docs` writes over the checked-in
//! `docs/accuracy.md` (figures in `docs/figures`).
//!
//! ```text
//! cargo run --release --example accuracy_report -- --quick    # the studies at CI-like sizes (~11 min)
//! cargo run --release --example accuracy_report               # the full studies (~4 h)
//! cargo run --release --example accuracy_report -- --write-docs   # the full studies, regenerating docs/accuracy.md
//! cargo run --release --example accuracy_report -- --smoke --out target/accuracy   # seconds: finite numbers, orders
//! ```
mod common;
mod fsw_common;

use fsw_common::Config;
use mca::prelude::*;
use mca::thermal::{Heat, HeatSettings, Solver, ThermalMaterial};
use mca_fixtures::experiments::{confined_wave_speed, TensionRun, TensionSetup};
use mca_fixtures::heat as hx;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

type R<T> = std::result::Result<T, String>;

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Level {
    Smoke,
    Quick,
    Full,
}

fn main() {
    if let Err(e) = go() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// A study: a table (header, rows) and points (wall s, error) for the Pareto plot.
struct Study {
    id: String,
    title: String,
    what: String,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
    pareto: Vec<(f64, f64)>,
    error_label: String,
    notes: String,
    /// A second figure, where the study has one: its metrics against its parameter.
    bands: Option<Bands>,
}

/// A study's second figure: metrics against the study's parameter, each point a mean over
/// replicas with their standard deviation as an error bar.
struct Bands {
    title: String,
    xlabel: String,
    ylabel: String,
    /// (label, points (x, mean, sd)).
    series: Vec<(String, Vec<[f64; 3]>)>,
    /// Heights of thin horizontal guides (the convergence band, say).
    guides: Vec<f64>,
}

/// A study's driver: its level and the report's run context in, its study out.
type StudyFn = fn(Level, &Ctx) -> R<Study>;

/// What the studies share beyond their level: where long studies keep their finished runs and
/// the checkpoints of the runs in progress (`<DIR>/checkpoints/<study>`: a killed report resumed
/// with `--resume DIR` continues at the run, and within a run at the step, it was in), and how
/// many welding runs may go at once.
struct Ctx {
    /// `<DIR>/checkpoints`, removed once the report is written.
    checkpoints: PathBuf,
    /// `--resume`: reuse finished runs and continue checkpointed ones.
    resume: bool,
    /// `--jobs`: welding runs of the resolution study at once, one thread each.
    jobs: usize,
}

mca::codec_struct!([] Study { id, title, what, header, rows, pareto, error_label, notes, bands });
mca::codec_struct!([] Bands { title, xlabel, ylabel, series, guides });

fn observed_order(h: &[f64], e: &[f64]) -> Vec<f64> {
    (1..h.len())
        .map(|k| (e[k - 1].abs() / e[k].abs()).ln() / (h[k - 1] / h[k]).ln())
        .collect()
}

/// Where a report goes unless told: under `target/`, never over the checked-in docs.
const DEFAULT_OUT: &str = "target/accuracy_report";
/// The checked-in report's folder (`--write-docs`); its figures go in `docs/figures`.
const DOCS: &str = "docs";

/// Whether `dir` is the checked-in docs folder (`docs`, however spelled: `./docs/`, an absolute
/// path), which gets the docs layout (figures in `docs/figures`) whichever option named it.
fn is_docs(dir: &str) -> bool {
    match (
        Path::new(dir).canonicalize(),
        Path::new(DOCS).canonicalize(),
    ) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

fn go() -> R<()> {
    let mut level = Level::Full;
    let mut out: Option<String> = None;
    let mut write_docs = false;
    let mut resume = false;
    let mut jobs = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let mut only: Option<Vec<String>> = None;
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        match k.as_str() {
            "--smoke" => level = Level::Smoke,
            "--quick" => level = Level::Quick,
            "--full" => level = Level::Full,
            "--out" => out = Some(it.next().ok_or("--out needs a value")?),
            "--write-docs" => write_docs = true,
            "--only" => {
                let v = it
                    .next()
                    .ok_or("--only needs a comma-separated list of study ids")?;
                only = Some(v.split(',').map(String::from).collect());
            }
            "--jobs" => {
                let v = it.next().ok_or("--jobs needs a value")?;
                jobs = match v.parse::<usize>() {
                    Ok(n) if n >= 1 => n,
                    _ => return Err(format!("--jobs {v}: expected a whole number ≥ 1")),
                };
            }
            "--resume" => {
                out = Some(it.next().ok_or("--resume needs a value")?);
                resume = true;
            }
            "--help" | "-h" => {
                println!("accuracy_report: speed against error of every shortcut\n  --smoke  seconds: heat and wave resolution, implicit step (finite numbers, orders)\n  --quick  the studies at CI-like sizes (~11 min)\n  --full   (default) the full studies (~4 h, half of it the welding resolution study at d = 0.1 mm)\n  --out DIR  where accuracy.md and its figures go (default {DEFAULT_OUT}, figures beside it)\n  --write-docs  regenerate the checked-in report: docs/accuracy.md, figures in docs/figures (the only way the report writes into docs/)\n  --resume DIR  reuse the studies a killed run writing to DIR finished ({DEFAULT_OUT} for a run without --out; docs for a --write-docs run, same layout)\n  --jobs N  welding runs of the resolution study at once, one thread each (default: the cores, here {jobs}); results do not depend on it\n  --only ID,ID  only these studies (ids: heat_resolution, heat_step, elastic_resolution, wave_resolution, step_fraction, tension, weld_mass_scaling, weld_resolution, weld_skin, pulse_sleep, weld_sleep), for a partial report (not with --write-docs)\n  Each study is kept in <DIR>/checkpoints as it finishes, and the resolution study's runs too (each checkpointed every 5 min while it runs); the folder is removed once the report is written.");
                return Ok(());
            }
            other => return Err(format!("unknown option {other}; try --help")),
        }
    }
    if write_docs && out.as_deref().is_some_and(|d| !is_docs(d)) {
        return Err(format!(
            "--write-docs writes to {DOCS}/: drop --out (or resume it with --resume {DOCS})"
        ));
    }
    let docs = write_docs || out.as_deref().is_some_and(is_docs);
    if docs && only.is_some() {
        return Err(format!(
            "--only writes a partial report: not over {DOCS}/ (give --out DIR, or leave the default {DEFAULT_OUT})"
        ));
    }
    let (doc_dir, fig_dir) = if docs {
        (
            common::output_dir(DOCS)?,
            common::output_dir(&format!("{DOCS}/figures"))?,
        )
    } else {
        let p = common::output_dir(out.as_deref().unwrap_or(DEFAULT_OUT))?;
        (p.clone(), p)
    };
    // The command in the report's header: the options that chose what ran and where it went.
    let mut command: Vec<String> = match level {
        Level::Smoke => vec!["--smoke".into()],
        Level::Quick => vec!["--quick".into()],
        Level::Full => Vec::new(),
    };
    if let Some(ids) = &only {
        command.push(format!("--only {}", ids.join(",")));
    }
    if docs {
        command.push("--write-docs".into());
    } else if let Some(d) = &out {
        command.push(format!("--out {d}"));
    }
    let t0 = Instant::now();
    // Each study is a case: kept in <doc_dir>/checkpoints as it finishes, reused by --resume.
    let key = format!("accuracy_report {level:?}");
    let mut done = common::Finished::open(&doc_dir, "accuracy_report studies", &key, resume)?;
    let ctx = Ctx {
        checkpoints: doc_dir.join("checkpoints"),
        resume,
        jobs,
    };
    let all: [(&str, StudyFn); 11] = [
        ("heat_resolution", heat_resolution),
        ("heat_step", heat_step),
        ("elastic_resolution", elastic_resolution),
        ("wave_resolution", wave_resolution),
        ("step_fraction", step_fraction),
        ("tension", tension),
        ("weld_mass_scaling", weld_mass_scaling),
        ("weld_resolution", weld_resolution),
        ("weld_skin", weld_skin),
        ("pulse_sleep", pulse_sleep),
        ("weld_sleep", weld_sleep),
    ];
    let count = if level == Level::Smoke { 5 } else { all.len() };
    if let Some(ids) = &only {
        if let Some(bad) = ids.iter().find(|id| !all.iter().any(|(n, _)| n == id)) {
            return Err(format!("--only: no study {bad}; try --help"));
        }
    }
    let mut studies = Vec::new();
    for (name, study) in &all[..count] {
        if only
            .as_ref()
            .is_some_and(|ids| !ids.iter().any(|id| id == name))
        {
            continue;
        }
        studies.push(done.case(name, || study(level, &ctx))?);
    }
    write_report(
        &studies,
        &command,
        &doc_dir,
        &fig_dir,
        t0.elapsed().as_secs_f64(),
    )?;
    let ck = doc_dir.join("checkpoints");
    std::fs::remove_dir_all(&ck).map_err(|e| format!("{}: {e}", ck.display()))
}

/// The welding half of the mass-scaling advice, from the study's own rows (porosity, peak
/// temperature, kinetic/stored ratio and wall time at each factor).
fn weld_mass_scaling_advice(studies: &[Study]) -> String {
    let Some(s) = studies.iter().find(|s| s.id == "weld_mass_scaling") else {
        return "(The welding scene's mass-scaling study is not in the smoke report.)".into();
    };
    let col = |r: &[String], k: usize| r[k].parse::<f64>().unwrap_or(f64::NAN);
    let at = |k: usize, unit: &str| -> String {
        s.rows
            .iter()
            .map(|r| format!("{}{unit} at ×{}", fmt(col(r, k)), col(r, 1)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let row = |f: f64| s.rows.iter().find(|r| col(r, 1) == f);
    let (speedup, warmer) = match (row(1.0), row(100.0)) {
        (Some(a), Some(b)) => (col(a, 8) / col(b, 8), 100.0 * (col(b, 6) / col(a, 6) - 1.0)),
        _ => (f64::NAN, f64::NAN),
    };
    let ratio_1000 = row(1000.0).map(|r| col(r, 7)).unwrap_or(f64::NAN);
    format!(
        "In welding (study *Mass scaling — the 2D welding scene*) the coarse weld's porosity reads {}: at d = 0.5 mm the weld band holds so few automata that the porosity scatters between runs by as much as mass scaling moves it; the peak temperature reads {}; the kinetic/stored ratio {}. ×100 is the quick profiles' choice ({speedup:.0}× faster than ×1, peak temperature {warmer:+.0} %); ×1000 is too much (kinetic/stored {ratio_1000:.2}); none for vibration studies (the wave speed falls as √s).",
        at(3, ""),
        at(6, " K"),
        at(7, "")
    )
}

/// The welding half of the resolution advice: the resolution study's verdict on its two finest
/// resolutions (its notes' last sentence, [`finest_verdict`]).
fn weld_resolution_advice(studies: &[Study]) -> String {
    let verdict = studies
        .iter()
        .find(|s| s.id == "weld_resolution")
        .and_then(|s| {
            s.notes
                .find("Between the two finest")
                .map(|k| &s.notes[k..])
        });
    match verdict {
        Some(v) => {
            format!("the welding metrics (study *Resolution — the 2D welding metrics*): {v}")
        }
        None => "the welding resolution study is not in the smoke report.".into(),
    }
}

/// The sleeping-region advice, from the two studies' own rows (speed-up, error, share asleep).
fn sleep_advice(studies: &[Study]) -> String {
    let find = |id: &str| studies.iter().find(|s| s.id == id);
    let (Some(pulse), Some(weld)) = (find("pulse_sleep"), find("weld_sleep")) else {
        return "Sleeping regions: off by default (`Settings::sleep`; the studies are not in the smoke report).".into();
    };
    let num = |c: &str| c.trim_end_matches(" %").parse::<f64>().unwrap_or(f64::NAN);
    let pulse_rows: Vec<String> = pulse.rows[1..]
        .iter()
        .map(|r| format!("{}× at v_s = {} V₀ (error {})", r[5], r[0], r[2]))
        .collect();
    let weld_rows: Vec<String> = weld.rows[1..]
        .iter()
        .map(|r| format!("{}× with {} asleep at {} m/s", r[7], r[1], r[0]))
        .collect();
    let best_weld = weld.rows[1..]
        .iter()
        .map(|r| num(&r[7]))
        .fold(0.0, f64::max);
    format!(
        "Sleeping regions: off by default (`Settings::sleep`). They pay where a region is at rest: {} in the pulse through a bar at rest (study *Sleeping regions — a pulse*), the error first order in v_s. {} in the 2D welding scene, whose plates ring everywhere at tenths of a m/s (study *Sleeping regions — the 2D welding scene*){}.",
        pulse_rows.join(", "),
        weld_rows.join(", "),
        if best_weld < 1.1 {
            ": there they do not pay, and the quick welding profiles leave them off"
        } else {
            ""
        }
    )
}

fn fmt(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e-2 && x.abs() < 1e4 {
        format!("{x:.4}")
    } else {
        format!("{x:.3e}")
    }
}

// --- elasticity ---------------------------------------------------------------------------

/// One E2 bar (`experiments::uniaxial_stress`) of the elastic D16 constants at automaton size
/// `d` (m), `width` (m) wide, stretched 1e-4 with steps at `fraction` of the critical one (2D:
/// plane stress, so that the targets are E and ν themselves): (interior E error, interior ν
/// error, block-level E error, automata, steps, wall s).
fn e2_run<D: Dim>(d: f64, width: f64, fraction: f64) -> R<(f64, f64, f64, usize, u64, f64)> {
    use mca_fixtures::experiments::{uniaxial_stress, UniaxialSetup};
    let (e, nu) = (72e9, 0.32);
    let m = Material::from_e_nu("D16, elastic", e, nu, 2780.0).map_err(|e| e.to_string())?;
    let packing = Packing::close_packed::<D>();
    let lattice = Lattice::new(packing, d).map_err(|e| e.to_string())?;
    let length = packing.cell_periods(d)[0] * if D::N == 2 { 4.0 } else { 2.0 };
    let setup = UniaxialSetup {
        lattice,
        length,
        width,
        plane: PlaneMode::Stress,
        strain: 1e-4,
        step_fraction: fraction,
    };
    let t0 = Instant::now();
    let r = uniaxial_stress::<D>(m, &setup).map_err(|e| e.to_string())?;
    let wall = t0.elapsed().as_secs_f64();
    let out = (
        r.e_interior / e - 1.0,
        r.nu_interior - nu,
        r.e_block / e - 1.0,
    );
    if !(out.0.is_finite() && out.1.is_finite() && out.2.is_finite()) {
        return Err(format!("E2 at d = {d} m: non-finite E or ν"));
    }
    Ok((out.0, out.1, out.2, r.n, r.steps, wall))
}

fn elastic_resolution(level: Level, _: &Ctx) -> R<Study> {
    // A bar of fixed width, automata ever smaller: the interior constants are the law's (exact
    // on a regular packing at any size), the block's stiffness carries the free surfaces, whose
    // automata miss faces — a layer about d thick, so its error is first order in d/W.
    let width = 12e-3;
    let (d2, d3): (Vec<f64>, Vec<f64>) = match level {
        Level::Smoke => (vec![1.2e-3, 0.8e-3, 0.4e-3], vec![]),
        Level::Quick => (vec![1.2e-3, 0.8e-3, 0.4e-3, 0.2e-3], vec![1.2e-3, 0.8e-3]),
        Level::Full => (
            vec![1.2e-3, 0.8e-3, 0.4e-3, 0.2e-3],
            vec![1.2e-3, 0.8e-3, 0.6e-3, 0.4e-3],
        ),
    };
    let mut rows = Vec::new();
    let mut pareto = Vec::new();
    let mut orders = Vec::new();
    let mut coefficients = Vec::new();
    // The largest interior error, E or ν, over every run.
    let mut interior: f64 = 0.0;
    for (dim, ds) in [("2D", &d2), ("3D", &d3)] {
        let (mut hs, mut es) = (Vec::new(), Vec::new());
        let first = rows.len();
        for &d in ds {
            let (ee, en, eb, n, steps, wall) = if dim == "2D" {
                e2_run::<D2>(d, width, 0.5)?
            } else {
                e2_run::<D3>(d, width, 0.5)?
            };
            hs.push(d);
            es.push(eb);
            interior = interior.max(ee.abs()).max(en.abs());
            if dim == "2D" {
                pareto.push((wall, eb.abs()));
            }
            rows.push(vec![
                dim.into(),
                fmt(d * 1e3),
                fmt(width / d),
                n.to_string(),
                fmt(ee),
                fmt(en),
                fmt(eb),
                steps.to_string(),
                fmt(wall),
            ]);
        }
        let ord = observed_order(&hs, &es);
        if let Some(r) = rows.get_mut(first) {
            r.push("–".into());
        }
        for (k, o) in ord.iter().enumerate() {
            rows[first + k + 1].push(format!("{o:.2}"));
        }
        // First order in d/W, as a surface layer of fixed thickness in automata gives.
        if !ord.iter().all(|o| o.is_finite() && *o > 0.7) {
            return Err(format!(
                "E2 resolution ({dim}): the block-level E error does not fall at first order: orders {ord:?}"
            ));
        }
        orders.extend(ord.iter().map(|o| format!("{dim} {o:.2}")));
        // The finest run's coefficient c of the block error −c d/W, and the W/d it puts at 1 %.
        if let (Some(&d), Some(&e)) = (hs.last(), es.last()) {
            let c = e.abs() * width / d;
            coefficients.push(format!(
                "{dim} c = {c:.2}: W/d ≥ {:.0} for 1 %",
                (100.0 * c).ceil()
            ));
        }
    }
    Ok(Study {
        id: "elastic_resolution".into(),
        title: "Resolution — elastic constants (E2, uniaxial stress, bar 12 mm wide)".into(),
        what: "The E2 bar (periodic along the load, free laterally; `experiments::uniaxial_stress`) of the elastic D16 constants E = 72 GPa, ν = 0.32 (2D hexagonal in plane stress, 3D fcc), at a fixed width of 12 mm, with ever smaller automata: the errors of the interior E and ν (automata farther than 3 d from the free faces) and of the block-level E (the force across a section over the area), against the automaton size.".into(),
        header: ["dim", "d (mm)", "W/d", "automata", "interior E error", "interior ν error", "block-level E error", "steps", "wall (s)", "observed order (block E)"].map(String::from).to_vec(),
        rows,
        pareto,
        error_label: "|block-level E error| (2D)".into(),
        notes: format!("The interior constants are the law's at every automaton size: within {} of the input in every run (E2's tolerance is 1 %). The block is softer by a surface layer whose automata miss faces: an error first order in d/W (observed orders {}), −c d/W with, from the finest run, {} — the stiffness a bar's end force shows needs that many automata across. The wall time grows with the automata and with the relaxation, whose steps grow with W/d. The Pareto plot shows the 2D rows.", fmt(interior), orders.join(", "), coefficients.join("; ")),
        bands: None,
    })
}

// --- heat -------------------------------------------------------------------------------

/// H1 on a slab of fixed physical length at several resolutions (2D hexagonal).
fn h1_run(layers: usize, solver: Solver) -> R<(f64, f64, Vec<f64>)> {
    let length = 6e-3;
    let h = length / (layers - 1) as f64;
    let d = h / (0.5 * 3f64.sqrt());
    let s = hx::slab::<D2>(d, layers).map_err(|e| e.to_string())?;
    let mut sim = s.sim;
    let th = ThermalMaterial::d16();
    let alpha = th.conductivity / (sim.materials()[0].density * th.specific_heat);
    let time = (length / 10.0).powi(2) / alpha;
    let settings = HeatSettings {
        solver,
        ..HeatSettings::default()
    };
    let mut heat = Heat::new(&mut sim, &[th], settings).map_err(|e| e.to_string())?;
    heat.fix_temperature(&sim, s.face, 393.15)
        .map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    heat.advance(&sim, time).map_err(|e| e.to_string())?;
    let wall = t0.elapsed().as_secs_f64();
    let x: Vec<f64> = sim.positions().iter().map(|p| p[s.axis]).collect();
    let err = hx::slab_error(&x, heat.temperatures(), time, alpha, 293.15, 393.15);
    Ok((err, wall, heat.temperatures().to_vec()))
}

fn heat_resolution(level: Level, _: &Ctx) -> R<Study> {
    let layers: Vec<usize> = match level {
        Level::Smoke => vec![13, 25, 49],
        Level::Quick => vec![13, 25, 49, 97],
        Level::Full => vec![13, 25, 49, 97, 193],
    };
    let mut rows = Vec::new();
    let (mut hs, mut es, mut pareto) = (Vec::new(), Vec::new(), Vec::new());
    for &n in &layers {
        let (e, wall, _) = h1_run(n, Solver::Explicit { safety: 0.9 })?;
        let h = 6e-3 / (n - 1) as f64;
        hs.push(h);
        es.push(e);
        pareto.push((wall, e));
        rows.push(vec![n.to_string(), fmt(h * 1e3), fmt(e), fmt(wall)]);
    }
    let ord = observed_order(&hs, &es);
    for (k, o) in ord.iter().enumerate() {
        rows[k + 1].push(format!("{o:.2}"));
    }
    rows[0].push("–".into());
    if !ord.iter().all(|o| o.is_finite() && *o > 1.5) {
        return Err(format!(
            "H1 resolution: the error does not fall at second order: orders {ord:?}"
        ));
    }
    Ok(Study {
        id: "heat_resolution".into(),
        title: "Resolution — heat (H1 slab, 2D hexagonal, consistent conductance, explicit)".into(),
        what: "A 6 mm slab, face held 100 K above from t = 0, at a diffusion length of 1.2 mm: L2 error of T1 − T0 against erf.".into(),
        header: ["lattice planes", "plane spacing (mm)", "L2 error", "wall (s)", "observed order"].map(String::from).to_vec(),
        rows,
        pareto,
        error_label: "L2 error of T1 − T0".into(),
        notes: "Second order in the plane spacing, as a two-point flux on a regular packing must be.".into(),
        bands: None,
    })
}

fn heat_step(level: Level, _: &Ctx) -> R<Study> {
    let layers = if level == Level::Smoke { 25 } else { 49 };
    // The reference for the time error: explicit at 1/50 of its bound (its own time error is
    // then far below the implicit steps').
    let (_, _, t_ref) = h1_run(layers, Solver::Explicit { safety: 0.02 })?;
    let (e_ex, wall_ex, _) = h1_run(layers, Solver::Explicit { safety: 0.9 })?;
    let th = ThermalMaterial::d16();
    let alpha = th.conductivity / (2780.0 * th.specific_heat);
    let time = (6e-3f64 / 10.0).powi(2) / alpha;
    // Backward Euler converges at first order once the steps resolve the start (the held face is
    // a jump at t = 0); from 20 steps over the interval on.
    let steps: Vec<usize> = match level {
        Level::Smoke => vec![20, 40, 80],
        _ => vec![10, 20, 40, 80, 160, 320],
    };
    let mut rows = vec![vec![
        "explicit at 0.9 of the bound".into(),
        "–".into(),
        fmt(e_ex),
        "–".into(),
        fmt(wall_ex),
        "–".into(),
    ]];
    let (mut hs, mut es, mut pareto) = (Vec::new(), Vec::new(), vec![(wall_ex, e_ex)]);
    for &n in &steps {
        let dt = time / n as f64;
        let (e, wall, t) = h1_run(layers, Solver::Implicit { dt })?;
        let diff = (t
            .iter()
            .zip(t_ref.iter())
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            / t.len() as f64)
            .sqrt()
            / 100.0;
        hs.push(dt);
        es.push(diff);
        pareto.push((wall, e));
        rows.push(vec![
            "implicit".into(),
            fmt(dt),
            fmt(e),
            fmt(diff),
            fmt(wall),
        ]);
    }
    let ord = observed_order(&hs, &es);
    rows[1].push("–".into());
    for (k, o) in ord.iter().enumerate() {
        rows[k + 2].push(format!("{o:.2}"));
    }
    if !ord
        .iter()
        .skip(if level == Level::Smoke { 0 } else { 1 })
        .all(|o| o.is_finite() && *o > 0.8)
    {
        return Err(format!(
            "implicit heat: the time error does not fall at first order: {ord:?}"
        ));
    }
    Ok(Study {
        id: "heat_step".into(),
        title: format!("Heat: explicit sub-cycled against implicit backward Euler ({layers} planes)"),
        what: "The same H1 slab; the implicit step against the explicit solution (its time error alone) and against erf.".into(),
        header: ["solver", "thermal step (s)", "L2 error vs erf", "time error (vs explicit at 0.02 of the bound)", "wall (s)", "observed order"].map(String::from).to_vec(),
        rows,
        pareto,
        error_label: "L2 error vs erf".into(),
        notes: "Backward Euler is first order in time; the explicit solver at 0.9 of its bound is both the most accurate and, at this size, the cheapest. The implicit solver pays off when the thermal bound is far below the interval to cover with few steps.".into(),
        bands: None,
    })
}

// --- mechanics ----------------------------------------------------------------------------

fn wave_resolution(level: Level, _: &Ctx) -> R<Study> {
    let cells: Vec<usize> = match level {
        Level::Smoke => vec![5, 10, 20],
        Level::Quick => vec![5, 10, 20, 40],
        Level::Full => vec![5, 10, 20, 40, 80],
    };
    let m = Material::duralumin_d16();
    let cp = m.c_p();
    let mut rows = Vec::new();
    let (mut hs, mut es, mut pareto) = (Vec::new(), Vec::new(), Vec::new());
    for &c in &cells {
        let t0 = Instant::now();
        let (speed, per_d) = confined_wave_speed::<D2>(&m, 1e-3, c, Settings::default())
            .map_err(|e| e.to_string())?;
        let wall = t0.elapsed().as_secs_f64();
        let e = speed / cp - 1.0;
        hs.push(1.0 / per_d);
        es.push(e);
        pareto.push((wall, e.abs()));
        rows.push(vec![format!("{per_d:.1}"), fmt(e), fmt(wall)]);
    }
    let ord = observed_order(&hs, &es);
    rows[0].push("–".into());
    for (k, o) in ord.iter().enumerate() {
        rows[k + 1].push(format!("{o:.2}"));
    }
    if !ord.iter().all(|o| o.is_finite() && *o > 1.5) {
        return Err(format!(
            "E4 resolution: the error does not fall at second order: {ord:?}"
        ));
    }
    Ok(Study {
        id: "wave_resolution".into(),
        title: "Resolution — elastic waves (E4, 2D hexagonal, confined bar)".into(),
        what: "A standing longitudinal wave; relative error of its speed against c_p.".into(),
        header: [
            "automata per wavelength",
            "relative error",
            "wall (s)",
            "observed order",
        ]
        .map(String::from)
        .to_vec(),
        rows,
        pareto,
        error_label: "|c/c_p − 1|".into(),
        notes: "Second order in d/λ (dispersion of the discrete lattice).".into(),
        bands: None,
    })
}

fn step_fraction(level: Level, _: &Ctx) -> R<Study> {
    let fractions: Vec<f64> = match level {
        Level::Smoke => vec![0.25, 0.5, 0.9],
        _ => vec![0.1, 0.25, 0.5, 0.9],
    };
    let m = Material::duralumin_d16();
    let cp = m.c_p();
    let mut rows = Vec::new();
    let mut pareto = Vec::new();
    // (E2 interior E error, E2 block-level E error, P1 error at 5 %) at each fraction.
    let mut quasi = Vec::new();
    for &f in &fractions {
        let t0 = Instant::now();
        let (speed, _) = confined_wave_speed::<D2>(
            &m,
            1e-3,
            10,
            Settings {
                step_fraction: f,
                ..Settings::default()
            },
        )
        .map_err(|e| e.to_string())?;
        let wall = t0.elapsed().as_secs_f64();
        let e = speed / cp - 1.0;
        if !e.is_finite() {
            return Err(format!("step fraction {f}: non-finite wave speed"));
        }
        pareto.push((wall, e.abs()));
        // The quasi-static cases at the same step: the E2 bar (2D, d = 1 mm, 12 mm wide) and
        // the P1 tension (d = 1 mm, no mass scaling).
        let (ee, _, eb, _, steps, e2_wall) = e2_run::<D2>(1e-3, 12e-3, f)?;
        let p1 = p1_run(1e-3, 1.0, f)?;
        let (p5, p1_wall) = (p1.e5, p1.wall);
        quasi.push((ee, eb, p5));
        rows.push(vec![
            fmt(f),
            fmt(e),
            fmt(wall),
            fmt(ee),
            fmt(eb),
            steps.to_string(),
            fmt(e2_wall),
            fmt(p5),
            fmt(p1_wall),
        ]);
    }
    let spread = |k: usize| {
        let v = quasi.iter().map(|q| [q.0, q.1, q.2][k]);
        v.clone().fold(f64::MIN, f64::max) - v.fold(f64::MAX, f64::min)
    };
    let p1_at: Vec<String> = fractions
        .iter()
        .zip(&quasi)
        .map(|(f, q)| format!("{} at {}", fmt(q.2), fmt(*f)))
        .collect();
    let quasi_note = format!(
        " At the same steps the E2 bar does not see the step: over fractions {} to {} its interior E error moves by {} and its block-level error by {} (it relaxes in fewer steps as the step grows: its steps column). The P1 tension does: its error at 5 % reads {} — at a fixed 10 relaxation steps per increment, the step sets how much time the bar has to settle between increments; {}",
        fmt(fractions[0]),
        fmt(fractions[fractions.len() - 1]),
        fmt(spread(0)),
        fmt(spread(1)),
        p1_at.join(", "),
        if quasi.iter().all(|q| q.2.abs() < 0.01) {
            "within P1's 1 % at every fraction, but the curve moves with the step."
        } else {
            "beyond P1's 1 % at the larger fractions."
        }
    );
    // Up to instability: at and beyond the critical step (allowed explicitly), the same wave,
    // then stepping on to 20 000 steps in all; the stability guard names what blew up.
    use mca_fixtures::experiments::{confined_wave_beyond_critical, StepOutcome};
    let beyond: Vec<f64> = match level {
        Level::Smoke => vec![1.1],
        _ => vec![1.0, 1.02, 1.1, 1.5],
    };
    let mut unstable_at = Vec::new();
    let mut stable_beyond = Vec::new();
    for &f in &beyond {
        let t0 = Instant::now();
        let out = confined_wave_beyond_critical::<D2>(&m, 1e-3, 10, f, 20_000)
            .map_err(|e| e.to_string())?;
        let wall = t0.elapsed().as_secs_f64();
        match out {
            StepOutcome::Stable(c) => {
                let e = c / cp - 1.0;
                pareto.push((wall, e.abs()));
                let mut row = vec![
                    fmt(f),
                    format!("{} (stable 20 000 steps)", fmt(e)),
                    fmt(wall),
                ];
                row.extend(std::iter::repeat_n("–".to_string(), 6));
                rows.push(row);
                stable_beyond.push(f);
            }
            StepOutcome::Unstable(n, msg) => {
                // "unstable at step N: <quantity> of automaton i is v; <cause>" → the quantity.
                let what = msg
                    .split_once(": ")
                    .map(|(_, r)| r.split(" of automaton").next().unwrap_or(r))
                    .unwrap_or(&msg)
                    .to_string();
                let mut row = vec![
                    fmt(f),
                    format!("unstable at step {n}: {what} diverged"),
                    fmt(wall),
                ];
                row.extend(std::iter::repeat_n("–".to_string(), 6));
                rows.push(row);
                unstable_at.push(f);
            }
        }
    }
    let highest_stable = stable_beyond
        .iter()
        .chain(&fractions)
        .cloned()
        .fold(0.0, f64::max);
    let lowest_unstable = unstable_at.iter().cloned().fold(f64::INFINITY, f64::min);
    let threshold = format!(
        " Beyond it: stable at {} of the computed critical step (20 000 steps), blown up at {} — the computed step is where velocity Verlet loses stability on this lattice, to within {:.0} %.",
        fmt(highest_stable),
        fmt(lowest_unstable),
        100.0 * (lowest_unstable / highest_stable - 1.0)
    );
    if !unstable_at.iter().any(|&f| f >= 1.1) {
        return Err("time step: the run at 1.1 × the critical step did not blow up — the critical step is not where the scheme loses stability".into());
    }
    Ok(Study {
        id: "step_fraction".into(),
        title: "Time step — fraction of the critical step (E4, 10 automata per wavelength; E2; P1)".into(),
        what: "The same standing wave at several steps (with, at each stable one, the quasi-static E2 bar and P1 tension of the studies above and below, d = 1 mm), and beyond the critical one (`Settings::allow_supercritical`; a user step above it is otherwise refused, N2) up to instability: each supercritical run measures the wave, then steps on to 20 000 steps; the stability guard stops a run that blows up.".into(),
        header: ["fraction of critical", "E4: relative error of c", "E4 wall (s)", "E2: interior E error", "E2: block-level E error", "E2 steps", "E2 wall (s)", "P1: error at 5 %", "P1 wall (s)"].map(String::from).to_vec(),
        rows,
        pareto,
        error_label: "|c/c_p − 1|".into(),
        notes: "Velocity Verlet's phase error (ω Δt)²/24 stiffens the wave slightly as the step grows, partly cancelling the lattice dispersion (which softens it): at this resolution the error is dominated by space, so the step can go to 0.9 of critical for waves. The default 0.5 is kept for the rotational modes and contacts (N1).".to_string() + &quasi_note + &threshold,
        bands: None,
    })
}

/// What [`p1_run`] measures.
struct P1 {
    /// Interior stress error at 2 % and 5 % true strain.
    e2: f64,
    e5: f64,
    /// Interior stress at 5 % (Pa).
    s5: f64,
    /// Largest kinetic/stored energy ratio after an increment, and the ratio at the end.
    ratio_max: f64,
    ratio_end: f64,
    /// Wall time (s).
    wall: f64,
}

/// The P1 tension of the D16 curve (2D plane stress, a periodic bar 10 mm wide pulled to 5 %
/// true strain in 500 increments of 10 relaxation steps) at automaton size `d` (m), mass scaling
/// `s` and steps at `fraction` of the critical one: (interior stress error at 2 %, at 5 %, the
/// interior stress at 5 % (Pa), the kinetic/stored energy ratios, wall s).
fn p1_run(d: f64, s: f64, fraction: f64) -> R<P1> {
    let mat = Material::duralumin_d16_plastic();
    let e_mod = mat.young();
    let curve = mat
        .plasticity
        .clone()
        .ok_or("D16: no plasticity")?
        .hardening;
    let target = |x: f64| curve.uniaxial_stress(e_mod, x);
    let setup = TensionSetup {
        spacing: d,
        width: 10e-3,
        max_strain: 0.05,
        increments: 500,
        relax: 10,
        mass_scaling: s,
        step_fraction: fraction,
        ..TensionSetup::default()
    };
    let t0 = Instant::now();
    // `periodic_bar_tension`, increment by increment, to read the energies on the way.
    let mut run = TensionRun::<D2>::new(mat, &setup).map_err(|e| e.to_string())?;
    // The largest kinetic/stored energy ratio after any increment, and the last one.
    let (mut ratio, mut last): (f64, f64) = (0.0, 0.0);
    loop {
        let finished = run.increment().map_err(|e| e.to_string())?;
        let e = run.sim.energy();
        if e.stored > 0.0 {
            last = e.kinetic / e.stored;
            ratio = ratio.max(last);
        }
        if finished {
            break;
        }
    }
    let samples = run.samples;
    let wall = t0.elapsed().as_secs_f64();
    let at = |x: f64| samples.iter().find(|p| p.strain >= x - 1e-9).copied();
    let (Some(a), Some(b)) = (at(0.02), at(0.05)) else {
        return Err("tension: the run ended before 5 % strain".into());
    };
    let e2 = a.stress_interior / target(a.strain) - 1.0;
    let e5 = b.stress_interior / target(b.strain) - 1.0;
    if !(e2.is_finite() && e5.is_finite()) {
        return Err(format!("tension at d = {d} m, s = {s}: non-finite stress"));
    }
    Ok(P1 {
        e2,
        e5,
        s5: b.stress_interior,
        ratio_max: ratio,
        ratio_end: last,
        wall,
    })
}

fn tension(level: Level, _: &Ctx) -> R<Study> {
    let cases: Vec<(f64, f64)> = match level {
        Level::Smoke => vec![],
        Level::Quick => vec![
            (1e-3, 1.0),
            (0.6e-3, 1.0),
            (1e-3, 4.0),
            (1e-3, 10.0),
            (1e-3, 100.0),
            (1e-3, 1000.0),
        ],
        Level::Full => vec![
            (1e-3, 1.0),
            (0.6e-3, 1.0),
            (0.4e-3, 1.0),
            (1e-3, 4.0),
            (1e-3, 10.0),
            (1e-3, 100.0),
            (1e-3, 1000.0),
        ],
    };
    let mut rows = Vec::new();
    let mut pareto = Vec::new();
    let mut base: Option<f64> = None;
    let mut ratios = Vec::new();
    for &(d, s) in &cases {
        let P1 {
            e2,
            e5,
            s5,
            ratio_max,
            ratio_end,
            wall,
        } = p1_run(d, s, 0.5)?;
        if d == 1e-3 && s == 1.0 {
            base = Some(s5);
        }
        let change = base.map(|b0| s5 / b0 - 1.0).unwrap_or(0.0);
        pareto.push((wall, e5.abs()));
        rows.push(vec![
            fmt(d * 1e3),
            fmt(s),
            fmt(e2),
            fmt(e5),
            fmt(change),
            fmt(ratio_max),
            fmt(ratio_end),
            fmt(wall),
        ]);
        if d == 1e-3 {
            ratios.push((s, ratio_max, s5));
        }
    }
    // The indicator: whether the kinetic/stored ratio moves with s at all (rows at d = 1 mm).
    let scaled: Vec<f64> = ratios.iter().map(|r| r.1).collect();
    let spread = scaled.iter().cloned().fold(f64::MIN, f64::max)
        - scaled.iter().cloned().fold(f64::MAX, f64::min);
    // s = 4: masses ×4 and the step ×2 exactly, so every product of the scaled equations is
    // the unscaled one times a power of two — bitwise the same run, if mass scaling at fixed
    // steps is the invariance it should be.
    let exact = ratios
        .iter()
        .find(|r| r.0 == 4.0)
        .map(|r| match base {
            Some(b0) if r.2 == b0 => " The run at s = 4 (a power of two: masses ×4, the step ×2, every scaled product exact) reproduces s = 1 to the last bit: the changes at the other factors are rounding (grown along the run), not inertia.".to_string(),
            _ => " The run at s = 4 (a power of two: every scaled product exact) does not reproduce s = 1 bit for bit: something in the step is not invariant under mass scaling.".to_string(),
        })
        .unwrap_or_default();
    let indicator = if ratios.is_empty() {
        String::new()
    } else {
        format!(" The kinetic/stored energy ratio, the indicator of inertia, peaks at {} (in the first increments, while the bar is still elastic) and moves by {} across the factors: at a fixed number of steps per increment, masses ×s and a step ×√s leave the discrete equations of this rate-independent test unchanged, so mass scaling changes the physical time, not the dynamics step by step — unlike the welding scene below, where the pin's speed is fixed in m/s.{exact}", fmt(scaled.iter().cloned().fold(0.0, f64::max)), fmt(spread))
    };
    Ok(Study {
        id: "tension".into(),
        title: "Resolution and mass scaling — D16 tension (P1, 2D plane stress, finite strain)".into(),
        what: "A periodic bar 10 mm wide pulled to 5 % true strain in 500 increments of 10 relaxation steps; interior stress against the target curve.".into(),
        header: ["d (mm)", "mass scaling", "error at 2 %", "error at 5 %", "σ(5 %) change vs s = 1, d = 1 mm", "max kinetic/stored", "kinetic/stored at 5 %", "wall (s)"].map(String::from).to_vec(),
        rows,
        pareto,
        error_label: "|error at 5 %|".into(),
        notes: "Mass scaling multiplies the step by √s, so the same number of relaxation steps covers √s more time: at fixed steps it costs nothing in time and, in this quasi-static test, little in the curve.".to_string() + &indicator,
        bands: None,
    })
}

// --- welding --------------------------------------------------------------------------------

/// One weld of `cfg`: the finished run, its metrics, its wall time (s) and its porosity.
fn weld_run(cfg: &Config, label: &str) -> R<(mca::fsw::Weld<D2>, mca::fsw::WeldMetrics, f64, f64)> {
    let (weld, wall) = fsw_common::run(cfg, None, label)?;
    let m = weld.metrics(&cfg.plates()).map_err(|e| e.to_string())?;
    let por = m.porosity.map(|p| p.0).unwrap_or(f64::NAN);
    Ok((weld, m, wall, por))
}

/// A welding run's table row, wall time (s), porosity, intense share and the intense share of
/// the sampled paths; the run is shown (and checkpointed) as `label`.
fn weld_row(cfg: &Config, label: &str) -> R<(Vec<String>, f64, f64, f64, f64)> {
    let (weld, m, wall, por) = weld_run(cfg, label)?;
    Ok((
        vec![
            fmt(cfg.spacing * 1e3),
            fmt(cfg.mass_scaling),
            weld.work.sim.len().to_string(),
            fmt(por),
            fmt(m.mass_transfer.intense_share),
            fmt(m.sampled_transfer.intense_share),
            fmt(m.mixing_index),
            fmt(m.peak.value),
            fmt(m.kinetic_ratio),
            fmt(wall),
        ],
        wall,
        por,
        m.mass_transfer.intense_share,
        m.sampled_transfer.intense_share,
    ))
}

/// A welding run's table row and (wall time (s), porosity, intense share, sampled share).
type WeldRow = (Vec<String>, [f64; 4]);

/// The rows of the welding runs `cfgs` (label, configuration), in their order. Runs that
/// finished in an earlier, killed report are read back (with `--resume`); the others run
/// `ctx.jobs` at once, finest first (the longest first keeps the last ones short), each recorded
/// in the study's ledger (`<checkpoints>/<study>`, checked against `key`) the moment it ends and
/// checkpointed while it runs. Each run is bitwise the same whatever runs beside it; `jobs` is 1
/// where the study compares wall times (another run beside one would blur them).
fn weld_rows(
    ctx: &Ctx,
    study: &str,
    key: &str,
    cfgs: &[(String, Config)],
    jobs: usize,
) -> R<Vec<WeldRow>> {
    use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
    let dir = ctx.checkpoints.join(study);
    let mut ledger = common::Finished::open(&dir, "accuracy_report runs", key, ctx.resume)?;
    let mut out: Vec<Option<WeldRow>> = Vec::with_capacity(cfgs.len());
    for (label, _) in cfgs {
        out.push(ledger.earlier(label)?);
    }
    let mut todo: Vec<usize> = (0..cfgs.len()).filter(|&k| out[k].is_none()).collect();
    todo.sort_by(|&a, &b| cfgs[a].1.spacing.total_cmp(&cfgs[b].1.spacing));
    let runs = dir.join("runs");
    let next = AtomicUsize::new(0);
    let (tx, rx) = std::sync::mpsc::channel::<(usize, R<WeldRow>)>();
    let workers = jobs.min(todo.len());
    std::thread::scope(|s| -> R<()> {
        for _ in 0..workers {
            let (tx, todo, next, runs) = (tx.clone(), &todo, &next, &runs);
            s.spawn(move || {
                while let Some(&i) = todo.get(next.fetch_add(1, Relaxed)) {
                    let (label, cfg) = &cfgs[i];
                    let mut cfg = cfg.clone();
                    cfg.run.checkpoints = Some(runs.clone());
                    cfg.run.resume = ctx.resume.then(|| runs.display().to_string());
                    let r = weld_row(&cfg, label).map(|(row, w, p, sh, ss)| (row, [w, p, sh, ss]));
                    let failed = r.is_err();
                    if tx.send((i, r)).is_err() || failed {
                        break;
                    }
                }
            });
        }
        drop(tx);
        let mut first_error = None;
        let mut finished = 0;
        for (i, r) in rx {
            match r {
                Ok(row) => {
                    ledger.record(&cfgs[i].0, &row)?;
                    finished += 1;
                    common::say(&format!(
                        "{}: finished in {:.0} s ({finished} of {} to run)",
                        cfgs[i].0,
                        row.1[0],
                        todo.len()
                    ));
                    out[i] = Some(row);
                }
                Err(e) => {
                    // No new runs start; the ones running finish (and are recorded).
                    next.store(usize::MAX / 2, Relaxed);
                    first_error.get_or_insert(format!("{}: {e}", cfgs[i].0));
                }
            }
        }
        first_error.map_or(Ok(()), Err)
    })?;
    out.into_iter()
        .zip(cfgs)
        .map(|(r, (label, _))| r.ok_or_else(|| format!("{label}: did not run")))
        .collect()
}

fn weld_mass_scaling(level: Level, ctx: &Ctx) -> R<Study> {
    let scales: Vec<f64> = match level {
        Level::Full => vec![1.0, 10.0, 100.0, 1000.0],
        _ => vec![10.0, 100.0, 1000.0],
    };
    let cfgs: Vec<(String, Config)> = scales
        .iter()
        .map(|&s| {
            let cfg = Config {
                spacing: 5e-4,
                mass_scaling: s,
                v_trans: 1.0,
                travel: 6e-3,
                run: common::RunFlags::threads(2),
                ..Config::default()
            };
            (format!("weld d = 0.5 mm, s = {s}"), cfg)
        })
        .collect();
    // One run at a time: the study compares their wall times.
    let key = format!("weld_mass_scaling {level:?}");
    let mut rows = Vec::new();
    let mut pareto = Vec::new();
    let mut runs = Vec::new();
    for (row, [wall, por, _, _]) in weld_rows(ctx, "weld_mass_scaling", &key, &cfgs, 1)? {
        rows.push(row);
        runs.push((wall, por));
    }
    // The reference run itself has no error estimate: it is left out of the plot.
    let reference = runs[0].1;
    for &(wall, por) in &runs[1..] {
        pareto.push((wall, (por - reference).abs().max(1e-4)));
    }
    Ok(Study {
        id: "weld_mass_scaling".into(),
        title: "Mass scaling — the 2D welding scene (d = 0.5 mm, V_trans = 1 m/s, 6 mm travel)".into(),
        what: format!("Porosity, intense-transfer share, mixing, peak temperature and the kinetic/stored energy ratio against the mass scaling factor; the Pareto error is the porosity change against s = {}.", scales[0]),
        header: ["d (mm)", "mass scaling", "automata", "porosity", "intense share", "sampled share", "mixing index", "T peak (K)", "max kinetic/stored", "wall (s)"].map(String::from).to_vec(),
        rows,
        pareto,
        error_label: "|porosity − porosity(smallest s)|".into(),
        notes: "The kinetic/stored energy ratio is the indicator: it grows with s as inertia becomes comparable to the stresses (ρ_s V_rot² against σ_y).".into(),
        bands: None,
    })
}

fn weld_resolution(level: Level, ctx: &Ctx) -> R<Study> {
    let ds: Vec<f64> = match level {
        Level::Full => vec![5e-4, 4e-4, 3e-4, 2.5e-4, 2e-4, 1.5e-4, 1e-4],
        _ => vec![5e-4, 4e-4],
    };
    // Three replicas per resolution: the pin started 0, d/3 and 2d/3 farther along the joint,
    // the same weld placed differently against the lattice. Their spread is the scatter a
    // single run carries; a change between resolutions smaller than it is not measurable.
    let replicas: &[f64] = match level {
        Level::Full => &[0.0, 1.0 / 3.0, 2.0 / 3.0],
        _ => &[0.0, 0.5],
    };
    let mut cfgs = Vec::new();
    for &d in &ds {
        for &shift in replicas {
            let cfg = Config {
                spacing: d,
                v_trans: 0.4,
                travel: 5.5e-3,
                run: common::RunFlags::threads(if ctx.jobs > 1 { 1 } else { 2 }),
                pin_shift: shift * d,
                ..Config::default()
            };
            let label = format!("weld d = {} mm, shift {} d", fmt(d * 1e3), fmt(shift));
            cfgs.push((label, cfg));
        }
    }
    let key = format!("weld_resolution {level:?}");
    let mut results = weld_rows(ctx, "weld_resolution", &key, &cfgs, ctx.jobs)?.into_iter();
    let mut rows = Vec::new();
    let mut stats = Vec::new();
    for &d in &ds {
        let mut por = Vec::new();
        let mut share = Vec::new();
        let mut sampled = Vec::new();
        let mut wall_sum = 0.0;
        for &shift in replicas {
            let (mut row, [wall, p, sh, ss]) =
                results.next().ok_or("weld resolution: a run is missing")?;
            row.insert(1, fmt(shift));
            share.push(sh);
            sampled.push(ss);
            rows.push(row);
            por.push(p);
            wall_sum += wall;
        }
        let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
        let sd = |x: &[f64]| {
            let m = mean(x);
            (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (x.len() as f64 - 1.0)).sqrt()
        };
        let (pm, ps, sm, ss) = (mean(&por), sd(&por), mean(&share), sd(&share));
        let (qm, qs) = (mean(&sampled), sd(&sampled));
        if !(pm.is_finite() && ps.is_finite() && sm.is_finite() && qm.is_finite()) {
            return Err(format!("weld resolution d = {d}: non-finite metrics"));
        }
        rows.push(vec![
            fmt(d * 1e3),
            "mean ± sd".into(),
            "".into(),
            "".into(),
            format!("{} ± {}", fmt(pm), fmt(ps)),
            format!("{} ± {}", fmt(sm), fmt(ss)),
            format!("{} ± {}", fmt(qm), fmt(qs)),
            "".into(),
            "".into(),
            "".into(),
            fmt(wall_sum),
        ]);
        stats.push((d, pm, ps, sm, ss, wall_sum / replicas.len() as f64, qm, qs));
    }
    // The finest mean is the reference; each coarser one's error is its distance to it.
    let fp = stats[stats.len() - 1].1;
    let pareto = stats[..stats.len() - 1]
        .iter()
        .map(|s| (s.5, (s.1 - fp).abs().max(1e-4)))
        .collect();
    let mut verdict = String::new();
    for w in stats.windows(2) {
        let (a, b) = (w[0], w[1]);
        let dp = b.1 - a.1;
        // Standard error of the difference of two means of n replicas each.
        let n = replicas.len() as f64;
        let se = ((a.2 * a.2 + b.2 * b.2) / n).sqrt();
        let ds = b.3 - a.3;
        let se_s = ((a.4 * a.4 + b.4 * b.4) / n).sqrt();
        let dq = b.6 - a.6;
        let se_q = ((a.7 * a.7 + b.7 * b.7) / n).sqrt();
        let _ = write!(
            verdict,
            "d {} → {} mm: porosity mean moves {:+.4} (standard error of the difference {:.4}, {:.1} σ), intense share {:+.4} ({:.4}, {:.1} σ), sampled share {:+.4} ({:.4}, {:.1} σ). ",
            fmt(a.0 * 1e3),
            fmt(b.0 * 1e3),
            dp,
            se,
            dp.abs() / se.max(1e-12),
            ds,
            se_s,
            ds.abs() / se_s.max(1e-12),
            dq,
            se_q,
            dq.abs() / se_q.max(1e-12)
        );
    }
    let scatter: Vec<String> = stats
        .iter()
        .map(|s| {
            format!(
                "{:.0} % at d = {} mm",
                100.0 * s.2 / s.1.abs().max(1e-12),
                fmt(s.0 * 1e3)
            )
        })
        .collect();
    Ok(Study {
        id: "weld_resolution".into(),
        title: "Resolution — the 2D welding metrics (V_trans = 0.4 m/s, mass scaling 100, 5.5 mm travel)".into(),
        what: format!("At what resolution do porosity and mass transfer stop changing? {} replicas per resolution (the pin started 0…{:.2} d farther along the joint: the same weld placed differently against the lattice) give each metric's scatter; the Pareto error is the distance of each resolution's mean porosity to the finest one's. The *sampled share* is the intense share of the trajectories sampled every 1/16 revolution of the pin instead of ∫|v| dt (the plates' ringing filtered out; `mca_fsw::metrics::SampledPath`) — not the published definition, reported beside it. Wall times: {}.", replicas.len(), replicas[replicas.len() - 1], if ctx.jobs > 1 { format!("one thread per run, {} runs at once", ctx.jobs) } else { "two threads, one run at a time".to_string() }),
        header: ["d (mm)", "pin shift (d)", "mass scaling", "automata", "porosity", "intense share", "sampled share", "mixing index", "T peak (K)", "max kinetic/stored", "wall (s)"].map(String::from).to_vec(),
        rows,
        pareto,
        error_label: "|mean porosity − mean porosity(finest)|".into(),
        notes: format!("{verdict}The replicas' scatter of the porosity (sd/mean): {}. A change smaller than about 2 standard errors is not resolved by this many replicas. {}", scatter.join(", "), finest_verdict(&stats, replicas.len())),
        bands: Some(weld_bands(&stats)),
    })
}

/// The resolution study's second figure: each metric's mean ± sd over the replicas against d,
/// divided by the finest resolution's mean (1 = the finest value; the guides at 0.95 and 1.05
/// are the "few percent" of the question).
fn weld_bands(stats: &[WeldStats]) -> Bands {
    let last = stats[stats.len() - 1];
    let rel = |m: fn(&WeldStats) -> (f64, f64), reference: f64| -> Vec<[f64; 3]> {
        let r = reference.abs().max(1e-12);
        stats
            .iter()
            .map(|s| {
                let (mean, sd) = m(s);
                [s.0 * 1e3, mean / r, sd / r]
            })
            .collect()
    };
    Bands {
        title: "The 2D welding metrics against resolution".into(),
        xlabel: "automaton size d (mm)".into(),
        ylabel: "mean ± sd over the replicas / mean at the finest d".into(),
        series: vec![
            ("porosity".into(), rel(|s| (s.1, s.2), last.1)),
            (
                "intense share (published)".into(),
                rel(|s| (s.3, s.4), last.3),
            ),
            (
                "sampled share (filtered)".into(),
                rel(|s| (s.6, s.7), last.6),
            ),
        ],
        guides: vec![0.95, 1.0, 1.05],
    }
}

/// One resolution of the welding resolution study: (d (m), porosity mean, sd, intense share
/// mean, sd, mean wall time (s), sampled share mean, sd) over the replicas.
type WeldStats = (f64, f64, f64, f64, f64, f64, f64, f64);

/// Whether each welding metric stopped changing between the two finest resolutions of the
/// resolution study: `stats` rows are (d, porosity mean, sd, intense share mean, sd, wall,
/// sampled share mean, sd) over `n` replicas. A metric has stopped changing when its mean moves by
/// less than 5 % and less than 2 standard errors of the difference; a move within 2 standard
/// errors but larger than 5 % is not resolved by the replicas; anything else still changes.
fn finest_verdict(stats: &[WeldStats], n: usize) -> String {
    let [.., a, b] = stats else {
        return String::new();
    };
    let judge = |name: &str, ma: f64, sa: f64, mb: f64, sb: f64| {
        let se = ((sa * sa + sb * sb) / n as f64).sqrt();
        let rel = 100.0 * (mb - ma) / ma.abs().max(1e-12);
        let z = (mb - ma).abs() / se.max(1e-12);
        let bound = 200.0 * se / ma.abs().max(1e-12);
        if z < 2.0 && rel.abs() < 5.0 {
            format!("{name} has stopped changing ({rel:+.1} %, {z:.1} σ)")
        } else if z < 2.0 {
            format!("{name} moves by {rel:+.1} % ({z:.1} σ): not resolved by {n} replicas, which cannot tell changes below ±{bound:.0} % from the scatter")
        } else {
            format!("{name} still changes ({rel:+.1} %, {z:.1} σ)")
        }
    };
    format!(
        "Between the two finest resolutions ({} → {} mm; converged = a mean moving by less than 5 % and less than 2 standard errors): {}; {}; {}.",
        fmt(a.0 * 1e3),
        fmt(b.0 * 1e3),
        judge("the porosity", a.1, a.2, b.1, b.2),
        judge("the intense share", a.3, a.4, b.3, b.4),
        judge("the sampled share", a.6, a.7, b.6, b.7)
    )
}

fn weld_skin(level: Level, _: &Ctx) -> R<Study> {
    let skins: Vec<f64> = match level {
        Level::Full => vec![0.05, 0.1, 0.2, 0.4, 0.8],
        _ => vec![0.1, 0.4],
    };
    let mut rows = Vec::new();
    let mut runs = Vec::new();
    for &skin in &skins {
        let cfg = Config {
            spacing: 4e-4,
            v_trans: 0.4,
            travel: 5.5e-3,
            run: common::RunFlags::threads(2),
            skin,
            ..Config::default()
        };
        let (weld, m, wall, por) = weld_run(&cfg, &format!("weld skin {skin}"))?;
        let sim = &weld.work.sim;
        let st = sim.stage_times();
        let share = st.neighbours / st.total().max(1e-30);
        if !(por.is_finite() && share.is_finite()) {
            return Err(format!("weld skin {skin}: non-finite metrics"));
        }
        rows.push(vec![
            fmt(skin),
            sim.neighbour_builds().to_string(),
            format!("{:.1} %", 100.0 * share),
            fmt(por),
            fmt(m.mass_transfer.intense_share),
            fmt(m.peak.value),
            fmt(wall),
        ]);
        runs.push((skin, wall, por, m.mass_transfer.intense_share));
    }
    // The default skin's run is the reference (0.2, or the first run without it).
    let reference = runs.iter().find(|r| r.0 == 0.2).copied().unwrap_or(runs[0]);
    let pareto = runs
        .iter()
        .filter(|r| r.0 != reference.0)
        .map(|r| (r.1, (r.2 - reference.2).abs().max(1e-4)))
        .collect();
    let max_dp = runs
        .iter()
        .map(|r| (r.2 - reference.2).abs())
        .fold(0.0, f64::max);
    let max_ds = runs
        .iter()
        .map(|r| (r.3 - reference.3).abs())
        .fold(0.0, f64::max);
    let (fast, slow) = runs.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| {
        (a.min(r.1), b.max(r.1))
    });
    Ok(Study {
        id: "weld_skin".into(),
        title: "Neighbour search — the Verlet skin in the 2D welding scene (d = 0.4 mm, V_trans = 0.4 m/s, mass scaling 100)".into(),
        what: "The contact search is exact for any skin: the candidates within r_c + skin are rebuilt whenever the largest displacement since the last build reaches skin/2, so no contact is missed and the skin sets only the cost. It also sets the order in which new candidate pairs enter the pair list, hence the rounding of the sums. Builds, the search's share of the step, the metrics and the wall time against the skin; the Pareto error is the porosity change against the default skin 0.2.".into(),
        header: ["skin (× d)", "neighbour builds", "search share of the step", "porosity", "intense share", "T peak (K)", "wall (s)"].map(String::from).to_vec(),
        rows,
        pareto,
        error_label: "|porosity − porosity(skin 0.2)|".into(),
        notes: format!("Across the skins the porosity moves by up to {max_dp:.4} and the intense share by up to {max_ds:.4} from the default skin's run — through rounding alone, which the chaotic stirring amplifies: compare the replicas' scatter at d = 0.4 mm in the resolution study above. The wall time spans {fast:.0}–{slow:.0} s. The default 0.2 is kept (search a few per cent of the step)."),
        bands: None,
    })
}

fn pulse_sleep(level: Level, _: &Ctx) -> R<Study> {
    use mca_fixtures::experiments::{probe_error, pulse_through_bar};
    let (length, thresholds): (f64, Vec<f64>) = match level {
        Level::Full => (400.0, vec![1e-2, 1e-3, 1e-4, 1e-5]),
        _ => (100.0, vec![1e-2, 1e-3]),
    };
    let (d, v0) = (1e-3, 1.0);
    let run = |vs: Option<f64>| -> R<mca_fixtures::experiments::PulseRun> {
        let settings = Settings {
            sleep: match vs {
                Some(v) => Some(Sleep::new(v * v0, 20).map_err(|e| e.to_string())?),
                None => None,
            },
            ..Settings::default()
        };
        pulse_through_bar::<D3>(d, length, v0, settings).map_err(|e| e.to_string())
    };
    let mut awake = run(None)?;
    let mut rows = vec![vec![
        "off".into(),
        "0 %".into(),
        "–".into(),
        fmt(awake.relative_imbalance),
        fmt(awake.wall),
        "1.00".into(),
    ]];
    let mut pareto = Vec::new();
    let mut errors = Vec::new();
    for &vs in &thresholds {
        let r = run(Some(vs))?;
        let err = probe_error(&awake.probe, &r.probe);
        if !(err.is_finite() && r.wall.is_finite()) {
            return Err(format!("pulse v_s = {vs}: non-finite error"));
        }
        rows.push(vec![
            fmt(vs),
            format!("{:.1} %", 100.0 * r.asleep_mean),
            fmt(err),
            fmt(r.relative_imbalance),
            fmt(r.wall),
            format!("{:.2}", awake.wall / r.wall),
        ]);
        pareto.push((r.wall, err));
        errors.push(err);
    }
    // The reference runs again last: its wall time is the smaller of the two (a shared machine).
    awake.wall = awake.wall.min(run(None)?.wall);
    rows[0][4] = fmt(awake.wall);
    for (row, p) in rows[1..].iter_mut().zip(&pareto) {
        row[5] = format!("{:.2}", awake.wall / p.0);
    }
    let orders = observed_order(&thresholds, &errors);
    if level != Level::Full && orders.iter().any(|o| o.is_nan() || *o <= 0.7) {
        return Err(format!(
            "pulse: the error does not fall at first order with the threshold: orders {orders:?}"
        ));
    }
    Ok(Study {
        id: "pulse_sleep".into(),
        title: format!("Sleeping regions — a pulse through a 3D bar at rest ({length:.0} × 4 × 4 automata, fcc, D16)"),
        what: "A bar at rest falls asleep; its end is driven at V₀ = 1 m/s for the time a wave crosses 10 automata, then held; the run ends when the reflected front is back at 3/4 of the bar (`experiments::pulse_through_bar`, the case of the tests `sleeping::`). Error: the largest difference of the probe slab's velocity history (at 3/4 of the bar) from the bar that never slept, over its peak; the share asleep averaged over the run; the ledger's imbalance; wall time. Thresholds v_s in units of V₀, 20 quiet steps; the bar that never slept runs first and last, its wall time is the smaller.".into(),
        header: ["v_s / V₀", "asleep (mean)", "probe error", "ledger imbalance", "wall (s)", "speed-up"].map(String::from).to_vec(),
        rows,
        pareto,
        error_label: "probe error".into(),
        notes: format!("The error is first order in the threshold (observed orders {}): a sleeper ahead of the front wakes once the front's load has given it v_s, so the probe lags by a few v_s. The ledger is as closed as without sleeping. The gain is the share asleep: here the region ahead of the front and, behind it, the automata the pulse has left at rest.", orders.iter().map(|o| format!("{o:.2}")).collect::<Vec<_>>().join(", ")),
        bands: None,
    })
}

fn weld_sleep(level: Level, _: &Ctx) -> R<Study> {
    // None: sleeping regions off (the reference).
    let thresholds: Vec<Option<f64>> = match level {
        Level::Full => vec![None, Some(0.3), Some(1.0), Some(3.0)],
        _ => vec![None, Some(1.0)],
    };
    // The scene of the study, at sleep threshold `vs` (m/s; `None`: off).
    let config = |vs: Option<f64>| Config {
        spacing: 4e-4,
        v_trans: 0.4,
        travel: 5.5e-3,
        run: common::RunFlags::threads(2),
        sleep: vs,
        ..Config::default()
    };
    let mut rows = Vec::new();
    let mut runs = Vec::new();
    for &vs in &thresholds {
        let cfg = config(vs);
        let label = match vs {
            Some(v) => format!("weld sleep {v} m/s"),
            None => "weld sleep off".into(),
        };
        let (weld, m, wall, por) = weld_run(&cfg, &label)?;
        let share = m.asleep_share;
        let st = weld.work.sim.stage_times();
        let pair_share = (st.geometry + st.pairs + st.gather) / wall.max(1e-30);
        if !(por.is_finite() && share.is_finite() && m.peak.value.is_finite()) {
            return Err(format!("{label}: non-finite metrics"));
        }
        runs.push((
            vs,
            wall,
            por,
            m.mass_transfer.intense_share,
            m.peak.value,
            share,
        ));
        rows.push(vec![
            vs.map(fmt).unwrap_or_else(|| "off".into()),
            format!("{:.1} %", 100.0 * share),
            format!("{:.1} %", 100.0 * pair_share),
            fmt(por),
            fmt(m.mass_transfer.intense_share),
            fmt(m.peak.value),
            fmt(wall),
            String::new(),
        ]);
    }
    // The reference runs again last (same physics, bitwise): its wall time is the smaller of
    // the two, so one slow run on a shared machine does not read as a speed-up.
    let again = weld_run(&config(None), "weld sleep off again")?;
    runs[0].1 = runs[0].1.min(again.2);
    rows[0][6] = fmt(runs[0].1);
    for (row, r) in rows.iter_mut().zip(&runs) {
        row[7] = format!("{:.2}", runs[0].1 / r.1);
    }
    let reference = runs[0];
    let pareto = runs[1..]
        .iter()
        .map(|r| (r.1, (r.2 - reference.2).abs().max(1e-4)))
        .collect();
    let changes: Vec<String> = runs[1..]
        .iter()
        .map(|r| {
            format!(
                "{} m/s: asleep {:.0} %, {:.2}× faster, porosity {:+.4}, intense share {:+.4}, T peak {:+.1} K",
                fmt(r.0.unwrap_or(0.0)),
                100.0 * r.5,
                reference.1 / r.1,
                r.2 - reference.2,
                r.3 - reference.3,
                r.4 - reference.4
            )
        })
        .collect();
    Ok(Study {
        id: "weld_sleep".into(),
        title: "Sleeping regions — the 2D welding scene (d = 0.4 mm, V_trans = 0.4 m/s, mass scaling 100)".into(),
        what: "Automata under the speed threshold v_s for 100 steps, with all their partners, sleep: they are not integrated and the pairs among sleepers are not computed until something wakes them (the change of their load, the hold zone, the tool); the automata within two pin radii of the pin axis are held awake (`Settings::sleep`, `Weld::awake_margin`; docs/theory.md §10). The share asleep while welding, the share of the step spent in the pair stages (geometry, law, gather), the metrics and the wall time against v_s (the run without sleeping goes first and last; its wall time is the smaller); the Pareto error is the porosity change against the run without sleeping. The pulse test `sleeping::` shows the error is first order in v_s on an elastic bar.".into(),
        header: ["v_s (m/s)", "asleep while welding", "pair stages share of the step", "porosity", "intense share", "T peak (K)", "wall (s)", "speed-up"].map(String::from).to_vec(),
        rows,
        pareto,
        error_label: "|porosity − porosity(no sleep)|".into(),
        notes: format!("Against the run without sleeping: {}. Compare the changes with the replicas' scatter at d = 0.4 mm in the resolution study (a change below it is not measurable with one run).", changes.join("; ")),
        bands: None,
    })
}

// --- report ---------------------------------------------------------------------------------

/// Draw a study's second figure (`Bands`) as a PNG.
fn draw_bands(png: &Path, b: &Bands) -> R<()> {
    let bands: Vec<common::Band> = b
        .series
        .iter()
        .enumerate()
        .map(|(k, (label, points))| common::Band {
            label,
            points: points.clone(),
            color: common::PALETTE[k % common::PALETTE.len()],
        })
        .collect();
    common::band_plot(png, &b.title, &b.xlabel, &b.ylabel, &bands, &b.guides)
}

fn write_report(
    studies: &[Study],
    command: &[String],
    doc_dir: &Path,
    fig_dir: &Path,
    wall: f64,
) -> R<()> {
    let machine = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let flag = if command.is_empty() {
        String::new()
    } else {
        format!(" -- {}", command.join(" "))
    };
    let mut md = String::new();
    let _ = writeln!(md, "# Speed against error\n");
    let _ = writeln!(md, "Regenerate: `cargo run --release --example accuracy_report{flag}` ({:.0} s on {machine}, {cores} cores). Each study: a table and a plot of log₁₀ error against log₁₀ wall time (a Pareto view: down and left is better). Wall times are single measurements on a shared machine: compare them as ratios within one study.\n", wall);
    let rel = |p: &PathBuf| -> String {
        p.strip_prefix(doc_dir)
            .map(|q| q.display().to_string())
            .unwrap_or_else(|_| p.display().to_string())
    };
    for s in studies {
        let _ = writeln!(md, "## {}\n\n{}\n", s.title, s.what);
        let _ = writeln!(md, "| {} |", s.header.join(" | "));
        let _ = writeln!(md, "|{}", "---|".repeat(s.header.len()));
        for r in &s.rows {
            let _ = writeln!(md, "| {} |", r.join(" | "));
        }
        let png = fig_dir.join(format!("accuracy_{}.png", s.id));
        let pts: Vec<(f64, f64)> = s
            .pareto
            .iter()
            .filter(|(w, e)| *w > 0.0 && *e > 0.0)
            .map(|&(w, e)| (w.log10(), e.log10()))
            .collect();
        common::line_plot(
            &png,
            // The part before the parenthesis: titles are cut at whole words, never mid-number.
            s.title.split(" (").next().unwrap_or(&s.title),
            "log10 wall time (s)",
            &format!("log10 {}", s.error_label),
            &[common::Series {
                label: &s.id,
                points: pts,
                color: (200, 30, 30),
                thin: false,
            }],
        )?;
        let _ = writeln!(md, "\n{}\n\n![{}]({})\n", s.notes, s.id, rel(&png));
        if let Some(b) = &s.bands {
            let png = fig_dir.join(format!("accuracy_{}_metrics.png", s.id));
            draw_bands(&png, b)?;
            let _ = writeln!(md, "![{}]({})\n", b.title, rel(&png));
        }
    }
    let _ = writeln!(md, "## Recommended defaults\n");
    let _ = writeln!(md, "- Time step: 0.5 of the critical step (`Settings::step_fraction`): the wave error is set by space at any fraction up to 0.9 and the E2 bar does not see the step, but the P1 curve at a fixed number of relaxation steps moves with it (study *Time step*); the margin is for spins and contacts (validation N1).");
    let _ = writeln!(md, "- Heat: explicit with automatic super-cycling at 0.9 of the bound (`Solver::Explicit`), the most accurate and, up to 10⁵ automata here, the cheapest; implicit when a long interval must be covered in few steps (study *Heat*).");
    let _ = writeln!(md, "- Mass scaling: ×100 is harmless in quasi-static tension (the 5 % stress moves by 1e-4, study *Resolution and mass scaling*). {}", weld_mass_scaling_advice(studies));
    let _ = writeln!(
        md,
        "- Resolution: the heat and wave errors fall at second order (studies *Resolution*); the block-level stiffness of a free bar at first order in d/W, the interior constants are exact at any size (study *Resolution — elastic constants*: its notes give the W/d for 1 %); {}",
        weld_resolution_advice(studies)
    );
    let _ = writeln!(md, "- Verlet skin: the default 0.2 d (`Settings::skin`): the contact search is exact at any skin, which sets only its cost and the order of new pairs, hence the rounding (study *Neighbour search — the Verlet skin*).");
    let _ = writeln!(md, "- {}", sleep_advice(studies));
    let path = doc_dir.join("accuracy.md");
    std::fs::write(&path, md).map_err(|e| format!("{}: {e}", path.display()))?;
    println!(
        "wrote {} ({} studies, {:.0} s)",
        path.display(),
        studies.len(),
        wall
    );
    Ok(())
}
