//! One worker's force and dashpot sums, as the stepping threads share them: every sum an
//! `AtomicI64`, read and written with relaxed ordering (plain moves on x86-64; the barriers
//! between phases order them). The worker adds into its own sums in the force phase; in the
//! kick phase each worker takes (reads and clears) its chunk of every worker's sums. So the
//! sums are zero again at the next force phase without a pass over the whole buffer, and a
//! line of a buffer crosses cores only when the other worker wrote to it: with one buffer
//! zeroed whole by its owner each step, every line of the other worker's chunk crossed cores
//! twice per step.

use polypack_core::sums::checked_sum;
use polypack_core::{Error, ForceSums};
use std::ops::Range;
use std::sync::atomic::{AtomicI64, Ordering};

/// Force and dashpot sums of every particle, added by one thread and taken by chunks.
#[derive(Debug, Default)]
pub struct SharedSums {
    forces: Vec<[AtomicI64; 3]>,
    damp: Vec<AtomicI64>,
}

impl SharedSums {
    /// Zero sums for `n` particles, with dashpot sums when `damped`.
    pub fn reset(&mut self, n: usize, damped: bool) {
        self.forces.resize_with(n, Default::default);
        self.damp
            .resize_with(if damped { n } else { 0 }, Default::default);
        for f in &mut self.forces {
            *f = Default::default();
        }
        for d in &mut self.damp {
            *d = AtomicI64::new(0);
        }
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        24 * self.forces.len() + 8 * self.damp.len()
    }

    /// The sums to add into (by the thread that owns them, in the force phase).
    pub fn adder(&self) -> Adder<'_> {
        Adder(self)
    }

    /// Adds the force sums of `range` to `acc` (or copies them, when `first`) and clears
    /// them; on overflow, the error of the first particle that overflowed (the rest of the
    /// range is then left as it was).
    pub fn take_forces(
        &self,
        range: Range<usize>,
        acc: &mut [[i64; 3]],
        first: bool,
    ) -> Result<(), Error> {
        let start = range.start;
        for (k, (a, f)) in acc.iter_mut().zip(&self.forces[range]).enumerate() {
            let x = f.each_ref().map(|c| c.load(Ordering::Relaxed));
            for c in f {
                c.store(0, Ordering::Relaxed);
            }
            if first {
                *a = x;
            } else {
                for c in 0..3 {
                    a[c] = checked_sum(a[c], x[c], start + k)?;
                }
            }
        }
        Ok(())
    }

    /// As [`SharedSums::take_forces`], for the dashpot sums (none when undamped).
    pub fn take_damp(
        &self,
        range: Range<usize>,
        acc: &mut [i64],
        first: bool,
    ) -> Result<(), Error> {
        if self.damp.is_empty() {
            return Ok(());
        }
        let start = range.start;
        for (k, (a, d)) in acc.iter_mut().zip(&self.damp[range]).enumerate() {
            let x = d.load(Ordering::Relaxed);
            d.store(0, Ordering::Relaxed);
            *a = if first {
                x
            } else {
                checked_sum(*a, x, start + k)?
            };
        }
        Ok(())
    }
}

/// [`ForceSums`] into a [`SharedSums`].
#[derive(Debug)]
pub struct Adder<'a>(&'a SharedSums);

impl ForceSums for Adder<'_> {
    #[inline(always)]
    fn count(&self) -> usize {
        self.0.forces.len()
    }
    #[inline(always)]
    fn damp_count(&self) -> usize {
        self.0.damp.len()
    }
    #[inline(always)]
    fn add_force(&mut self, i: usize, f: [i64; 3]) -> Result<(), Error> {
        for (c, x) in self.0.forces[i].iter().zip(f) {
            c.store(
                checked_sum(c.load(Ordering::Relaxed), x, i)?,
                Ordering::Relaxed,
            );
        }
        Ok(())
    }
    #[inline(always)]
    fn add_damp(&mut self, i: usize, b: i64) -> Result<(), Error> {
        let c = &self.0.damp[i];
        c.store(
            checked_sum(c.load(Ordering::Relaxed), b, i)?,
            Ordering::Relaxed,
        );
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taking_a_chunk_sums_it_and_leaves_it_zero() {
        let (mut a, mut b) = (SharedSums::default(), SharedSums::default());
        a.reset(4, true);
        b.reset(4, true);
        a.adder().add_force(2, [1, -2, 3]).expect("fits");
        a.adder().add_force(2, [10, 20, 30]).expect("fits");
        b.adder().add_force(2, [100, 0, 0]).expect("fits");
        b.adder().add_damp(3, 7).expect("fits");
        let mut f = [[9; 3]; 2];
        let mut d = [9; 2];
        a.take_forces(2..4, &mut f, true).expect("fits");
        a.take_damp(2..4, &mut d, true).expect("fits");
        b.take_forces(2..4, &mut f, false).expect("fits");
        b.take_damp(2..4, &mut d, false).expect("fits");
        assert_eq!(f, [[111, 18, 33], [0, 0, 0]]);
        assert_eq!(d, [0, 7]);
        let mut again = [[9; 3]; 4];
        a.take_forces(0..4, &mut again, true).expect("fits");
        b.take_forces(0..4, &mut again, false).expect("fits");
        assert_eq!(again, [[0; 3]; 4]);
    }

    #[test]
    fn an_overflowing_sum_names_its_particle() {
        let mut a = SharedSums::default();
        a.reset(3, false);
        a.adder().add_force(1, [i64::MAX, 0, 0]).expect("fits");
        let err = a.adder().add_force(1, [1, 0, 0]).expect_err("overflows");
        assert_eq!(
            err,
            Error::Overflow {
                quantity: "force sum",
                body: polypack_core::Body::Particle(1)
            }
        );
        let mut acc = [[0, 0, 0], [1, 0, 0], [0; 3]];
        let err = a.take_forces(0..3, &mut acc, false).expect_err("overflows");
        assert_eq!(
            err,
            Error::Overflow {
                quantity: "force sum",
                body: polypack_core::Body::Particle(1)
            }
        );
    }
}
