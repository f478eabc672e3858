//! Steps a committed dense packing for profiling (perf, callgrind):
//! `cargo run --release -p polypack-host --example profile_step -- results/quick/alpha-1 3 20 1`
//! (packing directory, tiling factor per side, steps, threads, and optionally `fire`: FIRE
//! iterations of the relaxation's model at its default settings instead of dynamic steps,
//! and optionally the force kernel, `entries`, `blocks` or `lanes`: see `ForceKernel`).
//! Prints the particle-steps per second and the final state hash, so an optimisation can be
//! checked for bit-identity.

use polypack_host::setup::packing::tile;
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
    let (dir, k, steps, threads, fire) = match args {
        [d, k, s, t] => (d, k, s, t, false),
        [d, k, s, t, f] if f == "fire" => (d, k, s, t, true),
        _ => return Err(usage.into()),
    };
    let kernel = kernel.map(|k| match k {
        "entries" => polypack_core::ForceKernel::Entries,
        "blocks" => polypack_core::ForceKernel::Blocks,
        _ => polypack_core::ForceKernel::Lanes,
    });
    let parse = |s: &str| s.parse::<usize>().map_err(|e| format!("{s}: {e}"));
    let (k, steps, threads) = (parse(k)?, parse(steps)? as u64, parse(threads)?);
    let (_, p) = load_packing(std::path::Path::new(dir)).map_err(|e| e.to_string())?;
    let mut t = tile(&p, k).map_err(|e| e.to_string())?;
    t.sim.set_threads(threads);
    let set_kernel = |sim: &mut polypack_host::engine::simulation::Simulation| {
        if let Some(k) = kernel {
            let got = sim.model.set_force_kernel(k);
            eprintln!("force kernel {got:?}");
        }
    };
    let start = if fire {
        let fm = t
            .start_relaxation(1e-4, 10.0, &[], polypack_core::WallPower::Own)
            .map_err(|e| e.to_string())?;
        set_kernel(&mut t.sim);
        let mut state = polypack_core::Fire::default();
        let mut relax = |n| t.sim.relax(&fm, &mut state, n, false).map(|_| ());
        relax(1).map_err(|e| e.to_string())?;
        let start = Instant::now();
        relax(steps).map_err(|e| e.to_string())?;
        start
    } else {
        set_kernel(&mut t.sim);
        t.sim.run(1).map_err(|e| e.to_string())?;
        let start = Instant::now();
        t.sim.run(steps).map_err(|e| e.to_string())?;
        start
    };
    let rate = (t.sim.len() as u64 * steps) as f64 / start.elapsed().as_secs_f64();
    let census = t.sim.census().map_err(|e| e.to_string())?;
    let n = t.sim.len() as f64;
    println!(
        "{} spheres ({:.2} list entries, {:.2} pair contacts, {:.3} wall contacts per sphere, {:.0} bytes per sphere), {steps} steps: {rate:.3e} particle-steps/s, hash {:016x}",
        t.sim.len(),
        t.sim.neighbor_entries() as f64 / n,
        census.totals.pairs as f64 / n,
        (census.totals.bottom + census.totals.top) as f64 / n,
        t.sim.bytes_per_particle(),
        polypack_core::hash::state_hash(&t.sim.positions, &t.sim.velocities, &t.sim.wall)
    );
    Ok(())
}
