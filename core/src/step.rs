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

use crate::classes::ClassMap;
use crate::error::{Buffer, Error};
use crate::model::Model;
use crate::neighbor::NeighborList;
use crate::overlap::overlap_and_inverse;
use crate::pair::{norm2, separation, wrap};
use crate::state::State;
use crate::units::{
    mul_round, Speed, FORCE_FRAC, KICK_FRAC, LENGTH_FRAC, RATIO_FRAC, RECIP_FRAC, SPEED_FRAC,
};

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
const DRIFT_SHIFT: u32 = SPEED_FRAC + RATIO_FRAC - LENGTH_FRAC;
/// Shift of `F · dt/m` (Q24.40 · Q.60) down to a speed.
const KICK_SHIFT: u32 = FORCE_FRAC + KICK_FRAC - SPEED_FRAC;

fn overflow(quantity: &'static str, particle: usize) -> Error {
    Error::Overflow { quantity, particle }
}

#[inline(always)]
fn add(acc: &mut i64, x: i64, particle: usize) -> Result<(), Error> {
    *acc = acc.checked_add(x).ok_or(overflow("force sum", particle))?;
    Ok(())
}

/// Advances the state by one step. On error the state is left exactly as it was.
pub fn step<C: ClassMap>(
    model: &Model,
    classes: &C,
    state: &mut State<'_>,
    ws: &mut Workspace<'_>,
) -> Result<StepReport, Error> {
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
    let wall_contact_force = if model.damped() {
        forces::<C, true>(model, classes, state, ws)?
    } else {
        forces::<C, false>(model, classes, state, ws)?
    };
    if model.damped() {
        update::<C, true>(model, classes, state, ws, wall_contact_force)?;
    } else {
        update::<C, false>(model, classes, state, ws, wall_contact_force)?;
    }
    Ok(StepReport {
        rebuilt,
        wall_contact_force: wall_contact_force.0,
    })
}

/// Contact forces and (when `DAMPED`) dashpot sums into the workspace. Returns the contact
/// force on the top wall and the wall's dashpot sum.
fn forces<C: ClassMap, const DAMPED: bool>(
    model: &Model,
    classes: &C,
    state: &State<'_>,
    ws: &mut Workspace<'_>,
) -> Result<(i64, i64), Error> {
    let n = state.positions.len();
    let pos = &*state.positions;
    let vel = &*state.velocities;
    let forces = &mut ws.forces[..n];
    forces.fill([0; 3]);
    if DAMPED {
        ws.damp[..n].fill(0);
    }
    let wall_z = state.wall.z.to_bits();
    let wall_v = state.wall.vz.to_bits();
    let (mut wall_f, mut wall_b) = (0i64, 0i64);
    for i in 0..n {
        let ci = classes.class_of(i);
        let ri = model.radius[ci];
        let xi = pos[i];
        let vi = if DAMPED {
            vel[i].map(|v| v.to_bits())
        } else {
            [0; 3]
        };
        let mut fi = [0i64; 3];
        let mut bi = 0i64;
        for &j in ws.neighbors.neighbors(i) {
            let j = j as usize;
            let cj = classes.class_of(j);
            let d = separation(&xi, &pos[j], model.box_len);
            let r2 = norm2(&d);
            if r2 >= model.contact2[ci][cj] {
                continue;
            }
            let s = ri + model.radius[cj];
            let (delta, inv) =
                overlap_and_inverse(s, model.contact2[ci][cj], r2, model.pair_inverse[ci][cj]);
            if 2 * delta > s {
                return Err(Error::ExcessiveOverlap { i, j });
            }
            let mut f = delta << ELASTIC_SHIFT;
            if DAMPED {
                let vj = vel[j];
                // |v| <= speed limit < 2^61, so differences fit an i64 and each product is a
                // single 64x64 multiply.
                let mut dot = 0i128;
                for k in 0..3 {
                    dot += (vj[k].to_bits() - vi[k]) as i128 * d[k] as i128;
                }
                // Normal relative speed, separating positive.
                let dot =
                    i64::try_from(dot >> LENGTH_FRAC).map_err(|_| overflow("normal speed", i))?;
                let vn = ((dot as i128 * inv as i128) >> 31) as i64;
                let c = model.coef_pair[ci][cj];
                let fd = mul_round(c, vn, DASHPOT_SHIFT);
                let total = f as i128 - fd;
                if total <= 0 {
                    continue;
                }
                f = i64::try_from(total).map_err(|_| overflow("contact force", i))?;
                let b = model.damp_pair[ci][cj];
                bi += b;
                add(&mut ws.damp[j], b, j)?;
            }
            let q = i64::try_from(mul_round(f, inv, 31)).map_err(|_| overflow("force / r", i))?;
            let fj = &mut forces[j];
            for k in 0..3 {
                let fv = i64::try_from(mul_round(q, d[k], LENGTH_FRAC))
                    .map_err(|_| overflow("contact force", i))?;
                fi[k] -= fv;
                add(&mut fj[k], fv, j)?;
            }
        }
        // Bottom wall at z = 0.
        let z = xi[2].to_bits();
        let delta = ri - z;
        if delta > 0 {
            if delta > ri {
                return Err(Error::ExcessiveOverlap { i, j: NONE });
            }
            let mut f = (delta as i128) << ELASTIC_SHIFT;
            if DAMPED {
                f -= mul_round(model.coef_bottom[ci], vi[2], DASHPOT_SHIFT);
            }
            if f > 0 {
                fi[2] += i64::try_from(f).map_err(|_| overflow("wall force", i))?;
                if DAMPED {
                    bi += model.damp_bottom[ci];
                }
            }
        }
        // Top wall.
        let delta = z + ri - wall_z;
        if delta > 0 {
            if delta > ri {
                return Err(Error::ExcessiveOverlap { i, j: NONE });
            }
            let mut f = (delta as i128) << ELASTIC_SHIFT;
            if DAMPED {
                f += mul_round(model.coef_top[ci], vi[2] - wall_v, DASHPOT_SHIFT);
            }
            if f > 0 {
                let f = i64::try_from(f).map_err(|_| overflow("wall force", i))?;
                fi[2] -= f;
                add(&mut wall_f, f, NONE)?;
                if DAMPED {
                    bi += model.damp_top[ci];
                    add(&mut wall_b, model.damp_top[ci], NONE)?;
                }
            }
        }
        let acc = &mut forces[i];
        for k in 0..3 {
            add(&mut acc[k], fi[k], i)?;
        }
        if DAMPED {
            add(&mut ws.damp[i], bi, i)?;
        }
    }
    Ok((wall_f, wall_b))
}

