//! Arbitrary parameters and an arbitrary state (raw fixed-point bits, so anything the types
//! can hold): building the model and taking steps return `Ok` or a typed error, never a panic,
//! an arithmetic overflow (the fuzz build checks overflow) or a hang; a failed step leaves the
//! state exactly as it was. Run:
//! `RUSTC_BOOTSTRAP=1 cargo fuzz run step_no_panic corpus/step_no_panic`.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::{fuzz_target, Corpus};
use polypack_core::{
    step, Error, Force, Length, Model, ModelSpec, PerParticle, Ratio, Speed, State, TopWall,
    Workspace,
};
use polypack_fuzz::ListBuffers;

#[derive(Debug, Arbitrary)]
struct Case {
    /// Per class: raw radius and mass bits (1 to 4 classes).
    classes: Vec<(i64, i64)>,
    box_x: i64,
    box_y: i64,
    damping: i64,
    damping_ratio_cap: i64,
    drag: i64,
    dt: i64,
    skin: i64,
    wall_mass: i64,
    wall_load: i64,
    wall_speed_cap: i64,
    gravity_kick: i64,
    /// Per particle: class, position and velocity bits.
    particles: Vec<(u8, [i64; 3], [i64; 3])>,
    wall: (i64, i64),
    steps: u8,
}

fuzz_target!(|c: Case| -> Corpus {
    if c.classes.is_empty() || c.classes.len() > 4 || c.particles.len() > 32 {
        return Corpus::Reject;
    }
    let radii: Vec<Length> = c.classes.iter().map(|k| Length::from_bits(k.0)).collect();
    let masses: Vec<Ratio> = c.classes.iter().map(|k| Ratio::from_bits(k.1)).collect();
    let spec = ModelSpec {
        radii: &radii,
        masses: &masses,
        box_x: Length::from_bits(c.box_x),
        box_y: Length::from_bits(c.box_y),
        damping: Ratio::from_bits(c.damping),
        damping_ratio_cap: Ratio::from_bits(c.damping_ratio_cap),
        drag: Ratio::from_bits(c.drag),
        dt: Ratio::from_bits(c.dt),
        skin: Length::from_bits(c.skin),
        wall_mass: Ratio::from_bits(c.wall_mass),
        wall_load: Force::from_bits(c.wall_load),
        wall_speed_cap: Speed::from_bits(c.wall_speed_cap),
        gravity_kick: Speed::from_bits(c.gravity_kick),
    };
    let Ok(model) = Model::new(&spec) else {
        return Corpus::Keep;
    };
    let n = c.particles.len();
    let nc = c.classes.len() as u8;
    let classes: Vec<u8> = c.particles.iter().map(|p| p.0 % nc).collect();
    let mut positions: Vec<[Length; 3]> = c
        .particles
        .iter()
        .map(|p| p.1.map(Length::from_bits))
        .collect();
    let mut velocities: Vec<[Speed; 3]> = c
        .particles
        .iter()
        .map(|p| p.2.map(Speed::from_bits))
        .collect();
    let mut wall = TopWall {
        z: Length::from_bits(c.wall.0),
        vz: Speed::from_bits(c.wall.1),
    };
    // Grid buffers for a modest column; a taller state must come back as BufferTooSmall.
    let mut bufs = ListBuffers::new(&model, n, Length::from_num(64));
    let mut forces = vec![[0i64; 3]; n];
    let mut damp = vec![0i64; n];
    let mut ws = Workspace {
        forces: &mut forces,
        damp: &mut damp,
        neighbors: bufs.list(),
    };
    let cm = PerParticle(&classes);
    for _ in 0..c.steps.min(16) {
        let before = (positions.clone(), velocities.clone(), wall);
        let mut state = State {
            positions: &mut positions,
            velocities: &mut velocities,
            wall: &mut wall,
        };
        match step(&model, &cm, &mut state, &mut ws) {
            Ok(_) => {}
            Err(e) => {
                // Typed, printable, and the state untouched.
                let _ = format!("{e}");
                assert_eq!(
                    (positions, velocities, wall),
                    before,
                    "a failed step changed the state ({e:?})"
                );
                let _: Error = e;
                break;
            }
        }
    }
    Corpus::Keep
});
