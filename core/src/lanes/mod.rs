//! The force kernel's contact test, overlap series and force for eight list entries at once,
//! and a dynamic step's kick, the drift and FIRE's sums and mixing kick of eight particles at
//! once, on AVX-512 IFMA lanes where the CPU has them, with the same bits as the scalar paths.
//!
//! The force kernel ([`crate::step`]) takes a particle block's list entries in
//! three passes: their separations (scalar: a load of each partner), then here, eight at a
//! time, the squared distance, the contact and overlap tests, the series of
//! [`crate::contact_law`] and the force vector, with the dashpot in a damped step (all
//! exact integer arithmetic on 52-bit limbs), then the forces' sums, in list order (scalar:
//! sums into other particles). An entry a lane cannot take (an overlap past the series or
//! past half the contact distance, a separation of 2⁵² or more, a dashpot's value past the
//! lanes' ranges) is marked for the one-entry path, so a lane never decides an error or a
//! rare case.
//!
//! [`classify_scalar`] is the same function entry by entry; the tests hold the two equal,
//! and the golden files hold the kernel's bits on machines with and without the lanes.

use crate::contact_law::{force_vector, normal_speed, series, PairLaw, LIMB, SERIES_RANGE};
use crate::model::MAX_CLASSES;
use crate::pair::norm2;

#[cfg(target_arch = "x86_64")]
mod ifma;

/// List entries of a block (a multiple of the lane count, and the bits of a `u64`).
pub(crate) const BLOCK: usize = 64;

/// Slots of [`Block::owner`] the blocked kernel writes per particle at once: lists up to
/// this long need no loop. The build has no SLP vectoriser, so each slot is a store of its
/// own: eight (most lists are shorter) ran up to 1.05× faster than sixteen, six slower.
pub(crate) const OWNER_FILL: usize = 8;

/// Entries per lane group.
pub(crate) const LANES: usize = 8;

/// `pre` of a class pair the lanes do not take (no series, `S²` past 104 bits, or a dashpot
/// shift past [`MAX_DASHPOT_SHIFT`]).
const NO_LANE: u64 = 64;

/// The largest dashpot shift the lanes take (a dashpot so weak, `c/S²` below about 2⁻⁶⁰ in
/// reduced units, that no scene has it, takes the one-entry path).
const MAX_DASHPOT_SHIFT: u32 = 115;

/// A damped contact's `|v·d|` (raw, 48 fractional bits) on the lanes is below this; the
/// dashpot's `|(c/S²)(v·d)|` and the force per separation `G` (Q.64) below [`G_RANGE`].
pub(crate) const DOT_RANGE: u32 = 51;

/// See [`DOT_RANGE`].
pub(crate) const G_RANGE: u32 = 62;

/// The class pairs' constants as the lanes read them, indexed by `ci · MAX_CLASSES + cj`.
#[derive(Debug, Clone)]
pub(crate) struct LaneLaws {
    /// `S²` above its low 52 bits.
    s2_hi: [u64; MAX_CLASSES * MAX_CLASSES],
    /// The low 52 bits of `S²`.
    s2_lo: [u64; MAX_CLASSES * MAX_CLASSES],
    /// Each class's radius (raw Length): with several classes the lanes take a pair's `S` as
    /// the sum of two (a permute each, where a gather of `S²`'s two limbs would take two).
    radius: [u64; MAX_CLASSES],
    /// Bits 0..8: the series' shift of `S² − r²` ([`NO_LANE`]: the pair takes the one-entry
    /// path); bits 8..16: the dashpot's shift; bits 16..: `c/S²` above its low 52 bits
    /// ([`PairLaw::dashpot_constants`]). One gather for the three.
    packed: [u64; MAX_CLASSES * MAX_CLASSES],
    /// The series' `2^(51 + L) / S²`.
    inv: [u64; MAX_CLASSES * MAX_CLASSES],
    /// The low 52 bits of the dashpot's `c/S²`.
    coef_lo: [u64; MAX_CLASSES * MAX_CLASSES],
    /// The laws themselves: the entry-by-entry function's dashpot.
    law: [PairLaw; MAX_CLASSES * MAX_CLASSES],
}

/// Bits of each field below [`LaneLaws::packed`]'s last.
const PACKED_FIELD: u32 = 8;

impl Default for LaneLaws {
    fn default() -> Self {
        LaneLaws {
            s2_hi: [0; MAX_CLASSES * MAX_CLASSES],
            s2_lo: [0; MAX_CLASSES * MAX_CLASSES],
            radius: [0; MAX_CLASSES],
            packed: [NO_LANE | 1 << PACKED_FIELD; MAX_CLASSES * MAX_CLASSES],
            inv: [0; MAX_CLASSES * MAX_CLASSES],
            coef_lo: [0; MAX_CLASSES * MAX_CLASSES],
            law: [PairLaw::default(); MAX_CLASSES * MAX_CLASSES],
        }
    }
}

