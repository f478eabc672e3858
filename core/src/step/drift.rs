//! The drift: the particles' and the wall's moves at their new velocities, and whether a
//! particle left its half skin (the neighbour list is then due).

use super::DRIFT_SHIFT;
use crate::image::listed_separation;
use crate::model::Model;
use crate::pair::norm2;
use crate::units::{mul_round, Speed};
use crate::vectors::VectorsMut;

/// Commits new velocities `new_v` (from [`kick_velocities`](super::kick_velocities)) and moves the particles they
/// belong to (not wrapped into the box: see [`crate::image`]); `velocities`, `positions` and
/// `reference` hold the same particles as `new_v` (the shortest of them sets how many).
/// Returns whether any moved more than half the skin from its `reference` position, i.e.
/// whether the neighbour list must be rebuilt.
pub fn drift_particles<V, P>(
    model: &Model,
    new_v: &[[i64; 3]],
    velocities: &mut V,
    positions: &mut P,
    reference: &[[crate::units::Length; 3]],
) -> bool
where
    V: VectorsMut<Speed> + ?Sized,
    P: VectorsMut<crate::units::Length> + ?Sized,
{
    move_particles::<V, P, false>(model, model.dt, 0, new_v, velocities, positions, reference)
}

/// The drift loop of a dynamic step and of a FIRE iteration: commits `new_v` and moves each
/// particle by `new_v dt`, after stepping it back by `old_v back / 2` first when `BACK` (FIRE's
/// half step back on an uphill move). `dt` and `back` are raw Ratio time steps. Returns
/// whether any particle moved more than half the skin from its `reference` position.
#[inline(always)]
pub(crate) fn move_particles<V, P, const BACK: bool>(
    model: &Model,
    dt: i64,
    back: i64,
    new_v: &[[i64; 3]],
    velocities: &mut V,
    positions: &mut P,
    reference: &[[crate::units::Length; 3]],
) -> bool
where
    V: VectorsMut<Speed> + ?Sized,
    P: VectorsMut<crate::units::Length> + ?Sized,
{
    let n = new_v
        .len()
        .min(velocities.count())
        .min(positions.count())
        .min(reference.len());
    let mut moved = false;
    let mut k = 0;
    #[cfg(target_arch = "x86_64")]
    if model.lanes && (0..1 << 52).contains(&dt) && (0..1 << 52).contains(&back) {
        if let (Some(vs), Some(ps)) = (velocities.as_slice_mut(), positions.as_slice_mut()) {
            let d = crate::lanes::Drift {
                dt,
                back,
                half_skin2: model.half_skin2,
                axis_half_skin: model.axis_half_skin,
            };
            let (new_v, vs, ps, reference) =
                (&new_v[..n], &mut vs[..n], &mut ps[..n], &reference[..n]);
            while k + crate::lanes::DRIFT_GROUP <= n {
                let (next, m) = crate::lanes::drift::<BACK>(&d, k, new_v, vs, ps, reference);
                moved |= m;
                k = next;
                if k + crate::lanes::DRIFT_GROUP <= n {
                    // A group the lanes left (a speed of 2^52 or more).
                    let group = k..k + crate::lanes::DRIFT_GROUP;
                    moved |=
                        move_each::<_, _, BACK>(model, dt, back, group, new_v, vs, ps, reference);
                    k += crate::lanes::DRIFT_GROUP;
                }
            }
        }
    }
    moved
        | move_each::<V, P, BACK>(
            model,
            dt,
            back,
            k..n,
            new_v,
            velocities,
            positions,
            reference,
        )
}

/// [`move_particles`] for the particles of `range`, one by one.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn move_each<V, P, const BACK: bool>(
    model: &Model,
    dt: i64,
    back: i64,
    range: core::ops::Range<usize>,
    new_v: &[[i64; 3]],
    velocities: &mut V,
    positions: &mut P,
    reference: &[[crate::units::Length; 3]],
) -> bool
where
    V: VectorsMut<Speed> + ?Sized,
    P: VectorsMut<crate::units::Length> + ?Sized,
{
    let mut moved = false;
    let quick = QuickSkinTest::new(model.axis_half_skin, model.half_skin2);
    for k in range {
        let (nv, r) = (&new_v[k], &reference[k]);
        let old = if BACK {
            velocities.at(k)
        } else {
            [Speed::ZERO; 3]
        };
        let mut x = positions.at(k);
        for a in 0..3 {
            let mut xa = x[a].to_bits();
            if BACK {
                xa -= mul_round(old[a].to_bits(), back, DRIFT_SHIFT + 1) as i64;
            }
            xa += mul_round(nv[a], dt, DRIFT_SHIFT) as i64;
            x[a] = crate::units::Length::from_bits(xa);
        }
        velocities.set(k, nv.map(Speed::from_bits));
        positions.set(k, x);
        moved |= quick.moved(&listed_separation(r, &x, [0, 0]));
    }
    moved
}

