//! The force half of a step: each particle's list entries, their contact forces and dashpot
//! terms, and the walls', summed into the caller's buffers.

use super::{add, blocked, overflow, Checked, Workspace, DASHPOT_SHIFT, ELASTIC_SHIFT, NONE};
use crate::classes::ClassMap;
use crate::contact_law;
use crate::error::{Body, Buffer, Error};
use crate::image::{self, listed_separation};
use crate::model::Model;
use crate::neighbor::NeighborList;
use crate::pair::norm2;
use crate::state::State;
use crate::sums::{ForceSums, SliceSums};
use crate::units::{mul_round, Speed};
use crate::vectors::Vectors;

/// The force half of a step or FIRE iteration on one thread: rebuilds the list if due and
/// puts every particle's force sum (and, when damped, dashpot sum) into the workspace.
/// Returns whether the list was rebuilt, and the top wall's contact force and dashpot sum.
pub(crate) fn forces_on_one_thread<C: ClassMap>(
    model: &Model,
    classes: &C,
    state: &mut State<'_>,
    ws: &mut Workspace<'_>,
    checked: Checked,
) -> Result<(bool, i64, i64), Error> {
    let n = state.positions.len();
    if state.velocities.len() != n || ws.forces.len() < n {
        return Err(Error::BufferTooSmall {
            buffer: Buffer::Particles,
            needed: n,
            provided: state.velocities.len().min(ws.forces.len()),
        });
    }
    if model.damped() && ws.damp.len() < n {
        return Err(Error::BufferTooSmall {
            buffer: Buffer::Particles,
            needed: n,
            provided: ws.damp.len(),
        });
    }
    let rebuilt = ws.neighbors.ensure(model, classes, state.positions)?;
    ws.forces[..n].fill([0; 3]);
    let damp = if model.damped() {
        ws.damp[..n].fill(0);
        &mut ws.damp[..n]
    } else {
        &mut []
    };
    let mut sums = SliceSums {
        forces: &mut ws.forces[..n],
        damp,
    };
    let (wall_f, wall_b) = accumulate_forces(
        model,
        classes,
        state.positions,
        state.velocities,
        state.wall,
        checked,
        &ws.neighbors,
        {
            let mut all = Some(0..n);
            move || all.take()
        },
        &mut sums,
    )?;
    Ok((rebuilt, wall_f, wall_b))
}

/// Adds the contact forces (and, when damped, the dashpot sums) of the particles in the ranges
/// `next_range` hands out, until it returns `None`, to `sums`, which cover all particles: a
/// pair's force also goes to its partner, which may lie outside the range. The caller zeroes
/// the sums. Sums are integer sums, so splitting the particles over any number
/// of ranges, taken in any order by any number of callers with buffers of their own (added
/// afterwards), gives the same bits. `checked` is the proof that the state is within the
/// kernel's bounds; on an error the range last handed out holds the particle it names.
/// Each range goes through the model's [`crate::ForceKernel`] (the same bits whichever).
/// Returns the contact force on the top wall and its dashpot sum.
#[allow(clippy::too_many_arguments)]
pub fn accumulate_forces<C, P, V, S>(
    model: &Model,
    classes: &C,
    positions: &P,
    velocities: &V,
    wall: &crate::state::TopWall,
    _checked: Checked,
    neighbors: &NeighborList<'_>,
    mut next_range: impl FnMut() -> Option<core::ops::Range<usize>>,
    sums: &mut S,
) -> Result<(i64, i64), Error>
where
    C: ClassMap,
    P: Vectors<crate::units::Length> + ?Sized,
    V: Vectors<Speed> + ?Sized,
    S: ForceSums + ?Sized,
{
    let n = positions.count();
    if sums.count() < n || velocities.count() < n || (model.damped() && sums.damp_count() < n) {
        return Err(Error::BufferTooSmall {
            buffer: Buffer::Particles,
            needed: n,
            provided: sums.count().min(velocities.count()),
        });
    }
    let (mut wall_f, mut wall_b) = (0i64, 0i64);
    while let Some(range) = next_range() {
        if range.end > n {
            return Err(Error::BufferTooSmall {
                buffer: Buffer::Particles,
                needed: range.end,
                provided: n,
            });
        }
        // A list without reversed pairs takes the kernels that do not look for them.
        let kernel = match (model.blocked, model.damped(), neighbors.state().later()) {
            (true, true, true) => blocked::forces_blocked::<C, P, V, S, true, true>,
            (true, true, false) => blocked::forces_blocked::<C, P, V, S, true, false>,
            (true, false, true) => blocked::forces_blocked::<C, P, V, S, false, true>,
            (true, false, false) => blocked::forces_blocked::<C, P, V, S, false, false>,
            (false, true, true) => forces_range::<C, P, V, S, true, true>,
            (false, true, false) => forces_range::<C, P, V, S, true, false>,
            (false, false, true) => forces_range::<C, P, V, S, false, true>,
            (false, false, false) => forces_range::<C, P, V, S, false, false>,
        };
        let (f, b) = kernel(
            model, classes, positions, velocities, wall, neighbors, range, sums,
        )?;
        wall_f = wall_f.checked_add(f).ok_or(overflow("wall force", NONE))?;
        wall_b = wall_b
            .checked_add(b)
            .ok_or(overflow("wall damping", NONE))?;
    }
    Ok((wall_f, wall_b))
}