impl LaneLaws {
    /// Sets pair `index`'s constants from its law.
    pub(crate) fn set(&mut self, index: usize, law: &PairLaw) {
        let (s2, series) = law.lane_constants();
        let (coef, shift) = law.dashpot_constants();
        self.s2_hi[index] = (s2 >> LIMB) as u64;
        self.s2_lo[index] = (s2 & LOW) as u64;
        // S² below 2^104, so that r² and S² are two limbs and `pre` at most 51.
        let (pre, inv) = match series {
            Some((pre, inv)) if s2 >> 104 == 0 && shift <= MAX_DASHPOT_SHIFT => (pre as u64, inv),
            _ => (NO_LANE, 0),
        };
        // A shift is below 2^7 (at most the 128 bits of S² less two).
        self.packed[index] =
            pre | (shift as u64) << PACKED_FIELD | (coef as u64 >> LIMB) << (2 * PACKED_FIELD);
        self.inv[index] = inv;
        self.coef_lo[index] = coef as u64 & LOW as u64;
        self.law[index] = *law;
    }

    /// Sets class `class`'s radius (raw Length, positive): every pair's `S` must be the sum of
    /// its two classes' radii.
    pub(crate) fn set_radius(&mut self, class: usize, radius: i64) {
        self.radius[class] = radius as u64;
    }

    /// The series' shift of pair `index`.
    fn pre(&self, index: usize) -> u64 {
        self.packed[index] & ((1 << PACKED_FIELD) - 1)
    }
}

/// The low 52 bits.
const LOW: u128 = (1 << LIMB) - 1;

/// A block's entries between the kernel's passes.
#[derive(Debug)]
pub(crate) struct Block {
    /// Separations `x_j − x_i` (raw Length), by axis.
    pub(crate) d: [[i64; BLOCK]; 3],
    /// The velocity difference `v_j − v_i` (raw Speed), by axis: damped kernels only.
    pub(crate) v: [[i64; BLOCK]; 3],
    /// The partner's index.
    pub(crate) j: [u32; BLOCK],
    /// The particle whose list holds the entry (and slots past the block's last entry:
    /// [`OWNER_FILL`] are written per particle).
    pub(crate) owner: [u32; BLOCK + OWNER_FILL],
    /// Class pair index `ci · MAX_CLASSES + cj`.
    pub(crate) pair: [u32; BLOCK],
    /// `q` (Q.64) of the entries marked in `contact`.
    pub(crate) q: [u64; BLOCK],
    /// The forces on `j` of the entries marked in `push` (raw Force), by axis: `q (x_j −
    /// x_i)` without a dashpot, `G (x_j − x_i)` with it.
    pub(crate) f: [[i64; BLOCK]; 3],
    /// Bit `k`: entry `k` is a contact in the series.
    pub(crate) contact: u64,
    /// Bit `k`: entry `k` is a contact in the series that carries a force (every one without
    /// a dashpot; with it, those whose dashpot does not pull harder than the spring pushes,
    /// `G > 0`, which add the pair's dashpot term to the implicit divisor).
    pub(crate) push: u64,
    /// Bit `k`: entry `k` takes the one-entry path.
    pub(crate) scalar: u64,
}

impl Default for Block {
    fn default() -> Self {
        Block {
            d: [[0; BLOCK]; 3],
            v: [[0; BLOCK]; 3],
            j: [0; BLOCK],
            owner: [0; BLOCK + OWNER_FILL],
            pair: [0; BLOCK],
            q: [0; BLOCK],
            f: [[0; BLOCK]; 3],
            contact: 0,
            push: 0,
            scalar: 0,
        }
    }
}

/// Whether this CPU runs the IFMA lanes: AVX-512F and IFMA, with the operating system
/// saving the vector registers.
pub(crate) fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        ifma::available()
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Particles of a drift group on the lanes: 24 coordinates, three vectors.
pub(crate) const DRIFT_GROUP: usize = 8;

/// A drift's constants, raw: the time step and the half step back's (both below 2^52), half
/// the skin squared and [`crate::Model`]'s per-axis bound of it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Drift {
    /// `dt` (Q32.32).
    pub(crate) dt: i64,
    /// The half step back's `dt` (Q32.32; unused without the step back).
    pub(crate) back: i64,
    /// `(skin / 2)²`.
    pub(crate) half_skin2: u128,
    /// The largest per-axis displacement that cannot leave the half skin.
    pub(crate) axis_half_skin: u64,
}

