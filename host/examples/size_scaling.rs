//! The cost per particle-step of a small and a large system side by side in one process:
//! `cargo run --release -p polypack-host --example size_scaling -- results/main-job/alpha-1 3
//! 18 7 [fire] [threads=T]` (packing directory, the two tiling factors per side, rounds,
//! and optionally `fire`: FIRE iterations of the relaxation's model instead of dynamic
//! steps; `threads=T`: both stepped on T threads, default 1).
//!
//! Both tilings of the packing step in alternation, each round the same number of
//! particle-steps for each (the large system one call, the small one as many calls of as
//! many steps as make the same work), so that the machine's slow stretches fall on both
//! alike.
//! The tiles are copies of one periodic packing, so both systems start from the same state
//! tile by tile; the small one then makes as many times more steps as it has fewer
//! particles. Prints each round's rates and the median ratio of the large system's cost per
//! particle-step to the small one's.

mod common;

use common::{number, Options, Stepped};
use polypack_host::sweep::load_packing;
use std::time::Instant;

/// Steps per call, for both systems: the small one makes as many calls per round as give
/// the same particle-steps, so that each call's own cost (the storage-order permutation in
/// and out) weighs the same on both.
const STEPS: u64 = 40;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: size_scaling DIR SMALL LARGE ROUNDS [fire] [threads=T]";
    let [dir, small, large, rounds, options @ ..] = args.as_slice() else {
        return Err(usage.into());
    };
    let (small, large, rounds) = (number(small)?, number(large)?, number(rounds)?);
    let options = Options::parse(options, usage)?;
    let (_, p) = load_packing(std::path::Path::new(dir)).map_err(|e| e.to_string())?;
    let mut systems = [
        Stepped::new(&p, small, &options)?,
        Stepped::new(&p, large, &options)?,
    ];
    let n = [systems[0].len(), systems[1].len()];
    let calls = [n[1].div_ceil(n[0]), 1];
    // One call first: the lists are built and the buffers sized before the timed rounds, and
    // a FIRE start from a packing at rest (its first 32 iterations take the scalar mixing
    // kick: `docs/performance.md`) is behind both systems.
    for s in &mut systems {
        s.step(STEPS)?;
    }
    let mut ratios = Vec::new();
    for r in 0..rounds {
        let mut rates = [0.0; 2];
        for (s, system) in systems.iter_mut().enumerate() {
            let start = Instant::now();
            for _ in 0..calls[s] {
                system.step(STEPS)?;
            }
            rates[s] = (n[s] * STEPS * calls[s]) as f64 / start.elapsed().as_secs_f64();
        }
        let ratio = rates[0] / rates[1];
        println!(
            "round {r}: {} spheres {:.3e}, {} spheres {:.3e} particle-steps/s, cost ratio {ratio:.3}",
            n[0], rates[0], n[1], rates[1]
        );
        ratios.push(ratio);
    }
    ratios.sort_by(f64::total_cmp);
    let median = ratios.get(ratios.len() / 2).copied().unwrap_or(f64::NAN);
    println!(
        "cost per particle-step, {} against {} spheres: median {median:.3} (min {:.3}, max {:.3})",
        n[1],
        n[0],
        ratios.first().copied().unwrap_or(f64::NAN),
        ratios.last().copied().unwrap_or(f64::NAN)
    );
    Ok(())
}
