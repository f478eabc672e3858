//! polypack-core: deterministic, fixed-point discrete-element stepping of frictionless,
//! polydisperse spheres between a fixed bottom wall and a stress-controlled top wall, in a box
//! periodic in x and y.
//!
//! Everything works on caller-provided buffers: no allocation, no floating point.
//!
//! # Units
//! All quantities are *reduced*: length in units of the smallest diameter `d_min`, mass in
//! units of the smallest particle mass `m_min`, time in units of `T = sqrt(m_min / k_n)`.
//! Hence the contact stiffness is exactly 1 and forces are in units of `k_n d_min`.
//! See [`units`] for the fixed-point formats.
//!
//! # Determinism
//! Every sum is an integer sum, so the result does not depend on the order in which contacts
//! are visited: any split of the work gives the same bits.
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![warn(missing_debug_implementations)]
#![deny(clippy::float_arithmetic)]

#[cfg(test)]
extern crate std;

pub mod classes;
pub mod contacts;
pub mod drift;
pub mod error;
pub mod hash;
pub mod model;
pub mod neighbor;
mod overlap;
pub mod pair;
pub mod state;
pub mod step;
pub mod sums;
pub mod units;
pub mod vectors;

pub use classes::{ClassMap, PerParticle, Uniform};
pub use contacts::{count_contacts, Contact, ContactPartner, ContactTotals};
pub use error::{Body, Error};
pub use model::{Model, ModelSpec, MAX_CLASSES};
pub use neighbor::{ListState, NeighborBuffers, NeighborList};
pub use state::{State, TopWall};
pub use step::{
    accumulate_forces, drift_particles, drift_wall, kick_velocities, kick_wall, step, StepReport,
    Workspace,
};
pub use sums::{ForceSums, SliceSums};
pub use units::{Force, Length, Ratio, Speed};
pub use vectors::{Vectors, VectorsMut};
