use polypack_host::packing::{setup, Numerics};
use polypack_host::protocol::restore;
use polypack_host::scene::Physics;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let alpha: f64 = a[1].parse().unwrap();
    let n: usize = a[2].parse().unwrap();
    let mut p = setup(&Physics::default(), alpha, n, 1, &Numerics::default()).unwrap();
    restore(&mut p, &std::fs::read(&a[3]).unwrap()).unwrap();
    let c = p.sim.census().unwrap();
    let sv = p.stress_volume();
    let mut by_c = vec![(0usize, 0.0f64); 20];
    for i in 0..n {
        let m = p.masses[p.sim.class_of(i)];
        let ke = 0.5
            * m
            * p.sim.velocities[i]
                .iter()
                .map(|v| v.to_num::<f64>().powi(2))
                .sum::<f64>();
        let k = (c.pair_counts[i] + c.wall_counts[i] as u16) as usize;
        by_c[k.min(19)].0 += 1;
        by_c[k.min(19)].1 += ke;
    }
    println!(
        "steps {} wall z {} vz {} KE wall {:e}",
        p.sim.steps,
        p.sim.wall.z,
        p.sim.wall.vz,
        0.5 * p.wall_mass * p.sim.wall.vz.to_num::<f64>().powi(2) / sv
    );
    for (k, (cnt, ke)) in by_c.iter().enumerate() {
        if *cnt > 0 {
            println!("c={k}: {cnt} particles, KE/sigmaV {:.3e}", ke / sv);
        }
    }
    let mut sim = p.sim.clone();
    let before = c.pair_counts.clone();
    sim.run(1000).unwrap();
    let after = sim.census().unwrap();
    let ch: usize = before
        .iter()
        .zip(&after.pair_counts)
        .filter(|(a, b)| a != b)
        .count();
    let small: usize = c
        .contacts
        .iter()
        .filter(|k| k.overlap.to_num::<f64>() < 1e-6)
        .count();
    println!("particles whose pair count changed in 1000 steps: {ch}; contacts with overlap < 1e-6 d_min: {small} of {}", c.contacts.len());
}
