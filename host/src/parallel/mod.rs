//! Stepping on several threads, bit-identical to [`polypack_core::step()`].
//!
//! A step has three parallel phases, separated by barriers; each phase's work is cut into
//! [`BLOCKS_PER_WORKER`] blocks per worker and shared as [`crate::work_sharing`] describes:
//! 1. forces: blocks of equal half-list work. Each worker adds the forces of the blocks it
//!    takes into sums of its own ([`crate::shared_sums`]; a pair's force also lands on its
//!    partner, wherever it is). Which worker adds which block never changes the bits;
//! 2. kick: blocks of equal particle count. For each block it takes, a worker takes every
//!    worker's sums over the block (leaving them zero for the next step) and kicks the block's
//!    velocities into the block's buffer. The state is only read, so a step that fails here
//!    leaves it as it was;
//! 3. drift: once worker 0 has checked the step and moved the wall, each worker writes the new
//!    velocities and positions of the blocks it takes in place, into the shared arrays
//!    ([`crate::shared_vectors`]), so a worker's blocks stay in its core's cache.
//!
//! Between steps worker 0 rebuilds the neighbour list when a particle moved far. Integer
//! addition is associative, so the sums, and everything after them, are the same bits for
//! any number of threads. Workers live for one [`run`] call (spawning a thread costs ~0.4 ms
//! here, more than a step of 3000 spheres) and meet at a spinning barrier (a sleeping one
//! costs tens of microseconds per wake-up).

mod rebuild;

use crate::shared_sums::SharedSums;
use crate::shared_vectors::SharedVectors;
use crate::spin_barrier::SpinBarrier;
use crate::work_sharing::{
    equal_ranges, force_ranges, mask_bit, Footprints, Segments, BLOCKS_PER_WORKER,
};
use polypack_core::error::Error;
use polypack_core::{
    accumulate_forces, drift_particles, drift_wall, kick_velocities, kick_wall, ClassMap, Length,
    Model, NeighborList, Speed, StepReport, TopWall,
};
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, RwLock};
use std::thread;

/// A kick block's new velocities and dashpot sums, from the kick phase to the drift phase.
#[derive(Debug, Clone, Default)]
struct Kicked {
    new_v: Vec<[i64; 3]>,
    damp: Vec<i64>,
}

/// Per-worker buffers, kept between [`run`] calls so steady stepping allocates nothing.
#[derive(Debug, Default)]
pub struct Scratch {
    /// What this worker adds up in the force phase.
    sums: SharedSums,
    /// Contact force on the top wall and its dashpot sum, from this worker's force blocks.
    wall: Mutex<(i64, i64)>,
    /// The kick blocks where this worker's sums may be non-zero: the union of the
    /// [`Footprints`] of the force blocks it took this step.
    touched: Vec<AtomicU64>,
    /// The buffers of the kick blocks this worker owns (whoever kicks or drifts them).
    kicked: Vec<Mutex<Kicked>>,
    /// The lists of the search blocks this worker owns (the kick blocks' particles).
    found: Vec<Mutex<rebuild::Found>>,
    /// A particle of this worker's drift blocks moved more than half the skin.
    moved: AtomicBool,
}

impl Clone for Scratch {
    fn clone(&self) -> Self {
        Scratch::default()
    }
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

/// The state as the workers see it. The particles' arrays are written block by block in the
/// drift phase; the rest by worker 0 only while the others wait.
struct Shared<'s, 'l> {
    positions: SharedVectors<Length>,
    velocities: SharedVectors<Speed>,
    wall: &'s mut TopWall,
    neighbors: &'s mut NeighborList<'l>,
    /// The force blocks of the current neighbour list.
    force_blocks: Vec<Range<usize>>,
    /// Where each force block adds its sums.
    footprints: Footprints,
}

/// What the workers share besides the state: the blocks of the kick, drift and search phases
/// and the segments every phase takes them from.
struct Work<'a> {
    scratch: &'a [Scratch],
    kick_blocks: Vec<Range<usize>>,
    force: Segments,
    kick: Segments,
    drift: Segments,
    search: Segments,
}

impl Work<'_> {
    /// The buffer of kick block `b` (it lives in the scratch of the block's owner).
    fn kicked(&self, b: usize) -> Result<std::sync::MutexGuard<'_, Kicked>, Error> {
        self.scratch[b / BLOCKS_PER_WORKER].kicked[b % BLOCKS_PER_WORKER]
            .lock()
            .map_err(|_| WORKER_PANICKED)
    }

    /// The list of search block `b` (in the scratch of the block's owner).
    fn found(&self, b: usize) -> Result<std::sync::MutexGuard<'_, rebuild::Found>, Error> {
        self.scratch[b / BLOCKS_PER_WORKER].found[b % BLOCKS_PER_WORKER]
            .lock()
            .map_err(|_| WORKER_PANICKED)
    }
}

