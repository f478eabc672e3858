//! How a particle's size class is looked up. A monodisperse scene carries no per-particle
//! array at all: [`Uniform`] is a zero-sized map that always answers class 0.

/// Maps a particle index to its size class.
pub trait ClassMap {
    /// The class of particle `i`.
    fn class_of(&self, i: usize) -> usize;
    /// Number of particles the map covers, or `None` if it covers any number.
    fn covers(&self) -> Option<usize>;
}

/// Every particle is in class 0 (monodisperse); stores nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Uniform;

impl ClassMap for Uniform {
    #[inline(always)]
    fn class_of(&self, _i: usize) -> usize {
        0
    }
    fn covers(&self) -> Option<usize> {
        None
    }
}

/// One class byte per particle.
#[derive(Debug, Clone, Copy)]
pub struct PerParticle<'a>(pub &'a [u8]);

impl ClassMap for PerParticle<'_> {
    #[inline(always)]
    fn class_of(&self, i: usize) -> usize {
        self.0[i] as usize
    }
    fn covers(&self) -> Option<usize> {
        Some(self.0.len())
    }
}
