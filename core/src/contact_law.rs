//! The normal contact law of a pair, as the force per unit separation `G`: the force on `j`
//! from `i` is `G (x_j − x_i)`.
//!
//! With `S = R_i + R_j`, `r = |x_j − x_i| < S` and `q = S/r − 1`, the elastic force
//! `k (S − r)` along the unit normal is `k q (x_j − x_i)`: no square root and no division
//! if `q` comes from `r²`. With `u = (S² − r²)/S²`,
//! `S/r = (1 − u)^(−1/2) = Σ C(2k, k)/4^k u^k`, so
//! `q = u/2 + 3u²/8 + 5u³/16 + 35u⁴/128 + 63u⁵/256 + 231u⁶/1024 + 429u⁷/2048 + …`;
//! for `u ≤ 2⁻⁶` (overlaps below ~0.8 % of `S`, the nearly rigid regime) these seven terms
//! leave less than `6435/32768 · 2⁻⁴⁸ < 2⁻⁵⁰` out: a 64th of a force unit at `S = 16 d_min`.
//! Beyond, a cold path takes the exact integer square root and one division.
//!
//! The series runs in Q.52 (52 fractional bits): every product in it is one of two numbers
//! below 2⁵², truncated to its high 52 bits, which is what an AVX-512 IFMA lane computes
//! (`vpmadd52huq`), so the force kernel evaluates eight contacts at once on such lanes with
//! the same bits. Eight truncations put `q` at most 2⁻⁴⁹ low: an eighth of a force unit at
//! `S = 16`.
//!
//! The dashpot's `c δ̇` along the normal is `c (v·d) / r²` per unit separation, and
//! `S²/r² = (1 + q)²` exactly, so it is `(c/S²) (v·d) (1 + q)²`: per class pair one
//! normalised `c/S²`.
//!
//! `q` (from the series, shifted up) and `G` are Q.64 (64 fractional bits): the dashpot's
//! products are the high words of 64×64 multiplies, truncated; the force vector is rounded to
//! nearest.

use crate::units::{FORCE_FRAC, LENGTH_FRAC};

/// The version of this contact law's arithmetic, as packings record it: a trajectory's bits
/// depend on it, so it is part of every job (1 was the overlap series with `1/r`, 2 the
/// series in Q.64).
pub const VERSION: u64 = 3;

/// Fractional bits of `q` and `G`.
pub(crate) const Q: u32 = 64;

/// Fractional bits of the series' `u` and partial sums: a lane's multiply width.
pub(crate) const LIMB: u32 = 52;

/// `C(2k, k) / 4^k` for k = 1..7 in Q.52: 1/2, 3/8, 5/16, 35/128, 63/256, 231/1024,
/// 429/2048.
pub(crate) const SERIES: [u64; 7] = [
    1 << 51,
    3 << 49,
    5 << 48,
    35 << 45,
    63 << 44,
    231 << 42,
    429 << 41,
];

/// The series holds while `S² − r² ≤ S² >> SERIES_RANGE`, i.e. `u ≤ 2⁻⁶`.
pub(crate) const SERIES_RANGE: u32 = 6;

/// Shift from `G · d` (Q.64 times raw Length) to raw Force: `k = 1` in reduced units.
const FORCE_SHIFT: u32 = Q + LENGTH_FRAC - FORCE_FRAC;

/// Smallest bit length of `S²` the series takes (`S ≥ 2⁻¹³·⁵ d_min`; smaller pairs, which no
/// scene of the host has, take the cold path).
const SERIES_BITS: u32 = 53;

/// One class pair's constants.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct PairLaw {
    /// `S²`, raw (twice the Length fraction).
    s2: u128,
    /// Largest `S² − r²` of the series (0: none).
    series_max: u128,
    /// `S² − r²` is shifted right by this (`L − 53`, `L` the bit length of `S²`, below 64 for
    /// a pair with the series) to below 2⁴⁷ ...
    pre: u32,
    /// ... and multiplied by `2^(51 + L) / S²` (in (2^51, 2^52)) to give `u` in Q.52 as the
    /// product's high 52 bits.
    inv_s2: u64,
    /// `c / S²` normalised into (2^61, 2^63) (0 without a dashpot) ...
    coef_s2: i64,
    /// ... and the shift that gives `(c/S²)(v·d)` in Q.64 from `coef_s2 · (v·d)`.
    coef_shift: u32,
}

