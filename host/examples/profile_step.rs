//! Steps a committed dense packing for profiling (perf, callgrind):
//! `cargo run --release -p polypack-host --example profile_step -- results/quick/alpha-1 3 20 1`
//! (packing directory, tiling factor per side, steps, threads, and optionally `fire`: FIRE
//! iterations of the relaxation's model at its default settings instead of dynamic steps,
//! and optionally the force kernel, `entries`, `blocks` or `lanes`: see `ForceKernel`).
//! Prints the particle-steps per second and the final state hash, so an optimisation can be
//! checked for bit-identity.

mod common;

use common::{number, Options, Stepped};
use polypack_host::sweep::load_packing;
use std::time::Instant;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: profile_step DIR TILE STEPS THREADS [fire] [entries|blocks|lanes]";
    let (args, kernel) = match args.split_last() {
        Some((k, rest)) if ["entries", "blocks", "lanes"].contains(&k.as_str()) => {
            (rest, Some(k.as_str()))
        }
        _ => (args.as_slice(), None),
    };
    // THREADS is positional here, so `threads=T` is not an option.
    let (dir, k, steps, threads, rest) = match args {
        [d, k, s, t, rest @ ..] if !rest.iter().any(|a| a.starts_with("threads=")) => {
            (d, k, s, t, rest)
        }
        _ => return Err(usage.into()),
    };
    let kernel = kernel.map(|k| match k {
        "entries" => polypack_core::ForceKernel::Entries,
        "blocks" => polypack_core::ForceKernel::Blocks,
        _ => polypack_core::ForceKernel::Lanes,
    });
    let (k, steps) = (number(k)?, number(steps)? as u64);
    let options = Options {
        threads: number(threads)?,
        ..Options::parse(rest, usage)?
    };
    let (_, p) = load_packing(std::path::Path::new(dir)).map_err(|e| e.to_string())?;
    let mut s = Stepped::new(&p, k, &options)?;
    if let Some(k) = kernel {
        let got = s.packing.sim.model.set_force_kernel(k);
        eprintln!("force kernel {got:?}");
    }
    // The first call builds the list; the timed one steps on it.
    s.step(1)?;
    let start = Instant::now();
    s.step(steps)?;
    let rate = (s.len() * steps) as f64 / start.elapsed().as_secs_f64();
    let sim = &mut s.packing.sim;
    let census = sim.census().map_err(|e| e.to_string())?;
    let n = sim.len() as f64;
    println!(
        "{} spheres ({:.2} list entries, {:.2} pair contacts, {:.3} wall contacts per sphere, {:.0} bytes per sphere), {steps} steps: {rate:.3e} particle-steps/s, hash {:016x}",
        sim.len(),
        sim.neighbor_entries() as f64 / n,
        census.totals.pairs as f64 / n,
        (census.totals.bottom + census.totals.top) as f64 / n,
        sim.bytes_per_particle(),
        polypack_core::hash::state_hash(&sim.positions, &sim.velocities, &sim.wall)
    );
    Ok(())
}
