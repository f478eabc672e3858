//! One FIRE iteration ([`polypack_core::fire`]) on worker `t`, the same bits as the core's
//! one-thread iteration. Its phases, separated by barriers:
//! 1. forces, as in a dynamic step;
//! 2. sums: for each kick block a worker takes, every worker's force sums over the block
//!    into the block's buffer, and the block's FIRE sums (step 1; exact integers, so the
//!    blocks add up to the bits of one pass over all particles);
//! 3. worker 0 adds the blocks' sums and the wall's, tests for a relaxed state, decides the
//!    move (step 2) and kicks the wall;
//! 4. kick: each block's new velocities into its buffer (the state is only read);
//! 5. worker 0 checks the kicks, moves the wall and commits the FIRE state;
//! 6. drift: each block's new velocities and positions, in place.
//!
//! Everything fallible comes before the drift, so a failed iteration leaves the state and the
//! FIRE state as they were.

use super::phases::{drift_blocks, force_phase, gather, Chunk, Kicked};
use super::work_sharing::Segments;
use super::{first_failure, record, Crew, Iteration, KICK_KEYS, WORKER_PANICKED};
use crate::engine::step_error::StepError;
use polypack_core::error::{Body, Error};
use polypack_core::fire::{
    decide_moves, drift_particles, drift_wall, kick_particles, kick_wall, particle_sums, wall_sums,
    FireMove,
};
use polypack_core::{ClassMap, Fire, FireModel, FireReport, FireSums, Model, Speed};
use std::sync::atomic::Ordering;
use std::sync::{Mutex, RwLock};

/// A FIRE iteration under `fm`, and the FIRE state the iterations of one call carry on.
pub(super) struct FireIteration<'f> {
    fm: &'f FireModel,
    /// Whether a relaxed state ends the call (the restart test steps on without it).
    test: bool,
    /// The state of the last completed iteration.
    fire: Mutex<Fire>,
    /// This iteration's move, from worker 0's decision to the drift phase: none when the
    /// state is relaxed or the iteration failed.
    moves: RwLock<Option<Moves>>,
}

/// What worker 0 decided for an iteration.
#[derive(Clone, Copy)]
struct Moves {
    particles: FireMove,
    wall: FireMove,
    /// The wall's new speed.
    wall_speed: Speed,
    /// The FIRE state once the iteration completes.
    next: Fire,
}

impl<'f> FireIteration<'f> {
    /// Iterations under `fm` from the FIRE state `fire`.
    pub(super) fn new(fm: &'f FireModel, fire: Fire, test: bool) -> Self {
        FireIteration {
            fm,
            test,
            fire: Mutex::new(fire),
            moves: RwLock::new(None),
        }
    }

    /// The FIRE state of the last completed iteration.
    pub(super) fn into_fire(self) -> Fire {
        match self.fire.into_inner() {
            Ok(f) => f,
            Err(poisoned) => poisoned.into_inner(),
        }
    }

    /// The move of this iteration, if it moves.
    fn moves(&self) -> Option<Moves> {
        self.moves.read().ok().and_then(|m| *m)
    }

    /// Phase 2 for worker `t`.
    fn sums_phase<C: ClassMap>(
        &self,
        model: &Model,
        classes: &C,
        crew: &Crew<'_, '_, '_>,
        t: usize,
    ) -> Result<(), (usize, StepError)> {
        each_block(crew, &crew.work.sums, t, |b, k, velocities| {
            gather(model, &crew.work, b, k)?;
            // SAFETY: the sums phase writes none of the state (only the block buffers).
            #[allow(unsafe_code)]
            let v = unsafe { velocities.as_plain() };
            k.fire_sums = particle_sums(self.fm, classes, k.first, &k.new_v, v)?;
            Ok(())
        })
    }

    /// Phase 3, on worker 0: the sums of the whole state, the relaxed test and the move.
    fn decide(&self, model: &Model, crew: &Crew<'_, '_, '_>) -> Result<FireSums, StepError> {
        if let Some(e) = first_failure(&crew.failures) {
            return Err(e);
        }
        let sh = crew.shared.read().map_err(|_| WORKER_PANICKED)?;
        let overflow = |quantity| {
            StepError::Core(Error::Overflow {
                quantity,
                body: Body::TopWall,
            })
        };
        let mut contact = 0i64;
        for sc in crew.work.scratch {
            let (f, _) = *sc.wall.lock().map_err(|_| WORKER_PANICKED)?;
            contact = contact.checked_add(f).ok_or(overflow("wall force"))?;
        }
        let net = contact
            .checked_sub(model.wall_load().to_bits())
            .ok_or(overflow("wall force"))?;
        let mut particles = FireSums::default();
        for b in 0..crew.work.kick_blocks.len() {
            particles = particles.plus(crew.work.kicked(b)?.fire_sums)?;
        }
        let wall = wall_sums(self.fm, sh.wall, net)?;
        let sums = particles.plus(wall)?;
        if self.test && sums.over == 0 {
            return Ok(sums);
        }
        let mut next = *self.fire.lock().map_err(|_| WORKER_PANICKED)?;
        let (mv, wall_mv) = decide_moves(self.fm, &mut next, &particles, &wall, &sums);
        let wall_speed = kick_wall(model, self.fm, &wall_mv, sh.wall, net)?;
        *self.moves.write().map_err(|_| WORKER_PANICKED)? = Some(Moves {
            particles: mv,
            wall: wall_mv,
            wall_speed,
            next,
        });
        Ok(sums)
    }

