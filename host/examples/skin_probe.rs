//! Probe: the FIRE relaxation's cost against the Verlet skin. From a packing's checkpoint,
//! for each skin in turn (in `d_min`, replacing the configuration's), relaxes `ITERATIONS`
//! iterations and prints the time, the list builds, the entries per particle and the state
//! hash (the skin never changes the bits: the list holds every contact either way):
//! `skin_probe DIR ITERATIONS THREADS SKIN...`.

use polypack_core::{Fire, Length, WallPower};
use polypack_host::sweep::load_packing;
use std::time::Instant;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dir, iterations, threads, skins @ ..] = args.as_slice() else {
        return Err("usage: skin_probe DIR ITERATIONS THREADS SKIN...".into());
    };
    let num = |s: &String| s.parse::<u64>().map_err(|e| format!("{s}: {e}"));
    let (iterations, threads) = (num(iterations)?, num(threads)? as usize);
    for skin in skins {
        let skin: f64 = skin.parse().map_err(|e| format!("{skin}: {e}"))?;
        let (_, mut p) = load_packing(std::path::Path::new(dir)).map_err(|e| e.to_string())?;
        p.sim.set_threads(threads);
        p.spec.skin = Length::from_num(skin);
        let fm = p
            .start_relaxation(1e-4, 10.0, &[], WallPower::Own)
            .map_err(|e| e.to_string())?;
        p.sim.invalidate();
        let mut fire = Fire::default();
        let builds = p.sim.builds();
        let start = Instant::now();
        let mut entries = 0.0;
        let mut done = 0;
        while done < iterations {
            let o = p
                .sim
                .relax(&fm, &mut fire, 1000.min(iterations - done), false)
                .map_err(|e| e.to_string())?;
            done += o.iterations;
            entries += p.sim.neighbor_entries() as f64 / p.sim.len() as f64;
        }
        let seconds = start.elapsed().as_secs_f64();
        println!(
            "skin {skin} iterations {done} seconds {seconds:.2} builds {} entries/particle {:.2} hash {:016x}",
            p.sim.builds() - builds,
            entries / done.div_ceil(1000) as f64,
            polypack_core::hash::state_hash(&p.sim.positions, &p.sim.velocities, &p.sim.wall)
        );
    }
    Ok(())
}
