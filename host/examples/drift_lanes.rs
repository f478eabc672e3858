//! The drift with its IFMA lanes against the scalar loop, side by side in one process:
//! `drift_lanes DIR ROUNDS` tiles the packing 3 × 3 × 3, moves copies of it by their own
//! velocities 2000 times with each, alternating, and prints the nanoseconds per particle of
//! each round, the median ratio, and the state hash of each (the same bits, or it fails).

use polypack_core::{drift_particles, ForceKernel};
use polypack_host::setup::packing::tile;
use polypack_host::sweep::load_packing;
use std::time::Instant;

/// Drifts per timing.
const CALLS: u32 = 2000;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dir, rounds] = args.as_slice() else {
        return Err("usage: drift_lanes DIR ROUNDS".into());
    };
    let rounds: usize = match rounds.parse() {
        Ok(r) if r > 0 => r,
        _ => return Err(format!("ROUNDS = {rounds}: must be a whole number above 0")),
    };
    let (_, p) = load_packing(std::path::Path::new(dir)).map_err(|e| e.to_string())?;
    let t = tile(&p, 3).map_err(|e| e.to_string())?;
    let mut lanes = t.sim.model.clone();
    if lanes.set_force_kernel(ForceKernel::Lanes) != ForceKernel::Lanes {
        return Err("this CPU has no AVX-512 IFMA".into());
    }
    let mut scalar = t.sim.model.clone();
    scalar.set_force_kernel(ForceKernel::Entries);
    let n = t.sim.len();
    let new_v: Vec<[i64; 3]> = t
        .sim
        .velocities
        .iter()
        .map(|v| v.map(|s| s.to_bits()))
        .collect();
    let reference = t.sim.positions.clone();
    let mut ratios = Vec::new();
    for round in 0..rounds {
        let mut times = [0.0; 2];
        let mut hashes = [0u64; 2];
        for (k, model) in [&lanes, &scalar].into_iter().enumerate() {
            let (mut v, mut x) = (t.sim.velocities.clone(), t.sim.positions.clone());
            let start = Instant::now();
            for _ in 0..CALLS {
                drift_particles(model, &new_v, &mut v[..], &mut x[..], &reference);
            }
            times[k] = start.elapsed().as_secs_f64() * 1e9 / (f64::from(CALLS) * n as f64);
            hashes[k] = polypack_core::hash::state_hash(&x, &v, &t.sim.wall);
        }
        if hashes[0] != hashes[1] {
            return Err(format!("round {round}: the hashes differ: {hashes:x?}"));
        }
        println!(
            "round {round}: lanes {:.2} ns, scalar {:.2} ns per particle, hash {:016x}",
            times[0], times[1], hashes[0]
        );
        ratios.push(times[1] / times[0]);
    }
    ratios.sort_by(f64::total_cmp);
    println!(
        "{n} spheres: lanes {:.2}x the scalar loop (median of {rounds})",
        ratios[rounds / 2]
    );
    Ok(())
}