/// Bit length of `x`.
fn bits(x: u128) -> u32 {
    128 - x.leading_zeros()
}

/// The 64 leading bits of `x` (`x · 2^(64 − bits(x))`, truncated), for the table set-up.
fn top64(x: u128) -> u64 {
    let l = bits(x);
    if l > 64 {
        (x >> (l - 64)) as u64
    } else {
        (x << (64 - l)) as u64
    }
}

/// The high word of `a · b`: their product in Q.64 when both are.
#[inline(always)]
fn mul_hi(a: u64, b: u64) -> u64 {
    ((a as u128 * b as u128) >> 64) as u64
}

/// Bits 52 and up of `a · b` for `a, b < 2⁵²`: their product in Q.52 when both are (an IFMA
/// lane's `vpmadd52huq`). The series' definition; [`series`] computes it as a 64-bit high
/// word.
#[cfg(test)]
fn mul_hi52(a: u64, b: u64) -> u64 {
    ((a as u128 * b as u128) >> LIMB) as u64
}

impl PairLaw {
    /// The constants of a pair of contact distance `s` (raw Length, > 0) and dashpot
    /// coefficient `coef` (raw Q32.32, ≥ 0); `None` for a dashpot too strong for the pair's
    /// size to scale (`c/S²` from about 2^44 in reduced units: no scene comes near).
    pub(crate) fn new(s: i64, coef: i64) -> Option<PairLaw> {
        let s2 = (s as i128 * s as i128) as u128;
        let l = bits(s2);
        let coef_bits = bits(coef.max(0) as u128);
        // K = c · 2^(126 − bits(c)) / top64(S²) ≈ (c/S²) 2^(62 + L − bits(c)) lies in
        // (2^61, 2^63), and (v·d) K >> (L − bits(c) − 2) is (c/S²)(v·d) in Q.64 (the raw
        // scales, 2^32 for c, 2^48 for v·d and 2^80 for S², cancel with Q's 2^64).
        let (coef_s2, coef_shift) = if coef > 0 {
            let k = (((coef as u128) << (126 - coef_bits)) / top64(s2) as u128) as i64;
            // The shift is at least 1, so the kernel's rounding needs no branch.
            (k, l.checked_sub(coef_bits + 2).filter(|&x| x >= 1)?)
        } else {
            // No dashpot (in a damped model, a pair whose capped damping rounds to zero):
            // 0 · (v·d) is 0 at any shift of at least 1.
            (0, 1)
        };
        // The shift below 64 lets the force loop shift S² − r² as two words. A valid model's
        // S is below 2^54 raw (radii at most 4096 d_min), far inside.
        let series = (SERIES_BITS..SERIES_BITS + 64).contains(&l);
        Some(PairLaw {
            s2,
            series_max: if series { s2 >> SERIES_RANGE } else { 0 },
            pre: l.saturating_sub(SERIES_BITS),
            // 2^115 / top64 = 2^(51 + L) / S², in (2^51, 2^52]: 2^52 only for a power of two,
            // kept just below.
            inv_s2: ((1u128 << 115) / top64(s2).max(1) as u128).min((1 << LIMB) - 1) as u64,
            coef_s2,
            coef_shift,
        })
    }

    /// `S²` (raw) and, if the pair takes the series, its shift and inverse: what
    /// [`crate::lanes`] reads.
    pub(crate) fn lane_constants(&self) -> (u128, Option<(u32, u64)>) {
        (
            self.s2,
            (self.series_max > 0).then_some((self.pre, self.inv_s2)),
        )
    }

    /// `q = S/r − 1` in Q.64 for a pair in contact, `r2 = r² < S²` (raw), `4 r² ≥ S²`: the
    /// force loop's [`Self::series_q`], else [`Self::deep_q`], in one call (for the tests).
    #[cfg(test)]
    pub(crate) fn q(&self, r2: u128) -> u64 {
        self.series_q(r2).unwrap_or_else(|| self.q_exact(r2))
    }

