//! Physics against analytic solutions and independent computations: collisions, drag,
//! energy, gravity, walls, FIRE relaxation, stability on stiff and extreme cases, the neighbour search against
//! brute force, the placement RNG stream, fuzz regressions and the golden files.

mod collision;
mod drag;
mod energy;
mod fuzz_regressions;
mod golden;
mod gravity;
mod neighbors;
mod relaxation;
mod rng;
mod stability;
mod walls;
