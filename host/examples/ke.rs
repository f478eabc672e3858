use polypack_host::packing::{setup, Numerics};
use polypack_host::protocol::{compact, StopCriterion, Watch};
use polypack_host::scene::Physics;
fn main() {
    let num = Numerics {
        damping_ratio_cap: 1.0,
        ..Numerics::default()
    };
    let mut p = setup(&Physics::default(), 1.0, 400, 7, &num).unwrap();
    let stop = StopCriterion {
        max_steps: 150_000,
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
    let c = p.sim.census().unwrap();
    let mut ke: Vec<(f64, usize)> = p
        .sim
        .velocities
        .iter()
        .enumerate()
        .map(|(i, v)| {
            (
                v.iter().map(|x| x.to_num::<f64>().powi(2)).sum::<f64>() * 0.5,
                i,
            )
        })
        .collect();
    ke.sort_by(|a, b| b.0.total_cmp(&a.0));
    println!(
        "wall z {} vz {} sigmaV {}",
        p.sim.wall.z,
        p.sim.wall.vz,
        p.stress_volume()
    );
    for (e, i) in ke.iter().take(5) {
        println!(
            "p{i} ke {e:e} pos {:?} v {:?} pairs {} walls {}",
            p.sim.positions[*i], p.sim.velocities[*i], c.pair_counts[*i], c.wall_counts[*i]
        );
    }
}