    /// [`Self::q`] where the series holds (`S² − r² ≤ S² / 2^6`, so `4 r² > S²` there and a
    /// caller's test of too deep an overlap can wait for the `None`), for `r2 < S²`.
    #[inline(always)]
    pub(crate) fn series_q(&self, r2: u128) -> Option<u64> {
        let eps = self.s2 - r2;
        (eps <= self.series_max)
            .then(|| series(shr_below_64(eps, self.pre), self.inv_s2) << LIMB_UP)
    }

    /// [`Self::q`] past the series' range, or `None` for `r < S/2` (`4 r² < S²`).
    #[cold]
    pub(crate) fn deep_q(&self, r2: u128) -> Option<u64> {
        (r2 << 2 >= self.s2).then(|| self.q_exact(r2))
    }

    /// The cold path: `(S − r)/r` from the integer square root, for large overlaps.
    #[cold]
    fn q_exact(&self, r2: u128) -> u64 {
        let r = r2.isqrt();
        let s = self.s2.isqrt();
        // r ≥ S/2, so q ≤ 1; kept just below 1 to stay a Q.64 fraction.
        (((s - r) << Q) / r.max(1)).min(u64::MAX as u128) as u64
    }

    /// `c/S²` normalised into (2^61, 2^63) (0 without a dashpot) and the shift that gives
    /// `(c/S²)(v·d)` in Q.64 from its product with `v·d`: what [`crate::lanes`] reads.
    pub(crate) fn dashpot_constants(&self) -> (i64, u32) {
        (self.coef_s2, self.coef_shift)
    }

    /// `(c/S²) (v·d)` in Q.64, rounded to nearest: the dashpot before its `(1 + q)²`.
    #[inline(always)]
    pub(crate) fn scaled_dot(&self, dot: i64) -> i128 {
        // |dot| < 2^63 and coef_s2 < 2^63: the product fits an i128.
        shr_round(dot as i128 * self.coef_s2 as i128, self.coef_shift)
    }

    /// `(c/S²) (v·d) (1 + q)²` in Q.64, `dot` the raw `v·d` with 48 fractional bits (Speed
    /// times Length, less one Length fraction): the dashpot's force per unit separation
    /// (negative for an approaching pair, whose dashpot pushes it apart). `None` past an
    /// i128.
    #[inline(always)]
    pub(crate) fn dashpot(&self, dot: i64, q: u64) -> Option<i128> {
        let t = self.scaled_dot(dot);
        match i64::try_from(t) {
            // (1 + q)² = 1 + (2q + q²): t + t (2q + q²), the bracket in Q.64 below 2 (q is
            // below 2⁻⁶ but in the cold path).
            Ok(t) if q < 1 << 62 => {
                // No wrap (q < 2^62); a u64 sum, as a u128 one made `t v` a 128-bit multiply.
                let v = (q << 1).wrapping_add(mul_hi(q, q));
                Some(t as i128 + ((t as i128 * v as i128) >> 64))
            }
            _ => strong_dashpot(t, q),
        }
    }
}

/// `q` in Q.52 from `x = (S² − r²) >> pre` (below 2⁴⁷) and `inv = 2^(51 + L) / S²`: the
/// series, by Horner from its highest term (every partial sum stays below 1).
#[inline(always)]
pub(crate) fn series(x: u64, inv: u64) -> u64 {
    // mul_hi(a << 12, b) is mul_hi52(a, b) for a below 2^52 (here below 2^47 and 2^46):
    // one multiply's high word, with the shift of u done once.
    let up = LIMB_UP;
    let u = mul_hi(x << up, inv);
    let u_up = u << up;
    let mut acc = SERIES[6];
    for &c in SERIES[..6].iter().rev() {
        acc = c + mul_hi(u_up, acc);
    }
    mul_hi(u_up, acc)
}

/// `(x >> s) as u64` for `s < 64`: with the shift known to be below 64 it is one `shrd` (the
/// 128-bit shift of an unknown `s` also tests `s ≥ 64` and selects).
#[inline(always)]
fn shr_below_64(x: u128, s: u32) -> u64 {
    (x >> (s & 63)) as u64
}

/// `64 − LIMB`: the shift from a Q.52 number to Q.64.
const LIMB_UP: u32 = 64 - LIMB;

