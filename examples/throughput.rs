//! Throughput of the MCA step: a bonded block of N automata stepped for a while, printing
//! automaton-steps per second, bytes per automaton and the share of each stage. `--law elastic`
//! (default) is the elastic many-body law; `--law plastic` the full D16 law of a welding run:
//! Wilkins radial return on the bilinear curve, Drucker–Prager bond breaking (σ_t = 800 MPa,
//! σ_c = 700 MPa) and unbonded contacts with friction (the step does all of it every step,
//! whether or not anything yields or breaks).
//!
//! ```text
//! cargo run --release --example throughput                      # default: N = 1e5, 2D and 3D (~1 min)
//! cargo run --release --example throughput -- --dim 3 --n 10000,100000,1000000 --threads 1
//! cargo run --release --example throughput -- --resume out/throughput   # after a kill
//! ```
//!
//! Each size is a case: its measured line is kept in `<out>/checkpoints` (and the lines in
//! `<out>/throughput.txt`) as it finishes; `--resume <out>` reprints the finished sizes and
//! measures only the rest (a size killed in the middle is measured again from its start: a
//! throughput is the timing of one uninterrupted stretch).
mod common;

use mca::prelude::*;
use mca::Permutation;
use std::time::Instant;

struct Args {
    dims: Vec<usize>,
    ns: Vec<usize>,
    threads: usize,
    seconds: f64,
    out: String,
    resume: bool,
    plastic: bool,
    order: Order,
    /// Run exactly this many steps (after the warm-up) instead of `seconds`, and print the
    /// state fingerprint: the check that a change of the code left the state bitwise the same.
    steps: Option<u64>,
    /// Override the plan's loops (`--exec fused|passes|pool`) or the pair law's execution
    /// (`--kernel lanes|scalar`): every plan gives the same state, so these compare speeds.
    exec: Option<mca::core::Exec>,
    kernel: Option<mca::core::Kernel>,
}

/// The numbering of the automata the block is stepped in.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Order {
    /// As the packing builds it (row by row, plane by plane).
    Lattice,
    /// Along a Morton curve ([`Simulation::reorder`]).
    Morton,
    /// A random permutation (a scene assembled from scattered points, or long stirred).
    Shuffled,
}

fn parse() -> std::result::Result<Args, String> {
    let mut a = Args {
        dims: vec![2, 3],
        ns: vec![100_000],
        threads: 1,
        seconds: 8.0,
        out: "out/throughput".into(),
        resume: false,
        plastic: false,
        order: Order::Lattice,
        steps: None,
        exec: None,
        kernel: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let mut val = || it.next().ok_or(format!("{k} needs a value"));
        match k.as_str() {
            "--dim" => a.dims = vec![val()?.parse().map_err(|e| format!("--dim: {e}"))?],
            "--n" => {
                a.ns = val()?
                    .split(',')
                    .map(|s| s.trim().parse::<f64>().map(|x| x as usize))
                    .collect::<std::result::Result<_, _>>()
                    .map_err(|e| format!("--n: {e}"))?
            }
            "--threads" => a.threads = val()?.parse().map_err(|e| format!("--threads: {e}"))?,
            "--seconds" => a.seconds = val()?.parse().map_err(|e| format!("--seconds: {e}"))?,
            "--out" => a.out = val()?,
            "--steps" => {
                a.steps = Some(val()?.parse().map_err(|e| format!("--steps: {e}"))?);
            }
            "--law" => {
                a.plastic = match val()?.as_str() {
                    "elastic" => false,
                    "plastic" => true,
                    other => return Err(format!("--law must be elastic or plastic, got {other}")),
                }
            }
            "--order" => {
                a.order = match val()?.as_str() {
                    "lattice" => Order::Lattice,
                    "morton" => Order::Morton,
                    "shuffled" => Order::Shuffled,
                    other => {
                        return Err(format!(
                            "--order must be lattice, morton or shuffled, got {other}"
                        ))
                    }
                }
            }
            "--exec" => {
                a.exec = Some(match val()?.as_str() {
                    "fused" => mca::core::Exec::Fused,
                    "passes" => mca::core::Exec::Passes,
                    "pool" => mca::core::Exec::Pool,
                    other => {
                        return Err(format!("--exec must be fused, passes or pool, got {other}"))
                    }
                })
            }
            "--kernel" => {
                a.kernel = Some(match val()?.as_str() {
                    "lanes" => mca::core::Kernel::Lanes,
                    "scalar" => mca::core::Kernel::Scalar,
                    other => return Err(format!("--kernel must be lanes or scalar, got {other}")),
                })
            }
            "--resume" => {
                a.out = val()?;
                a.resume = true;
            }
            "-h" | "--help" => {
                println!(
                    "throughput [--dim 2|3] [--n N1,N2,...] [--threads T] [--seconds S per size] \
                     [--law elastic|plastic] [--order lattice|morton|shuffled] [--steps N (exactly N steps, \
                     and the state fingerprint)] [--exec fused|passes|pool] [--kernel lanes|scalar \
                     (override the step plan: the same state, another speed)] [--out DIR (default out/throughput)] [--resume DIR]"
                );
                std::process::exit(0);
            }
            _ => return Err(format!("unknown argument {k}")),
        }
    }
    if a.dims.iter().any(|&d| d != 2 && d != 3) {
        return Err("--dim must be 2 or 3".into());
    }
    Ok(a)
}

