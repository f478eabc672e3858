//! Setting a packing up: physical parameters and the size classes (the paper's or any
//! requested distribution's), their reduction
//! to the core's units, the seeded gas placement, and the limits checked before allocating.

pub(crate) mod limits;
pub mod numerics;
pub mod packing;
pub mod physics;
pub mod placement;
pub mod sizes;
