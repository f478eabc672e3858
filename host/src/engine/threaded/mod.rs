//! Stepping on several threads, bit-identical to [`polypack_core::step()`] and to the core's
//! FIRE iterations (`fire_phases`, which reuses the force phase below).
//!
//! A step has three parallel phases, separated by barriers; each phase's work is cut into
//! [`BLOCKS_PER_WORKER`] blocks per worker and shared as [`crate::engine::threaded::work_sharing`] describes:
//! 1. forces: blocks of equal half-list work. Each worker adds the forces of the blocks it
//!    takes into sums of its own ([`crate::engine::threaded::shared_sums`]; a pair's force also lands on its
//!    partner, wherever it is). Which worker adds which block never changes the bits;
//! 2. kick: blocks of equal particle count. For each block it takes, a worker takes every
//!    worker's sums over the block (leaving them zero for the next step) and kicks the block's
//!    velocities into the block's buffer. The state is only read, so a step that fails here
//!    leaves it as it was;
//! 3. drift: once worker 0 has checked the step and moved the wall, each worker writes the new
//!    velocities and positions of the blocks it takes in place, into the shared arrays
//!    ([`crate::engine::threaded::shared_vectors`]), so a worker's blocks stay in its core's cache.
//!
//! Between steps worker 0 rebuilds the neighbour list when a particle moved far. Integer
//! addition is associative, so the sums, and everything after them, are the same bits for
//! any number of threads. Workers meet at a spinning barrier (a sleeping one costs tens of
//! microseconds per wake-up).
//!
//! The [`Engine`] keeps the worker threads (a `rayon-core` pool: spawning a thread costs
//! ~0.2 ms here, ~8 % of a 2-thread step of 27,000 spheres), its copy of the state, the
//! sums and the cut of the force work between calls. So a call of a few steps, as a bench or
//! a protocol checking often makes, costs little more than its steps: at 27,000 spheres
//! the 2-thread call's own cost went from ~1.4 ms to ~0.75 ms (`run(1)` against `run(20)`).

mod fire_phases;
mod phases;
mod rebuild;
pub mod shared_sums;
pub mod shared_vectors;
pub mod spin_barrier;
pub mod thread_share;
pub mod work_sharing;

use crate::engine::step_error::StepError;
use crate::engine::threaded::shared_sums::SharedSums;
use crate::engine::threaded::shared_vectors::SharedVectors;
use crate::engine::threaded::spin_barrier::SpinBarrier;
use crate::engine::threaded::work_sharing::{
    equal_ranges, force_ranges, Footprints, Segments, BLOCKS_PER_WORKER,
};
use fire_phases::FireIteration;
use phases::{apply_moves, DynamicStep, Kicked};
use polypack_core::{
    check_state, wrap_positions, Checked, ClassMap, Fire, FireModel, FireReport, Length, Model,
    NeighborList, Speed, StepReport, TopWall, Vectors,
};
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, RwLock};

/// The threaded step's buffers, kept between [`Engine::run`] calls: a call of a few steps
/// then neither allocates (fresh pages cost faults) nor recomputes what only a rebuild
/// changes, and each worker finds its part of the state in its core's cache.
#[derive(Debug)]
pub struct Engine {
    /// The threads of workers 1, 2, ..., started at the first call.
    pool: Option<rayon_core::ThreadPool>,
    /// One scratch per worker.
    scratch: Vec<Scratch>,
    /// The workers' copy of the particle centres.
    positions: SharedVectors<Length>,
    /// The workers' copy of the velocities.
    velocities: SharedVectors<Speed>,
    /// How the current neighbour list's force work is cut.
    split: Split,
    /// Particles and damping the sums are zero for: every successful step leaves them zero,
    /// so only a call after a failed one (or a new size) clears them.
    sums_zero_for: Option<(usize, bool)>,
}

impl Engine {
    /// An engine of `threads` workers (at least 2; one thread is the core's own step).
    pub fn new(threads: usize) -> Self {
        let threads = threads.max(2);
        Engine {
            pool: None,
            scratch: (0..threads)
                .map(|_| Scratch::new(threads * BLOCKS_PER_WORKER))
                .collect(),
            positions: SharedVectors::default(),
            velocities: SharedVectors::default(),
            split: Split::default(),
            sums_zero_for: None,
        }
    }

    /// Workers (the caller's thread among them).
    pub fn threads(&self) -> usize {
        self.scratch.len()
    }

