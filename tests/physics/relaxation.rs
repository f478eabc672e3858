//! FIRE relaxation at constant stress, against analytic rest points and an independent
//! floating-point force sum: a pressed sphere ends at overlap F/k_n on both walls, a relaxed
//! packing's every net force is within its limit when summed here from the positions, and a
//! relaxation resumed from its state in the middle gives the bits of one that ran through.

use crate::support::{fire_model, paper_packing, Scene};
use polypack_core::{Fire, WallPower};
use polypack_host::protocol::{pack, Hooks, Phase, RelaxSettings, StopCriterion, Watch};
use polypack_host::setup::packing::{Numerics, Packing};
use polypack_host::setup::physics::Physics;

/// One sphere on the bottom wall under the top wall's load F, from overlaps 0.1 and 0.05:
/// FIRE ends where both overlaps are F/k (within the limit it stops at), the wall force
/// balancing the load.
#[test]
fn a_pressed_sphere_relaxes_to_overlap_f_over_k() {
    let load = 1e-3;
    let scene = Scene {
        dt: 0.02,
        load,
        wall_mass: 0.5,
        ..Scene::default()
    };
    let mut sim = scene.sim(vec![], &[[5.0, 5.0, 0.4]], &[[0.0; 3]], 0.85);
    let tol = 1e-3;
    let fm = fire_model(&sim.model, tol * load, WallPower::Own).expect("fire model");
    let mut fire = Fire::default();
    let out = sim.relax(&fm, &mut fire, 100_000, true).expect("relaxes");
    assert!(out.relaxed, "not relaxed in {} iterations", out.iterations);
    let z = sim.positions[0][2].to_num::<f64>();
    let top = sim.wall.z.to_num::<f64>();
    for (name, d) in [("bottom", 0.5 - z), ("top", z + 0.5 - top)] {
        // The stop test allows a net force of tol · F on each body.
        assert!(
            (d - load).abs() <= 2.0 * tol * load,
            "{name} overlap {d:e} vs F/k = {load:e}"
        );
    }
    // FIRE took it there in far fewer iterations than the ~10^4 of a damped approach.
    assert!(out.iterations < 5_000, "{} iterations", out.iterations);
}

/// The top wall moving up against its net force (load 1, contact 0.05) while a sphere on the
/// bottom wall moves along its force: with its own power test only the wall stops (half a
/// step back, then its kick down), the sphere keeps its speed; in the shared sum the wall's
/// uphill power (−0.095) outweighs the sphere's (+0.02) and every body stops.
#[test]
fn the_wall_alone_stops_when_only_it_moves_uphill() {
    let scene = Scene {
        dt: 0.02,
        load: 1.0,
        wall_mass: 1.0,
        ..Scene::default()
    };
    let (v_sphere, v_wall) = (0.1, 0.1);
    // Sphere 0 between the walls (overlaps 0.1 below, 0.05 above); sphere 1 on the bottom
    // wall alone (overlap 0.2, clear of the top wall by 0.05).
    let pos = [[2.0, 2.0, 0.4], [6.0, 6.0, 0.3]];
    let vel = [[0.0; 3], [0.0, 0.0, v_sphere]];
    for (power, sphere_kept) in [(WallPower::Own, true), (WallPower::Shared, false)] {
        let mut sim = scene.sim(vec![], &pos, &vel, 0.85);
        sim.wall.vz = polypack_core::Speed::from_num(v_wall);
        let z0 = sim.wall.z.to_num::<f64>();
        let fm = fire_model(&sim.model, 1e-6, power).expect("fire model");
        let mut fire = Fire::default();
        sim.relax(&fm, &mut fire, 1, false).expect("one iteration");
        let vz = sim.velocities[1][2].to_num::<f64>();
        let wall_vz = sim.wall.vz.to_num::<f64>();
        let dz = sim.wall.z.to_num::<f64>() - z0;
        // Kept: (1 − α_start) of the speed plus the kick; stopped: the kick 0.02 · 0.2 alone.
        assert_eq!(
            vz > 0.5 * v_sphere,
            sphere_kept,
            "{power:?}: sphere vz {vz}"
        );
        // The wall stopped in both: its kick from rest is dt · (0.05 − 1) / 1 ≈ −0.019, and it
        // stepped back half a step (−0.001) before moving on at that speed.
        assert!(
            (wall_vz + 0.019).abs() < 2e-3,
            "{power:?}: wall vz {wall_vz}"
        );
        assert!(dz < -1e-3, "{power:?}: wall moved {dz}");
    }
}

