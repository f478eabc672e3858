//! FIRE 2.0 relaxation (Bitzek et al. 2006; Guénolé et al. 2020) to a static packing, in exact
//! integer arithmetic.
//!
//! The particles and the top wall are the degrees of freedom; the wall's force is its contact
//! force minus the load, so the rest point is a packing at the applied stress. One iteration,
//! from positions `x`, velocities `v` and the forces `F(x)`:
//! 1. `P = Σ F·v`, `ΣF²`, `Σv²` over the particles, and the wall's own `P_w = F_w v_w`:
//!    exact integer sums, so any split of the particles gives the same bits.
//! 2. `P > 0`: after [`N_DELAY`] such iterations in a row, `dt ← min(1.1 dt, dt_max)` and
//!    `α ← 0.99 α`. `P ≤ 0`: `dt ← max(dt / 2, dt_min)` (not during the first [`N_DELAY`]
//!    iterations), `α ← α_start`, `x ← x − dt v / 2`, `v ← 0` for the particles.
//! 3. Semi-implicit Euler: `v ← v + dt F / m`; if `P > 0`, `v ← (1 − α) v + α |v| F / |F|`
//!    (`|v|`, `|F|` from step 1, `|v|/|F|` by an exact integer square root); `x ← x + dt v`.
//!    The wall takes the same `dt` without mixing, and steps back half a step and stops when
//!    its own `P_w ≤ 0` ([`WallPower::Own`]).
//!
//! Why the wall has its own power test: the wall rests on every particle of the top layer, so
//! its force is a sum over ~N^(2/3) contacts and its oscillation on them can carry as much
//! power as all particles together. In the global sum of FIRE 2.0 ([`WallPower::Shared`]) its
//! uphill half-periods then turn `P` negative and stop every particle: in a 25,000-sphere
//! packing 35 times per 1000 iterations, holding `dt` at 3–5× dt0 against its 9.2×, so the
//! packing froze far from balance. Stopping the wall alone removes that coupling; the rest
//! point is the same.
//!
//! `dt` and `α` live on integer ladders (`dt = dt0 · s`, `s` in Q32.32 grown by `s + s/10`
//! and halved by a shift; `α` in Q.32 shrunk by `α · 99 / 100`), so a run is the same bits on
//! any machine and resumes exactly from the [`Fire`] state a checkpoint keeps.
//!
//! The stop test is per body and exact: every particle's `|F_i|` at most its class's limit
//! and the wall's `|F_contact − load|` at most its own, compared as integers.

use crate::classes::ClassMap;
use crate::error::{Body, Error};
use crate::model::{Model, MAX_CLASSES};
use crate::pair::norm2;
use crate::state::{State, TopWall};
use crate::step::{move_particles, DRIFT_SHIFT};
use crate::units::{shr_round, Force, Ratio, Speed, FORCE_FRAC, KICK_FRAC, SPEED_FRAC};

/// Iterations with `P > 0` before `dt` may grow, and at the start before it may shrink.
pub const N_DELAY: u32 = 20;
/// `α` right after a start or a `P ≤ 0` iteration, Q.32 (0.25).
pub const ALPHA_START: u32 = 1 << 30;
/// Fractional bits of the `dt` scale and of `α`.
const SCALE_FRAC: u32 = 32;
/// The smallest `dt` scale, `dt_min = dt0 / 50` (Q32.32).
const SCALE_MIN: u64 = (1 << SCALE_FRAC) / 50;
/// Shift of `F · dt/m` (Q24.40 · Q.60) down to a speed.
const KICK_SHIFT: u32 = FORCE_FRAC + KICK_FRAC - SPEED_FRAC;

/// How the top wall takes part in the power test of step 2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WallPower {
    /// The wall has its own test: it stops alone when `F_w v_w ≤ 0`, and the particles' `P`
    /// and norms leave it out.
    #[default]
    Own,
    /// The wall is one more body of the global `P` and of both norms (FIRE 2.0 as published).
    Shared,
}

