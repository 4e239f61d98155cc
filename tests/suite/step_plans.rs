//! Every execution plan of the step gives bitwise the same state: one-thread fused sweeps and
//! separate passes, the thread pool, stresses on demand and every step, the pair law in lanes and
//! pair by pair (`Simulation::set_plan`) — in an elastic contact scene and in one with
//! plasticity, fracture and re-bonding.
use crate::common;
use mca::prelude::*;
use mca::{Exec, Kernel, StepPlan, Stresses};

/// The plans a simulation with `threads` accepts, among every combination.
fn plans(threads: bool) -> Vec<StepPlan> {
    let mut out = Vec::new();
    let execs: &[Exec] = if threads {
        &[Exec::Pool]
    } else {
        &[Exec::Fused, Exec::Passes]
    };
    for &exec in execs {
        for stresses in [Stresses::OnDemand, Stresses::Eager] {
            for kernel in [Kernel::Lanes, Kernel::Scalar] {
                out.push(StepPlan {
                    exec,
                    stresses,
                    kernel,
                });
            }
        }
    }
    out
}

/// Blocks pressed and sheared against each other (`weldable`: the D16 of the welding scenes,
/// which yields, breaks and re-bonds; otherwise elastic), run under `plan` (`None`: the
/// automatic one) on `par`: the state fingerprint and the number of bond events.
fn run<D: Dim>(weldable: bool, par: Parallelism, plan: Option<StepPlan>) -> Option<(u64, usize)> {
    let settings = Settings {
        parallelism: par,
        ..Settings::default()
    };
    let (mut sim, right) = if weldable {
        common::weldable_blocks::<D>(settings)
    } else {
        let n = if D::N == 2 { 10.0 } else { 5.0 };
        let (sim, _, right) = common::pressed_blocks::<D>(Material::duralumin_d16(), n, settings);
        (sim, right)
    };
    if let Some(p) = plan {
        // A plan the scene cannot run is refused (and the refusal checked below).
        sim.set_plan(p).ok()?;
        assert_eq!(sim.plan(), p, "the plan set is the plan run");
    }
    for v in [-3.0, 3.0] {
        sim.prescribe(right, common::moving::<D>([v, 0.5, 0.0]))
            .unwrap();
        sim.run_steps(if weldable { 900 } else { 300 }).unwrap();
    }
    // Stresses read at the end (on demand: homogenized now).
    let _ = sim.stresses();
    Some((sim.fingerprint(), sim.events().len()))
}

fn case<D: Dim>(weldable: bool) {
    let reference = run::<D>(weldable, Parallelism::Sequential, None).unwrap();
    if weldable {
        assert!(
            reference.1 > 0,
            "the weldable scene must break or weld bonds"
        );
    }
    let mut ran = 0;
    for threads in [false, true] {
        let par = if threads {
            Parallelism::Threads(2)
        } else {
            Parallelism::Sequential
        };
        for plan in plans(threads) {
            let allowed = (plan.stresses == Stresses::Eager || !weldable)
                && (plan.kernel == Kernel::Scalar || D::N == 3);
            match run::<D>(weldable, par, Some(plan)) {
                Some(state) => {
                    assert!(allowed, "plan {plan} should have been refused");
                    assert_eq!(state, reference, "plan {plan} changed the state");
                    ran += 1;
                }
                None => assert!(!allowed, "plan {plan} was refused"),
            }
        }
    }
    println!(
        "{} {}: {ran} execution plans, every one bitwise the automatic one (fingerprint {:016x}, \
         {} bond events)",
        common::name::<D>(),
        if weldable {
            "plastic blocks breaking and welding"
        } else {
            "elastic blocks in contact"
        },
        reference.0,
        reference.1
    );
}

#[test]
fn d2_elastic_every_plan_is_the_same_state() {
    case::<D2>(false);
}
#[test]
fn d3_elastic_every_plan_is_the_same_state() {
    case::<D3>(false);
}
#[test]
fn d2_fracture_and_welding_every_plan_is_the_same_state() {
    case::<D2>(true);
}
#[test]
fn d3_fracture_and_welding_every_plan_is_the_same_state() {
    case::<D3>(true);
}

/// A plan the simulation cannot run is refused with a message, never run silently.
#[test]
fn impossible_plans_are_refused() {
    let (mut sim, _) = common::weldable_blocks::<D2>(Settings::default());
    let pool = StepPlan {
        exec: Exec::Pool,
        ..sim.plan()
    };
    let e = sim.set_plan(pool).unwrap_err().to_string();
    assert!(e.contains("Parallelism::Threads"), "{e}");
    let lazy = StepPlan {
        stresses: Stresses::OnDemand,
        ..sim.plan()
    };
    let e = sim.set_plan(lazy).unwrap_err().to_string();
    assert!(e.contains("on demand"), "{e}");
    let lanes = StepPlan {
        kernel: Kernel::Lanes,
        ..sim.plan()
    };
    assert!(sim.set_plan(lanes).is_err(), "2D has no lane kernel");
}

/// The pool's step by parts (`simulation/blocks.rs`): in a scene of several chunks of pairs the
/// pairs are cut among the threads and some have an end in another thread's part; with yield,
/// breaking and re-bonding the state and the event list are bitwise the one-thread step's on 2
/// and 3 threads.
fn by_parts<D: Dim>(n: f64) {
    let run = |par: Parallelism| {
        let settings = Settings {
            parallelism: par,
            ..Settings::default()
        };
        let (mut sim, _, right) = common::pressed_blocks::<D>(common::weldable_d16(), n, settings);
        let pairs = sim.pairs().len();
        for v in [-3.0, 3.0] {
            sim.prescribe(right, common::moving::<D>([v, 0.5, 0.0]))
                .unwrap();
            sim.run_steps(900).unwrap();
        }
        (sim.fingerprint(), sim.events().to_vec(), pairs)
    };
    let (fp, events, pairs) = run(Parallelism::Sequential);
    assert!(pairs > 3 * 2048, "several chunks of pairs: {pairs}");
    assert!(!events.is_empty(), "the scene must break or weld bonds");
    for t in [2, 3] {
        let (f, e, _) = run(Parallelism::Threads(t));
        assert_eq!(f, fp, "{t} threads changed the state");
        assert_eq!(e, events, "{t} threads changed the events");
    }
    println!(
        "{}: {pairs} pairs, {} bond events, the pool by parts on 2 and 3 threads bitwise one \
         thread (fingerprint {fp:016x})",
        common::name::<D>(),
        events.len()
    );
}

#[test]
fn d2_the_pool_by_parts_is_the_one_thread_step() {
    by_parts::<D2>(44.0);
}

#[test]
fn d3_the_pool_by_parts_is_the_one_thread_step() {
    by_parts::<D3>(11.0);
}
