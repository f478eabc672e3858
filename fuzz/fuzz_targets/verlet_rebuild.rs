//! An arbitrary scene and an arbitrary sequence of small moves, made by the core's own drift:
//! after every move the Verlet list (rebuilt only when some particle has gone more than half
//! the skin from where the list was built) still finds exactly the brute-force contacts, and
//! it is rebuilt exactly when a particle has gone that far. Run:
//! `RUSTC_BOOTSTRAP=1 cargo fuzz run verlet_rebuild corpus/verlet_rebuild`.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::{fuzz_target, Corpus};
use polypack_core::{
    count_contacts, drift_particles, Force, Length, Model, ModelSpec, PerParticle, Ratio, Speed,
};
use polypack_fuzz::{brute_counts, is_capped_grid, ListBuffers};

#[derive(Debug, Arbitrary)]
struct Moves {
    /// Size ratio in tenths above 1 (at most 20).
    alpha_tenths: u8,
    /// Skin in 1/64 d_min (at least 1).
    skin: u8,
    particles: Vec<(u8, u32, u32, u32)>,
    /// Per move, a velocity per particle (raw, scaled so a move is below a tenth of d_min
    /// per axis); particles beyond the list reuse it cyclically.
    moves: Vec<Vec<[i16; 3]>>,
}

fuzz_target!(|m: Moves| -> Corpus {
    if m.particles.is_empty() || m.particles.len() > 48 || m.moves.len() > 24 {
        return Corpus::Reject;
    }
    let alpha = 1.0 + f64::from(m.alpha_tenths.min(190)) / 10.0;
    let skin = f64::from(m.skin.max(1)) / 64.0;
    let nc = 10;
    let radii: Vec<Length> = (0..nc)
        .map(|i| Length::from_num(0.5 * (1.0 + i as f64 * (alpha - 1.0) / 9.0)))
        .collect();
    let masses = vec![Ratio::ONE; nc];
    let side = 2.0 * (alpha + skin) + 1.0;
    let dt = Ratio::from_num(0.01);
    let spec = ModelSpec {
        radii: &radii,
        masses: &masses,
        box_x: Length::from_num(side),
        box_y: Length::from_num(side),
        damping: Ratio::ZERO,
        damping_ratio_cap: Ratio::ZERO,
        drag: Ratio::ZERO,
        dt,
        skin: Length::from_num(skin),
        wall_mass: Ratio::from_num(1000),
        wall_load: Force::ZERO,
        wall_speed_cap: Speed::ZERO,
        gravity_kick: polypack_core::Speed::ZERO,
    };
    let model = Model::new(&spec).expect("valid model");
    let [lx, ly] = model.box_len().map(|l| l.to_bits());
    let h = Length::from_num(3.0 * alpha).to_bits();
    let classes: Vec<u8> = m.particles.iter().map(|p| p.0 % nc as u8).collect();
    let radius: Vec<i64> = classes
        .iter()
        .map(|&c| radii[c as usize].to_bits())
        .collect();
    let scale = |r: u32, l: i64| ((u128::from(r) * l as u128) >> 32) as i64;
    // z kept away from the walls by one radius plus the total travel, so no move leaves the box.
    let margin = Length::from_num(alpha + 3.0).to_bits();
    let mut pos: Vec<[Length; 3]> = m
        .particles
        .iter()
        .map(|p| [scale(p.1, lx), scale(p.2, ly), margin + scale(p.3, h)].map(Length::from_bits))
        .collect();
    let wall_z = h + 2 * margin;
    let n = pos.len();
    let z_extent = Length::from_bits(wall_z);
    let mut bufs = ListBuffers::new(&model, n, z_extent);
    let mut nl = bufs.list();
    let cm = PerParticle(&classes);
    let mut velocities = vec![[Speed::ZERO; 3]; n];
    // A speed of 1 (raw 2^48) for dt = 0.01 moves 0.01 d_min; i16 / 2^15 * 8 keeps a move
    // below 0.08 d_min per axis.
    let to_speed = |v: i16| (i64::from(v) << 36).clamp(-(1 << 51), 1 << 51);
    let half_skin = (Length::from_num(skin).to_bits() / 2) as i128;
    for step in m.moves.iter().chain(std::iter::once(&Vec::new())) {
        let rebuilt = match nl.ensure(&model, &cm, &mut pos[..]) {
            Ok(r) => r,
            Err(e) if is_capped_grid(&e) => return Corpus::Keep,
            Err(e) => panic!("ensure: {e:?}"),
        };
        let (mut pc, mut wc) = (vec![0u16; n], vec![0u8; n]);
        count_contacts(&model, &cm, &pos, z_extent, &nl, &mut pc, &mut wc, None).expect("census");
        let (pairs, walls) = brute_counts(&pos, &radius, [lx, ly], wall_z);
        assert_eq!(
            pc, pairs,
            "Verlet list missed or invented a contact (rebuilt: {rebuilt})"
        );
        assert_eq!(wc, walls, "wall contacts differ");
        if step.is_empty() {
            continue;
        }
        let new_v: Vec<[i64; 3]> = (0..n).map(|i| step[i % step.len()].map(to_speed)).collect();
        let moved = drift_particles(
            &model,
            &new_v,
            &mut velocities[..],
            &mut pos[..],
            nl.reference(),
        );
        // Independently: has any particle gone more than half the skin (minimum image)?
        let far = pos.iter().zip(nl.reference()).any(|(x, r)| {
            let mut d2 = 0i128;
            for k in 0..3 {
                let mut d = (x[k].to_bits() - r[k].to_bits()) as i128;
                if k < 2 {
                    let l = [lx, ly][k] as i128;
                    d = d.rem_euclid(l);
                    if d >= l - d {
                        d -= l;
                    }
                }
                d2 += d * d;
            }
            d2 > half_skin * half_skin
        });
        assert_eq!(
            moved, far,
            "rebuild decision differs from the displacement check"
        );
        if moved {
            nl.invalidate();
        } else if step.len() % 2 == 0 {
            // Wrapping the unwrapped positions back into the box must keep the list valid:
            // the census at the next move compares it with the brute count again.
            nl.wrap_into_box(&model, &mut pos[..]);
            let in_box = pos
                .iter()
                .all(|x| (0..lx).contains(&x[0].to_bits()) && (0..ly).contains(&x[1].to_bits()));
            assert!(in_box, "a position was left outside the box");
        }
    }
    Corpus::Keep
});
