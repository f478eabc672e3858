//! Overlap and inverse distance of a contact from the squared distance, without a square root
//! in the common case.
//!
//! With `S = R_i + R_j`, `ε = S² − r²` and `d₁ = ε / 2S`, the overlap `δ = S − r` solves
//! `δ = (ε + δ²) / 2S`, whose series in `τ = d₁ / S` is
//! `δ = d₁ (1 + τ/2 + τ²/2 + 5τ³/8 + 7τ⁴/8 + 21τ⁵/16 + 33τ⁶/16 + …)`, and `1/r = (1/S) Σ ηᵏ` with `η = δ / S`.
//! For `τ ≤ 2⁻⁷` (overlaps below ~0.8 % of `S`, the nearly rigid regime the engine is built
//! for) the truncation error is below `10⁻¹⁴ d₁`, under the Length resolution; larger
//! overlaps fall back to the exact integer square root and a division. Everything is integer
//! multiplication, so it is as deterministic as the rest.

use crate::units::LENGTH_FRAC;

/// Fractional bits of the series terms.
const Q: u32 = 62;
const ONE: u128 = 1 << Q;

/// Per class pair: `1 / S` and `1 / 2S` in Q2.62 (zero when `S < 1/2`, which disables the
/// series).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct PairInverse {
    inv_s: u64,
    inv_2s: u64,
}

impl PairInverse {
    /// Inverses of the contact distance `s` (raw Q32.32).
    pub(crate) fn new(s: i64) -> PairInverse {
        if s < 1 << (LENGTH_FRAC - 1) {
            return PairInverse::default();
        }
        let s = s as u128;
        PairInverse {
            inv_s: ((1u128 << (Q + LENGTH_FRAC)) / s) as u64,
            inv_2s: ((1u128 << (Q + LENGTH_FRAC)) / (2 * s)) as u64,
        }
    }
}

#[inline(always)]
fn mul(a: u128, b: u128) -> u128 {
    (a * b + (1 << (Q - 1))) >> Q
}

/// Overlap `S − r` (raw [`crate::Length`]) and `1/r` (raw, 31 fractional bits) of a pair in
/// contact, given `s` (raw Length), `s2 = s²` and `r2 = r² < s2` (raw, twice the fraction).
#[inline(always)]
pub(crate) fn overlap_and_inverse(s: i64, s2: u128, r2: u128, inv: PairInverse) -> (i64, i64) {
    let eps = (s2 - r2) >> LENGTH_FRAC; // Length
                                        // Series valid if d1 <= S / 128, i.e. eps <= S^2 / 64.
    if inv.inv_s != 0 && eps <= (s2 >> (LENGTH_FRAC + 6)) {
        let d1 = (eps * inv.inv_2s as u128) >> Q; // Length
        let tau = (d1 * inv.inv_s as u128) >> LENGTH_FRAC; // Q.62
        let mut p = 33 * ONE / 16;
        p = 21 * ONE / 16 + mul(tau, p);
        p = 7 * ONE / 8 + mul(tau, p);
        p = 5 * ONE / 8 + mul(tau, p);
        p = ONE / 2 + mul(tau, p);
        p = ONE / 2 + mul(tau, p);
        p = ONE + mul(tau, p);
        let delta = mul(d1, p); // Length
        let eta = (delta * inv.inv_s as u128) >> LENGTH_FRAC; // Q.62
        let mut q = ONE + eta;
        for _ in 0..4 {
            q = ONE + mul(eta, q);
        }
        let inv_r = mul(inv.inv_s as u128, q) >> (Q - 31);
        (delta as i64, inv_r as i64)
    } else {
        let r = r2.isqrt() as i64;
        (
            s - r,
            ((1u128 << (31 + LENGTH_FRAC)) / r.max(1) as u128) as i64,
        )
    }
}

#[cfg(test)]
// Tests compare against floating-point references computed independently of the kernels.
#[allow(clippy::float_arithmetic)]
mod tests {
    use super::*;

    fn exact(s: f64, r: f64) -> (f64, f64) {
        (s - r, 1.0 / r)
    }

    #[test]
    fn series_matches_the_square_root() {
        // Sweep S from 1 to 40 and overlaps from 1e-9 to 5 % of S (past the series range,
        // so the fallback is exercised too).
        let mut worst = (0.0f64, 0.0f64);
        for &s in &[1.0, 1.37, 2.5, 7.0, 40.0] {
            let sb = (s * 2f64.powi(40)) as i64;
            let inv = PairInverse::new(sb);
            for k in 0..200 {
                let frac = 1e-9 * 10f64.powf(k as f64 * 7.7 / 200.0);
                let rb = ((s * (1.0 - frac)) * 2f64.powi(40)) as i64;
                let s2 = (sb as u128) * (sb as u128);
                let r2 = (rb as u128) * (rb as u128);
                let (d, ir) = overlap_and_inverse(sb, s2, r2, inv);
                let (de, ire) = exact(sb as f64 / 2f64.powi(40), rb as f64 / 2f64.powi(40));
                let derr = (d as f64 / 2f64.powi(40) - de).abs();
                let ierr = ((ir as f64 / 2f64.powi(31)) - ire).abs();
                worst.0 = worst.0.max(derr);
                worst.1 = worst.1.max(ierr);
            }
        }
        // Overlap within 2 Length units, 1/r within 2 units of its 31 fractional bits.
        assert!(
            worst.0 <= 2.0 * 2f64.powi(-40),
            "overlap error {:e}",
            worst.0
        );
        assert!(worst.1 <= 2.0 * 2f64.powi(-31), "1/r error {:e}", worst.1);
    }
}
