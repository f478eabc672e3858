//! The force kernels side by side in one process: `cargo run --release -p
//! polypack-host --example force_kernels -- results/quick/alpha-1 3 40 20 [fire] [threads=T]`
//! (packing directory, tiling factor per side, rounds, steps per round, and optionally
//! `fire`: FIRE iterations of the relaxation's model instead of dynamic steps; `threads=T`:
//! each copy stepped on T threads, default 1).
//!
//! Two copies of the tiled packing step in alternation, one per kernel ([`ForceKernel`]):
//! `entries` against `lanes` (or `blocks` where the CPU has no IFMA lanes). Both copies take
//! the same steps with the same bits, so each round is the same work for both, and the
//! machine's slow stretches fall on both alike. Prints the median particle-steps per second
//! of each, their ratio, and checks that the two states end bit-identical.

mod common;

use common::{number, Options, Stepped};
use polypack_core::ForceKernel;
use polypack_host::sweep::load_packing;
use std::time::Instant;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: force_kernels DIR TILE ROUNDS STEPS [fire] [threads=T]";
    let [dir, k, rounds, steps, options @ ..] = args.as_slice() else {
        return Err(usage.into());
    };
    let (k, rounds, steps) = (number(k)?, number(rounds)?, number(steps)? as u64);
    let options = Options::parse(options, usage)?;
    let (_, p) = load_packing(std::path::Path::new(dir)).map_err(|e| e.to_string())?;
    let mut copies = Vec::new();
    let mut kernels = Vec::new();
    for want in [ForceKernel::Entries, ForceKernel::Lanes] {
        let mut t = Stepped::new(&p, k, &options)?;
        kernels.push(t.packing.sim.model.set_force_kernel(want));
        copies.push(t);
    }
    let mut rates = vec![Vec::new(); copies.len()];
    for _ in 0..rounds {
        for (c, t) in copies.iter_mut().enumerate() {
            let start = Instant::now();
            t.step(steps)?;
            rates[c].push((t.len() * steps) as f64 / start.elapsed().as_secs_f64());
        }
    }
    let hash = |c: usize| {
        let s = &copies[c].packing.sim;
        polypack_core::hash::state_hash(&s.positions, &s.velocities, &s.wall)
    };
    if hash(0) != hash(1) {
        return Err(format!(
            "states differ: {:016x} against {:016x}",
            hash(0),
            hash(1)
        ));
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let m: Vec<f64> = rates.iter_mut().map(median).collect();
    println!(
        "{} spheres, {rounds} rounds of {steps} {}: {:?} {:.3e}, {:?} {:.3e} particle-steps/s (medians): {:.2}x; same state {:016x}",
        copies[0].len(),
        if options.fire { "FIRE iterations" } else { "steps" },
        kernels[0],
        m[0],
        kernels[1],
        m[1],
        m[1] / m[0],
        hash(0)
    );
    Ok(())
}