    /// Phase 4 for worker `t`.
    fn kick_phase<C: ClassMap>(
        &self,
        model: &Model,
        classes: &C,
        crew: &Crew<'_, '_, '_>,
        mv: &FireMove,
        t: usize,
    ) -> Result<(), (usize, StepError)> {
        each_block(crew, &crew.work.kick, t, |_, k, velocities| {
            // SAFETY: the kick phase writes none of the state (only the block buffers).
            #[allow(unsafe_code)]
            let v = unsafe { velocities.as_plain() };
            kick_particles(model, self.fm, mv, classes, k.first, &mut k.new_v, v)
        })
    }

    /// Phase 5, on worker 0: the kicks' failures, then the wall's move and the FIRE state.
    fn commit(&self, model: &Model, crew: &Crew<'_, '_, '_>, m: &Moves) -> Result<(), StepError> {
        if let Some(e) = first_failure(&crew.failures) {
            return Err(e);
        }
        let mut sh = crew.shared.write().map_err(|_| WORKER_PANICKED)?;
        drift_wall(model, &m.wall, sh.wall, m.wall_speed);
        *self.fire.lock().map_err(|_| WORKER_PANICKED)? = m.next;
        Ok(())
    }

    /// Phase 6 for worker `t`.
    fn drift_phase(&self, model: &Model, crew: &Crew<'_, '_, '_>, mv: &FireMove, t: usize) {
        let r = match crew.shared.read() {
            Ok(sh) => drift_blocks(&sh, &crew.work, t, |new_v, v, x, reference| {
                drift_particles(model, mv, new_v, v, x, reference)
            }),
            Err(_) => Err(WORKER_PANICKED),
        };
        // A drift cannot fail but for a poisoned lock, i.e. a panicked worker.
        record(&crew.failures[t], r.map_err(|e| (usize::MAX, e)));
    }

    /// Worker `t`'s iteration; worker 0 runs `decided` after the sums phase and `kicked`
    /// after the kick phase. Every worker passes the same six barriers whatever fails.
    fn steps<C: ClassMap>(
        &self,
        model: &Model,
        classes: &C,
        crew: &Crew<'_, '_, '_>,
        t: usize,
        decided: impl FnOnce(),
        kicked: impl FnOnce(),
    ) {
        let (barrier, failure) = (&crew.barrier, &crew.failures[t]);
        let r = match crew.shared.read() {
            Ok(sh) => force_phase(model, classes, &sh, &crew.work, t),
            Err(_) => Err((0, WORKER_PANICKED)),
        };
        record(failure, r);
        barrier.wait(); // all forces are in
        record(failure, self.sums_phase(model, classes, crew, t));
        barrier.wait(); // every block's sums are in
        decided();
        barrier.wait(); // worker 0 has decided the move
        let moves = self.moves();
        if let Some(m) = moves {
            record(
                failure,
                self.kick_phase(model, classes, crew, &m.particles, t),
            );
        }
        barrier.wait(); // every block is kicked
        kicked();
        barrier.wait(); // worker 0 has checked the kicks and moved the wall
        if let Some(m) = moves.filter(|_| crew.commit.load(Ordering::Acquire)) {
            self.drift_phase(model, crew, &m.particles, t);
        }
        barrier.wait(); // every block has moved
    }
}

/// For each kick block of `segments` worker `t` takes, `f(block, its buffer, its
/// velocities)`; an error is keyed by its block.
fn each_block(
    crew: &Crew<'_, '_, '_>,
    segments: &Segments,
    t: usize,
    mut f: impl FnMut(usize, &mut Kicked, &Chunk<'_, Speed>) -> Result<(), Error>,
) -> Result<(), (usize, StepError)> {
    let sh = crew
        .shared
        .read()
        .map_err(|_| (KICK_KEYS, WORKER_PANICKED))?;
    let work = &crew.work;
    for b in segments.taken_by(t) {
        let range = work.kick_blocks[b].clone();
        let mut k = work.kicked(b).map_err(|e| (KICK_KEYS + b, e))?;
        k.first = range.start;
        f(b, &mut k, &sh.velocities.chunk(range))
            .map_err(|e| (KICK_KEYS + b, StepError::Core(e)))?;
    }
    Ok(())
}

impl Iteration for FireIteration<'_> {
    type Report = FireReport;

    fn worker<C: ClassMap>(&self, model: &Model, classes: &C, crew: &Crew<'_, '_, '_>, t: usize) {
        self.steps(model, classes, crew, t, || {}, || {});
    }

    fn lead<C: ClassMap>(
        &self,
        model: &Model,
        classes: &C,
        crew: &Crew<'_, '_, '_>,
        rebuilt: bool,
    ) -> Result<FireReport, StepError> {
        let mut decided = Err(WORKER_PANICKED);
        let mut committed = Ok(());
        self.steps(
            model,
            classes,
            crew,
            0,
            || {
                // `decide` sets the move last, once nothing can fail.
                if let Ok(mut m) = self.moves.write() {
                    *m = None;
                }
                decided = self.decide(model, crew);
            },
            || {
                committed = match self.moves() {
                    Some(m) => self.commit(model, crew, &m),
                    None => Ok(()),
                };
                crew.commit.store(
                    committed.is_ok() && self.moves().is_some(),
                    Ordering::Release,
                );
            },
        );
        let sums = decided?;
        committed?;
        // A drift phase's failure (a panicked worker) surfaces after the iteration.
        if let Some(e) = first_failure(&crew.failures) {
            return Err(e);
        }
        Ok(FireReport {
            rebuilt,
            sums,
            relaxed: self.moves().is_none(),
        })
    }

    fn ends(report: &FireReport) -> bool {
        report.relaxed
    }
}
