//! The welding run driver, one code path for 2D and 3D: step a [`Weld`] to its end while keeping
//! the run's records, writing VTK frames and checkpoints, and resuming from the newest complete
//! checkpoint of an earlier session.
//!
//! A program describes the run with [`RunOptions`] (checkpoint folder and schedule, VTK frames,
//! how many records), builds its scene in a closure that [`run_weld`] calls only when there is
//! nothing to resume, and watches the run through [`Progress`] (a progress bar, a log line). The
//! run that comes back ([`Run`]) holds the weld, its `N_l` record over the whole run and the wall
//! time of all its sessions.
//!
//! # Checkpoints
//!
//! Checkpoints of kind [`run_kind`] (`fsw-run<D2>`, `fsw-run<D3>`) go into
//! [`Checkpoints::dir`] through [`CheckpointDir`]: atomically, the last [`Checkpoints::keep`]
//! kept, by the [`Schedule`] (every so many steps, every so many wall-clock seconds) and always
//! at the end of the run (and of a session stopped by [`RunOptions::stop_after`]). The payload
//! is the physics key ([`RunOptions::key`]), the wall time so far (s), the `N_l` record, the
//! weld ([`Weld::encode`]) and the VTK series. A resumed run is bitwise the run that never
//! stopped, on any thread count; a checkpoint written with another key is refused, as is one of
//! another kind (the examples' earlier drivers wrote `fsw2d-run` and `fsw3d-run`).
use crate::metrics::BondCount;
use crate::weld::{Stage, Weld};
use mca_core::checkpoint::{CheckpointDir, Codec, Reader, Schedule, Writer};
use mca_core::output::vtk::VtkSeries;
use mca_core::prelude::*;
use std::path::{Path, PathBuf};

/// A point field written with every VTK frame of a run ([`Frames::fields`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameField {
    /// `temperature`: the automaton's temperature (K).
    Temperature,
    /// `plate`: the plate of origin (0: y < 0, 1: y > 0).
    Plate,
    /// `integral_displacement`: the path length travelled while welding (m).
    IntegralDisplacement,
    /// `sampled_path`: the path length sampled every 1/16 revolution (m; 0 before welding).
    SampledPath,
    /// `z_initial` (3D) or `y_initial` (2D): the last coordinate of the position at creation
    /// (m), the tracer of the through-thickness (3D) or cross-weld (2D) mixing.
    InitialHeight,
}

impl FrameField {
    /// The field's name in the VTK files of a `D`-dimensional run.
    pub fn name<D: Dim>(self) -> &'static str {
        match self {
            FrameField::Temperature => "temperature",
            FrameField::Plate => "plate",
            FrameField::IntegralDisplacement => "integral_displacement",
            FrameField::SampledPath => "sampled_path",
            FrameField::InitialHeight => ["x_initial", "y_initial", "z_initial"][D::N - 1],
        }
    }

    fn values<D: Dim>(self, weld: &Weld<D>) -> Vec<f64> {
        let n = weld.work.sim.len();
        match self {
            FrameField::Temperature => weld.heat.temperatures().to_vec(),
            FrameField::Plate => weld.work.plate.iter().map(|&p| p as f64).collect(),
            FrameField::IntegralDisplacement => weld.path.distances().to_vec(),
            FrameField::SampledPath => {
                let mut s = weld.sampled.lengths().to_vec();
                s.resize(n, 0.0);
                s
            }
            FrameField::InitialHeight => weld
                .work
                .sim
                .reference_positions()
                .iter()
                .map(|p| p[D::N - 1])
                .collect(),
        }
    }
}

/// The VTK frames of a run: a `.pvd` series of `.vtu` files, evenly spaced over the run and one
/// at the end. Use it to look at the run in ParaView.
#[derive(Clone, Debug)]
pub struct Frames {
    /// The folder of the series (created if missing).
    pub dir: PathBuf,
    /// The series name: `<dir>/<name>.pvd`, `<dir>/<name>_00000.vtu`, ...
    pub name: String,
    /// Frames over the run (every `total steps / count` steps; 0 counts as 1), plus the last.
    pub count: usize,
    /// The point fields of every frame, beside the core's own (positions, velocities, ...).
    pub fields: Vec<FrameField>,
}

/// Where and when a run writes its checkpoints.
#[derive(Clone, Debug)]
pub struct Checkpoints {
    /// The run's checkpoint folder (created if missing): files `ckpt-<step>.mca`.
    pub dir: PathBuf,
    /// When to write, besides the end of the run (steps and/or wall-clock seconds).
    pub schedule: Schedule,
    /// How many of the newest checkpoints to keep (≥ 1; 2 keeps one in reserve).
    pub keep: usize,
}

