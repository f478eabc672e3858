//! Removal of a uniform horizontal drift.
//!
//! With frictionless walls and periodic x and y, nothing resists a uniform horizontal
//! translation of the whole packing. Leapfrog without damping conserves momentum exactly, but
//! the implicit dashpot divides each particle's kick by its own factor, so during transients
//! momentum is not conserved and a uniform drift can build up that no contact ever damps.
//! Subtracting the mass-weighted mean horizontal velocity changes no relative velocity and no
//! force: it is a change of frame, done in integers so it stays bit-exact.

use crate::classes::ClassMap;
use crate::model::Model;
use crate::units::Speed;

/// Subtracts the mass-weighted mean of `vx` and `vy` from every particle. Returns the
/// removed velocity.
pub fn remove_horizontal_drift<C: ClassMap>(
    model: &Model,
    classes: &C,
    velocities: &mut [[Speed; 3]],
) -> [Speed; 2] {
    let mut momentum = [0i128; 2];
    let mut mass = 0i128;
    for (i, v) in velocities.iter().enumerate() {
        let m = model.mass[classes.class_of(i)] as i128;
        mass += m;
        for k in 0..2 {
            momentum[k] += m * v[k].to_bits() as i128;
        }
    }
    if mass == 0 {
        return [Speed::ZERO; 2];
    }
    // Rounded to nearest; |mean| never exceeds the largest |v|, so it fits.
    let mean = momentum.map(|p| ((2 * p + mass).div_euclid(2 * mass)) as i64);
    for v in velocities.iter_mut() {
        for k in 0..2 {
            v[k] = Speed::from_bits(v[k].to_bits() - mean[k]);
        }
    }
    mean.map(Speed::from_bits)
}
