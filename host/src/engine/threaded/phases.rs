//! One step's phases on worker `t` (see the module above for what each does and why), and
//! worker 0's check of the step between the kick and the drift phase.

use super::{
    first_failure, record, Crew, Iteration, Scratch, Shared, Work, KICK_KEYS, WORKER_PANICKED,
};
use crate::engine::step_error::StepError;
use crate::engine::threaded::work_sharing::mask_bit;
use polypack_core::error::{Body, Error};
use polypack_core::{
    accumulate_forces, drift_particles, drift_wall, kick_velocities, kick_wall, ClassMap, Model,
    StepReport,
};
use std::sync::atomic::Ordering;

/// A dynamic step ([`polypack_core::step()`]).
pub(super) struct DynamicStep;

impl Iteration for DynamicStep {
    type Report = StepReport;

    fn worker<C: ClassMap>(&self, model: &Model, classes: &C, crew: &Crew<'_, '_, '_>, t: usize) {
        worker_step(model, classes, crew, || {}, t);
    }

    fn lead<C: ClassMap>(
        &self,
        model: &Model,
        classes: &C,
        crew: &Crew<'_, '_, '_>,
        rebuilt: bool,
    ) -> Result<StepReport, StepError> {
        let mut report = Err(WORKER_PANICKED);
        worker_step(
            model,
            classes,
            crew,
            || {
                report = match first_failure(&crew.failures) {
                    Some(e) => Err(e),
                    None => match crew.shared.write() {
                        Ok(mut sh) => finish_step(model, &mut sh, crew.work.scratch),
                        Err(_) => Err(WORKER_PANICKED),
                    },
                };
                crew.commit.store(report.is_ok(), Ordering::Release);
            },
            0,
        );
        // A drift phase's failure (a panicked worker) surfaces after the step.
        if let Some(e) = first_failure(&crew.failures) {
            report = Err(e);
        }
        report.map(|r| StepReport { rebuilt, ..r })
    }

    fn ends(_: &StepReport) -> bool {
        false
    }
}

/// A kick block's new velocities and dashpot sums, from the kick phase to the drift phase.
#[derive(Debug, Clone, Default)]
pub(super) struct Kicked {
    pub(super) new_v: Vec<[i64; 3]>,
    pub(super) damp: Vec<i64>,
    /// FIRE: the block's sums (step 1), from the sums phase to worker 0.
    pub(super) fire_sums: polypack_core::FireSums,
    /// FIRE: the block's first particle.
    pub(super) first: usize,
}

fn sum_overflow(quantity: &'static str, body: Body) -> StepError {
    StepError::Core(Error::Overflow { quantity, body })
}

/// Phase 1 for worker `t`: adds the forces of the blocks it takes into its own sums (which
/// the last kick phase left zero). On error, the failure key of the block it failed in.
pub(super) fn force_phase<C: ClassMap>(
    model: &Model,
    classes: &C,
    sh: &Shared<'_, '_>,
    work: &Work<'_>,
    t: usize,
) -> Result<(), (usize, StepError)> {
    let touched = &work.scratch[t].touched;
    for w in touched {
        w.store(0, Ordering::Relaxed);
    }
    let mut taken = 0;
    let mut blocks = work.force.taken_by(t);
    let wall = accumulate_forces(
        model,
        classes,
        sh.positions,
        sh.velocities,
        sh.wall,
        sh.checked,
        sh.neighbors,
        || {
            let b = blocks.next()?;
            taken = b;
            for (w, m) in touched.iter().zip(sh.split.footprints.of(b)) {
                w.store(w.load(Ordering::Relaxed) | m, Ordering::Relaxed);
            }
            sh.split.force_blocks.get(b).cloned()
        },
        &mut work.scratch[t].sums.adder(),
    )
    .map_err(|e| (taken, StepError::Core(e)))?;
    *work.scratch[t]
        .wall
        .lock()
        .map_err(|_| (0, WORKER_PANICKED))? = wall;
    Ok(())
}

/// Takes every worker's sums over kick block `b` (where that worker added any) into the
/// block's buffer `k`, leaving them zero for the next step.
pub(super) fn gather(
    model: &Model,
    work: &Work<'_>,
    b: usize,
    k: &mut Kicked,
) -> Result<(), Error> {
    let range = work.kick_blocks[b].clone();
    k.new_v.resize(range.len(), [0; 3]);
    k.damp
        .resize(if model.damped() { range.len() } else { 0 }, 0);
    let mut first = true;
    for sc in work.scratch {
        let (word, bit) = mask_bit(b);
        if sc.touched[word].load(Ordering::Relaxed) & bit == 0 {
            continue;
        }
        sc.sums.take_forces(range.clone(), &mut k.new_v, first)?;
        sc.sums.take_damp(range.clone(), &mut k.damp, first)?;
        first = false;
    }
    if first {
        k.new_v.fill([0; 3]);
        k.damp.fill(0);
    }
    Ok(())
}

