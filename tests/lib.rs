//! Integration tests of polypack: physics against analytic solutions, neighbour search against
//! brute force, and the host's protocol end to end. One test binary, a module per area.

mod analysis;
mod cli;
mod collision;
mod drag;
mod energy;
mod faults;
mod figures;
mod fuzz_regressions;
mod golden;
mod gravity;
mod lammps;
mod neighbors;
mod rng;
mod stability;
mod storage_order;
mod support;
mod threads;
mod walls;
