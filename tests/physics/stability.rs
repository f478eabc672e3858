//! Stability on stiff and extreme cases: every case ends in a finished packing or a
//! typed error, never NaN, a panic, a silent wrap or a hang. Each case prints one row of the
//! stability table (`cargo test --test polypack stability -- --nocapture --test-threads 1`).

use crate::support::{paper_packing, Scene};
use polypack_core::{Body, Error, Length, Speed};
use polypack_host::analysis::outputs::finish;
use polypack_host::engine::step_error::StepError;
use polypack_host::protocol::{compact, Hooks, RunError, StopCriterion, Watch};
use polypack_host::setup::packing::{Numerics, Packing, SpecValues};
use polypack_host::setup::physics::Physics;
use std::time::Instant;

/// Compacts `p` under `stop` with no checkpoints and no progress output.
fn settle(p: &mut Packing, stop: &StopCriterion) -> Result<(), RunError> {
    compact(
        p,
        stop,
        None,
        &mut Watch::default(),
        &mut Hooks {
            checkpoint_every: 0,
            checkpoint: &mut |_, _| Ok(()),
            progress: &mut |_| {},
            interrupted: &|| false,
        },
    )
}

/// How a compaction case ended.
#[derive(Debug)]
struct Outcome {
    result: Result<(), RunError>,
    steps: u64,
    seconds: f64,
    phi: f64,
    /// `δ_max / d_max` of the final state (finished packings only).
    overlap_ratio: Option<f64>,
}

/// Compacts `p` under `stop` and analyses it if it finished; prints the table row.
fn compact_case(case: &str, mut p: Packing, stop: &StopCriterion) -> Outcome {
    let start = Instant::now();
    let result = settle(&mut p, stop);
    let seconds = start.elapsed().as_secs_f64();
    let overlap_ratio = result.is_ok().then(|| {
        let dir = std::env::temp_dir().join(format!("polypack-stability-{case}"));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        let f = finish(&mut p, &dir, seconds).expect("analysis");
        let _ = std::fs::remove_dir_all(&dir);
        f.max_overlap_ratio
    });
    let out = Outcome {
        steps: p.sim.steps,
        phi: p.phi(),
        seconds,
        overlap_ratio,
        result,
    };
    let what = match &out.result {
        Ok(()) => "finished".to_string(),
        Err(e) => format!("error: {e}"),
    };
    println!(
        "| {case} | {what} | {} | {:.2} s | {:.4} | {} |",
        out.steps,
        out.seconds,
        out.phi,
        out.overlap_ratio.map_or("-".into(), |r| format!("{r:.1e}"))
    );
    out
}

fn packing(physics: &Physics, alpha: f64, n: usize, num: &Numerics) -> Packing {
    paper_packing(physics, alpha, n, 1, num).expect("setup")
}

/// Everything finite and inside the cell.
fn assert_sane(p: &Packing) {
    let top = p.sim.wall.z.to_num::<f64>();
    assert!(top > 0.0, "top wall at {top}");
    for x in &p.sim.positions {
        let z = x[2].to_num::<f64>();
        assert!(
            z > -1.0 && z < top + 1.0,
            "particle at z = {z}, wall at {top}"
        );
    }
}

/// The table's physical parameters with d_max held at its default, so changing k_n or σ
/// changes the overlap ratio instead of the particle size.
fn physics_with(stiffness_factor: f64, stress_factor: f64) -> Physics {
    let base = Physics::default();
    Physics {
        stiffness: base.stiffness * stiffness_factor,
        stress: base.stress * stress_factor,
        ..base
    }
}

/// The default scene of these tests: α = 2, 40 spheres, a denser gas so the wall reaches
/// them sooner.
fn small(physics: &Physics) -> Packing {
    let num = Numerics {
        gas_fraction: 0.4,
        ..Numerics::default()
    };
    packing(physics, 2.0, 40, &num)
}

