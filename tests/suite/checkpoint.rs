//! N4: restore at step k and continue gives bitwise the state of the run that never stopped — in
//! 2D and 3D welding runs with plasticity, fracture, re-bonding, heat and the tool on — also when
//! the continuation runs on another thread count (N3 after a restart). Damaged, foreign and
//! other-version files are refused with a message, never misread.
use crate::common;
use mca::core::checkpoint::{self, CheckpointDir, Schedule};
use mca::fsw::{two_plates_3d, ContactLaw, Kinematics, Plates3, Protocol, Stage, Weld};
use mca::prelude::*;
use mca::thermal::{HeatSettings, Solver};

fn threads(t: usize) -> Parallelism {
    if t > 1 {
        Parallelism::Threads(t)
    } else {
        Parallelism::Sequential
    }
}

fn weld_2d() -> Weld<D2> {
    common::short_weld_2d(1, 2e-3).0
}

fn weld_3d() -> Weld<D3> {
    let plates = Plates3 {
        spacing: 8e-4,
        ..Plates3::default()
    };
    let settings = Settings {
        mass_scaling: 1000.0,
        pair_damping: 0.1,
        ..Settings::default()
    };
    let work = two_plates_3d(&plates, settings).unwrap();
    let kin = Kinematics {
        omega: 800.0,
        v_trans: 0.5,
        start: 0.0,
        plunge: None,
        ultrasonic: None,
    };
    let protocol = Protocol {
        compression: 1e-3,
        compression_time: 0.5e-3,
        hold_time: 0.0,
        travel: 0.6e-3,
    };
    // The implicit heat solver: its factorization is not stored and must be rebuilt identically.
    let heat = HeatSettings {
        solver: Solver::Implicit { dt: 2e-6 },
        ..HeatSettings::default()
    };
    Weld::new(work, kin, ContactLaw::default(), protocol, heat).unwrap()
}

/// Step to the end, recording every 25 steps of the welding stage.
fn finish<D: Dim>(weld: &mut Weld<D>) {
    loop {
        let s = weld.step().unwrap();
        if s == Stage::Welding && weld.work.sim.steps() % 25 == 0 {
            weld.record().unwrap();
        }
        if s == Stage::Done {
            break;
        }
    }
}

/// Run to step `k`, checkpoint, run on to the end; restore the checkpoint on `t` threads and run
/// to the end; the two end states must have the same checkpoint bytes.
fn restart_case<D: Dim>(mut weld: Weld<D>, k: u64, t: usize) {
    while weld.work.sim.steps() < k {
        let s = weld.step().unwrap();
        if s == Stage::Welding && weld.work.sim.steps() % 25 == 0 {
            weld.record().unwrap();
        }
    }
    let bytes = weld.checkpoint();
    let (broken_k, formed_k) = (weld.work.sim.broken_count(), weld.work.sim.formed_count());
    assert_eq!(
        weld.stage(),
        Stage::Welding,
        "checkpoint inside the welding stage"
    );
    finish(&mut weld);
    let sim = &weld.work.sim;
    println!(
        "N4 {}D: {} automata, checkpoint at step {k} of {} ({} bytes); after it {} bonds broke \
         and {} formed",
        D::N,
        sim.len(),
        sim.steps(),
        bytes.len(),
        sim.broken_count() - broken_k,
        sim.formed_count() - formed_k
    );
    // The continuation must exercise the history: bonds break and form after the restart.
    assert!(sim.broken_count() > broken_k && sim.formed_count() > formed_k);

    let mut back = Weld::<D>::restore(&bytes, "<memory>").unwrap();
    assert_eq!(back.work.sim.steps(), k);
    back.work.sim.set_parallelism(threads(t)).unwrap();
    finish(&mut back);
    back.work
        .sim
        .set_parallelism(Parallelism::Sequential)
        .unwrap();
    let (a, b) = (weld.checkpoint(), back.checkpoint());
    assert_eq!(a.len(), b.len());
    if a != b {
        let first = a.iter().zip(&b).position(|(x, y)| x != y).unwrap();
        panic!("the restarted run differs from the uninterrupted one from byte {first}");
    }
    assert!(back.heat.temperatures() == weld.heat.temperatures());
    assert_eq!(back.samples, weld.samples);
}

#[test]
fn d2_weld_restart_is_bitwise() {
    restart_case(weld_2d(), 1500, 1);
}

#[test]
fn d2_weld_restart_on_two_threads_is_bitwise() {
    restart_case(weld_2d(), 1500, 2);
}

#[test]
fn d3_weld_restart_is_bitwise() {
    restart_case(weld_3d(), 400, 2);
}

