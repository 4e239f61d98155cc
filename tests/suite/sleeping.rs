//! Sleeping regions (`Settings::sleep`): a bar at rest falls asleep; a pulse driven into one
//! end wakes it as it travels, and the motion at a probe is that of the bar that never slept to
//! within an error first order in the threshold; the ledger is as closed as the awake bar's;
//! the same state for any thread count and after a checkpoint.
use crate::common;
use mca::core::sleep::Sleep;
use mca::prelude::*;
use mca_fixtures::experiments::{probe_error, pulse_through_bar, PulseRun};

const D_SIZE: f64 = 1e-3;
/// Bar length in automaton sizes.
const LENGTH: f64 = 80.0;
/// Speed of the driven end (m/s).
const V0: f64 = 1.0;

fn settings(sleep: Option<Sleep>, parallelism: Parallelism) -> Settings {
    Settings {
        sleep,
        parallelism,
        ..Settings::default()
    }
}

/// The bar of `pulse_through_bar`, at rest.
fn bar<D: Dim>(sleep: Option<Sleep>, parallelism: Parallelism) -> Simulation<D> {
    let d = D_SIZE;
    let mut b = common::block::<D>(
        Material::duralumin_d16(),
        common::packing::<D>(),
        d,
        [LENGTH, 4.0, 4.0],
    );
    if D::N == 2 {
        b.plane(PlaneMode::Strain, d).unwrap();
    }
    b.group("left", &Region::cuboid([-1.0; 3], [1.2 * d, 1.0, 1.0]));
    Simulation::new(b.build().unwrap(), settings(sleep, parallelism)).unwrap()
}

fn pulse<D: Dim>(sleep: Option<Sleep>, parallelism: Parallelism) -> PulseRun {
    pulse_through_bar::<D>(D_SIZE, LENGTH, V0, settings(sleep, parallelism)).unwrap()
}

fn pulse_case<D: Dim>() {
    let awake = pulse::<D>(None, Parallelism::Sequential);
    let mut errors = Vec::new();
    for vs in [1e-2, 1e-3, 1e-4] {
        let run = pulse::<D>(
            Some(Sleep::new(vs * V0, 20).unwrap()),
            Parallelism::Sequential,
        );
        let err = probe_error(&awake.probe, &run.probe);
        println!(
            "{} pulse, v_s = {vs:.0e} V0: asleep {:.3} before, {:.3} at a quarter, {:.3} on average; probe error {err:.2e} of its peak; ledger {:+.2e} (awake {:+.2e})",
            common::name::<D>(),
            run.asleep_start,
            run.asleep_quarter,
            run.asleep_mean,
            run.relative_imbalance,
            awake.relative_imbalance
        );
        // The whole bar at rest sleeps; ahead of the front (three quarters of it) it still does.
        assert_eq!(run.asleep_start, 1.0);
        assert!(run.asleep_quarter > 0.6, "{}", run.asleep_quarter);
        // The ledger stays as closed as the bar's that never slept (whose imbalance is the
        // scheme's, from the sudden start and stop of the driven end): what falling asleep
        // removes is booked, and a sleeper wakes with the half kick it missed.
        let gap = (run.relative_imbalance - awake.relative_imbalance).abs();
        assert!(gap < 1e-6, "{gap:e}");
        // A sleeper ahead of the front wakes once the front's load has given it v_s: the
        // probe lags by about that speed (measured 3.2 v_s in 2D and 3D).
        assert!(err < 5.0 * vs, "{err:e}");
        errors.push(err);
    }
    // The sleepers' sub-threshold motion is all that is dropped: the error is first order in
    // the threshold (measured 3.2e-2, 2.7e-3, 3.0e-4 in 2D).
    assert!(
        errors[1] < 0.2 * errors[0] && errors[2] < 0.2 * errors[1],
        "{errors:?}"
    );
}

#[test]
fn d2_pulse_through_a_sleeping_bar() {
    pulse_case::<D2>();
}

#[test]
fn d3_pulse_through_a_sleeping_bar() {
    pulse_case::<D3>();
}

#[test]
fn same_state_for_any_thread_count_and_after_a_checkpoint() {
    let sleep = Some(Sleep::new(1e-2, 20).unwrap());
    let one = pulse::<D2>(sleep, Parallelism::Sequential);
    let two = pulse::<D2>(sleep, Parallelism::Threads(2));
    assert_eq!(one.fingerprint, two.fingerprint);
    // Stop half-way through the pulse, restore, go on.
    let mut a = bar::<D2>(sleep, Parallelism::Sequential);
    let left = a.group_id("left").unwrap();
    a.run_steps(40).unwrap();
    a.prescribe(left, common::moving([V0, 0.0, 0.0])).unwrap();
    a.run_steps(30).unwrap();
    let mut b = Simulation::<D2>::restore(&a.checkpoint()).unwrap();
    a.run_steps(60).unwrap();
    b.run_steps(60).unwrap();
    assert!(a.asleep_count() > 0);
    assert_eq!(a.fingerprint(), b.fingerprint());
}

#[test]
fn held_automata_stay_awake_and_bad_settings_are_refused() {
    let sleep = Some(Sleep::new(1e-2, 5).unwrap());
    let mut sim = bar::<D2>(sleep, Parallelism::Sequential);
    let xmax = 0.5 * LENGTH * D_SIZE;
    sim.hold_awake(|x| D2::to3(x)[0] < xmax);
    sim.run_steps(10).unwrap();
    // The held automata stay awake, and so does the ring that borders them (regions sleep,
    // not lone automata: an automaton sleeps only when its partners are quiet too); beyond it
    // everything sleeps.
    let x = |i: usize| D2::to3(&sim.positions()[i])[0];
    assert!((0..sim.len()).all(|i| x(i) >= xmax || !sim.is_asleep(i)));
    assert!((0..sim.len()).all(|i| x(i) < xmax + 1.5 * D_SIZE || sim.is_asleep(i)));
    let beyond = (0..sim.len()).filter(|&i| x(i) >= xmax).count();
    assert!(sim.asleep_count() < beyond && sim.asleep_count() > beyond * 9 / 10);
    // Releasing the hold lets them sleep too (a quiet automaton whose partners were not quiet
    // looks again every 16 steps).
    sim.hold_awake(|_| false);
    sim.run_steps(40).unwrap();
    assert_eq!(sim.asleep_count(), sim.len());
    // Off: nothing sleeps.
    let mut off = bar::<D2>(None, Parallelism::Sequential);
    off.run_steps(10).unwrap();
    assert_eq!(off.asleep_count(), 0);
    // Bad thresholds, and sleep with finite strain, are refused.
    assert!(Sleep::new(-1.0, 5).is_err());
    let b = common::block::<D2>(
        Material::duralumin_d16(),
        Packing::Hexagonal,
        D_SIZE,
        [4.0, 4.0, 1.0],
    );
    let bad = Settings {
        sleep: Some(Sleep {
            speed: 0.0,
            quiet_steps: 5,
        }),
        ..Settings::default()
    };
    assert!(matches!(
        Simulation::new(b.build().unwrap(), bad),
        Err(McaError::OutOfRange { .. })
    ));
    let b = common::block::<D2>(
        Material::duralumin_d16(),
        Packing::Hexagonal,
        D_SIZE,
        [4.0, 4.0, 1.0],
    );
    let fs = Settings {
        sleep,
        finite_strain: true,
        ..Settings::default()
    };
    assert!(matches!(
        Simulation::new(b.build().unwrap(), fs),
        Err(McaError::Invalid(_))
    ));
}
