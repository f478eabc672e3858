//! A dynamic step's kick in 64-bit arithmetic where bounds prove it exact: one test of a
//! particle's force against a power of two, instead of a range check of each
//! 128-bit product and an overflow check of each addition. It gives `kick_particle`'s bits
//! or declines, and a declined particle takes `kick_particle`
//! (`the_lean_kick_is_the_general_kick`).

use super::KICK_SHIFT;
use crate::units::RECIP_FRAC;

/// Bits of a kicked velocity change `F dt/m` the lean kick allows: with the weight (below
/// the same bound) the change stays below `2^61`, and so does its damped quotient.
const CHANGE_BITS: u32 = 60;

/// The per-class force bound of the lean kick: `|F| < bound` keeps `|F · dt/m| < 2^(52 + 60)`,
/// so the rounded change is below `2^60`. A power of two at most `2^62` (`0` for no lean
/// kick, a kick factor too large for any force).
pub(super) fn force_bound(kick: i64) -> u64 {
    let bits = u64::BITS - kick.unsigned_abs().leading_zeros();
    match (KICK_SHIFT + CHANGE_BITS).checked_sub(bits) {
        Some(b) => 1 << b.min(62),
        None => 0,
    }
}

/// The lean kick's bounds for one call: a particle whose every force component lies in
/// `[−force, force)` ([`force_bound`] of its class's `dt/m`) takes it.
#[derive(Clone, Copy)]
pub(super) struct LeanKick {
    /// The weight's velocity change, below `2^60` in magnitude (else no lean kick).
    pub(super) gravity: i64,
    /// A power of two at most the speed limit: a new velocity with every component in
    /// `[−speed, speed)` is within the limit without the exact test.
    pub(super) speed: u64,
    /// The speed limit (raw), below `2^62`.
    pub(super) limit: i64,
}

impl LeanKick {
    /// The new velocity from force `f`, velocity `v`, the class's `dt/m` `kick` and its
    /// [`force_bound`] `force`, and the damping divisor's reciprocal `recip` (none for a
    /// divisor of 1); `None` where the bounds do not hold or a component leaves the speed
    /// limit (the general kick then gives the value or the error).
    #[inline(always)]
    pub(super) fn velocity<const DAMPED: bool>(
        &self,
        f: [i64; 3],
        v: [i64; 3],
        (kick, force): (i64, u64),
        recip: Option<i64>,
    ) -> Option<[i64; 3]> {
        // `x + bound` is below `2 bound` exactly for `x` in `[−bound, bound)`; an `or` tests
        // all three components at once.
        let mut forces = 0u64;
        for a in 0..3 {
            forces |= (f[a] as u64).wrapping_add(force);
        }
        if forces >= force.wrapping_mul(2) {
            return None;
        }
        // (p + 2^(s−1)) >> s as ((p >> (s−1)) + 1) >> 1: equal for p >> (s − 1) inside an
        // i64 less one, here below 2^62.
        let round = |p: i128, s: u32| ((p >> (s - 1)) as i64).wrapping_add(1) >> 1;
        let mut nv = [0i64; 3];
        let mut results = 0u64;
        for a in 0..3 {
            // |F dt/m| < 2^(52 + 60): the change below 2^60, with the weight below 2^61.
            let mut dv = round(f[a] as i128 * kick as i128, KICK_SHIFT);
            if a == 2 {
                dv += self.gravity;
            }
            if DAMPED {
                if let Some(r) = recip {
                    // r ≤ 2^62: the product below 2^123, the quotient at most |dv|.
                    dv = round(dv as i128 * r as i128, RECIP_FRAC);
                }
            }
            // |dv| < 2^61: a sum that wraps lands more than 2^63 − 2^61 from zero, past the
            // limit (below 2^62), where the general kick refuses it too.
            nv[a] = v[a].wrapping_add(dv);
            results |= (nv[a] as u64).wrapping_add(self.speed);
        }
        if results < self.speed.wrapping_mul(2) {
            return Some(nv);
        }
        nv.iter()
            .all(|x| x.unsigned_abs() <= self.limit as u64)
            .then_some(nv)
    }
}