/// k_n × 1000 and σ / 1000 make the contacts 1000 times stiffer relative to the load
/// (`δ/d ≈ σ d / k_n`); k_n / 1000 and σ × 100 make them soft. The time step follows k_n
/// (it is a fraction of the contact time), and the measured overlap ratio follows σ d / k_n.
#[test]
fn stiff_and_soft_contacts_finish_with_overlaps_that_follow_sigma_d_over_k() {
    let stop = StopCriterion::default();
    let reference = compact_case("Table 2", small(&physics_with(1.0, 1.0)), &stop);
    let base = reference.overlap_ratio.expect("the Table 2 scene finishes");
    for (case, k, sigma, expected) in [
        ("kn x 1000", 1000.0, 1.0, 1e-3),
        ("kn / 1000", 1e-3, 1.0, 1e3),
        ("sigma x 100", 1.0, 100.0, 1e2),
        ("sigma / 1000", 1.0, 1e-3, 1e-3),
    ] {
        let out = compact_case(case, small(&physics_with(k, sigma)), &stop);
        assert!(out.result.is_ok(), "{case}: {:?}", out.result);
        let ratio = out.overlap_ratio.expect("finished") / base;
        // Linear in σ/k while overlaps are small; at δ/d ~ 0.2 the soft packing is much denser
        // and its forces are spread over more contacts, so only the direction is asserted.
        if expected < 1.0 || expected <= 1e2 {
            assert!(
                ratio > expected / 3.0 && ratio < expected * 3.0,
                "{case}: overlap ratio {ratio:e} of Table 2's, expected about {expected:e}"
            );
        } else {
            assert!(
                ratio > 1e2,
                "{case}: overlap ratio only {ratio:e} of Table 2's"
            );
        }
    }
}

/// Without damping nothing dissipates: the packing cannot come to rest and the run says so
/// (a typed `NotConverged` with how far it got); a background drag brings it to rest.
#[test]
fn elastic_packing_never_comes_to_rest_and_says_so() {
    let elastic = Physics {
        damping: 0.0,
        ..Physics::default()
    };
    let stop = StopCriterion {
        max_steps: 200_000,
        ..StopCriterion::default()
    };
    let out = compact_case("cn = 0", small(&elastic), &stop);
    match out.result {
        Err(RunError::NotConverged {
            steps, ke_ratio, ..
        }) => {
            assert_eq!(steps, 200_000);
            assert!(
                ke_ratio.is_finite() && ke_ratio > 1e-5,
                "KE/(σV) = {ke_ratio}"
            );
        }
        other => panic!("an undamped packing must not converge: {other:?}"),
    }
    let num = Numerics {
        gas_fraction: 0.4,
        drag: 0.05,
        ..Numerics::default()
    };
    let out = compact_case(
        "cn = 0, drag 0.05",
        packing(&elastic, 2.0, 40, &num),
        &StopCriterion::default(),
    );
    assert!(out.result.is_ok(), "{:?}", out.result);
}

/// Table 2's c_n applied literally (ζ ≈ 2000 for the smallest pair at α = 2) at the elastic
/// time step, and c_n × 1000: the implicit dashpot keeps both stable. The literal one
/// finishes; the extreme one creeps (overlaps relax over c_n / k_n = 1.5 s) and is stopped by
/// --max-steps with a typed error, its state intact.
#[test]
fn literal_and_extreme_damping_stay_stable() {
    let literal = Numerics {
        gas_fraction: 0.4,
        damping_ratio_cap: 0.0,
        ..Numerics::default()
    };
    let out = compact_case(
        "cn literal (no cap)",
        packing(&Physics::default(), 2.0, 40, &literal),
        &StopCriterion::default(),
    );
    assert!(out.result.is_ok(), "{:?}", out.result);
    let extreme = Physics {
        damping: 1.5e6,
        ..Physics::default()
    };
    let stop = StopCriterion {
        max_steps: 300_000,
        ..StopCriterion::default()
    };
    let mut p = packing(&extreme, 2.0, 40, &literal);
    let start = Instant::now();
    let r = settle(&mut p, &stop);
    println!(
        "| cn x 1000 (no cap) | {} | {} | {:.2} s | {:.4} | - |",
        r.as_ref()
            .map_or_else(|e| format!("error: {e}"), |_| "finished".into()),
        p.sim.steps,
        start.elapsed().as_secs_f64(),
        p.phi()
    );
    assert!(
        matches!(r, Ok(()) | Err(RunError::NotConverged { .. })),
        "{r:?}"
    );
    assert_sane(&p);
}

