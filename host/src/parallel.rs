//! One step on several threads, bit-identical to [`polypack_core::step()`].
//!
//! Particles are split into equal index ranges. Each thread adds the forces of its range into
//! a buffer of its own (a pair's force also lands on its partner, wherever it is); the buffers
//! are then summed per particle in parallel. Integer addition is associative, so the sums, and
//! everything after them, are the same bits for any number of threads. Kicks and drifts are
//! per particle and split by range.

use polypack_core::error::Error;
use polypack_core::{
    accumulate_forces, drift_particles, drift_wall, kick_velocities, kick_wall, ClassMap, Length,
    Model, NeighborList, Speed, StepReport, TopWall,
};
use std::thread;

/// Per-thread force and dashpot accumulators.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    forces: Vec<[i64; 3]>,
    damp: Vec<i64>,
}

/// Work per particle in units of list entries, besides its list entries (wall checks, loop).
const PARTICLE_COST: u64 = 2;

/// Splits particles into `parts` ranges of about equal work. A pair is owned by its
/// lower-index (or smaller) particle, so low indices own more of the half list: equal index
/// ranges would leave the first thread with most of the work.
fn ranges(offsets: &[u32], n: usize, parts: usize) -> Vec<std::ops::Range<usize>> {
    let cost = |i: usize| u64::from(offsets[i]) + PARTICLE_COST * i as u64;
    let total = cost(n);
    let mut bounds = vec![0usize];
    for t in 1..parts {
        let target = total * t as u64 / parts as u64;
        // Binary search for the first index whose prefix cost reaches the target.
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

/// Everything a parallel step touches.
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
    /// One scratch per thread.
    pub scratch: &'s mut [Scratch],
}

/// One step with `parts.scratch.len()` threads. On error the state is unchanged.
pub fn step<C: ClassMap + Sync>(
    model: &Model,
    classes: &C,
    parts: &mut Parts<'_, '_>,
) -> Result<StepReport, Error> {
    let n = parts.positions.len();
    let rebuilt = parts.neighbors.ensure(model, classes, parts.positions)?;
    let threads = parts.scratch.len().max(1);
    let damped = model.damped();
    let split = ranges(parts.neighbors.offsets(), n, threads);
    let (positions, velocities, wall, neighbors) = (
        &*parts.positions,
        &*parts.velocities,
        &*parts.wall,
        &*parts.neighbors,
    );

    // Phase 1: each thread accumulates its range into its own buffers.
    let partial: Vec<Result<(i64, i64), Error>> = thread::scope(|s| {
        let handles: Vec<_> = parts
            .scratch
            .iter_mut()
            .zip(split.iter().cloned())
            .map(|(sc, range)| {
                s.spawn(move || {
                    sc.forces.clear();
                    sc.forces.resize(n, [0; 3]);
                    sc.damp.clear();
                    sc.damp.resize(if damped { n } else { 0 }, 0);
                    accumulate_forces(
                        model,
                        classes,
                        positions,
                        velocities,
                        wall,
                        neighbors,
                        range,
                        &mut sc.forces,
                        &mut sc.damp,
                    )
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join().unwrap_or(Err(Error::Overflow {
                    quantity: "worker thread",
                    particle: usize::MAX,
                }))
            })
            .collect()
    });
    let (mut wall_f, mut wall_b) = (0i64, 0i64);
    for r in partial {
        let (f, b) = r?;
        wall_f = wall_f.checked_add(f).ok_or(Error::Overflow {
            quantity: "wall force",
            particle: usize::MAX,
        })?;
        wall_b = wall_b.checked_add(b).ok_or(Error::Overflow {
            quantity: "wall damping",
            particle: usize::MAX,
        })?;
    }

    // Phase 2: per chunk, sum the buffers.
    let scratch = &*parts.scratch;
    let chunk = n.div_ceil(threads).max(1);
    let kicked: Vec<Result<(), Error>> = thread::scope(|s| {
        let handles: Vec<_> = parts
            .forces
            .chunks_mut(chunk)
            .zip({
                let mut d: Vec<Option<&mut [i64]>> =
                    parts.damp.chunks_mut(chunk).map(Some).collect();
                d.resize_with(n.div_ceil(chunk), || None);
                d
            })
            .enumerate()
            .map(|(t, (f, d))| {
                s.spawn(move || -> Result<(), Error> {
                    let first = t * chunk;
                    for (k, fk) in f.iter_mut().enumerate() {
                        let mut sum = [0i64; 3];
                        for sc in scratch {
                            for a in 0..3 {
                                sum[a] = sum[a].checked_add(sc.forces[first + k][a]).ok_or(
                                    Error::Overflow {
                                        quantity: "force sum",
                                        particle: first + k,
                                    },
                                )?;
                            }
                        }
                        *fk = sum;
                    }
                    if let Some(d) = d {
                        for (k, dk) in d.iter_mut().enumerate() {
                            let mut sum = 0i64;
                            for sc in scratch {
                                sum =
                                    sum.checked_add(sc.damp[first + k]).ok_or(Error::Overflow {
                                        quantity: "damping sum",
                                        particle: first + k,
                                    })?;
                            }
                            *dk = sum;
                        }
                    }
                    Ok(())
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join().unwrap_or(Err(Error::Overflow {
                    quantity: "worker thread",
                    particle: usize::MAX,
                }))
            })
            .collect()
    });
    for r in kicked {
        r?;
    }
    // The kick reads the whole damp buffer by particle index, so it runs after the reduction.
    let (forces, damp) = (&mut *parts.forces, &*parts.damp);
    let kicked: Vec<Result<(), Error>> = thread::scope(|s| {
        let handles: Vec<_> = forces
            .chunks_mut(chunk)
            .enumerate()
            .map(|(t, f)| {
                s.spawn(move || kick_velocities(model, classes, t * chunk, f, damp, velocities))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join().unwrap_or(Err(Error::Overflow {
                    quantity: "worker thread",
                    particle: usize::MAX,
                }))
            })
            .collect()
    });
    for r in kicked {
        r?;
    }
    let vw = kick_wall(model, parts.wall, wall_f, wall_b)?;

    // Phase 3: commit.
    let reference = parts.neighbors.reference();
    let forces = &*parts.forces;
    let moved: bool = thread::scope(|s| {
        let handles: Vec<_> = parts
            .velocities
            .chunks_mut(chunk)
            .zip(parts.positions.chunks_mut(chunk))
            .enumerate()
            .map(|(t, (v, x))| {
                let first = t * chunk;
                let end = (first + chunk).min(n);
                s.spawn(move || {
                    drift_particles(model, &forces[first..end], v, x, &reference[first..end])
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or(true))
            .fold(false, |a, b| a | b)
    });
    if moved {
        parts.neighbors.invalidate();
    }
    drift_wall(model, parts.wall, vw);
    Ok(StepReport {
        rebuilt,
        wall_contact_force: wall_f,
    })
}
