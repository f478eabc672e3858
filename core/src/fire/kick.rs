//! Step 3's kick: each body's new velocity, mixed toward its force, with lean paths inside
//! proven bounds and the checked update outside them.

use super::mix_bounds::{kick_mixed_in_bounds, MixBounds};
use super::moves::{scaled_kick, FireMove};
use super::{FireModel, KICK_SHIFT, SCALE_FRAC};
use crate::classes::ClassMap;
use crate::error::{Body, Error};
use crate::model::{Model, MAX_CLASSES};
use crate::state::TopWall;
use crate::units::{shr_round, Speed};

/// Step 3 for one body: the new velocity from `v`, its force `f` and its `dt0/m`.
fn new_velocity(
    speed_limit: i64,
    mv: &FireMove,
    f: [i64; 3],
    v: [i64; 3],
    kick: i64,
    body: Body,
) -> Result<[i64; 3], Error> {
    let of = |quantity| Error::Overflow { quantity, body };
    let k = scaled_kick(kick, mv.scale);
    // Below 2^63 the steering factor times a force is one widening multiply that cannot
    // overflow; above, the checked product (a state far beyond any packing's).
    let steer = i64::try_from(mv.steer).ok();
    let mut out = [0i64; 3];
    for a in 0..3 {
        let v0 = if mv.back > 0 { 0 } else { v[a] as i128 };
        let mut x = v0 + shr_round(f[a] as i128 * k as i128, KICK_SHIFT);
        if mv.keep > 0 {
            let s = match steer {
                Some(st) => st as i128 * f[a] as i128,
                None => i128::try_from(mv.steer)
                    .ok()
                    .and_then(|st| st.checked_mul(f[a] as i128))
                    .ok_or(of("FIRE mixing"))?,
            };
            x = shr_round(x * mv.keep as i128, SCALE_FRAC) + shr_round(s, 64);
        }
        if x.unsigned_abs() > speed_limit as u128 {
            return Err(Error::BlowUp {
                body,
                speed_bits: i64::try_from(x).unwrap_or(i64::MAX),
                limit_bits: speed_limit,
            });
        }
        out[a] = x as i64;
    }
    Ok(out)
}

/// Step 3 for the particles `first..first + forces.len()`: replaces their force sums by their
/// new velocities (raw), reading only, so a failed iteration leaves the state as it was.
pub fn kick_particles<C: ClassMap, V: crate::vectors::Vectors<Speed> + ?Sized>(
    model: &Model,
    fm: &FireModel,
    mv: &FireMove,
    classes: &C,
    first: usize,
    forces: &mut [[i64; 3]],
    velocities: &V,
) -> Result<(), Error> {
    let limit = model.speed_limit.unsigned_abs();
    // The two moves `decide` makes, each with a lean update for a particle whose every
    // intermediate fits an i64; any other particle (or move) takes `new_velocity`, which
    // gives the same bits or the error.
    // `α |v|/|F|` as `steer_hi · 2^64 + steer_lo`, the high word below 2^62.
    let steer_hi = i64::try_from(mv.steer >> 64).ok().filter(|h| *h < 1 << 62);
    match (mv.back, mv.keep, steer_hi) {
        (0, keep @ 1.., Some(hi)) => {
            let keep = keep as i64; // 1 − α < 1 in Q.32
            let lo = mv.steer as u64;
            #[cfg(target_arch = "x86_64")]
            if model.lanes {
                return kick_mixed_lanes(
                    model,
                    fm,
                    mv,
                    classes,
                    first,
                    forces,
                    velocities,
                    keep,
                    (hi, lo),
                    limit,
                );
            }
            let mixed = |f, v, k| mixed_velocity(f, v, k, keep, (hi, lo), limit);
            match MixBounds::new(keep, (hi, lo), limit) {
                Some(bounds) => kick_mixed_in_bounds(
                    model, fm, mv, classes, first, forces, velocities, bounds, mixed,
                ),
                None => kick_each(model, fm, mv, classes, first, forces, velocities, mixed),
            }
        }
        (1.., 0, _) => kick_each(
            model,
            fm,
            mv,
            classes,
            first,
            forces,
            velocities,
            |f, _, k| stopped_velocity(f, k, limit),
        ),
        _ => kick_each(
            model,
            fm,
            mv,
            classes,
            first,
            forces,
            velocities,
            |_, _, _| None,
        ),
    }
}

