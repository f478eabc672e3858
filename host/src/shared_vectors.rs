//! The particle state as the stepping threads share it: every component an `AtomicI64`, read
//! and written with relaxed ordering, which on x86-64 compiles to plain moves; the barriers
//! between phases order them. With a plain array one thread had to write the whole new state
//! between steps, and the other core then fetched its half back across cores at the next
//! force phase (perf: partner loads took twice the share of the force loop that they take on
//! one thread); here each thread writes its own chunk in place and keeps it in its cache.

use polypack_core::{Length, Speed, Vectors};
use std::marker::PhantomData;
use std::sync::atomic::{AtomicI64, Ordering};

/// A fixed-point type stored as its raw bits.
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
    /// A shared copy of `v`.
    pub fn new(v: &[[T; 3]]) -> Self {
        SharedVectors {
            items: v
                .iter()
                .map(|x| x.map(|c| AtomicI64::new(c.raw())))
                .collect(),
            kind: PhantomData,
        }
    }

    /// Writes `v` to the particles from `first` on.
    pub fn store(&self, first: usize, v: &[[T; 3]]) {
        for (a, x) in self.items[first..].iter().zip(v) {
            for k in 0..3 {
                a[k].store(x[k].raw(), Ordering::Relaxed);
            }
        }
    }

    /// Reads the particles of `range` into `out` (cleared first).
    pub fn load(&self, range: std::ops::Range<usize>, out: &mut Vec<[T; 3]>) {
        out.clear();
        out.extend(self.items[range].iter().map(read));
    }

    /// Copies everything back into `out` (as long as `self`).
    pub fn copy_to(&self, out: &mut [[T; 3]]) {
        for (x, a) in out.iter_mut().zip(&self.items) {
            *x = read(a);
        }
    }
}

/// One particle's vector.
#[inline(always)]
fn read<T: RawBits>(a: &[AtomicI64; 3]) -> [T; 3] {
    [0, 1, 2].map(|k| T::from_raw(a[k].load(Ordering::Relaxed)))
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
    fn stores_and_loads_round_trip() {
        let v: Vec<[Length; 3]> = (0..5)
            .map(|i| [i, -i, 7 * i].map(|b| Length::from_bits(b << 30)))
            .collect();
        let s = SharedVectors::new(&v);
        assert_eq!(s.count(), 5);
        assert_eq!(s.at(3), v[3]);
        let w = vec![[Length::from_bits(42); 3]; 2];
        s.store(2, &w);
        let mut out = Vec::new();
        s.load(1..4, &mut out);
        assert_eq!(out, vec![v[1], w[0], w[1]]);
        let mut all = vec![[Length::ZERO; 3]; 5];
        s.copy_to(&mut all);
        assert_eq!(all[4], v[4]);
        assert_eq!(all[2], w[0]);
    }
}
