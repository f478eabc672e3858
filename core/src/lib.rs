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
//!
//! # Example
//! Two touching spheres of one class resting on the bottom wall under a light top wall; the
//! caller owns every buffer, and a step that needs more room says so as a value.
//! ```
//! use polypack_core::*;
//!
//! let half = Length::from_num(0.5);
//! let spec = ModelSpec {
//!     radii: &[half],
//!     masses: &[Ratio::ONE],
//!     box_x: Length::from_num(4),
//!     box_y: Length::from_num(4),
//!     damping: Ratio::from_num(0.5),
//!     damping_ratio_cap: Ratio::ZERO,
//!     drag: Ratio::ZERO,
//!     dt: Ratio::from_num(0.02),
//!     skin: Length::from_num(0.2),
//!     wall_mass: Ratio::ONE,
//!     wall_load: Force::from_num(0.001),
//!     wall_speed_cap: Speed::ZERO,
//!     gravity_kick: Speed::ZERO,
//! };
//! let model = Model::new(&spec)?;
//! let mut positions = [
//!     [Length::from_num(1.0), Length::from_num(2), half],
//!     [Length::from_num(1.99), Length::from_num(2), half],
//! ];
//! let mut velocities = [[Speed::ZERO; 3]; 2];
//! let mut wall = TopWall { z: Length::from_num(3), vz: Speed::ZERO };
//! // Buffers: per particle, per grid cell and per list entry (generous for two spheres).
//! let (mut forces, mut damp) = ([[0i64; 3]; 2], [0i64; 2]);
//! let (mut cell_start, mut cell_items, mut cell_of) = ([0u32; 512], [0u32; 2], [0u32; 2]);
//! let (mut list_start, mut list) = ([0u32; 3], [0u32; 8]);
//! let mut reference = [[Length::ZERO; 3]; 2];
//! let neighbors = NeighborList::new(NeighborBuffers {
//!     cell_start: &mut cell_start,
//!     cell_items: &mut cell_items,
//!     cell_of: &mut cell_of,
//!     list_start: &mut list_start,
//!     list: &mut list,
//!     reference: &mut reference,
//!     ids: &[],
//! });
//! let mut ws = Workspace { forces: &mut forces, damp: &mut damp, neighbors };
//! let mut state = State { positions: &mut positions, velocities: &mut velocities, wall: &mut wall };
//! let report = step(&model, &Uniform, &mut state, &mut ws)?;
//! assert!(report.rebuilt);
//! // The overlapping pair pushes apart along x, symmetrically, to the last bit.
//! assert!(velocities[0][0] < Speed::ZERO && velocities[1][0] > Speed::ZERO);
//! assert_eq!(velocities[0][0], -velocities[1][0]);
//! # Ok::<(), Error>(())
//! ```
#![no_std]
#![deny(unsafe_code)]
#![deny(missing_docs)]
#![warn(missing_debug_implementations)]
#![deny(clippy::float_arithmetic)]
#![warn(clippy::std_instead_of_core, clippy::alloc_instead_of_core)]

#[cfg(test)]
extern crate std;

#[cfg(test)]
mod test_rng;

pub mod classes;
pub mod contact_law;
pub mod contacts;
pub mod drift;
pub mod error;
pub mod fire;
pub mod hash;
pub mod image;
mod lanes;
pub mod model;
pub mod neighbor;
pub mod pair;
pub mod state;
pub mod step;
pub mod stepper;
pub mod sums;
pub mod units;
pub mod vectors;

pub use classes::{ClassMap, PerParticle, Uniform};
pub use contacts::{count_contacts, Contact, ContactPartner, ContactTotals};
pub use error::{Body, Error};
pub use fire::{Fire, FireModel, FireReport, FireSpec, FireSums, WallPower};
pub use model::{ForceKernel, Model, ModelSpec, PairListing, MAX_CLASSES};
pub use neighbor::{wrap_positions, ListState, NeighborBuffers, NeighborList};
pub use state::{State, TopWall};
pub use step::{
    accumulate_forces, check_state, drift_particles, drift_wall, kick_velocities, kick_wall, step,
    Checked, StepReport, Workspace,
};
pub use stepper::Stepper;
pub use sums::{ForceSums, SliceSums};
pub use units::{Force, Length, Ratio, Speed};
pub use vectors::{Vectors, VectorsMut};