/// The dashpot of a `t` past an i64 (a literal dashpot at speed) or a large `q`: in i128
/// with checked products; `None` if a result leaves it.
#[cold]
fn strong_dashpot(t: i128, q: u64) -> Option<i128> {
    let half = ((1u128 << Q) + q as u128) >> 1; // (1 + q) / 2 < 1 in Q.64
    let w = ((half * half) >> 64) as i128; // (1 + q)² / 4 in Q.64: (1 + q)² in Q.62
    let hi = t >> 62;
    let lo = t - (hi << 62);
    hi.checked_mul(w)?.checked_add((lo * w) >> 62)
}

/// `x / 2^s` rounded to nearest, `s ≥ 1`.
#[inline(always)]
fn shr_round(x: i128, s: u32) -> i128 {
    (x + (1 << (s - 1))) >> s
}

/// `v·d` with 48 fractional bits from `dv` (raw Speed) and `d` (raw Length): the sum of the
/// three products shifted right by the Length fraction, or `None` past an i64.
#[inline(always)]
pub(crate) fn normal_speed(dv: &[i64; 3], d: &[i64; 3]) -> Option<i64> {
    let dot: i128 = (0..3).map(|k| dv[k] as i128 * d[k] as i128).sum();
    // `dot >> 40` fits an i64 exactly when bits 103 and up are all equal: the high word
    // shifted by 39 is 0 or −1 (one test, not a sign-extension compare of two words).
    if ((dot >> 64) as i64 >> (LENGTH_FRAC - 1)).wrapping_add(1) as u64 > 1 {
        return None;
    }
    // The same value from the sum's two words: bits 40 to 103. Taken from `try_from`'s value,
    // LLVM folds the i64 back into the i128 and multiplies all 128 bits of it by `c/S²`
    // (three multiplies for one).
    Some(((((dot >> 64) as u64) << (64 - LENGTH_FRAC)) | (dot as u64 >> LENGTH_FRAC)) as i64)
}

/// The force vector on `j` from `i` of a contact of overlap `q` whose dashpot term is
/// `dashpot` (0 without one): [`force_vector`] of `G = q − dashpot`. With `reversed`, as
/// the pair's owner `j` computes it from its own side, `−G · (−d)` ([`force_vector_from`]).
#[inline(always)]
pub(crate) fn contact_force(
    q: u64,
    dashpot: i128,
    d: &[i64; 3],
    reversed: bool,
) -> Option<[i64; 3]> {
    let g = q as i128 - dashpot;
    if (0..1i128 << 63).contains(&g) {
        // G as an i64 from its operands' low words (exact, G fits): from `g as i64` LLVM
        // folds back into the i128 and makes each product a 128-bit multiply of three.
        let g = (q as i64).wrapping_sub(dashpot as i64);
        return Some(d.map(|dk| round_product(g, dk, reversed)));
    }
    force_vector_from(g, d, reversed)
}

/// [`contact_force`] without a dashpot: the force vector of `G = q`.
#[inline(always)]
pub(crate) fn undamped_force(q: u64, d: &[i64; 3], reversed: bool) -> Option<[i64; 3]> {
    if q < 1 << 63 {
        // `black_box` hides that `q` is not negative, which makes LLVM multiply it unsigned
        // (two instructions more per component).
        let g = core::hint::black_box(q as i64);
        return Some(d.map(|dk| round_product(g, dk, reversed)));
    }
    force_vector_from(q as i128, d, reversed)
}

/// `g · dk / 2^64`, rounded to nearest, half up: a force component; with `reversed`, half
/// down, which is `−round(g · (−dk))`, the component as the other side of the pair rounds it
/// (`−⌊(−p + 2^63) / 2^64⌋ = ⌊(p + 2^63 − 1) / 2^64⌋`), without a branch.
#[inline(always)]
fn round_product(g: i64, dk: i64, reversed: bool) -> i64 {
    let half = (1i128 << (FORCE_SHIFT - 1)) - i128::from(reversed);
    ((g as i128 * dk as i128 + half) >> FORCE_SHIFT) as i64
}

/// The force vector on `j` from `i`, `G · d` (raw Force, rounded to nearest), or `None`
/// when a component leaves the range of an i64.
#[inline(always)]
pub(crate) fn force_vector(g: i128, d: &[i64; 3]) -> Option<[i64; 3]> {
    force_vector_from(g, d, false)
}

