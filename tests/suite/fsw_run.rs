//! The welding run driver (`mca::fsw::run`): a run stopped after some steps and resumed from its
//! checkpoint — on another thread count — ends bitwise the run that never stopped (state
//! fingerprint, `N_l` record, VTK series); in 2D to the end of a short weld, in 3D for some
//! steps. A checkpoint of other settings or of another kind is refused, with a message that
//! says so.
use crate::common;
use mca::core::checkpoint::{CheckpointDir, Schedule, Writer};
use mca::fsw::{
    run_weld, BondCount, Checkpoints, FrameField, Frames, Run, RunOptions, Stage, Weld,
};
use mca::prelude::*;
use std::path::Path;

const TRAVEL: f64 = 1e-3;

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("mca-fsw-run-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn options(out: &Path, threads: usize) -> RunOptions {
    RunOptions {
        parallelism: if threads > 1 {
            Parallelism::Threads(threads)
        } else {
            Parallelism::Sequential
        },
        checkpoints: Some(Checkpoints {
            dir: out.join("checkpoints"),
            schedule: Schedule {
                every_steps: Some(150),
                every_seconds: None,
            },
            keep: 2,
        }),
        frames: Some(Frames {
            dir: out.join("vtk"),
            name: "weld".into(),
            count: 4,
            fields: vec![
                FrameField::Temperature,
                FrameField::Plate,
                FrameField::SampledPath,
                FrameField::InitialHeight,
            ],
        }),
        records: 50,
        ..RunOptions::new("short weld 2D")
    }
}

fn fresh() -> Result<Weld<D2>> {
    Ok(common::short_weld_2d(1, TRAVEL).0)
}

fn not_called<D: Dim>() -> Result<Weld<D>> {
    Err(McaError::Invalid("the scene was built on resume".into()))
}

fn quiet(_: u64, _: u64, _: Stage) {}

fn bits(b: &[BondCount]) -> Vec<(u64, u64, usize)> {
    b.iter()
        .map(|x| (x.time.to_bits(), x.path.to_bits(), x.bonded))
        .collect()
}

fn same_run<D: Dim>(a: &Run<D>, b: &Run<D>) {
    assert_eq!(
        a.weld.fingerprint(),
        b.weld.fingerprint(),
        "the resumed run is not bitwise the uninterrupted one"
    );
    assert_eq!(bits(&a.bonded), bits(&b.bonded), "the N_l records differ");
}

#[test]
fn fsw_run_stopped_and_resumed_2d_is_the_uninterrupted_run() {
    let (a_dir, b_dir) = (scratch("a"), scratch("b"));
    let a = run_weld(&options(&a_dir, 1), fresh, &mut quiet).unwrap();
    assert!(a.finished() && a.resumed.is_none());
    let total = a.weld.total_steps();
    assert!(a.bonded.len() >= 50, "{} records", a.bonded.len());

    // Stopped part-way, off the checkpoint interval: the stop writes its own checkpoint.
    let stop = total / 2 + 7;
    let mut opts = options(&b_dir, 1);
    opts.stop_after = Some(stop);
    let b = run_weld(&opts, fresh, &mut quiet).unwrap();
    assert!(!b.finished());
    assert_eq!(b.weld.work.sim.steps(), stop);
    let stored = CheckpointDir::new(&b_dir.join("checkpoints"), 2, Schedule::default())
        .unwrap()
        .files()
        .unwrap();
    assert_eq!(stored.last().map(|f| f.0), Some(stop), "{stored:?}");

    // Resumed on two threads: the scene is not built again.
    let mut opts = options(&b_dir, 2);
    opts.resume = true;
    let mut seen = None;
    let mut watch = |k: u64, _: u64, _: Stage| {
        seen.get_or_insert(k);
    };
    let b = run_weld(&opts, not_called::<D2>, &mut watch).unwrap();
    assert_eq!(
        seen,
        Some(stop),
        "the first report is the step resumed from"
    );
    assert_eq!(b.resumed.as_ref().map(|r| r.step), Some(stop));
    assert!(b.finished());
    same_run(&a, &b);
    for f in ["weld.pvd", "weld_00003.vtu"] {
        assert_eq!(
            std::fs::read(a_dir.join("vtk").join(f)).unwrap(),
            std::fs::read(b_dir.join("vtk").join(f)).unwrap(),
            "{f} differs"
        );
    }
    // A finished run resumed is returned as it is.
    let c = run_weld(&opts, not_called::<D2>, &mut quiet).unwrap();
    same_run(&a, &c);
    let _ = std::fs::remove_dir_all(&a_dir);
    let _ = std::fs::remove_dir_all(&b_dir);
}

#[test]
fn fsw_run_stopped_and_resumed_3d_is_the_uninterrupted_run() {
    let start = || -> Result<Weld<D3>> { Ok(common::short_weld_3d()?.0) };
    let dir = scratch("3d");
    // The same records in both runs (every `total / 400` steps: several in the 60 steps).
    let opts = |stop: u64, resume: bool, threads: usize| RunOptions {
        key: "short weld 3D".into(),
        stop_after: Some(stop),
        resume,
        frames: None,
        records: 400,
        ..options(&dir, threads)
    };
    let uninterrupted = RunOptions {
        stop_after: Some(60),
        records: 400,
        ..RunOptions::new("short weld 3D")
    };
    let a = run_weld(&uninterrupted, start, &mut quiet).unwrap();
    assert_eq!(a.weld.work.sim.steps(), 60);
    let b = run_weld(&opts(25, false, 1), start, &mut quiet).unwrap();
    assert_eq!(b.weld.work.sim.steps(), 25);
    let b = run_weld(&opts(60, true, 2), not_called::<D3>, &mut quiet).unwrap();
    assert_eq!(b.resumed.as_ref().map(|r| r.step), Some(25));
    assert!(a.bonded.len() > 2, "{} records", a.bonded.len());
    same_run(&a, &b);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fsw_run_refuses_a_checkpoint_of_other_settings_or_kind() {
    let dir = scratch("refuse");
    let mut opts = options(&dir, 1);
    opts.stop_after = Some(20);
    run_weld(&opts, fresh, &mut quiet).unwrap();
    opts.resume = true;
    opts.key = "short weld 2D, other settings".into();
    let e = run_weld(&opts, not_called::<D2>, &mut quiet)
        .err()
        .expect("a checkpoint of other settings is refused")
        .to_string();
    assert!(
        e.contains("other settings") && e.contains("short weld 2D"),
        "{e}"
    );

    // A folder holding only a checkpoint of the examples' earlier driver.
    let old = scratch("old");
    let mut ck = CheckpointDir::new(&old.join("checkpoints"), 2, Schedule::default()).unwrap();
    ck.write(100, &Writer::new().finish("fsw2d-run")).unwrap();
    let mut opts = options(&old, 1);
    opts.resume = true;
    let e = run_weld(&opts, not_called::<D2>, &mut quiet)
        .err()
        .expect("a checkpoint of another kind is refused")
        .to_string();
    assert!(e.contains("fsw2d-run") && e.contains("fsw-run<D2>"), "{e}");

    // No records over the run: refused, not a division by zero.
    let mut opts = RunOptions::new("x");
    opts.records = 0;
    assert!(run_weld(&opts, fresh, &mut quiet).is_err());
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&old);
}
