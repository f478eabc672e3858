//! Golden files: small scenes replayed bit for bit.
//!
//! Each scene is set up by the host (seeded placement), stepped a fixed number of steps, and
//! its raw fixed-point state compared with `tests/golden/<scene>.state` (one line per
//! particle: x y z vx vy vz as hex of the raw bits, then the wall). On a mismatch the test
//! names the first differing particle.
//!
//! How they were blessed: `POLYPACK_BLESS=1 cargo test --release --test polypack golden`
//! rewrites the files from the current code. A re-bless changes what "correct" means, so it is
//! a deliberate commit of its own, saying why the bits changed (and the physics tests must
//! pass before and after).

use crate::support::paper_packing;
use polypack_core::hash::state_hash;
use polypack_core::{ForceKernel, PairListing};
use polypack_host::setup::packing::{Numerics, Packing};
use polypack_host::setup::physics::Physics;
use std::fmt::Write as _;
use std::path::PathBuf;

struct Golden {
    name: &'static str,
    alpha: f64,
    particles: usize,
    steps: u64,
    damping: f64,
    cap: f64,
    /// Top-wall speed cap, m/s (0 = none). Only the α = 1 scene uses the default cap: at
    /// α = 3 and 5 the smaller time step makes a capped wall need several times more steps
    /// to reach the particles, which the debug-profile test cannot afford.
    wall_speed_cap: f64,
    /// Contacts the final state must have (the literal-damping scene is still compacting:
    /// it pins the implicit dashpot path, not a finished packing).
    min_pairs: usize,
    /// FIRE iterations after the steps, from rest, under the default relaxation settings
    /// (0 = none): pins the relaxation's integer arithmetic.
    relax: u64,
}

const SCENES: &[Golden] = &[
    Golden {
        name: "a1-capped",
        alpha: 1.0,
        particles: 300,
        steps: 35_000,
        damping: 1500.0,
        cap: 1.0,
        wall_speed_cap: 3.0,
        min_pairs: 150,
        relax: 0,
    },
    Golden {
        name: "a3-capped",
        alpha: 3.0,
        particles: 300,
        steps: 40_000,
        damping: 1500.0,
        cap: 1.0,
        wall_speed_cap: 0.0,
        min_pairs: 150,
        relax: 0,
    },
    Golden {
        name: "a5-capped",
        alpha: 5.0,
        particles: 300,
        steps: 100_000,
        damping: 1500.0,
        cap: 1.0,
        wall_speed_cap: 0.0,
        min_pairs: 150,
        relax: 0,
    },
    Golden {
        name: "a5-literal",
        alpha: 5.0,
        particles: 300,
        steps: 100_000,
        damping: 1500.0,
        cap: 0.0,
        wall_speed_cap: 0.0,
        min_pairs: 25,
        relax: 0,
    },
    Golden {
        name: "a3-undamped",
        alpha: 3.0,
        particles: 300,
        steps: 40_000,
        damping: 0.0,
        cap: 0.0,
        wall_speed_cap: 0.0,
        min_pairs: 20,
        relax: 0,
    },
    Golden {
        name: "a3-fire",
        alpha: 3.0,
        particles: 300,
        steps: 40_000,
        damping: 1500.0,
        cap: 1.0,
        wall_speed_cap: 0.0,
        min_pairs: 150,
        relax: 3_000,
    },
];

/// How a replay's model computes its forces: the one-thread force kernel and the pair
/// listing (`None`: the model's default).
#[derive(Debug, Clone, Copy, Default)]
struct Kernel {
    force: Option<ForceKernel>,
    listing: Option<PairListing>,
}

impl Kernel {
    fn set(self, model: &mut polypack_core::Model) {
        if let Some(k) = self.force {
            model.set_force_kernel(k);
        }
        if let Some(l) = self.listing {
            model.set_pair_listing(l);
        }
    }
}

/// The scene's final state as text, its hash, its contact count and its list builds.
fn replay(g: &Golden) -> (String, u64, usize, u64) {
    replay_with(g, Kernel::default())
}

/// [`replay`] with `kernel`.
fn replay_with(g: &Golden, kernel: Kernel) -> (String, u64, usize, u64) {
    finish(stepped_to_tail(g, 0, kernel), g, 0, 1, kernel)
}

