//! The particle state as the stepping threads share it: every component an `AtomicI64`, read
//! and written with relaxed ordering, which on x86-64 compiles to plain moves; the barriers
//! between phases order them. With a plain array one thread had to write the whole new state
//! between steps, and the other core then fetched its half back across cores at the next
//! force phase (perf: partner loads took twice the share of the force loop that they take on
//! one thread); here each thread writes its own chunk in place and keeps it in its cache.
//!
//! The lanes of the kick, FIRE's sums and the drift take plain slices, which
//! [`SharedChunk::as_plain`] and [`SharedChunk::as_plain_mut`] lend in place in the phases
//! where no other thread touches a block (copying each block out and back took 5.7 % of a
//! 2-thread FIRE iteration's samples at 27,000 spheres): the host's only `unsafe` code, two
//! reinterpretations of the atomics as the plain integers they hold, each with its contract.
#![allow(unsafe_code)]

use polypack_core::{Length, Speed, Vectors, VectorsMut};
use std::marker::PhantomData;
use std::sync::atomic::{AtomicI64, Ordering};

/// A fixed-point type stored as its raw bits: an `i64` in memory (both implementations are
/// `fixed`'s transparent wrappers of one), every bit pattern a value.
pub trait RawBits: Copy {
    /// The raw bits.
    fn raw(self) -> i64;
    /// The value of raw bits.
    fn from_raw(bits: i64) -> Self;
}

impl RawBits for Length {
    fn raw(self) -> i64 {
        self.to_bits()
    }
    fn from_raw(bits: i64) -> Self {
        Length::from_bits(bits)
    }
}

impl RawBits for Speed {
    fn raw(self) -> i64 {
        self.to_bits()
    }
    fn from_raw(bits: i64) -> Self {
        Speed::from_bits(bits)
    }
}

/// Per-particle 3-vectors that several threads read and write (each its own particles).
#[derive(Debug)]
pub struct SharedVectors<T> {
    items: Vec<[AtomicI64; 3]>,
    kind: PhantomData<T>,
}

impl<T: RawBits> SharedVectors<T> {
    /// Makes room for `n` particles (new ones zero), keeping the buffer otherwise: the
    /// threaded step keeps its copy of the state between calls, so its pages stay mapped and
    /// each worker's part stays in its core's cache.
    pub fn resize(&mut self, n: usize) {
        self.items.resize_with(n, Default::default);
    }

    /// The particles of `range`, to read and write in place (each thread its own range).
    pub fn chunk(&self, range: std::ops::Range<usize>) -> SharedChunk<'_, T> {
        SharedChunk {
            items: &self.items[range],
            kind: PhantomData,
        }
    }

    /// Stores `v` into the particles from `start` on.
    pub fn load(&self, start: usize, v: &[[T; 3]]) {
        self.chunk(start..self.items.len()).store(v);
    }

    /// Copies the particles from `start` on into `out`.
    pub fn copy_to(&self, start: usize, out: &mut [[T; 3]]) {
        for (x, a) in out.iter_mut().zip(&self.items[start..]) {
            *x = read(a);
        }
    }
}

impl<T> Default for SharedVectors<T> {
    fn default() -> Self {
        SharedVectors {
            items: Vec::new(),
            kind: PhantomData,
        }
    }
}

/// One particle's vector.
#[inline(always)]
fn read<T: RawBits>(a: &[AtomicI64; 3]) -> [T; 3] {
    [0, 1, 2].map(|k| T::from_raw(a[k].load(Ordering::Relaxed)))
}

/// A range of a [`SharedVectors`], indexed from its start.
#[derive(Debug)]
pub struct SharedChunk<'a, T> {
    items: &'a [[AtomicI64; 3]],
    kind: PhantomData<T>,
}

impl<T: RawBits> Vectors<T> for SharedChunk<'_, T> {
    #[inline(always)]
    fn count(&self) -> usize {
        self.items.len()
    }
    #[inline(always)]
    fn at(&self, i: usize) -> [T; 3] {
        read(&self.items[i])
    }
}

