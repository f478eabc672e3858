//! Periodic images of listed pairs.
//!
//! A neighbour-list entry holds the partner's index and the image of the partner the pair
//! uses: the multiple of the box length to add along x and y so that `x_j − x_i + shift` is
//! the pair's separation. The image is found once, when the list is built (from positions in
//! `[0, L)`, by the minimum-image convention of [`crate::pair::separation`]); between builds
//! positions are not wrapped back into the box, so the separation stays continuous and the
//! shift stays right. That spares the force loop and the census a minimum-image test per
//! entry. Wrapping a position moves it by exactly ±L, so the separations, and the bits, are
//! those of the minimum-image convention on wrapped positions: the box is at least
//! `2 (d_max + skin)` long, so a pair in contact is always at its minimum image, and a
//! listed pair that a step could carry past half a box is far from contact either way.

use crate::units::Length;

/// Bits of an entry that hold the partner's index; the image code is above them, and the
/// top bit says whether the pair is [`reversed`].
const INDEX_BITS: u32 = 27;

/// Bits of the image code.
const CODE_BITS: u32 = 4;

/// Most particles a neighbour list can index (the entry's top five bits are the image and
/// the reversal).
pub const MAX_PARTICLES: usize = 1 << INDEX_BITS;

/// Image codes: `(sx + 1) + 3 (sy + 1)` for shifts `sx, sy ∈ {−1, 0, 1}` box lengths.
pub(crate) const IMAGES: usize = 9;

/// Every value the entry's top bits can hold: the shift table has a row for each (those
/// past [`IMAGES`] zero and never listed), so indexing it by [`code`] needs no bounds test
/// in the force loop.
pub(crate) const CODES: usize = 1 << CODE_BITS;

/// The partner's index of a list entry.
#[inline(always)]
pub fn partner(entry: u32) -> usize {
    (entry & ((1 << INDEX_BITS) - 1)) as usize
}

/// The image code of a list entry.
#[inline(always)]
pub(crate) fn code(entry: u32) -> usize {
    ((entry >> INDEX_BITS) as usize) & (CODES - 1)
}

/// Whether the pair of a list entry is reversed: its force is computed from the partner's
/// side, `x_i − x_j − shift` (exactly the negated separation), since the partner owns the
/// pair ([`crate::neighbor`]) though the entry sits in the other particle's list.
#[inline(always)]
pub fn reversed(entry: u32) -> bool {
    entry >> (INDEX_BITS + CODE_BITS) != 0
}

/// The entry of partner `j` (below [`MAX_PARTICLES`]) at image code `code`, [`reversed`]
/// or not.
#[inline(always)]
pub(crate) fn entry(j: usize, code: u32, reversed: bool) -> u32 {
    j as u32 | (code << INDEX_BITS) | (u32::from(reversed) << (INDEX_BITS + CODE_BITS))
}

/// The code of shifts `s` (each in −1..=1 box lengths).
#[inline(always)]
pub(crate) fn code_of(s: [i64; 2]) -> u32 {
    ((s[0] + 1) + 3 * (s[1] + 1)) as u32
}

/// The shifts (each in −1..=1 box lengths) of a code.
#[inline(always)]
pub(crate) fn shifts_of(code: u32) -> [i64; 2] {
    [(code % 3) as i64 - 1, (code / 3) as i64 - 1]
}

/// Every value of an entry's image code and reversal bit together ([`sided_code`]).
pub(crate) const SIDED_CODES: usize = 2 * CODES;

/// An entry's image code with its [`reversed`] bit above it: the row of the shift table
/// that gives the separation from the owner's side.
#[inline(always)]
pub(crate) fn sided_code(entry: u32) -> usize {
    (entry >> INDEX_BITS) as usize
}

/// The shift of each image code, raw Length: `[sx L_x, sy L_y]` (zero past [`IMAGES`]), and
/// from [`CODES`] on, for reversed entries, the same shifts negated: the partner's side of
/// the pair, so that `x_i − x_j − shift` is a reversed pair's separation as its owner sees
/// it.
pub(crate) fn shift_table(box_len: [i64; 2]) -> [[i64; 2]; SIDED_CODES] {
    let mut t = [[0; 2]; SIDED_CODES];
    for c in 0..IMAGES {
        let k = shifts_of(c as u32);
        t[c] = [k[0] * box_len[0], k[1] * box_len[1]];
        t[CODES + c] = t[c].map(|s| -s);
    }
    t
}

/// `x_j − x_i` plus the listed shift (raw Length bits).
#[inline(always)]
pub(crate) fn listed_separation(xi: &[Length; 3], xj: &[Length; 3], shift: [i64; 2]) -> [i64; 3] {
    [
        xj[0].to_bits() - xi[0].to_bits() + shift[0],
        xj[1].to_bits() - xi[1].to_bits() + shift[1],
        xj[2].to_bits() - xi[2].to_bits(),
    ]
}

