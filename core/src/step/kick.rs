//! The kick of a dynamic step: each particle's new velocity from its force sum, through the
//! implicit dashpot's division, checked against the speed limit.

use super::{blow_up, lean_kick, overflow, DASHPOT_SHIFT, KICK_SHIFT, NONE};
use crate::classes::ClassMap;
use crate::error::{Buffer, Error};
use crate::model::Model;
use crate::units::{mul_round, Speed, RATIO_FRAC, RECIP_FRAC};
use crate::vectors::Vectors;

/// `dv / (1 + b)` with `b` the raw Q32.32 dashpot sum, rounded to nearest.
#[inline(always)]
fn damp_divide(dv: [i64; 3], b: i64) -> [i64; 3] {
    let rec = damp_reciprocal(b);
    dv.map(|x| mul_round(x, rec, RECIP_FRAC) as i64)
}

/// `f − γ m v`: the explicit part of the drag (its implicit part is in the divisor).
#[inline(always)]
fn with_drag(f: [i64; 3], coef: i64, v: [i64; 3], particle: usize) -> Result<[i64; 3], Error> {
    let mut out = [0i64; 3];
    for a in 0..3 {
        out[a] = i64::try_from(f[a] as i128 - mul_round(coef, v[a], DASHPOT_SHIFT))
            .map_err(|_| overflow("drag force", particle))?;
    }
    Ok(out)
}

#[inline(always)]
fn kick(f: [i64; 3], k: i64, particle: usize) -> Result<[i64; 3], Error> {
    let mut dv = [0i64; 3];
    for a in 0..3 {
        dv[a] = i64::try_from(mul_round(f[a], k, KICK_SHIFT))
            .map_err(|_| overflow("velocity change", particle))?;
    }
    Ok(dv)
}

/// Replaces the force sums of particles `first..first + forces.len()` by their new
/// velocities (raw [`Speed`] bits), checked against the speed limit. `damp` (empty when the
/// model is undamped) and `velocities` hold the same particles as `forces`, so a thread can
/// kick its own chunk. Nothing of the state is touched, so on error the step can be abandoned
/// cleanly.
pub fn kick_velocities<C: ClassMap, V: Vectors<Speed> + ?Sized>(
    model: &Model,
    classes: &C,
    first: usize,
    forces: &mut [[i64; 3]],
    damp: &[i64],
    velocities: &V,
) -> Result<(), Error> {
    if model.damped() {
        kick_range::<C, V, true>(model, classes, first, forces, damp, velocities)
    } else {
        kick_range::<C, V, false>(model, classes, first, forces, damp, velocities)
    }
}

fn kick_range<C: ClassMap, V: Vectors<Speed> + ?Sized, const DAMPED: bool>(
    model: &Model,
    classes: &C,
    first: usize,
    forces: &mut [[i64; 3]],
    damp: &[i64],
    velocities: &V,
) -> Result<(), Error> {
    let drag = model.drag_dt != 0;
    if velocities.count() < forces.len() || (DAMPED && damp.len() < forces.len()) {
        return Err(Error::BufferTooSmall {
            buffer: Buffer::Particles,
            needed: forces.len(),
            provided: velocities
                .count()
                .min(if DAMPED { damp.len() } else { usize::MAX }),
        });
    }
    let mut start = 0;
    #[cfg(target_arch = "x86_64")]
    if model.lanes && !drag {
        if let Some(v) = velocities.as_slice() {
            start = kick_lanes::<C, DAMPED>(model, classes, first, forces, damp, v)?;
        }
    }
    let lean = lean_kick::lean_kick(model.gravity_kick, model.speed_limit).filter(|_| !drag);
    let bounds = model.kick.map(lean_kick::force_bound);
    for (k, f) in forces.iter_mut().enumerate().skip(start) {
        let b = if DAMPED { damp[k] } else { 0 };
        let (c, v) = (classes.class_of(first + k), velocities.at(k));
        let quick = lean.and_then(|lean| {
            let recip = (DAMPED && b != 0).then(|| damp_reciprocal(b));
            let v = v.map(|x| x.to_bits());
            lean.velocity::<DAMPED>(*f, v, (model.kick[c], bounds[c]), recip)
        });
        *f = match quick {
            Some(nv) => nv,
            None => kick_particle::<DAMPED>(model, c, first + k, *f, v, b)?,
        };
    }
    Ok(())
}

