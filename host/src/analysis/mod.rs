//! What a finished packing is: its structure (Φ, Z, rattlers, P(c)), the files that record
//! it, the statistics over seeds, the comparison with the paper, and when a numerical setting
//! counts as converged.

pub(crate) mod comparison;
pub(crate) mod convergence;
pub mod outputs;
pub mod profiles;
pub(crate) mod seed_stats;
pub(crate) mod snapshots;
pub mod structure;
pub mod summary;
