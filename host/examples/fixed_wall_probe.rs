//! Probe: FIRE from a packing's checkpoint with the top wall held (a wall mass 10⁶ times its
//! own) or free, printing the residuals every 1000 iterations until every particle is
//! within its limit: `fixed_wall_probe DIR MAX_ITERATIONS fixed|free THREADS [DT_MAX]`.

use polypack_core::{Fire, Ratio, WallPower};
use polypack_host::sweep::load_packing;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (dir, max, mode, threads, dt_max) = match args.as_slice() {
        [d, m, o, t] => (d, m, o, t, 10.0),
        [d, m, o, t, x] => (d, m, o, t, x.parse().map_err(|e| format!("{x}: {e}"))?),
        _ => {
            return Err(
                "usage: fixed_wall_probe DIR MAX_ITERATIONS fixed|free THREADS [DT_MAX]".into(),
            )
        }
    };
    let max: u64 = max.parse().map_err(|e| format!("{max}: {e}"))?;
    let threads: usize = threads.parse().map_err(|e| format!("{threads}: {e}"))?;
    let (_, mut p) = load_packing(std::path::Path::new(dir)).map_err(|e| e.to_string())?;
    p.sim.set_threads(threads);
    if mode == "fixed" {
        p.spec.wall_mass = p.spec.wall_mass.saturating_mul(Ratio::from_num(1_000_000));
    }
    let fm = p
        .start_relaxation(1e-4, dt_max, &[], WallPower::Own)
        .map_err(|e| e.to_string())?;
    let mut fire = Fire::default();
    let mut done = 0;
    while done < max {
        let o = p
            .sim
            .relax(&fm, &mut fire, 1000, false)
            .map_err(|e| e.to_string())?;
        done += o.iterations;
        let r = p.sim.residuals(&fm).map_err(|e| e.to_string())?;
        println!(
            "{done} phi {:.5} particles {:.3e} wall {:.3e} over {}",
            p.phi(),
            r.particles,
            r.wall,
            o.sums.over
        );
        if r.particles <= 1.0 {
            break;
        }
    }
    Ok(())
}
