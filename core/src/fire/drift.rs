//! Step 3's drift: the particles' and the wall's moves, half step back included.

use super::moves::{dt_of, FireMove};
use crate::model::Model;
use crate::state::TopWall;
use crate::step::{move_particles, DRIFT_SHIFT};
use crate::units::{shr_round, Speed};

/// Commits new velocities `new_v` (from [`kick_particles`](super::kick_particles)) and moves the particles (not
/// wrapped into the box: see [`crate::image`]): the half step back with the old velocities
/// first, if the move has one. Returns whether any moved more than half the skin from its
/// `reference` position.
pub fn drift_particles<V, P>(
    model: &Model,
    mv: &FireMove,
    new_v: &[[i64; 3]],
    velocities: &mut V,
    positions: &mut P,
    reference: &[[crate::units::Length; 3]],
) -> bool
where
    V: crate::vectors::VectorsMut<Speed> + ?Sized,
    P: crate::vectors::VectorsMut<crate::units::Length> + ?Sized,
{
    let dt = dt_of(model, mv.scale);
    let back = dt_of(model, mv.back);
    if back > 0 {
        move_particles::<V, P, true>(model, dt, back, new_v, velocities, positions, reference)
    } else {
        move_particles::<V, P, false>(model, dt, 0, new_v, velocities, positions, reference)
    }
}

/// Commits the wall's new velocity `vz` (from [`kick_wall`](super::kick_wall)) and moves it, half step back
/// included.
pub fn drift_wall(model: &Model, mv: &FireMove, wall: &mut TopWall, vz: Speed) {
    let mut z = wall.z.to_bits();
    if mv.back > 0 {
        let back = dt_of(model, mv.back);
        z -= shr_round(wall.vz.to_bits() as i128 * back as i128, DRIFT_SHIFT + 1) as i64;
    }
    z += shr_round(
        vz.to_bits() as i128 * dt_of(model, mv.scale) as i128,
        DRIFT_SHIFT,
    ) as i64;
    wall.vz = vz;
    wall.z = crate::units::Length::from_bits(z);
}
