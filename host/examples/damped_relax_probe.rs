//! Probe: the compaction's damped dynamics (dashpot on, no wall cap) at a time step `SCALE`
//! times the compaction's, from a packing's checkpoint, printing Φ and the residuals (over
//! FIRE's limits) every `STEPS` steps until every particle is within its limit:
//! `damped_relax_probe DIR SCALE ROUNDS STEPS THREADS`.

use polypack_core::{Ratio, WallPower};
use polypack_host::sweep::load_packing;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dir, scale, rounds, steps, threads] = args.as_slice() else {
        return Err("usage: damped_relax_probe DIR SCALE ROUNDS STEPS THREADS".into());
    };
    let scale: f64 = scale.parse().map_err(|e| format!("{scale}: {e}"))?;
    let num = |s: &String| s.parse::<u64>().map_err(|e| format!("{s}: {e}"));
    let (rounds, steps, threads) = (num(rounds)?, num(steps)?, num(threads)? as usize);
    let (_, mut p) = load_packing(std::path::Path::new(dir)).map_err(|e| e.to_string())?;
    p.sim.set_threads(threads);
    p.spec.dt = Ratio::from_num(p.spec.dt.to_num::<f64>() * scale);
    p.spec.wall_speed_cap = polypack_core::Speed::ZERO;
    p.sim.model = p.spec.model().map_err(|e| e.to_string())?;
    for k in 0..=rounds {
        if k > 0 {
            p.sim.run(steps).map_err(|e| e.to_string())?;
        }
        let mut relaxed = p.clone();
        let fm = relaxed
            .start_relaxation(1e-4, 10.0, &[], WallPower::Own)
            .map_err(|e| e.to_string())?;
        let r = relaxed.sim.residuals(&fm).map_err(|e| e.to_string())?;
        println!(
            "{} phi {:.5} particles {:.3e} wall {:.3e}",
            k * steps,
            p.phi(),
            r.particles,
            r.wall
        );
        if r.particles <= 1.0 {
            break;
        }
    }
    Ok(())
}
