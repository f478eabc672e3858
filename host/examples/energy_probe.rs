//! Where the energy of a finished packing goes when it steps on with the settle drag off:
//! `cargo run --release -p polypack-host --example energy_probe -- DIR ROUNDS STEPS [MODE]`
//! (packing directory, rounds, steps per round; MODE `undamped` removes the contact dashpot,
//! `half-dt` halves the time step, `no-cap` lifts the top wall's speed cap). Per round, in
//! reduced units: particle and wall kinetic energy, the elastic energy of the contacts
//! (Σ ½ k_n δ², walls included), the load's potential σ A z_wall, and their sum. With the
//! dashpot removed, the sum is conserved by a correct conservative integrator up to an
//! O(dt²) wobble, so a drift names a non-conservative numerical source.

use polypack_host::protocol::compaction::ke_ratio;
use polypack_host::sweep::load_packing;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (dir, rounds, steps, mode) = match args.as_slice() {
        [d, r, s] => (d, r, s, ""),
        [d, r, s, m] => (d, r, s, m.as_str()),
        _ => return Err("usage: energy_probe DIR ROUNDS STEPS [undamped|half-dt|no-cap]".into()),
    };
    let rounds: u64 = rounds.parse().map_err(|e| format!("{rounds}: {e}"))?;
    let steps: u64 = steps.parse().map_err(|e| format!("{steps}: {e}"))?;
    let (_, mut p) = load_packing(std::path::Path::new(dir)).map_err(|e| e.to_string())?;
    match mode {
        "" => {}
        "undamped" => p.spec.damping = polypack_core::Ratio::ZERO,
        "half-dt" => p.spec.dt /= 2,
        "no-cap" => p.spec.wall_speed_cap = polypack_core::Speed::ZERO,
        other => return Err(format!("unknown mode {other}")),
    }
    p.sim.model = p.spec.model().map_err(|e| e.to_string())?;
    let load = p.spec.wall_load.to_num::<f64>();
    println!("step ke_particles ke_wall elastic load_potential total ke_ratio");
    for _ in 0..=rounds {
        let c = p.sim.census().map_err(|e| e.to_string())?;
        let elastic: f64 = c
            .contacts
            .iter()
            .map(|k| 0.5 * k.overlap.to_num::<f64>().powi(2))
            .sum();
        let (ke, kw) = p.sim.kinetic_energy(&p.masses, p.wall_mass);
        let potential = load * p.sim.wall.z.to_num::<f64>();
        println!(
            "{} {:.6e} {:.6e} {:.9e} {:.9e} {:.12e} {:.2e}",
            p.sim.steps,
            ke,
            kw,
            elastic,
            potential,
            ke + kw + elastic + potential,
            ke_ratio(&p)
        );
        p.sim.run(steps).map_err(|e| e.to_string())?;
    }
    Ok(())
}
