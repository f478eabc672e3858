//! Stepping on several threads, bit-identical to [`polypack_core::step()`].
//!
//! A step has three parallel phases, separated by barriers:
//! 1. forces: particles are split into 16 blocks per worker (`BLOCKS_PER_WORKER`) of equal
//!    half-list work. Each worker adds the forces of the blocks of its own index range, from the
//!    front, into buffers of its own (a pair's force also lands on its partner, wherever it
//!    is); a worker done with its own range takes blocks from the back of the others' ranges.
//!    Taking work, rather than a fixed range per worker, keeps both cores busy to the end of
//!    the phase when a contact costs several list entries or a core is briefly taken by other
//!    work; keeping each worker on its own range from step to step keeps its part of the state
//!    in its core's cache (handing blocks out in turn made the 2-thread step no faster than
//!    one). Which worker adds which block never changes the bits;
//! 2. kick: particles are split into equal chunks; each worker sums the force buffers of all
//!    workers over its chunk and kicks the chunk's velocities into a buffer of its own (the
//!    state is only read, so a step that fails here leaves it as it was);
//! 3. drift: once worker 0 has checked the step and moved the wall, each worker writes its
//!    chunk's new velocities and positions in place, into the shared arrays
//!    ([`crate::shared_vectors`]), so the chunk stays in its core's cache.
//!
//! Between steps worker 0 rebuilds the neighbour list when a particle moved far. Integer
//! addition is associative, so the sums, and everything after them, are the same bits for
//! any number of threads. Workers live for one [`run`] call (spawning a thread costs ~0.4 ms
//! here, more than a step of 3000 spheres) and meet at a spinning barrier (a sleeping one
//! costs tens of microseconds per wake-up).

use crate::shared_vectors::SharedVectors;
use crate::spin_barrier::SpinBarrier;
use polypack_core::error::Error;
use polypack_core::{
    accumulate_forces, drift_particles, drift_wall, kick_velocities, kick_wall, ClassMap, Length,
    Model, NeighborList, Speed, StepReport, TopWall, Vectors,
};
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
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

/// What one worker computes for its chunk in the kick phase, and whether a particle of the
/// chunk moved far in the drift phase.
#[derive(Debug, Clone, Default)]
struct Update {
    new_v: Vec<[i64; 3]>,
    damp: Vec<i64>,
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

/// Force blocks per worker: enough that the last block claimed is a small part of a phase,
/// few enough that claiming (one atomic add) costs nothing.
const BLOCKS_PER_WORKER: usize = 16;

/// Splits particles into `parts` ranges of about equal work. A pair is owned by one of its
/// particles (the smaller, or the lower id), so list lengths vary from particle to particle
/// and from place to place (small particles own their pairs with large ones): equal index
/// ranges would not be equal work.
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

/// The state as the workers see it. The particles' arrays are written chunk by chunk, each by
/// its worker, in the drift phase; the rest by worker 0 only while the others wait.
struct Shared<'s, 'l> {
    positions: SharedVectors<Length>,
    velocities: SharedVectors<Speed>,
    wall: &'s mut TopWall,
    neighbors: &'s mut NeighborList<'l>,
    /// The force blocks of this step.
    blocks: Vec<Range<usize>>,
}

/// Where a worker failed: force blocks come first in particle order, then update chunks, so the
/// smallest key is the error a single thread would have met first.
type Failure = Mutex<Option<(usize, Error)>>;

const WORKER_PANICKED: Error = Error::Overflow {
    quantity: "worker thread",
    particle: usize::MAX,
};

fn sum_overflow(quantity: &'static str, particle: usize) -> Error {
    Error::Overflow { quantity, particle }
}

/// The blocks of one worker's range not yet taken: `front..back`, packed in one atomic so the
/// owner (from the front) and the others (from the back) never take the same block.
#[derive(Debug, Default)]
struct Segment(AtomicU64);

impl Segment {
    fn reset(&self, blocks: Range<usize>) {
        self.0.store(
            ((blocks.start as u64) << 32) | blocks.end as u64,
            Ordering::Relaxed,
        );
    }

