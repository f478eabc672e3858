//! One time step: contact forces, the implicit dashpot, and the leapfrog update.
//!
//! # Contact law
//! For a pair in contact, with overlap `δ = R_i + R_j − r` and normal relative speed
//! `δ̇`, the normal force is `f = k_n δ + c_n δ̇` (here `k_n = 1`). A force that would be
//! attractive (`f < 0`, a contact opening faster than the spring relaxes) is clamped to 0, as
//! LIGGGHTS' `limitForce` does, and such a contact contributes no dashpot term either.
//!
//! # Integrator
//! Leapfrog (kick then drift): `v ← v + dt A⁻¹ F(x, v)`, then `x ← x + dt v`. Velocities live
//! at half steps. Without damping `A = m` and this is the symplectic, second-order leapfrog.
//!
//! # The dashpot, stable at the elastic time step
//! With the paper's `c_n`, `c_n dt / m_eff` is ~10³ for the smallest particles: an explicit
//! dashpot would need `dt < 2 m_eff / c_n`. Instead every particle divides its kick by
//! `a_i = 1 + Σ_j c_n dt / m_eff,ij` (over its active contacts, walls included), i.e.
//! `A_i = m_i a_i`. Properties (proved in `docs/dashpot.md`, tested in `tests/`):
//! - for an isolated pair (and for a particle against a wall, or between fixed obstacles) the
//!   update is exactly implicit Euler of the dashpot: no overshoot, whatever `c_n dt / m`;
//! - for any network the damping iteration matrix has eigenvalues in `[0, 1]`, and the leapfrog
//!   stability condition is the undamped one, so the step bound does not depend on `c_n`;
//! - the rest points (`v = 0`) are exactly the force-balanced static packings, as with an
//!   explicit dashpot: the final packing does not depend on this choice, only the path does.
//!
//! With `c_n = 0` none of this work is done (a separate monomorphised kernel).

mod blocked;
mod lean_kick;

use crate::classes::ClassMap;
use crate::contact_law;
use crate::error::{Body, Buffer, Error};
use crate::image::{self, listed_separation};
use crate::model::Model;
use crate::neighbor::NeighborList;
use crate::pair::norm2;
use crate::state::State;
use crate::sums::{checked_sum, ForceSums, SliceSums};
use crate::units::{
    mul_round, Speed, FORCE_FRAC, KICK_FRAC, LENGTH_FRAC, RATIO_FRAC, RECIP_FRAC, SPEED_FRAC,
};
use crate::vectors::{Vectors, VectorsMut};

/// Scratch storage for a step, owned by the caller.
#[derive(Debug)]
pub struct Workspace<'a> {
    /// Force accumulators (raw [`crate::Force`] bits); one per particle.
    pub forces: &'a mut [[i64; 3]],
    /// Dashpot sums `Σ c dt / m_eff` (raw Q32.32); one per particle, or empty when the model
    /// has no damping.
    pub damp: &'a mut [i64],
    /// The neighbour list.
    pub neighbors: NeighborList<'a>,
}

/// What a step did besides moving particles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StepReport {
    /// The neighbour list was rebuilt before this step.
    pub rebuilt: bool,
    /// Sum of the contact forces on the top wall (raw [`crate::Force`]), without the load.
    pub wall_contact_force: i64,
}

const NONE: usize = usize::MAX;
const ELASTIC_SHIFT: u32 = FORCE_FRAC - LENGTH_FRAC;
/// Shift of `c · v` (Ratio · Speed) down to a force.
const DASHPOT_SHIFT: u32 = RATIO_FRAC + SPEED_FRAC - FORCE_FRAC;
/// Shift of `v · dt` (Speed · Ratio) down to a length.
pub(crate) const DRIFT_SHIFT: u32 = SPEED_FRAC + RATIO_FRAC - LENGTH_FRAC;
/// Shift of `F · dt/m` (Q24.40 · Q.60) down to a speed.
pub(crate) const KICK_SHIFT: u32 = FORCE_FRAC + KICK_FRAC - SPEED_FRAC;

/// The body of index `i` in the step's own numbering ([`NONE`] = the top wall).
#[cold]
fn body(i: usize) -> Body {
    if i == NONE {
        Body::TopWall
    } else {
        Body::Particle(i)
    }
}

fn overflow(quantity: &'static str, particle: usize) -> Error {
    Error::Overflow {
        quantity,
        body: body(particle),
    }
}

#[inline(always)]
fn add(acc: &mut i64, x: i64, particle: usize) -> Result<(), Error> {
    *acc = checked_sum(*acc, x, particle)?;
    Ok(())
}

/// Proof that a state's speeds and top wall were within the kernels' bounds when
/// [`check_state`] looked. Every successful step keeps them so (the kick refuses a speed past
/// the limit), so the force kernel takes the proof instead of scanning the state every step.
#[derive(Debug, Clone, Copy)]
pub struct Checked(());

