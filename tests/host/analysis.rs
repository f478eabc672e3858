//! The analysis on lattices whose answers are known by hand, through the real contact census.

use polypack_core::{Force, Length, Model, ModelSpec, Ratio, Speed, TopWall};
use polypack_host::analysis::structure::{analyse, slab_volume, Cell, Link};
use polypack_host::engine::simulation::Simulation;
use std::f64::consts::PI;

/// Builds a monodisperse lattice (unit diameter) in a periodic box, runs the census, and
/// analyses with bulk margin `margin`.
fn lattice(
    points: Vec<[f64; 3]>,
    side: [f64; 2],
    height: f64,
    margin: f64,
) -> polypack_host::analysis::structure::Structure {
    let r = [Length::from_num(0.5)];
    let m = [Ratio::ONE];
    let model = Model::new(&ModelSpec {
        radii: &r,
        masses: &m,
        box_x: Length::from_num(side[0]),
        box_y: Length::from_num(side[1]),
        damping: Ratio::ZERO,
        damping_ratio_cap: Ratio::ZERO,
        drag: Ratio::ZERO,
        dt: Ratio::from_num(0.01),
        skin: Length::from_num(0.1),
        wall_mass: Ratio::ONE,
        wall_load: Force::ZERO,
        wall_speed_cap: Speed::ZERO,
        gravity_kick: polypack_core::Speed::ZERO,
    })
    .expect("model");
    let n = points.len();
    let pos = points.iter().map(|p| p.map(Length::from_num)).collect();
    let mut sim = Simulation::new(
        model,
        vec![],
        pos,
        TopWall {
            z: Length::from_num(height),
            vz: Speed::ZERO,
        },
    );
    let census = sim.census().expect("census");
    let links: Vec<Link> = census
        .contacts
        .iter()
        .map(|c| Link {
            i: c.i as usize,
            j: match c.partner {
                polypack_core::ContactPartner::Particle(j) => Some(j as usize),
                _ => None,
            },
        })
        .collect();
    let z: Vec<f64> = points.iter().map(|p| p[2]).collect();
    let d = vec![1.0; n];
    let class = vec![0; n];
    analyse(
        &Cell {
            z: &z,
            diameter: &d,
            class: &class,
            classes: 1,
            area: side[0] * side[1],
            height,
        },
        &links,
        margin,
    )
}

/// Lattice spacing slightly below contact, so neighbours overlap by 1e-6.
const SQUEEZE: f64 = 1.0 - 1e-6;

#[test]
fn simple_cubic_has_phi_pi_over_6_and_z_6() {
    let (nx, nz) = (6, 6);
    let a = SQUEEZE;
    let mut pts = Vec::new();
    for k in 0..nz {
        for j in 0..nx {
            for i in 0..nx {
                pts.push([
                    (i as f64 + 0.5) * a,
                    (j as f64 + 0.5) * a,
                    0.5 * a + k as f64 * a,
                ]);
            }
        }
    }
    // Top wall just touching the top layer; the bottom layer touches the bottom wall.
    let height = nz as f64 * a;
    let s = lattice(pts, [nx as f64 * a; 2], height, 1.0 * a);
    assert!(
        (s.phi - PI / 6.0 / (a * a * a)).abs() < 1e-9,
        "phi {}",
        s.phi
    );
    assert!(
        (s.phi_bulk - PI / 6.0 / (a * a * a)).abs() < 1e-9,
        "phi_bulk {}",
        s.phi_bulk
    );
    assert_eq!(s.z, 6.0);
    assert_eq!(s.z_mech, 6.0);
    assert_eq!(s.pc_counts[6], nx * nx * nz);
    assert_eq!(s.rattler_fraction, 0.0);
}

#[test]
fn fcc_has_phi_pi_over_sqrt18_and_z_12_in_the_bulk() {
    // Cubic cell of side a = sqrt(2) d, 4 spheres per cell.
    let a = 2f64.sqrt() * SQUEEZE;
    let (nc, nzc) = (4, 4);
    let basis = [
        [0.0, 0.0, 0.0],
        [0.5, 0.5, 0.0],
        [0.5, 0.0, 0.5],
        [0.0, 0.5, 0.5],
    ];
    let mut pts = Vec::new();
    for k in 0..nzc {
        for j in 0..nc {
            for i in 0..nc {
                for b in basis {
                    pts.push([
                        (i as f64 + b[0] + 0.25) * a,
                        (j as f64 + b[1] + 0.25) * a,
                        0.5 + (k as f64 + b[2]) * a,
                    ]);
                }
            }
        }
    }
    let height = 0.5 + (nzc as f64 - 0.5) * a + 0.5;
    // Window of exactly two cells in the middle: [0.5 + a, 0.5 + 3a] minus a quarter layer,
    // the same density as the infinite lattice.
    let lo = 0.5 + 0.75 * a;
    let margin = lo;
    let s = lattice(pts, [nc as f64 * a; 2], height, margin);
    let hi = height - margin;
    assert!((hi - lo - 2.0 * a).abs() < 1e-9);
    let expect = PI / 18f64.sqrt() / SQUEEZE.powi(3);
    assert!(
        (s.phi_bulk - expect).abs() < 1e-9,
        "phi_bulk {} vs {expect}",
        s.phi_bulk
    );
    assert_eq!(s.z_bulk, 12.0, "bulk coordination");
    assert!(s.phi < expect, "the whole cell includes the wall gaps");
}

/// Exact cap volumes against an independent Monte Carlo estimate of a sphere–slab overlap.
#[test]
fn slab_cap_volumes_agree_with_monte_carlo() {
    let mut state = 0x1234_5678_9abc_def0u64;
    let mut uniform = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for &(zc, r, lo, hi) in &[
        (0.3, 1.0, 0.0, 5.0),
        (2.0, 1.5, 1.2, 2.5),
        (1.0, 0.5, 0.8, 3.0),
    ] {
        let n = 400_000;
        let mut inside = 0;
        for _ in 0..n {
            let p = [
                uniform() * 2.0 - 1.0,
                uniform() * 2.0 - 1.0,
                uniform() * 2.0 - 1.0,
            ]
            .map(|x| x * r);
            let z = zc + p[2];
            if p.iter().map(|x| x * x).sum::<f64>() <= r * r && z >= lo && z <= hi {
                inside += 1;
            }
        }
        let mc = inside as f64 / n as f64 * (2.0 * r).powi(3);
        let exact = slab_volume(zc, r, lo, hi);
        let sigma = (2.0 * r).powi(3) * (exact / (2.0 * r).powi(3) / n as f64).sqrt();
        assert!(
            (mc - exact).abs() < 4.0 * sigma,
            "zc {zc}: mc {mc} exact {exact}"
        );
    }
}
