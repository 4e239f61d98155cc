//! The memory bandwidth of this host, for the roofline of the step (docs/performance.md,
//! *Memory traffic per automaton-step*): STREAM's copy (`a = b`) and triad (`a = b + s c`) over
//! arrays much larger than the last-level cache, on 1 and 2 threads (scoped threads, one contiguous
//! range per thread), best of `--repeats` passes.
//!
//! `cargo run --release --example bandwidth -- [--mib 256] [--repeats 10]`
//!
//! Figures in GB/s (1e9 B/s) by STREAM's count (copy 16 B, triad 24 B per element); the stores
//! also read each destination line first (write-allocate), so the traffic on the memory bus is
//! 3/2 (copy) and 4/3 (triad) of that, printed beside it.

mod common;

use std::time::Instant;

fn main() {
    if let Err(e) = run() {
        eprintln!("bandwidth: {e}");
        std::process::exit(2);
    }
}

fn run() -> Result<(), String> {
    let (mut mib, mut repeats) = (256.0, 10u64);
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        match k.as_str() {
            "--mib" => mib = common::positive(&k, &mut it)?,
            "--repeats" => repeats = common::count(&k, &mut it)?,
            _ => {
                return Err(format!(
                    "unknown option {k}; options: --mib M (per array, MiB; default 256), --repeats R (default 10)"
                ))
            }
        }
    }
    let n = (mib * 1024.0 * 1024.0 / 8.0) as usize;
    let mut a = vec![0.0f64; n];
    let b: Vec<f64> = (0..n).map(|k| k as f64 * 1e-9).collect();
    let c: Vec<f64> = (0..n).map(|k| 1.0 + k as f64 * 1e-9).collect();
    println!(
        "machine: {} logical cores; 3 arrays of {mib} MiB (f64), best of {repeats}",
        std::thread::available_parallelism().map_or(0, |p| p.get())
    );
    for threads in [1usize, 2] {
        let chunk = n.div_ceil(threads);
        let mut best = [f64::INFINITY; 2];
        for _ in 0..repeats {
            let t = Instant::now();
            std::thread::scope(|sc| {
                for (a, b) in a.chunks_mut(chunk).zip(b.chunks(chunk)) {
                    sc.spawn(move || a.copy_from_slice(b));
                }
            });
            best[0] = best[0].min(t.elapsed().as_secs_f64());
            let t = Instant::now();
            std::thread::scope(|sc| {
                for ((a, b), c) in a
                    .chunks_mut(chunk)
                    .zip(b.chunks(chunk))
                    .zip(c.chunks(chunk))
                {
                    sc.spawn(move || {
                        for ((a, b), c) in a.iter_mut().zip(b).zip(c) {
                            *a = b + 3.0 * c;
                        }
                    });
                }
            });
            best[1] = best[1].min(t.elapsed().as_secs_f64());
        }
        let gb = |bytes: f64, s: f64| bytes * n as f64 / s * 1e-9;
        println!(
            "{threads} thread(s): copy {:.1} GB/s ({:.1} on the bus), triad {:.1} GB/s ({:.1} on the bus)",
            gb(16.0, best[0]),
            gb(24.0, best[0]),
            gb(24.0, best[1]),
            gb(32.0, best[1]),
        );
    }
    // (Read the result, so that no pass is optimized away.)
    if !a.iter().step_by(4096).sum::<f64>().is_finite() {
        return Err("the triad gave a non-finite sum".into());
    }
    Ok(())
}
