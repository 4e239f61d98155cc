//! Shared by the 3D welding examples: one run of the study-A 3D scene from a configuration
//! (with checkpoints and `--resume`), its findings (N_l(S), weld width, through-thickness
//! displacement), its pictures and its summary.
#![allow(dead_code)]

use crate::common;
use mca::fsw::{
    two_plates_3d, ContactLaw, Findings3, FrameField, Frames, Kinematics, PinShape, Plates3,
    Protocol, RunOptions, Shoulder, Ultrasonic, Weld,
};
use mca::prelude::*;
use mca::thermal::HeatSettings;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub type R<T> = std::result::Result<T, String>;

/// The pin shapes of the study (dimensions not published; see docs/fsw.md).
pub const PINS: [&str; 7] = [
    "cylinder",
    "cone",
    "pyramid",
    "pyramid-wide",
    "cone-wings",
    "cylinder-wings",
    "cylinder-shoulder",
];

/// One 3D welding run's settings.
#[derive(Clone, Debug)]
pub struct Config3 {
    /// Automaton size (m).
    pub spacing: f64,
    pub mass_scaling: f64,
    pub revolutions: f64,
    /// Pin travel after the rotation (m).
    pub travel: f64,
    /// Welding speed (m/s).
    pub v_trans: f64,
    /// Pin angular velocity (rad/s).
    pub omega: f64,
    /// Threads, checkpoints, `--resume`.
    pub run: common::RunFlags,
    pub pin: String,
    /// Longitudinal vibration: displacement amplitude (m) and frequency (Hz); 0: none.
    pub vib_amplitude: f64,
    pub vib_frequency: f64,
}

impl Default for Config3 {
    fn default() -> Self {
        Config3 {
            spacing: 6e-4,
            mass_scaling: 1000.0,
            revolutions: 1.0,
            travel: 4e-3,
            v_trans: 0.3,
            omega: 800.0,
            run: common::RunFlags::threads(2),
            pin: "cylinder".into(),
            vib_amplitude: 0.0,
            vib_frequency: 1e3,
        }
    }
}

/// The help of the shared options: the scene's ([`SHARED_OPTIONS`]) and the run control's.
pub fn options_help() -> String {
    format!("{SHARED_OPTIONS}\n{}", common::RUN_FLAGS_HELP)
}

pub const SHARED_OPTIONS: &str = "  --spacing D           automaton size (m)
  --mass-scaling S      mass scaling factor ≥ 1
  --revolutions N       revolutions of rotation alone before travelling
  --travel L            pin travel (m)
  --v-trans V           welding speed (m/s)
  --omega W             pin angular velocity (1/s, default 800)
  --pin P               cylinder | cone | pyramid | pyramid-wide | cone-wings | cylinder-wings |
                        cylinder-shoulder (dimensions not published: see docs/fsw.md)
  --vib-amplitude A     longitudinal vibration, displacement amplitude (m, default 0: none)
  --vib-frequency F     its frequency (Hz, default 1e3)";

