//! The compaction protocol: when a packing counts as finished, the loop that steps it there
//! with checkpoints, its progress lines, and the signals that stop it cleanly.

pub mod compaction;
pub mod interrupt;
pub(crate) mod progress;
pub mod stop;

pub use compaction::{compact, Progress, RunError};
pub use stop::{Phase, StopCriterion, Watch};