    /// Bytes held by the buffers (the state copy, every worker's sums and block buffers).
    pub fn bytes(&self) -> usize {
        let scratch: usize = self
            .scratch
            .iter()
            .map(|sc| {
                let kicked: usize = sc
                    .kicked
                    .iter()
                    .filter_map(|k| k.lock().ok().map(|k| 24 * k.new_v.len() + 8 * k.damp.len()))
                    .sum();
                let found: usize = sc
                    .found
                    .iter()
                    .filter_map(|f| f.lock().ok().map(|f| f.bytes()))
                    .sum();
                sc.sums.bytes() + 8 * sc.touched.len() + kicked + found
            })
            .sum();
        24 * (self.positions.count() + self.velocities.count()) + scratch
    }
}

impl Clone for Engine {
    /// A fresh engine of as many workers: the buffers are scratch.
    fn clone(&self) -> Self {
        Engine::new(self.threads())
    }
}

/// The force blocks of a neighbour list and their footprints.
#[derive(Debug, Default)]
struct Split {
    /// The list they were made for: its build count and particle count.
    list: Option<(u64, usize)>,
    /// Ranges of about equal force work.
    force_blocks: Vec<Range<usize>>,
    /// Where each force block adds its sums.
    footprints: Footprints,
}

/// Per-worker buffers.
#[derive(Debug)]
struct Scratch {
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

impl Scratch {
    /// The buffers of a worker of an engine of `kick_blocks` kick blocks (sums sized at the
    /// first call).
    fn new(kick_blocks: usize) -> Self {
        Scratch {
            sums: SharedSums::default(),
            wall: Mutex::default(),
            touched: (0..kick_blocks.div_ceil(64))
                .map(|_| AtomicU64::new(0))
                .collect(),
            kicked: (0..BLOCKS_PER_WORKER).map(|_| Mutex::default()).collect(),
            found: (0..BLOCKS_PER_WORKER).map(|_| Mutex::default()).collect(),
            moved: AtomicBool::new(false),
        }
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
}

impl<'s, 'l> Parts<'s, 'l> {
    /// The parts of a core state and the list of its workspace.
    pub fn of(
        state: &'s mut polypack_core::State<'_>,
        neighbors: &'s mut NeighborList<'l>,
    ) -> Self {
        Parts {
            positions: &mut *state.positions,
            velocities: &mut *state.velocities,
            wall: &mut *state.wall,
            neighbors,
        }
    }
}

/// The state as the workers see it. The particles' arrays are written block by block in the
/// drift phase; the rest by worker 0 only while the others wait.
struct Shared<'s, 'l> {
    /// The proof that the state was checked when the call began.
    checked: Checked,
    positions: &'s SharedVectors<Length>,
    velocities: &'s SharedVectors<Speed>,
    wall: &'s mut TopWall,
    neighbors: &'s mut NeighborList<'l>,
    split: &'s mut Split,
}

/// What the workers share besides the state: the blocks of the kick, drift and search phases
/// and the segments every phase takes them from.
struct Work<'a> {
    scratch: &'a [Scratch],
    kick_blocks: Vec<Range<usize>>,
    force: Segments,
    /// A FIRE iteration's sums phase (its kick phase takes `kick`).
    sums: Segments,
    kick: Segments,
    drift: Segments,
    search: Segments,
}

impl Work<'_> {
    /// The buffer of kick block `b` (it lives in the scratch of the block's owner).
    fn kicked(&self, b: usize) -> Result<std::sync::MutexGuard<'_, Kicked>, StepError> {
        self.scratch[b / BLOCKS_PER_WORKER].kicked[b % BLOCKS_PER_WORKER]
            .lock()
            .map_err(|_| WORKER_PANICKED)
    }

    /// The list of search block `b` (in the scratch of the block's owner).
    fn found(&self, b: usize) -> Result<std::sync::MutexGuard<'_, rebuild::Found>, StepError> {
        self.scratch[b / BLOCKS_PER_WORKER].found[b % BLOCKS_PER_WORKER]
            .lock()
            .map_err(|_| WORKER_PANICKED)
    }
}

/// Where a worker failed: force blocks come first in particle order, then kick blocks
/// ([`KICK_KEYS`] on), so the smallest key is the error a single thread would have met first.
type Failure = Mutex<Option<(usize, StepError)>>;

/// The failure key of kick block 0.
const KICK_KEYS: usize = usize::MAX / 2;

const WORKER_PANICKED: StepError = StepError::WorkerPanicked;