/// `dv / (1 + b)` with `b` the raw Q32.32 dashpot sum, rounded to nearest.
#[inline(always)]
fn damp_divide(dv: [i64; 3], b: i64) -> [i64; 3] {
    let a = (1u128 << RATIO_FRAC) + b as u128;
    let rec = ((1u128 << (RATIO_FRAC + RECIP_FRAC)) / a) as i64;
    dv.map(|x| mul_round(x, rec, RECIP_FRAC) as i64)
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

/// New velocities into the force buffer (checked), then, once all are within the limit,
/// commits velocities and positions.
fn update<C: ClassMap, const DAMPED: bool>(
    model: &Model,
    classes: &C,
    state: &mut State<'_>,
    ws: &mut Workspace<'_>,
    (wall_f, wall_b): (i64, i64),
) -> Result<(), Error> {
    let n = state.positions.len();
    let limit = model.speed_limit;
    let blow_up = |particle: usize, speed: i64| Error::BlowUp {
        particle,
        speed_bits: speed,
        limit_bits: limit,
    };
    for i in 0..n {
        let c = classes.class_of(i);
        let mut dv = kick(ws.forces[i], model.kick[c], i)?;
        if DAMPED {
            dv = damp_divide(dv, ws.damp[i]);
        }
        let v = state.velocities[i];
        let mut nv = [0i64; 3];
        for k in 0..3 {
            nv[k] = v[k]
                .to_bits()
                .checked_add(dv[k])
                .ok_or(blow_up(i, i64::MAX))?;
            if nv[k].unsigned_abs() > limit as u64 {
                return Err(blow_up(i, nv[k]));
            }
        }
        ws.forces[i] = nv;
    }
    let load = wall_f
        .checked_sub(model.wall_load)
        .ok_or(overflow("wall force", NONE))?;
    let mut dvw = kick([0, 0, load], model.wall_kick, NONE)?;
    if DAMPED {
        dvw = damp_divide(dvw, wall_b);
    }
    let vw = state
        .wall
        .vz
        .to_bits()
        .checked_add(dvw[2])
        .ok_or(blow_up(NONE, i64::MAX))?;
    if vw.unsigned_abs() > limit as u64 {
        return Err(blow_up(NONE, vw));
    }

    let dt = model.dt;
    for i in 0..n {
        let nv = ws.forces[i];
        let x = &mut state.positions[i];
        for k in 0..3 {
            state.velocities[i][k] = Speed::from_bits(nv[k]);
            let moved = mul_round(nv[k], dt, DRIFT_SHIFT) as i64;
            let mut xk = x[k].to_bits() + moved;
            if k < 2 {
                xk = wrap(xk, model.box_len[k]);
            }
            x[k] = crate::units::Length::from_bits(xk);
        }
        let xi = *x;
        ws.neighbors.track(model, i, &xi);
    }
    state.wall.vz = Speed::from_bits(vw);
    state.wall.z = crate::units::Length::from_bits(
        state.wall.z.to_bits() + mul_round(vw, dt, DRIFT_SHIFT) as i64,
    );
    Ok(())
}
