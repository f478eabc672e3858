//! Two-sphere head-on collisions against the analytic linear spring–dashpot solution.

use crate::support::{to_f, Scene};

/// Relative velocity after a collision, contact duration, and the run's overlap history.
struct Outcome {
    restitution: f64,
    duration: f64,
}

/// Collides two unit-mass spheres of radius 1/2 head-on along x at relative speed `v0`.
fn collide(damping: f64, dt: f64, v0: f64) -> Outcome {
    let scene = Scene {
        damping,
        dt,
        ..Scene::default()
    };
    let gap = 0.5 * v0 * dt * 3.0; // start just apart
    let mut sim = scene.sim(
        vec![],
        &[[3.0, 5.0, 5.0], [4.0 + gap, 5.0, 5.0]],
        &[[v0 / 2.0, 0.0, 0.0], [-v0 / 2.0, 0.0, 0.0]],
        20.0,
    );
    let (mut first, mut last) = (None, None);
    for k in 0..2_000_000u64 {
        sim.run(1).expect("step");
        let a = to_f(&sim.positions[0]);
        let b = to_f(&sim.positions[1]);
        let touching = (b[0] - a[0]) < 1.0;
        if touching && first.is_none() {
            first = Some(k);
        }
        if !touching && first.is_some() {
            last = Some(k);
            break;
        }
    }
    let (first, last) = (first.expect("collided"), last.expect("separated"));
    let w = sim.velocities[1][0].to_num::<f64>() - sim.velocities[0][0].to_num::<f64>();
    Outcome {
        restitution: w / v0,
        duration: (last - first) as f64 * dt,
    }
}

/// Geometric contact duration (first touch until the surfaces part) and restitution of the
/// linear spring–dashpot with the force clamped at zero, for unit impact speed. The force
/// vanishes at `t_f`, when `k δ + c δ̇ = 0` (Schwager & Pöschel, PRE 77, 011302, 2008); the
/// spheres then part in free flight, still overlapping by `δ(t_f)`.
fn analytic(damping: f64, m_eff: f64) -> (f64, f64) {
    let beta = damping / (2.0 * m_eff);
    let w0 = (1.0 / m_eff).sqrt();
    let w = (w0 * w0 - beta * beta).sqrt();
    let tf = (std::f64::consts::PI - (2.0 * beta * w / (w * w - beta * beta)).atan()) / w;
    let e = -(-beta * tf).exp() * ((w * tf).cos() - beta / w * (w * tf).sin());
    let overlap = (-beta * tf).exp() * (w * tf).sin() / w;
    (tf + overlap / e, e)
}

#[test]
fn underdamped_restitution_and_duration_match_the_analytic_solution() {
    let m_eff: f64 = 0.5;
    for zeta in [0.05, 0.3] {
        let c = 2.0 * zeta * m_eff.sqrt();
        let (tc, e) = analytic(c, m_eff);
        let v0 = 0.01;
        let got = collide(c, 0.002, v0);
        assert!(
            (got.restitution - e).abs() / e < 0.01,
            "zeta {zeta}: e {} vs {e}",
            got.restitution
        );
        assert!(
            (got.duration - tc).abs() / tc < 0.01,
            "zeta {zeta}: t_c {} vs {tc}",
            got.duration
        );
    }
}

#[test]
fn undamped_collision_is_elastic_and_lasts_pi_over_omega() {
    let got = collide(0.0, 0.002, 0.01);
    let tc = std::f64::consts::PI * 0.5f64.sqrt();
    assert!(
        (got.restitution - 1.0).abs() < 1e-3,
        "e {}",
        got.restitution
    );
    assert!(
        (got.duration - tc).abs() / tc < 0.01,
        "t_c {} vs {tc}",
        got.duration
    );
}

