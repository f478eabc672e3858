//! The order particles are stored in while they step: sorted along a Z-order (Morton) curve
//! of grid cells, so that a particle's partners lie near it in memory, as LAMMPS's `atom_modify sort`
//! does. In placement order a partner sits at a random place of the arrays, and in a large
//! packing nearly every partner load misses the cache.
//!
//! The order never changes the bits: the core owns a pair by particle id, not storage index
//! (see [`polypack_core::NeighborBuffers::ids`]), and all sums are integer sums.

use polypack_core::{Length, Model};

/// Steps between re-sorts: particles of a packing move little, and a sort costs about one
/// neighbour-list build (LAMMPS sorts every 1000 steps by default too).
pub const SORT_EVERY: u64 = 1000;

/// The spatial order of particles at `positions`: entry `k` is the index of the particle that
/// goes to place `k`. Particles are binned in cells as wide as the smallest diameter and the
/// cells taken along a Z-order (Morton) curve, which keeps the partners of a particle close in
/// memory at any system size (rows of cells would put the next layer a whole layer of
/// particles away). Particles of one cell keep their relative order.
pub fn spatial_order(model: &Model, positions: &[[Length; 3]]) -> Vec<u32> {
    let h = (0..model.classes())
        .map(|c| 2 * model.radius(c).to_bits())
        .min()
        .unwrap_or(1)
        .max(1);
    let box_len = model.box_len().map(|l| l.to_bits());
    let z_lo = positions.iter().map(|x| x[2].to_bits()).min().unwrap_or(0);
    let cell = |x: &[Length; 3]| {
        let coord = |axis: usize| {
            let n = (box_len[axis] / h).max(1) as i128;
            (x[axis].to_bits() as i128 * n / box_len[axis] as i128).clamp(0, n - 1) as u64
        };
        let iz = ((x[2].to_bits() - z_lo) / h) as u64;
        spread(coord(0)) | spread(coord(1)) << 1 | spread(iz) << 2
    };
    let mut keyed: Vec<(u64, u32)> = positions
        .iter()
        .enumerate()
        .map(|(i, x)| (cell(x), i as u32))
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// The low 21 bits of `x` spread to every third bit (the Morton code of one coordinate);
/// higher bits are dropped, which only coarsens the order of a system over 2^21 cells wide.
fn spread(x: u64) -> u64 {
    let mut x = x & 0x1f_ffff;
    x = (x | x << 32) & 0x1f_0000_0000_ffff;
    x = (x | x << 16) & 0x1f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

/// Which way [`permute`] moves items.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Place `k` gets the item at `perm[k]`: from own order into storage order.
    Gather,
    /// The item at place `k` goes to `perm[k]`: back from storage order.
    Scatter,
}

/// Reorders `data` by `perm` (a permutation of `0..data.len()`) through `scratch` (as long as
/// `data`), which holds each item as `into(item)` in between: callers lend a buffer of another
/// type that is idle at the time. The random accesses are independent of each other, so the
/// memory system overlaps them (following the permutation's cycles in place would not).
pub fn permute<T: Copy, S: Copy>(
    data: &mut [T],
    perm: &[u32],
    direction: Direction,
    scratch: &mut [S],
    into: impl Fn(T) -> S,
    back: impl Fn(S) -> T,
) {
    match direction {
        Direction::Gather => {
            for (s, &p) in scratch.iter_mut().zip(perm) {
                *s = into(data[p as usize]);
            }
        }
        Direction::Scatter => {
            for (d, &p) in data.iter().zip(perm) {
                scratch[p as usize] = into(*d);
            }
        }
    }
    for (d, s) in data.iter_mut().zip(scratch.iter()) {
        *d = back(*s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A permutation of `0..n` from a fixed linear congruential stream.
    fn shuffled(n: usize) -> Vec<u32> {
        let mut p: Vec<u32> = (0..n as u32).collect();
        let mut x = 12345u64;
        for i in (1..n).rev() {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            p.swap(i, (x >> 33) as usize % (i + 1));
        }
        p
    }

    #[test]
    fn spread_puts_bit_k_at_bit_3k() {
        for k in 0..21 {
            assert_eq!(spread(1 << k), 1 << (3 * k));
        }
        assert_eq!(spread(0x1f_ffff), 0x1249_2492_4924_9249);
    }

    #[test]
    fn gather_and_scatter_move_items_through_the_permutation_and_back() {
        for n in [0, 1, 2, 7, 1000] {
            let perm = shuffled(n);
            let data: Vec<u64> = (0..n as u64).map(|i| i * i + 3).collect();
            let mut scratch = vec![0i64; n];
            let (into, back) = (|x: u64| x as i64, |x: i64| x as u64);
            let mut g = data.clone();
            permute(&mut g, &perm, Direction::Gather, &mut scratch, into, back);
            let by_copy: Vec<u64> = perm.iter().map(|&p| data[p as usize]).collect();
            assert_eq!(g, by_copy);
            let mut s = data.clone();
            permute(&mut s, &perm, Direction::Scatter, &mut scratch, into, back);
            for (k, &p) in perm.iter().enumerate() {
                assert_eq!(s[p as usize], data[k]);
            }
            permute(&mut g, &perm, Direction::Scatter, &mut scratch, into, back);
            assert_eq!(g, data);
        }
    }
}
