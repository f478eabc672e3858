//! The force kernel by blocks of list entries: the separations of a block of particles'
//! entries first, then their contact tests, overlap series and forces on [`crate::lanes`],
//! then the forces' sums in list order. The same bits, and the same first
//! error, as the entry-by-entry kernel ([`super::forces_range`]): an entry the lanes do not
//! take goes through that kernel's own code.

use super::forces::{Particle, WallSums};
use crate::classes::ClassMap;
use crate::error::Error;
use crate::image::{self, listed_separation};
use crate::lanes::{classify, Block, BLOCK};
use crate::model::{Model, MAX_CLASSES};
use crate::neighbor::NeighborList;
use crate::state::TopWall;
use crate::sums::ForceSums;
use crate::units::{Length, Speed};
use crate::vectors::Vectors;

/// Particles from which the first pass also prefetches each partner's sums, ahead of the
/// forces' pass that adds to them: in a system this large a partner's sums are mostly out
/// of the cache; in a smaller one the hints gain nothing measurable (`docs/performance.md`).
const TOUCH_FROM: usize = 1 << 16;

/// Particles from which each block first prefetches the positions (and, when damped, the
/// velocities) of the partners of the particles up to [`AHEAD`] places on: from about here a
/// system's state no longer fits the last-level cache, and a partner's first load, the
/// kernel's largest stall, goes to memory. Below it the hints cost more than they save
/// (at 125,000 particles 0.87× the rate; `docs/performance.md`).
const PREFETCH_FROM: usize = 1 << 18;

/// How far ahead of a block's first particle the partners are prefetched: with about 13
/// particles to a block, each particle's partners 11 to 24 particles before their use, far
/// enough for a load from memory to arrive, near enough that the line is still in the cache
/// (per particle, 3, 6 and 12 ahead gave the same rate). Once per block, so that the inner
/// loop is the same code as without it.
const AHEAD: usize = 24;

/// Prefetches the positions (and, when damped, the velocities) of particle `i`'s partners (a
/// hint: nothing changes).
#[inline(always)]
fn prefetch_partners<P, V, const DAMPED: bool>(
    neighbors: &NeighborList<'_>,
    pos: &P,
    vel: &V,
    i: usize,
) where
    P: Vectors<Length> + ?Sized,
    V: Vectors<Speed> + ?Sized,
{
    for &e in neighbors.neighbors(i) {
        let j = image::partner(e);
        pos.touch(j);
        if DAMPED {
            vel.touch(j);
        }
    }
}

/// [`super::forces_range`] by blocks.
#[allow(clippy::too_many_arguments)]
pub(super) fn forces_blocked<C, P, V, S, const DAMPED: bool>(
    model: &Model,
    classes: &C,
    pos: &P,
    vel: &V,
    wall: &TopWall,
    neighbors: &NeighborList<'_>,
    range: core::ops::Range<usize>,
    sums: &mut S,
) -> Result<(i64, i64), Error>
where
    C: ClassMap,
    P: Vectors<Length> + ?Sized,
    V: Vectors<Speed> + ?Sized,
    S: ForceSums + ?Sized,
{
    let mut walls = WallSums::default();
    let mut block = Block::default();
    let single = model.n_classes == 1;
    let touch = pos.count() >= TOUCH_FROM;
    let far = pos.count() >= PREFETCH_FROM;
    // Particles below this have had their partners prefetched.
    let mut hinted = range.start;
    let mut i = range.start;
    while i < range.end {
        // Whole particles' entries, as many as the block holds.
        let first = i;
        if far {
            let to = (first + AHEAD).min(range.end);
            while hinted < to {
                prefetch_partners::<P, V, DAMPED>(neighbors, pos, vel, hinted);
                hinted += 1;
            }
        }
        let mut n = 0;
        while i < range.end {
            let entries = neighbors.neighbors(i);
            if n + entries.len() > BLOCK {
                break;
            }
            let xi = pos.at(i);
            let vi = if DAMPED { vel.at(i) } else { [Speed::ZERO; 3] };
            let ci = classes.class_of(i);
            for &e in entries {
                let j = image::partner(e);
                let d = listed_separation(&xi, &pos.at(j), model.image_shift[image::code(e)]);
                for axis in 0..3 {
                    block.d[axis][n] = d[axis];
                }
                if DAMPED {
                    // Loaded with the positions: the loads of a block's partners overlap.
                    // |v| is below the speed limit, 2^61: the difference fits.
                    let vj = vel.at(j);
                    for axis in 0..3 {
                        block.v[axis][n] = vj[axis].to_bits() - vi[axis].to_bits();
                    }
                }
                block.j[n] = j as u32;
                if touch {
                    sums.touch(j);
                }
                if !single {
                    block.pair[n] = (ci * MAX_CLASSES + classes.class_of(j)) as u32;
                }
                n += 1;
            }
            i += 1;
        }
        if i == first {
            // A list longer than a block: entry by entry.
            let mut p = Particle::<DAMPED>::new(classes, pos, vel, i);
            for &e in neighbors.neighbors(i) {
                p.add_entry(model, classes, pos, vel, e, sums)?;
            }
            p.finish(model, wall, &mut walls, sums)?;
            i += 1;
            continue;
        }
        classify::<DAMPED>(&model.lane_laws, &mut block, n, single, model.lanes);
        // The forces: each owner's entries that push or are the one-entry path's, in list
        // order (the bits of its slots).
        let marked = block.push | block.scalar;
        let mut start = 0;
        for owner in first..i {
            let entries = neighbors.neighbors(owner);
            let mut p = Particle::<DAMPED>::new(classes, pos, vel, owner);
            let len = entries.len();
            let mut bits = if len == 0 {
                0
            } else {
                (marked >> start) & (u64::MAX >> (BLOCK - len))
            };
            while bits != 0 {
                let t = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let k = start + t;
                if block.push >> k & 1 != 0 {
                    let j = block.j[k] as usize;
                    if DAMPED {
                        let cj = if single {
                            0
                        } else {
                            block.pair[k] as usize % MAX_CLASSES
                        };
                        p.add_damp(model, j, cj, sums)?;
                    }
                    let f = [block.f[0][k], block.f[1][k], block.f[2][k]];
                    p.add_force(j, f, sums)?;
                } else {
                    p.add_entry(model, classes, pos, vel, entries[t], sums)?;
                }
            }
            p.finish(model, wall, &mut walls, sums)?;
            start += len;
        }
    }
    Ok((walls.force, walls.damp))
}
