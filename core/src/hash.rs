//! FNV-1a 64 over the raw fixed-point state, the `state_hash` of the output contract.

use crate::state::TopWall;
use crate::units::{Length, Speed};

const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;

/// FNV-1a 64 hasher.
#[derive(Debug, Clone, Copy)]
pub struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Fnv1a(OFFSET)
    }
}

impl Fnv1a {
    /// Feeds bytes.
    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(PRIME);
        }
    }
    /// Feeds an `i64` as little-endian bytes.
    pub fn write_i64(&mut self, x: i64) {
        self.write(&x.to_le_bytes());
    }
    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

/// Hash of positions and velocities in particle order (x, y, z, vx, vy, vz as little-endian
/// raw bits), then the wall height and velocity.
pub fn state_hash(positions: &[[Length; 3]], velocities: &[[Speed; 3]], wall: &TopWall) -> u64 {
    let mut h = Fnv1a::default();
    for (x, v) in positions.iter().zip(velocities) {
        for c in x {
            h.write_i64(c.to_bits());
        }
        for c in v {
            h.write_i64(c.to_bits());
        }
    }
    h.write_i64(wall.z.to_bits());
    h.write_i64(wall.vz.to_bits());
    h.finish()
}

#[cfg(test)]
// Tests compare against floating-point references computed independently of the kernels.
#[allow(clippy::float_arithmetic)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_published_vectors() {
        // Reference values from the FNV specification (draft-eastlake-fnv).
        let mut h = Fnv1a::default();
        assert_eq!(h.finish(), 0xcbf29ce484222325);
        h.write(b"a");
        assert_eq!(h.finish(), 0xaf63dc4c8601ec8c);
        let mut h = Fnv1a::default();
        h.write(b"foobar");
        assert_eq!(h.finish(), 0x85944171f73967e8);
    }
}
