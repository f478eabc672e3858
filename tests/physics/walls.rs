//! Walls: a pressed sphere settles at overlap F/k_n; a compacted column carries the load.

use crate::support::{compacted_column, Scene};
use polypack_host::protocol::Phase;

/// One sphere between the walls, the top wall under load F: at rest both overlaps are F/k.
#[test]
fn sphere_pressed_by_the_top_wall_settles_at_f_over_k() {
    let load = 1e-3;
    // Critically damped sphere (c = 2 sqrt(k m)), light wall.
    let scene = Scene {
        damping: 2.0,
        dt: 0.02,
        load,
        wall_mass: 0.5,
        ..Scene::default()
    };
    let mut sim = scene.sim(vec![], &[[5.0, 5.0, 0.5]], &[[0.0; 3]], 1.0);
    sim.run(50_000).expect("steps");
    let z = sim.positions[0][2].to_num::<f64>();
    let top = sim.wall.z.to_num::<f64>();
    let bottom_overlap = 0.5 - z;
    let top_overlap = z + 0.5 - top;
    for (name, d) in [("bottom", bottom_overlap), ("top", top_overlap)] {
        assert!(
            (d - load).abs() / load < 1e-4,
            "{name} overlap {d:e} vs F/k = {load:e}"
        );
    }
}

/// A small packing compacted and settled by the protocol: the elastic forces of the
/// particles on the top wall, summed here in floating point from the positions (k_n = 1 in
/// reduced units), balance σ L_x L_y to 0.1 %, and the run's own wall balance is that sum.
#[test]
fn compacted_column_balances_the_applied_stress() {
    let (mut p, watch) = compacted_column(7);
    assert_eq!(watch.phase, Phase::Settle, "the default protocol settles");
    let top = p.sim.wall.z.to_num::<f64>();
    let force: f64 = p
        .sim
        .positions
        .iter()
        .enumerate()
        .map(|(i, x)| {
            // One class leaves the class array empty.
            let c = p.sim.classes.get(i).copied().unwrap_or(0);
            let r = p.reduced.diameters[usize::from(c)] / 2.0;
            (x[2].to_num::<f64>() + r - top).max(0.0)
        })
        .sum();
    let load = p.reduced.stress * p.box_len[0] * p.box_len[1];
    assert!(
        (force / load - 1.0).abs() < 1e-3,
        "wall force / load = {}",
        force / load
    );
    let census = p.sim.census().expect("census");
    let own = p.wall_balance(&census.totals);
    assert!(
        (own - force / load).abs() < 1e-9,
        "wall balance {own} against the sum {}",
        force / load
    );
}
