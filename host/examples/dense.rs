use polypack_host::packing::{setup, Numerics};
use polypack_host::protocol::{checkpoint_bytes, compact, restore, StopCriterion, Watch};
use polypack_host::scene::Physics;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let alpha: f64 = a[1].parse().unwrap();
    let n: usize = a[2].parse().unwrap();
    let steps: u64 = a[3].parse().unwrap();
    let num = Numerics {
        damping_ratio_cap: 1.0,
        ..Numerics::default()
    };
    let mut p = setup(&Physics::default(), alpha, n, 1, &num).unwrap();
    let path = format!("/tmp/dense-{alpha}-{n}-{steps}.ckpt");
    if let Ok(b) = std::fs::read(&path) {
        restore(&mut p, &b).unwrap();
    } else {
        let stop = StopCriterion {
            max_steps: steps,
            ..StopCriterion::default()
        };
        let _ = compact(
            &mut p,
            &stop,
            &mut Watch::default(),
            0,
            &mut |_, _| Ok(()),
            &mut |_| {},
        );
        std::fs::write(&path, checkpoint_bytes(&p, &Watch::default())).unwrap();
    }
    let c = p.sim.census().unwrap();
    let b0 = p.sim.builds();
    if std::env::var("CHUNKS").is_ok() {
        for k in 0..20 {
            let t = std::time::Instant::now();
            p.sim.run(1000).unwrap();
            let (ke, _) = p.sim.kinetic_energy(&p.masses, p.wall_mass);
            println!(
                "chunk {k} {:.3e} p-steps/s builds {} ke {:e} wall v {}",
                2000.0 * 1000.0 / t.elapsed().as_secs_f64(),
                p.sim.builds(),
                ke,
                p.sim.wall.vz
            );
        }
    }
    let t = std::time::Instant::now();
    p.sim
        .run(
            std::env::var("STEPS")
                .ok()
                .and_then(|s| s.parse().ok())
                .unwrap_or(5000),
        )
        .unwrap();
    let el = t.elapsed().as_secs_f64();
    println!("phi {:.4} list/N {:.2} contacts/N {:.2} rebuilds in 5000: {} rate {:.3e} p-steps/s bytes/p {:.0} hash {:016x}",
        p.phi(), p.sim.neighbor_entries() as f64 / n as f64, c.contacts.len() as f64 / n as f64, p.sim.builds() - b0, n as f64 * 5000.0 / el, p.sim.bytes_per_particle(),
        polypack_core::hash::state_hash(&p.sim.positions, &p.sim.velocities, &p.sim.wall));
}
#[allow(dead_code)]
fn unused() {}
