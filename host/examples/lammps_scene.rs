//! Writes a committed dense packing (tiled k × k) as a LAMMPS data file plus the matching
//! LAMMPS settings, for `benches/vs-lammps.sh`:
//! `cargo run --release -p polypack-host --example lammps_scene -- results/quick/alpha-1 3 out.data`
//! Prints `key value` lines: atoms, dt (s), kn (N/m), gamma_n (1/s, the default damping of two
//! smallest spheres: critical, as the default cap gives), skin (m), top wall z (m).

use polypack_host::setup::packing::tile;
use polypack_host::sweep::load_packing;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dir, k, out] = args.as_slice() else {
        return Err("usage: lammps_scene DIR TILE OUT.data".into());
    };
    let k: usize = k.parse().map_err(|e| format!("{k}: {e}"))?;
    let (cfg, p) = load_packing(std::path::Path::new(dir)).map_err(|e| e.to_string())?;
    let t = tile(&p, k).map_err(|e| e.to_string())?;
    std::fs::write(out, polypack_host::io::lammps::data_file(&t)).map_err(|e| e.to_string())?;
    let r = &t.reduced;
    // Critical damping of two smallest spheres: c = 2 sqrt(k m/2), gamma_n = c / (m/2).
    let m_eff = r.m_min / 2.0;
    println!("atoms {}", t.sim.len());
    println!("dt {:.17e}", t.dt * r.time);
    println!("kn {:.17e}", cfg.physics.stiffness);
    println!(
        "gamma_n {:.17e}",
        2.0 * (cfg.physics.stiffness / m_eff).sqrt()
    );
    println!("skin {:.17e}", cfg.numerics.skin * r.d_min);
    println!("top {:.17e}", t.sim.wall.z.to_num::<f64>() * r.d_min);
    Ok(())
}