impl Config3 {
    /// Parse one shared option; false if `k` is not one.
    pub fn option(&mut self, k: &str, it: &mut impl Iterator<Item = String>) -> R<bool> {
        if self.run.option(k, it)? {
            return Ok(true);
        }
        let mut pos = || common::positive(k, it);
        match k {
            "--spacing" => self.spacing = pos()?,
            "--mass-scaling" => self.mass_scaling = pos()?,
            "--revolutions" => self.revolutions = pos()?,
            "--travel" => self.travel = pos()?,
            "--v-trans" => self.v_trans = pos()?,
            "--omega" => self.omega = pos()?,
            "--vib-amplitude" => {
                self.vib_amplitude = common::number(k, it)?;
                if self.vib_amplitude < 0.0 {
                    return Err(format!("{k} must be ≥ 0 (m), got {}", self.vib_amplitude));
                }
            }
            "--vib-frequency" => self.vib_frequency = pos()?,
            "--pin" => {
                let p = it.next().ok_or("--pin needs a value")?;
                if !PINS.contains(&p.as_str()) {
                    return Err(format!("unknown --pin {p}: one of {}", PINS.join(", ")));
                }
                self.pin = p;
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// The paper profile: d = 0.1 mm, no mass scaling, five revolutions, 10 mm of travel.
    pub fn paper(&mut self) {
        self.spacing = 1e-4;
        self.mass_scaling = 1.0;
        self.revolutions = 5.0;
        self.travel = 10e-3;
    }

    /// The settings that fix the physics (a resumed run must have the same).
    pub fn physics_key(&self) -> String {
        format!(
            "d {:e} ms {:e} revs {:e} travel {:e} v {:e} omega {:e} pin {} vib {:e} {:e}",
            self.spacing,
            self.mass_scaling,
            self.revolutions,
            self.travel,
            self.v_trans,
            self.omega,
            self.pin,
            self.vib_amplitude,
            self.vib_frequency
        )
    }

    /// The pin: the cylinder of radius 1.5 mm; a cone from 0.75 mm at the bottom to 1.5 mm at
    /// the top; square pyramids of half-width 1.06 mm (diagonal 3 mm) and 1.5 mm, tapering to
    /// 0.6 of it at the bottom; cone or cylinder cores with 3 fins 0.3 mm thick reaching 1.8 mm.
    /// `cylinder-shoulder` is the cylinder with a turning shoulder of radius 3 mm (an extension).
    pub fn shape(&self) -> Option<PinShape> {
        let t3 = Plates3::default().thickness;
        match self.pin.as_str() {
            "cone" => Some(PinShape::Cone {
                r_bottom: 0.75e-3,
                r_top: 1.5e-3,
                bottom: 0.0,
                top: t3,
            }),
            "pyramid" => Some(PinShape::Pyramid {
                half_bottom: 0.64e-3,
                half_top: 1.06e-3,
                bottom: 0.0,
                top: t3,
            }),
            "pyramid-wide" => Some(PinShape::Pyramid {
                half_bottom: 0.9e-3,
                half_top: 1.5e-3,
                bottom: 0.0,
                top: t3,
            }),
            "cone-wings" => Some(PinShape::Winged {
                r_bottom: 0.75e-3,
                r_top: 1.5e-3,
                bottom: 0.0,
                top: t3,
                wings: 3,
                reach: 1.8e-3,
                thickness: 0.3e-3,
            }),
            "cylinder-wings" => Some(PinShape::Winged {
                r_bottom: 1.5e-3,
                r_top: 1.5e-3,
                bottom: 0.0,
                top: t3,
                wings: 3,
                reach: 1.8e-3,
                thickness: 0.3e-3,
            }),
            _ => None,
        }
    }

    pub fn plates(&self) -> Plates3 {
        Plates3 {
            spacing: self.spacing,
            pin_shape: self.shape(),
            ..Plates3::default()
        }
    }

    /// The longitudinal vibration as a velocity amplitude `2πνD` (m/s).
    pub fn vibration(&self) -> Option<Ultrasonic> {
        (self.vib_amplitude > 0.0).then_some(Ultrasonic {
            amplitude: 2.0 * std::f64::consts::PI * self.vib_frequency * self.vib_amplitude,
            frequency: self.vib_frequency,
            across: false,
        })
    }
}

/// A finished (or resumed) 3D run and its records.
pub type Run3 = mca::fsw::Run<D3>;

/// The 3D weld of `cfg`, at its start: stage 1 is rotation alone while the held faces press the
/// plates onto the pin; stage 2 is skipped.
pub fn scene(cfg: &Config3) -> mca::Result<Weld<D3>> {
    let settings = Settings {
        mass_scaling: cfg.mass_scaling,
        pair_damping: 0.1,
        parallelism: cfg.run.parallelism(),
        ..Settings::default()
    };
    let work = two_plates_3d(&cfg.plates(), settings)?;
    let kin = Kinematics {
        omega: cfg.omega,
        v_trans: cfg.v_trans,
        start: 0.0,
        plunge: None,
        ultrasonic: cfg.vibration(),
    };
    let protocol = Protocol {
        compression: 1e-3,
        compression_time: cfg.revolutions * 2.0 * std::f64::consts::PI / cfg.omega,
        hold_time: 0.0,
        travel: cfg.travel,
    };
    let heat = HeatSettings {
        dissipation_heat: false,
        ..HeatSettings::default()
    };
    let mut weld = Weld::new(work, kin, ContactLaw::default(), protocol, heat)?;
    if cfg.pin == "cylinder-shoulder" {
        weld.tool.set_shoulder(Shoulder {
            radius: 3e-3,
            mu: 0.5,
            depth: 0.05 * cfg.spacing,
        })?;
    }
    Ok(weld)
}

/// Build and run one 3D weld with the run driver of mca-fsw (VTK frames into `vtk` if given),
/// checkpointing into `cfg.checkpoints/<label>` and resuming from there with `--resume`.
pub fn run(cfg: &Config3, vtk: Option<(&Path, usize)>, label: &str) -> R<Run3> {
    let opts = RunOptions {
        frames: vtk.map(|(dir, count)| Frames {
            dir: dir.to_path_buf(),
            name: "fsw3d".into(),
            count,
            fields: vec![
                FrameField::Temperature,
                FrameField::Plate,
                FrameField::InitialHeight,
            ],
        }),
        ..cfg.run.weld_options(cfg.physics_key(), label, 300)
    };
    common::run_weld(&opts, label, || scene(cfg))
}

/// The findings of a finished 3D run ([`Weld::findings`]).
pub fn findings(cfg: &Config3, run: &Run3) -> R<Findings3> {
    run.weld
        .findings(&cfg.plates(), &run.bonded)
        .map_err(|e| e.to_string())
}

/// The summary of a finished 3D run, as printed and written to `summary.txt`.
pub fn summary(cfg: &Config3, f: &Findings3, run: &Run3) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{} pin, V_trans = {} m/s, ω = {} 1/s, {} revolution(s), travel {:.3e} m, d = {:.3e} m, \
         mass scaling ×{}{}: {} automata, {} steps, wall {:.1} s",
        cfg.pin,
        cfg.v_trans,
        cfg.omega,
        cfg.revolutions,
        cfg.travel,
        cfg.spacing,
        cfg.mass_scaling,
        if cfg.vib_amplitude > 0.0 {
            format!(
                ", vibration {:.0} μm at {:.0} Hz",
                cfg.vib_amplitude * 1e6,
                cfg.vib_frequency
            )
        } else {
            String::new()
        },
        f.automata,
        f.steps,
        run.wall
    );
    let _ = writeln!(
        t,
        "bonded pairs: {} at the start, {} after the rotation alone (initial drop {}), {} at the end",
        f.n0,
        f.after_rotation,
        f.n0 as i64 - f.after_rotation as i64,
        f.n_end
    );
    let _ = writeln!(
        t,
        "N_l(S) slope while travelling: {} pairs/m (roughness {:.1} pairs)",
        f.slope.map(|x| format!("{x:.4e}")).unwrap_or("–".into()),
        f.roughness
    );
    let _ = writeln!(
        t,
        "stirred width {:.3} mm; through-thickness displacement of the stirred automata: mean \
         {:.4} mm, {:.1} % moved more than d/2",
        f.width * 1e3,
        f.dz_mean * 1e3,
        100.0 * f.dz_share
    );
    let _ = writeln!(
        t,
        "bonds broken {} / formed {}; peak temperature {:.1} K; mean tool torque (second half) \
         {:.4e} N·m",
        f.broken, f.formed, f.t_peak, f.torque
    );
    let _ = writeln!(t, "state fingerprint {:016x}", run.weld.fingerprint());
    let _ = writeln!(
        t,
        "execution plan of the step: {}",
        run.weld.work.sim.plan()
    );
    let _ = writeln!(
        t,
        "{}",
        common::stage_line(run.weld.work.sim.stage_times(), run.wall)
    );
    t
}

/// The `N_l(S)` curve of a run while travelling: (pin path mm, bonded pairs).
pub fn nl_series(run: &Run3) -> Vec<(f64, f64)> {
    run.bonded
        .iter()
        .filter(|x| x.path > 0.0)
        .map(|x| (x.path * 1e3, x.bonded as f64))
        .collect()
}

/// The N_l(S) table of a run.
pub fn nl_csv(run: &Run3) -> String {
    let mut csv = String::from("time_s,path_m,bonded_pairs\n");
    for b in &run.bonded {
        let _ = writeln!(csv, "{:.6e},{:.6e},{}", b.time, b.path, b.bonded);
    }
    csv
}

/// Top view and cross-section pictures of a run into `dir` (`prefix` before each name).
pub fn pictures(cfg: &Config3, run: &Run3, dir: &Path, prefix: &str) -> R<Vec<String>> {
    let weld = &run.weld;
    let sim = &weld.work.sim;
    let plates = cfg.plates();
    let d = cfg.spacing;
    let n = sim.len();
    let pin = weld.tool.centre(sim.time());
    let r_pin = plates
        .pin_shape
        .map(|s| s.radius())
        .unwrap_or(plates.pin_radius);
    let pos: Vec<[f64; 3]> = sim.positions().iter().map(|p| [p[0], p[1], p[2]]).collect();
    // The tracer: every automaton's position at creation.
    let z_ref = sim.reference_positions();
    let plate_c = |p: u8| {
        if p == 0 {
            (40, 90, 200)
        } else {
            (235, 140, 30)
        }
    };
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
    let mut names = Vec::new();
    let mut name = |s: &str| {
        let f = format!("{prefix}{s}");
        names.push(f.clone());
        dir.join(f)
    };
    let window_top = (0.0, plates.length, -plates.width, plates.width);
    let top_xy: Vec<(f64, f64)> = top.iter().map(|&i| (pos[i][0], pos[i][1])).collect();
    common::disc_map(
        &name("top_plates.png"),
        "Top view: material by plate of origin (white: pores)",
        &top_xy,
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
        &name("top_temperature.png"),
        "Top view: temperature (K)",
        &top_xy,
        &top.iter()
            .map(|&i| common::colormap((temps[i] - tlo) / (thi - tlo)))
            .collect::<Vec<_>>(),
        0.6 * d,
        window_top,
        &decor(Some((tlo, thi, "T (K)")), None, true),
    )?;
    // Cross-section across the weld, half-way along the path travelled.
    let xc = plates.pin_start + 0.5 * cfg.travel;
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
        &name("section_plates.png"),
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
        &name("section_tracer.png"),
        &format!(
            "Cross-section at x = {:.1} mm: initial height (tracer)",
            xc * 1e3
        ),
        &yz,
        &slab
            .iter()
            .map(|&i| common::colormap(z_ref[i][2] / plates.thickness))
            .collect::<Vec<_>>(),
        0.6 * d,
        window_cut,
        &decor(
            Some((0.0, plates.thickness * 1e3, "z₀ (mm)")),
            labels,
            false,
        ),
    )?;
    Ok(names)
}

