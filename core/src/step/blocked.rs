//! The force kernel by blocks of list entries: the separations of a block of particles'
//! entries first, then their contact tests, overlap series and forces on [`crate::lanes`],
//! then the forces' sums in list order. The same bits as the entry-by-entry kernel
//! ([`super::forces_range`]), and the same first error but for a sum's overflow (whose
//! partial sums differ, as they do between thread counts): an entry the lanes do not take
//! goes through that kernel's own code.
//!
//! Each pass runs over the block's entries as one loop, not one loop per particle, whose
//! ends (after a varying, short count of entries) the CPU mispredicts: each slot records the
//! particle whose entry it holds, and the forces go straight into both particles' sums, or,
//! in a small system, into the partner's and into the particle's own share, added once
//! (integer sums: the order does not change them).

use super::forces::{Particle, WallSums};
use super::overflow;
use crate::classes::ClassMap;
use crate::error::Error;
use crate::image::{self, listed_separation};
use crate::lanes::{classify, Block, BLOCK, OWNER_FILL};
use crate::model::{Model, MAX_CLASSES};
use crate::neighbor::NeighborList;
use crate::state::TopWall;
use crate::sums::{checked_sum, ForceSums};
use crate::units::{Length, Speed};
use crate::vectors::Vectors;

/// Particles below which the forces' pass sums each particle's own share of its contacts
/// while its entries last and adds it once, rather than adding into its sums entry by entry,
/// each addition waiting on the store before it: 1.10× (FIRE, α = 1) at 3000 particles and
/// 1.05× at 12,000, but 0.90× at 27,000 (`docs/performance.md`).
const OWN_SUMS_BELOW: usize = 1 << 14;

/// [`super::forces_range`] by blocks.
#[allow(clippy::too_many_arguments)]
pub(super) fn forces_blocked<C, P, V, S, const DAMPED: bool, const LATER: bool>(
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
    let own_sums = pos.count() < OWN_SUMS_BELOW;
    let mut i = range.start;
    while i < range.end {
        // Whole particles' entries, as many as the block holds.
        let first = i;
        let n = fill_block(neighbors, &mut block, &mut i, range.end);
        if i == first {
            // A list longer than a block: entry by entry.
            let mut p = Particle::<DAMPED>::new(classes, pos, vel, i);
            for &e in neighbors.neighbors(i) {
                p.add_entry::<C, P, V, S, LATER>(model, classes, pos, vel, e, sums)?;
            }
            p.finish(model, wall, &mut walls, sums)?;
            i += 1;
            continue;
        }
        let entries = neighbors.span(first, i);
        separations::<C, P, V, DAMPED, LATER>(model, classes, pos, vel, entries, &mut block);
        classify::<DAMPED>(&model.lane_laws, &mut block, n, single, model.lanes);
        if block.scalar == 0 {
            // Only a sum's overflow can fail here, so the walls' errors after the block's
            // entries are still the first in the kernel's order.
            if own_sums {
                add_forces::<S, DAMPED, true>(model, &block, sums)?;
            } else {
                add_forces::<S, DAMPED, false>(model, &block, sums)?;
            }
            for owner in first..i {
                let p = Particle::<DAMPED>::new(classes, pos, vel, owner);
                p.finish_walls(model, wall, &mut walls, sums)?;
            }
        } else {
            add_forces_by_particle::<C, P, V, S, DAMPED, LATER>(
                model,
                classes,
                pos,
                vel,
                wall,
                neighbors,
                &block,
                first..i,
                &mut walls,
                sums,
            )?;
        }
    }
    Ok((walls.force, walls.damp))
}

/// Takes particles from `*i` on (below `end`) into `block` while their entries fit, and
/// writes each slot's particle; returns the entries taken. `*i` is left at the first particle
/// not taken (unmoved when its list alone is longer than a block).
#[inline(always)]
fn fill_block(neighbors: &NeighborList<'_>, block: &mut Block, i: &mut usize, end: usize) -> usize {
    let mut n = 0;
    while *i < end {
        let len = neighbors.neighbors(*i).len();
        if n + len > BLOCK {
            break;
        }
        // OWNER_FILL slots at once, whatever the list's length (the next particle's
        // overwrite the rest): no loop per particle for most lists.
        if len <= OWNER_FILL {
            block.owner[n..n + OWNER_FILL].copy_from_slice(&[*i as u32; OWNER_FILL]);
        } else {
            block.owner[n..n + len].fill(*i as u32);
        }
        n += len;
        *i += 1;
    }
    n
}