/// [`force_vector`], or with `reversed` the same force as the other side of the pair
/// computes it, `−G · (−d)`: its components rounded half down.
#[inline(always)]
pub(crate) fn force_vector_from(g: i128, d: &[i64; 3], reversed: bool) -> Option<[i64; 3]> {
    // 0 ≤ G < 2^63 (a force per separation below k/2) and |d_k| < 2^53: one imul each, and
    // the rounded high word fits.
    if (0..1i128 << 63).contains(&g) {
        let g = g as i64;
        return Some(d.map(|dk| round_product(g, dk, reversed)));
    }
    let mut f = [0i64; 3];
    for k in 0..3 {
        let p = g.checked_mul(d[k] as i128)?;
        let rounded = if reversed {
            shr_round(p.checked_neg()?, FORCE_SHIFT).checked_neg()?
        } else {
            shr_round(p, FORCE_SHIFT)
        };
        f[k] = i64::try_from(rounded).ok()?;
    }
    Some(f)
}

#[cfg(test)]
// Tests compare against floating-point references computed independently of the kernel.
#[allow(clippy::float_arithmetic)]
mod tests {
    use super::*;

    const L: f64 = (1u64 << LENGTH_FRAC) as f64;

    /// A pair at contact distance `s` (d_min) and distance `s (1 − frac)` along a fixed
    /// oblique direction: its raw separation and r².
    fn pair(s: f64, frac: f64) -> ([i64; 3], u128) {
        let dir = [0.48f64, -0.6, 0.64];
        let norm = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
        let r = s * (1.0 - frac);
        let d = dir.map(|c| (c / norm * r * L) as i64);
        let r2 = d.iter().map(|&x| (x as i128 * x as i128) as u128).sum();
        (d, r2)
    }

    /// The elastic force vector against `k (S − r) d / r` in f64 from the same integers, over
    /// S = 1..40 d_min and overlaps from 1e-9 to 5 % of S (past the series into the cold
    /// path): within half a force unit in the series (rounding), within one and a tenth
    /// in the cold path (the integer square root's floor). The f64 reference is good to
    /// ~2⁻²⁰ units here.
    #[test]
    fn the_elastic_force_matches_the_square_root_within_a_unit() {
        let (mut series, mut cold): (f64, f64) = (0.0, 0.0);
        for &s in &[1.0, 1.37, 2.5, 7.0, 40.0] {
            let sb = (s * L) as i64;
            let law = PairLaw::new(sb, 0).expect("law");
            for k in 0..200 {
                let frac = 1e-9 * 10f64.powf(k as f64 * 7.7 / 200.0);
                let (d, r2) = pair(s, frac);
                let f = force_vector(law.q(r2) as i128, &d).expect("in range");
                let r = (r2 as f64).sqrt();
                let s2 = sb as u128 * sb as u128;
                let worst = if s2 - r2 <= s2 >> SERIES_RANGE {
                    &mut series
                } else {
                    &mut cold
                };
                for c in 0..3 {
                    let exact = (sb as f64 - r) * d[c] as f64 / r;
                    *worst = worst.max((f[c] as f64 - exact).abs());
                }
            }
        }
        // Half a unit of rounding, plus the reference's own error (r² has 91 bits: its f64
        // square root is off by up to ~2⁻⁸ units at S = 40).
        assert!(
            series <= 0.51,
            "worst error in the series {series} force units"
        );
        assert!(
            cold <= 1.1,
            "worst error in the cold path {cold} force units"
        );
    }

    /// At u = 2⁻⁶ (the series' edge) q equals (1 − u)^(−1/2) − 1 to the truncation bound
    /// 2⁻⁵⁰ plus rounding.
    #[test]
    fn the_series_is_within_its_truncation_bound_at_its_edge() {
        let s = 3.0;
        let sb = (s * L) as i64;
        let law = PairLaw::new(sb, 0).expect("law");
        let s2 = sb as u128 * sb as u128;
        let r2 = s2 - (s2 >> 6);
        let q = law.q(r2) as f64 / 2f64.powi(64);
        let u = (s2 - r2) as f64 / s2 as f64;
        let exact = 1.0 / (1.0 - u).sqrt() - 1.0;
        assert!(
            (q - exact).abs() < 2f64.powi(-50) + 2f64.powi(-54),
            "{q} vs {exact}"
        );
    }

