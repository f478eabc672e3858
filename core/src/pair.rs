//! Geometry of a pair: minimum-image separation and squared distance. The neighbour search
//! finds each listed pair's image with the minimum-image convention here, and the force loop
//! and the contact census take that image from the list ([`crate::image`]), so all three
//! agree on what "in contact" means to the last bit.

use crate::units::Length;

/// `x_j - x_i` (raw Length bits) with the minimum-image convention in x and y. Positions must lie
/// in `[0, L)` along the periodic axes.
#[inline(always)]
pub fn separation(xi: &[Length; 3], xj: &[Length; 3], box_len: [i64; 2]) -> [i64; 3] {
    let mut d = [
        xj[0].to_bits() - xi[0].to_bits(),
        xj[1].to_bits() - xi[1].to_bits(),
        xj[2].to_bits() - xi[2].to_bits(),
    ];
    for axis in 0..2 {
        let l = box_len[axis];
        if 2 * d[axis] >= l {
            d[axis] -= l;
        } else if 2 * d[axis] < -l {
            d[axis] += l;
        }
    }
    d
}

/// Squared length of a raw 3-vector (a separation, a force or a velocity): exact in a u128.
#[inline(always)]
pub fn norm2(d: &[i64; 3]) -> u128 {
    let sq = |x: i64| (x as i128 * x as i128) as u128;
    sq(d[0]) + sq(d[1]) + sq(d[2])
}
