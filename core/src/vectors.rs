//! Access to per-particle 3-vectors (positions, velocities). The kernels read through
//! [`Vectors`] and write through [`VectorsMut`] so that a caller can keep the state in storage
//! of its own: the host's threads share it through relaxed atomics, which read and write as
//! plain moves, so that each thread reads and writes its own part of the state in place.

/// Per-particle 3-vectors that the kernels read.
pub trait Vectors<T> {
    /// Number of particles.
    fn count(&self) -> usize;
    /// The vector of particle `i`; panics when `i` is out of range, as slice indexing does.
    fn at(&self, i: usize) -> [T; 3];

    /// The vectors as one slice, where they are one (the kick's lanes take whole slices).
    fn as_slice(&self) -> Option<&[[T; 3]]> {
        None
    }
}

/// Per-particle 3-vectors that the kernels also write.
pub trait VectorsMut<T>: Vectors<T> {
    /// Sets the vector of particle `i`; panics when `i` is out of range, as slice indexing
    /// does.
    fn set(&mut self, i: usize, v: [T; 3]);

    /// The vectors as one slice, where they are one (the drift's lanes take whole slices).
    fn as_slice_mut(&mut self) -> Option<&mut [[T; 3]]> {
        None
    }
}

impl<T: Copy> Vectors<T> for [[T; 3]] {
    #[inline(always)]
    fn count(&self) -> usize {
        self.len()
    }
    #[inline(always)]
    fn at(&self, i: usize) -> [T; 3] {
        self[i]
    }
    #[inline(always)]
    fn as_slice(&self) -> Option<&[[T; 3]]> {
        Some(self)
    }
}

impl<T: Copy> VectorsMut<T> for [[T; 3]] {
    #[inline(always)]
    fn set(&mut self, i: usize, v: [T; 3]) {
        self[i] = v;
    }
    #[inline(always)]
    fn as_slice_mut(&mut self) -> Option<&mut [[T; 3]]> {
        Some(self)
    }
}