/// What a relaxation needs besides the [`Model`]: its step ceiling, the masses it moves with
/// and its stop limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FireSpec<'a> {
    /// The largest `dt`, as a multiple of the model's `dt` (at least 1; FIRE's own `P ≤ 0`
    /// test guards stability above the leapfrog bound, but the caller should keep it below).
    pub dt_max: Ratio,
    /// The mass each class moves with, in units of the smallest (empty: the model's own). The
    /// rest points do not depend on the masses, only the path does.
    pub masses: &'a [Ratio],
    /// Per class, the largest `|F_i|` of a relaxed particle.
    pub force_limits: &'a [Force],
    /// The largest `|F_contact − load|` of a relaxed top wall.
    pub wall_limit: Force,
    /// How the wall takes part in the power test.
    pub wall_power: WallPower,
}

/// Derived tables of a [`FireSpec`].
#[derive(Debug, Clone)]
pub struct FireModel {
    /// `dt0 / m` per class, raw Q.60.
    kick: [i64; MAX_CLASSES],
    /// `dt0 / M_wall`, raw Q.60.
    wall_kick: i64,
    /// Force limits per class, raw.
    limit: [i64; MAX_CLASSES],
    /// Their squares.
    limit2: [u128; MAX_CLASSES],
    /// The wall's force limit, raw.
    wall_limit: i64,
    /// The largest `dt` scale, Q32.32.
    scale_max: u64,
    /// How the wall takes part in the power test.
    wall_power: WallPower,
}

impl FireModel {
    /// The force limit of class `c`'s particles.
    pub fn force_limit(&self, c: usize) -> Force {
        Force::from_bits(self.limit.get(c).copied().unwrap_or(0))
    }

    /// The top wall's force limit.
    pub fn wall_limit(&self) -> Force {
        Force::from_bits(self.wall_limit)
    }

    /// `dt / dt0` of a relaxation in state `fire`.
    pub fn dt_scale(fire: &Fire) -> Ratio {
        Ratio::from_bits(fire.scale as i64)
    }

    /// Checks `spec` against `model` (undamped, no drag: a relaxation has neither) and derives
    /// its tables.
    pub fn new(model: &Model, spec: &FireSpec<'_>) -> Result<FireModel, Error> {
        let invalid = |name, allowed| Err(Error::InvalidParameter { name, allowed });
        if model.damped() || model.drag_dt != 0 {
            return invalid("damping", "zero in a relaxation (no dashpot and no drag)");
        }
        if spec.dt_max < Ratio::ONE || spec.dt_max > Ratio::from_num(1000) {
            return invalid("fire_dt_max", "in [1, 1000] times the model's dt");
        }
        let classes = model.classes();
        if spec.force_limits.len() != classes {
            return invalid("force_limits", "one per class");
        }
        if !spec.masses.is_empty() && spec.masses.len() != classes {
            return invalid("masses", "one per class, or none");
        }
        let mut kick = model.kick;
        for (c, m) in spec.masses.iter().enumerate() {
            if *m <= Ratio::ZERO {
                return invalid("masses", "positive");
            }
            // dt0 / m with dt0 Q32.32 and m Q32.32: Q.60 after the shift.
            let q = ((model.dt as i128) << KICK_FRAC) / m.to_bits() as i128;
            kick[c] = i64::try_from(q).map_err(|_| Error::Overflow {
                quantity: "kick factor",
                body: Body::Scene,
            })?;
        }
        let mut limit = [0i64; MAX_CLASSES];
        let mut limit2 = [0u128; MAX_CLASSES];
        for (c, f) in spec.force_limits.iter().enumerate() {
            if *f < Force::ZERO {
                return invalid("force_limits", "non-negative");
            }
            limit[c] = f.to_bits();
            let b = f.to_bits().unsigned_abs() as u128;
            limit2[c] = b * b;
        }
        if spec.wall_limit < Force::ZERO {
            return invalid("wall_limit", "non-negative");
        }
        Ok(FireModel {
            kick,
            wall_kick: model.wall_kick,
            limit,
            limit2,
            wall_limit: spec.wall_limit.to_bits(),
            scale_max: spec.dt_max.to_bits() as u64,
            wall_power: spec.wall_power,
        })
    }
}

