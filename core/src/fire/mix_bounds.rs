//! The mixing kick in i64 arithmetic, inside bounds that make it exact.

use super::kick::{kick_one, scaled_kicks};
use super::moves::FireMove;
use super::{FireModel, KICK_SHIFT, SCALE_FRAC};
use crate::classes::ClassMap;
use crate::error::Error;
use crate::model::Model;
use crate::units::Speed;

/// The ranges in which [`MixBounds::velocity`] is exact, for one mixing move.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct MixBounds {
    /// `1 − α`, Q.32, in `(0, 2^32]`.
    keep: i64,
    /// `α |v| / |F|` (Q.64) as `hi · 2^63 + lo` with `0 ≤ lo < 2^63` and `hi < 2^62`: two
    /// signed words, each product one `imul` (an unsigned low word needs a sign fix).
    steer: (i64, i64),
    /// Every force component must lie in `[−force, force)`, a power of two.
    force: i64,
    /// A result is taken when it lies in `[−speed, speed)`, a power of two at most the
    /// speed limit (a faster one, rare, takes `mixed_velocity`).
    speed: i64,
}

/// Every speed component must lie in `[−SPEED_BOUND, SPEED_BOUND)`.
const SPEED_BOUND: i64 = 1 << 61;

impl MixBounds {
    /// The bounds for `keep = 1 − α`, the steering factor's words `(hi, lo)` and the speed
    /// `limit`; none where the i64 update is not exact for any force: `keep` outside
    /// `(0, 2^32]`, `hi` outside `[0, 2^61)` or a limit outside `[1, 2^60]`.
    pub(super) fn new(keep: i64, (hi, lo): (i64, u64), limit: u64) -> Option<MixBounds> {
        let hi_bits = 64 - hi.max(0).leading_zeros();
        let usable = (1..=1 << 32).contains(&keep)
            && (0..1 << 61).contains(&hi)
            && (1..=1 << 60).contains(&limit);
        usable.then(|| MixBounds {
            keep,
            steer: ((hi << 1) | (lo >> 63) as i64, (lo & (u64::MAX >> 1)) as i64),
            force: 1 << (61 - hi_bits).min(49),
            speed: crate::units::floor_power_of_two(limit) as i64,
        })
    }

    /// [`mixed_velocity`] in i64 arithmetic (each product one widening multiply) for the
    /// kick factor `k`: the same value, or `None` where a force or speed is outside the
    /// bounds or the result is not below `speed`.
    ///
    /// Why it is exact: with `|f| ≤ 2^49`, `|k| ≤ 2^63` and `|v| ≤ 2^61`, the kick
    /// `round(f k / 2^52)` is at most `2^60 + 1`, so `x = v + kick` is inside `±2^62` (where
    /// `mixed_velocity` takes it) and fits an i64; `round(x (1 − α))` is at most `|x| + 1`;
    /// `f · hi` is below `2^(bits(f) + bits(hi)) ≤ 2^61` and `round(f · lo / 2^64)` at most
    /// `2^49 + 1`. Their sum is below `2^63`: each term and the sum are the i128 values
    /// `mixed_velocity` forms, and a result below `speed ≤ limit` passes its limit test.
    /// Each rounding `⌊(p + 2^(s−1)) / 2^s⌋` is taken as `⌊(⌊p / 2^(s−1)⌋ + 1) / 2⌋`, the
    /// same integer, whose first shift fits an i64. The steering term `f·hi + round(f·lo /
    /// 2^64)` is `round(f · steer / 2^64)`, and with the steering factor's words split at
    /// bit 63 (`A = f · hi′`, `B = f · lo′`) that is `⌊(A + 1 + ⌊B / 2^63⌋) / 2⌋`, where
    /// `|A| < 2^62` and `|⌊B / 2^63⌋| ≤ 2^49`. Out of the bounds the i64 values may wrap, but
    /// are then not returned.
    #[inline(always)]
    pub(super) fn velocity(&self, f: [i64; 3], v: [i64; 3], k: i64) -> Option<[i64; 3]> {
        // Wrapping: out of the bounds a first shift may be any i64 (and is then not used).
        let round = |x: i64| x.wrapping_add(1) >> 1;
        let mut out = [0i64; 3];
        // `x + b` (wrapping) is below `2b` exactly when `x` is in `[−b, b)`; for a power of
        // two `b`, the bitwise or of such values is below `2b` exactly when each one is.
        let (mut forces, mut speeds, mut results) = (0u64, 0u64, 0u64);
        for a in 0..3 {
            forces |= f[a].wrapping_add(self.force) as u64;
            speeds |= v[a].wrapping_add(SPEED_BOUND) as u64;
            let kick = round(((f[a] as i128 * k as i128) >> (KICK_SHIFT - 1)) as i64);
            let x = v[a].wrapping_add(kick);
            let kept = round(((x as i128 * self.keep as i128) >> (SCALE_FRAC - 1)) as i64);
            let low = ((f[a] as i128 * self.steer.1 as i128) >> 63) as i64;
            let steered = round(f[a].wrapping_mul(self.steer.0).wrapping_add(low));
            let y = kept.wrapping_add(steered);
            results |= y.wrapping_add(self.speed) as u64;
            out[a] = y;
        }
        let within = |or: u64, b: i64| or < 2 * b as u64;
        (within(forces, self.force) && within(speeds, SPEED_BOUND) && within(results, self.speed))
            .then_some(out)
    }
}