#[test]
fn damaged_and_foreign_checkpoints_are_refused() {
    let mut weld = weld_2d();
    for _ in 0..10 {
        weld.step().unwrap();
    }
    let bytes = weld.checkpoint();
    // A 2D weld is not a 3D weld, nor a bare simulation.
    let e = Weld::<D3>::restore(&bytes, "w.mca").err().unwrap();
    assert!(
        e.to_string().contains("holds a Weld<D2>, not a Weld<D3>"),
        "{e}"
    );
    let e = Simulation::<D2>::restore(&bytes).err().unwrap();
    assert!(e.to_string().contains("not a Simulation<D2>"), "{e}");
    // Truncated (an interrupted copy), corrupted, another format version.
    let e = Weld::<D2>::restore(&bytes[..bytes.len() / 2], "w.mca")
        .err()
        .unwrap();
    assert!(e.to_string().contains("truncated"), "{e}");
    let mut bad = bytes.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x10;
    let e = Weld::<D2>::restore(&bad, "w.mca").err().unwrap();
    assert!(e.to_string().contains("hash"), "{e}");
    let mut old = bytes.clone();
    old[8..12].copy_from_slice(&(checkpoint::FORMAT_VERSION + 1).to_le_bytes());
    let e = Weld::<D2>::restore(&old, "w.mca").err().unwrap();
    let msg = e.to_string();
    assert!(
        msg.contains(&format!(
            "format version {}, this build of mca reads version {}",
            checkpoint::FORMAT_VERSION + 1,
            checkpoint::FORMAT_VERSION
        )),
        "{msg}"
    );
    // A bare simulation round-trips through its own checkpoint.
    let sim_bytes = weld.work.sim.checkpoint();
    let sim = Simulation::<D2>::restore(&sim_bytes).unwrap();
    assert_eq!(sim.checkpoint(), sim_bytes);
}

#[test]
fn checkpoint_dir_keeps_the_newest_complete_file() {
    let dir = std::env::temp_dir().join(format!("mca-ckpt-dir-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut cd = CheckpointDir::new(
        &dir,
        2,
        Schedule {
            every_steps: Some(10),
            every_seconds: None,
        },
    )
    .unwrap();
    assert!(cd.due(20) && !cd.due(21) && !cd.due(0));
    let mut weld = weld_2d();
    let mut written = Vec::new();
    for _ in 0..3 {
        for _ in 0..10 {
            weld.step().unwrap();
        }
        let step = weld.work.sim.steps();
        cd.write(step, &weld.checkpoint()).unwrap();
        written.push(step);
    }
    // Only the last two are kept.
    let files = cd.files().unwrap();
    assert_eq!(
        files.iter().map(|f| f.0).collect::<Vec<_>>(),
        written[1..].to_vec()
    );
    // A half-written temporary file is never considered; a damaged newest file is skipped.
    std::fs::write(dir.join("ckpt-000000000999.mca.tmp"), b"MCACKPT\0partial").unwrap();
    let newest = &files[1].1;
    let mut b = std::fs::read(newest).unwrap();
    b.truncate(b.len() - 100);
    std::fs::write(newest, b).unwrap();
    let latest = CheckpointDir::latest(&dir, &Weld::<D2>::checkpoint_kind())
        .unwrap()
        .unwrap();
    assert_eq!(latest.step, written[1]);
    assert_eq!(latest.skipped.len(), 1);
    let back = Weld::<D2>::restore(&latest.bytes, "latest").unwrap();
    assert_eq!(back.work.sim.steps(), written[1]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The tension experiment of `duralumin_tension` checkpointed between increments and continued
/// gives bitwise the uninterrupted experiment (samples and state).
#[test]
fn d2_tension_run_restart_is_bitwise() {
    use mca::core::checkpoint::{Reader, Writer};
    use mca_fixtures::experiments::{TensionRun, TensionSetup};
    let setup = TensionSetup {
        width: 9e-3,
        max_strain: 0.2,
        increments: 300,
        ..TensionSetup::default()
    };
    let mat = Material::duralumin_d16_plastic().with_fracture(Fracture::d16());
    let mut a = TensionRun::<D2>::new(mat, &setup).unwrap();
    for _ in 0..120 {
        a.increment().unwrap();
    }
    let mut w = Writer::new();
    a.encode(&mut w);
    let bytes = w.finish(&TensionRun::<D2>::checkpoint_kind());
    let mut r = Reader::open(&bytes, &TensionRun::<D2>::checkpoint_kind(), "<mem>").unwrap();
    let mut b = TensionRun::<D2>::decode(&mut r).unwrap();
    r.finish().unwrap();
    let broken_k = a.sim.broken_count();
    while !a.finished() {
        a.increment().unwrap();
    }
    while !b.finished() {
        b.increment().unwrap();
    }
    println!(
        "tension run: {} increments, broken {}",
        a.increments_done(),
        a.sim.broken_count()
    );
    assert!(
        a.sim.broken_count() > broken_k,
        "the bar broke after the restart point"
    );
    assert_eq!(a.samples, b.samples);
    assert_eq!(a.sim.fingerprint(), b.sim.fingerprint());
}
