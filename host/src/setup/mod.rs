//! Setting a packing up: physical parameters and the paper's size classes, their reduction
//! to the core's units, the seeded gas placement, and the limits checked before allocating.

pub(crate) mod limits;
pub mod numerics;
pub mod packing;
pub mod physics;
pub mod placement;
