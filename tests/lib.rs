//! Integration tests of polypack, one test binary, grouped by layer: `physics` (the core's
//! stepping against analytic solutions and brute force), `host` (the host end to end) and
//! `faults` (bad input and bad states).

mod faults;
mod host;
mod physics;
mod support;
