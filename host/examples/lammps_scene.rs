//! Writes a committed dense packing (tiled k × k) as a LAMMPS data file plus the matching
//! LAMMPS settings, for `benches/vs-lammps.sh`:
//! `cargo run --release -p polypack-host --example lammps_scene -- results/quick/alpha-1 3 out.data`
//! Prints `key value` lines: atoms, dt (s), kn (N/m), gamma_n (1/s, the default damping of two
//! smallest spheres: critical, as the default cap gives), skin (m), top wall z (m).

use polypack_host::packing::{setup, tile, Numerics};
use polypack_host::protocol::restore;
use polypack_host::scene::Physics;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dir, k, out] = args.as_slice() else {
        return Err("usage: lammps_scene DIR TILE OUT.data".into());
    };
    let k: usize = k.parse().map_err(|e| format!("{k}: {e}"))?;
    let config =
        std::fs::read_to_string(format!("{dir}/config.toml")).map_err(|e| e.to_string())?;
    let field = |key: &str| {
        config
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{key} = ")))
            .map(|v| v.trim().to_string())
            .ok_or(format!("{key} missing in {dir}/config.toml"))
    };
    let alpha: f64 = field("alpha")?.parse().map_err(|e| format!("alpha: {e}"))?;
    let n: usize = field("particles")?
        .parse()
        .map_err(|e| format!("particles: {e}"))?;
    let seed: u64 = field("seed")?.parse().map_err(|e| format!("seed: {e}"))?;
    let physics = Physics::default();
    let num = Numerics::default();
    let mut p = setup(&physics, alpha, n, seed, &num).map_err(|e| e.to_string())?;
    let bytes = std::fs::read(format!("{dir}/checkpoint.bin")).map_err(|e| e.to_string())?;
    restore(&mut p, &bytes)?;
    let t = tile(&p, k).map_err(|e| e.to_string())?;
    std::fs::write(out, polypack_host::lammps::data_file(&t)).map_err(|e| e.to_string())?;
    let r = &t.reduced;
    // Critical damping of two smallest spheres: c = 2 sqrt(k m/2), gamma_n = c / (m/2).
    let m_eff = r.m_min / 2.0;
    println!("atoms {}", t.sim.len());
    println!("dt {:.17e}", t.dt * r.time);
    println!("kn {:.17e}", physics.stiffness);
    println!("gamma_n {:.17e}", 2.0 * (physics.stiffness / m_eff).sqrt());
    println!("skin {:.17e}", num.skin * r.d_min);
    println!("top {:.17e}", t.sim.wall.z.to_num::<f64>() * r.d_min);
    Ok(())
}
