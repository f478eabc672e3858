//! Where the force kernel adds its per-particle sums. [`crate::accumulate_forces`] adds
//! through [`ForceSums`] so that a caller can keep the sums in storage of its own: the host's
//! threads keep theirs in relaxed atomics, so that the thread that reads a chunk of another
//! thread's sums can also clear it, and no buffer has to be zeroed whole, from one core, every
//! step.

use crate::error::{Body, Error};

/// Per-particle force sums (raw [`crate::Force`] bits) and dashpot sums (raw Q32.32) that the
/// force kernel adds into.
pub trait ForceSums {
    /// Number of particles the force sums cover.
    fn count(&self) -> usize;
    /// Number of particles the dashpot sums cover (none are needed when the model is
    /// undamped).
    fn damp_count(&self) -> usize;
    /// Adds `f` to the force sum of particle `i`; on overflow, an error naming `i` (the step
    /// is then abandoned, and the sum may be left partly added).
    fn add_force(&mut self, i: usize, f: [i64; 3]) -> Result<(), Error>;
    /// Adds `b` to the dashpot sum of particle `i`; on overflow, an error naming `i`.
    fn add_damp(&mut self, i: usize, b: i64) -> Result<(), Error>;
}

/// `acc + x`, or the overflow of particle `i`'s sum.
#[inline(always)]
pub fn checked_sum(acc: i64, x: i64, i: usize) -> Result<i64, Error> {
    acc.checked_add(x).ok_or(Error::Overflow {
        quantity: "force sum",
        body: Body::Particle(i),
    })
}

/// [`ForceSums`] in plain slices.
#[derive(Debug)]
pub struct SliceSums<'a> {
    /// Force sums, one per particle.
    pub forces: &'a mut [[i64; 3]],
    /// Dashpot sums, one per particle, or empty when the model is undamped.
    pub damp: &'a mut [i64],
}

impl ForceSums for SliceSums<'_> {
    #[inline(always)]
    fn count(&self) -> usize {
        self.forces.len()
    }
    #[inline(always)]
    fn damp_count(&self) -> usize {
        self.damp.len()
    }
    #[inline(always)]
    fn add_force(&mut self, i: usize, f: [i64; 3]) -> Result<(), Error> {
        let acc = &mut self.forces[i];
        for k in 0..3 {
            acc[k] = checked_sum(acc[k], f[k], i)?;
        }
        Ok(())
    }
    #[inline(always)]
    fn add_damp(&mut self, i: usize, b: i64) -> Result<(), Error> {
        self.damp[i] = checked_sum(self.damp[i], b, i)?;
        Ok(())
    }
}