/// The state of a relaxation besides positions and velocities; a checkpoint keeps it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fire {
    /// `dt / dt0`, raw Q32.32.
    pub scale: u64,
    /// The mixing factor `α`, raw Q.32.
    pub alpha: u32,
    /// Iterations with `P > 0` in a row.
    pub positive: u32,
    /// Iterations since the start (saturating): the start's delay is counted in them.
    pub iterations: u64,
}

impl Default for Fire {
    /// A fresh start: `dt = dt0`, `α = α_start`.
    fn default() -> Self {
        Fire {
            scale: 1 << SCALE_FRAC,
            alpha: ALPHA_START,
            positive: 0,
            iterations: 0,
        }
    }
}

impl Fire {
    /// Whether `self` is a state a relaxation can be in (a checkpoint's fields are checked
    /// with it): the scale on its ladder's range and `α` at most `α_start`.
    pub fn is_valid(&self, fm: &FireModel) -> bool {
        (SCALE_MIN..=fm.scale_max.max(1 << SCALE_FRAC)).contains(&self.scale)
            && self.alpha <= ALPHA_START
    }
}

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
    // Two passes: one over all three sums keeps more 128-bit totals than x86-64 has
    // registers for, and spills them in every iteration.
    let (force2, over, force_high) = force_norm(fm, classes, first, forces);
    let (power, speed2, speed_high) = match velocities.as_slice() {
        Some(slice) => speed_norm_and_power(forces, slice.iter().copied()),
        None => speed_norm_and_power(forces, (0..n).map(|k| velocities.at(k))),
    };
    ((force_high | speed_high) >> high_bits == 0).then_some(FireSums {
        power,
        force2,
        speed2,
        over,
    })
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

/// What step 2 decided for this iteration's update.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FireMove {
    /// `dt / dt0` of the Euler step, Q32.32.
    scale: u64,
    /// `dt / dt0` of the half step back (0: none; `v` is zeroed then).
    back: u64,
    /// `1 − α`, Q.32 (0 with no mixing).
    keep: u64,
    /// `α |v| / |F|`, raw speed per raw force, Q.64 (0 with no mixing).
    steer: u128,
}

/// `sqrt(num / den)` in Q.32, to about 32 significant bits (0 when either is 0). The
/// quotient keeps at least 63 bits whatever the sizes: the numerator is shifted up and the
/// denominator down to fit, by shifts whose sum is even so the square root can undo them.
fn ratio_sqrt(num: u128, den: u128) -> u128 {
    if den == 0 || num == 0 {
        return 0;
    }
    let mut up = num.leading_zeros();
    let mut down = (128 - den.leading_zeros()).saturating_sub(64);
    // num / den · 2^64 = (num << up) / (den >> down) · 2^(64 - up - down).
    if (64 + up + down) % 2 == 1 {
        if up > 0 {
            up -= 1;
        } else {
            down += 1;
        }
    }
    let q = (num << up) / (den >> down);
    let e = 64 - up as i32 - down as i32;
    let r = q.isqrt();
    if e >= 0 {
        r << (e / 2)
    } else {
        r >> (-e / 2)
    }
}

/// Step 2: updates `fire` from the sums of this iteration and says how to move.
pub fn decide(fm: &FireModel, fire: &mut Fire, sums: &FireSums) -> FireMove {
    let old = fire.scale;
    fire.iterations = fire.iterations.saturating_add(1);
    if sums.power > 0 {
        fire.positive = fire.positive.saturating_add(1);
        if fire.positive > N_DELAY {
            fire.scale = (fire.scale + fire.scale / 10).min(fm.scale_max);
            fire.alpha = ((u64::from(fire.alpha) * 99) / 100) as u32;
        }
        let alpha = u64::from(fire.alpha);
        let ratio = ratio_sqrt(sums.speed2, sums.force2);
        FireMove {
            scale: fire.scale,
            back: 0,
            keep: (1u64 << SCALE_FRAC) - alpha,
            steer: ratio.saturating_mul(u128::from(alpha)),
        }
    } else {
        fire.positive = 0;
        if fire.iterations > u64::from(N_DELAY) {
            fire.scale = (fire.scale / 2).max(SCALE_MIN);
        }
        fire.alpha = ALPHA_START;
        FireMove {
            scale: fire.scale,
            back: old,
            keep: 0,
            steer: 0,
        }
    }
}