/// Replaces each force by `lean(f, v, dt/m)`, or, where that is `None`, by `new_velocity`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn kick_each<C: ClassMap, V: crate::vectors::Vectors<Speed> + ?Sized>(
    model: &Model,
    fm: &FireModel,
    mv: &FireMove,
    classes: &C,
    first: usize,
    forces: &mut [[i64; 3]],
    velocities: &V,
    lean: impl Fn([i64; 3], [i64; 3], i64) -> Option<[i64; 3]>,
) -> Result<(), Error> {
    let kicks = scaled_kicks(fm, mv);
    for (k, f) in forces.iter_mut().enumerate().take(velocities.count()) {
        let i = first + k;
        let v = velocities.at(k).map(|s| s.to_bits());
        *f = kick_one(model, fm, mv, &kicks, classes.class_of(i), i, *f, v, &lean)?;
    }
    Ok(())
}

/// `dt / m` per class at this move's `dt`, as `new_velocity` forms it per body.
#[inline(always)]
pub(super) fn scaled_kicks(fm: &FireModel, mv: &FireMove) -> [i64; MAX_CLASSES] {
    let mut kicks = [0i64; MAX_CLASSES];
    for (k, &kick) in kicks.iter_mut().zip(&fm.kick) {
        *k = scaled_kick(kick, mv.scale);
    }
    kicks
}

/// Particle `i`'s (class `c`) new velocity: `lean`'s, or where that is `None`,
/// `new_velocity`'s.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn kick_one(
    model: &Model,
    fm: &FireModel,
    mv: &FireMove,
    kicks: &[i64; MAX_CLASSES],
    c: usize,
    i: usize,
    f: [i64; 3],
    v: [i64; 3],
    lean: &impl Fn([i64; 3], [i64; 3], i64) -> Option<[i64; 3]>,
) -> Result<[i64; 3], Error> {
    match lean(f, v, kicks[c]) {
        Some(nv) => Ok(nv),
        None => new_velocity(model.speed_limit, mv, f, v, fm.kick[c], Body::Particle(i)),
    }
}

/// [`kick_each`] with [`mixed_velocity`] for the lean update, eight particles at a time on
/// the IFMA lanes where they take them (the same bits: `lanes::mixed_velocities` gives
/// `mixed_velocity`'s values or declines), the rest one by one. The lanes read the forces and
/// velocities where they lie when the velocities are one slice, else from a copy.
#[cfg(target_arch = "x86_64")]
#[allow(clippy::too_many_arguments)]
fn kick_mixed_lanes<C: ClassMap, V: crate::vectors::Vectors<Speed> + ?Sized>(
    model: &Model,
    fm: &FireModel,
    mv: &FireMove,
    classes: &C,
    first: usize,
    forces: &mut [[i64; 3]],
    velocities: &V,
    keep: i64,
    steer: (i64, u64),
    limit: u64,
) -> Result<(), Error> {
    use crate::lanes::DRIFT_GROUP as GROUP;
    // Groups whose classes are written a batch ahead of the lanes' loads of them (a load
    // right after the stores it reads would wait for them).
    const GROUPS: usize = 8;
    let kicks = scaled_kicks(fm, mv);
    let lean = |f, v, k| mixed_velocity(f, v, k, keep, steer, limit);
    let n = forces.len().min(velocities.count());
    let slice = velocities.as_slice();
    let mut k = 0;
    while k + GROUP <= n {
        let groups = ((n - k) / GROUP).min(GROUPS);
        let mut class = [0i64; GROUPS * GROUP];
        for (p, c) in class.iter_mut().enumerate().take(groups * GROUP) {
            *c = classes.class_of(first + k + p) as i64;
        }
        for g in 0..groups {
            let o = k + g * GROUP;
            let c = class[g * GROUP..]
                .first_chunk::<GROUP>()
                .unwrap_or(&[0; GROUP]);
            let copy: [[Speed; 3]; GROUP];
            let v = match slice.and_then(|s| s[o..].first_chunk::<GROUP>()) {
                Some(v) => v,
                None => {
                    copy = core::array::from_fn(|p| velocities.at(o + p));
                    &copy
                }
            };
            let Some(group) = forces[o..].first_chunk_mut::<GROUP>() else {
                break;
            };
            match crate::lanes::mixed_velocities(group, v, c, &kicks, keep, steer, limit) {
                Some(out) => *group = out,
                None => {
                    for p in 0..GROUP {
                        let vp = v[p].map(|s| s.to_bits());
                        let (cp, i) = (c[p] as usize, first + o + p);
                        group[p] = kick_one(model, fm, mv, &kicks, cp, i, group[p], vp, &lean)?;
                    }
                }
            }
        }
        k += groups * GROUP;
    }
    for (p, f) in forces.iter_mut().enumerate().take(n).skip(k) {
        let (i, v) = (first + p, velocities.at(p).map(|s| s.to_bits()));
        *f = kick_one(model, fm, mv, &kicks, classes.class_of(i), i, *f, v, &lean)?;
    }
    Ok(())
}