/// α = 10 and 20 (far beyond the paper's 5) step stably and report the neighbour-list cost
/// (half-list entries per sphere; `tests/physics/neighbors.rs` checks the list against brute force at
/// α = 20). A full packing at these α takes millions of steps (the time step follows the
/// smallest pair, the wall travel the largest), so the test runs a fixed budget and accepts a
/// finished packing or the typed `NotConverged`.
#[test]
fn wide_size_ratios_step_stably_with_short_neighbour_lists() {
    for (alpha, n) in [(10.0, 1000), (20.0, 1000)] {
        let num = Numerics {
            gas_fraction: 0.4,
            ..Numerics::default()
        };
        let mut p = packing(&Physics::default(), alpha, n, &num);
        let stop = StopCriterion {
            max_steps: 100_000,
            ..StopCriterion::default()
        };
        let start = Instant::now();
        let r = settle(&mut p, &stop);
        let per_sphere = p.sim.neighbor_entries() as f64 / n as f64;
        println!(
            "| alpha {alpha}, N {n} | {}; {per_sphere:.1} list entries per sphere | {} | {:.2} s | {:.4} | - |",
            r.as_ref().map_or_else(|e| format!("error: {e}"), |_| "finished".into()),
            p.sim.steps,
            start.elapsed().as_secs_f64(),
            p.phi()
        );
        assert!(
            matches!(r, Ok(()) | Err(RunError::NotConverged { .. })),
            "alpha {alpha}: {r:?}"
        );
        assert_sane(&p);
        assert!(
            per_sphere < 20.0,
            "alpha {alpha}: {per_sphere} list entries per sphere"
        );
    }
}

/// N = 1, 2 and 10, and a single layer of four spheres on the bottom wall.
#[test]
fn tiny_systems_pack() {
    for n in [1, 2, 10] {
        let p = packing(&Physics::default(), 1.0, n, &Numerics::default());
        let out = compact_case(&format!("N = {n}"), p, &StopCriterion::default());
        assert!(out.result.is_ok(), "N = {n}: {:?}", out.result);
    }
    // Four unit spheres in the narrowest allowed box (side 2.3 d): one layer, all on the floor.
    let mut p = packing(&Physics::default(), 1.0, 4, &Numerics::default());
    let start = Instant::now();
    let r = settle(&mut p, &StopCriterion::default());
    assert!(r.is_ok(), "{r:?}");
    let top = p.sim.wall.z.to_num::<f64>();
    println!(
        "| single layer (N = 4) | finished, wall at {top:.4} d | {} | {:.2} s | {:.4} | - |",
        p.sim.steps,
        start.elapsed().as_secs_f64(),
        p.phi()
    );
    for x in &p.sim.positions {
        let z = x[2].to_num::<f64>();
        assert!((z - 0.5).abs() < 0.01, "not a single layer: z = {z}");
    }
    assert!((top - 1.0).abs() < 0.01, "wall at {top}");
}

/// A box narrower than the minimum image allows (2 (d_max + skin)) is refused by the core
/// with the parameter's name; zero stress is refused by the host, naming the flag.
#[test]
fn a_box_narrower_than_d_max_and_zero_stress_are_refused_by_name() {
    let narrow = SpecValues {
        side: Length::from_num(0.9),
        ..Scene::default().spec()
    };
    let e = narrow.model().expect_err("a box narrower than a sphere");
    assert!(
        matches!(e, Error::InvalidParameter { name: "box", .. }),
        "{e:?}"
    );
    println!("| box side 0.9 d_max | error: {e} | 0 | - | - | - |");
    let zero = Physics {
        stress: 0.0,
        ..Physics::default()
    };
    let e = paper_packing(&zero, 1.0, 100, 1, &Numerics::default()).expect_err("zero stress");
    assert!(e.0.contains("--sigma = 0"), "{e}");
    println!("| sigma = 0 | error: {e} | 0 | - | - | - |");
}

/// A time step above the stability bound is refused before any step, with the bound.
#[test]
fn a_time_step_above_the_bound_is_refused_with_the_bound() {
    let num = Numerics {
        dt_factor: 1.0,
        ..Numerics::default()
    };
    let e = paper_packing(&Physics::default(), 1.0, 100, 1, &num).expect_err("dt = contact time");
    assert!(
        e.0.contains("stability bound") && e.0.contains("the largest stable --dt-factor is 0.1837"),
        "{e}"
    );
    println!("| dt = contact time | error: {e} | 0 | - | - | - |");
}