/// Cuts the force work of the current (valid) list into `blocks` blocks (as many as the kick
/// blocks), unless it is cut already: the force blocks split the list's entries, which
/// change only in a rebuild.
fn split_work(sh: &mut Shared<'_, '_>, np: usize, blocks: usize) {
    let key = Some((sh.neighbors.state().builds(), np));
    if sh.split.list == key {
        return;
    }
    let list = &*sh.neighbors;
    let split = &mut *sh.split;
    split.force_blocks = force_ranges(list.offsets(), np, blocks);
    split.footprints = Footprints::new(&split.force_blocks, blocks, np, |i| list.neighbors(i));
    split.list = key;
}

/// Records a worker's error in its own slot, keeping the smallest key.
fn record(slot: &Failure, r: Result<(), (usize, StepError)>) {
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
fn first_failure(slots: &[Failure]) -> Option<StepError> {
    let mut first: Option<(usize, StepError)> = None;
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

/// What the workers do once the neighbour list is ready: a dynamic step or a FIRE iteration.
trait Iteration: Sync {
    /// What an iteration reports.
    type Report: Default;
    /// Worker `t > 0`'s part of one iteration (every worker passes the same barriers).
    fn worker<C: ClassMap>(&self, model: &Model, classes: &C, crew: &Crew<'_, '_, '_>, t: usize);
    /// Worker 0's part: its share of the work and the checks between the phases.
    fn lead<C: ClassMap>(
        &self,
        model: &Model,
        classes: &C,
        crew: &Crew<'_, '_, '_>,
        rebuilt: bool,
    ) -> Result<Self::Report, StepError>;
    /// Whether the call ends at this report without counting it (a relaxed state).
    fn ends(report: &Self::Report) -> bool;
}

impl Engine {
    /// Runs up to `n` steps on [`Engine::threads`] workers (the caller's thread among them).
    /// Returns the number of steps done and the last report or the first error (the state is
    /// that of the last completed step).
    pub fn run<C: ClassMap + Sync>(
        &mut self,
        model: &Model,
        classes: &C,
        parts: &mut Parts<'_, '_>,
        n: u64,
    ) -> (u64, Result<StepReport, StepError>) {
        self.call(model, classes, parts, n, &DynamicStep)
    }

    /// Runs up to `n` FIRE iterations under `fm` on the workers, or until every body is within
    /// its limit when `test`, the same bits as the core's one-thread iterations
    /// ([`polypack_core::Stepper::fire_step`]): the sums are exact integers, so no split
    /// changes them. Returns the iterations done and the last report or the first error;
    /// `fire` and the state are those of the last completed iteration.
    #[allow(clippy::too_many_arguments)]
    pub fn relax<C: ClassMap + Sync>(
        &mut self,
        model: &Model,
        classes: &C,
        fm: &FireModel,
        fire: &mut Fire,
        parts: &mut Parts<'_, '_>,
        n: u64,
        test: bool,
    ) -> (u64, Result<FireReport, StepError>) {
        let iteration = FireIteration::new(fm, *fire, test);
        let outcome = self.call(model, classes, parts, n, &iteration);
        *fire = iteration.into_fire();
        outcome
    }

    fn call<C: ClassMap + Sync, K: Iteration>(
        &mut self,
        model: &Model,
        classes: &C,
        parts: &mut Parts<'_, '_>,
        n: u64,
        kind: &K,
    ) -> (u64, Result<K::Report, StepError>) {
        let checked = match check_state(
            model,
            &parts.positions[..],
            &parts.velocities[..],
            parts.wall,
        ) {
            Ok(c) => c,
            Err(e) => return (0, Err(StepError::Core(e))),
        };
        let outcome = self.run_checked(model, classes, parts, n, checked, kind);
        // The steps leave positions unwrapped between list builds.
        parts
            .neighbors
            .wrap_into_box(model, &mut parts.positions[..]);
        outcome
    }

    fn run_checked<C: ClassMap + Sync, K: Iteration>(
        &mut self,
        model: &Model,
        classes: &C,
        parts: &mut Parts<'_, '_>,
        n: u64,
        checked: Checked,
        kind: &K,
    ) -> (u64, Result<K::Report, StepError>) {
        let threads = self.threads();
        let np = parts.positions.len();
        let kick_blocks = threads * BLOCKS_PER_WORKER;
        let sums_for = Some((np, model.damped()));
        for sc in &mut self.scratch {
            if self.sums_zero_for != sums_for {
                sc.sums.reset(np, model.damped());
            }
            *sc.moved.get_mut() = false;
        }
        self.positions.resize(np);
        self.velocities.resize(np);
        let kick_ranges = equal_ranges(np, kick_blocks);
        // A worker's own part is the union of its own kick blocks (both split `np` equally).
        let mut own = Vec::with_capacity(threads);
        let (mut x, mut v) = (&mut *parts.positions, &mut *parts.velocities);
        for range in equal_ranges(np, threads) {
            let (xt, xr) = std::mem::take(&mut x).split_at_mut(range.len());
            let (vt, vr) = std::mem::take(&mut v).split_at_mut(range.len());
            (x, v) = (xr, vr);
            own.push(Mutex::new(OwnPart {
                start: range.start,
                positions: xt,
                velocities: vt,
            }));
        }
        let crew = Crew {
            shared: RwLock::new(Shared {
                checked,
                positions: &self.positions,
                velocities: &self.velocities,
                wall: &mut *parts.wall,
                neighbors: &mut *parts.neighbors,
                split: &mut self.split,
            }),
            work: Work {
                scratch: &self.scratch,
                kick_blocks: kick_ranges,
                force: Segments::new(threads),
                sums: Segments::new(threads),
                kick: Segments::new(threads),
                drift: Segments::new(threads),
                search: Segments::new(threads),
            },
            barrier: SpinBarrier::new(threads),
            stop: AtomicBool::new(false),
            commit: AtomicBool::new(false),
            rebuilding: AtomicBool::new(false),
            listed: AtomicBool::new(false),
            failures: (0..threads).map(|_| Mutex::new(None)).collect(),
            own,
        };
        let pool = match self.pool.take() {
            Some(pool) => pool,
            None => match rayon_core::ThreadPoolBuilder::new()
                .num_threads(threads - 1)
                .thread_name(|k| format!("polypack-worker-{}", k + 1))
                .build()
            {
                Ok(pool) => pool,
                Err(e) => return (0, Err(StepError::ThreadsNotStarted(e.to_string()))),
            },
        };
        // Each helper holds a pool thread until the call ends, so the pool has one thread
        // per helper and nothing else runs on it.
        let outcome = pool.in_place_scope(|s| {
            for t in 1..threads {
                let crew = &crew;
                s.spawn(move |_| helper(model, classes, crew, t, kind));
            }
            lead(model, classes, &crew, n, kind)
        });
        self.pool = Some(pool);
        // Every successful step leaves the sums zero; a failed one may leave some behind.
        self.sums_zero_for = if outcome.1.is_ok() { sums_for } else { None };
        outcome
    }
}

/// A worker's own part of the caller's state: it copies it into the shared arrays when a
/// call starts and back when it ends, so the copies run in parallel and leave each part in
/// the cache of the core that steps it.
#[derive(Debug)]
struct OwnPart<'s> {
    start: usize,
    positions: &'s mut [[Length; 3]],
    velocities: &'s mut [[Speed; 3]],
}

/// Everything the workers share during one [`Engine::run`] call.
struct Crew<'a, 's, 'l> {
    shared: RwLock<Shared<'s, 'l>>,
    work: Work<'a>,
    barrier: SpinBarrier,
    /// Set by worker 0 at the end of the call.
    stop: AtomicBool,
    /// Set by worker 0 before the drift phase: the step succeeded, commit it.
    commit: AtomicBool,
    /// Set by worker 0 before the step: the list is rebuilt first (the particles are binned).
    rebuilding: AtomicBool,
    /// Set by worker 0 after a rebuild's search phase: the new list is in, go on with the step.
    listed: AtomicBool,
    /// One failure slot per worker.
    failures: Vec<Failure>,
    /// Each worker's own part of the caller's state.
    own: Vec<Mutex<OwnPart<'s>>>,
}

impl Crew<'_, '_, '_> {
    /// Copies worker `t`'s own part of the state into the shared arrays (`into_shared`) or
    /// back.
    fn copy_own(&self, t: usize, into_shared: bool) -> Result<(), StepError> {
        let mut part = self.own[t].lock().map_err(|_| WORKER_PANICKED)?;
        let part = &mut *part;
        let sh = self.shared.read().map_err(|_| WORKER_PANICKED)?;
        if into_shared {
            sh.positions.load(part.start, part.positions);
            sh.velocities.load(part.start, part.velocities);
        } else {
            sh.positions.copy_to(part.start, part.positions);
            sh.velocities.copy_to(part.start, part.velocities);
        }
        Ok(())
    }
}

