//! The cost of a `Simulation::run` call beyond its steps, on 1 and 2 threads:
//! `cargo run --release -p polypack-host --example call_cost -- results/quick/alpha-1 3 30`
//! (packing directory, tiling factor per side, rounds). Each round times a 1-step call and a
//! 20-step call, alternating, from the evolving state; with medians `t1` and `t20`, a call's
//! own cost is `(20 t1 - t20) / 19` (a step is `(t20 - t1) / 19`).

use polypack_host::setup::packing::tile;
use polypack_host::sweep::load_packing;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dir, k, rounds] = args.as_slice() else {
        return Err("usage: call_cost DIR TILE ROUNDS".into());
    };
    let parse = |s: &str| s.parse::<usize>().map_err(|e| format!("{s}: {e}"));
    let (k, rounds) = (parse(k)?, parse(rounds)?.max(1));
    let (_, p) = load_packing(std::path::Path::new(dir)).map_err(|e| e.to_string())?;
    let base = tile(&p, k).map_err(|e| e.to_string())?.sim;
    for threads in [1, 2] {
        let mut sim = base.clone();
        sim.set_threads(threads);
        sim.run(2).map_err(|e| e.to_string())?;
        let (mut one, mut twenty) = (Vec::new(), Vec::new());
        for _ in 0..rounds {
            for (steps, times) in [(1, &mut one), (20, &mut twenty)] {
                let start = Instant::now();
                sim.run(steps).map_err(|e| e.to_string())?;
                times.push(start.elapsed().as_secs_f64() * 1e3);
            }
        }
        let (t1, t20) = (median(one), median(twenty));
        println!(
            "{threads} thread(s), {} spheres: 1-step call {t1:.3} ms, 20-step call {t20:.2} ms; step {:.3} ms, call's own cost {:.3} ms",
            sim.len(),
            (t20 - t1) / 19.0,
            (20.0 * t1 - t20) / 19.0
        );
    }
    Ok(())
}
