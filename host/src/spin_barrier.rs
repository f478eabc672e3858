//! A reusable barrier that spins briefly, then sleeps.
//!
//! The stepping threads meet three times per step; a step of a few thousand spheres takes a
//! few hundred microseconds, and waking a thread parked on a condition variable costs tens of
//! microseconds on a virtual machine, so waiters first spin. A waiter that has spun for a
//! while (the machine has fewer free cores than threads, or the others have much more work)
//! sleeps on a condition variable instead of burning the core another thread needs.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex, PoisonError};

/// Spin iterations before a waiter goes to sleep (tens of microseconds).
const SPINS: u32 = 1 << 11;

/// A barrier for a fixed number of threads, reusable any number of times.
#[derive(Debug)]
pub struct SpinBarrier {
    threads: usize,
    arrived: AtomicUsize,
    generation: AtomicUsize,
    lock: Mutex<()>,
    wake: Condvar,
}

impl SpinBarrier {
    /// A barrier for `threads` threads (at least one).
    pub fn new(threads: usize) -> Self {
        SpinBarrier {
            threads: threads.max(1),
            arrived: AtomicUsize::new(0),
            generation: AtomicUsize::new(0),
            lock: Mutex::new(()),
            wake: Condvar::new(),
        }
    }

    /// Blocks until all threads have called `wait` for this round. Everything a thread wrote
    /// before its `wait` is visible to every thread after theirs.
    pub fn wait(&self) {
        let generation = self.generation.load(Ordering::Acquire);
        if self.arrived.fetch_add(1, Ordering::AcqRel) + 1 == self.threads {
            self.arrived.store(0, Ordering::Relaxed);
            // Under the lock, so a waiter cannot check the generation, miss this increment
            // and then sleep through the notification.
            let guard = self.lock.lock().unwrap_or_else(PoisonError::into_inner);
            self.generation.fetch_add(1, Ordering::Release);
            drop(guard);
            self.wake.notify_all();
            return;
        }
        for _ in 0..SPINS {
            if self.generation.load(Ordering::Acquire) != generation {
                return;
            }
            std::hint::spin_loop();
        }
        let mut guard = self.lock.lock().unwrap_or_else(PoisonError::into_inner);
        while self.generation.load(Ordering::Acquire) == generation {
            guard = self
                .wake
                .wait(guard)
                .unwrap_or_else(PoisonError::into_inner);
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
