//! The resolved configuration of one packing (every input that determines its bits), its job
//! identity, and the TOML file it is read from and recorded in.

pub(crate) mod file;
pub mod keys;
pub mod run_config;

pub use run_config::{init_fnv, RunConfig};