/// Particle `i`'s (class `c`) new velocity from its force sum `f`, velocity `v` and, when
/// `DAMPED`, dashpot sum `b`.
#[inline(always)]
pub(super) fn kick_particle<const DAMPED: bool>(
    model: &Model,
    c: usize,
    i: usize,
    f: [i64; 3],
    v: [Speed; 3],
    b: i64,
) -> Result<[i64; 3], Error> {
    let drag = model.drag_dt != 0;
    let f = if drag {
        with_drag(f, model.drag_coef[c], v.map(|x| x.to_bits()), i)?
    } else {
        f
    };
    let mut dv = kick(f, model.kick[c], i)?;
    if model.gravity_kick != 0 {
        // Weight m g over the mass: the same for every class, and divided by the implicit
        // dashpot's divisor with the contact forces (it is part of A⁻¹ F).
        dv[2] = dv[2]
            .checked_add(model.gravity_kick)
            .ok_or(overflow("velocity change", i))?;
    }
    let b = b + model.drag_dt;
    // A particle with no contact and no drag (most of a gas, a packing's floaters) has
    // b = 0, where the division is exactly the identity: skip its 128-bit division.
    if (DAMPED || drag) && b != 0 {
        dv = damp_divide(dv, b);
    }
    let mut nv = [0i64; 3];
    for a in 0..3 {
        nv[a] = v[a]
            .to_bits()
            .checked_add(dv[a])
            .ok_or(blow_up(model, i, i64::MAX))?;
        if nv[a].unsigned_abs() > model.speed_limit as u64 {
            return Err(blow_up(model, i, nv[a]));
        }
    }
    Ok(nv)
}

/// `2^94 / (2^32 + b)`, the damping divisor's reciprocal ([`damp_divide`]'s), or `2^62` (the
/// identity there) for `b = 0`.
#[inline(always)]
pub(super) fn damp_reciprocal(b: i64) -> i64 {
    if b == 0 {
        return 1 << RECIP_FRAC;
    }
    let a = (1u128 << RATIO_FRAC) + b as u128;
    ((1u128 << (RATIO_FRAC + RECIP_FRAC)) / a) as i64
}

/// [`kick_range`] without drag for whole groups of eight particles on the IFMA lanes, a group
/// the lanes decline one by one (the same bits: `lanes::kicked_velocities` gives
/// [`kick_particle`]'s values or declines). Returns the first particle not kicked.
#[cfg(target_arch = "x86_64")]
fn kick_lanes<C: ClassMap, const DAMPED: bool>(
    model: &Model,
    classes: &C,
    first: usize,
    forces: &mut [[i64; 3]],
    damp: &[i64],
    velocities: &[[Speed; 3]],
) -> Result<usize, Error> {
    use crate::lanes::DRIFT_GROUP as GROUP;
    // Groups whose classes and reciprocals are written a batch ahead of the lanes' loads of
    // them (a load right after the stores it reads would wait for them).
    const GROUPS: usize = 8;
    let n = forces.len().min(velocities.len());
    let mut k = 0;
    while k + GROUP <= n {
        let groups = ((n - k) / GROUP).min(GROUPS);
        let mut class = [0i64; GROUPS * GROUP];
        let mut rec = [1i64 << RECIP_FRAC; GROUPS * GROUP];
        // Bit g: group g has a dashpot sum (without one the division is the identity).
        let mut divided = 0u32;
        for p in 0..groups * GROUP {
            class[p] = classes.class_of(first + k + p) as i64;
            if DAMPED && damp[k + p] != 0 {
                rec[p] = damp_reciprocal(damp[k + p]);
                divided |= 1 << (p / GROUP);
            }
        }
        for g in 0..groups {
            let o = k + g * GROUP;
            let (Some(group), Some(v)) = (
                forces[o..].first_chunk_mut::<GROUP>(),
                velocities[o..].first_chunk::<GROUP>(),
            ) else {
                break;
            };
            let c = class[g * GROUP..]
                .first_chunk::<GROUP>()
                .unwrap_or(&[0; GROUP]);
            let r = rec[g * GROUP..]
                .first_chunk::<GROUP>()
                .unwrap_or(&[0; GROUP]);
            let (kick, gravity, limit) =
                (&model.kick, model.gravity_kick, model.speed_limit as u64);
            let kicked = if divided >> g & 1 != 0 {
                crate::lanes::kicked_velocities::<true>(group, v, c, kick, r, gravity, limit)
            } else {
                crate::lanes::kicked_velocities::<false>(group, v, c, kick, r, gravity, limit)
            };
            match kicked {
                Some(out) => *group = out,
                None => {
                    for p in 0..GROUP {
                        let b = if DAMPED { damp[o + p] } else { 0 };
                        group[p] = kick_particle::<DAMPED>(
                            model,
                            c[p] as usize,
                            first + o + p,
                            group[p],
                            v[p],
                            b,
                        )?;
                    }
                }
            }
        }
        k += groups * GROUP;
    }
    Ok(k)
}