/// The table row of a run for the sweep examples (`wall`: its wall time, s).
pub fn row(label: &str, f: &Findings3, wall: f64) -> String {
    format!(
        "| {label} | {} | {} | {:.3} | {:.1} | {:.3} | {:.3} | {:.1} | {} / {} | {:.0} | {:.0} |",
        f.n0 as i64 - f.after_rotation as i64,
        f.slope.map(|x| format!("{x:.3e}")).unwrap_or("–".into()),
        f.width * 1e3,
        f.roughness,
        f.dz_mean * 1e3,
        100.0 * f.dz_share,
        f.t_peak,
        f.broken,
        f.formed,
        f.steps,
        wall
    )
}

pub const ROW_HEADER: &str = "| run | initial drop | N_l slope (pairs/m) | stirred width (mm) | N_l roughness (pairs) | mean |Δz| stirred (mm) | % moved > d/2 in z | T peak (K) | broken / formed | steps | wall (s) |\n|---|---|---|---|---|---|---|---|---|---|---|";

/// CSV of the sweep's findings (`wall`: the run's wall time, s).
pub fn csv_row(label: &str, f: &Findings3, wall: f64) -> String {
    format!(
        "{label},{},{},{:.6e},{:.4},{:.6},{:.4},{:.2},{:.6e},{},{},{},{:.1}",
        f.n0 as i64 - f.after_rotation as i64,
        f.slope.map(|x| format!("{x:.6e}")).unwrap_or_default(),
        f.width,
        f.roughness,
        f.dz_mean * 1e3,
        f.dz_share,
        f.t_peak,
        f.torque,
        f.broken,
        f.formed,
        f.steps,
        wall
    )
}

