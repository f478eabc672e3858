//! An arbitrary small scene: the size-aware neighbour search finds exactly the contacts of an
//! O(N²) brute force. Run: `RUSTC_BOOTSTRAP=1 cargo fuzz run contacts_vs_brute`.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::{fuzz_target, Corpus};
use polypack_core::{
    count_contacts, Length, Model, ModelSpec, NeighborBuffers, NeighborList, PerParticle, Ratio,
    Speed,
};

/// A scene: up to 10 classes with diameters in [1, 20], up to 64 particles anywhere in the box
/// (raw coordinates, so seams and cell boundaries are hit exactly).
#[derive(Debug, Arbitrary)]
struct Scene {
    /// Size ratio in tenths above 1 (α = 1 + alpha_tenths / 10, at most 20).
    alpha_tenths: u8,
    /// Skin in 1/256 d_min (at least 1).
    skin: u8,
    /// Extra box width in d_min beyond the minimum-image minimum.
    extra_x: u8,
    extra_y: u8,
    particles: Vec<(u8, u32, u32, u32)>,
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
    let spec = ModelSpec {
        radii: &radii,
        masses: &masses,
        box_x: Length::from_num(min_side + f64::from(s.extra_x % 16)),
        box_y: Length::from_num(min_side + f64::from(s.extra_y % 16)),
        damping: Ratio::ZERO,
        damping_ratio_cap: Ratio::ZERO,
        drag: Ratio::ZERO,
        dt: Ratio::from_num(0.01),
        skin: Length::from_num(skin),
        wall_mass: Ratio::from_num(1000),
        wall_load: polypack_core::Force::ZERO,
        wall_speed_cap: Speed::ZERO,
    };
    let model = Model::new(&spec).expect("valid model");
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
    let mut cell_start = vec![0u32; model.grid_cells_needed(Length::from_bits(h)) + 1];
    let (mut items, mut of, mut ls, mut list, mut refp) = (
        vec![0; n],
        vec![0; n],
        vec![0; n + 1],
        vec![0; n * n],
        vec![[Length::ZERO; 3]; n],
    );
    let mut nl = NeighborList::new(NeighborBuffers {
        cell_start: &mut cell_start,
        cell_items: &mut items,
        cell_of: &mut of,
        list_start: &mut ls,
        list: &mut list,
        reference: &mut refp,
    });
    let cm = PerParticle(&classes);
    nl.build(&model, &cm, &pos).expect("build");
    let (mut pc, mut wc) = (vec![0u16; n], vec![0u8; n]);
    count_contacts(
        &model,
        &cm,
        &pos,
        Length::from_bits(h),
        &nl,
        &mut pc,
        &mut wc,
        None,
    )
    .expect("census");
    // Brute force, independently: minimum image by rem_euclid, strict overlap.
    let mut expect = vec![0u16; n];
    for i in 0..n {
        for j in i + 1..n {
            let mut r2 = 0i128;
            for k in 0..3 {
                let mut d = (pos[j][k].to_bits() - pos[i][k].to_bits()) as i128;
                if k < 2 {
                    let l = [lx, ly][k] as i128;
                    d = d.rem_euclid(l);
                    if d >= l - d {
                        d -= l;
                    }
                }
                r2 += d * d;
            }
            let sum = (radii[classes[i] as usize].to_bits() + radii[classes[j] as usize].to_bits())
                as i128;
            if r2 < sum * sum {
                expect[i] += 1;
                expect[j] += 1;
            }
        }
    }
    assert_eq!(pc, expect, "contact numbers differ from brute force");
    Corpus::Keep
});
