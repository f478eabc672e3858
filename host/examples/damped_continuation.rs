//! Probe: which of two end states is the better relaxed. Continues a finished packing with
//! the damped dynamics of its own configuration (the compaction's dashpot, drag and wall cap)
//! and, after each round, writes the packing's directory and prints its statistics and its
//! residual forces (the FIRE end's measure: the largest `|F_i| / (10⁻⁴ σzz d_i²)` and the
//! wall's `|F − load| / (10⁻⁴ load)`). A rest point of the damped dynamics does not move;
//! a state that is still creeping does.
//!
//! `damped_continuation DIR OUT ROUNDS STEPS_PER_ROUND THREADS [DRAG]` (round 0 is the state
//! as loaded, in `OUT/round-0`; `DRAG` replaces the configuration's background drag, e.g. by
//! the damped end's settle drag, `--settle-drag 0.2`).

use polypack_core::WallPower;
use polypack_host::analysis::outputs::finish;
use polypack_host::setup::packing::Packing;
use polypack_host::sweep::load_packing;
use std::path::Path;

/// The FIRE end's force tolerance, in σzz d_i² (the default `--fire-tol`).
const TOL: f64 = 1e-4;

/// The largest particle and wall residuals of `p`'s state, in units of their limits.
fn residuals(p: &Packing) -> Result<(f64, f64), String> {
    let mut relaxed = p.clone();
    let fm = relaxed
        .start_relaxation(TOL, 10.0, &[], WallPower::Own)
        .map_err(|e| e.to_string())?;
    let r = relaxed.sim.residuals(&fm).map_err(|e| e.to_string())?;
    Ok((r.particles, r.wall))
}

/// Writes round `k`'s directory and prints its line.
fn report(p: &mut Packing, out: &Path, k: u64) -> Result<(), String> {
    let (particles, wall) = residuals(p)?;
    let dir = out.join(format!("round-{k}"));
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let f = finish(p, &dir, 0.0).map_err(|e| format!("{}: {e}", dir.display()))?;
    let r = &f.row;
    println!(
        "{} {:.5} {:.5} {:.4} {:.4} {:.5} {:.5} {:.5} {:.5} {:.5} {:.3e} {:.3e} {:.5} {:016x}",
        p.sim.steps,
        r.phi,
        r.phi_bulk,
        r.z_mech,
        r.z_mech_bulk,
        r.rattler_fraction,
        r.floating_fraction,
        r.p_c[0],
        r.p_c[1],
        f.max_overlap_ratio,
        particles,
        wall,
        r.wall_force_ratio,
        f.hash
    );
    Ok(())
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (dir, out, rounds, steps, threads, drag) = match args.as_slice() {
        [d, o, r, s, t] => (d, o, r, s, t, None),
        [d, o, r, s, t, g] => (d, o, r, s, t, Some(g)),
        _ => {
            return Err(
                "usage: damped_continuation DIR OUT ROUNDS STEPS_PER_ROUND THREADS [DRAG]".into(),
            )
        }
    };
    let number = |s: &String| s.parse::<u64>().map_err(|e| format!("{s}: {e}"));
    let (rounds, steps, threads) = (number(rounds)?, number(steps)?, number(threads)?);
    let (_, mut p) = load_packing(Path::new(dir)).map_err(|e| e.to_string())?;
    p.sim.set_threads(threads as usize);
    if let Some(g) = drag {
        let g: f64 = g.parse().map_err(|e| format!("{g}: {e}"))?;
        p.set_drag(g).map_err(|e| e.to_string())?;
    }
    let out = Path::new(out);
    println!(
        "step phi phi_bulk z_mech z_mech_bulk rattlers floaters p_c3 p_c4 overlap_ratio \
         force_over_limit wall_over_limit wall_load hash"
    );
    report(&mut p, out, 0)?;
    for k in 1..=rounds {
        p.sim.run(steps).map_err(|e| e.to_string())?;
        report(&mut p, out, k)?;
    }
    Ok(())
}
