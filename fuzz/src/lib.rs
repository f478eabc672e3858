//! Shared parts of the fuzz targets: owned buffers for the core's neighbour search and an
//! independent O(N²) contact census to compare it with.

use polypack_core::error::Buffer;
use polypack_core::{Error, Length, Model, NeighborBuffers, NeighborList};

/// Owned storage for one [`NeighborList`].
#[derive(Debug)]
pub struct ListBuffers {
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    cell_of: Vec<u32>,
    list_start: Vec<u32>,
    list: Vec<u32>,
    reference: Vec<[Length; 3]>,
    /// Particle ids by storage place (empty: the identity); see [`NeighborBuffers::ids`].
    pub ids: Vec<u32>,
}

impl ListBuffers {
    /// Most grid cells the harness provides, to keep each run small.
    pub const MAX_GRID_CELLS: usize = 1 << 16;

    /// Buffers for `n` particles whose z lies within `z_extent` (a full list fits: n² entries),
    /// with at most 2^16 grid cells: a finer grid must come back as `BufferTooSmall`.
    pub fn new(model: &Model, n: usize, z_extent: Length) -> Self {
        ListBuffers {
            cell_start: vec![0; model.grid_cells_needed(z_extent).min(Self::MAX_GRID_CELLS) + 1],
            cell_items: vec![0; n],
            cell_of: vec![0; n],
            list_start: vec![0; n + 1],
            list: vec![0; n * n],
            reference: vec![[Length::ZERO; 3]; n],
            ids: Vec::new(),
        }
    }

    /// A (not yet built) list over these buffers.
    pub fn list(&mut self) -> NeighborList<'_> {
        NeighborList::new(NeighborBuffers {
            cell_start: &mut self.cell_start,
            cell_items: &mut self.cell_items,
            cell_of: &mut self.cell_of,
            list_start: &mut self.list_start,
            list: &mut self.list,
            reference: &mut self.reference,
            ids: &self.ids,
        })
    }
}

/// A permutation of `0..n` drawn from `seed` (Fisher–Yates over a linear congruential
/// stream): ids for particles stored out of id order.
pub fn shuffled_ids(n: usize, seed: u64) -> Vec<u32> {
    let mut ids: Vec<u32> = (0..n as u32).collect();
    let mut x = seed;
    for i in (1..n).rev() {
        x = x
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ids.swap(i, (x >> 33) as usize % (i + 1));
    }
    ids
}

/// Contact numbers by brute force: every pair, minimum image by `rem_euclid` (not the core's
/// branchy wrap), strict overlap; walls at `z = 0` and `wall_z`.
pub fn brute_counts(
    pos: &[[Length; 3]],
    radius: &[i64],
    box_len: [i64; 2],
    wall_z: i64,
) -> (Vec<u16>, Vec<u8>) {
    let n = pos.len();
    let mut pairs = vec![0u16; n];
    let mut walls = vec![0u8; n];
    for i in 0..n {
        for j in i + 1..n {
            let mut r2 = 0i128;
            for k in 0..3 {
                let mut d = (pos[j][k].to_bits() - pos[i][k].to_bits()) as i128;
                if k < 2 {
                    let l = box_len[k] as i128;
                    d = d.rem_euclid(l);
                    if d >= l - d {
                        d -= l;
                    }
                }
                r2 += d * d;
            }
            let sum = (radius[i] + radius[j]) as i128;
            if r2 < sum * sum {
                pairs[i] += 1;
                pairs[j] += 1;
            }
        }
        let z = pos[i][2].to_bits();
        walls[i] = u8::from(z < radius[i]) + u8::from(z + radius[i] > wall_z);
    }
    (pairs, walls)
}

/// Whether `e` is the correct refusal of a grid finer than [`ListBuffers`] provides.
pub fn is_capped_grid(e: &Error) -> bool {
    matches!(
        e,
        Error::BufferTooSmall { buffer: Buffer::GridCells, needed, provided }
            if needed > provided && *provided == ListBuffers::MAX_GRID_CELLS + 1
    )
}