    /// The dashpot's force per unit separation against `c (v·d) / r²` in f64, for speeds and
    /// coefficients over several decades: a few Q.64 units plus 2⁻⁵⁰ relative (2⁻³⁸ past
    /// the series).
    #[test]
    fn the_dashpot_matches_c_v_dot_d_over_r_squared() {
        for &s in &[1.0, 2.5, 40.0] {
            let sb = (s * L) as i64;
            for &c in &[1e-3, 0.7, 1500.0] {
                let coef = (c * 2f64.powi(32)) as i64;
                let law = PairLaw::new(sb, coef).expect("law");
                for &frac in &[1e-6, 1e-3, 3e-2] {
                    let (_, r2) = pair(s, frac);
                    for &v in &[-1e-4, -1.0, 2.5e-3] {
                        // v·d with 48 fractional bits, for a relative velocity v along d.
                        let r = (r2 as f64).sqrt();
                        let dot = (v * r / L * 2f64.powi(48)) as i64;
                        let q = law.q(r2);
                        let got = law.dashpot(dot, q).expect("in range") as f64 / 2f64.powi(64);
                        let coef_real = coef as f64 / 2f64.powi(32);
                        let want = coef_real * (dot as f64 / 2f64.powi(48)) / (r2 as f64 / (L * L));
                        // Q.64 units of truncation, on 62 significant bits of c/S²; in the cold
                        // path (1 + q)² carries the square root's floor, 2⁻⁴⁰ of r.
                        let err = (got - want).abs();
                        let rel = if frac < 3e-3 {
                            2f64.powi(-50)
                        } else {
                            2f64.powi(-38)
                        };
                        assert!(
                            err <= 4.0 * 2f64.powi(-64) + want.abs() * rel,
                            "S {s} c {c} frac {frac} v {v}: {got} vs {want}"
                        );
                    }
                }
            }
        }
    }

    /// A pair without a dashpot has none at any speed, in a damped model too (a shift of 0
    /// made the rounding's `1 << (s − 1)` overflow: found by the `step_no_panic` fuzz target).
    #[test]
    fn a_pair_without_a_dashpot_has_no_dashpot_force() {
        for &s in &[1.0, 2.5, 40.0] {
            let law = PairLaw::new((s * L) as i64, 0).expect("law");
            let (_, r2) = pair(s, 1e-3);
            let q = law.q(r2);
            for dot in [i64::MIN, -(1 << 40), -1, 0, 1, 1 << 40, i64::MAX] {
                assert_eq!(law.dashpot(dot, q), Some(0), "S {s} dot {dot}");
            }
        }
    }

    /// The series' 64-bit high words are its definition's 52-bit products (what an IFMA
    /// lane computes), over the whole input range and at its ends.
    #[test]
    fn the_series_is_its_52_bit_definition() {
        let reference = |x: u64, inv: u64| {
            let u = mul_hi52(x, inv);
            let mut acc = SERIES[6];
            for &c in SERIES[..6].iter().rev() {
                acc = c + mul_hi52(u, acc);
            }
            mul_hi52(u, acc)
        };
        let mut z = 0x2545_f491_4f6c_dd1du64;
        for k in 0..100_000u64 {
            z ^= z << 13;
            z ^= z >> 7;
            z ^= z << 17;
            let x = match k % 4 {
                0 => (1 << 47) - 1,
                1 => z >> (17 + k % 40),
                _ => z >> 17,
            };
            let inv = (1 << 51) + (z >> 13) % (1 << 51);
            assert_eq!(series(x, inv), reference(x, inv), "x {x} inv {inv}");
        }
    }

    /// Past an i64 per component the force vector is refused, not wrapped.
    #[test]
    fn a_force_past_the_range_is_none() {
        let d = [1i64 << 52, 0, -(1i64 << 52)];
        assert!(force_vector(1i128 << 65, &d).is_some());
        assert!(force_vector(1i128 << 80, &d).is_none());
    }