/// The top wall's new velocity from its contact force and dashpot sum (the two sums
/// [`accumulate_forces`](super::accumulate_forces) returns, summed over ranges, as [`Force`](crate::units::Force) and
/// [`Ratio`](crate::units::Ratio)) and the applied load.
pub fn kick_wall(
    model: &Model,
    wall: &crate::state::TopWall,
    wall_force: crate::units::Force,
    wall_damp: crate::units::Ratio,
) -> Result<Speed, Error> {
    let (wall_f, wall_b) = (wall_force.to_bits(), wall_damp.to_bits());
    let load = wall_f
        .checked_sub(model.wall_load)
        .ok_or(overflow("wall force", NONE))?;
    let mut f = [0, 0, load];
    if model.drag_dt != 0 {
        f = with_drag(f, model.drag_wall, [0, 0, wall.vz.to_bits()], NONE)?;
    }
    let mut dvw = kick(f, model.wall_kick, NONE)?;
    if model.damped() || model.drag_dt != 0 {
        let b = wall_b
            .checked_add(model.drag_dt)
            .ok_or(overflow("wall damping", NONE))?;
        dvw = damp_divide(dvw, b);
    }
    let mut vw = wall
        .vz
        .to_bits()
        .checked_add(dvw[2])
        .ok_or(blow_up(model, NONE, i64::MAX))?;
    if model.wall_speed_cap > 0 {
        vw = vw.clamp(-model.wall_speed_cap, model.wall_speed_cap);
    }
    if vw.unsigned_abs() > model.speed_limit as u64 {
        return Err(blow_up(model, NONE, vw));
    }
    Ok(Speed::from_bits(vw))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The kick skips the division at `b = 0`, which is only the same bits if the division
    /// by `1 + 0` is the identity for every velocity change.
    #[test]
    fn the_dashpot_division_by_one_is_the_identity() {
        let edges = [i64::MIN, i64::MIN + 1, -1, 0, 1, i64::MAX - 1, i64::MAX];
        for &e in &edges {
            assert_eq!(
                damp_divide([e, -e.max(i64::MIN + 1), e / 3], 0),
                [e, -e.max(i64::MIN + 1), e / 3]
            );
        }
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x as i64) >> (x % 63)
        };
        for _ in 0..10_000 {
            let dv = [next(), next(), next()];
            assert_eq!(damp_divide(dv, 0), dv);
        }
        // And a non-zero sum does divide: the test would notice a division skipped wrongly.
        assert_eq!(
            damp_divide([1 << 40, -(1 << 40), 3], 1 << RATIO_FRAC),
            [1 << 39, -(1 << 39), 2]
        );
    }

    /// On a CPU with IFMA the kick's lanes give [`kick_particle`]'s new velocities, damped
    /// and not, with several classes and the weight: at the roundings' ties (`f k / 2^52` at
    /// a half, and dashpot sums `b` of 1 and 3, whose reciprocals halve and quarter `dv`),
    /// and they decline a group only where a value is past their ranges or the scalar step
    /// fails (a speed past the limit).
    #[test]
    fn the_kick_lanes_give_the_scalar_kick() {
        use crate::units::{Length, Ratio};
        let radii = [
            Length::from_num(0.5),
            Length::from_num(1),
            Length::from_num(2.5),
        ];
        let masses = [Ratio::ONE, Ratio::from_num(8), Ratio::from_num(125)];
        let model_with = |damping: f64| {
            Model::new(&crate::ModelSpec {
                radii: &radii,
                masses: &masses,
                box_x: Length::from_num(40),
                box_y: Length::from_num(40),
                damping: Ratio::from_num(damping),
                damping_ratio_cap: Ratio::ZERO,
                drag: Ratio::ZERO,
                dt: Ratio::from_num(0.02),
                skin: Length::from_num(0.2),
                wall_mass: Ratio::from_num(1000),
                wall_load: crate::units::Force::from_num(0.01),
                wall_speed_cap: Speed::ZERO,
                gravity_kick: Speed::from_num(-1e-4),
            })
            .expect("a valid model")
        };
        let mut next = crate::test_rng::xorshift(0x9e37_79b9_7f4a_7c15);
        let (mut laned, mut declined, mut ties) = (0, 0, 0);
        for damping in [0.0, 0.5] {
            let model = model_with(damping);
            if !model.lanes {
                return; // No IFMA here: the scalar kick is the only path.
            }
            assert_eq!(model.damped(), damping > 0.0);
            for round in 0..20_000 {
                let mut f = [[0i64; 3]; 8];
                let mut v = [[Speed::ZERO; 3]; 8];
                let (mut class, mut b, mut rec) = ([0i64; 8], [0i64; 8], [0i64; 8]);
                for p in 0..8 {
                    let c = (next() % 3) as usize;
                    class[p] = c as i64;
                    let k = model.kick[c];
                    for a in 0..3 {
                        let r = next();
                        let m = match r % 5 {
                            // A tie of f k / 2^52: (2m + 1) 2^(51 − tz(k)), below 2^52.
                            0 => {
                                let tz = k.trailing_zeros().min(51);
                                let m = (r >> 40) % (1 << tz.min(20));
                                ((2 * m + 1) << (51 - tz)) as i64
                            }
                            1 if round % 7 == 0 => (1 << 52) + (r >> 40) as i64,
                            _ => ((r >> 16) >> (r % 48)) as i64,
                        };
                        f[p][a] = if r & (1 << 8) == 0 { m } else { -m };
                        ties += u32::from(r.is_multiple_of(5));
                        let speed = (next() >> (14 + next() % 40)) as i64;
                        let speed = if round % 50 == 0 && a == 2 {
                            model.speed_limit
                        } else {
                            speed
                        };
                        v[p][a] = Speed::from_bits(if r & (1 << 9) == 0 { speed } else { -speed });
                    }
                    b[p] = match next() % 4 {
                        0 => 0,
                        1 => 1 << 32,
                        2 => 3 << 32,
                        _ => (next() >> 30) as i64,
                    };
                    if model.damped() {
                        rec[p] = damp_reciprocal(b[p]);
                    }
                }
                let scalar: std::vec::Vec<Result<[i64; 3], Error>> = (0..8)
                    .map(|p| {
                        let bp = if model.damped() { b[p] } else { 0 };
                        if model.damped() {
                            kick_particle::<true>(&model, class[p] as usize, p, f[p], v[p], bp)
                        } else {
                            kick_particle::<false>(&model, class[p] as usize, p, f[p], v[p], bp)
                        }
                    })
                    .collect();
                let lanes = if model.damped() {
                    crate::lanes::kicked_velocities::<true>(
                        &f,
                        &v,
                        &class,
                        &model.kick,
                        &rec,
                        model.gravity_kick,
                        model.speed_limit as u64,
                    )
                } else {
                    crate::lanes::kicked_velocities::<false>(
                        &f,
                        &v,
                        &class,
                        &model.kick,
                        &rec,
                        model.gravity_kick,
                        model.speed_limit as u64,
                    )
                };
                match lanes {
                    Some(out) => {
                        laned += 1;
                        for p in 0..8 {
                            assert_eq!(scalar[p], Ok(out[p]), "round {round} particle {p}");
                        }
                    }
                    None => {
                        declined += 1;
                        // Past the lanes' ranges or an error of the scalar step.
                        let wide = f.iter().flatten().any(|x| x.unsigned_abs() >= 1 << 52)
                            || (model.damped()
                                && (0..8).any(|p| {
                                    kick(f[p], model.kick[class[p] as usize], p).is_ok_and(|dv| {
                                        dv.iter().enumerate().any(|(a, &x)| {
                                            let g = if a == 2 { model.gravity_kick } else { 0 };
                                            (x + g).unsigned_abs() >= 1 << 52
                                        })
                                    })
                                }));
                        assert!(wide || scalar.iter().any(|r| r.is_err()), "round {round}");
                    }
                }
            }
        }
        assert!(
            laned > 10_000 && declined > 1_000 && ties > 10_000,
            "{laned} {declined} {ties}"
        );
    }
}
