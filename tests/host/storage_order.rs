//! The host steps particles in a spatial storage order (re-sorted every 1000 steps). These
//! tests check the order is invisible: against the core stepping the same packing in
//! placement order on buffers of its own, and against a brute-force contact census.

use crate::support::{paper_packing, to_f};
use polypack_core::error::Buffer;
use polypack_core::hash::state_hash;
use polypack_core::{
    ContactPartner, Error, Length, NeighborBuffers, NeighborList, PerParticle, State, Workspace,
};
use polypack_host::setup::packing::Numerics;
use polypack_host::setup::physics::Physics;
use std::collections::BTreeSet;

/// A compacting α = 3 packing of 400 spheres (loose, so particles travel between sorts).
fn packing() -> polypack_host::setup::packing::Packing {
    paper_packing(&Physics::default(), 3.0, 400, 7, &Numerics::default()).expect("setup")
}

/// `steps` steps of the core's `step` in placement order, growing buffers as it asks.
fn core_steps(p: &polypack_host::setup::packing::Packing, steps: u64) -> u64 {
    let sim = &p.sim;
    let n = sim.len();
    let mut positions = sim.positions.clone();
    let mut velocities = sim.velocities.clone();
    let mut wall = sim.wall;
    let model = &sim.model;
    let classes = PerParticle(&sim.classes);
    let (mut forces, mut damp) = (vec![[0i64; 3]; n], vec![0i64; n]);
    let (mut cell_start, mut cell_items, mut cell_of) = (vec![0u32; 16], vec![0; n], vec![0; n]);
    let (mut list_start, mut list) = (vec![0u32; n + 1], vec![0u32; 16]);
    let mut reference = vec![[Length::ZERO; 3]; n];
    let mut list_state = polypack_core::ListState::default();
    let mut done = 0;
    while done < steps {
        let neighbors = NeighborList::resume(
            NeighborBuffers {
                cell_start: &mut cell_start,
                cell_items: &mut cell_items,
                cell_of: &mut cell_of,
                list_start: &mut list_start,
                list: &mut list,
                reference: &mut reference,
                ids: &[],
            },
            list_state,
        );
        let mut ws = Workspace {
            forces: &mut forces,
            damp: &mut damp,
            neighbors,
        };
        let mut state = State {
            positions: &mut positions,
            velocities: &mut velocities,
            wall: &mut wall,
        };
        let r = polypack_core::step(model, &classes, &mut state, &mut ws);
        list_state = ws.neighbors.state();
        match r {
            Ok(_) => done += 1,
            Err(Error::BufferTooSmall {
                buffer: Buffer::NeighborList,
                needed,
                ..
            }) => list.resize(needed, 0),
            Err(Error::BufferTooSmall {
                buffer: Buffer::GridCells,
                needed,
                ..
            }) => cell_start.resize(needed, 0),
            Err(e) => panic!("core step {done}: {e}"),
        }
    }
    state_hash(&positions, &velocities, &wall)
}

#[test]
fn sorted_stepping_gives_the_bits_of_placement_order() {
    let mut p = packing();
    let unsorted = core_steps(&p, 2500);
    // Three sorts (steps 0, 1000, 2000), the calls split across one of them.
    p.sim.run(700).expect("steps");
    p.sim.run(1800).expect("steps");
    assert_eq!(
        state_hash(&p.sim.positions, &p.sim.velocities, &p.sim.wall),
        unsorted
    );
}

#[test]
fn the_census_after_sorted_steps_names_particles_by_id() {
    // The committed α = 3 packing of the quick sweep (3000 spheres, jammed).
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("results/quick/alpha-3");
    let (_, mut p) = polypack_host::sweep::load_packing(&dir).expect("committed packing");
    p.sim.run(1500).expect("steps");
    let census = p.sim.census().expect("census");
    // Brute force over all pairs in placement order, minimum image in x and y, f64.
    let side = p.spec.side.to_num::<f64>();
    let pos: Vec<[f64; 3]> = p.sim.positions.iter().map(to_f).collect();
    let radius = |i: usize| p.sim.model.radius(p.sim.class_of(i)).to_num::<f64>();
    let (mut want, mut hair) = (BTreeSet::new(), BTreeSet::new());
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let mut r2 = 0.0;
            for k in 0..3 {
                let mut d = pos[j][k] - pos[i][k];
                if k < 2 {
                    d -= side * (d / side).round();
                }
                r2 += d * d;
            }
            let s = radius(i) + radius(j);
            // Pairs within a hair of touching are left to the fixed-point census.
            if (r2.sqrt() - s).abs() <= 1e-9 {
                hair.insert((i as u32, j as u32));
            } else if r2 < s * s {
                want.insert((i as u32, j as u32));
            }
        }
    }
    let got: BTreeSet<(u32, u32)> = census
        .contacts
        .iter()
        .filter_map(|c| match c.partner {
            ContactPartner::Particle(j) => Some((c.i.min(j), c.i.max(j))),
            _ => None,
        })
        .collect();
    assert!(want.len() > 6000, "a packing with contacts: {}", want.len());
    assert!(want.is_subset(&got), "missing {:?}", want.difference(&got));
    let extra: Vec<_> = got
        .difference(&want)
        .filter(|x| !hair.contains(x))
        .collect();
    assert!(extra.is_empty(), "extra {extra:?}");
    for (i, &c) in census.pair_counts.iter().enumerate() {
        let brute = got
            .iter()
            .filter(|&&(a, b)| a as usize == i || b as usize == i)
            .count();
        assert_eq!(c as usize, brute, "particle {i}");
    }
    // Contacts come sorted by particle id, then partner.
    assert!(census
        .contacts
        .windows(2)
        .all(|w| (w[0].i, w[0].partner) <= (w[1].i, w[1].partner)));
}