pub const CSV_HEADER: &str = "run,initial_drop,nl_slope_per_m,stirred_width_m,nl_roughness,dz_mean_mm,dz_share,t_peak_K,torque_Nm,broken,formed,steps,wall_s";

/// Run a sweep: every `(label, config)` in turn (each with its own checkpoints, so `--resume`
/// skips finished runs), its pictures under a label prefix, the overlaid N_l(S) curves, a
/// Markdown table and a CSV of the findings. Returns the findings in order.
pub fn sweep(dir: &Path, title: &str, runs: &[(String, Config3)]) -> R<Vec<Findings3>> {
    let mut all = Vec::new();
    let mut curves = Vec::new();
    let mut table = format!("{ROW_HEADER}\n");
    let mut csv = format!("{CSV_HEADER}\n");
    let t0 = std::time::Instant::now();
    for (k, (label, cfg)) in runs.iter().enumerate() {
        let tag = format!("{label} ({}/{})", k + 1, runs.len());
        let slug = common::slug(label);
        let run = run(cfg, Some((&dir.join(format!("vtk_{slug}")), 5)), &tag)?;
        let f = findings(cfg, &run)?;
        print!("{}", summary(cfg, &f, &run));
        std::fs::write(dir.join(format!("{slug}_nl_s.csv")), nl_csv(&run))
            .map_err(|e| e.to_string())?;
        pictures(cfg, &run, dir, &format!("{slug}_"))?;
        curves.push((label.clone(), nl_series(&run)));
        table.push_str(&row(label, &f, run.wall));
        table.push('\n');
        csv.push_str(&csv_row(label, &f, run.wall));
        csv.push('\n');
        all.push(f);
    }
    let series: Vec<common::Series> = curves
        .iter()
        .enumerate()
        .map(|(k, (label, pts))| common::Series {
            label,
            points: pts.clone(),
            color: common::PALETTE[k % common::PALETTE.len()],
            thin: false,
        })
        .collect();
    common::line_plot(
        &dir.join("nl_s.png"),
        title,
        "pin path S (mm)",
        "bonded pairs",
        &series,
    )?;
    std::fs::write(dir.join("table.md"), &table).map_err(|e| e.to_string())?;
    std::fs::write(dir.join("findings.csv"), &csv).map_err(|e| e.to_string())?;
    println!("\n{table}");
    println!(
        "{} runs in {:.0} s; wrote {}: nl_s.png table.md findings.csv <run>_nl_s.csv \
         <run>_top_plates.png <run>_section_tracer.png ... vtk_<run>/fsw3d.pvd",
        runs.len(),
        t0.elapsed().as_secs_f64(),
        dir.display()
    );
    Ok(all)
}