    /// Takes the first block (`from_front`) or the last one, if any is left.
    fn take(&self, from_front: bool) -> Option<usize> {
        let mut now = self.0.load(Ordering::Relaxed);
        loop {
            let (front, back) = (now >> 32, now & 0xffff_ffff);
            if front >= back {
                return None;
            }
            let (taken, next) = if from_front {
                (front, ((front + 1) << 32) | back)
            } else {
                (back - 1, (front << 32) | (back - 1))
            };
            match self
                .0
                .compare_exchange_weak(now, next, Ordering::Relaxed, Ordering::Relaxed)
            {
                Ok(_) => return Some(taken as usize),
                Err(seen) => now = seen,
            }
        }
    }
}

/// Phase 1 for worker `t`: takes blocks (its own segment's from the front, then the others'
/// from the back) until none is left and adds their forces into its own sums. On error, the
/// index of the block it failed in.
fn force_phase<C: ClassMap>(
    model: &Model,
    classes: &C,
    sh: &Shared<'_, '_>,
    sums: &RwLock<Sums>,
    segments: &[Segment],
    t: usize,
) -> Result<(), (usize, Error)> {
    let np = sh.positions.count();
    let mut s = sums.write().map_err(|_| (0, WORKER_PANICKED))?;
    let s = &mut *s;
    // `fill` on a buffer already long enough is a memset; `resize` after `clear` wrote
    // element by element.
    s.forces.resize(np, [0; 3]);
    s.forces.as_flattened_mut().fill(0);
    s.damp.resize(if model.damped() { np } else { 0 }, 0);
    s.damp.fill(0);
    let mut taken = 0;
    let mut segment = t;
    s.wall = accumulate_forces(
        model,
        classes,
        &sh.positions,
        &sh.velocities,
        sh.wall,
        sh.neighbors,
        || loop {
            if let Some(b) = segments[segment].take(segment == t) {
                taken = b;
                return sh.blocks.get(b).cloned();
            }
            segment = (segment + 1) % segments.len();
            if segment == t {
                return None;
            }
        },
        &mut s.forces,
        &mut s.damp,
    )
    .map_err(|e| (taken, e))?;
    Ok(())
}

/// Phase 2 for worker `t`: sums every worker's forces over its chunk and kicks the chunk's
/// velocities into its own buffer. The state is only read, so a failed step leaves it as it
/// was.
fn kick_phase<C: ClassMap>(
    model: &Model,
    classes: &C,
    sh: &Shared<'_, '_>,
    scratch: &[Scratch],
    chunk: Range<usize>,
    t: usize,
) -> Result<(), Error> {
    let mut u = scratch[t].update.lock().map_err(|_| WORKER_PANICKED)?;
    let u = &mut *u;
    let damp_chunk = if model.damped() { chunk.clone() } else { 0..0 };
    for (w, sc) in scratch.iter().enumerate() {
        let s = sc.sums.read().map_err(|_| WORKER_PANICKED)?;
        let (forces, damp) = (&s.forces[chunk.clone()], &s.damp[damp_chunk.clone()]);
        if w == 0 {
            u.new_v.clear();
            u.new_v.extend_from_slice(forces);
            u.damp.clear();
            u.damp.extend_from_slice(damp);
            continue;
        }
        for (k, (acc, f)) in u.new_v.iter_mut().zip(forces).enumerate() {
            for a in 0..3 {
                acc[a] = acc[a]
                    .checked_add(f[a])
                    .ok_or(sum_overflow("force sum", chunk.start + k))?;
            }
        }
        for (k, (acc, d)) in u.damp.iter_mut().zip(damp).enumerate() {
            *acc = acc
                .checked_add(*d)
                .ok_or(sum_overflow("damping sum", chunk.start + k))?;
        }
    }
    kick_velocities(
        model,
        classes,
        chunk.start,
        &mut u.new_v,
        &u.damp,
        &sh.velocities.chunk(chunk),
    )
}

/// Phase 3 for worker `t`, once the step is known to succeed: commits the chunk's new
/// velocities and moves its particles, in place.
fn drift_phase(model: &Model, sh: &Shared<'_, '_>, scratch: &Scratch, chunk: Range<usize>) {
    if let Ok(mut u) = scratch.update.lock() {
        let u = &mut *u;
        u.moved = drift_particles(
            model,
            &u.new_v,
            &mut sh.velocities.chunk(chunk.clone()),
            &mut sh.positions.chunk(chunk.clone()),
            &sh.neighbors.reference()[chunk],
        );
    }
}

/// Marks the list for a rebuild if a particle moved far in the last drift phase.
fn apply_moves(sh: &mut Shared<'_, '_>, scratch: &[Scratch]) -> Result<(), Error> {
    for sc in scratch {
        let mut u = sc.update.lock().map_err(|_| WORKER_PANICKED)?;
        if std::mem::take(&mut u.moved) {
            sh.neighbors.invalidate();
        }
    }
    Ok(())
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
        let s = sc.sums.read().map_err(|_| WORKER_PANICKED)?;
        wall_f = wall_f
            .checked_add(s.wall.0)
            .ok_or(sum_overflow("wall force", usize::MAX))?;
        wall_b = wall_b
            .checked_add(s.wall.1)
            .ok_or(sum_overflow("wall damping", usize::MAX))?;
    }
    let vw = kick_wall(model, sh.wall, wall_f, wall_b)?;
    drift_wall(model, sh.wall, vw);
    Ok(StepReport {
        rebuilt: false,
        wall_contact_force: wall_f,
    })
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
        positions: SharedVectors::new(parts.positions),
        velocities: SharedVectors::new(parts.velocities),
        wall: &mut *parts.wall,
        neighbors: &mut *parts.neighbors,
        blocks: Vec::new(),
    });
    let segments: Vec<Segment> = (0..threads).map(|_| Segment::default()).collect();
    let scratch: &[Scratch] = parts.scratch;
    let barrier = SpinBarrier::new(threads);
    let stop = AtomicBool::new(false);
    // Set by worker 0 before the drift phase: the step succeeded, commit it.
    let commit = AtomicBool::new(false);
    let failures: Vec<Failure> = (0..threads).map(|_| Mutex::new(None)).collect();
    // Kick errors rank after every force block, in chunk (particle) order.
    let kick_key = |t: usize| usize::MAX / 2 + t;
    let outcome = thread::scope(|s| {
        for t in 1..threads {
            let (shared, barrier, stop, commit, failure, chunk, segments) = (
                &shared,
                &barrier,
                &stop,
                &commit,
                &failures[t],
                chunks[t].clone(),
                &segments,
            );
            s.spawn(move || loop {
                barrier.wait(); // worker 0 has prepared the step
                if stop.load(Ordering::Acquire) {
                    break;
                }
                let r = match shared.read() {
                    Ok(sh) => force_phase(model, classes, &sh, &scratch[t].sums, segments, t),
                    Err(_) => Err((0, WORKER_PANICKED)),
                };
                record(failure, r);
                barrier.wait(); // all forces are in
                let r = match shared.read() {
                    Ok(sh) => kick_phase(model, classes, &sh, scratch, chunk.clone(), t),
                    Err(_) => Err(WORKER_PANICKED),
                };
                let r = r.map_err(|e| (kick_key(t), e));
                record(failure, r);
                barrier.wait(); // all chunks are kicked
                barrier.wait(); // worker 0 has checked the step and moved the wall
                if commit.load(Ordering::Acquire) {
                    if let Ok(sh) = shared.read() {
                        drift_phase(model, &sh, &scratch[t], chunk.clone());
                    }
                }
                barrier.wait(); // every chunk has moved
            });
        }
        let mut done = 0u64;
        let mut last = Ok(StepReport::default());
        while done < n {
            let outcome = (|| -> Result<StepReport, Error> {
                let rebuilt = {
                    let mut sh = shared.write().map_err(|_| WORKER_PANICKED)?;
                    let sh = &mut *sh;
                    apply_moves(sh, scratch)?;
                    let rebuilt = sh.neighbors.ensure(model, classes, &sh.positions)?;
                    // The blocks split the list's entries, which change only in a rebuild.
                    if rebuilt || sh.blocks.is_empty() {
                        sh.blocks =
                            force_ranges(sh.neighbors.offsets(), np, threads * BLOCKS_PER_WORKER);
                    }
                    for (t, seg) in segments.iter().enumerate() {
                        seg.reset(t * BLOCKS_PER_WORKER..(t + 1) * BLOCKS_PER_WORKER);
                    }
                    rebuilt
                };
                // No early return from here to the last barrier: the workers must not be
                // left waiting.
                barrier.wait();
                let r = match shared.read() {
                    Ok(sh) => force_phase(model, classes, &sh, &scratch[0].sums, &segments, 0),
                    Err(_) => Err((0, WORKER_PANICKED)),
                };
                record(&failures[0], r);
                barrier.wait();
                let r = match shared.read() {
                    Ok(sh) => kick_phase(model, classes, &sh, scratch, chunks[0].clone(), 0),
                    Err(_) => Err(WORKER_PANICKED),
                };
                let r = r.map_err(|e| (kick_key(0), e));
                record(&failures[0], r);
                barrier.wait();
                let report = match first_failure(&failures) {
                    Some(e) => Err(e),
                    None => match shared.write() {
                        Ok(mut sh) => finish_step(model, &mut sh, scratch),
                        Err(_) => Err(WORKER_PANICKED),
                    },
                };
                commit.store(report.is_ok(), Ordering::Release);
                barrier.wait();
                if report.is_ok() {
                    if let Ok(sh) = shared.read() {
                        drift_phase(model, &sh, &scratch[0], chunks[0].clone());
                    }
                }
                barrier.wait();
                report.map(|r| StepReport { rebuilt, ..r })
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
        // The last step's moves, which no next step has looked at.
        let moves = match shared.write() {
            Ok(mut sh) => apply_moves(&mut sh, scratch),
            Err(_) => Err(WORKER_PANICKED),
        };
        match (moves, last) {
            (Err(e), Ok(_)) => (done, Err(e)),
            (_, last) => (done, last),
        }
    });
    if let Ok(sh) = shared.into_inner() {
        sh.positions.copy_to(parts.positions);
        sh.velocities.copy_to(parts.velocities);
    }
    outcome
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Owners taking from the front and thieves from the back, all at once, hand out every
    /// block exactly once.
    #[test]
    fn segments_hand_out_every_block_exactly_once() {
        const WORKERS: usize = 4;
        const PER: usize = 1000;
        let segments: Vec<Segment> = (0..WORKERS).map(|_| Segment::default()).collect();
        for (t, s) in segments.iter().enumerate() {
            s.reset(t * PER..(t + 1) * PER);
        }
        let taken: Vec<Vec<usize>> = thread::scope(|scope| {
            let handles: Vec<_> = (0..WORKERS)
                .map(|t| {
                    let segments = &segments;
                    scope.spawn(move || {
                        let mut mine = Vec::new();
                        for k in 0..WORKERS {
                            let seg = (t + k) % WORKERS;
                            while let Some(b) = segments[seg].take(k == 0) {
                                mine.push(b);
                            }
                        }
                        mine
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("worker"))
                .collect()
        });
        let mut all: Vec<usize> = taken.concat();
        all.sort_unstable();
        assert_eq!(all, (0..WORKERS * PER).collect::<Vec<_>>());
    }

    /// Blocks of equal cost: each holds about the same number of list entries.
    #[test]
    fn force_blocks_cover_the_particles_in_order_with_equal_cost() {
        // Particle i owns 10 - i / 10 entries: low indices own more, as in a half list.
        let mut offsets = vec![0u32];
        for i in 0..100u32 {
            offsets.push(offsets[i as usize] + 10 - i / 10);
        }
        let blocks = force_ranges(&offsets, 100, 4);
        assert_eq!(blocks.first().map(|b| b.start), Some(0));
        assert_eq!(blocks.last().map(|b| b.end), Some(100));
        assert!(blocks.windows(2).all(|w| w[0].end == w[1].start));
        let total = cost_of(&offsets, 0..100);
        for b in &blocks {
            let c = cost_of(&offsets, b.clone());
            assert!(c.abs_diff(total / 4) <= 12, "{b:?} costs {c} of {total}");
        }
    }

    fn cost_of(offsets: &[u32], r: Range<usize>) -> u64 {
        let cost = |i: usize| u64::from(offsets[i]) + PARTICLE_COST * i as u64;
        cost(r.end) - cost(r.start)
    }
}