/// The kernel of [`accumulate_forces`], monomorphised with and without the dashpot, and for
/// lists with and without reversed pairs ([`NeighborList`]'s `LATER`).
#[allow(clippy::too_many_arguments)]
fn forces_range<C, P, V, S, const DAMPED: bool, const LATER: bool>(
    model: &Model,
    classes: &C,
    pos: &P,
    vel: &V,
    wall: &crate::state::TopWall,
    neighbors: &NeighborList<'_>,
    range: core::ops::Range<usize>,
    sums: &mut S,
) -> Result<(i64, i64), Error>
where
    C: ClassMap,
    P: Vectors<crate::units::Length> + ?Sized,
    V: Vectors<Speed> + ?Sized,
    S: ForceSums + ?Sized,
{
    let mut walls = WallSums::default();
    for i in range {
        let mut p = Particle::<DAMPED>::new(classes, pos, vel, i);
        for &e in neighbors.neighbors(i) {
            p.add_entry::<C, P, V, S, LATER>(model, classes, pos, vel, e, sums)?;
        }
        p.finish(model, wall, &mut walls, sums)?;
    }
    Ok((walls.force, walls.damp))
}

/// The top wall's contact force and dashpot sum over the particles of a range.
#[derive(Debug, Default)]
pub(crate) struct WallSums {
    pub(crate) force: i64,
    pub(crate) damp: i64,
}

/// One particle's sums while the force kernel visits its list entries.
#[derive(Debug)]
pub(crate) struct Particle<const DAMPED: bool> {
    pub(crate) i: usize,
    pub(crate) ci: usize,
    pub(crate) xi: [crate::units::Length; 3],
    /// Its velocity (raw), zero when undamped.
    pub(crate) vi: [i64; 3],
    /// Force sum of its contacts (raw Force).
    pub(crate) fi: [i64; 3],
    /// Dashpot sum of its contacts (raw Q32.32).
    pub(crate) bi: i64,
}

impl<const DAMPED: bool> Particle<DAMPED> {
    #[inline(always)]
    pub(crate) fn new<C, P, V>(classes: &C, pos: &P, vel: &V, i: usize) -> Self
    where
        C: ClassMap,
        P: Vectors<crate::units::Length> + ?Sized,
        V: Vectors<Speed> + ?Sized,
    {
        Particle {
            i,
            ci: classes.class_of(i),
            xi: pos.at(i),
            vi: if DAMPED {
                vel.at(i).map(|v| v.to_bits())
            } else {
                [0; 3]
            },
            fi: [0; 3],
            bi: 0,
        }
    }

    /// Adds the force of list entry `e`, if its pair is in contact; `LATER`: from a list
    /// that may hold reversed pairs.
    #[inline(always)]
    pub(crate) fn add_entry<C, P, V, S, const LATER: bool>(
        &mut self,
        model: &Model,
        classes: &C,
        pos: &P,
        vel: &V,
        e: u32,
        sums: &mut S,
    ) -> Result<(), Error>
    where
        C: ClassMap,
        P: Vectors<crate::units::Length> + ?Sized,
        V: Vectors<Speed> + ?Sized,
        S: ForceSums + ?Sized,
    {
        let j = image::partner(e);
        let cj = classes.class_of(j);
        // A reversed pair's force is computed as its owner, the partner, computes it from
        // its own side: `r²` and `v·d` are the same from either side, and the force on `j`
        // is the force on this particle negated, rounded from that side
        // (`contact_law::contact_force`).
        let rev = LATER && image::reversed(e);
        let d = listed_separation(&self.xi, &pos.at(j), model.image_shift[image::code(e)]);
        let r2 = norm2(&d);
        let s2 = model.contact2[self.ci][cj];
        if r2 >= s2 {
            return Ok(());
        }
        // Errors name the pair's owner first; its class comes first in the pair's law.
        let (i, other, law) = if rev {
            (j, self.i, &model.pair_law[cj][self.ci])
        } else {
            (self.i, j, &model.pair_law[self.ci][cj])
        };
        // Past the series' range, the cold path; it refuses r < S/2, an overlap of more than
        // half the contact distance (within the range r is far above S/2).
        let q = match law.series_q(r2) {
            Some(q) => q,
            None => law.deep_q(r2).ok_or(Error::ExcessiveOverlap {
                i,
                with: Body::Particle(other),
            })?,
        };
        let mut dashpot = 0;
        if DAMPED {
            // |v| <= speed limit < 2^61, so differences fit an i64 and each product is a
            // single 64x64 multiply.
            let vj = vel.at(j);
            let dv: [i64; 3] = core::array::from_fn(|k| vj[k].to_bits() - self.vi[k]);
            let dot = contact_law::normal_speed(&dv, &d).ok_or(overflow("normal speed", i))?;
            dashpot = law.dashpot(dot, q).ok_or(overflow("dashpot force", i))?;
            if q as i128 <= dashpot {
                return Ok(());
            }
            self.add_damp(model, j, cj, sums)?;
        }
        let fv = if DAMPED {
            contact_law::contact_force(q, dashpot, &d, rev)
        } else {
            contact_law::undamped_force(q, &d, rev)
        };
        let fv = fv.ok_or(overflow("contact force", i))?;
        self.add_force(j, fv, sums)
    }

