//! Step 1: the power and the two norms as exact integer sums, and the bodies over their limit.

use super::FireModel;
use crate::classes::ClassMap;
use crate::error::{Body, Error};
use crate::pair::norm2;
use crate::state::TopWall;
use crate::units::Speed;

/// The sums of step 1 over some bodies, and how many of them are over their limit. Adding
/// two is exact, so partial sums of any split add up to the same bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FireSums {
    /// `Σ F·v`, raw Force × raw Speed.
    pub power: i128,
    /// `Σ |F|²`, raw.
    pub force2: u128,
    /// `Σ |v|²`, raw.
    pub speed2: u128,
    /// Bodies whose `|F|` exceeds their limit.
    pub over: u64,
}

impl FireSums {
    /// `self + other`, or the overflow (a state far beyond any packing's).
    pub fn plus(self, other: FireSums) -> Result<FireSums, Error> {
        let of = |quantity| Error::Overflow {
            quantity,
            body: Body::Scene,
        };
        Ok(FireSums {
            power: self
                .power
                .checked_add(other.power)
                .ok_or(of("FIRE power"))?,
            force2: self
                .force2
                .checked_add(other.force2)
                .ok_or(of("FIRE force norm"))?,
            speed2: self
                .speed2
                .checked_add(other.speed2)
                .ok_or(of("FIRE speed norm"))?,
            over: self.over + other.over,
        })
    }
}

fn body_sums(f: [i64; 3], v: [i64; 3], limit2: u128, body: Body) -> Result<FireSums, Error> {
    let of = |quantity| Error::Overflow { quantity, body };
    let (mut power, mut force2, mut speed2) = (0i128, 0u128, 0u128);
    for k in 0..3 {
        power = power
            .checked_add(f[k] as i128 * v[k] as i128)
            .ok_or(of("FIRE power"))?;
        // A square of an i64 is at most 2^126 (a signed product is its exact value, with no
        // absolute value to take first): three of them fit.
        force2 += (f[k] as i128 * f[k] as i128) as u128;
        speed2 += (v[k] as i128 * v[k] as i128) as u128;
    }
    Ok(FireSums {
        power,
        force2,
        speed2,
        over: u64::from(force2 > limit2),
    })
}

/// Step 1 over the particles `first..first + forces.len()` (their force sums and velocities).
pub fn particle_sums<C: ClassMap, V: crate::vectors::Vectors<Speed> + ?Sized>(
    fm: &FireModel,
    classes: &C,
    first: usize,
    forces: &[[i64; 3]],
    velocities: &V,
) -> Result<FireSums, Error> {
    match bounded_sums(fm, classes, first, forces, velocities) {
        Some(sums) => Ok(sums),
        None => checked_sums(fm, classes, first, forces, velocities),
    }
}

/// [`particle_sums`] in plain wrapping arithmetic, or `None` where that might not be exact.
///
/// Each body's `|F|²` and `|v|²` are sums of three squares of an i64, at most `3 · 2^126`, so
/// exact in a u128. When both are below `2^s` for every one of the `n` bodies, with
/// `n < 2^(126 − s)`, then `|F·v| ≤ |F| |v| < 2^s` and every partial sum of the three totals
/// is below `2^126` in magnitude: no sum overflows in any order, so [`checked_sums`] gives
/// the same bits and does not fail. A packing's bodies are far inside that bound; the
/// checks then cost one `or` per body instead of a test per addition.
#[inline(always)]
fn bounded_sums<C: ClassMap, V: crate::vectors::Vectors<Speed> + ?Sized>(
    fm: &FireModel,
    classes: &C,
    first: usize,
    forces: &[[i64; 3]],
    velocities: &V,
) -> Option<FireSums> {
    let n = forces.len().min(velocities.count());
    let forces = &forces[..n];
    // `s` of the bound above, at least 64 for any `n` below 2^62 (larger counts take the
    // checked sums), so that the squares' high words alone decide it.
    let high_bits = (126 - (usize::BITS - n.leading_zeros())).checked_sub(64)?;
    // The lanes' whole groups first, where they take them; then two passes: one over all
    // three sums keeps more 128-bit totals than x86-64 has registers for, and spills them
    // in every iteration.
    let lanes = lane_sums(fm, classes, first, forces, velocities);
    let (m, rest) = (lanes.taken, &forces[lanes.taken..]);
    let (force2, over, force_high) = force_norm(fm, classes, first + m, rest);
    let (power, speed2, speed_high) = match velocities.as_slice() {
        Some(slice) => speed_norm_and_power(rest, slice[m..n].iter().copied()),
        None => speed_norm_and_power(rest, (m..n).map(|k| velocities.at(k))),
    };
    ((force_high | speed_high | lanes.high) >> high_bits == 0).then_some(FireSums {
        power: power.wrapping_add(lanes.power),
        force2: force2.wrapping_add(lanes.force2),
        speed2: speed2.wrapping_add(lanes.speed2),
        over: over + lanes.over,
    })
}

