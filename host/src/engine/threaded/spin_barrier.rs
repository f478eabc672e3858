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
    /// Waiters that may be asleep on `wake`: the last to arrive wakes them only when there
    /// are any (a wake-up is a system call, ~0.25 µs here, at every barrier otherwise).
    sleepers: AtomicUsize,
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
            sleepers: AtomicUsize::new(0),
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
            // Sequentially consistent with a sleeper's count and check: either the sleeper
            // sees this increment and does not sleep, or this sees the sleeper and wakes it
            // (under the lock, which the sleeper holds from its count until it waits).
            self.generation.fetch_add(1, Ordering::SeqCst);
            if self.sleepers.load(Ordering::SeqCst) != 0 {
                drop(self.lock.lock().unwrap_or_else(PoisonError::into_inner));
                self.wake.notify_all();
            }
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
        self.sleepers.fetch_add(1, Ordering::SeqCst);
        while self.generation.load(Ordering::SeqCst) == generation {
            guard = self
                .wake
                .wait(guard)
                .unwrap_or_else(PoisonError::into_inner);
        }
        self.sleepers.fetch_sub(1, Ordering::SeqCst);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicU64;

    /// A waiter that has gone to sleep (its partner arrives long after the spins and the
    /// polls) is woken by the last arrival, round after round. The waiter is a detached
    /// thread, so that a lost wake-up fails the test instead of hanging it.
    #[test]
    fn a_sleeping_waiter_is_woken_by_the_last_arrival() {
        use std::sync::Arc;
        let shared = Arc::new((SpinBarrier::new(2), AtomicU64::new(0), AtomicU64::new(0)));
        let theirs = Arc::clone(&shared);
        std::thread::spawn(move || {
            let (barrier, entered, passed) = &*theirs;
            for round in 1..=3 {
                entered.store(round, Ordering::SeqCst);
                barrier.wait();
                passed.store(round, Ordering::SeqCst);
            }
        });
        let (barrier, entered, passed) = &*shared;
        let until = |what: &str, done: &dyn Fn() -> bool| {
            let start = std::time::Instant::now();
            while !done() {
                assert!(start.elapsed().as_secs() < 20, "{what}");
                std::thread::sleep(std::time::Duration::from_millis(2));
            }
        };
        for round in 1..=3 {
            // The spins and polls before a waiter sleeps take well under a second.
            until("the waiter never slept", &|| {
                entered.load(Ordering::SeqCst) == round
                    && barrier.sleepers.load(Ordering::SeqCst) != 0
            });
            assert_eq!(passed.load(Ordering::SeqCst), round - 1);
            barrier.wait();
            until("the sleeping waiter was not woken", &|| {
                passed.load(Ordering::SeqCst) == round
            });
        }
    }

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
