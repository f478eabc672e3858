//! How the stepping threads share a phase's work: the particles are cut into blocks, each
//! worker owns a contiguous segment of them and takes its own blocks from the front; a worker
//! done with its segment takes blocks from the back of the others'. Taking work, rather than a
//! fixed range per worker, keeps both cores busy to the end of a phase when a block costs more
//! than another or a core is briefly slow (on this virtual machine one core at a time often
//! runs at two thirds of the other's speed); owning a segment keeps each worker on the same
//! blocks from step to step, so their part of the state stays in its core's cache (handing
//! blocks out in turn made the 2-thread step no faster than one).

use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};

/// Blocks per worker: enough that the last block taken is a small part of a phase, few enough
/// that taking one (one atomic compare-exchange) costs nothing.
pub const BLOCKS_PER_WORKER: usize = 32;

/// Work per particle in units of list entries, besides its list entries (wall checks, loop).
const PARTICLE_COST: u64 = 2;

/// Splits particles into `parts` ranges of about equal force work. A pair is listed with one
/// of its particles (its owner, or in a large system the one stored later), so list lengths
/// vary from particle to particle and from place to place (small particles list their pairs
/// with large ones): equal index ranges would not be equal work.
pub fn force_ranges(offsets: &[u32], n: usize, parts: usize) -> Vec<Range<usize>> {
    let cost = |i: usize| u64::from(offsets[i]) + PARTICLE_COST * i as u64;
    let total = cost(n);
    let mut bounds = vec![0usize];
    for t in 1..parts {
        let target = total * t as u64 / parts as u64;
        let (mut lo, mut hi) = (*bounds.last().unwrap_or(&0), n);
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if cost(mid) < target {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        bounds.push(lo);
    }
    bounds.push(n);
    bounds.windows(2).map(|w| w[0]..w[1]).collect()
}

/// `n` particles cut into `parts` ranges of equal length (± 1).
pub fn equal_ranges(n: usize, parts: usize) -> Vec<Range<usize>> {
    (0..parts)
        .map(|t| n * t / parts..n * (t + 1) / parts)
        .collect()
}

/// The range of [`equal_ranges`]`(n, parts)` that holds particle `j < n`.
pub fn equal_range_of(j: usize, n: usize, parts: usize) -> usize {
    ((j + 1) * parts - 1) / n
}

/// Where kick block `k` sits in a block mask ([`Footprints::of`], a worker's touched blocks):
/// the word and the bit in it.
pub fn mask_bit(k: usize) -> (usize, u64) {
    (k / 64, 1 << (k % 64))
}

/// For each force block, the kick blocks whose particles it adds sums to: its own particles
/// and every list partner of them (a superset of the pairs in contact). A worker's sums are
/// zero outside the footprints of the force blocks it took, so the kick phase skips them
/// there: most of the other workers' sums over a worker's own blocks, since partners mostly
/// lie nearby in the spatial storage order.
#[derive(Debug, Default)]
pub struct Footprints {
    words: usize,
    masks: Vec<u64>,
}

impl Footprints {
    /// The footprints of `force_blocks` over `kick_blocks` equal ranges of `n` particles, with
    /// `partners(i)` the list partners of particle `i`.
    pub fn new<'a>(
        force_blocks: &[Range<usize>],
        kick_blocks: usize,
        n: usize,
        partners: impl Fn(usize) -> &'a [u32],
    ) -> Self {
        let words = kick_blocks.div_ceil(64);
        let mut masks = vec![0u64; words * force_blocks.len()];
        for (b, range) in force_blocks.iter().enumerate() {
            let mask = &mut masks[b * words..(b + 1) * words];
            let mut mark = |j: usize| {
                let (word, bit) = mask_bit(equal_range_of(j, n, kick_blocks));
                mask[word] |= bit;
            };
            for i in range.clone() {
                mark(i);
                for &e in partners(i) {
                    mark(polypack_core::image::partner(e));
                }
            }
        }
        Footprints { words, masks }
    }

    /// The footprint of force block `b`, a mask of kick blocks (see [`mask_bit`]).
    pub fn of(&self, b: usize) -> &[u64] {
        &self.masks[b * self.words..(b + 1) * self.words]
    }
}

/// The blocks of one worker's segment not yet taken: `front..back`, packed in one atomic so
/// the owner (from the front) and the others (from the back) never take the same block.
/// Each on its own pair of cache lines: side by side, every block one worker took would
/// invalidate the line holding the other workers' segments in their cores.
#[derive(Debug, Default)]
#[repr(align(128))]
struct Segment(AtomicU64);

impl Segment {
    fn reset(&self, blocks: Range<usize>) {
        self.0.store(
            ((blocks.start as u64) << 32) | blocks.end as u64,
            Ordering::Relaxed,
        );
    }

    /// Takes the first block (`from_front`) or the last one, if any is left.
    fn take(&self, from_front: bool) -> Option<usize> {
        let mut now = self.0.load(Ordering::Relaxed);
        loop {
            let (front, back) = (now >> 32, now & 0xffff_ffff);
            if front >= back {
                return None;
            }
            let (taken, next) = if from_front {
                (front, ((front + 1) << 32) | back)
            } else {
                (back - 1, (front << 32) | (back - 1))
            };
            match self
                .0
                .compare_exchange_weak(now, next, Ordering::Relaxed, Ordering::Relaxed)
            {
                Ok(_) => return Some(taken as usize),
                Err(seen) => now = seen,
            }
        }
    }
}