/// The lanes' part of [`bounded_sums`]: wrapping sums as the scalar passes take them.
#[derive(Debug, Default)]
struct LaneSums {
    /// The particles taken, from the first: whole groups, all of them or none.
    taken: usize,
    power: i128,
    force2: u128,
    speed2: u128,
    over: u64,
    /// A bound on the OR of the particles' `|F|²`'s and `|v|²`'s high words.
    high: u64,
}

/// [`LaneSums`] of the particles `first..first + forces.len()`, where the model's kernel
/// runs on the lanes and the velocities are one slice; none taken otherwise.
#[inline(always)]
fn lane_sums<C: ClassMap, V: crate::vectors::Vectors<Speed> + ?Sized>(
    fm: &FireModel,
    classes: &C,
    first: usize,
    forces: &[[i64; 3]],
    velocities: &V,
) -> LaneSums {
    #[cfg(target_arch = "x86_64")]
    if let (true, Some(slice)) = (fm.lanes, velocities.as_slice()) {
        let n = forces.len().min(slice.len());
        if let Some((power, force2, speed2, over)) =
            crate::lanes::fire_sums(&fm.limit2, classes, first, &forces[..n], &slice[..n])
        {
            return LaneSums {
                taken: n / crate::lanes::DRIFT_GROUP * crate::lanes::DRIFT_GROUP,
                power,
                force2,
                speed2,
                over,
                high: (1 << (crate::lanes::FIRE_SUMS_BODY_BITS - 64)) - 1,
            };
        }
    }
    let _ = (fm, classes, first, forces, velocities);
    LaneSums::default()
}

/// `Σ |F|²` (wrapping), the bodies over their limit, and the OR of each `|F|²`'s high word.
#[inline(always)]
fn force_norm<C: ClassMap>(
    fm: &FireModel,
    classes: &C,
    first: usize,
    forces: &[[i64; 3]],
) -> (u128, u64, u64) {
    let (mut force2, mut over, mut high) = (0u128, 0u64, 0u64);
    for (k, f) in forces.iter().enumerate() {
        let f2 = norm2(f);
        high |= (f2 >> 64) as u64;
        force2 = force2.wrapping_add(f2);
        over += u64::from(f2 > fm.limit2[classes.class_of(first + k)]);
    }
    (force2, over, high)
}

/// `Σ F·v` and `Σ |v|²` (wrapping), and the OR of each `|v|²`'s high word; `velocities`
/// yields one velocity per force.
#[inline(always)]
fn speed_norm_and_power(
    forces: &[[i64; 3]],
    velocities: impl Iterator<Item = [Speed; 3]>,
) -> (i128, u128, u64) {
    let (mut power, mut speed2, mut high) = (0i128, 0u128, 0u64);
    for (f, v) in forces.iter().zip(velocities) {
        let v = v.map(|s| s.to_bits());
        let v2 = norm2(&v);
        high |= (v2 >> 64) as u64;
        speed2 = speed2.wrapping_add(v2);
        let fv = |a: usize| f[a] as i128 * v[a] as i128;
        power = power.wrapping_add(fv(0).wrapping_add(fv(1)).wrapping_add(fv(2)));
    }
    (power, speed2, high)
}

