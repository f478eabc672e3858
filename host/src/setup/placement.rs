//! Random, non-overlapping initial gas: random sequential insertion, largest particles first,
//! in integer arithmetic only (positions are drawn directly as Q32.32 raw values), so the
//! start is the same bits on every platform.

use polypack_core::pair::{norm2, separation};
use polypack_core::Length;
use rand_core::Rng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Packing fraction of the initial gas, low enough for insertion to succeed quickly.
pub const GAS_FRACTION: f64 = 0.30;
/// Attempts per particle before giving up.
const MAX_TRIES: usize = 100_000;

/// The seeded generator used for placement (version pinned in Cargo.lock; its first outputs
/// are pinned by a test).
pub fn generator(seed: u64) -> Xoshiro256PlusPlus {
    rand_core::SeedableRng::seed_from_u64(seed)
}

/// Uniform raw value in `[lo, hi)` by multiply-shift (no modulo bias worth speaking of: 2^-64).
fn uniform(rng: &mut Xoshiro256PlusPlus, lo: i64, hi: i64) -> i64 {
    let span = (hi - lo) as u128;
    lo + ((rng.next_u64() as u128 * span) >> 64) as i64
}

/// Places particles of the given radii (raw Q32.32, in the order given) in
/// `[0, L_x) × [0, L_y) × [R, H − R]` without overlaps. Returns positions in input order.
pub fn place(
    radii: &[i64],
    box_len: [i64; 2],
    height: i64,
    seed: u64,
) -> Result<Vec<[Length; 3]>, String> {
    let mut rng = generator(seed);
    let n = radii.len();
    let r_max = radii.iter().copied().max().unwrap_or(1);
    let cell = 2 * r_max;
    let dims = [
        (box_len[0] / cell).max(1),
        (box_len[1] / cell).max(1),
        (height / cell).max(1),
    ];
    let ncell = (dims[0] * dims[1] * dims[2]) as usize;
    let mut heads = vec![u32::MAX; ncell];
    let mut next = vec![u32::MAX; n];
    let mut pos = vec![[Length::ZERO; 3]; n];
    // Largest first: they are the hardest to fit.
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| radii[b].cmp(&radii[a]).then(a.cmp(&b)));
    let coord = |x: i64, axis: usize| -> i64 {
        let l = if axis < 2 { box_len[axis] } else { height };
        ((x as i128 * dims[axis] as i128) / l as i128).clamp(0, dims[axis] as i128 - 1) as i64
    };
    for &i in &order {
        let r = radii[i];
        if 2 * r >= height {
            return Err(format!(
                "a particle of diameter {} d_min does not fit in the initial height",
                Length::from_bits(2 * r)
            ));
        }
        let mut placed = false;
        for _ in 0..MAX_TRIES {
            let x = [
                Length::from_bits(uniform(&mut rng, 0, box_len[0])),
                Length::from_bits(uniform(&mut rng, 0, box_len[1])),
                Length::from_bits(uniform(&mut rng, r, height - r)),
            ];
            let c = [
                coord(x[0].to_bits(), 0),
                coord(x[1].to_bits(), 1),
                coord(x[2].to_bits(), 2),
            ];
            let mut free = true;
            'scan: for dz in -1..=1i64 {
                let z = c[2] + dz;
                if z < 0 || z >= dims[2] {
                    continue;
                }
                for dy in -1..=1i64 {
                    let y = (c[1] + dy).rem_euclid(dims[1]);
                    for dx in -1..=1i64 {
                        let xx = (c[0] + dx).rem_euclid(dims[0]);
                        let mut k = heads[((z * dims[1] + y) * dims[0] + xx) as usize];
                        while k != u32::MAX {
                            let j = k as usize;
                            let s = (r + radii[j]) as i128;
                            if norm2(&separation(&x, &pos[j], box_len)) < (s * s) as u128 {
                                free = false;
                                break 'scan;
                            }
                            k = next[j];
                        }
                    }
                }
            }
            if free {
                pos[i] = x;
                let cell = ((c[2] * dims[1] + c[1]) * dims[0] + c[0]) as usize;
                next[i] = heads[cell];
                heads[cell] = i as u32;
                placed = true;
                break;
            }
        }
        if !placed {
            return Err(format!(
                "could not place particle {i} without overlap after {MAX_TRIES} tries"
            ));
        }
    }
    Ok(pos)
}
