//! The one error type of the core.

use core::fmt;

/// Which caller-provided buffer was too small.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Buffer {
    /// Per-particle arrays (positions, velocities, classes, forces, ...).
    Particles,
    /// Grid cell offsets.
    GridCells,
    /// Verlet neighbour list entries.
    NeighborList,
    /// Contact list entries.
    Contacts,
}

/// Everything that can go wrong in the core. Every variant is a value: the core never panics
/// on bad input and never wraps silently.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error {
    /// A caller-provided buffer holds fewer than `needed` elements.
    BufferTooSmall {
        /// Which buffer.
        buffer: Buffer,
        /// Elements needed.
        needed: usize,
        /// Elements provided.
        provided: usize,
    },
    /// A fixed-point quantity left its representable range.
    Overflow {
        /// What overflowed.
        quantity: &'static str,
        /// The particle involved (`usize::MAX` for the top wall or none).
        particle: usize,
    },
    /// The time step exceeds the stability bound (both in reduced time units, raw Q32.32).
    UnstableTimeStep {
        /// The requested step, Q32.32 bits.
        dt_bits: i64,
        /// The largest stable step, Q32.32 bits.
        bound_bits: i64,
    },
    /// A parameter is out of its allowed range.
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// What is allowed.
        allowed: &'static str,
    },
    /// A particle moved faster than the step can resolve: the run is blowing up.
    BlowUp {
        /// The particle (`usize::MAX` for the top wall).
        particle: usize,
        /// Its speed component, Q16.48 bits.
        speed_bits: i64,
        /// The limit, Q16.48 bits.
        limit_bits: i64,
    },
    /// Two bodies overlap by more than half the sum of their radii (or a particle by more than
    /// its radius into a wall): the contact model no longer applies.
    ExcessiveOverlap {
        /// First particle.
        i: usize,
        /// Second particle, or `usize::MAX` for a wall.
        j: usize,
    },
    /// A particle lies outside the cell the neighbour search can bin: x and y must be in
    /// `[0, L)`, z within `±2^20 d_min`.
    OutOfBox {
        /// The particle.
        particle: usize,
        /// The axis (0, 1, 2 for x, y, z).
        axis: usize,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::BufferTooSmall {
                buffer,
                needed,
                provided,
            } => write!(
                f,
                "buffer {buffer:?} too small: {needed} elements needed, {provided} provided"
            ),
            Error::Overflow { quantity, particle } => {
                write!(
                    f,
                    "fixed-point overflow of {quantity} at particle {particle}"
                )
            }
            Error::UnstableTimeStep {
                dt_bits,
                bound_bits,
            } => write!(
                f,
                "time step {} T exceeds the stability bound {} T",
                crate::units::Ratio::from_bits(dt_bits),
                crate::units::Ratio::from_bits(bound_bits)
            ),
            Error::InvalidParameter { name, allowed } => {
                write!(f, "invalid parameter {name}: allowed {allowed}")
            }
            Error::BlowUp {
                particle,
                speed_bits,
                limit_bits,
            } => write!(
                f,
                "blow-up: particle {particle} speed {} exceeds the limit {} d_min/T",
                crate::units::Speed::from_bits(speed_bits),
                crate::units::Speed::from_bits(limit_bits)
            ),
            Error::OutOfBox { particle, axis } => write!(
                f,
                "particle {particle} lies outside the cell along {} (x and y must be in [0, L), z within 2^20 d_min)",
                ["x", "y", "z"][axis.min(2)]
            ),
            Error::ExcessiveOverlap { i, j } => {
                if j == usize::MAX {
                    write!(f, "particle {i} overlaps a wall by more than its radius")
                } else {
                    write!(
                        f,
                        "particles {i} and {j} overlap by more than half their radii sum"
                    )
                }
            }
        }
    }
}

impl core::error::Error for Error {}
