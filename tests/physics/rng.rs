//! The placement generator's stream, pinned against an independent implementation of
//! xoshiro256++ seeded by SplitMix64 (Vigna's reference algorithms), so a dependency bump that
//! changes the stream, and with it every initial packing, fails loudly.

use rand_core::Rng;

fn splitmix64(x: &mut u64) -> u64 {
    *x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

struct Reference([u64; 4]);

impl Reference {
    fn new(seed: u64) -> Self {
        let mut x = seed;
        Reference([
            splitmix64(&mut x),
            splitmix64(&mut x),
            splitmix64(&mut x),
            splitmix64(&mut x),
        ])
    }
    fn next(&mut self) -> u64 {
        let s = &mut self.0;
        let out = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        out
    }
}

#[test]
fn placement_generator_matches_the_reference_stream() {
    for seed in [0u64, 1, 2, 3, 12345, u64::MAX] {
        let mut ours = polypack_host::setup::placement::generator(seed);
        let mut reference = Reference::new(seed);
        for k in 0..64 {
            assert_eq!(ours.next_u64(), reference.next(), "seed {seed}, output {k}");
        }
    }
}

#[test]
fn first_outputs_of_seed_1_are_pinned() {
    // The literal values, so a change shows up even if both implementations moved together.
    let mut g = polypack_host::setup::placement::generator(1);
    let got: Vec<u64> = (0..3).map(|_| g.next_u64()).collect();
    assert_eq!(
        got,
        [0xcfc5d07f6f03c29b, 0xbf424132963fe08d, 0x19a37d5757aaf520]
    );
}
