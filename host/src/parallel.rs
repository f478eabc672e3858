//! Stepping on several threads, bit-identical to [`polypack_core::step()`].
//!
//! A step has two parallel phases, separated by barriers:
//! 1. forces: particles are split into index ranges of equal half-list work; each worker adds
//!    the forces of its range into buffers of its own (a pair's force also lands on its
//!    partner, wherever it is);
//! 2. update: particles are split into equal chunks; each worker sums the force buffers of
//!    all workers over its chunk, kicks and drifts the chunk into buffers of its own.
//!
//! The calling thread is worker 0; between steps it commits the chunks, moves the wall and
//! rebuilds the neighbour list when needed. Integer addition is associative, so the sums, and
//! everything after them, are the same bits for any number of threads. Workers live for one
//! [`run`] call (spawning a thread costs ~0.4 ms here, more than a step of 3000 spheres) and
//! meet at a spinning barrier (a sleeping one costs tens of microseconds per wake-up).

use crate::spin_barrier::SpinBarrier;
use polypack_core::error::Error;
use polypack_core::{
    accumulate_forces, drift_particles, drift_wall, kick_velocities, kick_wall, ClassMap, Length,
    Model, NeighborList, Speed, StepReport, TopWall,
};
use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, RwLock};
use std::thread;

/// What one worker adds up in the force phase.
#[derive(Debug, Clone, Default)]
struct Sums {
    forces: Vec<[i64; 3]>,
    damp: Vec<i64>,
    /// Contact force on the top wall and its dashpot sum, from this worker's range.
    wall: (i64, i64),
}

/// What one worker computes for its chunk in the update phase.
#[derive(Debug, Clone, Default)]
struct Update {
    new_v: Vec<[i64; 3]>,
    damp: Vec<i64>,
    velocities: Vec<[Speed; 3]>,
    positions: Vec<[Length; 3]>,
    moved: bool,
}

/// Per-worker buffers, kept between [`run`] calls so steady stepping allocates nothing.
#[derive(Debug, Default)]
pub struct Scratch {
    sums: RwLock<Sums>,
    update: Mutex<Update>,
}

impl Clone for Scratch {
    fn clone(&self) -> Self {
        Scratch::default()
    }
}

/// Work per particle in units of list entries, besides its list entries (wall checks, loop).
const PARTICLE_COST: u64 = 2;

