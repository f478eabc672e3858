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

/// The body an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Body {
    /// A particle, by index.
    Particle(usize),
    /// The bottom wall at z = 0.
    BottomWall,
    /// The top wall.
    TopWall,
    /// No body: a quantity of the scene as a whole (built in [`crate::Model::new`]).
    Scene,
}

impl fmt::Display for Body {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Body::Particle(i) => write!(f, "particle {i}"),
            Body::BottomWall => f.write_str("the bottom wall"),
            Body::TopWall => f.write_str("the top wall"),
            Body::Scene => f.write_str("the scene"),
        }
    }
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
        /// The body whose quantity it is.
        body: Body,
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
        /// The particle or the top wall.
        body: Body,
        /// Its speed component, Q16.48 bits.
        speed_bits: i64,
        /// The limit, Q16.48 bits.
        limit_bits: i64,
    },
    /// Two bodies overlap by more than half the sum of their radii (or a particle by more than
    /// its radius into a wall): the contact model no longer applies.
    ExcessiveOverlap {
        /// The particle.
        i: usize,
        /// What it overlaps: another particle or a wall.
        with: Body,
    },
    /// A particle lies outside the cell the neighbour search can bin: x and y must be in
    /// `[0, L)`, z within `±2^20 d_min`.
    OutOfBox {
        /// The particle or the top wall.
        body: Body,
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
            Error::Overflow { quantity, body } => {
                write!(f, "fixed-point overflow of {quantity} at {body}")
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
                body,
                speed_bits,
                limit_bits,
            } => write!(
                f,
                "blow-up: {body} speed {} exceeds the limit {} d_min/T",
                crate::units::Speed::from_bits(speed_bits),
                crate::units::Speed::from_bits(limit_bits)
            ),
            Error::OutOfBox { body, axis } => write!(
                f,
                "{body} lies outside the cell along {} (x and y must be in [0, L), z within 2^20 d_min)",
                ["x", "y", "z"][axis.min(2)]
            ),
            Error::ExcessiveOverlap { i, with } => match with {
                Body::Particle(j) => write!(
                    f,
                    "particles {i} and {j} overlap by more than half their radii sum"
                ),
                wall => write!(f, "particle {i} overlaps {wall} by more than its radius"),
            },
        }
    }
}

impl core::error::Error for Error {}
