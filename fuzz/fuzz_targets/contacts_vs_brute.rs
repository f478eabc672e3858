//! An arbitrary small scene: the size-aware neighbour search finds exactly the contacts of an
//! O(N²) brute force, particle and wall contacts alike, whatever ids the stored particles
//! carry (ids decide which particle of a pair owns it); a box too narrow for the
//! minimum-image convention is refused with a typed error. Run:
//! `RUSTC_BOOTSTRAP=1 cargo fuzz run contacts_vs_brute corpus/contacts_vs_brute`.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::{fuzz_target, Corpus};
use polypack_core::{
    count_contacts, Error, Force, Length, Model, ModelSpec, PerParticle, Ratio, Speed,
};
use polypack_fuzz::{brute_counts, is_capped_grid, shuffled_ids, ListBuffers};

/// A scene: 10 classes with diameters in [1, α], α ≤ 20, up to 64 particles anywhere in the
/// box (raw coordinates, so seams and cell boundaries are hit exactly).
#[derive(Debug, Arbitrary)]
struct Scene {
    /// Size ratio in tenths above 1 (α = 1 + alpha_tenths / 10, at most 20).
    alpha_tenths: u8,
    /// Skin in 1/256 d_min (at least 1).
    skin: u8,
    /// Box width beyond the minimum-image minimum, in d_min/16; from -8 (too narrow: must be
    /// refused) upwards.
    extra_x: i8,
    extra_y: i8,
    particles: Vec<(u8, u32, u32, u32)>,
    /// Ids of the stored particles: 0 the identity, else a permutation drawn from it.
    id_seed: u64,
}

fuzz_target!(|s: Scene| -> Corpus {
    if s.particles.is_empty() || s.particles.len() > 64 {
        return Corpus::Reject;
    }
    let alpha = 1.0 + f64::from(s.alpha_tenths.min(190)) / 10.0;
    let skin = f64::from(s.skin.max(1)) / 256.0;
    let nc = 10;
    let radii: Vec<Length> = (0..nc)
        .map(|i| Length::from_num(0.5 * (1.0 + i as f64 * (alpha - 1.0) / 9.0)))
        .collect();
    let masses = vec![Ratio::ONE; nc];
    let min_side = 2.0 * (alpha + skin) + 1e-6;
    let side = |extra: i8| min_side + f64::from(extra.clamp(-8, 64)) / 16.0;
    let spec = ModelSpec {
        radii: &radii,
        masses: &masses,
        box_x: Length::from_num(side(s.extra_x)),
        box_y: Length::from_num(side(s.extra_y)),
        damping: Ratio::ZERO,
        damping_ratio_cap: Ratio::ZERO,
        drag: Ratio::ZERO,
        dt: Ratio::from_num(0.01),
        skin: Length::from_num(skin),
        wall_mass: Ratio::from_num(1000),
        wall_load: Force::ZERO,
        wall_speed_cap: Speed::ZERO,
        gravity_kick: polypack_core::Speed::ZERO,
    };
    let model = match Model::new(&spec) {
        Ok(m) => m,
        Err(Error::InvalidParameter { name: "box", .. }) => {
            assert!(
                s.extra_x < 0 || s.extra_y < 0,
                "a wide enough box was refused"
            );
            return Corpus::Keep;
        }
        Err(e) => panic!("unexpected model error {e:?}"),
    };
    assert!(
        s.extra_x >= 0 && s.extra_y >= 0,
        "a box narrower than the minimum image allows was accepted"
    );
    let [lx, ly] = model.box_len().map(|l| l.to_bits());
    let h = Length::from_num(3.0 * alpha).to_bits();
    let classes: Vec<u8> = s.particles.iter().map(|p| p.0 % nc as u8).collect();
    let scale = |r: u32, l: i64| ((u128::from(r) * l as u128) >> 32) as i64;
    let pos: Vec<[Length; 3]> = s
        .particles
        .iter()
        .map(|p| [scale(p.1, lx), scale(p.2, ly), scale(p.3, h)].map(Length::from_bits))
        .collect();
    let n = pos.len();
    let mut bufs = ListBuffers::new(&model, n, Length::from_bits(h));
    if s.id_seed != 0 {
        bufs.ids = shuffled_ids(n, s.id_seed);
    }
    let mut nl = bufs.list();
    let cm = PerParticle(&classes);
    match nl.build(&model, &cm, &pos[..]) {
        Ok(()) => {}
        // The harness caps the grid (see `ListBuffers::new`): a finer grid must be refused.
        Err(e) if is_capped_grid(&e) => return Corpus::Keep,
        Err(e) => panic!("build: {e:?}"),
    }
    let (mut pc, mut wc) = (vec![0u16; n], vec![0u8; n]);
    // The top wall sits somewhere inside the column, so some particles poke through it.
    let wall_z = h - h / 4;
    count_contacts(
        &model,
        &cm,
        &pos,
        Length::from_bits(wall_z),
        &nl,
        &mut pc,
        &mut wc,
        None,
    )
    .expect("census");
    let radius: Vec<i64> = classes
        .iter()
        .map(|&c| radii[c as usize].to_bits())
        .collect();
    let (pairs, walls) = brute_counts(&pos, &radius, [lx, ly], wall_z);
    assert_eq!(pc, pairs, "contact numbers differ from brute force");
    assert_eq!(wc, walls, "wall contacts differ from brute force");
    Corpus::Keep
});