/// One phase's blocks, [`BLOCKS_PER_WORKER`] per worker, worker `t` owning
/// `t * BLOCKS_PER_WORKER..(t + 1) * BLOCKS_PER_WORKER`.
#[derive(Debug)]
pub struct Segments(Vec<Segment>);

impl Segments {
    /// The segments of `workers` workers, all taken (call [`Segments::refill`]).
    pub fn new(workers: usize) -> Self {
        Segments((0..workers.max(1)).map(|_| Segment::default()).collect())
    }

    /// Puts every block back (before the phase; the barrier that starts it publishes this).
    pub fn refill(&self) {
        for (t, s) in self.0.iter().enumerate() {
            s.reset(t * BLOCKS_PER_WORKER..(t + 1) * BLOCKS_PER_WORKER);
        }
    }

    /// The blocks worker `t` takes, in the order it takes them: its own segment's from the
    /// front, then the next workers' from the back, until every block is taken. If a worker
    /// stops early (on an error), every block before the one it stopped at in its own
    /// segment is done, so the smallest failing block over all workers is the first failing
    /// block in particle order.
    pub fn taken_by(&self, t: usize) -> impl Iterator<Item = usize> + '_ {
        let n = self.0.len();
        let mut segment = t % n;
        std::iter::from_fn(move || loop {
            if let Some(b) = self.0[segment].take(segment == t % n) {
                return Some(b);
            }
            segment = (segment + 1) % n;
            if segment == t % n {
                return None;
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::thread;

    /// Owners taking from the front and thieves from the back, all at once, hand out every
    /// block exactly once, and each owner takes its own blocks in order.
    #[test]
    fn segments_hand_out_every_block_exactly_once() {
        const WORKERS: usize = 4;
        let segments = Segments::new(WORKERS);
        for _round in 0..200 {
            segments.refill();
            let taken: Vec<Vec<usize>> = thread::scope(|scope| {
                let handles: Vec<_> = (0..WORKERS)
                    .map(|t| {
                        let segments = &segments;
                        scope.spawn(move || segments.taken_by(t).collect::<Vec<_>>())
                    })
                    .collect();
                handles
                    .into_iter()
                    .map(|h| h.join().expect("worker"))
                    .collect()
            });
            for (t, mine) in taken.iter().enumerate() {
                let own: Vec<usize> = mine
                    .iter()
                    .copied()
                    .take_while(|b| b / BLOCKS_PER_WORKER == t)
                    .collect();
                let first = t * BLOCKS_PER_WORKER;
                assert_eq!(own, (first..first + own.len()).collect::<Vec<_>>());
            }
            let mut all: Vec<usize> = taken.concat();
            all.sort_unstable();
            assert_eq!(all, (0..WORKERS * BLOCKS_PER_WORKER).collect::<Vec<_>>());
        }
    }

    /// Blocks of equal cost: each holds about the same number of list entries.
    #[test]
    fn force_blocks_cover_the_particles_in_order_with_equal_cost() {
        // Particle i owns 10 - i / 10 entries: low indices own more, as in a half list.
        let mut offsets = vec![0u32];
        for i in 0..100u32 {
            offsets.push(offsets[i as usize] + 10 - i / 10);
        }
        let blocks = force_ranges(&offsets, 100, 4);
        assert_eq!(blocks.first().map(|b| b.start), Some(0));
        assert_eq!(blocks.last().map(|b| b.end), Some(100));
        assert!(blocks.windows(2).all(|w| w[0].end == w[1].start));
        let total = cost_of(&offsets, 0..100);
        for b in &blocks {
            let c = cost_of(&offsets, b.clone());
            assert!(c.abs_diff(total / 4) <= 12, "{b:?} costs {c} of {total}");
        }
    }

    #[test]
    fn equal_ranges_cover_the_particles_in_order() {
        let r = equal_ranges(10, 4);
        assert_eq!(r, vec![0..2, 2..5, 5..7, 7..10]);
        assert!(equal_ranges(3, 8).iter().map(|r| r.len()).sum::<usize>() == 3);
    }

    /// `equal_range_of` names the range that holds each particle, for many sizes.
    #[test]
    fn equal_range_of_finds_the_range_of_every_particle() {
        for n in 1..300 {
            for parts in [1, 2, 3, 7, 64, 128, 500] {
                for (k, r) in equal_ranges(n, parts).iter().enumerate() {
                    for j in r.clone() {
                        assert_eq!(equal_range_of(j, n, parts), k, "n {n} parts {parts} j {j}");
                    }
                }
            }
        }
    }

    /// A footprint holds the block's own ranges and its partners' ranges, and nothing else.
    #[test]
    fn footprints_mark_own_and_partner_ranges_only() {
        // 700 particles in 70 kick ranges of 10: two words per footprint.
        let n = 700;
        let partners: Vec<Vec<u32>> = (0..n)
            .map(|i| if i == 5 { vec![695, 300] } else { vec![] })
            .collect();
        let f = Footprints::new(&[0..10, 10..700], 70, n, |i| &partners[i]);
        assert_eq!(f.of(0).len(), 2);
        // Block 0: its own range 0, and the ranges of 300 (30) and 695 (69).
        assert_eq!(f.of(0), &[1 | 1 << 30, 1 << (69 - 64)]);
        // Block 1: ranges 1..=69.
        assert_eq!(f.of(1), &[!1u64, (1 << 6) - 1]);
    }

    fn cost_of(offsets: &[u32], r: Range<usize>) -> u64 {
        let cost = |i: usize| u64::from(offsets[i]) + PARTICLE_COST * i as u64;
        cost(r.end) - cost(r.start)
    }
}
