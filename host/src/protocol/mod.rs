//! The protocol: the compaction and how a packing ends (FIRE relaxation or the damped settle
//! phase), when it counts as finished, the loops that step it there with checkpoints, its
//! progress lines, and the signals that stop it cleanly.

pub mod compaction;
pub mod hooks;
pub mod interrupt;
pub mod progress;
pub mod relax_settings;
pub mod relaxation;
pub mod report;
pub mod stop;

pub use compaction::{compact, RunError};
pub use hooks::Hooks;
pub use relax_settings::{
    wall_power_from_name, wall_power_name, Masses, Method, RelaxSettings, WALL_POWER_NAMES,
};
pub use relaxation::pack;
pub use report::{Detail, Progress};
pub use stop::{Phase, StopCriterion, Watch};