/// How [`run_weld`] drives a weld: its checkpoints, its frames and its records.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The settings that fix the physics of the run, in words (`"v_trans 4e-1 omega ..."`): the
    /// first field of every checkpoint; a resume is refused unless it is the same. Leave out
    /// what does not change the results (threads, output).
    pub key: String,
    /// The worker threads of this session (a resumed run may use others: the results do not
    /// change).
    pub parallelism: Parallelism,
    /// Checkpoints of the run; `None`: none (and nothing to resume from).
    pub checkpoints: Option<Checkpoints>,
    /// Continue from the newest complete checkpoint in [`Checkpoints::dir`] if there is one
    /// (otherwise start from the beginning).
    pub resume: bool,
    /// VTK frames; `None`: none.
    pub frames: Option<Frames>,
    /// About how many records over the run: every `total steps / records` steps (≥ 1) the run
    /// appends a [`BondCount`] and, while welding, a [`Weld::record`] sample.
    pub records: u64,
    /// End this session once the weld has taken this many steps (with a checkpoint, if any),
    /// leaving the run unfinished for a later resume: runs cut into slices of a batch queue's
    /// time limit. `None`: run to the end.
    pub stop_after: Option<u64>,
}

impl RunOptions {
    /// Options for a run with physics key `key`: sequential, no checkpoints, no frames, 400
    /// records, to the end.
    pub fn new(key: &str) -> Self {
        RunOptions {
            key: key.to_string(),
            parallelism: Parallelism::Sequential,
            checkpoints: None,
            resume: false,
            frames: None,
            records: 400,
            stop_after: None,
        }
    }
}

/// The checkpoint a run was resumed from.
#[derive(Clone, Debug)]
pub struct Resumed {
    /// Its file.
    pub path: PathBuf,
    /// Its step.
    pub step: u64,
    /// Newer files that did not open (an interrupted write, another kind), with the reason.
    pub skipped: Vec<(PathBuf, String)>,
}

/// A finished (or, after [`RunOptions::stop_after`], unfinished) welding run and its records.
pub struct Run<D: Dim> {
    /// The weld: workpiece, tool, heat, protocol, samples.
    pub weld: Weld<D>,
    /// Bonded pairs against time and pin path over the whole run (every
    /// `total / RunOptions::records` steps, and at the end).
    pub bonded: Vec<BondCount>,
    /// Wall-clock time of the run (s), over all its sessions.
    pub wall: f64,
    /// The checkpoint this session started from; `None`: from the beginning.
    pub resumed: Option<Resumed>,
}

impl<D: Dim> Run<D> {
    /// Whether the weld reached the end of its protocol.
    pub fn finished(&self) -> bool {
        self.weld.stage() == Stage::Done
    }
}

/// What a program sees of a run while it goes: a progress bar, a log. A closure
/// `FnMut(step, total, stage)` is one (its [`Progress::started`] does nothing).
pub trait Progress {
    /// Called once before the first step of this session: the total steps of the run and the
    /// checkpoint it resumed from (`None`: it starts from the beginning).
    fn started(&mut self, total: u64, resumed: Option<&Resumed>) {
        let _ = (total, resumed);
    }
    /// Called before the first step and every 256 steps: steps done, total steps of the run,
    /// the stage now.
    fn update(&mut self, step: u64, total: u64, stage: Stage);
}

impl<F: FnMut(u64, u64, Stage)> Progress for F {
    fn update(&mut self, step: u64, total: u64, stage: Stage) {
        self(step, total, stage)
    }
}

/// The checkpoint kind of the runs of [`run_weld`]: `fsw-run<D2>`, `fsw-run<D3>`.
pub fn run_kind<D: Dim>() -> String {
    format!("fsw-run<D{}>", D::N)
}

fn encode<D: Dim>(key: &str, run: &Run<D>, series: &Option<VtkSeries>) -> Vec<u8> {
    let mut w = Writer::new();
    key.to_string().put(&mut w);
    run.wall.put(&mut w);
    run.bonded.put(&mut w);
    run.weld.encode(&mut w);
    series.put(&mut w);
    w.finish(&run_kind::<D>())
}

/// The newest complete run checkpoint in `dir` and its VTK series, checked against the physics
/// key `key`; `None` when `dir` holds none. Refuses (with [`McaError::Checkpoint`]) a checkpoint
/// of other settings and a folder whose checkpoints are all unreadable or of another kind.
pub fn resume<D: Dim>(dir: &Path, key: &str) -> Result<Option<(Run<D>, Option<VtkSeries>)>> {
    if !dir.exists() {
        return Ok(None);
    }
    let kind = run_kind::<D>();
    let latest = CheckpointDir::latest(dir, &kind).map_err(|e| match e {
        McaError::Checkpoint { path, message } => McaError::Checkpoint {
            path,
            message: format!(
                "{message}; a run driver checkpoint is of kind {kind} (checkpoints of the \
                 examples' earlier drivers, fsw2d-run and fsw3d-run, cannot be resumed by this \
                 version: start the run again)"
            ),
        },
        e => e,
    })?;
    let Some(l) = latest else {
        return Ok(None);
    };
    let name = l.path.display().to_string();
    let mut r = Reader::open(&l.bytes, &kind, &name)?;
    let stored = String::get(&mut r)?;
    if stored != key {
        return Err(McaError::Checkpoint {
            path: name,
            message: format!(
                "written by a run with other settings:\n  checkpoint: {stored}\n  now:        \
                 {key}\ngive the same options as the run being resumed"
            ),
        });
    }
    let wall = f64::get(&mut r)?;
    let bonded = Codec::get(&mut r)?;
    let weld = Weld::<D>::decode(&mut r)?;
    let series = Codec::get(&mut r)?;
    r.finish()?;
    let run = Run {
        weld,
        bonded,
        wall,
        resumed: Some(Resumed {
            path: l.path,
            step: l.step,
            skipped: l.skipped,
        }),
    };
    Ok(Some((run, series)))
}