/// `new_velocity` of a mixing move (`v` kept, `keep = 1 − α`, and `α |v|/|F|` as its high
/// and low words `steer`, the high word below 2^62) when `|v + dt F/m| < 2^62` and the result
/// is within the speed limit; `None` otherwise. Then `|F · steer| < 2^127`, so
/// `new_velocity`'s checked product does not fail either and the two agree. Branch-free: a
/// value out of range only sets the flag.
#[inline(always)]
pub(super) fn mixed_velocity(
    f: [i64; 3],
    v: [i64; 3],
    k: i64,
    keep: i64,
    steer: (i64, u64),
    limit: u64,
) -> Option<[i64; 3]> {
    let mut out = [0i64; 3];
    let mut out_of_range = false;
    for a in 0..3 {
        let fa = f[a] as i128;
        let x = v[a] as i128 + shr_round(fa * k as i128, KICK_SHIFT);
        out_of_range |= (x + (1 << 62)) as u128 >= 1 << 63;
        // F · steer rounded by 2^64: the high word's product is whole, the low word's rounds.
        let y = shr_round((x as i64) as i128 * keep as i128, SCALE_FRAC)
            + fa * steer.0 as i128
            + shr_round(fa * steer.1 as i128, 64);
        out_of_range |= (y + limit as i128) as u128 > 2 * limit as u128;
        out[a] = y as i64;
    }
    (!out_of_range).then_some(out)
}

/// `new_velocity` of a stopping move (`v` zeroed, no mixing) within the speed limit; `None`
/// otherwise.
#[inline(always)]
fn stopped_velocity(f: [i64; 3], k: i64, limit: u64) -> Option<[i64; 3]> {
    let mut out = [0i64; 3];
    let mut fits = true;
    for a in 0..3 {
        let x = shr_round(f[a] as i128 * k as i128, KICK_SHIFT);
        fits &= x.unsigned_abs() <= limit as u128;
        out[a] = x as i64;
    }
    fits.then_some(out)
}