impl<T: RawBits> SharedChunk<'_, T> {
    /// The chunk's vectors as a plain slice, read in place.
    ///
    /// # Safety
    /// No thread may write any of the chunk's particles while the slice lives: the stepping
    /// threads call it only in the kick and sums phases, which write none of the state,
    /// and barriers separate those from every write (the drift phase, a call's copies in
    /// and out, a rebuild's wrap).
    pub unsafe fn as_plain(&self) -> &[[T; 3]] {
        // SAFETY: the items are `len` valid `[T; 3]` (`first`); the atomics hold their values
        // in `UnsafeCell`s, which allow a plain read, and the caller guarantees no write while
        // the slice lives.
        unsafe { std::slice::from_raw_parts(self.first(), self.items.len()) }
    }

    /// The chunk's vectors as a plain mutable slice, written in place.
    ///
    /// # Safety
    /// No other thread may read or write any of the chunk's particles while the slice lives:
    /// the stepping threads call it only in the drift phase, where each block is taken by one
    /// worker and no thread reads another block's state.
    pub unsafe fn as_plain_mut(&mut self) -> &mut [[T; 3]] {
        // SAFETY: as in `as_plain`; writing through the atomics' `UnsafeCell`s is allowed,
        // and the caller guarantees that no other thread accesses these items meanwhile.
        unsafe { std::slice::from_raw_parts_mut(self.first(), self.items.len()) }
    }

    /// The first item as a `[T; 3]`: `T` is an i64 in memory with every bit pattern a value
    /// ([`RawBits`]), of the atomics' size and no larger alignment (checked at compile time).
    fn first(&self) -> *mut [T; 3] {
        const { assert!(size_of::<[T; 3]>() == size_of::<[AtomicI64; 3]>()) };
        const { assert!(align_of::<T>() <= align_of::<AtomicI64>()) };
        self.items.as_ptr().cast::<[T; 3]>().cast_mut()
    }

    /// Stores `v` into the chunk's particles from its first on.
    pub fn store(&mut self, v: &[[T; 3]]) {
        for (a, x) in self.items.iter().zip(v) {
            for (c, x) in a.iter().zip(x) {
                c.store(x.raw(), Ordering::Relaxed);
            }
        }
    }
}

impl<T: RawBits> VectorsMut<T> for SharedChunk<'_, T> {
    #[inline(always)]
    fn set(&mut self, i: usize, v: [T; 3]) {
        for (a, x) in self.items[i].iter().zip(v) {
            a.store(x.raw(), Ordering::Relaxed);
        }
    }
}

impl<T: RawBits> Vectors<T> for SharedVectors<T> {
    #[inline(always)]
    fn count(&self) -> usize {
        self.items.len()
    }
    #[inline(always)]
    fn at(&self, i: usize) -> [T; 3] {
        read(&self.items[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_read_and_write_their_own_range() {
        let v: Vec<[Length; 3]> = (0..5)
            .map(|i| [i, -i, 7 * i].map(|b| Length::from_bits(b << 30)))
            .collect();
        let mut s = SharedVectors::default();
        s.resize(3);
        s.resize(5);
        s.load(1, &v[1..]);
        assert_eq!(s.at(0), [Length::ZERO; 3]);
        s.load(0, &v[..1]);
        assert_eq!(s.count(), 5);
        assert_eq!(s.at(3), v[3]);
        let w = [Length::from_bits(42); 3];
        let mut c = s.chunk(2..4);
        assert_eq!(c.count(), 2);
        assert_eq!(c.at(1), v[3]);
        c.set(1, w);
        assert_eq!(s.at(3), w);
        // SAFETY: one thread: nothing else reads or writes the chunk.
        assert_eq!(unsafe { c.as_plain() }, [v[2], w]);
        let plain = unsafe { c.as_plain_mut() };
        plain[0] = w;
        assert_eq!((s.at(2), s.at(3)), (w, w));
        c.store(&[w, v[2]]);
        assert_eq!((s.at(2), s.at(3)), (w, v[2]));
        c.store(&[v[2], w]);
        let mut all = vec![[Length::ZERO; 3]; 4];
        s.copy_to(1, &mut all);
        assert_eq!(all[..2], v[1..3]);
        assert_eq!(all[2], w);
        assert_eq!(all[3], v[4]);
    }
}