/// Step 2 for the particles and the wall: updates `fire` from the particles' sums, the
/// wall's and their total `all`, as [`FireModel`]'s [`WallPower`] says, and returns the
/// particles' move and the wall's.
pub fn decide_moves(
    fm: &FireModel,
    fire: &mut Fire,
    particles: &FireSums,
    wall: &FireSums,
    all: &FireSums,
) -> (FireMove, FireMove) {
    let old_scale = fire.scale;
    match fm.wall_power {
        WallPower::Shared => {
            let mv = decide(fm, fire, all);
            (mv, mv)
        }
        WallPower::Own => {
            let mv = decide(fm, fire, particles);
            (mv, wall_move(&mv, old_scale, wall))
        }
    }
}

/// The wall's move under its own power test ([`WallPower::Own`]): the particles' `dt`, no
/// mixing; uphill (`P_w ≤ 0`), half a step back at the previous `dt` (`old_scale`) and `v = 0`.
fn wall_move(particles: &FireMove, old_scale: u64, wall: &FireSums) -> FireMove {
    FireMove {
        scale: particles.scale,
        back: if wall.power > 0 { 0 } else { old_scale },
        keep: 0,
        steer: 0,
    }
}

/// `dt0 · scale` (Q32.32 · Q32.32) as a raw Q32.32 time.
fn dt_of(model: &Model, scale: u64) -> i64 {
    ((model.dt as i128 * scale as i128) >> SCALE_FRAC) as i64
}