/// Where a worker failed: force blocks come first in particle order, then kick blocks
/// ([`KICK_KEYS`] on), so the smallest key is the error a single thread would have met first.
type Failure = Mutex<Option<(usize, Error)>>;

/// The failure key of kick block 0.
const KICK_KEYS: usize = usize::MAX / 2;

const WORKER_PANICKED: Error = Error::Overflow {
    quantity: "worker thread",
    particle: usize::MAX,
};

fn sum_overflow(quantity: &'static str, particle: usize) -> Error {
    Error::Overflow { quantity, particle }
}

/// Phase 1 for worker `t`: adds the forces of the blocks it takes into its own sums (which
/// the last kick phase left zero). On error, the failure key of the block it failed in.
fn force_phase<C: ClassMap>(
    model: &Model,
    classes: &C,
    sh: &Shared<'_, '_>,
    work: &Work<'_>,
    t: usize,
) -> Result<(), (usize, Error)> {
    let touched = &work.scratch[t].touched;
    for w in touched {
        w.store(0, Ordering::Relaxed);
    }
    let mut taken = 0;
    let mut blocks = work.force.taken_by(t);
    let wall = accumulate_forces(
        model,
        classes,
        &sh.positions,
        &sh.velocities,
        sh.wall,
        sh.neighbors,
        || {
            let b = blocks.next()?;
            taken = b;
            for (w, m) in touched.iter().zip(sh.footprints.of(b)) {
                w.store(w.load(Ordering::Relaxed) | m, Ordering::Relaxed);
            }
            sh.force_blocks.get(b).cloned()
        },
        &mut work.scratch[t].sums.adder(),
    )
    .map_err(|e| (taken, e))?;
    *work.scratch[t]
        .wall
        .lock()
        .map_err(|_| (0, WORKER_PANICKED))? = wall;
    Ok(())
}

/// Phase 2 for worker `t`: for each block it takes, takes every worker's sums over the block
/// (where that worker added any) and kicks the block's velocities into the block's buffer.
fn kick_phase<C: ClassMap>(
    model: &Model,
    classes: &C,
    sh: &Shared<'_, '_>,
    work: &Work<'_>,
    t: usize,
) -> Result<(), (usize, Error)> {
    for b in work.kick.taken_by(t) {
        let fail = |e| (KICK_KEYS + b, e);
        let range = work.kick_blocks[b].clone();
        let mut k = work.kicked(b).map_err(fail)?;
        let k = &mut *k;
        k.new_v.resize(range.len(), [0; 3]);
        k.damp
            .resize(if model.damped() { range.len() } else { 0 }, 0);
        let mut first = true;
        for sc in work.scratch {
            let (word, bit) = mask_bit(b);
            if sc.touched[word].load(Ordering::Relaxed) & bit == 0 {
                continue;
            }
            sc.sums
                .take_forces(range.clone(), &mut k.new_v, first)
                .map_err(fail)?;
            sc.sums
                .take_damp(range.clone(), &mut k.damp, first)
                .map_err(fail)?;
            first = false;
        }
        if first {
            k.new_v.fill([0; 3]);
            k.damp.fill(0);
        }
        kick_velocities(
            model,
            classes,
            range.start,
            &mut k.new_v,
            &k.damp,
            &sh.velocities.chunk(range),
        )
        .map_err(fail)?;
    }
    Ok(())
}

/// Phase 3 for worker `t`, once the step is known to succeed: commits the new velocities of
/// the blocks it takes and moves their particles, in place.
fn drift_phase(model: &Model, sh: &Shared<'_, '_>, work: &Work<'_>, t: usize) -> Result<(), Error> {
    let mut moved = false;
    for b in work.drift.taken_by(t) {
        let range = work.kick_blocks[b].clone();
        let k = work.kicked(b)?;
        moved |= drift_particles(
            model,
            &k.new_v,
            &mut sh.velocities.chunk(range.clone()),
            &mut sh.positions.chunk(range.clone()),
            &sh.neighbors.reference()[range],
        );
    }
    work.scratch[t].moved.fetch_or(moved, Ordering::Relaxed);
    Ok(())
}

/// Marks the list for a rebuild if a particle moved far in the last drift phase.
fn apply_moves(sh: &mut Shared<'_, '_>, scratch: &[Scratch]) {
    for sc in scratch {
        if sc.moved.swap(false, Ordering::Relaxed) {
            sh.neighbors.invalidate();
        }
    }
}