/// Moves whole groups of [`DRIFT_GROUP`] particles from `first` on the lanes, each as the
/// drift's scalar loop does (back by `old · back / 2^(s+1)` when `BACK`, then on by
/// `new · dt / 2^s`, both rounded to nearest; the new velocity committed), while every speed
/// of a group is below 2^52; returns the first particle not moved and whether one moved went
/// more than half the skin from its reference. Only called where [`available`] holds.
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn drift<const BACK: bool>(
    d: &Drift,
    first: usize,
    new_v: &[[i64; 3]],
    velocities: &mut [[crate::units::Speed; 3]],
    positions: &mut [[crate::units::Length; 3]],
    reference: &[[crate::units::Length; 3]],
) -> (usize, bool) {
    ifma::drift::<BACK>(d, first, new_v, velocities, positions, reference)
}

/// A dynamic step's kick without drag ([`crate::step`]'s `kick_particle`) of eight particles
/// at once: their force sums `f` (raw Force), velocities `v`, classes `class`, the classes'
/// `dt/m` factors `kick`, the weight's kick `gravity` on z and the speed limit `limit`; when
/// `DAMPED`, with each particle's damping reciprocal `rec` (`2^94 / (2^32 + b)` of its dashpot
/// sum `b`, `2^62` for `b = 0`). The new velocities, or `None` where a value is past the
/// lanes' ranges (a force, or a damped velocity change, of 2^52 or more; a speed of 2^62 or
/// more; a weight's kick of 2^61) or the step fails there (a speed past the limit). Only
/// called where [`available`] holds.
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn kicked_velocities<const DAMPED: bool>(
    f: &[[i64; 3]; DRIFT_GROUP],
    v: &[[crate::units::Speed; 3]; DRIFT_GROUP],
    class: &[i64; DRIFT_GROUP],
    kick: &[i64; MAX_CLASSES],
    rec: &[i64; DRIFT_GROUP],
    gravity: i64,
    limit: u64,
) -> Option<[[i64; 3]; DRIFT_GROUP]> {
    ifma::kicked_velocities::<DAMPED>(f, v, class, kick, rec, gravity, limit)
}

/// FIRE's mixing kick ([`crate::fire`]'s `mixed_velocity`) of eight particles at once, their
/// forces `f` and velocities `v` read where they lie, each particle's class `class` and the
/// classes' `dt/m` `kick`, with `1 − α` as `keep` and `α |v|/|F|` as `steer`; `None` where any
/// coordinate's update would be `None` there, or a value is past the lanes' ranges (a force
/// or speed of 2^52 or more, a negative kick, a `keep` of 2^33 or more, a steering factor's
/// high word of 2^10 or more). Only called where [`available`] holds.
#[cfg(target_arch = "x86_64")]
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn mixed_velocities(
    f: &[[i64; 3]; DRIFT_GROUP],
    v: &[[crate::units::Speed; 3]; DRIFT_GROUP],
    class: &[i64; DRIFT_GROUP],
    kick: &[i64; MAX_CLASSES],
    keep: i64,
    steer: (i64, u64),
    limit: u64,
) -> Option<[[i64; 3]; DRIFT_GROUP]> {
    ifma::mixed_velocities(f, v, class, kick, keep, steer, limit)
}

/// A particle's `|F|²` and `|v|²` are below `2^FIRE_SUMS_BODY_BITS` wherever
/// [`fire_sums`] takes its group (every coordinate below 2^52: three squares below 2^104).
pub(crate) const FIRE_SUMS_BODY_BITS: u32 = 106;

/// FIRE's sums of step 1 ([`crate::fire`]'s two scalar passes) over the whole groups of
/// [`DRIFT_GROUP`] particles of `forces` and `velocities`, the first of them particle
/// `first` of `classes`: `Σ F·v`, `Σ |F|²` and `Σ |v|²` modulo 2^128 (the scalar passes'
/// wrapping sums) and how many particles' `|F|²` exceeds their class's `limit2`; `None`
/// where a coordinate is 2^52 or more in magnitude. Only called where [`available`] holds.
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn fire_sums<C: crate::classes::ClassMap>(
    limit2: &[u128; MAX_CLASSES],
    classes: &C,
    first: usize,
    forces: &[[i64; 3]],
    velocities: &[[crate::units::Speed; 3]],
) -> Option<(i128, u128, u128, u64)> {
    ifma::fire_sums(limit2, classes, first, forces, velocities)
}