/// The last steps of a scene that the thread-count test steps on several threads. The steps
/// before them run on one thread: on a machine of two cores the test's 3 and 4 threads (and
/// any 2 beside another test) take turns at every one of a step's barriers, so a whole scene
/// on several threads measures the scheduler. The tail holds list builds and dense contacts,
/// and a scene's relaxation runs on its threads as well.
const THREADED_TAIL: u64 = 4_000;

/// The scene set up and stepped on one thread for all but its last `tail` steps, with
/// `kernel`.
fn stepped_to_tail(g: &Golden, tail: u64, kernel: Kernel) -> Packing {
    let physics = Physics {
        damping: g.damping,
        ..Physics::default()
    };
    let num = Numerics {
        damping_ratio_cap: g.cap,
        wall_speed_cap: g.wall_speed_cap,
        ..Numerics::default()
    };
    let mut p = paper_packing(&physics, g.alpha, g.particles, 1, &num).expect("setup");
    kernel.set(&mut p.sim.model);
    p.sim.run(g.steps - tail).expect("steps");
    p
}

/// The scene's final state from `p` (see [`stepped_to_tail`]): the last `tail` steps and the
/// relaxation on `threads` threads.
fn finish(
    mut p: Packing,
    g: &Golden,
    tail: u64,
    threads: usize,
    kernel: Kernel,
) -> (String, u64, usize, u64) {
    p.sim.set_threads(threads);
    p.sim.run(tail).expect("steps");
    if g.relax > 0 {
        let r = polypack_host::protocol::RelaxSettings::default();
        let fm = p
            .start_relaxation(
                r.tol,
                r.dt_max,
                &r.masses.of(&p.reduced.diameters),
                r.wall_power,
            )
            .expect("relaxation model");
        kernel.set(&mut p.sim.model);
        for v in &mut p.sim.velocities {
            *v = [polypack_core::Speed::ZERO; 3];
        }
        p.sim.wall.vz = polypack_core::Speed::ZERO;
        let mut fire = polypack_core::Fire::default();
        let out = p
            .sim
            .relax(&fm, &mut fire, g.relax, false)
            .expect("relaxes");
        assert_eq!(out.iterations, g.relax);
    }
    let mut s = String::new();
    for (x, v) in p.sim.positions.iter().zip(&p.sim.velocities) {
        let b = [
            x[0].to_bits(),
            x[1].to_bits(),
            x[2].to_bits(),
            v[0].to_bits(),
            v[1].to_bits(),
            v[2].to_bits(),
        ];
        let _ = writeln!(
            s,
            "{:016x} {:016x} {:016x} {:016x} {:016x} {:016x}",
            b[0], b[1], b[2], b[3], b[4], b[5]
        );
    }
    let _ = writeln!(
        s,
        "wall {:016x} {:016x}",
        p.sim.wall.z.to_bits(),
        p.sim.wall.vz.to_bits()
    );
    let pairs = p.sim.census().expect("census").totals.pairs;
    (
        s,
        state_hash(&p.sim.positions, &p.sim.velocities, &p.sim.wall),
        pairs,
        p.sim.builds(),
    )
}

/// Fails, naming `what` and the first particle that differs, unless `text` is the golden
/// file's `body`.
fn assert_golden(body: &str, text: &str, hash: u64, what: &str) {
    let first = body.lines().zip(text.lines()).position(|(a, b)| a != b);
    assert!(
        first.is_none(),
        "{what} differs at particle {first:?} (hash {hash:016x})"
    );
}

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("{name}.state"))
}

