//! Step 2: the `dt` and `α` ladders, and what this iteration's update does.

use super::{Fire, FireModel, FireSums, WallPower, ALPHA_START, N_DELAY, SCALE_FRAC, SCALE_MIN};
use crate::model::Model;

/// What step 2 decided for this iteration's update.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FireMove {
    /// `dt / dt0` of the Euler step, Q32.32.
    pub(super) scale: u64,
    /// `dt / dt0` of the half step back (0: none; `v` is zeroed then).
    pub(super) back: u64,
    /// `1 − α`, Q.32 (0 with no mixing).
    pub(super) keep: u64,
    /// `α |v| / |F|`, raw speed per raw force, Q.64 (0 with no mixing).
    pub(super) steer: u128,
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
pub(super) fn dt_of(model: &Model, scale: u64) -> i64 {
    ((model.dt as i128 * scale as i128) >> SCALE_FRAC) as i64
}

/// `dt / m` at the `dt` of `scale` from `dt0 / m` (`kick`).
#[inline(always)]
pub(super) fn scaled_kick(kick: i64, scale: u64) -> i64 {
    ((kick as i128 * scale as i128) >> SCALE_FRAC) as i64
}

#[cfg(test)]
// Tests compare against floating-point references computed independently of the kernels.
#[allow(clippy::float_arithmetic)]
mod tests {
    use super::*;
    use crate::model::MAX_CLASSES;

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
            lanes: false,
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