/// The first pass: the separations of the block's `entries` (and, when damped, the
/// velocity differences), their partners and, with several classes, their class pairs. Not
/// inlined: in a function of its own the loop keeps its pointers in registers rather than on
/// the stack (FIRE iterations 1.09×).
#[inline(never)]
fn separations<C, P, V, const DAMPED: bool, const LATER: bool>(
    model: &Model,
    classes: &C,
    pos: &P,
    vel: &V,
    entries: &[u32],
    block: &mut Block,
) where
    C: ClassMap,
    P: Vectors<Length> + ?Sized,
    V: Vectors<Speed> + ?Sized,
{
    let single = model.n_classes == 1;
    for (k, &e) in entries.iter().enumerate().take(BLOCK) {
        let i = block.owner[k] as usize;
        let j = image::partner(e);
        // The slot holds the pair as its owner sees it: a reversed pair's particles swapped,
        // with the shift from the partner's side.
        let (owner, partner) = if LATER && image::reversed(e) {
            (j, i)
        } else {
            (i, j)
        };
        let code = if LATER {
            image::sided_code(e)
        } else {
            image::code(e)
        };
        let d = listed_separation(&pos.at(owner), &pos.at(partner), model.image_shift[code]);
        for axis in 0..3 {
            block.d[axis][k] = d[axis];
        }
        if DAMPED {
            // Loaded with the positions: the loads of a block's partners overlap.
            // |v| is below the speed limit, 2^61: the difference fits.
            let (vi, vj) = (vel.at(owner), vel.at(partner));
            for axis in 0..3 {
                block.v[axis][k] = vj[axis].to_bits() - vi[axis].to_bits();
            }
        }
        if LATER {
            block.owner[k] = owner as u32;
        }
        block.j[k] = partner as u32;
        if !single {
            block.pair[k] =
                (classes.class_of(owner) * MAX_CLASSES + classes.class_of(partner)) as u32;
        }
    }
}

/// The last pass of a block the lanes took whole (no entry for the one-entry path): each
/// pushing contact's force (and, when damped, dashpot term) into both particles' sums; with
/// `OWN`, the owner's share summed over its entries (consecutive in the block) and added
/// once. The same sums either way (integers: the order does not change them). Not inlined,
/// as [`separations`].
#[inline(never)]
fn add_forces<S, const DAMPED: bool, const OWN: bool>(
    model: &Model,
    block: &Block,
    sums: &mut S,
) -> Result<(), Error>
where
    S: ForceSums + ?Sized,
{
    let single = model.n_classes == 1;
    let mut own = OwnShare::default();
    let mut bits = block.push;
    while bits != 0 {
        let k = bits.trailing_zeros() as usize;
        bits &= bits - 1;
        let (i, j) = (block.owner[k] as usize, block.j[k] as usize);
        if OWN && i != own.owner {
            own.add_to::<S, DAMPED>(sums)?;
            own = OwnShare {
                owner: i,
                ..OwnShare::default()
            };
        }
        if DAMPED {
            let pair = if single { 0 } else { block.pair[k] as usize };
            let b = model.damp_pair[pair / MAX_CLASSES][pair % MAX_CLASSES];
            if OWN {
                own.damp = checked_sum(own.damp, b, i)?;
            } else {
                sums.add_damp(i, b)?;
            }
            sums.add_damp(j, b)?;
        }
        let f = [block.f[0][k], block.f[1][k], block.f[2][k]];
        if OWN {
            for axis in 0..3 {
                own.force[axis] = own.force[axis]
                    .checked_sub(f[axis])
                    .ok_or(overflow("force sum", i))?;
            }
        } else {
            // −f, as the entry-by-entry kernel's `0 − f` into the particle's own sum.
            let mut minus = [0; 3];
            for axis in 0..3 {
                minus[axis] = 0i64.checked_sub(f[axis]).ok_or(overflow("force sum", i))?;
            }
            sums.add_force(i, minus)?;
        }
        sums.add_force(j, f)?;
    }
    if OWN {
        own.add_to::<S, DAMPED>(sums)?;
    }
    Ok(())
}

/// A particle's own share of its contacts in a block, summed over its entries.
struct OwnShare {
    /// The particle (`usize::MAX`: none yet).
    owner: usize,
    /// The sum of `−f` over its pushing contacts (raw Force).
    force: [i64; 3],
    /// The sum of its contacts' dashpot terms (damped kernels only).
    damp: i64,
}

