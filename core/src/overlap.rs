//! Overlap and inverse distance of a contact from the squared distance, without a square root
//! in the common case.
//!
//! With `S = R_i + R_j`, `ε = S² − r²` and `d₁ = ε / 2S`, the overlap `δ = S − r` solves
//! `δ = (ε + δ²) / 2S`, whose series in `τ = d₁ / S` is
//! `δ = d₁ (1 + τ/2 + τ²/2 + 5τ³/8 + 7τ⁴/8 + 21τ⁵/16 + 33τ⁶/16 + …)`, and `1/r = (1/S)(1 + η)(1 + η²)(1 + η⁴)` with `η = δ / S`.
//! For `τ ≤ 2⁻⁷` (overlaps below ~0.8 % of `S`, the nearly rigid regime the engine is built
//! for) the truncation error is below `10⁻¹⁴ d₁`, under the Length resolution; larger
//! overlaps fall back to the exact integer square root and a division. Everything is integer
//! multiplication, so it is as deterministic as the rest.

use crate::units::LENGTH_FRAC;

/// Fractional bits of the series terms.
const Q: u32 = 62;
const ONE: u64 = 1 << Q;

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

/// `a · b` in Q.62, rounded to nearest. Operands fit a u64 (see the bounds below),
/// so one 64×64→128 multiply does it.
#[inline(always)]
fn mul(a: u64, b: u64) -> u64 {
    ((a as u128 * b as u128 + (1 << (Q - 1))) >> Q) as u64
}

/// Overlap `S − r` (raw [`crate::Length`]) and `1/r` (raw, 31 fractional bits) of a pair in
/// contact, given `s` (raw Length), `s2 = s²` and `r2 = r² < s2` (raw, twice the fraction).
#[inline(always)]
pub(crate) fn overlap_and_inverse(s: i64, s2: u128, r2: u128, inv: PairInverse) -> (i64, i64) {
    let eps = (s2 - r2) >> LENGTH_FRAC; // Length
                                        // Series valid if d1 <= S / 128, i.e. eps <= S^2 / 64. Then (S < 2^13 d_min) eps < 2^60,
                                        // d1 < 2^46, tau and eta < 2^55, the polynomials < 2^64: every operand fits a u64.
    if inv.inv_s != 0 && eps <= (s2 >> (LENGTH_FRAC + 6)) {
        let eps = eps as u64;
        let d1 = ((eps as u128 * inv.inv_2s as u128) >> Q) as u64; // Length
        let tau = ((d1 as u128 * inv.inv_s as u128) >> LENGTH_FRAC) as u64; // Q.62
                                                                            // Estrin's scheme: three multiplications deep instead of seven (the latency of this
                                                                            // chain is most of a contact's cost).
        let t2 = mul(tau, tau);
        let t4 = mul(t2, t2);
        let a = ONE + tau / 2;
        let b = ONE / 2 + mul(tau, ONE / 8 * 5);
        let c = ONE / 8 * 7 + mul(tau, ONE / 16 * 21);
        let d = ONE / 16 * 33;
        let p = a + mul(t2, b) + mul(t4, c + mul(t2, d));
        let delta = mul(d1, p); // Length
        let eta = ((delta as u128 * inv.inv_s as u128) >> LENGTH_FRAC) as u64; // Q.62
                                                                               // 1 / (1 − η) = (1 + η)(1 + η²)(1 + η⁴) + O(η⁸).
        let e2 = mul(eta, eta);
        let e4 = mul(e2, e2);
        let q = mul(mul(ONE + eta, ONE + e2), ONE + e4);
        let inv_r = mul(inv.inv_s, q) >> (Q - 31);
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
