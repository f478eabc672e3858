//! A reusable barrier that spins (then yields) instead of sleeping.
//!
//! The stepping threads meet three times per step; a step of a few thousand spheres takes a
//! few hundred microseconds, and waking a thread parked on a condition variable costs tens of
//! microseconds on a virtual machine. Spinning costs nothing while every thread has a core;
//! yielding after a while keeps an oversubscribed machine (more threads than cores) moving.

use std::sync::atomic::{AtomicUsize, Ordering};

/// Spins before each yield while waiting.
const SPINS_BEFORE_YIELD: u32 = 1 << 12;

/// A barrier for a fixed number of threads, reusable any number of times.
#[derive(Debug)]
pub struct SpinBarrier {
    threads: usize,
    arrived: AtomicUsize,
    generation: AtomicUsize,
}

impl SpinBarrier {
    /// A barrier for `threads` threads (at least one).
    pub fn new(threads: usize) -> Self {
        SpinBarrier {
            threads: threads.max(1),
            arrived: AtomicUsize::new(0),
            generation: AtomicUsize::new(0),
        }
    }

    /// Blocks until all threads have called `wait` for this round. Everything a thread wrote
    /// before its `wait` is visible to every thread after theirs.
    pub fn wait(&self) {
        let generation = self.generation.load(Ordering::Acquire);
        if self.arrived.fetch_add(1, Ordering::AcqRel) + 1 == self.threads {
            self.arrived.store(0, Ordering::Relaxed);
            self.generation.fetch_add(1, Ordering::Release);
            return;
        }
        let mut spins = 0u32;
        while self.generation.load(Ordering::Acquire) == generation {
            if spins < SPINS_BEFORE_YIELD {
                spins += 1;
                std::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicU64;

    #[test]
    fn no_thread_passes_a_round_before_all_have_arrived() {
        let threads = 4;
        let rounds = 2000u64;
        let barrier = SpinBarrier::new(threads);
        let counter = AtomicU64::new(0);
        std::thread::scope(|s| {
            for _ in 0..threads {
                s.spawn(|| {
                    for round in 0..rounds {
                        counter.fetch_add(1, Ordering::SeqCst);
                        barrier.wait();
                        // Everyone has incremented for this round, nobody for the next yet.
                        assert_eq!(counter.load(Ordering::SeqCst), (round + 1) * threads as u64);
                        barrier.wait();
                    }
                });
            }
        });
    }
}