impl Default for OwnShare {
    fn default() -> Self {
        OwnShare {
            owner: usize::MAX,
            force: [0; 3],
            damp: 0,
        }
    }
}

impl OwnShare {
    /// Adds the share into the particle's sums (nothing when there is no particle).
    #[inline(always)]
    fn add_to<S: ForceSums + ?Sized, const DAMPED: bool>(&self, sums: &mut S) -> Result<(), Error> {
        if self.owner == usize::MAX {
            return Ok(());
        }
        if DAMPED {
            sums.add_damp(self.owner, self.damp)?;
        }
        sums.add_force(self.owner, self.force)
    }
}

/// The last pass of a block with an entry for the one-entry path, particle by particle as
/// the entry-by-entry kernel goes, so that an error is that kernel's first: each particle's
/// entries that push or are the one-entry path's, in list order, then its walls.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn add_forces_by_particle<C, P, V, S, const DAMPED: bool, const LATER: bool>(
    model: &Model,
    classes: &C,
    pos: &P,
    vel: &V,
    wall: &TopWall,
    neighbors: &NeighborList<'_>,
    block: &Block,
    particles: core::ops::Range<usize>,
    walls: &mut WallSums,
    sums: &mut S,
) -> Result<(), Error>
where
    C: ClassMap,
    P: Vectors<Length> + ?Sized,
    V: Vectors<Speed> + ?Sized,
    S: ForceSums + ?Sized,
{
    let single = model.n_classes == 1;
    let marked = block.push | block.scalar;
    let mut start = 0;
    for owner in particles {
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
                // The slot holds the pair as its owner sees it (`separations`): for a
                // reversed pair the partner is the slot's owner, and the force on this
                // particle.
                let rev = LATER && block.owner[k] as usize != owner;
                let (j, cj) = if rev {
                    (
                        block.owner[k] as usize,
                        block.pair[k] as usize / MAX_CLASSES,
                    )
                } else {
                    (block.j[k] as usize, block.pair[k] as usize % MAX_CLASSES)
                };
                if DAMPED {
                    let cj = if single { 0 } else { cj };
                    p.add_damp(model, j, cj, sums)?;
                }
                let f = [block.f[0][k], block.f[1][k], block.f[2][k]];
                let f = checked_negated_if(rev, f).ok_or(overflow("contact force", j))?;
                p.add_force(j, f, sums)?;
            } else {
                p.add_entry::<C, P, V, S, LATER>(model, classes, pos, vel, entries[t], sums)?;
            }
        }
        p.finish(model, wall, walls, sums)?;
        start += len;
    }
    Ok(())
}

