//! polypack host: configuration, initial packing, the compaction protocol, packing analysis,
//! output files and the α sweep, around the deterministic `polypack-core` engine.

pub mod analysis;
pub mod atomic;
pub mod checkpoint;
pub mod cli;
pub mod comparison;
pub mod config;
pub mod config_file;
pub mod convergence;
pub mod figures;
pub mod interrupt;
pub mod lammps;
pub mod limits;
pub mod merge;
pub mod out_lock;
pub mod packing;
pub mod parallel;
pub mod placement;
pub mod progress;
pub mod protocol;
pub mod report;
pub mod resume;
pub mod scene;
pub mod seed_stats;
pub mod shared_sums;
pub mod shared_vectors;
pub mod sim;
pub mod spec;
pub mod spin_barrier;
pub mod step_error;
pub mod storage_order;
pub mod sweep;
pub mod sweep_record;
pub mod thread_share;
pub mod work_sharing;
