//! The threads of a sweep's `--threads`, shared by the packings that run at once (in their
//! dynamic steps and their FIRE iterations alike). Packings
//! first run side by side on one thread each (independent packings scale perfectly); once no
//! packing is left to start, a runner that finishes leaves, and the packings still running
//! take the threads it freed at their next `run` call. So the last packing of a sweep, often
//! the longest (at paper scale α = 4 and 5 take about twice the steps of α = 1), no longer runs alone on one core
//! while the others idle. Any thread count gives the same bits, so when the threads change
//! does not matter to the results.

use std::sync::atomic::{AtomicUsize, Ordering};

/// Threads shared by a group of packing runners.
#[derive(Debug)]
pub struct ThreadShare {
    total: usize,
    running: AtomicUsize,
}

impl ThreadShare {
    /// `total` threads (at least 1) for `runners` runners (at least 1), all running.
    pub fn new(total: usize, runners: usize) -> Self {
        ThreadShare {
            total: total.max(1),
            running: AtomicUsize::new(runners.max(1)),
        }
    }

    /// The threads each running packing steps on now: an equal part of the total (at
    /// least 1).
    pub fn per_packing(&self) -> usize {
        (self.total / self.running.load(Ordering::Relaxed).max(1)).max(1)
    }

    /// A runner has no more packings to run: its threads go to the others.
    pub fn leave(&self) {
        // Never below one: the last runner keeps the whole total.
        let _ = self
            .running
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |r| {
                (r > 1).then(|| r - 1)
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runners_that_leave_free_their_threads_for_the_rest() {
        let s = ThreadShare::new(4, 3);
        assert_eq!(s.per_packing(), 1);
        s.leave();
        assert_eq!(s.per_packing(), 2);
        s.leave();
        assert_eq!(s.per_packing(), 4);
        s.leave();
        assert_eq!(s.per_packing(), 4, "the last runner keeps them all");
        let s = ThreadShare::new(3, 2);
        assert_eq!(s.per_packing(), 1, "never more threads than the total");
        s.leave();
        assert_eq!(s.per_packing(), 3);
        assert_eq!(ThreadShare::new(0, 0).per_packing(), 1);
    }
}