/// A damped relaxation is refused: FIRE needs the undamped model.
#[test]
fn fire_refuses_a_damped_model() {
    let scene = Scene {
        damping: 1.0,
        ..Scene::default()
    };
    let model = scene.model();
    let e = fire_model(&model, 1e-6, WallPower::Own).expect_err("damped");
    assert!(e.to_string().contains("damping"), "{e}");
}

/// A 300-sphere α = 3 packing (seed 2) through the whole default protocol (compaction, FIRE,
/// restart test), or up to `max_steps`; with the step its relaxation began at.
fn relaxed(max_steps: Option<u64>) -> (Packing, Watch, Option<u64>) {
    relaxed_on(max_steps, 1)
}

/// [`relaxed`] with its steps and FIRE iterations on `threads` threads.
fn relaxed_on(max_steps: Option<u64>, threads: usize) -> (Packing, Watch, Option<u64>) {
    let mut p = fresh();
    p.sim.set_threads(threads);
    let stop = StopCriterion {
        max_steps: max_steps.unwrap_or(StopCriterion::default().max_steps),
        ..StopCriterion::default()
    };
    let mut watch = Watch::default();
    let mut began = None;
    let r = pack(
        &mut p,
        &stop,
        &RelaxSettings::default(),
        &mut watch,
        &mut Hooks {
            checkpoint_every: 0,
            checkpoint: &mut |_, _| Ok(()),
            progress: &mut |pr| {
                if pr.phase == Phase::Relax && began.is_none() {
                    began = Some(pr.step);
                }
            },
            interrupted: &|| false,
        },
    );
    if max_steps.is_none() {
        r.expect("packs");
    }
    (p, watch, began)
}

fn fresh() -> Packing {
    paper_packing(&Physics::default(), 3.0, 300, 2, &Numerics::default()).expect("setup")
}

/// The relaxed packing's net forces, summed here in f64 from the positions (k_n = 1: the
/// force of a contact is its overlap), are each within `fire_tol · σ · d_i²`, and the
/// particles' force on the top wall is the load within `fire_tol`.
#[test]
fn a_relaxed_packing_balances_every_force_by_an_independent_sum() {
    let (p, watch, _) = relaxed(None);
    assert_eq!(watch.phase, Phase::Relaxed);
    let tol = RelaxSettings::default().tol;
    let n = p.sim.len();
    let side = p.box_len[0];
    let pos = p.positions_f64(1.0);
    let radius = |i: usize| p.reduced.diameters[p.sim.class_of(i)] / 2.0;
    let top = p.sim.wall.z.to_num::<f64>();
    let mut force = vec![[0.0f64; 3]; n];
    let mut on_wall = 0.0;
    let mut pairs = 0;
    for i in 0..n {
        for j in i + 1..n {
            let mut d = [0.0; 3];
            for k in 0..3 {
                d[k] = pos[j][k] - pos[i][k];
                if k < 2 {
                    d[k] -= side * (d[k] / side).round();
                }
            }
            let r = d.iter().map(|x| x * x).sum::<f64>().sqrt();
            let overlap = radius(i) + radius(j) - r;
            if overlap > 0.0 {
                pairs += 1;
                for k in 0..3 {
                    force[j][k] += overlap * d[k] / r;
                    force[i][k] -= overlap * d[k] / r;
                }
            }
        }
        force[i][2] += (radius(i) - pos[i][2]).max(0.0);
        let w = (pos[i][2] + radius(i) - top).max(0.0);
        force[i][2] -= w;
        on_wall += w;
    }
    assert!(pairs > 300, "a jammed packing: {pairs} contacts");
    let stress = p.reduced.stress;
    for (i, f) in force.iter().enumerate() {
        let norm = f.iter().map(|x| x * x).sum::<f64>().sqrt();
        let limit = tol * stress * (2.0 * radius(i)).powi(2);
        // The f64 sum and the fixed-point one differ by rounding, far below the limit.
        assert!(
            norm <= limit * 1.01,
            "particle {i}: |F| = {norm:e} > {limit:e}"
        );
    }
    let load = stress * side * side;
    assert!(
        (on_wall / load - 1.0).abs() <= tol * 1.01,
        "wall force / load = {}",
        on_wall / load
    );
}