/// Splits particles into `parts` ranges of about equal work. A pair is owned by its
/// lower-index (or smaller) particle, so low indices own more of the half list: equal index
/// ranges would leave the first worker with most of the work.
fn force_ranges(offsets: &[u32], n: usize, parts: usize) -> Vec<Range<usize>> {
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

/// Equal chunks of `n` particles for `parts` workers.
fn chunks(n: usize, parts: usize) -> Vec<Range<usize>> {
    (0..parts)
        .map(|t| n * t / parts..n * (t + 1) / parts)
        .collect()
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
    /// One scratch per worker.
    pub scratch: &'s mut [Scratch],
}

/// The state as the workers see it; written by worker 0 only while the others wait.
struct Shared<'s, 'l> {
    positions: &'s mut [[Length; 3]],
    velocities: &'s mut [[Speed; 3]],
    wall: &'s mut TopWall,
    neighbors: &'s mut NeighborList<'l>,
    ranges: Vec<Range<usize>>,
}

const WORKER_PANICKED: Error = Error::Overflow {
    quantity: "worker thread",
    particle: usize::MAX,
};

fn sum_overflow(quantity: &'static str, particle: usize) -> Error {
    Error::Overflow { quantity, particle }
}

/// Phase 1 for worker `t`: its range's forces into its own sums.
fn force_phase<C: ClassMap>(
    model: &Model,
    classes: &C,
    sh: &Shared<'_, '_>,
    sums: &RwLock<Sums>,
    t: usize,
) -> Result<(), Error> {
    let np = sh.positions.len();
    let mut s = sums.write().map_err(|_| WORKER_PANICKED)?;
    let s = &mut *s;
    s.forces.clear();
    s.forces.resize(np, [0; 3]);
    s.damp.clear();
    s.damp.resize(if model.damped() { np } else { 0 }, 0);
    s.wall = accumulate_forces(
        model,
        classes,
        sh.positions,
        sh.velocities,
        sh.wall,
        sh.neighbors,
        sh.ranges[t].clone(),
        &mut s.forces,
        &mut s.damp,
    )?;
    Ok(())
}

/// Phase 2 for worker `t`: sums every worker's forces over its chunk, then kicks and drifts
/// the chunk into its own update buffers (the state is only read).
fn update_phase<C: ClassMap>(
    model: &Model,
    classes: &C,
    sh: &Shared<'_, '_>,
    scratch: &[Scratch],
    chunk: Range<usize>,
    t: usize,
) -> Result<(), Error> {
    let mut u = scratch[t].update.lock().map_err(|_| WORKER_PANICKED)?;
    let u = &mut *u;
    let len = chunk.len();
    u.new_v.clear();
    u.new_v.resize(len, [0; 3]);
    u.damp.clear();
    u.damp.resize(if model.damped() { len } else { 0 }, 0);
    for sc in scratch {
        let s = sc.sums.read().map_err(|_| WORKER_PANICKED)?;
        for (k, (acc, f)) in u.new_v.iter_mut().zip(&s.forces[chunk.clone()]).enumerate() {
            for a in 0..3 {
                acc[a] = acc[a]
                    .checked_add(f[a])
                    .ok_or(sum_overflow("force sum", chunk.start + k))?;
            }
        }
        if model.damped() {
            for (k, (acc, d)) in u.damp.iter_mut().zip(&s.damp[chunk.clone()]).enumerate() {
                *acc = acc
                    .checked_add(*d)
                    .ok_or(sum_overflow("damping sum", chunk.start + k))?;
            }
        }
    }
    kick_velocities(
        model,
        classes,
        chunk.start,
        &mut u.new_v,
        &u.damp,
        &sh.velocities[chunk.clone()],
    )?;
    u.velocities.clear();
    u.velocities
        .extend_from_slice(&sh.velocities[chunk.clone()]);
    u.positions.clear();
    u.positions.extend_from_slice(&sh.positions[chunk.clone()]);
    u.moved = drift_particles(
        model,
        &u.new_v,
        &mut u.velocities,
        &mut u.positions,
        &sh.neighbors.reference()[chunk],
    );
    Ok(())
}

/// Worker 0's part between steps: commits the chunks, kicks and moves the wall.
fn commit(
    model: &Model,
    sh: &mut Shared<'_, '_>,
    scratch: &[Scratch],
    chunks: &[Range<usize>],
) -> Result<StepReport, Error> {
    let (mut wall_f, mut wall_b) = (0i64, 0i64);
    for sc in scratch {
        let s = sc.sums.read().map_err(|_| WORKER_PANICKED)?;
        wall_f = wall_f
            .checked_add(s.wall.0)
            .ok_or(sum_overflow("wall force", usize::MAX))?;
        wall_b = wall_b
            .checked_add(s.wall.1)
            .ok_or(sum_overflow("wall damping", usize::MAX))?;
    }
    // Everything fallible comes before the first write, so an error leaves the last step.
    let vw = kick_wall(model, sh.wall, wall_f, wall_b)?;
    let mut moved = false;
    for (sc, chunk) in scratch.iter().zip(chunks) {
        let u = sc.update.lock().map_err(|_| WORKER_PANICKED)?;
        sh.velocities[chunk.clone()].copy_from_slice(&u.velocities);
        sh.positions[chunk.clone()].copy_from_slice(&u.positions);
        moved |= u.moved;
    }
    if moved {
        sh.neighbors.invalidate();
    }
    drift_wall(model, sh.wall, vw);
    Ok(StepReport {
        rebuilt: false,
        wall_contact_force: wall_f,
    })
}

/// Records a worker's first error in its own slot (so the error reported does not depend on
/// which thread was faster).
fn record(slot: &Mutex<Option<Error>>, r: Result<(), Error>) {
    if let Err(e) = r {
        if let Ok(mut s) = slot.lock() {
            s.get_or_insert(e);
        }
    }
}

/// The error of the lowest-numbered failed worker, if any.
fn first_failure(slots: &[Mutex<Option<Error>>]) -> Option<Error> {
    slots
        .iter()
        .find_map(|s| s.lock().map_or(Some(WORKER_PANICKED), |mut e| e.take()))
}

/// Runs up to `n` steps on `parts.scratch.len()` workers (the caller's thread among them).
/// Returns the number of steps done and the last report or the first error (the state is
/// that of the last completed step).
pub fn run<C: ClassMap + Sync>(
    model: &Model,
    classes: &C,
    parts: &mut Parts<'_, '_>,
    n: u64,
) -> (u64, Result<StepReport, Error>) {
    let threads = parts.scratch.len().max(1);
    let np = parts.positions.len();
    let chunks = chunks(np, threads);
    let shared = RwLock::new(Shared {
        positions: &mut *parts.positions,
        velocities: &mut *parts.velocities,
        wall: &mut *parts.wall,
        neighbors: &mut *parts.neighbors,
        ranges: Vec::new(),
    });
    let scratch: &[Scratch] = parts.scratch;
    let barrier = SpinBarrier::new(threads);
    let stop = AtomicBool::new(false);
    let failures: Vec<Mutex<Option<Error>>> = (0..threads).map(|_| Mutex::new(None)).collect();
    thread::scope(|s| {
        for t in 1..threads {
            let (shared, barrier, stop, failure, chunk) =
                (&shared, &barrier, &stop, &failures[t], chunks[t].clone());
            s.spawn(move || loop {
                barrier.wait(); // worker 0 has prepared the step
                if stop.load(Ordering::Acquire) {
                    break;
                }
                let r = match shared.read() {
                    Ok(sh) => force_phase(model, classes, &sh, &scratch[t].sums, t),
                    Err(_) => Err(WORKER_PANICKED),
                };
                record(failure, r);
                barrier.wait(); // all forces are in
                let r = match shared.read() {
                    Ok(sh) => update_phase(model, classes, &sh, scratch, chunk.clone(), t),
                    Err(_) => Err(WORKER_PANICKED),
                };
                record(failure, r);
                barrier.wait(); // all chunks are updated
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
                    sh.ranges = force_ranges(sh.neighbors.offsets(), np, threads);
                    rebuilt
                };
                // No early return from here to the last barrier: the workers must not be
                // left waiting.
                barrier.wait();
                let r = match shared.read() {
                    Ok(sh) => force_phase(model, classes, &sh, &scratch[0].sums, 0),
                    Err(_) => Err(WORKER_PANICKED),
                };
                record(&failures[0], r);
                barrier.wait();
                let r = match shared.read() {
                    Ok(sh) => update_phase(model, classes, &sh, scratch, chunks[0].clone(), 0),
                    Err(_) => Err(WORKER_PANICKED),
                };
                record(&failures[0], r);
                barrier.wait();
                if let Some(e) = first_failure(&failures) {
                    return Err(e);
                }
                let mut sh = shared.write().map_err(|_| WORKER_PANICKED)?;
                let report = commit(model, &mut sh, scratch, &chunks)?;
                Ok(StepReport { rebuilt, ..report })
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