/// Parse a sweep example's command line: the shared options (applied to every run), `--out`,
/// `--quick`/`--paper` (the paper profile's resolution), `--help`. Returns the base config and
/// the output folder, or `None` after printing help.
pub fn sweep_args(name: &str, default_out: &str, help: &str) -> R<Option<(Config3, PathBuf)>> {
    let mut cfg = Config3 {
        spacing: 8e-4,
        travel: 2e-3,
        ..Config3::default()
    };
    let mut out = default_out.to_string();
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        match k.as_str() {
            "--quick" => {}
            "--paper" => cfg.paper(),
            "--out" => out = it.next().ok_or("--out needs a value")?,
            "--help" | "-h" => {
                println!(
                    "{name}: {help}\n  --quick (default) d = 0.8 mm, mass scaling 1000, 1 \
                     revolution, 2 mm of travel\n  --paper d = 0.1 mm, no mass scaling, 5 \
                     revolutions, 10 mm\n{}\n  --out DIR             output folder (default \
                     {default_out})",
                    options_help()
                );
                return Ok(None);
            }
            other => {
                if !cfg.option(other, &mut it)? {
                    return Err(format!("unknown option {other}; try --help"));
                }
            }
        }
    }
    let dir = cfg.run.output(&out)?;
    Ok(Some((cfg, dir)))
}