/// The image code of the minimum-image separation of two positions in `[0, L)`: the
/// shift [`crate::pair::separation`] applies.
#[inline(always)]
pub(crate) fn minimum_image(xi: &[Length; 3], xj: &[Length; 3], box_len: [i64; 2]) -> u32 {
    let mut s = [0i64; 2];
    for axis in 0..2 {
        let d = xj[axis].to_bits() - xi[axis].to_bits();
        let l = box_len[axis];
        if 2 * d >= l {
            s[axis] = -1;
        } else if 2 * d < -l {
            s[axis] = 1;
        }
    }
    code_of(s)
}

/// The step by which wrapping moves a coordinate `x` (raw) into `[0, l)`: −1 (one box
/// length down), 0 or +1; 0 too when one box length would not bring it in (such a position
/// is left for the list build to refuse).
#[inline(always)]
pub(crate) fn wrap_step(x: i64, l: i64) -> i64 {
    if x >= l && x - l < l {
        -1
    } else if x < 0 && x + l >= 0 {
        1
    } else {
        0
    }
}

/// The code of an entry's shift after its particle moved by `wi` and its partner by `wj`
/// box lengths: the pair's separation is unchanged.
#[inline(always)]
pub(crate) fn rewrapped(code: u32, wi: [i64; 2], wj: [i64; 2]) -> u32 {
    let s = shifts_of(code);
    let moved = [s[0] - wj[0] + wi[0], s[1] - wj[1] + wi[1]];
    // A listed pair is less than a box length apart, so its shift stays within one box.
    debug_assert!(moved.iter().all(|k| k.abs() <= 1));
    code_of(moved)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pair::separation;

    fn at(x: i64, y: i64) -> [Length; 3] {
        [Length::from_bits(x), Length::from_bits(y), Length::ZERO]
    }

    #[test]
    fn codes_round_trip() {
        for sy in -1..=1 {
            for sx in -1..=1 {
                let c = code_of([sx, sy]);
                assert!(c < IMAGES as u32);
                assert_eq!(shifts_of(c), [sx, sy]);
                for turned in [false, true] {
                    let e = entry(MAX_PARTICLES - 1, c, turned);
                    assert_eq!(partner(e), MAX_PARTICLES - 1);
                    assert_eq!(code(e), c as usize);
                    assert_eq!(reversed(e), turned);
                }
            }
        }
    }

    #[test]
    fn the_listed_shift_is_the_minimum_image_and_survives_unwrapped_moves() {
        let l = [1000i64, 700];
        let table = shift_table(l);
        let points = [
            0i64, 1, 249, 250, 251, 349, 350, 351, 499, 500, 501, 699, 999,
        ];
        for &xi in &points {
            for &xj in &points {
                let (a, b) = (at(xi % l[0], xi % l[1]), at(xj % l[0], xj % l[1]));
                let c = minimum_image(&a, &b, l);
                assert_eq!(
                    listed_separation(&a, &b, table[c as usize]),
                    separation(&a, &b, l)
                );
                // Both move by up to 20 without being wrapped: the listed separation is the
                // moved pair's difference; wrapped back, the rewrapped code gives it too.
                for (ma, mb) in [(-20i64, 20i64), (20, -20), (-7, -13)] {
                    let (a2, b2) = (
                        at(a[0].to_bits() + ma, a[1].to_bits() + mb),
                        at(b[0].to_bits() + mb, b[1].to_bits() + ma),
                    );
                    let d = listed_separation(&a2, &b2, table[c as usize]);
                    let w = |p: &[Length; 3]| {
                        [
                            wrap_step(p[0].to_bits(), l[0]),
                            wrap_step(p[1].to_bits(), l[1]),
                        ]
                    };
                    let (wa, wb) = (w(&a2), w(&b2));
                    let moved = |p: &[Length; 3], s: [i64; 2]| {
                        at(p[0].to_bits() + s[0] * l[0], p[1].to_bits() + s[1] * l[1])
                    };
                    let (a3, b3) = (moved(&a2, wa), moved(&b2, wb));
                    let c3 = rewrapped(c, wa, wb);
                    assert!(c3 < IMAGES as u32);
                    assert_eq!(listed_separation(&a3, &b3, table[c3 as usize]), d);
                }
            }
        }
    }

    #[test]
    fn a_wrap_step_brings_a_coordinate_into_the_box_or_leaves_it() {
        assert_eq!(wrap_step(-1, 10), 1);
        assert_eq!(wrap_step(10, 10), -1);
        assert_eq!(wrap_step(19, 10), -1);
        assert_eq!(wrap_step(20, 10), 0);
        assert_eq!(wrap_step(-11, 10), 0);
        assert_eq!(wrap_step(0, 10), 0);
        assert_eq!(wrap_step(9, 10), 0);
    }
}
