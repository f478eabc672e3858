//! When a numerical setting counts as converged: its error against the tight reference of
//! `host convergence` (Φ and `Z_mech`), small against the spread between seeds.

/// Largest Φ error a setting may have to count as converged.
pub const PHI_TOLERANCE: f64 = 0.002;
/// Largest `Z_mech` error a setting may have to count as converged.
pub const Z_TOLERANCE: f64 = 0.02;