/// The literal Table 2 damping (ζ ≈ 7400 for the smallest pair) at the elastic time step.
/// Analytic answer of the clamped overdamped oscillator (roots λ₁ slow, λ₂ fast of
/// `m s² + c s + k`): the force changes sign at `t* = 2 ln(λ₂/λ₁) / (λ₁ − λ₂)`, at the end
/// of the fast phase, with overlap `δ* ≈ v₀ m / c` and opening speed `e v₀` with
/// `e ≈ m k / c²` (no rebound); after it the clamped force is zero and the overlap decays
/// linearly, `δ(t) = δ* − e v₀ t`, so the surfaces part after `δ* / (e v₀) ≈ c / k`.
#[test]
fn literal_overdamped_contact_does_not_rebound_and_its_overlap_decays_linearly() {
    let c: f64 = 10_480.0; // c_n / sqrt(k_n m_min) for d_min = 0.25 mm
    let m = 0.5; // m_eff of two unit masses
    let dt = 0.044; // 1/50 of the elastic contact time
    let v0 = 1.0; // fast enough that e v0 dt is resolved by the Length format
    let (l1, l2) = (
        (-c + (c * c - 4.0 * m).sqrt()) / (2.0 * m),
        (-c - (c * c - 4.0 * m).sqrt()) / (2.0 * m),
    );
    let ts = 2.0 * (l2 / l1).ln() / (l1 - l2);
    let overlap_star = v0 / (l1 - l2) * ((l1 * ts).exp() - (l2 * ts).exp());
    let e = -v0 / (l1 - l2) * (l1 * (l1 * ts).exp() - l2 * (l2 * ts).exp()) / v0;

    let scene = Scene {
        damping: c,
        dt,
        ..Scene::default()
    };
    // Start just touching: with dt ≫ m/c a step that begins apart penetrates by v0 dt before
    // the dashpot acts (an entry error of the time step, not of the dashpot treatment).
    let touch = 1e-9;
    let mut sim = scene.sim(
        vec![],
        &[[3.0, 5.0, 5.0], [4.0 - touch, 5.0, 5.0]],
        &[[v0 / 2.0, 0.0, 0.0], [-v0 / 2.0, 0.0, 0.0]],
        20.0,
    );
    let overlap = |s: &polypack_host::engine::simulation::Simulation| {
        1.0 - (s.positions[1][0].to_num::<f64>() - s.positions[0][0].to_num::<f64>())
    };
    let speed = |s: &polypack_host::engine::simulation::Simulation| {
        s.velocities[1][0].to_num::<f64>() - s.velocities[0][0].to_num::<f64>()
    };
    sim.run(20).expect("steps");
    let (d0, w0) = (overlap(&sim), speed(&sim));
    assert!(
        (d0 - touch - overlap_star).abs() / overlap_star < 0.01,
        "overlap {d0:e} vs {overlap_star:e}"
    );
    assert!(
        w0 > 0.0 && (w0 / v0 - e).abs() / e < 0.01,
        "restitution {:e} vs {e:e}",
        w0 / v0
    );
    // Half way through the decay.
    let half = (c / 2.0 / dt) as u64;
    sim.run(half).expect("steps");
    let expect = d0 - e * v0 * half as f64 * dt;
    assert!(
        (overlap(&sim) - expect).abs() / expect < 0.01,
        "overlap {:e} vs {expect:e}",
        overlap(&sim)
    );
    // The surfaces part after δ*/(e v0) ≈ c/k.
    let mut steps = 0u64;
    while overlap(&sim) > 0.0 {
        sim.run(100).expect("steps");
        steps += 100;
    }
    let duration = (half + steps + 20) as f64 * dt;
    let expect = overlap_star / (e * v0);
    assert!(
        (duration - expect).abs() / expect < 0.01,
        "duration {duration} vs {expect}"
    );
}

#[test]
fn undamped_energy_error_shrinks_like_dt_squared() {
    // Elastic collisions at a glancing offset, so the contact is not symmetric in time.
    // The error depends on where in a step the contact begins, so average over 32 phases.
    let run = |dt: f64| -> f64 {
        let scene = Scene {
            dt,
            ..Scene::default()
        };
        let v0 = 0.05;
        let mut total = 0.0;
        for phase in 0..32 {
            let x = 4.5 + v0 * dt * phase as f64 / 32.0;
            let mut sim = scene.sim(
                vec![],
                &[[3.0, 5.0, 5.0], [x, 5.3, 5.0]],
                &[[v0, 0.0, 0.0], [0.0, 0.0, 0.0]],
                20.0,
            );
            let ke =
                |s: &polypack_host::engine::simulation::Simulation| s.kinetic_energy(&[1.0], 1.0).0;
            let e0 = ke(&sim);
            sim.run((60.0 / dt) as u64).expect("steps");
            total += (ke(&sim) - e0).abs() / e0;
        }
        total / 32.0
    };
    let (e1, e2) = (run(0.08), run(0.04));
    let order = (e1 / e2).log2();
    assert!(e1 > 1e-9, "the coarse step must show an error: {e1:e}");
    assert!(
        (1.6..2.6).contains(&order),
        "energy errors {e1:e}, {e2:e}: order {order}"
    );
}
