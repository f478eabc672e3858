//! Probe: where a FIRE relaxation's creep happens. From a packing's checkpoint, prints Φ in
//! six slabs between the walls (one `d_max` from each wall left out), then relaxes in blocks
//! of iterations and prints them again: `creep_probe DIR BLOCK BLOCKS THREADS`.

use polypack_core::{Fire, WallPower};
use polypack_host::analysis::profiles::phi_profile;
use polypack_host::sweep::load_packing;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dir, block, blocks, threads] = args.as_slice() else {
        return Err("usage: creep_probe DIR BLOCK BLOCKS THREADS".into());
    };
    let num = |s: &String| s.parse::<u64>().map_err(|e| format!("{s}: {e}"));
    let (block, blocks, threads) = (num(block)?, num(blocks)?, num(threads)? as usize);
    let (_, mut p) = load_packing(std::path::Path::new(dir)).map_err(|e| e.to_string())?;
    p.sim.set_threads(threads);
    let fm = p
        .start_relaxation(1e-4, 10.0, &[], WallPower::Own)
        .map_err(|e| e.to_string())?;
    let mut fire = Fire::default();
    let d_max = (0..p.reduced.diameters.len())
        .map(|c| p.diameter(c))
        .fold(0.0, f64::max);
    let report = |p: &polypack_host::setup::packing::Packing, done: u64| {
        let h = p.sim.wall.z.to_num::<f64>();
        let z: Vec<f64> = p.positions_f64(1.0).iter().map(|x| x[2]).collect();
        let d: Vec<f64> = (0..z.len())
            .map(|i| p.diameter(p.sim.class_of(i)))
            .collect();
        let area = p.box_len[0] * p.box_len[1];
        let bin = (h - 2.0 * d_max) / 6.0;
        let shifted: Vec<f64> = z.iter().map(|z| z - d_max).collect();
        let slabs = phi_profile(&shifted, &d, area, h - 2.0 * d_max, bin);
        let s: Vec<String> = slabs.iter().map(|s| format!("{:.4}", s.phi)).collect();
        println!("{done} phi {:.5} h {h:.4} slabs {}", p.phi(), s.join(" "));
    };
    report(&p, 0);
    let mut done = 0;
    for _ in 0..blocks {
        let o = p
            .sim
            .relax(&fm, &mut fire, block, false)
            .map_err(|e| e.to_string())?;
        done += o.iterations;
        report(&p, done);
    }
    Ok(())
}
