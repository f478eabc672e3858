//! The tests' random numbers: a xorshift generator, so that every run draws the same cases.

/// The xorshift64 sequence from `seed` (not zero): each call gives the next value.
pub(crate) fn xorshift(mut seed: u64) -> impl FnMut() -> u64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    }
}