/// Classifies the first `n` entries of `block` (see [`Block`]) on the lanes when `lanes`
/// (only ever set where [`available`]), else entry by entry; `single`: every entry's pair
/// is index 0; `DAMPED`: the forces with the dashpot (from `block.v`), else the elastic ones.
#[inline]
pub(crate) fn classify<const DAMPED: bool>(
    laws: &LaneLaws,
    block: &mut Block,
    n: usize,
    single: bool,
    lanes: bool,
) {
    #[cfg(target_arch = "x86_64")]
    if lanes {
        ifma::classify::<DAMPED>(laws, block, n, single);
        return;
    }
    let _ = lanes;
    classify_scalar::<DAMPED>(laws, block, n, single);
}

/// A damped contact's force on the lanes' terms: `Some(None)` when the dashpot pulls at
/// least as hard as the spring pushes (`G ≤ 0`: no force), `Some(Some(f))` the force vector
/// on `j` of [`crate::step`]'s kernel (`G = q − dashpot`), `None` when a value leaves the
/// lanes' ranges (a velocity difference of 2⁵² or more, `|v·d|` of 2^[`DOT_RANGE`] or more,
/// the scaled `|v·d|` or `G` of 2^[`G_RANGE`] or more): the one-entry path's.
pub(crate) fn damped_force(
    law: &PairLaw,
    q: u64,
    d: &[i64; 3],
    dv: &[i64; 3],
) -> Option<Option<[i64; 3]>> {
    if dv.iter().any(|x| x.unsigned_abs() >= 1 << LIMB) {
        return None;
    }
    // |dv|, |d| < 2^52: the sum fits an i128, and the shifted dot then an i64.
    let dot = normal_speed(dv, d)?;
    if dot.unsigned_abs() >= 1 << DOT_RANGE || law.scaled_dot(dot).unsigned_abs() >= 1 << G_RANGE {
        return None;
    }
    let g = q as i128 - law.dashpot(dot, q)?;
    if g <= 0 {
        return Some(None);
    }
    if g >= 1 << G_RANGE {
        return None;
    }
    Some(force_vector(g, d))
}