/// The test whether a particle moved more than half the skin from its reference position,
/// with a quick pass for the usual small move.
#[derive(Clone, Copy)]
struct QuickSkinTest {
    /// A power of two at most `axis_half_skin` (0 when that is 0): a move with every
    /// component in `[−bound, bound)` has `|d|² ≤ 3 bound² ≤ (skin / 2)²`.
    bound: u64,
    /// `(skin / 2)²`, raw.
    half_skin2: u128,
}

impl QuickSkinTest {
    /// The test for the model's `axis_half_skin` (with `3 t² ≤ (skin / 2)²`) and
    /// `half_skin2`.
    fn new(axis_half_skin: u64, half_skin2: u128) -> Self {
        QuickSkinTest {
            bound: crate::units::floor_power_of_two(axis_half_skin),
            half_skin2,
        }
    }

    /// Whether the move `d` leaves the half skin: `|d|² > (skin / 2)²`, the square taken
    /// only when a component is past the quick bound.
    #[inline(always)]
    fn moved(&self, d: &[i64; 3]) -> bool {
        // `d_k + bound` is below `2 bound` exactly for `d_k` in range; an or tests all three.
        let up = |x: i64| (x as u64).wrapping_add(self.bound);
        if (up(d[0]) | up(d[1]) | up(d[2])) < 2 * self.bound {
            return false;
        }
        norm2(d) > self.half_skin2
    }
}

/// Commits the wall's new velocity `vz` (from [`kick_wall`](super::kick_wall)) and moves it.
pub fn drift_wall(model: &Model, wall: &mut crate::state::TopWall, vz: Speed) {
    let vw = vz.to_bits();
    wall.vz = vz;
    wall.z = crate::units::Length::from_bits(
        wall.z.to_bits() + mul_round(vw, model.dt, DRIFT_SHIFT) as i64,
    );
}

#[cfg(test)]
mod tests {
    use super::super::one_class_model;
    use super::*;

    /// The quick skin test answers as the full one, `|d|² > (skin / 2)²`, for moves at and
    /// across the quick bound on each axis, the half skin's edge and the extremes.
    #[test]
    fn the_quick_skin_test_is_the_full_test() {
        let mut next = crate::test_rng::xorshift(0x7f4a_7c15_9e37_79b9);
        let (mut quick_passes, mut moved) = (0u32, 0u32);
        for round in 0..200_000u32 {
            let half = (next() >> (next() % 40 + 4)) as i64;
            let half_skin2 = (half as u128).pow(2);
            let axis = ((half_skin2 / 3).isqrt()) as u64;
            let test = QuickSkinTest::new(axis, half_skin2);
            let scale = [test.bound as i64 / 2, test.bound as i64, half, axis as i64]
                [(round % 4) as usize]
                .max(1);
            let mut c = || match next() % 8 {
                0 => scale,
                1 => -scale,
                2 => scale - 1,
                3 => -scale - 1,
                4 => [i64::MIN, i64::MAX][(next() % 2) as usize],
                _ => (next() as i64) % scale,
            };
            let d = [c(), c(), c()];
            let full = norm2(&d) > half_skin2;
            assert_eq!(test.moved(&d), full, "d {d:?} half skin {half}");
            let up = |x: i64| (x as u64).wrapping_add(test.bound);
            quick_passes += u32::from((up(d[0]) | up(d[1]) | up(d[2])) < 2 * test.bound);
            moved += u32::from(full);
        }
        assert!(
            quick_passes > 10_000 && moved > 10_000,
            "{quick_passes} quick, {moved} moved"
        );
    }

    /// Velocities and positions after a drift, and its half-skin verdict.
    type Drifted = (
        bool,
        std::vec::Vec<[Speed; 3]>,
        std::vec::Vec<[crate::units::Length; 3]>,
    );

