//! Gravity (`--gravity`, off in the paper's protocol): free fall and resting weight against
//! their closed forms.

use crate::support::Scene;

/// Free fall from rest, no contacts: the velocity after n steps is exactly n kicks of −g dt,
/// and leapfrog (kick, then drift) puts the sphere at z0 − g dt² n (n + 1) / 2.
#[test]
fn a_free_sphere_falls_as_the_leapfrog_closed_form() {
    let g = 1e-4;
    let dt = 0.02;
    let scene = Scene {
        gravity: g,
        dt,
        ..Scene::default()
    };
    let z0 = 5.0;
    let mut sim = scene.sim(vec![], &[[5.0, 5.0, z0]], &[[0.0; 3]], 9.0);
    let kick = scene.spec().gravity_kick.to_bits();
    let n = 2000u64;
    sim.run(n).expect("steps");
    let v = sim.velocities[0][2];
    assert_eq!(v.to_bits(), n as i64 * kick, "velocity after {n} kicks");
    let z = sim.positions[0][2].to_num::<f64>();
    let nf = n as f64;
    let expect = z0 - g * dt * dt * nf * (nf + 1.0) / 2.0;
    // Each drift rounds to the Length resolution (2^-40): n roundings at most.
    assert!(
        (z - expect).abs() < nf * 2f64.powi(-40) + 1e-12,
        "z {z} vs {expect}"
    );
    // Nothing moves sideways and the wall (no gravity on it) stays put.
    assert_eq!(sim.positions[0][0].to_num::<f64>(), 5.0);
    assert_eq!(sim.wall.z.to_num::<f64>(), 9.0);
}

/// Two spheres stacked on the bottom wall, damped to rest: the wall carries both weights and
/// the pair one, so the overlaps are 2 m g / k and m g / k.
#[test]
fn a_stack_at_rest_carries_its_weight_at_m_g_over_k() {
    let g = 1e-3;
    let scene = Scene {
        gravity: g,
        damping: 2.0,
        dt: 0.02,
        ..Scene::default()
    };
    let mut sim = scene.sim(
        vec![],
        &[[5.0, 5.0, 0.5], [5.0, 5.0, 1.5]],
        &[[0.0; 3]; 2],
        9.0,
    );
    sim.run(60_000).expect("steps");
    let z: Vec<f64> = sim.positions.iter().map(|p| p[2].to_num::<f64>()).collect();
    let m = 1.0; // Scene's mass, k = 1.
    let bottom = 0.5 - z[0];
    let pair = 1.0 - (z[1] - z[0]);
    for (name, got, want) in [("bottom wall", bottom, 2.0 * m * g), ("pair", pair, m * g)] {
        assert!(
            (got - want).abs() / want < 1e-4,
            "{name} overlap {got:e} vs {want:e}"
        );
    }
    assert!(sim
        .velocities
        .iter()
        .all(|v| v[2].to_num::<f64>().abs() < 1e-9));
}