/// The checkpoint's job (any: the test restores into the packing it wrote from).
const ID: polypack_host::io::checkpoint::JobId = polypack_host::io::checkpoint::JobId {
    job: 1,
    compaction: 1,
};

/// The default protocol stopped at step `cut_at` (a run that gives up at its step limit
/// writes its checkpoint, with the FIRE state in the relaxation): its watch and checkpoint.
fn cut(cut_at: u64) -> (Watch, Vec<u8>) {
    let (cut, watch, _) = relaxed(Some(cut_at));
    assert_eq!(cut.sim.steps, cut_at);
    let bytes = polypack_host::io::checkpoint::encode(&cut, &watch, ID);
    (watch, bytes)
}

/// A fresh packing restored from `checkpoint` and packed to the end on `threads` threads.
fn resumed(checkpoint: &[u8], threads: usize) -> Packing {
    let mut p = fresh();
    let mut watch =
        polypack_host::io::checkpoint::restore(&mut p, checkpoint, ID).expect("restores");
    p.sim.set_threads(threads);
    pack(
        &mut p,
        &StopCriterion::default(),
        &RelaxSettings::default(),
        &mut watch,
        &mut Hooks {
            checkpoint_every: 0,
            checkpoint: &mut |_, _| Ok(()),
            progress: &mut |_| {},
            interrupted: &|| false,
        },
    )
    .expect("continues");
    assert_eq!(watch.phase, Phase::Relaxed);
    p
}

/// `got` ended with `want`'s steps and bits.
fn assert_same_end(got: &Packing, want: &Packing, what: &str) {
    assert_eq!(got.sim.steps, want.sim.steps, "{what}");
    assert_eq!(got.sim.positions, want.sim.positions, "{what}");
    assert_eq!(got.sim.velocities, want.sim.velocities, "{what}");
    assert_eq!(got.sim.wall, want.sim.wall, "{what}");
}

/// Stopped in the middle of the relaxation, restored from its checkpoint into a fresh
/// packing and continued: the bits of the run that went straight through.
#[test]
fn a_relaxation_resumed_from_a_checkpoint_in_its_middle_gives_the_same_bits() {
    let (through, w, began) = relaxed(None);
    assert_eq!(w.phase, Phase::Relaxed);
    // Its first check in the relaxation was a check interval after the relaxation began.
    let began = began.expect("relaxed") - StopCriterion::default().check_every;
    let cut_at = began + 2 * StopCriterion::default().check_every;
    assert!(cut_at < w.since, "the relaxation is long enough to be cut");
    let (watch, checkpoint) = cut(cut_at);
    assert_eq!(watch.phase, Phase::Relax);
    assert_ne!(
        watch.fire,
        polypack_core::Fire::default(),
        "FIRE has a state to keep"
    );
    assert_same_end(&resumed(&checkpoint, 1), &through, "resumed");
}

/// The default protocol gives the same bits with its steps and FIRE iterations on 1, 2 and 3
/// threads (the relaxation's sums are exact integers, so they do not depend on the split):
/// from a checkpoint a check before the relaxation began, through the trigger, the whole
/// relaxation and its restart test. The compaction before it is one thread's: on a machine of
/// two cores the 3 threads (and 2 beside another test) take turns at every barrier, and the
/// threaded compaction steps are the golden scenes' (`golden.rs`).
#[test]
fn the_default_protocol_gives_the_same_bits_on_any_number_of_threads() {
    let (one, w, began) = relaxed(None);
    assert_eq!(w.phase, Phase::Relaxed);
    let (watch, checkpoint) =
        cut(began.expect("relaxed") - 2 * StopCriterion::default().check_every);
    assert_eq!(watch.phase, Phase::Compaction);
    for threads in [2, 3] {
        assert_same_end(
            &resumed(&checkpoint, threads),
            &one,
            &format!("{threads} threads"),
        );
    }
}