/// `v`, negated when `negate`, or `None` when a component negated leaves the range of an
/// i64. Without a branch on `negate`, which is as likely as not from entry to entry.
#[inline(always)]
fn checked_negated_if(negate: bool, v: [i64; 3]) -> Option<[i64; 3]> {
    let m = -i64::from(negate);
    let mut bad = false;
    let out = v.map(|x| {
        bad |= negate & (x == i64::MIN);
        x.wrapping_neg() & m | x & !m
    });
    (!bad).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::super::one_class_model;
    use crate::classes::Uniform;
    use crate::error::Error;
    use crate::model::{ForceKernel, Model};
    use crate::neighbor::{NeighborBuffers, NeighborList};
    use crate::state::{State, TopWall};
    use crate::step::{step, Workspace};
    use crate::test_rng::xorshift;
    use crate::units::{Length, Ratio, Speed};
    use std::vec;
    use std::vec::Vec;

    type Moved = (Vec<[Length; 3]>, Vec<[Speed; 3]>);

    /// Spheres of diameter 1 at random in a 20 × 20 × 6 slab, none closer than `closest` to
    /// another: overlaps of up to `1 − closest`, most of them past the overlap series, so that
    /// blocks go both ways; small random velocities.
    fn scene(seed: u64, n: usize, closest: Length) -> Moved {
        let mut rng = xorshift(seed);
        let side = Length::from_num(20).to_bits();
        let mut below = move |top: i64| (rng() % top as u64) as i64;
        let mut x: Vec<[i64; 3]> = Vec::new();
        let c2 = (closest.to_bits() as i128).pow(2);
        while x.len() < n {
            let z0 = Length::from_num(0.5).to_bits();
            let p = [
                below(side),
                below(side),
                z0 + below(Length::from_num(6).to_bits()),
            ];
            let near = x.iter().any(|q| {
                let d = [0, 1, 2].map(|a| {
                    let d = (p[a] - q[a]).abs();
                    (if a < 2 { d.min(side - d) } else { d }) as i128
                });
                d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < c2
            });
            if !near {
                x.push(p);
            }
        }
        let tenth = Speed::from_num(0.1).to_bits();
        let v = (0..n)
            .map(|_| [0; 3].map(|_: i32| Speed::from_bits(below(2 * tenth) - tenth)))
            .collect();
        (x.iter().map(|p| p.map(Length::from_bits)).collect(), v)
    }

    /// One step of `scene` with `kernel`: the moved state, or the step's error.
    fn one_step(model: &Model, kernel: ForceKernel, scene: &Moved) -> Result<Moved, Error> {
        let mut model = model.clone();
        model.set_force_kernel(kernel);
        let (mut x, mut v) = scene.clone();
        let n = x.len();
        let mut wall = TopWall {
            z: Length::from_num(7),
            vz: Speed::ZERO,
        };
        let (mut forces, mut damp) = (vec![[0i64; 3]; n], vec![0i64; n]);
        let mut cell_start = vec![0u32; model.grid_cells_needed(Length::from_num(8))];
        let (mut cell_items, mut cell_of) = (vec![0u32; n], vec![0u32; n]);
        let (mut list_start, mut list) = (vec![0u32; n + 1], vec![0u32; 64 * n]);
        let mut reference = vec![[Length::ZERO; 3]; n];
        let neighbors = NeighborList::new(NeighborBuffers {
            cell_start: &mut cell_start,
            cell_items: &mut cell_items,
            cell_of: &mut cell_of,
            list_start: &mut list_start,
            list: &mut list,
            reference: &mut reference,
            ids: &[],
        });
        let mut ws = Workspace {
            forces: &mut forces,
            damp: &mut damp,
            neighbors,
        };
        let mut state = State {
            positions: &mut x,
            velocities: &mut v,
            wall: &mut wall,
        };
        step(&model, &Uniform, &mut state, &mut ws)?;
        Ok((x, v))
    }

    /// A pair listed in the later particle's list, reversed, has its force computed from
    /// its owner's side, to the bit, by every kernel: two spheres placed so that a component
    /// of the force from the owner's side lies exactly halfway between two raw values, where
    /// rounding to nearest from the other side (the separation negated) gives a value one
    /// lower, step as when listed with their owner.
    #[test]
    fn a_reversed_pair_is_rounded_from_its_owners_side() {
        use crate::model::PairListing;
        let model = one_class_model(Ratio::ZERO);
        let law = &model.pair_law[0][0];
        // x · q ≡ 2^63 (mod 2^64), a tie of `round_product`, when their trailing zeros sum
        // to 63 (odd times odd is odd): x = 2^39 and q with 24 trailing zeros.
        let dx = 1i64 << 39;
        let s2 = model.contact2[0][0];
        let tie = (0..1_000_000u64).find_map(|k| {
            // Overlaps of about 1e-3 of the contact distance and deeper, in the series.
            let dz = (((s2 - (s2 >> 9)) - (dx as u128).pow(2)).isqrt() - k as u128) as i64;
            let r2 = (dx as u128).pow(2) + (dz as u128).pow(2);
            let q = law.series_q(r2)?;
            (q.trailing_zeros() + dx.trailing_zeros() == 63).then_some((dz, q))
        });
        let (dz, q) = tie.expect("a tied pair within the search");
        let owner_side = ((q as i128 * dx as i128 + (1 << 63)) >> 64) as i64;
        let other_side = ((q as i128 * -(dx as i128) + (1 << 63)) >> 64) as i64;
        assert_eq!(owner_side, -other_side + 1, "a tie");
        let at = |x: i64, z: i64| {
            let c = Length::from_num(5).to_bits();
            [c + x, c, c + z].map(Length::from_bits)
        };
        let scene: Moved = (vec![at(0, 0), at(dx, dz)], vec![[Speed::ZERO; 3]; 2]);
        let mut owner = model.clone();
        owner.set_pair_listing(PairListing::Owner);
        let want = one_step(&owner, ForceKernel::Entries, &scene).expect("steps");
        assert_ne!(want.1[1][0], Speed::ZERO, "the pair pushes");
        let mut later = model.clone();
        later.set_pair_listing(PairListing::Later);
        for kernel in [
            ForceKernel::Entries,
            ForceKernel::Blocks,
            ForceKernel::Lanes,
        ] {
            assert_eq!(
                one_step(&owner, kernel, &scene),
                Ok(want.clone()),
                "{kernel:?}"
            );
            assert_eq!(
                one_step(&later, kernel, &scene),
                Ok(want.clone()),
                "{kernel:?}"
            );
        }
    }

    /// By blocks, on the lanes or not, a step is entry by entry's to the bit, and where it
    /// fails, fails with the same error: over scenes whose blocks the lanes take whole and
    /// scenes whose blocks have entries for the one-entry path, with errors put in at random
    /// places (a pair closer than half its contact distance, a sphere below the floor).
    #[test]
    fn by_blocks_a_step_is_entry_by_entry_s() {
        let (mut whole, mut mixed, mut failed) = (0, 0, 0);
        for damping in [Ratio::ZERO, Ratio::from_num(0.5)] {
            let model = one_class_model(damping);
            for seed in 1..=8u64 {
                let apart = seed & 1 == 0;
                let closest = Length::from_num(if apart { 0.999 } else { 0.7 });
                let mut s = scene(seed, 1200, closest);
                let mut rng = xorshift(seed * 7919);
                // None in seeds 1–4, one in 5 and 6, three in 7 and 8.
                for _ in 0..[0, 0, 0, 0, 1, 1, 3, 3][seed as usize - 1] {
                    let k = (rng() % s.0.len() as u64) as usize;
                    if rng() & 1 == 0 {
                        s.0[k][2] = Length::from_num(-0.01);
                    } else {
                        let m = (k + 1 + (rng() % 50) as usize) % s.0.len();
                        let mut p = s.0[m];
                        p[0] = (p[0] + Length::from_num(0.3)) % Length::from_num(20);
                        s.0[k] = p;
                    }
                }
                let want = one_step(&model, ForceKernel::Entries, &s);
                for kernel in [ForceKernel::Blocks, ForceKernel::Lanes] {
                    assert_eq!(
                        one_step(&model, kernel, &s),
                        want,
                        "{kernel:?}, seed {seed}"
                    );
                }
                match (&want, apart) {
                    (Err(_), _) => failed += 1,
                    (Ok(_), false) => mixed += 1,
                    (Ok(_), true) => whole += 1,
                }
            }
        }
        assert_eq!((whole, mixed, failed), (4, 4, 8));
    }

    /// The forces' pass adds the same sums whether it sums each particle's own share first
    /// or adds entry by entry, and both are the plain sums of ±f (and the dashpot terms) over
    /// the pushing contacts, computed here one contact at a time.
    #[test]
    fn the_forces_pass_adds_plain_sums_either_way() {
        use super::{add_forces, Block, BLOCK};
        use crate::sums::SliceSums;
        let model = one_class_model(Ratio::from_num(0.5));
        let b = model.damp_pair[0][0];
        assert_ne!(b, 0);
        let n = 40;
        for seed in 1..=20u64 {
            let mut rng = xorshift(seed);
            let mut block = Block::default();
            // Runs of entries per particle, particles in order, some with none.
            let mut owner = 0u32;
            for k in 0..BLOCK {
                owner += rng().is_multiple_of(3) as u32;
                block.owner[k] = owner.min(n - 1);
                let j = (block.owner[k] + 1 + (rng() % (n as u64 - 1)) as u32) % n;
                block.j[k] = j;
                for axis in 0..3 {
                    block.f[axis][k] = (rng() % 2_000_001) as i64 - 1_000_000;
                }
            }
            block.push = rng() & rng();
            let mut want = (vec![[0i64; 3]; n as usize], vec![0i64; n as usize]);
            for k in (0..BLOCK).filter(|k| block.push >> k & 1 != 0) {
                let (i, j) = (block.owner[k] as usize, block.j[k] as usize);
                for axis in 0..3 {
                    want.0[i][axis] -= block.f[axis][k];
                    want.0[j][axis] += block.f[axis][k];
                }
                want.1[i] += b;
                want.1[j] += b;
            }
            let run = |own: bool| {
                let (mut forces, mut damp) = (vec![[0i64; 3]; n as usize], vec![0i64; n as usize]);
                let mut sums = SliceSums {
                    forces: &mut forces,
                    damp: &mut damp,
                };
                let done = if own {
                    add_forces::<_, true, true>(&model, &block, &mut sums)
                } else {
                    add_forces::<_, true, false>(&model, &block, &mut sums)
                };
                assert_eq!(done, Ok(()));
                (forces, damp)
            };
            assert_eq!(run(true), want, "seed {seed}");
            assert_eq!(run(false), want, "seed {seed}");
        }
    }
}