/// Coincident centres and overlaps beyond half the radii sum (an imported state, say) are a
/// typed error naming both particles, at the first step, before anything moves.
#[test]
fn coincident_and_heavily_overlapping_centres_are_a_typed_error() {
    let scene = Scene {
        damping: 1.0,
        ..Scene::default()
    };
    for (case, b) in [
        ("coincident centres", [5.0, 5.0, 2.0]),
        ("overlap 0.9 d", [5.0, 5.0, 2.1]),
        ("overlap 0.6 d", [5.3, 5.2, 2.1]),
    ] {
        let pos = [[5.0, 5.0, 2.0], b];
        let mut sim = scene.sim(vec![], &pos, &[[0.0; 3]; 2], 9.0);
        let before = sim.positions.clone();
        let r = sim.run(10);
        assert!(
            matches!(
                r,
                Err(StepError::Core(Error::ExcessiveOverlap {
                    i: 0,
                    with: Body::Particle(1)
                }))
            ),
            "{case}: {r:?}"
        );
        assert_eq!(
            sim.positions, before,
            "{case}: a refused step moved particles"
        );
        println!("| {case} | error: {} | 0 | - | - | - |", r.unwrap_err());
    }
    // Just below the limit (overlap 0.45 d) is a contact like any other: it pushes apart.
    let mut sim = scene.sim(
        vec![],
        &[[5.0, 5.0, 2.0], [5.0, 5.0, 2.55]],
        &[[0.0; 3]; 2],
        9.0,
    );
    sim.run(2000).expect("a deep but valid overlap");
    let gap = sim.positions[1][2].to_num::<f64>() - sim.positions[0][2].to_num::<f64>();
    assert!(gap > 1.0, "still overlapping: centre distance {gap}");
}

/// Particles exactly on the periodic seams (x = 0, y = L − 1 ulp) and exactly touching the
/// walls: contacts across the seam are found, touching is not overlapping, and the step runs.
#[test]
fn particles_on_seams_and_touching_walls_step_correctly() {
    let scene = Scene {
        damping: 1.0,
        side: 4.0,
        ..Scene::default()
    };
    let l = Length::from_num(4.0);
    let ulp = Length::from_bits(1);
    let half = Length::from_num(0.5);
    let two = Length::from_num(2.0);
    // 0 and 1 overlap by 0.2 across the x seam; 2 sits exactly on y = L - ulp, touching the
    // floor exactly (z = R); 3 touches the top wall exactly.
    let positions = vec![
        [Length::ZERO, two, two],
        [l - Length::from_num(0.8), two, two],
        [two, l - ulp, half],
        [
            Length::from_num(1.0),
            Length::from_num(1.0),
            Length::from_num(3.5),
        ],
    ];
    let mut sim = polypack_host::engine::simulation::Simulation::new(
        scene.model(),
        vec![],
        positions,
        polypack_core::TopWall {
            z: Length::from_num(4.0),
            vz: Speed::ZERO,
        },
    );
    let census = sim.census().expect("census");
    assert_eq!(census.pair_counts, vec![1, 1, 0, 0], "pair contacts");
    assert_eq!(
        census.wall_counts,
        vec![0, 0, 0, 0],
        "touching is not overlapping"
    );
    sim.run(100).expect("steps");
    let x0 = sim.positions[0][0].to_num::<f64>();
    let x1 = sim.positions[1][0].to_num::<f64>();
    // Pushed apart across the seam: 0 moves to +x, 1 to -x.
    assert!(x0 > 0.0 && x0 < 1.0 && x1 < 3.2, "x0 {x0}, x1 {x1}");
    println!("| seams and touching walls | stepped, contact across the seam resolved | 100 | - | - | - |");
}

/// A huge initial velocity stops the run with a typed blow-up naming the step and particle.
#[test]
fn a_huge_velocity_is_a_blow_up_naming_step_and_particle() {
    let mut p = small(&Physics::default());
    p.sim.velocities[7][2] = Speed::from_num(-1000.0);
    let r = settle(&mut p, &StopCriterion::default());
    match &r {
        Err(RunError::Core {
            step: 0,
            error:
                StepError::Core(Error::BlowUp {
                    body: Body::Particle(7),
                    ..
                }),
        }) => {}
        other => panic!("expected a blow-up of particle 7 at step 0: {other:?}"),
    }
    println!(
        "| speed 1000 d_min/T | {} | 0 | - | - | - |",
        r.unwrap_err()
    );
}
