//! Inputs the fuzz targets (`fuzz/`) once crashed on, minimised, as plain tests: each must now
//! end in `Ok` or a typed error.

use polypack_core::model::stable_dt_bound;
use polypack_core::{Body, Error, Force, Length, Model, ModelSpec, Ratio, Speed};
use polypack_host::engine::step_error::StepError;

/// `step_no_panic`, found in its first 30 s: a box of ~2.7e6 d_min per side on a wall of mass
/// 1e-8 overflowed i128 in the wall's time-step bound (`attempt to multiply with overflow`).
#[test]
fn a_huge_box_on_a_feather_light_wall_has_a_tiny_step_bound() {
    let radii = [Length::from_bits(177_740_523_817)];
    let masses = [Ratio::from_bits(2_893_606_913_523_132_672)];
    let r = stable_dt_bound(&ModelSpec {
        radii: &radii,
        masses: &masses,
        box_x: Length::from_bits(2_973_011_444_257_794_089),
        box_y: Length::from_bits(2_962_287_911_663_894_569),
        damping: Ratio::from_bits(2_965_947_082_066_176_297),
        damping_ratio_cap: Ratio::from_bits(2_317_146_161_219_709_225),
        drag: Ratio::from_bits(2_965_901_831_820_943_492),
        dt: Ratio::from_bits(2_965_665_611_384_432_937),
        skin: Length::from_bits(2_893_606_917_834_877_225),
        wall_mass: Ratio::from_bits(40),
        wall_load: Force::ZERO,
        wall_speed_cap: Speed::ZERO,
        gravity_kick: polypack_core::Speed::ZERO,
    });
    // The bound exists and is tiny (dt would be refused), rather than a panic.
    let bound = r.expect("a bound");
    assert!(bound < Ratio::from_bits(1 << 20), "bound {bound}");
}

/// `step_no_panic`: a skin of 4.6e6 d_min overflowed `2 (2 R_max + skin)` in the box check.
#[test]
fn a_huge_skin_is_refused_by_name() {
    let radii = [Length::from_bits(176_784_222_505)];
    let masses = [Ratio::from_bits(2_965_947_086_361_143_552)];
    let r = Model::new(&ModelSpec {
        radii: &radii,
        masses: &masses,
        box_x: Length::from_bits(2_965_665_611_384_432_680),
        box_y: Length::from_bits(176_784_484_649),
        damping: Ratio::from_bits(2_893_606_912_849_346_560),
        damping_ratio_cap: Ratio::from_bits(2_893_606_917_834_876_968),
        drag: Ratio::from_bits(2_697_513),
        dt: Ratio::from_bits(690_563_328),
        skin: Length::from_bits(5_116_089_176_692_883_456),
        wall_mass: Ratio::from_bits(2_893_606_922_114_705_448),
        wall_load: Force::from_bits(2_893_606_913_523_066_920),
        wall_speed_cap: Speed::from_bits(11_585_730_799_878_696),
        gravity_kick: polypack_core::Speed::ZERO,
    });
    assert!(
        matches!(r, Err(Error::InvalidParameter { name: "skin", .. })),
        "expected the skin to be refused, got {r:?}"
    );
}

/// `step_no_panic`: a negative box side overflowed the periodic-image table (`−1 × L`), which
/// was filled before the box was checked.
#[test]
fn a_negative_box_side_is_refused_by_name() {
    let radii = [Length::from_num(0.5)];
    let masses = [Ratio::ONE];
    for side in [i64::MIN, -1] {
        let r = Model::new(&ModelSpec {
            radii: &radii,
            masses: &masses,
            box_x: Length::from_bits(side),
            box_y: Length::from_num(10),
            damping: Ratio::ZERO,
            damping_ratio_cap: Ratio::ZERO,
            drag: Ratio::ZERO,
            dt: Ratio::from_num(0.01),
            skin: Length::from_num(0.2),
            wall_mass: Ratio::ONE,
            wall_load: Force::ZERO,
            wall_speed_cap: Speed::ZERO,
            gravity_kick: Speed::ZERO,
        });
        assert!(
            matches!(r, Err(Error::InvalidParameter { name: "box", .. })),
            "expected the box to be refused, got {r:?}"
        );
    }
}