    /// The kernel's i64 shortcuts are the i128 definitions: `normal_speed` is the sum's
    /// bits 40 and up while they fit an i64, `contact_force` is `force_vector` of `q − dashpot`,
    /// at both ends of each range and across the fast path's edge (`G` at 2^63).
    #[test]
    fn the_i64_shortcuts_are_the_i128_definitions() {
        let edges = [
            0i64,
            1,
            -1,
            3 << 40,
            -(5 << 40) + 7,
            i64::MAX,
            i64::MIN,
            1 << 61,
        ];
        for &a in &edges {
            for &b in &edges {
                let (dv, d) = ([a, b, a / -3], [b >> 20, a >> 22, 1 << 30]);
                let sum: i128 = (0..3).map(|k| dv[k] as i128 * d[k] as i128).sum();
                let want = i64::try_from(sum >> LENGTH_FRAC).ok();
                assert_eq!(normal_speed(&dv, &d), want, "dv {dv:?} d {d:?}");
            }
        }
        // Sums at the edge of the range, ±2^103 and one past: 2^62 · 2^41 with a ±1 beside.
        for (extra, fits) in [(0i64, false), (-1, true)] {
            let (dv, d) = ([1i64 << 62, extra, 0], [1i64 << 41, 1, 0]);
            assert_eq!(normal_speed(&dv, &d).is_some(), fits, "+2^103 {extra:+}");
            let (dv, d) = ([-(1i64 << 62), extra, 0], [1i64 << 41, 1, 0]);
            assert_eq!(
                normal_speed(&dv, &d).is_some(),
                extra == 0,
                "-2^103 {extra:+}"
            );
        }
        let d = [(1i64 << 52) - 1, -(1i64 << 52), 12345];
        let qs = [0u64, 1, 1 << 58, (1 << 63) - 1, 1 << 63, u64::MAX];
        let dashpots = [
            0i128,
            1,
            -1,
            1 << 62,
            -(1 << 62),
            1 << 63,
            -(1 << 64),
            i64::MIN as i128,
        ];
        // Reversed, the force is the other side's, `−G · (−d)`, rounded there.
        let minus_d = d.map(|x| -x);
        for &q in &qs {
            for &dash in &dashpots {
                let want = force_vector(q as i128 - dash, &d);
                let other = force_vector(q as i128 - dash, &minus_d).and_then(|f| {
                    Some([
                        f[0].checked_neg()?,
                        f[1].checked_neg()?,
                        f[2].checked_neg()?,
                    ])
                });
                assert_eq!(
                    contact_force(q, dash, &d, false),
                    want,
                    "q {q} dashpot {dash}"
                );
                assert_eq!(
                    contact_force(q, dash, &d, true),
                    other,
                    "q {q} dashpot {dash}"
                );
                if dash == 0 {
                    assert_eq!(undamped_force(q, &d, false), want, "q {q}");
                    assert_eq!(undamped_force(q, &d, true), other, "q {q}");
                }
            }
        }
        // Where `G · d_k` is an odd multiple of 2^63, the two sides round one apart.
        let (g, dk) = (1i128 << 24, 3i64 << 39);
        let up = force_vector(g, &[dk, 0, 0]).map(|f| f[0]);
        let down = force_vector_from(g, &[dk, 0, 0], true).map(|f| f[0]);
        assert_eq!((up, down), (Some(2), Some(1)));
        let mut next = crate::test_rng::xorshift(0x2545_f491_4f6c_dd1d);
        for _ in 0..2000 {
            let x = (next() as u128) << 64 | next() as u128;
            for s in 0..64 {
                assert_eq!(shr_below_64(x, s), (x >> s) as u64, "x {x:#x} s {s}");
            }
        }
    }

    /// Every pair a valid model can hold (S up to 8192 d_min) takes the series, whose
    /// two-word shift needs `pre < 64`; a pair past that bound takes the exact path.
    #[test]
    fn the_series_shift_stays_below_64() {
        for s_bits in LENGTH_FRAC..63 {
            let law = PairLaw::new(1i64 << s_bits | 12345, 0).expect("a law");
            let series = law.series_max > 0;
            assert!(!series || law.pre < 64, "S 2^{s_bits}: pre {}", law.pre);
            assert!(
                series || s_bits > LENGTH_FRAC + 13,
                "S 2^{s_bits}: no series"
            );
        }
        assert!(PairLaw::new(i64::MAX, 0).expect("a law").series_max == 0);
    }
}
