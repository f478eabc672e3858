//! Stepping on several threads, bit-identical to [`polypack_core::step()`].
//!
//! Particles are split into index ranges of equal half-list work. Each worker adds the forces
//! of its range into buffers of its own (a pair's force also lands on its partner, wherever it
//! is); the main thread then sums the buffers per particle, kicks and drifts. Integer addition
//! is associative, so the sums, and everything after them, are the same bits for any number
//! of threads. Workers are spawned once per [`run`] call and synchronised by a barrier per
//! step: spawning threads costs ~0.4 ms each on this machine, more than a step of 3000
//! spheres.

use polypack_core::error::Error;
use polypack_core::{
    accumulate_forces, drift_particles, drift_wall, kick_velocities, kick_wall, ClassMap, Length,
    Model, NeighborList, Speed, StepReport, TopWall,
};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Barrier, Mutex, RwLock};
use std::thread;

/// Per-worker force and dashpot accumulators.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    forces: Vec<[i64; 3]>,
    damp: Vec<i64>,
}

/// Work per particle in units of list entries, besides its list entries (wall checks, loop).
const PARTICLE_COST: u64 = 2;

/// Splits particles into `parts` ranges of about equal work. A pair is owned by its
/// lower-index (or smaller) particle, so low indices own more of the half list: equal index
/// ranges would leave the first worker with most of the work.
fn ranges(offsets: &[u32], n: usize, parts: usize) -> Vec<std::ops::Range<usize>> {
    let cost = |i: usize| u64::from(offsets[i]) + PARTICLE_COST * i as u64;
    let total = cost(n);
    let mut bounds = vec![0usize];
    for t in 1..parts {
        let target = total * t as u64 / parts as u64;
        let (mut lo, mut hi) = (*bounds.last().unwrap_or(&0), n);
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if cost(mid) < target {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        bounds.push(lo);
    }
    bounds.push(n);
    bounds.windows(2).map(|w| w[0]..w[1]).collect()
}

/// Everything the steps touch.
#[derive(Debug)]
pub struct Parts<'s, 'l> {
    /// Particle centres.
    pub positions: &'s mut [[Length; 3]],
    /// Velocities.
    pub velocities: &'s mut [[Speed; 3]],
    /// Top wall.
    pub wall: &'s mut TopWall,
    /// The neighbour list.
    pub neighbors: &'s mut NeighborList<'l>,
    /// Force sums (the reduction target).
    pub forces: &'s mut [[i64; 3]],
    /// Dashpot sums (empty when undamped).
    pub damp: &'s mut [i64],
    /// One scratch per worker.
    pub scratch: &'s mut [Scratch],
}

/// What the workers read during the force phase.
struct Shared<'s, 'l> {
    positions: &'s mut [[Length; 3]],
    velocities: &'s mut [[Speed; 3]],
    wall: &'s mut TopWall,
    neighbors: &'s mut NeighborList<'l>,
    ranges: Vec<std::ops::Range<usize>>,
}

const WORKER_PANICKED: Error = Error::Overflow {
    quantity: "worker thread",
    particle: usize::MAX,
};

/// Runs up to `n` steps on `parts.scratch.len()` workers. Returns the number of steps done
/// and the last report or the first error (the state is that of the last completed step).
pub fn run<C: ClassMap + Sync>(
    model: &Model,
    classes: &C,
    parts: &mut Parts<'_, '_>,
    n: u64,
) -> (u64, Result<StepReport, Error>) {
    let threads = parts.scratch.len().max(1);
    let damped = model.damped();
    let np = parts.positions.len();
    let shared = RwLock::new(Shared {
        positions: &mut *parts.positions,
        velocities: &mut *parts.velocities,
        wall: &mut *parts.wall,
        neighbors: &mut *parts.neighbors,
        ranges: Vec::new(),
    });
    let scratch: Vec<Mutex<&mut Scratch>> = parts.scratch.iter_mut().map(Mutex::new).collect();
    let results: Vec<Mutex<Result<(i64, i64), Error>>> =
        (0..threads).map(|_| Mutex::new(Ok((0, 0)))).collect();
    let barrier = Barrier::new(threads + 1);
    let stop = AtomicBool::new(false);
    let (forces, damp) = (&mut *parts.forces, &mut *parts.damp);
    thread::scope(|s| {
        for t in 0..threads {
            let (shared, scratch, results, barrier, stop) =
                (&shared, &scratch, &results, &barrier, &stop);
            s.spawn(move || loop {
                barrier.wait();
                if stop.load(Ordering::Acquire) {
                    break;
                }
                let r = match (shared.read(), scratch[t].lock()) {
                    (Ok(sh), Ok(mut sc)) => {
                        let sc = &mut **sc;
                        sc.forces.clear();
                        sc.forces.resize(np, [0; 3]);
                        sc.damp.clear();
                        sc.damp.resize(if damped { np } else { 0 }, 0);
                        accumulate_forces(
                            model,
                            classes,
                            sh.positions,
                            sh.velocities,
                            sh.wall,
                            sh.neighbors,
                            sh.ranges[t].clone(),
                            &mut sc.forces,
                            &mut sc.damp,
                        )
                    }
                    _ => Err(WORKER_PANICKED),
                };
                if let Ok(mut slot) = results[t].lock() {
                    *slot = r;
                }
                barrier.wait();
            });
        }
        let mut done = 0u64;
        let mut last = Ok(StepReport::default());
        while done < n {
            let outcome = (|| -> Result<StepReport, Error> {
                let rebuilt = {
                    let mut sh = shared.write().map_err(|_| WORKER_PANICKED)?;
                    let sh = &mut *sh;
                    let rebuilt = sh.neighbors.ensure(model, classes, sh.positions)?;
                    sh.ranges = ranges(sh.neighbors.offsets(), np, threads);
                    rebuilt
                };
                barrier.wait(); // workers accumulate
                barrier.wait(); // and are done
                let (mut wall_f, mut wall_b) = (0i64, 0i64);
                for r in &results {
                    let (f, b) = (*r.lock().map_err(|_| WORKER_PANICKED)?)?;
                    wall_f = wall_f.checked_add(f).ok_or(Error::Overflow {
                        quantity: "wall force",
                        particle: usize::MAX,
                    })?;
                    wall_b = wall_b.checked_add(b).ok_or(Error::Overflow {
                        quantity: "wall damping",
                        particle: usize::MAX,
                    })?;
                }
                forces[..np].fill([0; 3]);
                if damped {
                    damp[..np].fill(0);
                }
                for sc in &scratch {
                    let sc = sc.lock().map_err(|_| WORKER_PANICKED)?;
                    for (acc, f) in forces.iter_mut().zip(&sc.forces) {
                        for a in 0..3 {
                            acc[a] = acc[a].checked_add(f[a]).ok_or(Error::Overflow {
                                quantity: "force sum",
                                particle: usize::MAX,
                            })?;
                        }
                    }
                    for (acc, d) in damp.iter_mut().zip(&sc.damp) {
                        *acc = acc.checked_add(*d).ok_or(Error::Overflow {
                            quantity: "damping sum",
                            particle: usize::MAX,
                        })?;
                    }
                }
                let mut sh = shared.write().map_err(|_| WORKER_PANICKED)?;
                let sh = &mut *sh;
                kick_velocities(model, classes, 0, &mut forces[..np], damp, sh.velocities)?;
                let vw = kick_wall(model, sh.wall, wall_f, wall_b)?;
                if drift_particles(
                    model,
                    &forces[..np],
                    sh.velocities,
                    sh.positions,
                    sh.neighbors.reference(),
                ) {
                    sh.neighbors.invalidate();
                }
                drift_wall(model, sh.wall, vw);
                Ok(StepReport {
                    rebuilt,
                    wall_contact_force: wall_f,
                })
            })();
            match outcome {
                Ok(r) => {
                    done += 1;
                    last = Ok(r);
                }
                Err(e) => {
                    last = Err(e);
                    break;
                }
            }
        }
        stop.store(true, Ordering::Release);
        barrier.wait();
        (done, last)
    })
}