/// `dt / m` at the `dt` of `scale` from `dt0 / m` (`kick`).
#[inline(always)]
fn scaled_kick(kick: i64, scale: u64) -> i64 {
    ((kick as i128 * scale as i128) >> SCALE_FRAC) as i64
}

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
fn scaled_kicks(fm: &FireModel, mv: &FireMove) -> [i64; MAX_CLASSES] {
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
fn kick_one(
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
/// `mixed_velocity`'s values or declines), the rest one by one.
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
    use crate::lanes::KICK_GROUP;
    const GROUP: usize = KICK_GROUP / 3;
    let kicks = scaled_kicks(fm, mv);
    let lean = |f, v, k| mixed_velocity(f, v, k, keep, steer, limit);
    let n = forces.len().min(velocities.count());
    let mut start = 0;
    while start < n {
        let end = (start + GROUP).min(n);
        let group = &mut forces[start..end];
        let (mut f, mut v, mut k) = ([0i64; KICK_GROUP], [0i64; KICK_GROUP], [0i64; KICK_GROUP]);
        let mut class = [0usize; GROUP];
        for (p, fp) in group.iter().enumerate() {
            let vp = velocities.at(start + p).map(|s| s.to_bits());
            class[p] = classes.class_of(first + start + p);
            for a in 0..3 {
                (f[3 * p + a], v[3 * p + a], k[3 * p + a]) = (fp[a], vp[a], kicks[class[p]]);
            }
        }
        let laned = if group.len() == GROUP {
            crate::lanes::mixed_velocities(&f, &v, &k, keep, steer, limit)
        } else {
            None
        };
        match laned {
            Some(out) => {
                for (p, fp) in group.iter_mut().enumerate() {
                    *fp = [out[3 * p], out[3 * p + 1], out[3 * p + 2]];
                }
            }
            None => {
                for (p, fp) in group.iter_mut().enumerate() {
                    let i = first + start + p;
                    let vp = [v[3 * p], v[3 * p + 1], v[3 * p + 2]];
                    *fp = kick_one(model, fm, mv, &kicks, class[p], i, *fp, vp, &lean)?;
                }
            }
        }
        start = end;
    }
    Ok(())
}

/// `new_velocity` of a mixing move (`v` kept, `keep = 1 − α`, and `α |v|/|F|` as its high
/// and low words `steer`, the high word below 2^62) when `|v + dt F/m| < 2^62` and the result
/// is within the speed limit; `None` otherwise. Then `|F · steer| < 2^127`, so
/// `new_velocity`'s checked product does not fail either and the two agree. Branch-free: a
/// value out of range only sets the flag.
#[inline(always)]
fn mixed_velocity(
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

/// The ranges in which [`MixBounds::velocity`] is exact, for one mixing move.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct MixBounds {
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
    fn new(keep: i64, (hi, lo): (i64, u64), limit: u64) -> Option<MixBounds> {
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
    fn velocity(&self, f: [i64; 3], v: [i64; 3], k: i64) -> Option<[i64; 3]> {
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
fn kick_mixed_in_bounds<C: ClassMap, V: crate::vectors::Vectors<Speed> + ?Sized>(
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

/// Commits new velocities `new_v` (from [`kick_particles`]) and moves the particles (not
/// wrapped into the box: see [`crate::image`]): the half step back with the old velocities
/// first, if the move has one. Returns whether any moved more than half the skin from its
/// `reference` position.
pub fn drift_particles<V, P>(
    model: &Model,
    mv: &FireMove,
    new_v: &[[i64; 3]],
    velocities: &mut V,
    positions: &mut P,
    reference: &[[crate::units::Length; 3]],
) -> bool
where
    V: crate::vectors::VectorsMut<Speed> + ?Sized,
    P: crate::vectors::VectorsMut<crate::units::Length> + ?Sized,
{
    let dt = dt_of(model, mv.scale);
    let back = dt_of(model, mv.back);
    if back > 0 {
        move_particles::<V, P, true>(model, dt, back, new_v, velocities, positions, reference)
    } else {
        move_particles::<V, P, false>(model, dt, 0, new_v, velocities, positions, reference)
    }
}

/// Commits the wall's new velocity `vz` (from [`kick_wall`]) and moves it, half step back
/// included.
pub fn drift_wall(model: &Model, mv: &FireMove, wall: &mut TopWall, vz: Speed) {
    let mut z = wall.z.to_bits();
    if mv.back > 0 {
        let back = dt_of(model, mv.back);
        z -= shr_round(wall.vz.to_bits() as i128 * back as i128, DRIFT_SHIFT + 1) as i64;
    }
    z += shr_round(
        vz.to_bits() as i128 * dt_of(model, mv.scale) as i128,
        DRIFT_SHIFT,
    ) as i64;
    wall.vz = vz;
    wall.z = crate::units::Length::from_bits(z);
}

/// What a relaxation iteration found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FireReport {
    /// The neighbour list was rebuilt first.
    pub rebuilt: bool,
    /// The sums of this iteration's state (before it moved).
    pub sums: FireSums,
    /// Every body was within its limit: the state was left as it was.
    pub relaxed: bool,
}

/// One relaxation iteration on one thread of a checked state ([`crate::Stepper::fire_step`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn fire_step<C: ClassMap>(
    model: &Model,
    fm: &FireModel,
    classes: &C,
    fire: &mut Fire,
    state: &mut State<'_>,
    ws: &mut crate::step::Workspace<'_>,
    test: bool,
    checked: crate::step::Checked,
) -> Result<FireReport, Error> {
    let (rebuilt, contact, _) =
        crate::step::forces_on_one_thread(model, classes, state, ws, checked)?;
    let n = state.positions.len();
    let net = contact
        .checked_sub(model.wall_load)
        .ok_or(Error::Overflow {
            quantity: "wall force",
            body: Body::TopWall,
        })?;
    let particles = particle_sums(fm, classes, 0, &ws.forces[..n], state.velocities)?;
    let wall = wall_sums(fm, state.wall, net)?;
    let sums = particles.plus(wall)?;
    if test && sums.over == 0 {
        return Ok(FireReport {
            rebuilt,
            sums,
            relaxed: true,
        });
    }
    let mut next = *fire;
    let (mv, wall_mv) = decide_moves(fm, &mut next, &particles, &wall, &sums);
    kick_particles(
        model,
        fm,
        &mv,
        classes,
        0,
        &mut ws.forces[..n],
        state.velocities,
    )?;
    let vw = kick_wall(model, fm, &wall_mv, state.wall, net)?;
    if drift_particles(
        model,
        &mv,
        &ws.forces[..n],
        state.velocities,
        state.positions,
        ws.neighbors.reference(),
    ) {
        ws.neighbors.invalidate();
    }
    drift_wall(model, &wall_mv, state.wall, vw);
    *fire = next;
    Ok(FireReport {
        rebuilt,
        sums,
        relaxed: false,
    })
}

#[cfg(test)]
// Tests compare against floating-point references computed independently of the kernels.
#[allow(clippy::float_arithmetic)]
mod tests {
    use super::*;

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

    /// The lanes' mixing kick gives `mixed_velocity`'s values for eight particles at once,
    /// and declines a group only where `mixed_velocity` declines one of its particles or a
    /// value is past the lanes' ranges: forces, speeds, kicks and steering factors over many
    /// decades, both signs, rounding ties and the edges of the ranges.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_mixing_lanes_agree_with_the_lean_kick() {
        use crate::lanes::KICK_GROUP;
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
            let k: [i64; KICK_GROUP] = core::array::from_fn(|c| kp[c / 3]);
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
            match crate::lanes::mixed_velocities(&f, &v, &k, keep, steer, limit) {
                Some(out) => {
                    for p in 0..8 {
                        assert_eq!(
                            scalar[p],
                            Some([out[3 * p], out[3 * p + 1], out[3 * p + 2]]),
                            "round {round} particle {p}"
                        );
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

    #[test]
    fn ratio_sqrt_matches_the_float_square_root() {
        for (num, den) in [
            (4u128, 1u128),
            (1, 4),
            (2, 1),
            (1 << 100, 3),
            (7, 1 << 90),
            (u128::MAX / 3, 5),
            (12345, 678),
        ] {
            let got = ratio_sqrt(num, den) as f64 / 2f64.powi(32);
            let want = (num as f64 / den as f64).sqrt();
            assert!(
                (got - want).abs() <= want * 1e-9 + 2f64.powi(-31),
                "{num}/{den}: {got} vs {want}"
            );
        }
        assert_eq!(ratio_sqrt(5, 0), 0);
    }

    /// The wall's own move takes the particles' time step and never mixes; uphill it steps
    /// back half of the previous step and stops, whatever the particles do.
    #[test]
    fn the_wall_steps_back_alone_on_its_own_negative_power() {
        let particles = FireMove {
            scale: 3 << 32,
            back: 0,
            keep: 1 << 31,
            steer: 12345,
        };
        let with = |power| FireSums {
            power,
            ..FireSums::default()
        };
        let uphill = wall_move(&particles, 5 << 32, &with(-1));
        assert_eq!(
            uphill,
            FireMove {
                scale: 3 << 32,
                back: 5 << 32,
                keep: 0,
                steer: 0
            }
        );
        assert_eq!(wall_move(&particles, 5 << 32, &with(0)).back, 5 << 32);
        let downhill = wall_move(&particles, 5 << 32, &with(1));
        assert_eq!(
            (downhill.scale, downhill.back, downhill.keep, downhill.steer),
            (3 << 32, 0, 0, 0)
        );
    }

    #[test]
    fn the_ladders_grow_after_the_delay_and_halve_on_negative_power() {
        let fm = FireModel {
            kick: [0; MAX_CLASSES],
            wall_kick: 0,
            limit: [0; MAX_CLASSES],
            limit2: [0; MAX_CLASSES],
            wall_limit: 0,
            scale_max: 10 << 32,
            wall_power: WallPower::Own,
        };
        let mut fire = Fire::default();
        let up = FireSums {
            power: 1,
            ..FireSums::default()
        };
        for _ in 0..N_DELAY {
            decide(&fm, &mut fire, &up);
        }
        assert_eq!(fire.scale, 1 << 32);
        decide(&fm, &mut fire, &up);
        assert_eq!(fire.scale, (1u64 << 32) + (1u64 << 32) / 10);
        assert_eq!(fire.alpha, ((u64::from(ALPHA_START) * 99) / 100) as u32);
        for _ in 0..200 {
            decide(&fm, &mut fire, &up);
        }
        assert_eq!(fire.scale, 10 << 32);
        let mv = decide(&fm, &mut fire, &FireSums::default());
        assert_eq!(
            (mv.back, fire.scale, fire.alpha),
            (10 << 32, 5 << 32, ALPHA_START)
        );
    }
}