/// Worker 0's part between the kick and the drift phase: kicks and moves the wall. Everything
/// fallible comes before the drift phase, so an error leaves the state of the last step.
fn finish_step(
    model: &Model,
    sh: &mut Shared<'_, '_>,
    scratch: &[Scratch],
) -> Result<StepReport, Error> {
    let (mut wall_f, mut wall_b) = (0i64, 0i64);
    for sc in scratch {
        let (f, b) = *sc.wall.lock().map_err(|_| WORKER_PANICKED)?;
        wall_f = wall_f
            .checked_add(f)
            .ok_or(sum_overflow("wall force", usize::MAX))?;
        wall_b = wall_b
            .checked_add(b)
            .ok_or(sum_overflow("wall damping", usize::MAX))?;
    }
    let vw = kick_wall(model, sh.wall, wall_f, wall_b)?;
    drift_wall(model, sh.wall, vw);
    Ok(StepReport {
        rebuilt: false,
        wall_contact_force: wall_f,
    })
}

/// The force blocks of a new list, and their footprints.
fn split_work(sh: &mut Shared<'_, '_>, np: usize, threads: usize, kick_blocks: usize) {
    // The force blocks split the list's entries, which change only in a rebuild.
    sh.force_blocks = force_ranges(sh.neighbors.offsets(), np, threads * BLOCKS_PER_WORKER);
    let list = &*sh.neighbors;
    sh.footprints = Footprints::new(&sh.force_blocks, kick_blocks, np, |i| list.neighbors(i));
}

/// Records a worker's error in its own slot, keeping the smallest key.
fn record(slot: &Failure, r: Result<(), (usize, Error)>) {
    if let Err((key, e)) = r {
        if let Ok(mut s) = slot.lock() {
            if s.as_ref().is_none_or(|(k, _)| key < *k) {
                *s = Some((key, e));
            }
        }
    }
}

/// The error with the smallest key over all workers, if any (so the error reported does not
/// depend on which thread was faster).
fn first_failure(slots: &[Failure]) -> Option<Error> {
    let mut first: Option<(usize, Error)> = None;
    for slot in slots {
        let taken = match slot.lock() {
            Ok(mut s) => s.take(),
            Err(_) => Some((0, WORKER_PANICKED)),
        };
        if let Some((k, e)) = taken {
            if first.as_ref().is_none_or(|(f, _)| k < *f) {
                first = Some((k, e));
            }
        }
    }
    first.map(|(_, e)| e)
}

