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
mod drift;
mod forces;
mod kick;
mod lean_kick;

pub(crate) use drift::move_particles;
pub use drift::{drift_particles, drift_wall};
pub use forces::accumulate_forces;
pub(crate) use forces::forces_on_one_thread;

pub use kick::{kick_velocities, kick_wall};

use crate::classes::ClassMap;
use crate::error::{Body, Error};
use crate::model::Model;
use crate::neighbor::NeighborList;
use crate::state::State;
use crate::sums::checked_sum;
use crate::units::{Speed, FORCE_FRAC, KICK_FRAC, LENGTH_FRAC, RATIO_FRAC, SPEED_FRAC};
use crate::vectors::Vectors;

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

fn blow_up(model: &Model, particle: usize, speed: i64) -> Error {
    Error::BlowUp {
        body: body(particle),
        speed_bits: speed,
        limit_bits: model.speed_limit,
    }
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