/// The top wall's new velocity (step 3) under its net force `wall_force` (raw).
pub fn kick_wall(
    model: &Model,
    fm: &FireModel,
    mv: &FireMove,
    wall: &TopWall,
    wall_force: i64,
) -> Result<Speed, Error> {
    let v = new_velocity(
        model.speed_limit,
        mv,
        [0, 0, wall_force],
        [0, 0, wall.vz.to_bits()],
        fm.wall_kick,
        Body::TopWall,
    )?;
    Ok(Speed::from_bits(v[2]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fire::SCALE_MIN;

    /// The lean updates give `new_velocity`'s bits wherever they give a value, and decline
    /// (rather than differ) at the edges of their ranges: forces, speeds and steering factors
    /// over many decades, both signs and the extremes of an i64.
    #[test]
    fn the_lean_kicks_agree_with_the_general_update() {
        let limit = 1i64 << 58;
        let mut next = crate::test_rng::xorshift(0x9e37_79b9_7f4a_7c15);
        // A value of about 2^bits with a random sign, or an extreme.
        let value = |bits: u32, r: u64| -> i64 {
            match r % 16 {
                0 => i64::MAX,
                1 => i64::MIN,
                2 => 0,
                _ => {
                    let m = (r >> 8) >> (64 - bits.clamp(1, 63));
                    if r & 16 == 0 {
                        m as i64
                    } else {
                        -(m as i64)
                    }
                }
            }
        };
        let (mut agreed, mut declined) = (0u32, 0u32);
        for _ in 0..20_000 {
            let (r1, r2, r3) = (next(), next(), next());
            let f = [
                value(r1 as u32 % 64, next()),
                value(r2 as u32 % 64, next()),
                value(r3 as u32 % 64, next()),
            ];
            let v = [
                value(next() as u32 % 62, next()),
                value(next() as u32 % 62, next()),
                0,
            ];
            let kick = (next() >> (next() % 64)) as i64;
            let scale = (next() % (40 << 32)).max(SCALE_MIN);
            let k = scaled_kick(kick, scale);
            let steer = (next() as u128) << (next() % 64) >> (next() % 64);
            let keep = (1u64 << 32) - u64::from(next() as u32 >> 2);
            let mixing = FireMove {
                scale,
                back: 0,
                keep,
                steer,
            };
            let stopping = FireMove {
                scale,
                back: scale,
                keep: 0,
                steer: 0,
            };
            let body = Body::Particle(0);
            let hi = i64::try_from(steer >> 64).expect("below 2^64 words");
            if hi < 1 << 62 {
                let general = new_velocity(limit, &mixing, f, v, kick, body);
                match mixed_velocity(f, v, k, keep as i64, (hi, steer as u64), limit as u64) {
                    Some(lean) => {
                        assert_eq!(general, Ok(lean), "f {f:?} v {v:?} k {k} steer {steer}");
                        agreed += 1;
                    }
                    None => declined += 1,
                }
            }
            let general = new_velocity(limit, &stopping, f, v, kick, body);
            match stopped_velocity(f, k, limit as u64) {
                Some(lean) => assert_eq!(general, Ok(lean)),
                None => assert!(general.is_err(), "declined {f:?} k {k}: {general:?}"),
            }
        }
        // Both outcomes occur often, so both sides of each range test were exercised.
        assert!(
            agreed > 1000 && declined > 1000,
            "{agreed} agreed, {declined} declined"
        );
    }

    /// The lanes' mixing kick gives `mixed_velocity`'s values for eight particles at once,
    /// and declines a group only where `mixed_velocity` declines one of its particles or a
    /// value is past the lanes' ranges: forces, speeds, kicks and steering factors over many
    /// decades, both signs, rounding ties and the edges of the ranges.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_mixing_lanes_agree_with_the_lean_kick() {
        const KICK_GROUP: usize = 3 * crate::lanes::DRIFT_GROUP;
        if !crate::lanes::available() {
            return;
        }
        let mut next = crate::test_rng::xorshift(0x5851_f42d_4c95_7f2d);
        let (mut agreed, mut declined) = (0u32, 0u32);
        for round in 0..20_000u32 {
            // Magnitudes by round: small ones (as in a packing) most often.
            let fbits = (next() % if round % 3 == 0 { 64 } else { 44 }) as u32;
            let vbits = (next() % if round % 5 == 0 { 64 } else { 44 }) as u32;
            let mut value = |bits: u32| -> i64 {
                let r = next();
                // The edges of the lanes' range in every tenth round.
                let m = match (r % 41, round % 10) {
                    (0, _) => (1 << 52) - 1,
                    (1, 0) => 1 << 52,
                    (2, _) => 0,
                    (3, 0) => return i64::MIN,
                    (4, 0) => i64::MAX,
                    _ => ((r >> 8) >> (56 - bits.clamp(1, 56))) as i64,
                };
                if r & 128 == 0 {
                    m
                } else {
                    -m
                }
            };
            let f: [i64; KICK_GROUP] = core::array::from_fn(|_| value(fbits));
            let v: [i64; KICK_GROUP] = core::array::from_fn(|_| value(vbits));
            // One kick per particle (its class's), up to 2^63 − 1.
            let kp: [i64; 8] = core::array::from_fn(|_| match round % 13 {
                0 => 1 << 51, // ties of the kick's rounding, for odd forces
                _ => (next() >> (1 + next() % 20)) as i64,
            });
            let keep = match round % 7 {
                0 => 1 << 32,
                1 => 1 << 31, // ties of the mixing's rounding, for odd speeds
                _ => (1i64 << 32) - i64::from(next() as u32 >> (next() % 32)),
            };
            let steer = (
                (next() % if round % 4 == 0 { 1 << 12 } else { 1 << 6 }) as i64,
                if round % 9 == 0 { 1 << 63 } else { next() },
            );
            let limit = if round % 11 == 0 {
                1 << 62
            } else {
                next() >> (2 + next() % 20)
            };
            let scalar: [Option<[i64; 3]>; 8] = core::array::from_fn(|p| {
                let fp = [f[3 * p], f[3 * p + 1], f[3 * p + 2]];
                let vp = [v[3 * p], v[3 * p + 1], v[3 * p + 2]];
                mixed_velocity(fp, vp, kp[p], keep, steer, limit)
            });
            // The eight particles as the kernel holds them, each its own class.
            let fg: [[i64; 3]; 8] =
                core::array::from_fn(|p| [f[3 * p], f[3 * p + 1], f[3 * p + 2]]);
            let vg: [[Speed; 3]; 8] = core::array::from_fn(|p| {
                [v[3 * p], v[3 * p + 1], v[3 * p + 2]].map(Speed::from_bits)
            });
            let class: [i64; 8] = core::array::from_fn(|p| p as i64);
            let mut kicks = [0i64; MAX_CLASSES];
            kicks[..8].copy_from_slice(&kp);
            match crate::lanes::mixed_velocities(&fg, &vg, &class, &kicks, keep, steer, limit) {
                Some(out) => {
                    for p in 0..8 {
                        assert_eq!(scalar[p], Some(out[p]), "round {round} particle {p}");
                    }
                    agreed += 1;
                }
                None => {
                    let past = f.iter().chain(&v).any(|x| x.unsigned_abs() >= 1 << 52)
                        || steer.0 >= 1 << 10
                        || limit >= 1 << 62;
                    assert!(
                        past || scalar.iter().any(Option::is_none),
                        "round {round}: declined a group the scalar takes"
                    );
                    declined += 1;
                }
            }
        }
        assert!(
            agreed > 2000 && declined > 2000,
            "{agreed} agreed, {declined} declined"
        );
    }
}