/// The steady part of worker `t`'s step, after worker 0 has prepared it: the force and kick
/// phases, then (once worker 0 has checked the step and set `commit`) the drift phase.
/// Every worker passes the same four barriers whatever fails, so none is left waiting.
#[allow(clippy::too_many_arguments)]
fn worker_step<C: ClassMap>(
    model: &Model,
    classes: &C,
    shared: &RwLock<Shared<'_, '_>>,
    work: &Work<'_>,
    barrier: &SpinBarrier,
    failure: &Failure,
    commit: &AtomicBool,
    between: impl FnOnce(),
    t: usize,
) {
    let r = match shared.read() {
        Ok(sh) => force_phase(model, classes, &sh, work, t),
        Err(_) => Err((0, WORKER_PANICKED)),
    };
    record(failure, r);
    barrier.wait(); // all forces are in
    let r = match shared.read() {
        Ok(sh) => kick_phase(model, classes, &sh, work, t),
        Err(_) => Err((KICK_KEYS, WORKER_PANICKED)),
    };
    record(failure, r);
    barrier.wait(); // every block is kicked
    between();
    barrier.wait(); // worker 0 has checked the step and moved the wall
    if commit.load(Ordering::Acquire) {
        let r = match shared.read() {
            Ok(sh) => drift_phase(model, &sh, work, t),
            Err(_) => Err(WORKER_PANICKED),
        };
        // A drift cannot fail but for a poisoned lock, i.e. a panicked worker.
        record(failure, r.map_err(|e| (usize::MAX, e)));
    }
    barrier.wait(); // every block has moved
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
    // From here on every kick phase leaves the sums zero; a failed step ends the call.
    let kick_blocks = threads * BLOCKS_PER_WORKER;
    for sc in parts.scratch.iter_mut() {
        sc.sums.reset(np, model.damped());
        sc.touched
            .resize_with(kick_blocks.div_ceil(64), Default::default);
        sc.kicked.resize_with(BLOCKS_PER_WORKER, Default::default);
        sc.found.resize_with(BLOCKS_PER_WORKER, Default::default);
        *sc.moved.get_mut() = false;
    }
    let shared = RwLock::new(Shared {
        positions: SharedVectors::new(parts.positions),
        velocities: SharedVectors::new(parts.velocities),
        wall: &mut *parts.wall,
        neighbors: &mut *parts.neighbors,
        force_blocks: Vec::new(),
        footprints: Footprints::default(),
    });
    let work = Work {
        scratch: parts.scratch,
        kick_blocks: equal_ranges(np, kick_blocks),
        force: Segments::new(threads),
        kick: Segments::new(threads),
        drift: Segments::new(threads),
        search: Segments::new(threads),
    };
    let barrier = SpinBarrier::new(threads);
    let stop = AtomicBool::new(false);
    // Set by worker 0 before the drift phase: the step succeeded, commit it.
    let commit = AtomicBool::new(false);
    // Set by worker 0 before the step: the list is rebuilt first (the particles are binned).
    let rebuilding = AtomicBool::new(false);
    // Set by worker 0 after a rebuild's search phase: the new list is in, go on with the step.
    let listed = AtomicBool::new(false);
    let failures: Vec<Failure> = (0..threads).map(|_| Mutex::new(None)).collect();
    let outcome = thread::scope(|s| {
        for t in 1..threads {
            let (shared, work, barrier, stop, commit, failure) =
                (&shared, &work, &barrier, &stop, &commit, &failures[t]);
            let (rebuilding, listed) = (&rebuilding, &listed);
            s.spawn(move || loop {
                barrier.wait(); // worker 0 has prepared the step
                if stop.load(Ordering::Acquire) {
                    break;
                }
                if rebuilding.load(Ordering::Acquire) {
                    let r = match shared.read() {
                        Ok(sh) => rebuild::search_phase(model, classes, &sh, work, t),
                        Err(_) => Err(WORKER_PANICKED),
                    };
                    record(failure, r.map_err(|e| (0, e)));
                    barrier.wait(); // every block is searched
                    barrier.wait(); // worker 0 has put the list together
                    if !listed.load(Ordering::Acquire) {
                        continue;
                    }
                }
                worker_step(
                    model,
                    classes,
                    shared,
                    work,
                    barrier,
                    failure,
                    commit,
                    || {},
                    t,
                );
            });
        }
        let mut done = 0u64;
        let mut last = Ok(StepReport::default());
        while done < n {
            let prepared = (|| -> Result<bool, Error> {
                let mut sh = shared.write().map_err(|_| WORKER_PANICKED)?;
                let sh = &mut *sh;
                apply_moves(sh, work.scratch);
                if sh.neighbors.state().valid() {
                    if sh.force_blocks.is_empty() {
                        split_work(sh, np, threads, kick_blocks);
                    }
                    return Ok(false);
                }
                sh.neighbors.bin(model, classes, &sh.positions)?;
                Ok(true)
            })();
            let rebuilt = match prepared {
                Ok(r) => r,
                Err(e) => {
                    last = Err(e);
                    break;
                }
            };
            for segments in [&work.force, &work.kick, &work.drift, &work.search] {
                segments.refill();
            }
            rebuilding.store(rebuilt, Ordering::Release);
            // No early return from here to the step's last barrier (or, in a rebuild, to the
            // barrier after the list is put together): the workers must not be left waiting.
            barrier.wait();
            if rebuilt {
                let r = match shared.read() {
                    Ok(sh) => rebuild::search_phase(model, classes, &sh, &work, 0),
                    Err(_) => Err(WORKER_PANICKED),
                };
                record(&failures[0], r.map_err(|e| (0, e)));
                barrier.wait();
                let installed = match (first_failure(&failures), shared.write()) {
                    (Some(e), _) => Err(e),
                    (None, Err(_)) => Err(WORKER_PANICKED),
                    (None, Ok(mut sh)) => rebuild::install(&mut sh, &work).map(|()| {
                        split_work(&mut sh, np, threads, kick_blocks);
                    }),
                };
                listed.store(installed.is_ok(), Ordering::Release);
                barrier.wait();
                if let Err(e) = installed {
                    last = Err(e);
                    break;
                }
            }
            let mut report = Err(WORKER_PANICKED);
            worker_step(
                model,
                classes,
                &shared,
                &work,
                &barrier,
                &failures[0],
                &commit,
                || {
                    report = match first_failure(&failures) {
                        Some(e) => Err(e),
                        None => match shared.write() {
                            Ok(mut sh) => finish_step(model, &mut sh, work.scratch),
                            Err(_) => Err(WORKER_PANICKED),
                        },
                    };
                    commit.store(report.is_ok(), Ordering::Release);
                },
                0,
            );
            // A drift phase's failure (a panicked worker) surfaces after the step.
            if let Some(e) = first_failure(&failures) {
                report = Err(e);
            }
            match report {
                Ok(r) => {
                    done += 1;
                    last = Ok(StepReport { rebuilt, ..r });
                }
                Err(e) => {
                    last = Err(e);
                    break;
                }
            }
        }
        stop.store(true, Ordering::Release);
        barrier.wait();
        // The last step's moves, which no next step has looked at.
        if let Ok(mut sh) = shared.write() {
            apply_moves(&mut sh, work.scratch);
        }
        (done, last)
    });
    if let Ok(sh) = shared.into_inner() {
        sh.positions.copy_to(parts.positions);
        sh.velocities.copy_to(parts.velocities);
    }
    outcome
}