/// Worker `t > 0` for one call: copies its part of the state in, then follows worker 0's
/// lead step by step, then copies its part out.
fn helper<C: ClassMap, K: Iteration>(
    model: &Model,
    classes: &C,
    crew: &Crew<'_, '_, '_>,
    t: usize,
    kind: &K,
) {
    let failure = &crew.failures[t];
    record(failure, crew.copy_own(t, true).map_err(|e| (0, e)));
    crew.barrier.wait(); // the state is in
    loop {
        crew.barrier.wait(); // worker 0 has prepared the step
        if crew.stop.load(Ordering::Acquire) {
            break;
        }
        if crew.rebuilding.load(Ordering::Acquire) {
            let r = match crew.shared.read() {
                Ok(sh) => rebuild::search_phase(model, classes, &sh, &crew.work, t),
                Err(_) => Err(WORKER_PANICKED),
            };
            record(failure, r.map_err(|e| (0, e)));
            crew.barrier.wait(); // every block is searched
            crew.barrier.wait(); // worker 0 has put the list together
            if !crew.listed.load(Ordering::Acquire) {
                continue;
            }
        }
        kind.worker(model, classes, crew, t);
    }
    // Nothing can fail after the last barrier but a poisoned lock, which worker 0 reports.
    let _ = crew.copy_own(t, false);
}

