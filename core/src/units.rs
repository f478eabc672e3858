//! Fixed-point formats of the reduced quantities, and the rounding arithmetic the kernels use.
//!
//! | quantity | type | unit | resolution | range |
//! |---|---|---|---|---|
//! | position, radius, overlap | [`Length`] = Q24.40 | `d_min` | 9.1e-13 | ±8.4e6 |
//! | velocity | [`Speed`] = Q16.48 | `d_min / T` | 3.6e-15 | ±32768 |
//! | force | [`Force`] = Q24.40 | `k_n d_min` | 9.1e-13 | ±8.4e6 |
//! | mass, time, damping, ratios | [`Ratio`] = Q32.32 | `m_min`, `T`, `sqrt(k_n m_min)` | 2.3e-10 | ±2.1e9 |
//!
//! Positions carry 40 fractional bits so that the slow creep of a heavily damped contact
//! (speeds ~1e-10 d_min/T, i.e. ~1e-12 d_min per step) still moves particles: with 32 bits
//! such a displacement rounds to zero every step and the packing freezes out of balance.
//!
//! Products are formed in `i128` and rounded to nearest (ties towards +∞) when narrowed;
//! plain truncation would bias every product downwards and make slow drifts.

use fixed::types::{I16F48, I24F40, I32F32};

/// A length (position, radius, overlap) in units of the smallest diameter, Q24.40.
pub type Length = I24F40;
/// A velocity in units of `d_min / T`, Q16.48.
pub type Speed = I16F48;
/// A force in units of `k_n d_min`, Q24.40.
pub type Force = I24F40;
/// A mass (`m_min`), time (`T`), damping (`sqrt(k_n m_min)`) or pure ratio, Q32.32.
pub type Ratio = I32F32;

/// Fractional bits of [`Length`].
pub const LENGTH_FRAC: u32 = 40;
/// Fractional bits of [`Ratio`].
pub const RATIO_FRAC: u32 = 32;
/// Fractional bits of [`Speed`].
pub const SPEED_FRAC: u32 = 48;
/// Fractional bits of [`Force`].
pub const FORCE_FRAC: u32 = 40;
/// Fractional bits of the per-class kick factors `dt / m`.
pub const KICK_FRAC: u32 = 60;
/// Fractional bits of reciprocals (`1/r` uses 31, the damping divisor 62).
pub const RECIP_FRAC: u32 = 62;

/// The largest power of two at most `x` (0 for 0): the bound of a quick range test, which
/// checks `x + bound < 2 bound` for all components at once with one `or`.
#[inline(always)]
pub(crate) const fn floor_power_of_two(x: u64) -> u64 {
    if x == 0 {
        0
    } else {
        1 << (63 - x.leading_zeros())
    }
}

/// `(a · b) >> shift`, rounded to nearest (ties towards +∞), as `i128`.
#[inline(always)]
pub const fn mul_round(a: i64, b: i64, shift: u32) -> i128 {
    let p = (a as i128) * (b as i128);
    (p + (1i128 << (shift - 1))) >> shift
}

/// `x >> shift` rounded to nearest (ties towards +∞).
#[inline(always)]
pub const fn shr_round(x: i128, shift: u32) -> i128 {
    (x + (1i128 << (shift - 1))) >> shift
}

#[cfg(test)]
// Tests compare against floating-point references computed independently of the kernels.
#[allow(clippy::float_arithmetic)]
mod tests {
    use super::*;

    #[test]
    fn mul_round_rounds_to_nearest_not_down() {
        // 3 * 3 / 4 = 2.25 -> 2 ; 3 * 5 / 4 = 3.75 -> 4 ; -3 * 5 / 4 = -3.75 -> -4
        assert_eq!(mul_round(3, 3, 2), 2);
        assert_eq!(mul_round(3, 5, 2), 4);
        assert_eq!(mul_round(-3, 5, 2), -4);
        // a tie (2.5) goes up, -2.5 goes to -2: ties towards +inf
        assert_eq!(mul_round(5, 1, 1), 3);
        assert_eq!(mul_round(-5, 1, 1), -2);
    }
}
