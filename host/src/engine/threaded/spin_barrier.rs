//! A reusable barrier that spins, then yields, then sleeps.
//!
//! The stepping threads meet three times per step; a step of a few thousand spheres takes a
//! few hundred microseconds. Waking a thread parked on a condition variable is slow on a
//! virtual machine: its idle virtual CPU has halted and the hypervisor must reschedule it
//! (measured here: a 2-thread step barely faster than one thread when waiters slept after
//! ~100 µs of spinning). So waiters spin, then keep polling with `yield_now` (which keeps the
//! CPU awake when nothing else wants it and hands it over when something does, as under an
//! oversubscribed test run), and only after tens of milliseconds sleep on a condition
//! variable.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex, OnceLock, PoisonError};

/// Busy-spin iterations before a waiter starts yielding (about 100 µs): longer spins cost
/// oversubscribed runs (tests on 4 threads of 2 cores) a spin per barrier.
const SPINS: u32 = 1 << 11;
/// `yield_now` polls before a waiter sleeps (each about a microsecond when the CPU is free),
/// when there are no more threads than cores.
const YIELDS: u32 = 1 << 15;

/// A barrier for a fixed number of threads, reusable any number of times.
#[derive(Debug)]
pub struct SpinBarrier {
    threads: usize,
    /// Polls to make (spins, then yields) before sleeping: long when every thread can have
    /// a core, short when there are more threads than cores (polling would then take the
    /// core from the thread everyone waits for).
    yields: u32,
    arrived: AtomicUsize,
    generation: AtomicUsize,
    lock: Mutex<()>,
    wake: Condvar,
}

/// The CPUs this process may run on, asked once: asking reads the affinity mask and the
/// cgroup quota (15–70 µs here), a part of every threaded `run` call.
fn cores() -> usize {
    static CORES: OnceLock<usize> = OnceLock::new();
    *CORES.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

impl SpinBarrier {
    /// A barrier for `threads` threads (at least one).
    pub fn new(threads: usize) -> Self {
        SpinBarrier {
            threads: threads.max(1),
            yields: if threads <= cores() { YIELDS } else { 0 },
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
        for _ in 0..self.yields {
            if self.generation.load(Ordering::Acquire) != generation {
                return;
            }
            std::thread::yield_now();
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