/// Worker 0 for one call: copies its part in, prepares and checks up to `n` steps (until one
/// [`Iteration::ends`] the call), rebuilds the list when due, then copies its part out and
/// takes the last step's moves.
fn lead<C: ClassMap, K: Iteration>(
    model: &Model,
    classes: &C,
    crew: &Crew<'_, '_, '_>,
    n: u64,
    kind: &K,
) -> (u64, Result<K::Report, StepError>) {
    let (shared, work, barrier, failures) =
        (&crew.shared, &crew.work, &crew.barrier, &crew.failures);
    let np = work.kick_blocks.last().map_or(0, |r| r.end);
    let kick_blocks = work.kick_blocks.len();
    record(&failures[0], crew.copy_own(0, true).map_err(|e| (0, e)));
    barrier.wait(); // the state is in
    let mut done = 0u64;
    let mut last = match first_failure(failures) {
        Some(e) => Err(e),
        None => Ok(K::Report::default()),
    };
    while done < n && last.is_ok() {
        let prepared = (|| -> Result<bool, StepError> {
            let mut sh = shared.write().map_err(|_| WORKER_PANICKED)?;
            let sh = &mut *sh;
            apply_moves(sh, work.scratch);
            if sh.neighbors.state().valid() {
                split_work(sh, np, kick_blocks);
                return Ok(false);
            }
            wrap_positions(model, &mut sh.positions.chunk(0..np));
            sh.neighbors.bin(model, classes, sh.positions)?;
            Ok(true)
        })();
        let rebuilt = match prepared {
            Ok(r) => r,
            Err(e) => {
                last = Err(e);
                break;
            }
        };
        for segments in [
            &work.force,
            &work.sums,
            &work.kick,
            &work.drift,
            &work.search,
        ] {
            segments.refill();
        }
        crew.rebuilding.store(rebuilt, Ordering::Release);
        // No early return from here to the step's last barrier (or, in a rebuild, to the
        // barrier after the list is put together): the workers must not be left waiting.
        barrier.wait();
        if rebuilt {
            let r = match shared.read() {
                Ok(sh) => rebuild::search_phase(model, classes, &sh, work, 0),
                Err(_) => Err(WORKER_PANICKED),
            };
            record(&failures[0], r.map_err(|e| (0, e)));
            barrier.wait();
            let installed = match (first_failure(failures), shared.write()) {
                (Some(e), _) => Err(e),
                (None, Err(_)) => Err(WORKER_PANICKED),
                (None, Ok(mut sh)) => rebuild::install(&mut sh, work).map(|()| {
                    split_work(&mut sh, np, kick_blocks);
                }),
            };
            crew.listed.store(installed.is_ok(), Ordering::Release);
            barrier.wait();
            if let Err(e) = installed {
                last = Err(e);
                break;
            }
        }
        match kind.lead(model, classes, crew, rebuilt) {
            Ok(r) if K::ends(&r) => {
                last = Ok(r);
                break;
            }
            Ok(r) => {
                done += 1;
                last = Ok(r);
            }
            Err(e) => last = Err(e),
        }
    }
    crew.stop.store(true, Ordering::Release);
    barrier.wait();
    let copied = crew.copy_own(0, false);
    // The last step's moves, which no next step has looked at.
    if let Ok(mut sh) = shared.write() {
        apply_moves(&mut sh, work.scratch);
    }
    match copied {
        Ok(()) => (done, last),
        Err(e) => (done, Err(e)),
    }
}