/// [`classify`] entry by entry: the lanes' function, written out.
pub(crate) fn classify_scalar<const DAMPED: bool>(
    laws: &LaneLaws,
    block: &mut Block,
    n: usize,
    single: bool,
) {
    block.contact = 0;
    block.push = 0;
    block.scalar = 0;
    for k in 0..n.min(BLOCK) {
        let p = if single { 0 } else { block.pair[k] as usize };
        let d = [block.d[0][k], block.d[1][k], block.d[2][k]];
        let bit = 1u64 << k;
        if d.iter().any(|x| x.unsigned_abs() >= 1 << LIMB) {
            block.scalar |= bit;
            continue;
        }
        let s2 = ((laws.s2_hi[p] as u128) << LIMB) | laws.s2_lo[p] as u128;
        // A pair of `S` past the limbs: every entry takes the one-entry path.
        if s2 >> (2 * LIMB) != 0 {
            block.scalar |= bit;
            continue;
        }
        let r2 = norm2(&d);
        if r2 >= s2 {
            continue;
        }
        let eps = s2 - r2;
        // Past the series (and so past half the contact distance, 4 r² < S², which the
        // one-entry path refuses), or no series.
        let pre = laws.pre(p);
        if pre == NO_LANE || eps > s2 >> SERIES_RANGE {
            block.scalar |= bit;
            continue;
        }
        let q = series((eps >> pre) as u64, laws.inv[p]) << (64 - LIMB);
        let f = if DAMPED {
            let dv = [block.v[0][k], block.v[1][k], block.v[2][k]];
            match damped_force(&laws.law[p], q, &d, &dv) {
                Some(f) => f,
                None => {
                    block.scalar |= bit;
                    continue;
                }
            }
        } else {
            // q < 2^58 in the series, so the force vector is in range.
            force_vector(q as i128, &d)
        };
        if let Some(f) = f {
            for axis in 0..3 {
                block.f[axis][k] = f[axis];
            }
            block.push |= bit;
        }
        block.q[k] = q;
        block.contact |= bit;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact_law::PairLaw;
    use crate::units::LENGTH_FRAC;
    use std::vec::Vec;

    /// A xorshift stream: the tests' inputs, reproducible.
    struct Stream(u64);

    impl Stream {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        fn below(&mut self, n: u64) -> u64 {
            self.next() % n
        }
    }

    const D: i64 = 1 << LENGTH_FRAC;

    /// The test's classes' radii (raw): host-like sizes, the series' smallest pair's, the
    /// largest a model takes (4096 d_min).
    const RADII: [i64; 7] = [
        D / 2,
        D,
        9 * D / 2,
        3 * D / 2 + 7,
        8 * D + 12345,
        1 << 25,
        1 << 52,
    ];

    /// The test's class pairs.
    const PAIRS: [(usize, usize); 8] = [
        (0, 0),
        (0, 1),
        (0, 2),
        (3, 3),
        (4, 4),
        (1, 1),
        (5, 5),
        (6, 6),
    ];

    /// Their contact distances (raw): host-like sizes, powers of two, the series' smallest
    /// and past the lanes' largest `S` (those two take the one-entry path).
    const CONTACTS: [i64; 8] = {
        let mut s = [0; 8];
        let mut p = 0;
        while p < 8 {
            s[p] = RADII[PAIRS[p].0] + RADII[PAIRS[p].1];
            p += 1;
        }
        s
    };

    /// Pair `p`'s index in the tables.
    fn index(p: usize) -> usize {
        PAIRS[p].0 * MAX_CLASSES + PAIRS[p].1
    }

    /// The test pair of a table index.
    fn pair_of(table_index: u32) -> usize {
        (0..PAIRS.len())
            .find(|&p| index(p) == table_index as usize)
            .expect("a test pair")
    }

    /// Their dashpot coefficients (raw Q32.32): host-like ones (shifts 46, 49, 52), weak
    /// ones (shifts 79, 53), a power of two at a power of two `S²` (`c/S²` without a low
    /// limb, shifts 46 and 65), a strong one at a small pair (shift 10).
    const COEFS: [i64; 8] = [
        1 << 32,
        1_288_490_189,
        1 << 30,
        7,
        12_000_000_017,
        1 << 15,
        1 << 40,
        5,
    ];

    fn laws() -> (LaneLaws, [PairLaw; CONTACTS.len()]) {
        let mut lanes = LaneLaws::default();
        let laws: [PairLaw; CONTACTS.len()] =
            core::array::from_fn(|p| PairLaw::new(CONTACTS[p], COEFS[p]).expect("law"));
        for (p, law) in laws.iter().enumerate() {
            lanes.set(index(p), law);
        }
        for (c, &r) in RADII.iter().enumerate() {
            lanes.set_radius(c, r);
        }
        (lanes, laws)
    }

    /// A velocity difference component: zero, or of either sign with a magnitude spread
    /// over 2^20..2^53 (so that `v·d`, its scaled value and `G` meet the lanes' ranges'
    /// edges), at times a power of two.
    fn velocity(rng: &mut Stream) -> i64 {
        let k = 20 + rng.below(34) as u32;
        let x = match rng.below(8) {
            0 => return 0,
            1 => 1i64 << k,
            _ => (1i64 << k) + rng.below(1 << k) as i64,
        };
        if rng.below(2) == 0 {
            x
        } else {
            -x
        }
    }

    /// A separation of pair `s` in one of the cases the lanes tell apart: apart, in the
    /// series, past it, past half the contact distance, out of the limbs, or at the
    /// boundaries between them along an axis (where `r²` is a square, so it can hit them).
    fn separation(rng: &mut Stream, s: i64) -> [i64; 3] {
        let sign = |rng: &mut Stream, x: i64| if rng.below(2) == 0 { x } else { -x };
        let frac = |rng: &mut Stream, lo: f64, hi: f64| {
            #[allow(clippy::float_arithmetic)]
            let f = lo + (hi - lo) * (rng.below(1 << 20) as f64 / (1 << 20) as f64);
            f
        };
        #[allow(clippy::float_arithmetic)]
        let along = |r: f64| -> [i64; 3] {
            let dir = [0.48f64, -0.6, 0.64];
            dir.map(|c| (c * r) as i64)
        };
        #[allow(clippy::float_arithmetic)]
        let sf = s as f64;
        let axis = |x: i64| [x, 0, 0];
        #[allow(clippy::float_arithmetic)]
        match rng.below(9) {
            0 => along(sf * frac(rng, 1.0, 1.3)),
            1 => along(sf * (1.0 - frac(rng, 1e-9, 1e-2))),
            2 => along(sf * frac(rng, 0.5, 0.99)),
            3 => along(sf * frac(rng, 0.0, 0.5)),
            4 => {
                let x = (1 << 52) + rng.below(1 << 40) as i64;
                [sign(rng, x), 7, -3]
            }
            // r² = S² and its neighbours.
            5 => {
                let x = s + rng.below(3) as i64 - 1;
                axis(sign(rng, x))
            }
            // 4 r² = S² and its neighbours.
            6 => {
                let x = s / 2 + rng.below(3) as i64 - 1;
                axis(sign(rng, x))
            }
            // S² − r² = S² >> 6 and its neighbours: r = S sqrt(63/64).
            7 => {
                let x = (sf * (63f64 / 64.0).sqrt()) as i64 + rng.below(5) as i64 - 2;
                axis(sign(rng, x))
            }
            _ => {
                let mut c = || {
                    let x = rng.below(s as u64 + 1) as i64;
                    sign(rng, x)
                };
                [c(), c(), c()]
            }
        }
    }

    /// A separation with `r² = t` exactly, if a short search finds one.
    fn three_squares(t: u128) -> Option<[i64; 3]> {
        let top = t.isqrt();
        for x in (top.saturating_sub(20_000)..=top).rev() {
            let rest = t - x * x;
            let y0 = rest.isqrt();
            for y in (y0.saturating_sub(400)..=y0).rev() {
                let z2 = rest - y * y;
                let z = z2.isqrt();
                if z * z == z2 {
                    return Some([x as i64, -(y as i64), z as i64]);
                }
            }
        }
        None
    }

    /// Separations at the series' edge of pair `s`: `S² − r²` at `S² >> 6` and one either
    /// side.
    fn series_edges(s: i64) -> Vec<(i32, [i64; 3])> {
        let s2 = (s as u128) * (s as u128);
        let edge = s2 - (s2 >> SERIES_RANGE);
        (-1..=1)
            .filter_map(|o: i32| Some((o, three_squares((edge as i128 + o as i128) as u128)?)))
            .collect()
    }

    /// Blocks of every length over the cases and pairs above.
    fn blocks(mut each: impl FnMut(&mut Block, usize, bool)) {
        let mut rng = Stream(0x9e37_79b9_7f4a_7c15);
        let mut block = Block::default();
        let edges: Vec<Vec<(i32, [i64; 3])>> = CONTACTS.iter().map(|&s| series_edges(s)).collect();
        // Each side of the edge and the edge itself, for some pair (an `r²` that is not a
        // sum of three squares, such as 4^37 · 63 at S = d_min, no separation reaches).
        for o in -1..=1 {
            assert!(edges.iter().flatten().any(|e| e.0 == o), "{edges:?}");
        }
        for trial in 0..3000 {
            let n = 1 + trial % BLOCK;
            let single = trial % 4 == 0;
            for k in 0..n {
                let p = if single {
                    0
                } else {
                    rng.below(CONTACTS.len() as u64) as usize
                };
                let d = match rng.below(10) {
                    0 if !edges[p].is_empty() => {
                        edges[p][rng.below(edges[p].len() as u64) as usize].1
                    }
                    _ => separation(&mut rng, CONTACTS[p]),
                };
                for axis in 0..3 {
                    block.d[axis][k] = d[axis];
                    block.v[axis][k] = velocity(&mut rng);
                }
                block.pair[k] = index(p) as u32;
            }
            each(&mut block, n, single);
        }
    }

    /// The one-entry kernel's damped force of a contact in the series ([`crate::step`]:
    /// `G = q − dashpot`, no force at `G ≤ 0`), or `None` past the lanes' ranges.
    fn kernel_damped_force(
        law: &PairLaw,
        q: u64,
        d: &[i64; 3],
        dv: &[i64; 3],
    ) -> Option<Option<[i64; 3]>> {
        let dot = (0..3).map(|k| dv[k] as i128 * d[k] as i128).sum::<i128>() >> LENGTH_FRAC;
        if dv.iter().any(|x| x.unsigned_abs() >= 1 << 52) || dot.unsigned_abs() >= 1 << 51 {
            return None;
        }
        let dot = dot as i64;
        let scaled = law.dashpot_constants();
        let t = (dot as i128 * scaled.0 as i128 + (1i128 << (scaled.1 - 1))) >> scaled.1;
        if t.unsigned_abs() >= 1 << 62 {
            return None;
        }
        let g = q as i128 - law.dashpot(dot, q).expect("in range");
        match g {
            ..=0 => Some(None),
            1..0x4000_0000_0000_0000 => Some(crate::contact_law::force_vector(g, d)),
            _ => None,
        }
    }

    /// Entry by entry, the classification is the one-entry kernel's: a contact in the
    /// series has that kernel's `q` and force vector (with the dashpot: its force, or none
    /// where the dashpot pulls harder); an entry it would refuse, or take past the series or
    /// past the lanes' ranges, is marked for it; no other entry is marked.
    #[test]
    fn entry_by_entry_the_blocks_are_the_one_entry_kernel() {
        let (lanes, laws) = laws();
        let (mut contacts, mut scalars, mut idle) = ([0; 2], [0; 2], 0);
        blocks(|block, n, single| {
            for damped in [false, true] {
                if damped {
                    classify_scalar::<true>(&lanes, block, n, single);
                } else {
                    classify_scalar::<false>(&lanes, block, n, single);
                }
                let c = damped as usize;
                for k in 0..n {
                    let p = if single { 0 } else { pair_of(block.pair[k]) };
                    let d = [block.d[0][k], block.d[1][k], block.d[2][k]];
                    let dv = [block.v[0][k], block.v[1][k], block.v[2][k]];
                    let bit = |m: u64| m >> k & 1 == 1;
                    let (contact, push, scalar) =
                        (bit(block.contact), bit(block.push), bit(block.scalar));
                    assert!(!(contact && scalar), "entry {k} marked twice");
                    assert!(!push || contact, "entry {k} pushes out of contact");
                    let (s2, series) = laws[p].lane_constants();
                    if d.iter().any(|x| x.unsigned_abs() >= 1 << 52) || s2 >> 104 != 0 {
                        assert!(scalar, "{d:?}: out of the limbs");
                        continue;
                    }
                    let r2 = norm2(&d);
                    if r2 >= s2 {
                        assert!(!contact && !scalar, "{d:?}: apart");
                        continue;
                    }
                    let in_series = series.is_some() && s2 - r2 <= s2 >> 6;
                    let q = laws[p].q(r2);
                    let force = if damped {
                        kernel_damped_force(&laws[p], q, &d, &dv)
                    } else {
                        crate::contact_law::force_vector(q as i128, &d).map(Some)
                    };
                    if r2 << 2 < s2 || !in_series || force.is_none() {
                        assert!(scalar, "{d:?} {dv:?}: for the one-entry path");
                        scalars[c] += 1;
                        continue;
                    }
                    assert!(contact, "{d:?}: a contact in the series");
                    contacts[c] += 1;
                    assert_eq!(block.q[k], q, "{d:?}");
                    match force.flatten() {
                        Some(f) => {
                            assert!(push, "{d:?} {dv:?}: pushes");
                            assert_eq!([block.f[0][k], block.f[1][k], block.f[2][k]], f);
                        }
                        None => {
                            assert!(!push, "{d:?} {dv:?}: the dashpot pulls harder");
                            idle += 1;
                        }
                    }
                }
            }
        });
        // The cases are all met, many times.
        assert!(
            contacts.iter().chain(&scalars).all(|&c| c > 5_000) && idle > 1_000,
            "{contacts:?} {scalars:?} {idle}"
        );
    }

    /// On a CPU with IFMA the damped lanes' force is the scalar [`damped_force`] where the
    /// products' roundings tie or their low limbs vanish (a separation of exactly `d_min`
    /// along an axis, `v·d` of the form `(2m + 1) 2^k`, overlaps of zero or a power of two,
    /// laws whose `c/S²` has no low limb or a shift either side of 52) and on random ones.
    #[test]
    fn the_damped_lanes_round_as_the_scalar_force() {
        if !available() {
            return;
        }
        let (lanes, laws) = laws();
        let mut rng = Stream(0x2545_f491_4f6c_dd1d);
        let (mut pushes, mut idle, mut out, mut ties) = (0, 0, 0, [0; 2]);
        for trial in 0..40_000 {
            let p = trial % (CONTACTS.len() - 1);
            let (mut q52, mut d, mut dv) = ([0u64; 8], [[0i64; 8]; 3], [[0i64; 8]; 3]);
            for l in 0..8 {
                let sign = |rng: &mut Stream| if rng.below(2) == 0 { 1 } else { -1 };
                q52[l] = match rng.below(4) {
                    0 => 0,
                    1 => 1 << rng.below(46),
                    _ => rng.below(1 << 46),
                };
                if trial % 2 == 0 {
                    // d = ±d_min along x: v·d / 2^40 is dv_x exactly.
                    d[0][l] = sign(&mut rng) * D;
                    // At times v·d c/2^s a tie: (v·d) c = (2m + 1) 2^(s − 1).
                    let (c, shift) = laws[p].dashpot_constants();
                    let tie = (shift - 1).checked_sub(c.trailing_zeros());
                    let k = match tie {
                        Some(k) if k < 52 && rng.below(2) == 0 => k,
                        _ => rng.below(52) as u32,
                    };
                    let m = rng.below(1 << (51 - k).min(8)) as i64;
                    dv[0][l] = sign(&mut rng) * ((2 * m + 1) << k).min((1 << 52) - 1);
                } else {
                    let s = separation(&mut rng, CONTACTS[p]);
                    for axis in 0..3 {
                        d[axis][l] = s[axis] % (1 << 52);
                        dv[axis][l] = velocity(&mut rng);
                    }
                }
            }
            // v·d / 2^40, clamped to the lanes' range, for the dashpot's parts alone.
            let dot: [i64; 8] = core::array::from_fn(|l| {
                let dot = (0..3)
                    .map(|k| dv[k][l] as i128 * d[k][l] as i128)
                    .sum::<i128>()
                    >> 40;
                dot.clamp(1 - (1 << 51), (1 << 51) - 1) as i64
            });
            let got = ifma::damped_lane_forces(&q52, &d, &dv, &dot, &lanes, index(p));
            let (push, fits, f) = (got.push, got.fits, got.f);
            for l in 0..8 {
                let dl = [d[0][l], d[1][l], d[2][l]];
                let dvl = [dv[0][l], dv[1][l], dv[2][l]];
                let (c, shift) = laws[p].dashpot_constants();
                let t = laws[p].scaled_dot(dot[l]);
                if t.unsigned_abs() < 1 << 62 {
                    assert_eq!(got.scaled[l] as i128, t, "pair {p} dot {}", dot[l]);
                    let dash = laws[p].dashpot(dot[l], q52[l] << 12).expect("in range");
                    assert_eq!(got.dashpot[l] as i128, dash, "pair {p} dot {}", dot[l]);
                }
                let rest = (dot[l].unsigned_abs() as u128 * c as u128) % (1 << shift);
                if dot[l] < 0 && rest == 1 << (shift - 1) {
                    ties[usize::from(shift > 52)] += 1;
                }
                let want = damped_force(&laws[p], q52[l] << 12, &dl, &dvl);
                let got = (fits >> l & 1 == 1)
                    .then(|| (push >> l & 1 == 1).then(|| [f[0][l], f[1][l], f[2][l]]));
                assert_eq!(got, want, "pair {p} q52 {} d {dl:?} dv {dvl:?}", q52[l]);
                match want {
                    Some(Some(_)) => pushes += 1,
                    Some(None) => idle += 1,
                    None => out += 1,
                }
            }
        }
        assert!(
            pushes > 50_000 && idle > 20_000 && out > 10_000,
            "{pushes} {idle} {out}"
        );
        assert!(
            ties[0] > 1000 && ties[1] > 1000,
            "{ties:?} ties of a negative v·d"
        );
    }

    /// On a CPU with IFMA a lane's force component is the scalar force vector's, at the
    /// rounding's ties (`q |d| mod 2^52 = 2^51`, which random separations almost never meet)
    /// and around them, for both signs.
    #[test]
    fn the_lanes_round_a_force_as_the_scalar_kernel_does() {
        if !available() {
            return;
        }
        let mut rng = Stream(0x51_7cc1_b727_220a);
        let mut ties = 0;
        for trial in 0..20_000 {
            let mut q = [0u64; 8];
            let mut d = [0i64; 8];
            for l in 0..8 {
                // q = 2^k, |d| = 2^(51 − k) (2m + 1) + δ: a tie at δ = 0.
                let k = 30 + rng.below(16) as u32;
                q[l] = if trial % 2 == 0 {
                    1 << k
                } else {
                    rng.below(1 << 46)
                };
                let m = rng.below(1 << (k.min(45) - 30 + 1)) as i64;
                let delta = rng.below(3) as i64 - 1;
                let a = ((2 * m + 1) << (51 - k)) + delta;
                d[l] = if rng.below(2) == 0 { a } else { -a };
                ties += (q[l] as u128 * a.unsigned_abs() as u128 % (1 << 52) == 1 << 51) as u32;
            }
            let got = ifma::force_components(&q, &d);
            for l in 0..8 {
                let want = crate::contact_law::force_vector((q[l] << 12) as i128, &[d[l], 0, 0])
                    .expect("in range")[0];
                assert_eq!(got[l], want, "q {} d {}", q[l], d[l]);
            }
        }
        assert!(ties > 10_000, "{ties} ties");
    }

    /// On a CPU with IFMA the lanes give every bit the entry-by-entry function gives
    /// (elsewhere there is nothing to compare: the lanes never run there).
    #[test]
    fn the_lanes_give_the_bits_of_the_entry_by_entry_function() {
        if !available() {
            return;
        }
        let (lanes, _) = laws();
        blocks(|block, n, single| {
            for damped in [false, true] {
                let run = |block: &mut Block, on: bool| {
                    block.q = [0; BLOCK];
                    block.f = [[0; BLOCK]; 3];
                    if damped {
                        classify::<true>(&lanes, block, n, single, on);
                    } else {
                        classify::<false>(&lanes, block, n, single, on);
                    }
                    let q: Vec<u64> = (0..n)
                        .filter(|&k| block.contact >> k & 1 == 1)
                        .map(|k| block.q[k])
                        .collect();
                    let f: Vec<[i64; 3]> = (0..n)
                        .filter(|&k| block.push >> k & 1 == 1)
                        .map(|k| [block.f[0][k], block.f[1][k], block.f[2][k]])
                        .collect();
                    (block.contact, block.push, block.scalar, q, f)
                };
                let want = run(block, false);
                let got = run(block, true);
                assert_eq!(got, want, "n {n} single {single} damped {damped}");
            }
        });
    }
}