fn block<D: Dim>(n: usize, threads: usize, plastic: bool, order: Order) -> Result<Simulation<D>> {
    let d = 1e-4;
    let packing = Packing::close_packed::<D>();
    let per_site = packing.cell_volume(d, 1.0);
    let side = (n as f64 * per_site).powf(1.0 / D::N as f64);
    let mut b = SceneBuilder::<D>::new();
    let m = b.material(if plastic {
        Material::duralumin_d16_plastic().with_fracture(Fracture::d16())
    } else {
        Material::duralumin_d16()
    });
    b.body(
        "block",
        &Region::cuboid([0.0; 3], [side, side, side]),
        &Lattice::new(packing, d)?,
        m,
    )?;
    let par = if threads <= 1 {
        Parallelism::Sequential
    } else {
        Parallelism::Threads(threads)
    };
    let mut sim = Simulation::new(
        b.build()?,
        Settings {
            parallelism: par,
            ..Settings::default()
        },
    )?;
    // A smooth initial velocity field so that every pair carries load.
    for i in 0..sim.len() {
        let x = D::to3(&sim.positions()[i]);
        let v = D::vec([
            (x[1] / side * 6.0).sin(),
            (x[0] / side * 5.0).cos(),
            (x[0] / side * 4.0).sin(),
        ]);
        sim.set_velocity(i, v * 0.1)?;
    }
    match order {
        Order::Lattice => {}
        Order::Morton => {
            sim.reorder()?;
        }
        Order::Shuffled => {
            sim.permute(&Permutation::shuffled(sim.len(), 12345)?)?;
        }
    }
    Ok(sim)
}

/// Measure one size; returns its line of figures.
fn measure<D: Dim>(n: usize, args: &Args) -> Result<String> {
    let (threads, seconds, plastic, order, fixed) = (
        args.threads,
        args.seconds,
        args.plastic,
        args.order,
        args.steps,
    );
    let t_build = Instant::now();
    let mut sim = block::<D>(n, threads, plastic, order)?;
    if args.exec.is_some() || args.kernel.is_some() {
        let mut plan = sim.plan();
        plan.exec = args.exec.unwrap_or(plan.exec);
        plan.kernel = args.kernel.unwrap_or(plan.kernel);
        sim.set_plan(plan)?;
    }
    let build = t_build.elapsed().as_secs_f64();
    sim.run_steps(5)?;
    let t0 = sim.stage_times();
    let start = Instant::now();
    let mut steps = 0u64;
    match fixed {
        Some(n) => {
            sim.run_steps(n)?;
            steps = n;
        }
        None => {
            while start.elapsed().as_secs_f64() < seconds || steps < 10 {
                sim.run_steps(5)?;
                steps += 5;
            }
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let t1 = sim.stage_times();
    let share = |a: f64, b: f64| 100.0 * (a - b) / (t1.total() - t0.total());
    let fingerprint = match fixed {
        Some(_) => format!(" | state fingerprint {:016x}", sim.fingerprint()),
        None => String::new(),
    };
    Ok(format!(
        "{}D {} {:>8} automata ({order:?} order), {} thread(s): {:>6} steps in {:6.2} s = {:.3e} automaton-steps/s | {:4.0} B/automaton | \
         integrate {:4.1} %, neighbours {:4.1} %, geometry {:4.1} %, pairs {:4.1} %, gather {:4.1} % | build {:.2} s | plan: {}{fingerprint}",
        D::N, if plastic { "elastic-plastic" } else { "elastic" }, sim.len(), threads, steps, wall, sim.len() as f64 * steps as f64 / wall,
        sim.memory_bytes() as f64 / sim.len() as f64,
        share(t1.integrate, t0.integrate), share(t1.neighbours, t0.neighbours), share(t1.geometry, t0.geometry),
        share(t1.pairs, t0.pairs), share(t1.gather, t0.gather), build, sim.plan()
    ))
}

fn main() {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    println!(
        "machine: {} logical cores; bonded block, default settings (Δt = 0.5 Δt_crit)",
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    );
    if let Err(e) = sizes(&args) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// Every size, each a case of the finished-case ledger.
fn sizes(args: &Args) -> std::result::Result<(), String> {
    let out = common::output_dir(&args.out)?;
    let key = format!(
        "throughput threads {} seconds {} steps {:?} plastic {} order {:?} plan {:?} {:?} (build {})",
        args.threads,
        args.seconds,
        args.steps,
        args.plastic,
        args.order,
        args.exec,
        args.kernel,
        env!("CARGO_PKG_VERSION")
    );
    let mut done = common::Finished::open(&out, "throughput sizes", &key, args.resume)?;
    let mut lines = Vec::new();
    for &dim in &args.dims {
        for &n in &args.ns {
            let line = done.case(&format!("{dim}D N {n}"), || {
                let r = if dim == 2 {
                    measure::<D2>(n, args)
                } else {
                    measure::<D3>(n, args)
                };
                r.map_err(|e| e.to_string())
            })?;
            println!("{line}");
            lines.push(line);
        }
    }
    let txt = out.join("throughput.txt");
    std::fs::write(&txt, lines.join("\n") + "\n").map_err(|e| format!("{}: {e}", txt.display()))?;
    Ok(())
}
