//! The dynamic state on caller-provided buffers.

use crate::units::{Length, Speed};

/// The top wall: a plane normal to z that moves under the applied load and the particle forces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TopWall {
    /// Height of the wall plane.
    pub z: Length,
    /// Its velocity along z.
    pub vz: Speed,
}

/// Positions and velocities of all particles plus the top wall. Positions in x and y lie in
/// `[0, L)` (during a run of a [`crate::Stepper`] they may leave it by up to half the
/// neighbour skin, [`crate::image`]); z is measured from the bottom wall.
#[derive(Debug)]
pub struct State<'a> {
    /// Particle centres.
    pub positions: &'a mut [[Length; 3]],
    /// Particle velocities (at the half step: the integrator is leapfrog).
    pub velocities: &'a mut [[Speed; 3]],
    /// The top wall.
    pub wall: &'a mut TopWall,
}
