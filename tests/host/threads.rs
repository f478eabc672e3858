//! Stepping on several threads, where the golden scenes do not reach: the error a failing step
//! reports, whatever thread meets it first, the steps after it, and many short calls with
//! the caller's edits between them.

use crate::support::{fire_model, paper_packing, Scene};
use polypack_core::{Body, Error};
use polypack_host::engine::step_error::StepError;

/// A 10 × 10 × 4 simple-cubic stack of unit spheres, just touching, jiggled a little so that
/// contacts differ, with heavy overlaps planted at `bad` (pairs of particle indices).
fn stack(bad: &[(usize, usize)]) -> Vec<[f64; 3]> {
    let mut pos = Vec::new();
    for k in 0..4 {
        for j in 0..10 {
            for i in 0..10 {
                let jiggle = ((i * 7 + j * 3 + k * 5) % 11) as f64 * 1e-4;
                pos.push([i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5 + jiggle]);
            }
        }
    }
    for &(a, b) in bad {
        // b sits 0.3 d from a: an overlap of 0.7 d, beyond what a contact may be.
        pos[b] = [pos[a][0] + 0.3, pos[a][1], pos[a][2]];
    }
    pos
}

fn first_error(pos: &[[f64; 3]], threads: usize) -> Result<(), StepError> {
    let scene = Scene {
        damping: 1.0,
        ..Scene::default()
    };
    let mut sim = scene.sim(vec![], pos, &vec![[0.0; 3]; pos.len()], 4.5);
    sim.set_threads(threads);
    sim.run(5).map(|_| ())
}

/// With heavy overlaps in several places, every thread count reports the one a single thread
/// meets first (the lowest particle index), not the one the fastest thread found.
#[test]
fn a_failing_step_reports_the_same_error_on_any_number_of_threads() {
    for bad in [
        vec![(390, 391), (10, 11)],
        vec![(350, 351), (200, 201), (5, 6)],
        vec![(398, 399)],
    ] {
        let pos = stack(&bad);
        let serial = first_error(&pos, 1);
        let lowest = bad.iter().map(|&(a, _)| a).min().expect("a bad pair");
        assert!(
            matches!(serial, Err(StepError::Core(Error::ExcessiveOverlap { i, .. })) if i == lowest),
            "{bad:?}: {serial:?}"
        );
        for threads in [2, 3, 4] {
            assert_eq!(
                first_error(&pos, threads),
                serial,
                "{bad:?}, {threads} threads"
            );
        }
    }
}

/// Particles pushed past the speed limit in the kick (gravity on particles already at the
/// limit), in blocks far apart: every thread count reports the lowest one, as one thread does,
/// and leaves the state as it was.
#[test]
fn a_step_failing_in_the_kick_reports_the_same_error_on_any_number_of_threads() {
    let scene = Scene {
        gravity: 1.0,
        ..Scene::default()
    };
    let pos = stack(&[]);
    let limit = scene.model().speed_limit().to_num::<f64>();
    for fast in [vec![390, 17], vec![250, 120, 399]] {
        let mut vel = vec![[0.0; 3]; pos.len()];
        for &i in &fast {
            // Half a gravity kick (g dt = 0.01) below the limit: the next kick crosses it.
            vel[i][2] = -(limit - 0.005);
        }
        let run = |threads: usize| {
            let mut sim = scene.sim(vec![], &pos, &vel, 4.5);
            sim.set_threads(threads);
            let before = sim.velocities.clone();
            let r = sim.run(3).map(|_| ());
            assert_eq!(
                sim.velocities, before,
                "{threads} threads: the state is left as it was"
            );
            // The caller slows the particles down and goes on: the failed step's sums,
            // which the threaded step keeps between calls, must not leak into the next.
            for &i in &fast {
                sim.velocities[i][2] = polypack_core::Speed::ZERO;
            }
            sim.run(3).expect("steps after the fix");
            (r, sim.positions, sim.velocities)
        };
        let (serial, after_x, after_v) = run(1);
        let lowest = *fast.iter().min().expect("a fast particle");
        assert!(
            matches!(serial, Err(StepError::Core(Error::BlowUp { body: Body::Particle(p), .. })) if p == lowest),
            "{fast:?}: {serial:?}"
        );
        for threads in [2, 3, 4] {
            let (r, x, v) = run(threads);
            assert_eq!(r, serial, "{fast:?}, {threads} threads");
            assert!(
                x == after_x && v == after_v,
                "{fast:?}, {threads} threads: the steps after the fix differ"
            );
        }
    }
}