/// Phase 2 for worker `t`: for each block it takes, takes every worker's sums over the block
/// (where that worker added any) and kicks the block's velocities into the block's buffer.
pub(super) fn kick_phase<C: ClassMap>(
    model: &Model,
    classes: &C,
    sh: &Shared<'_, '_>,
    work: &Work<'_>,
    t: usize,
) -> Result<(), (usize, StepError)> {
    for b in work.kick.taken_by(t) {
        let fail = |e: Error| (KICK_KEYS + b, StepError::Core(e));
        let panicked = |e: StepError| (KICK_KEYS + b, e);
        let range = work.kick_blocks[b].clone();
        let mut k = work.kicked(b).map_err(panicked)?;
        let k = &mut *k;
        gather(model, work, b, k).map_err(fail)?;
        let velocities = sh.velocities.chunk(range.clone());
        // SAFETY: the kick phase writes none of the state (only the block buffers).
        #[allow(unsafe_code)]
        let v = unsafe { velocities.as_plain() };
        kick_velocities(model, classes, range.start, &mut k.new_v, &k.damp, v).map_err(fail)?;
    }
    Ok(())
}

/// Phase 3 for worker `t`, once the step is known to succeed: commits the new velocities of
/// the blocks it takes and moves their particles, in place.
pub(super) fn drift_phase(
    model: &Model,
    sh: &Shared<'_, '_>,
    work: &Work<'_>,
    t: usize,
) -> Result<(), StepError> {
    drift_blocks(sh, work, t, |new_v, v, x, reference| {
        drift_particles(model, new_v, v, x, reference)
    })
}

/// The velocities and positions of a drift block, in the shared arrays.
pub(super) type Chunk<'a, T> = crate::engine::threaded::shared_vectors::SharedChunk<'a, T>;

/// For each drift block worker `t` takes, `drift(new velocities, velocities, positions,
/// reference positions)` on the block's velocities and positions in the shared state, in
/// place, which moves the block and says whether a particle moved far.
pub(super) fn drift_blocks(
    sh: &Shared<'_, '_>,
    work: &Work<'_>,
    t: usize,
    drift: impl Fn(
        &[[i64; 3]],
        &mut [[polypack_core::Speed; 3]],
        &mut [[polypack_core::Length; 3]],
        &[[polypack_core::Length; 3]],
    ) -> bool,
) -> Result<(), StepError> {
    let mut moved = false;
    for b in work.drift.taken_by(t) {
        let range = work.kick_blocks[b].clone();
        let k = work.kicked(b)?;
        let (mut positions, mut velocities) = (
            sh.positions.chunk(range.clone()),
            sh.velocities.chunk(range.clone()),
        );
        // SAFETY: in the drift phase each block is taken by one worker (`Segments`), and no
        // thread reads another block's positions or velocities until the barrier after it.
        #[allow(unsafe_code)]
        let (x, v) = unsafe { (positions.as_plain_mut(), velocities.as_plain_mut()) };
        moved |= drift(&k.new_v, v, x, &sh.neighbors.reference()[range]);
    }
    work.scratch[t].moved.fetch_or(moved, Ordering::Relaxed);
    Ok(())
}

/// Marks the list for a rebuild if a particle moved far in the last drift phase.
pub(super) fn apply_moves(sh: &mut Shared<'_, '_>, scratch: &[Scratch]) {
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
) -> Result<StepReport, StepError> {
    let (mut wall_f, mut wall_b) = (0i64, 0i64);
    for sc in scratch {
        let (f, b) = *sc.wall.lock().map_err(|_| WORKER_PANICKED)?;
        wall_f = wall_f
            .checked_add(f)
            .ok_or(sum_overflow("wall force", Body::TopWall))?;
        wall_b = wall_b
            .checked_add(b)
            .ok_or(sum_overflow("wall damping", Body::TopWall))?;
    }
    let vw = kick_wall(
        model,
        sh.wall,
        polypack_core::Force::from_bits(wall_f),
        polypack_core::Ratio::from_bits(wall_b),
    )?;
    drift_wall(model, sh.wall, vw);
    Ok(StepReport {
        rebuilt: false,
        wall_contact_force: wall_f,
    })
}

/// The steady part of worker `t`'s step, after worker 0 has prepared it: the force and kick
/// phases, then (once worker 0 has checked the step and set `commit`) the drift phase.
/// Every worker passes the same four barriers whatever fails, so none is left waiting.
fn worker_step<C: ClassMap>(
    model: &Model,
    classes: &C,
    crew: &Crew<'_, '_, '_>,
    between: impl FnOnce(),
    t: usize,
) {
    let (shared, work, barrier, failure) =
        (&crew.shared, &crew.work, &crew.barrier, &crew.failures[t]);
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
    if crew.commit.load(Ordering::Acquire) {
        let r = match shared.read() {
            Ok(sh) => drift_phase(model, &sh, work, t),
            Err(_) => Err(WORKER_PANICKED),
        };
        // A drift cannot fail but for a poisoned lock, i.e. a panicked worker.
        record(failure, r.map_err(|e| (usize::MAX, e)));
    }
    barrier.wait(); // every block has moved
}