/// [`particle_sums`] with every addition checked: the sums or the first overflow.
fn checked_sums<C: ClassMap, V: crate::vectors::Vectors<Speed> + ?Sized>(
    fm: &FireModel,
    classes: &C,
    first: usize,
    forces: &[[i64; 3]],
    velocities: &V,
) -> Result<FireSums, Error> {
    let mut sums = FireSums::default();
    for (k, f) in forces.iter().enumerate().take(velocities.count()) {
        let i = first + k;
        let v = velocities.at(k).map(|s| s.to_bits());
        let c = classes.class_of(i);
        sums = sums.plus(body_sums(*f, v, fm.limit2[c], Body::Particle(i))?)?;
    }
    Ok(sums)
}

/// Step 1 for the top wall, whose net force is `wall_force` (contact force minus load, raw).
pub fn wall_sums(fm: &FireModel, wall: &TopWall, wall_force: i64) -> Result<FireSums, Error> {
    let limit = fm.wall_limit.unsigned_abs() as u128;
    body_sums(
        [0, 0, wall_force],
        [0, 0, wall.vz.to_bits()],
        limit * limit,
        Body::TopWall,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fire::{WallPower, SCALE_FRAC};
    use crate::model::MAX_CLASSES;

    /// The lanes' sums are the scalar passes' wherever the lanes take a slice, and they
    /// decline one only where a coordinate is past their range: magnitudes over many
    /// decades, both signs, the range's edges, sixteen classes with limits from zero past
    /// 2^106 and limits equal to a particle's `|F|²` (the comparison's tie).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_lanes_sums_are_the_scalar_sums() {
        if !crate::lanes::available() {
            return;
        }
        let mut next = crate::test_rng::xorshift(0x2545_f491_4f6c_dd1d);
        let (mut taken, mut declined) = (0u32, 0u32);
        for round in 0..3000u32 {
            let n = (next() % 70) as usize;
            let bits = 1 + (next() % 53) as u32;
            let mut value = || -> i64 {
                let r = next();
                let m = match (r % 53, round % 8) {
                    (0, _) => (1 << 52) - 1,
                    (1, 0) => 1 << 52,
                    (2, 0) => return i64::MIN,
                    (3, _) => 0,
                    _ => ((r >> 8) >> (56 - bits.min(52))) as i64,
                };
                if r & 64 == 0 {
                    m
                } else {
                    -m
                }
            };
            let forces: std::vec::Vec<[i64; 3]> =
                (0..n).map(|_| [value(), value(), value()]).collect();
            let velocities: std::vec::Vec<[Speed; 3]> = (0..n)
                .map(|_| [value(), value(), value()].map(Speed::from_bits))
                .collect();
            let class: std::vec::Vec<u8> = (0..n).map(|_| (next() % 16) as u8).collect();
            let mut limit2 = [0u128; MAX_CLASSES];
            for (c, l) in limit2.iter_mut().enumerate() {
                *l = match next() % 4 {
                    0 => u128::from(next()) << (next() % 64),
                    1 if n > 0 => norm2(&forces[(next() as usize) % n]),
                    2 => u128::MAX >> (2 + next() % 24),
                    _ => (c as u128) << (next() % 100),
                };
            }
            let fm = |lanes| FireModel {
                kick: [0; MAX_CLASSES],
                wall_kick: 0,
                limit: [0; MAX_CLASSES],
                limit2,
                wall_limit: 0,
                scale_max: 1 << SCALE_FRAC,
                wall_power: WallPower::Own,
                lanes,
            };
            let first = (next() % 3) as usize;
            let mut classes = std::vec![0u8; first];
            classes.extend_from_slice(&class);
            let map = crate::PerParticle(&classes);
            let scalar = bounded_sums(&fm(false), &map, first, &forces, &velocities[..]);
            let lanes = bounded_sums(&fm(true), &map, first, &forces, &velocities[..]);
            assert_eq!(lanes, scalar, "round {round}");
            let whole = n / 8 * 8;
            match crate::lanes::fire_sums(
                &limit2,
                &map,
                first,
                &forces[..whole],
                &velocities[..whole],
            ) {
                Some(_) => taken += 1,
                None => {
                    let past = |x: &i64| x.unsigned_abs() >= 1 << 52;
                    assert!(
                        forces[..whole].iter().flatten().any(past)
                            || velocities[..whole]
                                .iter()
                                .flatten()
                                .any(|v| past(&v.to_bits())),
                        "round {round}: declined in range"
                    );
                    declined += 1;
                }
            }
        }
        assert!(
            taken > 1000 && declined > 100,
            "{taken} taken, {declined} declined"
        );
    }

    /// The unchecked sums are the checked sums wherever they are taken, and are declined
    /// past their bound, where `particle_sums` gives the checked sums (or their overflow).
    #[test]
    fn the_bounded_sums_are_the_checked_sums() {
        struct Opaque<'a>(&'a [[Speed; 3]]);
        impl crate::vectors::Vectors<Speed> for Opaque<'_> {
            fn count(&self) -> usize {
                self.0.len()
            }
            fn at(&self, i: usize) -> [Speed; 3] {
                self.0[i]
            }
        }
        let mut next = crate::test_rng::xorshift(0x9e37_79b9_7f4a_7c15);
        let limit = 1i64 << 30;
        let fm = FireModel {
            kick: [0; MAX_CLASSES],
            wall_kick: 0,
            limit: [limit; MAX_CLASSES],
            limit2: [(limit as u128).pow(2); MAX_CLASSES],
            wall_limit: 0,
            scale_max: 1 << SCALE_FRAC,
            wall_power: WallPower::Own,
            lanes: false,
        };
        let (mut taken, mut declined) = (0u32, 0u32);
        for round in 0..400u32 {
            let n = 1 + (next() % 300) as usize;
            // Magnitudes up to about 2^bits, the extremes of an i64 now and then.
            let bits = (next() % 64) as u32;
            let mut value = || -> i64 {
                let r = next();
                match (r % 97, round % 4) {
                    (0, 0) => i64::MIN,
                    (1, 0) => i64::MAX,
                    _ => (r as i64) >> (63 - bits.min(62)),
                }
            };
            let forces: std::vec::Vec<[i64; 3]> =
                (0..n).map(|_| [value(), value(), value()]).collect();
            let velocities: std::vec::Vec<[Speed; 3]> = (0..n)
                .map(|_| [value(), value(), value()].map(Speed::from_bits))
                .collect();
            let checked = checked_sums(&fm, &crate::Uniform, 0, &forces, &velocities[..]);
            let bounded = bounded_sums(&fm, &crate::Uniform, 0, &forces, &velocities[..]);
            // Storage that is not one slice (the host's threads' shared state) takes the
            // other branch of the speed pass.
            let opaque = bounded_sums(&fm, &crate::Uniform, 0, &forces, &Opaque(&velocities));
            assert_eq!(opaque, bounded, "round {round}");
            match bounded {
                Some(sums) => {
                    assert_eq!(checked, Ok(sums), "round {round}");
                    taken += 1;
                }
                None => {
                    let bound = 126 - (usize::BITS - n.leading_zeros());
                    let big = |x: &[i64; 3]| {
                        x.iter().map(|&c| (c as i128).pow(2) as u128).sum::<u128>() >> bound != 0
                    };
                    assert!(
                        forces.iter().any(big)
                            || velocities.iter().any(|v| big(&v.map(|s| s.to_bits()))),
                        "round {round}: declined in bounds"
                    );
                    declined += 1;
                }
            }
            assert_eq!(
                particle_sums(&fm, &crate::Uniform, 0, &forces, &velocities[..]),
                checked
            );
        }
        assert!(
            taken > 100 && declined > 100,
            "{taken} taken, {declined} declined"
        );
        // Norms that overflow with the other vector zero: each pass's own bound declines them.
        let huge = [[i64::MIN; 3]; 5];
        let zero = [[0i64; 3]; 5];
        let speeds = |x: &[[i64; 3]]| -> std::vec::Vec<[Speed; 3]> {
            x.iter().map(|v| v.map(Speed::from_bits)).collect()
        };
        for (forces, velocities) in [(&huge, speeds(&zero)), (&zero, speeds(&huge))] {
            assert!(checked_sums(&fm, &crate::Uniform, 0, forces, &velocities[..]).is_err());
            assert_eq!(
                bounded_sums(&fm, &crate::Uniform, 0, forces, &velocities[..]),
                None
            );
        }
    }
}