fn write_frame<D: Dim>(s: &mut VtkSeries, weld: &Weld<D>, fields: &[FrameField]) -> Result<()> {
    let values: Vec<Vec<f64>> = fields.iter().map(|f| f.values(weld)).collect();
    let extra: Vec<(&str, &[f64])> = fields
        .iter()
        .zip(&values)
        .map(|(f, v)| (f.name::<D>(), v.as_slice()))
        .collect();
    s.write_with(&weld.work.sim, &extra)?;
    Ok(())
}

/// Run a weld to its end (or to [`RunOptions::stop_after`]): resume it from the newest complete
/// checkpoint when `opts.resume` asks and there is one, otherwise build it with `start` (called
/// only then); record, write frames and checkpoints as `opts` says; report to `progress`.
///
/// Errors: those of `start`, of the step, of the files (checkpoints, frames), a checkpoint of
/// other settings or of another kind, and `opts.records == 0`.
pub fn run_weld<D: Dim>(
    opts: &RunOptions,
    start: impl FnOnce() -> Result<Weld<D>>,
    progress: &mut dyn Progress,
) -> Result<Run<D>> {
    if opts.records == 0 {
        return Err(McaError::OutOfRange {
            name: "records over the run",
            value: 0.0,
            allowed: "≥ 1",
        });
    }
    let resumed = match (&opts.checkpoints, opts.resume) {
        (Some(c), true) => resume::<D>(&c.dir, &opts.key)?,
        _ => None,
    };
    let (mut run, mut series) = match resumed {
        Some((mut run, series)) => {
            run.weld.work.sim.set_parallelism(opts.parallelism)?;
            (run, series)
        }
        None => {
            let weld = start()?;
            let series = match &opts.frames {
                Some(f) => Some(VtkSeries::new(&f.dir, &f.name, false)?),
                None => None,
            };
            let run = Run {
                weld,
                bonded: Vec::new(),
                wall: 0.0,
                resumed: None,
            };
            (run, series)
        }
    };
    let mut ckpt = match &opts.checkpoints {
        Some(c) => Some(CheckpointDir::new(&c.dir, c.keep, c.schedule)?),
        None => None,
    };
    let fields: &[FrameField] = opts.frames.as_ref().map_or(&[], |f| f.fields.as_slice());
    let total = run.weld.total_steps();
    let frame_every = opts
        .frames
        .as_ref()
        .map(|f| (total / f.count.max(1) as u64).max(1))
        .unwrap_or(u64::MAX);
    let record_every = (total / opts.records).max(1);
    let stop = |k: u64| opts.stop_after.is_some_and(|n| k >= n);
    let mut stage = run.weld.stage();
    progress.started(total, run.resumed.as_ref());
    progress.update(run.weld.work.sim.steps().min(total), total, stage);
    let t0 = std::time::Instant::now();
    let wall0 = run.wall;
    while stage != Stage::Done && !stop(run.weld.work.sim.steps()) {
        stage = run.weld.step()?;
        let k = run.weld.work.sim.steps();
        if k % record_every == 0 || stage == Stage::Done {
            let w = &run.weld;
            run.bonded.push(BondCount {
                time: w.work.sim.time(),
                path: w.pin_path(),
                bonded: w.work.sim.bonded_count(),
            });
            if stage == Stage::Welding {
                run.weld.record()?;
            }
        }
        if let Some(s) = series.as_mut() {
            if k % frame_every == 0 || stage == Stage::Done {
                write_frame(s, &run.weld, fields)?;
            }
        }
        if let Some(c) = ckpt.as_mut() {
            if stage == Stage::Done || stop(k) || c.due(k) {
                run.wall = wall0 + t0.elapsed().as_secs_f64();
                c.write(k, &encode(&opts.key, &run, &series))?;
            }
        }
        if k % 256 == 0 {
            progress.update(k.min(total), total, stage);
        }
    }
    run.wall = wall0 + t0.elapsed().as_secs_f64();
    Ok(run)
}
