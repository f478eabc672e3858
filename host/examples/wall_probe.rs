//! How the top wall's contact force compares with the load on a saved packing, as it steps on:
//! `cargo run --release -p polypack-host --example wall_probe -- results/paper-damped/alpha-2-seed-1 20`
//! (packing directory, rounds of 1000 steps, and optionally a background drag rate γ in 1/T,
//! reduced units, to see whether it damps the wall's motion). Per round: the elastic contact
//! force on the top wall over the applied load, the wall's speed, Φ, KE / (σ V), Z_mech and
//! the floating fraction.

use polypack_host::analysis::structure::{mean_stable_contacts, remove_rattlers, Link};
use polypack_host::protocol::compaction::ke_ratio;
use polypack_host::sweep::load_packing;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (dir, rounds, drag) = match args.as_slice() {
        [dir, rounds] => (dir, rounds, None),
        [dir, rounds, drag] => (dir, rounds, Some(drag)),
        _ => return Err("usage: wall_probe DIR ROUNDS [DRAG]".into()),
    };
    let rounds: u64 = rounds.parse().map_err(|e| format!("{rounds}: {e}"))?;
    let (_, mut p) = load_packing(std::path::Path::new(dir)).map_err(|e| e.to_string())?;
    if let Some(drag) = drag {
        let gamma: f64 = drag.parse().map_err(|e| format!("{drag}: {e}"))?;
        p.spec.drag = polypack_core::Ratio::from_num(gamma);
        p.sim.model = p.spec.model().map_err(|e| e.to_string())?;
    }
    eprintln!("dt = {} T", p.spec.dt);
    println!("step force/load wall_vz phi ke_ratio z_mech floating");
    for _ in 0..=rounds {
        let c = p.sim.census().map_err(|e| e.to_string())?;
        let n = p.sim.len();
        let links: Vec<Link> = c.contacts.iter().map(Link::from).collect();
        let (removed, kept) = remove_rattlers(n, &links);
        let z_mech = mean_stable_contacts(&removed, &kept);
        let floating = (0..n)
            .filter(|&i| c.pair_counts[i] + u16::from(c.wall_counts[i]) == 0)
            .count() as f64
            / n as f64;
        println!(
            "{} {:.5} {:.3e} {:.6} {:.2e} {:.4} {:.5}",
            p.sim.steps,
            p.wall_balance(&c.totals),
            p.sim.wall.vz.to_num::<f64>(),
            p.phi(),
            ke_ratio(&p),
            z_mech,
            floating
        );
        p.sim.run(1000).map_err(|e| e.to_string())?;
    }
    Ok(())
}
