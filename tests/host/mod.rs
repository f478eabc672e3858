//! The host end to end: the `host` command, packing analysis on lattices, figures, LAMMPS
//! files, the storage order and the threaded step.

mod analysis;
pub mod cli;
mod figures;
mod lammps;
mod storage_order;
mod threads;