/// The lean kick for a model's weight (`None` from `2^60`) and speed limit (`None` from
/// `2^62`).
pub(super) fn lean_kick(gravity_kick: i64, limit: i64) -> Option<LeanKick> {
    if gravity_kick.unsigned_abs() >= 1 << CHANGE_BITS || limit >= 1 << 62 {
        return None;
    }
    Some(LeanKick {
        gravity: gravity_kick,
        speed: crate::units::floor_power_of_two(limit.max(0) as u64),
        limit,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::{Ratio, Speed};

    /// The lean kick gives the general kick's velocity wherever it takes a particle, and
    /// declines a particle inside its bounds only where the general kick fails (a speed past
    /// the limit): kick factors, forces, velocities, dashpot sums, weights and speed limits
    /// over many decades, both signs, rounding ties and the edges of the bounds.
    #[test]
    fn the_lean_kick_is_the_general_kick() {
        let mut next = crate::test_rng::xorshift(0x6a09_e667_f3bc_c908);
        let mut m = super::super::one_class_model(Ratio::from_num(0.1));
        let (mut taken, mut declined, mut refused) = (0u32, 0u32, 0u32);
        for round in 0..200_000u32 {
            let mut decade = |max: u64| (next() >> (next() % 64)) % max.max(1);
            let kick = decade(i64::MAX as u64) as i64;
            let force = force_bound(kick);
            let limit = 1 + decade(1 << 61) as i64;
            let gravity = match round % 5 {
                0 => decade(1 << 61) as i64 - (1 << 60),
                1 => 0,
                _ => (decade(1 << 40) as i64) - (1 << 39),
            };
            m.kick[0] = kick;
            m.speed_limit = limit;
            m.gravity_kick = gravity;
            let b = match round % 3 {
                0 => 0,
                _ => decade(1 << 50) as i64,
            };
            let mut component = |bound: u64| -> i64 {
                let r = next();
                match r % 48 {
                    0 => bound as i64 - 1,
                    1 => (bound as i64).wrapping_neg(),
                    2 => bound as i64,
                    3 => [i64::MIN, i64::MAX][(r >> 8) as usize % 2],
                    // A product at a rounding tie of the kick's shift.
                    4 if kick != 0 => ((1i64 << 51) / kick.max(1)).max(1),
                    5 => (r as i64) >> ((r >> 8) % 64),
                    _ => ((r as i64) >> ((r >> 8) % 64)) % (bound as i64).max(1),
                }
            };
            let f = [component(force), component(force), component(force)];
            // Velocities mostly within the limit, now and then far past it.
            let vb = if round % 4 == 0 {
                u64::MAX >> 1
            } else {
                limit as u64
            };
            let v = [component(vb), component(vb), component(vb)];
            let speeds = v.map(Speed::from_bits);
            let Some(lean) = lean_kick(gravity, limit) else {
                continue;
            };
            let in_bounds = f
                .iter()
                .all(|x| (-(force as i128)..force as i128).contains(&(*x as i128)));
            let recip = (b != 0).then(|| crate::step::kick::damp_reciprocal(b));
            let damped = lean.velocity::<true>(f, v, (kick, force), recip);
            let general = crate::step::kick::kick_particle::<true>(&m, 0, 7, f, speeds, b);
            match damped {
                Some(nv) => {
                    assert_eq!(general, Ok(nv), "round {round}");
                    taken += 1;
                }
                None if in_bounds => {
                    assert!(general.is_err(), "round {round}: declined in bounds");
                    refused += 1;
                }
                None => declined += 1,
            }
            // Undamped: no division, whatever the sum.
            let undamped = lean.velocity::<false>(f, v, (kick, force), None);
            let general = crate::step::kick::kick_particle::<false>(&m, 0, 7, f, speeds, b);
            if let Some(nv) = undamped {
                assert_eq!(general, Ok(nv), "round {round}, undamped");
            } else if in_bounds {
                assert!(
                    general.is_err(),
                    "round {round}: undamped declined in bounds"
                );
            }
        }
        assert!(
            taken > 20_000 && declined > 20_000 && refused > 1000,
            "{taken} taken, {declined} declined, {refused} past the limit"
        );
    }

    /// The force bound keeps the change below `2^60` at the extremes of a kick factor.
    #[test]
    fn the_force_bound_keeps_the_change_below_2_60() {
        for kick in [1i64, 2, 3, (1 << 40) + 1, (1 << 52) - 1, 1 << 52, i64::MAX] {
            let b = force_bound(kick) as i128;
            assert!(b <= 1 << 62);
            let p = b * kick as i128;
            assert!(p <= 1i128 << (KICK_SHIFT + CHANGE_BITS), "kick {kick}");
        }
        assert_eq!(force_bound(0), 1 << 62);
    }
}
