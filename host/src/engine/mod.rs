//! The simulation the protocol steps: the core's state and buffers owned in one place, a
//! spatial storage order for the cache, and the threaded step.

pub mod simulation;
pub mod step_error;
pub mod storage_order;
pub(crate) mod threaded;
