//! Files: atomic writes, CSV tables, checkpoints, LAMMPS data files, NumPy archives and the
//! lock on an output directory.

pub(crate) mod atomic;
pub mod checkpoint;
pub mod csv_table;
pub mod lammps;
pub mod npz;
pub mod out_lock;