/// [`kick_each`] with [`MixBounds::velocity`] for the lean update, and `mixed` (the
/// [`mixed_velocity`] of this move) where that declines.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn kick_mixed_in_bounds<C: ClassMap, V: crate::vectors::Vectors<Speed> + ?Sized>(
    model: &Model,
    fm: &FireModel,
    mv: &FireMove,
    classes: &C,
    first: usize,
    forces: &mut [[i64; 3]],
    velocities: &V,
    bounds: MixBounds,
    mixed: impl Fn([i64; 3], [i64; 3], i64) -> Option<[i64; 3]>,
) -> Result<(), Error> {
    let kicks = scaled_kicks(fm, mv);
    // `black_box` hides that `keep` and the steering factor's low word are not negative,
    // which makes LLVM multiply them unsigned (three instructions more per product).
    let bounds = core::hint::black_box(bounds);
    // The kick factors behind a reference LLVM cannot see through: it then loads a class's
    // factor in the loop (the stores there might change it) rather than hoisting its
    // widening out, which would make each `f · k` a three-multiply 128-bit product.
    let factors = core::hint::black_box(&kicks);
    for (p, f) in forces.iter_mut().enumerate().take(velocities.count()) {
        let i = first + p;
        let v = velocities.at(p).map(|s| s.to_bits());
        let c = classes.class_of(i);
        *f = match bounds.velocity(*f, v, factors[c]) {
            Some(nv) => nv,
            None => kick_one(model, fm, mv, &kicks, c, i, *f, v, &mixed)?,
        };
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fire::kick::mixed_velocity;

    /// The bounded mixing kick gives `mixed_velocity`'s value wherever it gives one, and
    /// declines only out of its bounds: forces, speeds and results at and across the edges
    /// of each bound, steering words and kick factors over their whole ranges, rounding ties.
    #[test]
    fn the_bounded_mixing_kick_is_the_lean_kick() {
        let mut next = crate::test_rng::xorshift(0x2545_f491_4f6c_dd1d);
        let (mut taken, mut declined) = (0u32, 0u32);
        for round in 0..200_000u32 {
            let limit = match round % 5 {
                0 => 1 << 60,
                1 => 1u64 << (next() % 61),
                _ => (next() >> (4 + next() % 60)).max(1),
            };
            let hi = match round % 4 {
                0 => 0,
                1 => (1i64 << 60) | (next() as i64 >> 4) & ((1 << 60) - 1),
                _ => (next() >> (3 + next() % 61)) as i64,
            };
            let lo = match round % 7 {
                0 => 1 << 63,
                1 => u64::MAX,
                _ => next(),
            };
            let keep = match round % 6 {
                0 => 1 << 32,
                1 => 1 << 31,
                2 => 1,
                _ => (1i64 << 32) - i64::from(next() as u32 >> (next() % 32)),
            };
            let Some(bounds) = MixBounds::new(keep, (hi, lo), limit) else {
                panic!("usable settings refused: keep {keep} hi {hi} limit {limit}");
            };
            // Around the edge of a bound `b`: inside, at it and past it, or anywhere below.
            let mut near = |b: i64| -> i64 {
                let r = next();
                let m = match r % 8 {
                    0 => b - 1,
                    1 => b,
                    2 => b - 1 - (r >> 40) as i64 % 1000,
                    3 => (r >> 3) as i64 % b.max(1),
                    _ => (r >> (3 + (r >> 59))) as i64 % b.max(1),
                };
                if r & 4 == 0 {
                    m
                } else {
                    -m - i64::from(r & 2 == 0)
                }
            };
            let f = [near(bounds.force), near(bounds.force), near(bounds.force)];
            let v = [near(SPEED_BOUND), near(bounds.speed), near(1 << 40)];
            let k = match round % 9 {
                0 => i64::MAX,
                1 => 1 << 51,
                2 => i64::MIN + 1,
                _ => (next() >> (1 + next() % 63)) as i64,
            };
            let lean = mixed_velocity(f, v, k, keep, (hi, lo), limit);
            match bounds.velocity(f, v, k) {
                Some(out) => {
                    assert_eq!(
                        lean,
                        Some(out),
                        "f {f:?} v {v:?} k {k} keep {keep} hi {hi} lo {lo}"
                    );
                    taken += 1;
                }
                None => {
                    let inside = |x: i64, b: i64| (-b..b).contains(&x);
                    let in_bounds = f.iter().all(|&x| inside(x, bounds.force))
                        && v.iter().all(|&x| inside(x, SPEED_BOUND));
                    let slow = lean.is_none_or(|o| o.iter().any(|&y| !inside(y, bounds.speed)));
                    assert!(
                        !in_bounds || slow,
                        "declined in bounds: f {f:?} v {v:?} k {k}"
                    );
                    declined += 1;
                }
            }
        }
        assert!(
            taken > 5_000 && declined > 5_000,
            "{taken} taken, {declined} declined"
        );
    }
}