/// `step_no_panic`: particles of 1e-8 d_min in a box of 5e5 d_min need more grid cells than
/// a `usize` holds; counting them overflowed.
#[test]
fn a_grid_too_fine_to_count_saturates_and_is_refused() {
    let radii = [
        Length::from_bits(176_784_222_505),
        Length::from_bits(2_697_513),
        Length::from_bits(176_784_222_505),
        Length::from_bits(10_537),
    ];
    let masses = [Ratio::ONE; 4];
    let model = Model::new(&ModelSpec {
        radii: &radii,
        masses: &masses,
        box_x: Length::from_bits(576_460_929_087_635_456),
        box_y: Length::from_bits(45_079_979_425_792),
        damping: Ratio::ZERO,
        damping_ratio_cap: Ratio::ZERO,
        drag: Ratio::ZERO,
        dt: Ratio::from_bits(495_616),
        skin: Length::from_bits(11_816),
        wall_mass: Ratio::ONE,
        wall_load: Force::ZERO,
        wall_speed_cap: Speed::ZERO,
        gravity_kick: polypack_core::Speed::ZERO,
    })
    .expect("a valid (if absurd) model");
    assert_eq!(model.grid_cells_needed(Length::from_num(64)), usize::MAX);
}

/// `step_no_panic`: a top wall at z = -2^23 d_min (the most negative position) overflowed the
/// wall overlap; an imported speed beyond the limit overflowed the dashpot's dot product.
#[test]
fn an_out_of_range_state_is_refused_before_any_arithmetic() {
    let scene = crate::support::Scene {
        damping: 1.0,
        ..crate::support::Scene::default()
    };
    let mut sim = scene.sim(vec![], &[[5.0, 5.0, 0.5]], &[[0.0; 3]], 10.0);
    sim.wall.z = Length::from_bits(i64::MIN);
    let r = sim.run(1);
    assert!(
        matches!(r, Err(StepError::Core(Error::OutOfBox { axis: 2, .. }))),
        "got {r:?}"
    );
    let mut sim = scene.sim(vec![], &[[5.0, 5.0, 0.5]], &[[0.0; 3]], 10.0);
    sim.velocities[0][0] = Speed::from_bits(i64::MAX);
    let before = sim.positions.clone();
    let r = sim.run(1);
    assert!(
        matches!(
            r,
            Err(StepError::Core(Error::BlowUp {
                body: Body::Particle(0),
                ..
            }))
        ),
        "got {r:?}"
    );
    assert_eq!(sim.positions, before, "a refused step moved the particle");
    let mut sim = scene.sim(vec![], &[[-0.25, 5.0, 0.5]], &[[0.0; 3]], 10.0);
    let r = sim.run(1);
    assert!(
        matches!(
            r,
            Err(StepError::Core(Error::OutOfBox {
                body: Body::Particle(0),
                axis: 0
            }))
        ),
        "x < 0 must be refused, got {r:?}"
    );
}

/// `step_no_panic`: in a damped model, a pair whose capped dashpot rounds to zero (a damping
/// ratio cap of 1e-9 on spheres of a hundredth of the unit mass; the host's scenes, whose
/// lightest mass is the unit, cannot get there) had a rounding shift of 0, which overflowed
/// in a checked build and, unchecked, gave a huge dashpot force that cancelled the contact.
/// Such a pair must push exactly as without any dashpot.
#[test]
fn a_dashpot_rounded_to_zero_leaves_the_elastic_force() {
    use polypack_core::TopWall;
    use polypack_host::engine::simulation::Simulation;
    let pos = [[5.0, 5.0, 2.0], [5.0, 5.1, 2.9]];
    let run = |damping: f64| {
        let mut spec = crate::support::Scene {
            damping,
            masses: vec![0.01],
            ..crate::support::Scene::default()
        }
        .spec();
        spec.damping_ratio_cap = Ratio::from_bits(4);
        let model = spec.model().expect("a valid model");
        let mut sim = Simulation::new(
            model,
            vec![],
            pos.iter().map(|p| p.map(Length::from_num)).collect(),
            TopWall {
                z: Length::from_num(10.0),
                vz: Speed::ZERO,
            },
        );
        sim.run(3).expect("three steps");
        sim.velocities.clone()
    };
    let damped = run(1.0);
    assert_eq!(damped, run(0.0));
    // The pair pushes apart along z.
    assert!(
        damped[0][2] < Speed::ZERO && damped[1][2] > Speed::ZERO,
        "{damped:?}"
    );
}