    /// The drift's lanes move every group as the scalar loop does (positions, velocities and
    /// the half-skin verdict), with and without the half step back, for speeds of both signs
    /// over many decades, at rounding ties, past the per-axis bound and near the skin, and
    /// leave a group with a speed of 2^52 or more to the scalar loop.
    #[test]
    fn the_drift_lanes_move_as_the_scalar_loop() {
        use crate::units::{Length, Ratio};
        use std::vec::Vec;
        let model = one_class_model(Ratio::ZERO);
        if !model.lanes {
            return; // No IFMA here: the scalar loop is the only path.
        }
        let mut next = crate::test_rng::xorshift(0x2545_f491_4f6c_dd1d);
        let n = 203;
        let (mut agreed, mut near, mut declined) = (0, 0, 0);
        for round in 0..400 {
            let bits = (next() % 53) as u32;
            let bits = if round % 2 == 0 { bits.min(30) } else { bits };
            let speed = |r: u64| -> i64 {
                let m = (r >> 12) >> (64 - 12 - bits.max(1));
                let m = match (r % 13, round % 4) {
                    (0, 1) => (1 << 52) - 1,
                    (1, 1) if round % 3 == 0 => 1 << 52,
                    _ => m as i64,
                };
                if r & (1 << 11) == 0 {
                    m
                } else {
                    -m
                }
            };
            let new_v: Vec<[i64; 3]> = (0..n).map(|_| [0; 3].map(|_| speed(next()))).collect();
            let old: Vec<[Speed; 3]> = (0..n)
                .map(|_| [0; 3].map(|_| Speed::from_bits(speed(next()))))
                .collect();
            // dt and the step back at ties of the rounding too (a power of two times a speed).
            let dt = match round % 3 {
                0 => 1 << 32,
                1 => (next() >> 24) as i64,
                _ => (next() >> 36) as i64,
            };
            let back = (next() >> (26 + round % 16)) as i64;
            let reference: Vec<[Length; 3]> = (0..n)
                .map(|_| [0; 3].map(|_| Length::from_bits((next() >> 4) as i64 - (1 << 59))))
                .collect();
            // Positions near their reference (the half skin is 2^36.7 here), by round from
            // well inside it to past it.
            let spread = 1i64 << (next() % 38);
            let positions: Vec<[Length; 3]> = reference
                .iter()
                .map(|r| r.map(|x| Length::from_bits(x.to_bits() + (next() as i64 % spread))))
                .collect();
            for back_step in [false, true] {
                let drift = if back_step {
                    both_drifts::<true>
                } else {
                    both_drifts::<false>
                };
                let (laned, scalar) = drift(&model, dt, back, &new_v, &old, &positions, &reference);
                let ((m1, v1, x1), (m2, v2, x2)) = (laned, scalar);
                assert_eq!(
                    (m1, &v1, &x1),
                    (m2, &v2, &x2),
                    "round {round}, back {back_step}"
                );
                agreed += 1;
                near += usize::from(m1);
                declined +=
                    usize::from(new_v.iter().flatten().any(|v| v.unsigned_abs() >= 1 << 52));
            }
        }
        // Both verdicts, and groups left to the scalar loop, occurred.
        assert!(near > 50 && near < agreed - 50, "{near} of {agreed} moved");
        assert!(declined > 10, "{declined} with a speed of 2^52");
    }

    /// The same drift by [`move_particles`] (lanes where the model has them) and by the
    /// scalar loop alone, each on its own copy of the state.
    fn both_drifts<const BACK: bool>(
        model: &Model,
        dt: i64,
        back: i64,
        new_v: &[[i64; 3]],
        old: &[[Speed; 3]],
        positions: &[[crate::units::Length; 3]],
        reference: &[[crate::units::Length; 3]],
    ) -> (Drifted, Drifted) {
        let (mut v1, mut x1) = (old.to_vec(), positions.to_vec());
        let (mut v2, mut x2) = (old.to_vec(), positions.to_vec());
        let n = new_v.len();
        let m1 = move_particles::<_, _, BACK>(
            model,
            dt,
            back,
            new_v,
            &mut v1[..],
            &mut x1[..],
            reference,
        );
        let m2 = move_each::<_, _, BACK>(
            model,
            dt,
            back,
            0..n,
            new_v,
            &mut v2[..],
            &mut x2[..],
            reference,
        );
        ((m1, v1, x1), (m2, v2, x2))
    }
}