#[test]
fn golden_scenes_replay_bit_for_bit() {
    let bless = std::env::var_os("POLYPACK_BLESS").is_some();
    for g in SCENES {
        let (text, hash, pairs, builds) = replay(g);
        // The scenes must exercise what they pin: many contacts and list rebuilds.
        assert!(pairs >= g.min_pairs, "{}: only {pairs} contacts", g.name);
        assert!(
            builds >= 2,
            "{}: only {builds} neighbour-list builds",
            g.name
        );
        let file = path(g.name);
        if bless {
            std::fs::write(&file, format!("# state_hash {hash:016x}\n{text}"))
                .expect("write golden");
            eprintln!(
                "blessed {} = {hash:016x} ({pairs} contacts, {builds} builds)",
                g.name
            );
            continue;
        }
        let want =
            std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        let (head, body) = want.split_once('\n').expect("header line");
        let want_hash = head.trim_start_matches("# state_hash ").trim();
        if body != text {
            let first = body.lines().zip(text.lines()).position(|(a, b)| a != b);
            panic!("{}: state differs from the golden file, first at particle {first:?}; got hash {hash:016x}, expected {want_hash}", g.name);
        }
        assert_eq!(format!("{hash:016x}"), want_hash, "{}", g.name);
    }
}

/// The multi-threaded step gives the golden bits for 2, 3 and 4 threads (ranges of unequal
/// size included), damped and undamped, and so does a relaxation after it: each scene's
/// last [`THREADED_TAIL`] steps and its relaxation on that many threads.
#[test]
fn golden_scenes_are_the_same_bits_on_any_number_of_threads() {
    for g in SCENES
        .iter()
        .filter(|g| ["a3-capped", "a3-undamped", "a5-literal", "a3-fire"].contains(&g.name))
    {
        let want = std::fs::read_to_string(path(g.name)).expect("golden file");
        let body = want.split_once('\n').expect("header").1;
        let before_tail = stepped_to_tail(g, THREADED_TAIL, Kernel::default());
        for threads in [2, 3, 4] {
            let (text, hash, _, _) = finish(
                before_tail.clone(),
                g,
                THREADED_TAIL,
                threads,
                Kernel::default(),
            );
            assert_golden(
                body,
                &text,
                hash,
                &format!("{} on {threads} threads", g.name),
            );
        }
    }
}

/// Every one-thread force kernel gives the golden bits, damped and undamped, with one class
/// and several, and through a relaxation: one entry at a time and by blocks here, and the
/// model's default in `golden_scenes_replay_bit_for_bit` (on IFMA lanes where the CPU has
/// them, entry by entry elsewhere).
#[test]
fn golden_scenes_are_the_same_bits_with_every_force_kernel() {
    for g in SCENES
        .iter()
        .filter(|g| ["a1-capped", "a3-capped", "a3-undamped", "a3-fire"].contains(&g.name))
    {
        let want = std::fs::read_to_string(path(g.name)).expect("golden file");
        let body = want.split_once('\n').expect("header").1;
        for kernel in [ForceKernel::Entries, ForceKernel::Blocks] {
            let kernel = Kernel {
                force: Some(kernel),
                listing: None,
            };
            let (text, hash, _, _) = replay_with(g, kernel);
            assert_golden(body, &text, hash, &format!("{} with {kernel:?}", g.name));
        }
    }
}

/// Either pair listing gives the golden bits (below `LATER_FROM` particles the default is the
/// owner's list, so these scenes pin the other, whose pairs within a size level mostly sit
/// reversed in the list of the particle stored later): with every one-thread force kernel,
/// damped and undamped, one class and several, through a relaxation, and on two threads.
#[test]
fn golden_scenes_are_the_same_bits_with_either_pair_listing() {
    for g in SCENES
        .iter()
        .filter(|g| ["a1-capped", "a3-capped", "a3-undamped", "a3-fire"].contains(&g.name))
    {
        let want = std::fs::read_to_string(path(g.name)).expect("golden file");
        let body = want.split_once('\n').expect("header").1;
        for force in [None, Some(ForceKernel::Entries), Some(ForceKernel::Blocks)] {
            let kernel = Kernel {
                force,
                listing: Some(PairListing::Later),
            };
            let (text, hash, _, _) = replay_with(g, kernel);
            assert_golden(
                body,
                &text,
                hash,
                &format!("{} listed later with {force:?}", g.name),
            );
        }
        let later = Kernel {
            force: None,
            listing: Some(PairListing::Later),
        };
        let tail = stepped_to_tail(g, THREADED_TAIL, later);
        let (text, hash, _, _) = finish(tail, g, THREADED_TAIL, 2, later);
        assert_golden(
            body,
            &text,
            hash,
            &format!("{} listed later on 2 threads", g.name),
        );
    }
}
