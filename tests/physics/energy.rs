//! Energy balance of a compacted column under load, summed independently in f64 from the
//! positions: without the dashpot the stepping conserves it, with the dashpot it only loses
//! it. (A settled full-size packing heats up when its drag is switched off; this is where we
//! rule out the integrator, walls, load and neighbour list as the source, see REPRODUCTION.md.)

use crate::support::{compacted_column, to_f};
use polypack_core::Speed;
use polypack_host::setup::packing::Packing;

/// Elastic energy Σ ½ k_n δ² (k_n = 1) of every overlapping pair (all pairs, periodic in x
/// and y) and wall contact, plus the load's potential F z_wall.
fn potential(p: &Packing) -> f64 {
    let n = p.sim.len();
    let x: Vec<[f64; 3]> = p.sim.positions.iter().map(to_f).collect();
    let r: Vec<f64> = (0..n)
        .map(|i| p.reduced.diameters[p.sim.class_of(i)] / 2.0)
        .collect();
    let top = p.sim.wall.z.to_num::<f64>();
    let mut e = 0.0;
    for i in 0..n {
        for j in i + 1..n {
            let mut d2 = 0.0;
            for k in 0..3 {
                let mut d = x[i][k] - x[j][k];
                if k < 2 {
                    d -= p.box_len[k] * (d / p.box_len[k]).round();
                }
                d2 += d * d;
            }
            let delta = r[i] + r[j] - d2.sqrt();
            if delta > 0.0 {
                e += 0.5 * delta * delta;
            }
        }
        let bottom = (r[i] - x[i][2]).max(0.0);
        let upper = (x[i][2] + r[i] - top).max(0.0);
        e += 0.5 * (bottom * bottom + upper * upper);
    }
    let load = p.reduced.stress * p.box_len[0] * p.box_len[1];
    e + load * top
}

/// Total energy at the current positions, the velocities taken at the same time as the mean
/// of the half-step velocities around it (the leapfrog's own are half a step off, an O(dt)
/// error in the kinetic energy). Steps once.
fn energy(p: &mut Packing) -> f64 {
    let v_before: Vec<[f64; 3]> = speeds(p);
    let w_before = p.sim.wall.vz.to_num::<f64>();
    let u = potential(p);
    p.sim.run(1).expect("step");
    let v_after = speeds(p);
    let w = 0.5 * (w_before + p.sim.wall.vz.to_num::<f64>());
    let mut ke = 0.5 * p.wall_mass * w * w;
    for i in 0..v_after.len() {
        let m = p.masses[p.sim.class_of(i)];
        for k in 0..3 {
            let v = 0.5 * (v_before[i][k] + v_after[i][k]);
            ke += 0.5 * m * v * v;
        }
    }
    u + ke
}

fn speeds(p: &Packing) -> Vec<[f64; 3]> {
    p.sim
        .velocities
        .iter()
        .map(|v| v.map(|c| c.to_num::<f64>()))
        .collect()
}

/// Stirs the packing: deterministic velocities of about `speed` per component.
fn stir(p: &mut Packing, speed: f64) {
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    for v in p.sim.velocities.iter_mut() {
        for c in v.iter_mut() {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let u = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            *c = Speed::from_num(2.0 * speed * u);
        }
    }
}

/// Energies every `every` steps over `checks` checks, after stirring.
fn history(p: &mut Packing, checks: usize, every: u64) -> Vec<f64> {
    (0..checks)
        .map(|_| {
            let e = energy(p);
            p.sim.run(every - 1).expect("steps");
            e
        })
        .collect()
}

#[test]
fn a_stirred_column_conserves_energy_without_the_dashpot_and_loses_it_with() {
    let (mut settled, _) = compacted_column(3);
    // The settle phase leaves its background drag on.
    settled.spec.drag = polypack_core::Ratio::ZERO;
    settled.sim.model = settled.spec.model().expect("model");
    let load_potential = potential(&settled);

    let mut undamped = settled.clone();
    undamped.spec.damping = polypack_core::Ratio::ZERO;
    // The wall's speed cap takes energy out when it acts.
    undamped.spec.wall_speed_cap = Speed::ZERO;
    undamped.sim.model = undamped.spec.model().expect("model");
    // Kinetic energy of the order of the elastic energy, so contacts open and close.
    stir(&mut undamped, 5e-4);
    let e = history(&mut undamped, 40, 250);
    let stirred = e[0] - load_potential;
    let worst = e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max);
    assert!(stirred > 0.0, "stirring adds energy: {stirred:e}");
    // The leapfrog's O(dt²) wobble is 6e-4 of it here (dt = t_c / 50); energy put in by the
    // numerics would grow without bound.
    assert!(
        worst < 2e-3 * stirred,
        "undamped: energy moves by {worst:e}, {:.2e} of the {stirred:e} put in",
        worst / stirred
    );

    let mut damped = settled.clone();
    stir(&mut damped, 5e-4);
    let e = history(&mut damped, 40, 250);
    for w in e.windows(2) {
        assert!(
            w[1] <= w[0],
            "damped: energy rose from {:e} to {:e}",
            w[0],
            w[1]
        );
    }
    assert!(
        e[e.len() - 1] - load_potential < 0.5 * stirred,
        "the dashpot takes most of the stirring out"
    );
}