/// Advances the state by one step and wraps the positions into the box: a
/// [`crate::Stepper`] of one step (a run of steps is cheaper through one `Stepper`). On
/// error the state is left exactly as it was, up to that wrap.
pub fn step<C: ClassMap>(
    model: &Model,
    classes: &C,
    state: &mut State<'_>,
    ws: &mut Workspace<'_>,
) -> Result<StepReport, Error> {
    crate::Stepper::new(model, classes, state, ws)?.step()
}

/// One step of a checked state (see [`step`]); the positions are left unwrapped.
pub(crate) fn step_checked<C: ClassMap>(
    model: &Model,
    classes: &C,
    state: &mut State<'_>,
    ws: &mut Workspace<'_>,
    checked: Checked,
) -> Result<StepReport, Error> {
    let (rebuilt, wall_f, wall_b) = forces_on_one_thread(model, classes, state, ws, checked)?;
    let n = state.positions.len();
    kick_velocities(
        model,
        classes,
        0,
        &mut ws.forces[..n],
        &ws.damp[..],
        state.velocities,
    )?;
    let vw = kick_wall(
        model,
        state.wall,
        crate::units::Force::from_bits(wall_f),
        crate::units::Ratio::from_bits(wall_b),
    )?;
    let moved = drift_particles(
        model,
        &ws.forces[..n],
        state.velocities,
        state.positions,
        ws.neighbors.reference(),
    );
    if moved {
        ws.neighbors.invalidate();
    }
    drift_wall(model, state.wall, vw);
    Ok(StepReport {
        rebuilt,
        wall_contact_force: wall_f,
    })
}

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
        let kernel = match (model.blocked, model.damped()) {
            (true, true) => blocked::forces_blocked::<C, P, V, S, true>,
            (true, false) => blocked::forces_blocked::<C, P, V, S, false>,
            (false, true) => forces_range::<C, P, V, S, true>,
            (false, false) => forces_range::<C, P, V, S, false>,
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

/// Refuses a state the kernels' bounds do not cover (an imported or corrupted state; a
/// stepped one always passes): a position outside the box (x or y outside `[0, L)`, z beyond
/// `±2^20 d_min`), speeds beyond the limit, a wall beyond `±2^20 d_min`. Passing, it gives
/// the proof the force kernel takes.
pub fn check_state<P, V>(
    model: &Model,
    positions: &P,
    velocities: &V,
    wall: &crate::state::TopWall,
) -> Result<Checked, Error>
where
    P: Vectors<crate::units::Length> + ?Sized,
    V: Vectors<Speed> + ?Sized,
{
    for i in 0..positions.count() {
        model.check_position(i, &positions.at(i))?;
    }
    let limit = model.speed_limit as u64;
    for i in 0..velocities.count() {
        let v = velocities.at(i);
        if let Some(s) = v.iter().find(|s| s.to_bits().unsigned_abs() > limit) {
            return Err(blow_up(model, i, s.to_bits()));
        }
    }
    if wall.vz.to_bits().unsigned_abs() > limit {
        return Err(blow_up(model, NONE, wall.vz.to_bits()));
    }
    if wall.z.to_bits().unsigned_abs() > 1u64 << (LENGTH_FRAC + 20) {
        return Err(Error::OutOfBox {
            body: Body::TopWall,
            axis: 2,
        });
    }
    Ok(Checked(()))
}

/// The kernel of [`accumulate_forces`], monomorphised with and without the dashpot.
#[allow(clippy::too_many_arguments)]
fn forces_range<C, P, V, S, const DAMPED: bool>(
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
            p.add_entry(model, classes, pos, vel, e, sums)?;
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

    /// Adds the force of list entry `e`, if its pair is in contact.
    #[inline(always)]
    pub(crate) fn add_entry<C, P, V, S>(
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
        let d = listed_separation(&self.xi, &pos.at(j), model.image_shift[image::code(e)]);
        let r2 = norm2(&d);
        let s2 = model.contact2[self.ci][cj];
        if r2 >= s2 {
            return Ok(());
        }
        let law = &model.pair_law[self.ci][cj];
        // Past the series' range, the cold path; it refuses r < S/2, an overlap of more than
        // half the contact distance (within the range r is far above S/2).
        let q = match law.series_q(r2) {
            Some(q) => q,
            None => law.deep_q(r2).ok_or(Error::ExcessiveOverlap {
                i: self.i,
                with: Body::Particle(j),
            })?,
        };
        let i = self.i;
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
            contact_law::contact_force(q, dashpot, &d)
        } else {
            contact_law::undamped_force(q, &d)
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

/// `dv / (1 + b)` with `b` the raw Q32.32 dashpot sum, rounded to nearest.
#[inline(always)]
fn damp_divide(dv: [i64; 3], b: i64) -> [i64; 3] {
    let rec = damp_reciprocal(b);
    dv.map(|x| mul_round(x, rec, RECIP_FRAC) as i64)
}

/// `f − γ m v`: the explicit part of the drag (its implicit part is in the divisor).
#[inline(always)]
fn with_drag(f: [i64; 3], coef: i64, v: [i64; 3], particle: usize) -> Result<[i64; 3], Error> {
    let mut out = [0i64; 3];
    for a in 0..3 {
        out[a] = i64::try_from(f[a] as i128 - mul_round(coef, v[a], DASHPOT_SHIFT))
            .map_err(|_| overflow("drag force", particle))?;
    }
    Ok(out)
}

#[inline(always)]
fn kick(f: [i64; 3], k: i64, particle: usize) -> Result<[i64; 3], Error> {
    let mut dv = [0i64; 3];
    for a in 0..3 {
        dv[a] = i64::try_from(mul_round(f[a], k, KICK_SHIFT))
            .map_err(|_| overflow("velocity change", particle))?;
    }
    Ok(dv)
}

/// Replaces the force sums of particles `first..first + forces.len()` by their new
/// velocities (raw [`Speed`] bits), checked against the speed limit. `damp` (empty when the
/// model is undamped) and `velocities` hold the same particles as `forces`, so a thread can
/// kick its own chunk. Nothing of the state is touched, so on error the step can be abandoned
/// cleanly.
pub fn kick_velocities<C: ClassMap, V: Vectors<Speed> + ?Sized>(
    model: &Model,
    classes: &C,
    first: usize,
    forces: &mut [[i64; 3]],
    damp: &[i64],
    velocities: &V,
) -> Result<(), Error> {
    if model.damped() {
        kick_range::<C, V, true>(model, classes, first, forces, damp, velocities)
    } else {
        kick_range::<C, V, false>(model, classes, first, forces, damp, velocities)
    }
}

fn blow_up(model: &Model, particle: usize, speed: i64) -> Error {
    Error::BlowUp {
        body: body(particle),
        speed_bits: speed,
        limit_bits: model.speed_limit,
    }
}

fn kick_range<C: ClassMap, V: Vectors<Speed> + ?Sized, const DAMPED: bool>(
    model: &Model,
    classes: &C,
    first: usize,
    forces: &mut [[i64; 3]],
    damp: &[i64],
    velocities: &V,
) -> Result<(), Error> {
    let drag = model.drag_dt != 0;
    if velocities.count() < forces.len() || (DAMPED && damp.len() < forces.len()) {
        return Err(Error::BufferTooSmall {
            buffer: Buffer::Particles,
            needed: forces.len(),
            provided: velocities
                .count()
                .min(if DAMPED { damp.len() } else { usize::MAX }),
        });
    }
    let mut start = 0;
    #[cfg(target_arch = "x86_64")]
    if model.lanes && !drag {
        if let Some(v) = velocities.as_slice() {
            start = kick_lanes::<C, DAMPED>(model, classes, first, forces, damp, v)?;
        }
    }
    let lean = lean_kick::lean_kick(model.gravity_kick, model.speed_limit).filter(|_| !drag);
    let bounds = model.kick.map(lean_kick::force_bound);
    for (k, f) in forces.iter_mut().enumerate().skip(start) {
        let b = if DAMPED { damp[k] } else { 0 };
        let (c, v) = (classes.class_of(first + k), velocities.at(k));
        let quick = lean.and_then(|lean| {
            let recip = (DAMPED && b != 0).then(|| damp_reciprocal(b));
            let v = v.map(|x| x.to_bits());
            lean.velocity::<DAMPED>(*f, v, (model.kick[c], bounds[c]), recip)
        });
        *f = match quick {
            Some(nv) => nv,
            None => kick_particle::<DAMPED>(model, c, first + k, *f, v, b)?,
        };
    }
    Ok(())
}

/// Particle `i`'s (class `c`) new velocity from its force sum `f`, velocity `v` and, when
/// `DAMPED`, dashpot sum `b`.
#[inline(always)]
fn kick_particle<const DAMPED: bool>(
    model: &Model,
    c: usize,
    i: usize,
    f: [i64; 3],
    v: [Speed; 3],
    b: i64,
) -> Result<[i64; 3], Error> {
    let drag = model.drag_dt != 0;
    let f = if drag {
        with_drag(f, model.drag_coef[c], v.map(|x| x.to_bits()), i)?
    } else {
        f
    };
    let mut dv = kick(f, model.kick[c], i)?;
    if model.gravity_kick != 0 {
        // Weight m g over the mass: the same for every class, and divided by the implicit
        // dashpot's divisor with the contact forces (it is part of A⁻¹ F).
        dv[2] = dv[2]
            .checked_add(model.gravity_kick)
            .ok_or(overflow("velocity change", i))?;
    }
    let b = b + model.drag_dt;
    // A particle with no contact and no drag (most of a gas, a packing's floaters) has
    // b = 0, where the division is exactly the identity: skip its 128-bit division.
    if (DAMPED || drag) && b != 0 {
        dv = damp_divide(dv, b);
    }
    let mut nv = [0i64; 3];
    for a in 0..3 {
        nv[a] = v[a]
            .to_bits()
            .checked_add(dv[a])
            .ok_or(blow_up(model, i, i64::MAX))?;
        if nv[a].unsigned_abs() > model.speed_limit as u64 {
            return Err(blow_up(model, i, nv[a]));
        }
    }
    Ok(nv)
}

/// `2^94 / (2^32 + b)`, the damping divisor's reciprocal ([`damp_divide`]'s), or `2^62` (the
/// identity there) for `b = 0`.
#[inline(always)]
fn damp_reciprocal(b: i64) -> i64 {
    if b == 0 {
        return 1 << RECIP_FRAC;
    }
    let a = (1u128 << RATIO_FRAC) + b as u128;
    ((1u128 << (RATIO_FRAC + RECIP_FRAC)) / a) as i64
}

/// [`kick_range`] without drag for whole groups of eight particles on the IFMA lanes, a group
/// the lanes decline one by one (the same bits: `lanes::kicked_velocities` gives
/// [`kick_particle`]'s values or declines). Returns the first particle not kicked.
#[cfg(target_arch = "x86_64")]
fn kick_lanes<C: ClassMap, const DAMPED: bool>(
    model: &Model,
    classes: &C,
    first: usize,
    forces: &mut [[i64; 3]],
    damp: &[i64],
    velocities: &[[Speed; 3]],
) -> Result<usize, Error> {
    use crate::lanes::DRIFT_GROUP as GROUP;
    // Groups whose classes and reciprocals are written a batch ahead of the lanes' loads of
    // them (a load right after the stores it reads would wait for them).
    const GROUPS: usize = 8;
    let n = forces.len().min(velocities.len());
    let mut k = 0;
    while k + GROUP <= n {
        let groups = ((n - k) / GROUP).min(GROUPS);
        let mut class = [0i64; GROUPS * GROUP];
        let mut rec = [1i64 << RECIP_FRAC; GROUPS * GROUP];
        // Bit g: group g has a dashpot sum (without one the division is the identity).
        let mut divided = 0u32;
        for p in 0..groups * GROUP {
            class[p] = classes.class_of(first + k + p) as i64;
            if DAMPED && damp[k + p] != 0 {
                rec[p] = damp_reciprocal(damp[k + p]);
                divided |= 1 << (p / GROUP);
            }
        }
        for g in 0..groups {
            let o = k + g * GROUP;
            let (Some(group), Some(v)) = (
                forces[o..].first_chunk_mut::<GROUP>(),
                velocities[o..].first_chunk::<GROUP>(),
            ) else {
                break;
            };
            let c = class[g * GROUP..]
                .first_chunk::<GROUP>()
                .unwrap_or(&[0; GROUP]);
            let r = rec[g * GROUP..]
                .first_chunk::<GROUP>()
                .unwrap_or(&[0; GROUP]);
            let (kick, gravity, limit) =
                (&model.kick, model.gravity_kick, model.speed_limit as u64);
            let kicked = if divided >> g & 1 != 0 {
                crate::lanes::kicked_velocities::<true>(group, v, c, kick, r, gravity, limit)
            } else {
                crate::lanes::kicked_velocities::<false>(group, v, c, kick, r, gravity, limit)
            };
            match kicked {
                Some(out) => *group = out,
                None => {
                    for p in 0..GROUP {
                        let b = if DAMPED { damp[o + p] } else { 0 };
                        group[p] = kick_particle::<DAMPED>(
                            model,
                            c[p] as usize,
                            first + o + p,
                            group[p],
                            v[p],
                            b,
                        )?;
                    }
                }
            }
        }
        k += groups * GROUP;
    }
    Ok(k)
}

/// The top wall's new velocity from its contact force and dashpot sum (the two sums
/// [`accumulate_forces`] returns, summed over ranges, as [`Force`](crate::units::Force) and
/// [`Ratio`](crate::units::Ratio)) and the applied load.
pub fn kick_wall(
    model: &Model,
    wall: &crate::state::TopWall,
    wall_force: crate::units::Force,
    wall_damp: crate::units::Ratio,
) -> Result<Speed, Error> {
    let (wall_f, wall_b) = (wall_force.to_bits(), wall_damp.to_bits());
    let load = wall_f
        .checked_sub(model.wall_load)
        .ok_or(overflow("wall force", NONE))?;
    let mut f = [0, 0, load];
    if model.drag_dt != 0 {
        f = with_drag(f, model.drag_wall, [0, 0, wall.vz.to_bits()], NONE)?;
    }
    let mut dvw = kick(f, model.wall_kick, NONE)?;
    if model.damped() || model.drag_dt != 0 {
        let b = wall_b
            .checked_add(model.drag_dt)
            .ok_or(overflow("wall damping", NONE))?;
        dvw = damp_divide(dvw, b);
    }
    let mut vw = wall
        .vz
        .to_bits()
        .checked_add(dvw[2])
        .ok_or(blow_up(model, NONE, i64::MAX))?;
    if model.wall_speed_cap > 0 {
        vw = vw.clamp(-model.wall_speed_cap, model.wall_speed_cap);
    }
    if vw.unsigned_abs() > model.speed_limit as u64 {
        return Err(blow_up(model, NONE, vw));
    }
    Ok(Speed::from_bits(vw))
}

/// Commits new velocities `new_v` (from [`kick_velocities`]) and moves the particles they
/// belong to (not wrapped into the box: see [`crate::image`]); `velocities`, `positions` and
/// `reference` hold the same particles as `new_v` (the shortest of them sets how many).
/// Returns whether any moved more than half the skin from its `reference` position, i.e.
/// whether the neighbour list must be rebuilt.
pub fn drift_particles<V, P>(
    model: &Model,
    new_v: &[[i64; 3]],
    velocities: &mut V,
    positions: &mut P,
    reference: &[[crate::units::Length; 3]],
) -> bool
where
    V: VectorsMut<Speed> + ?Sized,
    P: VectorsMut<crate::units::Length> + ?Sized,
{
    move_particles::<V, P, false>(model, model.dt, 0, new_v, velocities, positions, reference)
}

/// The drift loop of a dynamic step and of a FIRE iteration: commits `new_v` and moves each
/// particle by `new_v dt`, after stepping it back by `old_v back / 2` first when `BACK` (FIRE's
/// half step back on an uphill move). `dt` and `back` are raw Ratio time steps. Returns
/// whether any particle moved more than half the skin from its `reference` position.
#[inline(always)]
pub(crate) fn move_particles<V, P, const BACK: bool>(
    model: &Model,
    dt: i64,
    back: i64,
    new_v: &[[i64; 3]],
    velocities: &mut V,
    positions: &mut P,
    reference: &[[crate::units::Length; 3]],
) -> bool
where
    V: VectorsMut<Speed> + ?Sized,
    P: VectorsMut<crate::units::Length> + ?Sized,
{
    let n = new_v
        .len()
        .min(velocities.count())
        .min(positions.count())
        .min(reference.len());
    let mut moved = false;
    let mut k = 0;
    #[cfg(target_arch = "x86_64")]
    if model.lanes && (0..1 << 52).contains(&dt) && (0..1 << 52).contains(&back) {
        if let (Some(vs), Some(ps)) = (velocities.as_slice_mut(), positions.as_slice_mut()) {
            let d = crate::lanes::Drift {
                dt,
                back,
                half_skin2: model.half_skin2,
                axis_half_skin: model.axis_half_skin,
            };
            let (new_v, vs, ps, reference) =
                (&new_v[..n], &mut vs[..n], &mut ps[..n], &reference[..n]);
            while k + crate::lanes::DRIFT_GROUP <= n {
                let (next, m) = crate::lanes::drift::<BACK>(&d, k, new_v, vs, ps, reference);
                moved |= m;
                k = next;
                if k + crate::lanes::DRIFT_GROUP <= n {
                    // A group the lanes left (a speed of 2^52 or more).
                    let group = k..k + crate::lanes::DRIFT_GROUP;
                    moved |=
                        move_each::<_, _, BACK>(model, dt, back, group, new_v, vs, ps, reference);
                    k += crate::lanes::DRIFT_GROUP;
                }
            }
        }
    }
    moved
        | move_each::<V, P, BACK>(
            model,
            dt,
            back,
            k..n,
            new_v,
            velocities,
            positions,
            reference,
        )
}

/// [`move_particles`] for the particles of `range`, one by one.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn move_each<V, P, const BACK: bool>(
    model: &Model,
    dt: i64,
    back: i64,
    range: core::ops::Range<usize>,
    new_v: &[[i64; 3]],
    velocities: &mut V,
    positions: &mut P,
    reference: &[[crate::units::Length; 3]],
) -> bool
where
    V: VectorsMut<Speed> + ?Sized,
    P: VectorsMut<crate::units::Length> + ?Sized,
{
    let mut moved = false;
    let quick = QuickSkinTest::new(model.axis_half_skin, model.half_skin2);
    for k in range {
        let (nv, r) = (&new_v[k], &reference[k]);
        let old = if BACK {
            velocities.at(k)
        } else {
            [Speed::ZERO; 3]
        };
        let mut x = positions.at(k);
        for a in 0..3 {
            let mut xa = x[a].to_bits();
            if BACK {
                xa -= mul_round(old[a].to_bits(), back, DRIFT_SHIFT + 1) as i64;
            }
            xa += mul_round(nv[a], dt, DRIFT_SHIFT) as i64;
            x[a] = crate::units::Length::from_bits(xa);
        }
        velocities.set(k, nv.map(Speed::from_bits));
        positions.set(k, x);
        moved |= quick.moved(&listed_separation(r, &x, [0, 0]));
    }
    moved
}

/// The test whether a particle moved more than half the skin from its reference position,
/// with a quick pass for the usual small move.
#[derive(Clone, Copy)]
struct QuickSkinTest {
    /// A power of two at most `axis_half_skin` (0 when that is 0): a move with every
    /// component in `[−bound, bound)` has `|d|² ≤ 3 bound² ≤ (skin / 2)²`.
    bound: u64,
    /// `(skin / 2)²`, raw.
    half_skin2: u128,
}

impl QuickSkinTest {
    /// The test for the model's `axis_half_skin` (with `3 t² ≤ (skin / 2)²`) and
    /// `half_skin2`.
    fn new(axis_half_skin: u64, half_skin2: u128) -> Self {
        QuickSkinTest {
            bound: crate::units::floor_power_of_two(axis_half_skin),
            half_skin2,
        }
    }

    /// Whether the move `d` leaves the half skin: `|d|² > (skin / 2)²`, the square taken
    /// only when a component is past the quick bound.
    #[inline(always)]
    fn moved(&self, d: &[i64; 3]) -> bool {
        // `d_k + bound` is below `2 bound` exactly for `d_k` in range; an or tests all three.
        let up = |x: i64| (x as u64).wrapping_add(self.bound);
        if (up(d[0]) | up(d[1]) | up(d[2])) < 2 * self.bound {
            return false;
        }
        norm2(d) > self.half_skin2
    }
}

/// Commits the wall's new velocity `vz` (from [`kick_wall`]) and moves it.
pub fn drift_wall(model: &Model, wall: &mut crate::state::TopWall, vz: Speed) {
    let vw = vz.to_bits();
    wall.vz = vz;
    wall.z = crate::units::Length::from_bits(
        wall.z.to_bits() + mul_round(vw, model.dt, DRIFT_SHIFT) as i64,
    );
}

/// A one-class test model (spheres of radius 0.5 and mass 1 in a 20 × 20 box, dt 0.05) with
/// the dashpot coefficient `damping`.
#[cfg(test)]
fn one_class_model(damping: crate::units::Ratio) -> Model {
    use crate::units::{Length, Ratio};
    Model::new(&crate::ModelSpec {
        radii: &[Length::from_num(0.5)],
        masses: &[Ratio::ONE],
        box_x: Length::from_num(20),
        box_y: Length::from_num(20),
        damping,
        damping_ratio_cap: Ratio::ZERO,
        drag: Ratio::ZERO,
        dt: Ratio::from_num(0.05),
        skin: Length::from_num(0.2),
        wall_mass: Ratio::from_num(1000),
        wall_load: crate::units::Force::from_num(0.01),
        wall_speed_cap: Speed::ZERO,
        gravity_kick: Speed::ZERO,
    })
    .expect("a valid model")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The quick skin test answers as the full one, `|d|² > (skin / 2)²`, for moves at and
    /// across the quick bound on each axis, the half skin's edge and the extremes.
    #[test]
    fn the_quick_skin_test_is_the_full_test() {
        let mut next = crate::test_rng::xorshift(0x7f4a_7c15_9e37_79b9);
        let (mut quick_passes, mut moved) = (0u32, 0u32);
        for round in 0..200_000u32 {
            let half = (next() >> (next() % 40 + 4)) as i64;
            let half_skin2 = (half as u128).pow(2);
            let axis = ((half_skin2 / 3).isqrt()) as u64;
            let test = QuickSkinTest::new(axis, half_skin2);
            let scale = [test.bound as i64 / 2, test.bound as i64, half, axis as i64]
                [(round % 4) as usize]
                .max(1);
            let mut c = || match next() % 8 {
                0 => scale,
                1 => -scale,
                2 => scale - 1,
                3 => -scale - 1,
                4 => [i64::MIN, i64::MAX][(next() % 2) as usize],
                _ => (next() as i64) % scale,
            };
            let d = [c(), c(), c()];
            let full = norm2(&d) > half_skin2;
            assert_eq!(test.moved(&d), full, "d {d:?} half skin {half}");
            let up = |x: i64| (x as u64).wrapping_add(test.bound);
            quick_passes += u32::from((up(d[0]) | up(d[1]) | up(d[2])) < 2 * test.bound);
            moved += u32::from(full);
        }
        assert!(
            quick_passes > 10_000 && moved > 10_000,
            "{quick_passes} quick, {moved} moved"
        );
    }

    /// The kick skips the division at `b = 0`, which is only the same bits if the division
    /// by `1 + 0` is the identity for every velocity change.
    #[test]
    fn the_dashpot_division_by_one_is_the_identity() {
        let edges = [i64::MIN, i64::MIN + 1, -1, 0, 1, i64::MAX - 1, i64::MAX];
        for &e in &edges {
            assert_eq!(
                damp_divide([e, -e.max(i64::MIN + 1), e / 3], 0),
                [e, -e.max(i64::MIN + 1), e / 3]
            );
        }
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x as i64) >> (x % 63)
        };
        for _ in 0..10_000 {
            let dv = [next(), next(), next()];
            assert_eq!(damp_divide(dv, 0), dv);
        }
        // And a non-zero sum does divide: the test would notice a division skipped wrongly.
        assert_eq!(
            damp_divide([1 << 40, -(1 << 40), 3], 1 << RATIO_FRAC),
            [1 << 39, -(1 << 39), 2]
        );
    }

    /// The drift's lanes move every group as the scalar loop does (positions, velocities and
    /// the half-skin verdict), with and without the half step back, for speeds of both signs
    /// over many decades, at rounding ties, past the per-axis bound and near the skin, and
    /// leave a group with a speed of 2^52 or more to the scalar loop.
    #[test]
    fn the_drift_lanes_move_as_the_scalar_loop() {
        use crate::units::{Length, Ratio};
        use std::vec::Vec;
        let model = one_class_model(Ratio::ZERO);
        if !model.lanes {
            return; // No IFMA here: the scalar loop is the only path.
        }
        let mut next = crate::test_rng::xorshift(0x2545_f491_4f6c_dd1d);
        let n = 203;
        let (mut agreed, mut near, mut declined) = (0, 0, 0);
        for round in 0..400 {
            let bits = (next() % 53) as u32;
            let bits = if round % 2 == 0 { bits.min(30) } else { bits };
            let speed = |r: u64| -> i64 {
                let m = (r >> 12) >> (64 - 12 - bits.max(1));
                let m = match (r % 13, round % 4) {
                    (0, 1) => (1 << 52) - 1,
                    (1, 1) if round % 3 == 0 => 1 << 52,
                    _ => m as i64,
                };
                if r & (1 << 11) == 0 {
                    m
                } else {
                    -m
                }
            };
            let new_v: Vec<[i64; 3]> = (0..n).map(|_| [0; 3].map(|_| speed(next()))).collect();
            let old: Vec<[Speed; 3]> = (0..n)
                .map(|_| [0; 3].map(|_| Speed::from_bits(speed(next()))))
                .collect();
            // dt and the step back at ties of the rounding too (a power of two times a speed).
            let dt = match round % 3 {
                0 => 1 << 32,
                1 => (next() >> 24) as i64,
                _ => (next() >> 36) as i64,
            };
            let back = (next() >> (26 + round % 16)) as i64;
            let reference: Vec<[Length; 3]> = (0..n)
                .map(|_| [0; 3].map(|_| Length::from_bits((next() >> 4) as i64 - (1 << 59))))
                .collect();
            // Positions near their reference (the half skin is 2^36.7 here), by round from
            // well inside it to past it.
            let spread = 1i64 << (next() % 38);
            let positions: Vec<[Length; 3]> = reference
                .iter()
                .map(|r| r.map(|x| Length::from_bits(x.to_bits() + (next() as i64 % spread))))
                .collect();
            for back_step in [false, true] {
                let drift = if back_step {
                    both_drifts::<true>
                } else {
                    both_drifts::<false>
                };
                let (laned, scalar) = drift(&model, dt, back, &new_v, &old, &positions, &reference);
                let ((m1, v1, x1), (m2, v2, x2)) = (laned, scalar);
                assert_eq!(
                    (m1, &v1, &x1),
                    (m2, &v2, &x2),
                    "round {round}, back {back_step}"
                );
                agreed += 1;
                near += usize::from(m1);
                declined +=
                    usize::from(new_v.iter().flatten().any(|v| v.unsigned_abs() >= 1 << 52));
            }
        }
        // Both verdicts, and groups left to the scalar loop, occurred.
        assert!(near > 50 && near < agreed - 50, "{near} of {agreed} moved");
        assert!(declined > 10, "{declined} with a speed of 2^52");
    }

    /// Velocities and positions after a drift, and its half-skin verdict.
    type Drifted = (
        bool,
        std::vec::Vec<[Speed; 3]>,
        std::vec::Vec<[crate::units::Length; 3]>,
    );
    /// On a CPU with IFMA the kick's lanes give [`kick_particle`]'s new velocities, damped
    /// and not, with several classes and the weight: at the roundings' ties (`f k / 2^52` at
    /// a half, and dashpot sums `b` of 1 and 3, whose reciprocals halve and quarter `dv`),
    /// and they decline a group only where a value is past their ranges or the scalar step
    /// fails (a speed past the limit).
    #[test]
    fn the_kick_lanes_give_the_scalar_kick() {
        use crate::units::{Length, Ratio};
        let radii = [
            Length::from_num(0.5),
            Length::from_num(1),
            Length::from_num(2.5),
        ];
        let masses = [Ratio::ONE, Ratio::from_num(8), Ratio::from_num(125)];
        let model_with = |damping: f64| {
            Model::new(&crate::ModelSpec {
                radii: &radii,
                masses: &masses,
                box_x: Length::from_num(40),
                box_y: Length::from_num(40),
                damping: Ratio::from_num(damping),
                damping_ratio_cap: Ratio::ZERO,
                drag: Ratio::ZERO,
                dt: Ratio::from_num(0.02),
                skin: Length::from_num(0.2),
                wall_mass: Ratio::from_num(1000),
                wall_load: crate::units::Force::from_num(0.01),
                wall_speed_cap: Speed::ZERO,
                gravity_kick: Speed::from_num(-1e-4),
            })
            .expect("a valid model")
        };
        let mut next = crate::test_rng::xorshift(0x9e37_79b9_7f4a_7c15);
        let (mut laned, mut declined, mut ties) = (0, 0, 0);
        for damping in [0.0, 0.5] {
            let model = model_with(damping);
            if !model.lanes {
                return; // No IFMA here: the scalar kick is the only path.
            }
            assert_eq!(model.damped(), damping > 0.0);
            for round in 0..20_000 {
                let mut f = [[0i64; 3]; 8];
                let mut v = [[Speed::ZERO; 3]; 8];
                let (mut class, mut b, mut rec) = ([0i64; 8], [0i64; 8], [0i64; 8]);
                for p in 0..8 {
                    let c = (next() % 3) as usize;
                    class[p] = c as i64;
                    let k = model.kick[c];
                    for a in 0..3 {
                        let r = next();
                        let m = match r % 5 {
                            // A tie of f k / 2^52: (2m + 1) 2^(51 − tz(k)), below 2^52.
                            0 => {
                                let tz = k.trailing_zeros().min(51);
                                let m = (r >> 40) % (1 << tz.min(20));
                                ((2 * m + 1) << (51 - tz)) as i64
                            }
                            1 if round % 7 == 0 => (1 << 52) + (r >> 40) as i64,
                            _ => ((r >> 16) >> (r % 48)) as i64,
                        };
                        f[p][a] = if r & (1 << 8) == 0 { m } else { -m };
                        ties += u32::from(r.is_multiple_of(5));
                        let speed = (next() >> (14 + next() % 40)) as i64;
                        let speed = if round % 50 == 0 && a == 2 {
                            model.speed_limit
                        } else {
                            speed
                        };
                        v[p][a] = Speed::from_bits(if r & (1 << 9) == 0 { speed } else { -speed });
                    }
                    b[p] = match next() % 4 {
                        0 => 0,
                        1 => 1 << 32,
                        2 => 3 << 32,
                        _ => (next() >> 30) as i64,
                    };
                    if model.damped() {
                        rec[p] = damp_reciprocal(b[p]);
                    }
                }
                let scalar: std::vec::Vec<Result<[i64; 3], Error>> = (0..8)
                    .map(|p| {
                        let bp = if model.damped() { b[p] } else { 0 };
                        if model.damped() {
                            kick_particle::<true>(&model, class[p] as usize, p, f[p], v[p], bp)
                        } else {
                            kick_particle::<false>(&model, class[p] as usize, p, f[p], v[p], bp)
                        }
                    })
                    .collect();
                let lanes = if model.damped() {
                    crate::lanes::kicked_velocities::<true>(
                        &f,
                        &v,
                        &class,
                        &model.kick,
                        &rec,
                        model.gravity_kick,
                        model.speed_limit as u64,
                    )
                } else {
                    crate::lanes::kicked_velocities::<false>(
                        &f,
                        &v,
                        &class,
                        &model.kick,
                        &rec,
                        model.gravity_kick,
                        model.speed_limit as u64,
                    )
                };
                match lanes {
                    Some(out) => {
                        laned += 1;
                        for p in 0..8 {
                            assert_eq!(scalar[p], Ok(out[p]), "round {round} particle {p}");
                        }
                    }
                    None => {
                        declined += 1;
                        // Past the lanes' ranges or an error of the scalar step.
                        let wide = f.iter().flatten().any(|x| x.unsigned_abs() >= 1 << 52)
                            || (model.damped()
                                && (0..8).any(|p| {
                                    kick(f[p], model.kick[class[p] as usize], p).is_ok_and(|dv| {
                                        dv.iter().enumerate().any(|(a, &x)| {
                                            let g = if a == 2 { model.gravity_kick } else { 0 };
                                            (x + g).unsigned_abs() >= 1 << 52
                                        })
                                    })
                                }));
                        assert!(wide || scalar.iter().any(|r| r.is_err()), "round {round}");
                    }
                }
            }
        }
        assert!(
            laned > 10_000 && declined > 1_000 && ties > 10_000,
            "{laned} {declined} {ties}"
        );
    }

    /// The same drift by [`move_particles`] (lanes where the model has them) and by the
    /// scalar loop alone, each on its own copy of the state.
    fn both_drifts<const BACK: bool>(
        model: &Model,
        dt: i64,
        back: i64,
        new_v: &[[i64; 3]],
        old: &[[Speed; 3]],
        positions: &[[crate::units::Length; 3]],
        reference: &[[crate::units::Length; 3]],
    ) -> (Drifted, Drifted) {
        let (mut v1, mut x1) = (old.to_vec(), positions.to_vec());
        let (mut v2, mut x2) = (old.to_vec(), positions.to_vec());
        let n = new_v.len();
        let m1 = move_particles::<_, _, BACK>(
            model,
            dt,
            back,
            new_v,
            &mut v1[..],
            &mut x1[..],
            reference,
        );
        let m2 = move_each::<_, _, BACK>(
            model,
            dt,
            back,
            0..n,
            new_v,
            &mut v2[..],
            &mut x2[..],
            reference,
        );
        ((m1, v1, x1), (m2, v2, x2))
    }
}
