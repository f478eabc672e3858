//! The background drag against its analytic solutions: implicit Euler of `m v̇ = −γ m v` for
//! a free particle, and the terminal speed `load / (γ M)` of the top wall in an empty box.

use crate::support::Scene;

#[test]
fn a_free_particle_slows_by_exactly_one_plus_gamma_dt_per_step() {
    let (gamma, dt, v0) = (0.5, 0.01, 0.3);
    let scene = Scene {
        drag: gamma,
        dt,
        ..Scene::default()
    };
    let mut sim = scene.sim(vec![], &[[5.0, 5.0, 5.0]], &[[v0, -v0, 0.5 * v0]], 20.0);
    let steps = 200;
    sim.run(steps).expect("steps");
    let expected = v0 / (1.0 + gamma * dt).powi(steps as i32);
    let v = sim.velocities[0][0].to_num::<f64>();
    assert!(
        (v - expected).abs() < 1e-9 * v0,
        "v = {v}, implicit Euler gives {expected}"
    );
    let vy = sim.velocities[0][1].to_num::<f64>();
    assert!((vy + expected).abs() < 1e-9 * v0, "v_y = {vy}");
    // Without drag the particle keeps its speed exactly.
    let mut free = Scene {
        dt,
        ..Scene::default()
    }
    .sim(vec![], &[[5.0; 3]], &[[v0, 0.0, 0.0]], 20.0);
    let before = free.velocities[0];
    free.run(steps).expect("steps");
    assert_eq!(free.velocities[0], before);
}

#[test]
fn the_wall_falls_at_its_terminal_speed() {
    let (gamma, load, mass) = (0.2, 3.0, 2.0);
    let scene = Scene {
        drag: gamma,
        load,
        wall_mass: mass,
        dt: 0.01,
        ..Scene::default()
    };
    // One particle far below, so the wall meets nothing.
    let mut sim = scene.sim(vec![], &[[5.0, 5.0, 0.5]], &[[0.0; 3]], 1000.0);
    sim.run(8_000).expect("steps");
    let v = sim.wall.vz.to_num::<f64>();
    let terminal = -load / (gamma * mass);
    assert!(
        (v - terminal).abs() < 1e-6 * terminal.abs(),
        "wall speed {v}, terminal {terminal}"
    );
}