/// The threaded step keeps its threads, its copy of the state and the cut of the force work
/// between `run` calls: calls of uneven lengths, with the state edited, the list rebuilt
/// and the particles re-sorted between and within them, give one thread's bits after every
/// call, on 2 and 3 threads and with the threads changed between calls (as a sweep's
/// packings take the threads of finished ones). The scene is compacted first (as the golden α = 3 scene), so
/// that forces cross the blocks of the work sharing.
#[test]
fn short_calls_with_edits_between_them_give_the_same_bits_on_any_number_of_threads() {
    use polypack_host::setup::packing::Numerics;
    use polypack_host::setup::physics::Physics;
    let physics = Physics {
        damping: 1500.0,
        ..Physics::default()
    };
    let num = Numerics {
        damping_ratio_cap: 1.0,
        wall_speed_cap: 0.0,
        ..Numerics::default()
    };
    let mut dense = paper_packing(&physics, 3.0, 300, 1, &num).expect("setup");
    dense.sim.run(40_000).expect("compaction");
    let contacts = dense.sim.census().expect("census").totals.pairs;
    assert!(contacts >= 150, "only {contacts} contacts");
    let calls = [1u64, 7, 2, 40, 1, 13, 300, 5, 900, 3, 250];
    let trace = |threads: &[usize]| {
        let mut sim = dense.sim.clone();
        let builds = sim.builds();
        let mut states = Vec::new();
        for (k, &n) in calls.iter().enumerate() {
            sim.set_threads(threads[k % threads.len()]);
            sim.run(n).expect("steps");
            states.push((sim.positions.clone(), sim.velocities.clone(), sim.wall));
            match k {
                // An edit the caller makes between calls: the next call must step it.
                2 => {
                    let v = &mut sim.velocities[17];
                    v[0] = -v[0];
                    sim.positions[3][2] += polypack_core::Length::from_num(0.01);
                    sim.invalidate();
                }
                4 => sim.rebuild_neighbors().expect("rebuild"),
                _ => {}
            }
        }
        (states, sim.builds() - builds)
    };
    let (serial, builds) = trace(&[1]);
    let steps: u64 = calls.iter().sum();
    assert!(
        builds >= 4 && steps > polypack_host::engine::storage_order::SORT_EVERY,
        "the calls must rebuild ({builds} builds) and re-sort ({steps} steps)"
    );
    for threads in [&[2][..], &[3], &[1, 2, 2, 3, 1]] {
        let (states, _) = trace(threads);
        for (k, (a, b)) in serial.iter().zip(&states).enumerate() {
            assert!(a == b, "threads {threads:?} differ after call {k}");
        }
    }
}

/// FIRE iterations failing in the kick, in blocks far apart: two pairs planted in a stack of
/// just touching spheres push apart, each sphere moving along its force just below the speed
/// limit, so FIRE's mixing keeps its speed and the kick takes it over. Every thread count
/// reports the lowest sphere, as one thread does, and leaves the state and the FIRE state as
/// they were; an overlap beyond a contact's fails in the force phase, the same way.
#[test]
fn a_failing_fire_iteration_reports_the_same_error_on_any_number_of_threads() {
    use polypack_core::{Fire, WallPower};
    let scene = Scene::default();
    let limit = scene.model().speed_limit().to_num::<f64>();
    for pairs in [vec![(390, 391), (10, 11)], vec![(250, 251), (120, 121)]] {
        // No jiggle: the planted pairs' forces are the only ones, so the mixing's
        // `|v| F_i / |F|` is each sphere's own speed.
        let mut pos: Vec<[f64; 3]> = (0..400)
            .map(|n| {
                [
                    (n % 10) as f64 + 0.5,
                    (n / 10 % 10) as f64 + 0.5,
                    (n / 100) as f64 + 0.5,
                ]
            })
            .collect();
        let mut vel = vec![[0.0; 3]; pos.len()];
        for &(a, b) in &pairs {
            // b 0.9 d from a: the pair pushes apart along x, and each moves along its force.
            pos[b] = [pos[a][0] + 0.9, pos[a][1], pos[a][2]];
            vel[a][0] = -(limit - 1e-4);
            vel[b][0] = limit - 1e-4;
        }
        let run = |threads: usize| {
            let mut sim = scene.sim(vec![], &pos, &vel, 4.5);
            sim.set_threads(threads);
            let fm = fire_model(&sim.model, 1e-6, WallPower::Own).expect("fire model");
            let mut fire = Fire::default();
            let before = (sim.positions.clone(), sim.velocities.clone(), sim.wall);
            let r = sim.relax(&fm, &mut fire, 3, true).map(|o| o.iterations);
            assert_eq!(
                (sim.positions.clone(), sim.velocities.clone(), sim.wall),
                before,
                "{threads} threads: the state is left as it was"
            );
            assert_eq!(fire, Fire::default(), "{threads} threads: FIRE as it was");
            r
        };
        let serial = run(1);
        let lowest = pairs.iter().map(|&(a, _)| a).min().expect("a pair");
        assert!(
            matches!(serial, Err(StepError::Core(Error::BlowUp { body: Body::Particle(p), .. })) if p == lowest),
            "{pairs:?}: {serial:?}"
        );
        for threads in [2, 3, 4] {
            assert_eq!(run(threads), serial, "{pairs:?}, {threads} threads");
        }
    }
    let pos = stack(&[(350, 351), (200, 201)]);
    let fire_error = |threads: usize| {
        let mut sim = scene.sim(vec![], &pos, &vec![[0.0; 3]; pos.len()], 4.5);
        sim.set_threads(threads);
        let fm = fire_model(&sim.model, 1e-6, WallPower::Own).expect("fire model");
        sim.relax(&fm, &mut Fire::default(), 3, true)
            .map(|o| o.iterations)
    };
    let serial = fire_error(1);
    assert!(
        matches!(
            serial,
            Err(StepError::Core(Error::ExcessiveOverlap { i: 200, .. }))
        ),
        "{serial:?}"
    );
    for threads in [2, 3, 4] {
        assert_eq!(fire_error(threads), serial, "{threads} threads");
    }
}