    /// Adds a pushing damped contact's dashpot term (with `j`, class `cj`) to both sums of
    /// the implicit divisor.
    #[inline(always)]
    pub(crate) fn add_damp<S: ForceSums + ?Sized>(
        &mut self,
        model: &Model,
        j: usize,
        cj: usize,
        sums: &mut S,
    ) -> Result<(), Error> {
        let b = model.damp_pair[self.ci][cj];
        self.bi += b;
        sums.add_damp(j, b)
    }

    /// Adds a contact's force on `j`, `fv`, to `j`'s sums and its opposite to this
    /// particle's.
    #[inline(always)]
    pub(crate) fn add_force<S: ForceSums + ?Sized>(
        &mut self,
        j: usize,
        fv: [i64; 3],
        sums: &mut S,
    ) -> Result<(), Error> {
        for k in 0..3 {
            self.fi[k] = self.fi[k]
                .checked_sub(fv[k])
                .ok_or(overflow("force sum", self.i))?;
        }
        sums.add_force(j, fv)
    }

    /// Adds the walls' forces and puts the particle's sums into `sums`.
    #[inline(always)]
    pub(crate) fn finish<S: ForceSums + ?Sized>(
        mut self,
        model: &Model,
        wall: &crate::state::TopWall,
        walls: &mut WallSums,
        sums: &mut S,
    ) -> Result<(), Error> {
        let (i, ci, vi) = (self.i, self.ci, self.vi);
        let ri = model.radius[ci];
        // Bottom wall at z = 0.
        let z = self.xi[2].to_bits();
        let delta = ri - z;
        if delta > 0 {
            let dashpot = if DAMPED {
                -mul_round(model.coef_bottom[ci], vi[2], DASHPOT_SHIFT)
            } else {
                0
            };
            if let Some(f) = wall_push(i, ri, delta, dashpot, Body::BottomWall)? {
                self.fi[2] = self.fi[2].checked_add(f).ok_or(overflow("force sum", i))?;
                if DAMPED {
                    self.bi += model.damp_bottom[ci];
                }
            }
        }
        // Top wall.
        let delta = z + ri - wall.z.to_bits();
        if delta > 0 {
            let dashpot = if DAMPED {
                mul_round(model.coef_top[ci], vi[2] - wall.vz.to_bits(), DASHPOT_SHIFT)
            } else {
                0
            };
            if let Some(f) = wall_push(i, ri, delta, dashpot, Body::TopWall)? {
                self.fi[2] = self.fi[2].checked_sub(f).ok_or(overflow("force sum", i))?;
                add(&mut walls.force, f, NONE)?;
                if DAMPED {
                    self.bi += model.damp_top[ci];
                    add(&mut walls.damp, model.damp_top[ci], NONE)?;
                }
            }
        }
        sums.add_force(i, self.fi)?;
        if DAMPED {
            sums.add_damp(i, self.bi)?;
        }
        Ok(())
    }

    /// [`Particle::finish`] for a particle whose contacts' sums are already in `sums`: adds
    /// only the walls' terms, if any.
    #[inline(always)]
    pub(crate) fn finish_walls<S: ForceSums + ?Sized>(
        self,
        model: &Model,
        wall: &crate::state::TopWall,
        walls: &mut WallSums,
        sums: &mut S,
    ) -> Result<(), Error> {
        let ri = model.radius[self.ci];
        let z = self.xi[2].to_bits();
        if ri - z > 0 || z + ri - wall.z.to_bits() > 0 {
            self.finish(model, wall, walls, sums)
        } else {
            Ok(())
        }
    }
}

/// A wall's push on particle `i` (radius `ri`) at overlap `delta > 0` (raw Length), its
/// dashpot term `dashpot` (raw Force) added: `None` when the dashpot pulls harder than the
/// spring pushes, so that the contact carries no force. Refuses an overlap past the radius.
#[inline(always)]
fn wall_push(
    i: usize,
    ri: i64,
    delta: i64,
    dashpot: i128,
    wall: Body,
) -> Result<Option<i64>, Error> {
    if delta > ri {
        return Err(Error::ExcessiveOverlap { i, with: wall });
    }
    let f = ((delta as i128) << ELASTIC_SHIFT) + dashpot;
    if f <= 0 {
        return Ok(None);
    }
    i64::try_from(f)
        .map(Some)
        .map_err(|_| overflow("wall force", i))
}
