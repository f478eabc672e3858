//! FIRE 2.0 relaxation (Bitzek et al. 2006; Guénolé et al. 2020) to a static packing, in exact
//! integer arithmetic.
//!
//! The particles and the top wall are the degrees of freedom; the wall's force is its contact
//! force minus the load, so the rest point is a packing at the applied stress. One iteration,
//! from positions `x`, velocities `v` and the forces `F(x)`:
//! 1. `P = Σ F·v`, `ΣF²`, `Σv²` over the particles, and the wall's own `P_w = F_w v_w`:
//!    exact integer sums, so any split of the particles gives the same bits.
//! 2. `P > 0`: after [`N_DELAY`] such iterations in a row, `dt ← min(1.1 dt, dt_max)` and
//!    `α ← 0.99 α`. `P ≤ 0`: `dt ← max(dt / 2, dt_min)` (not during the first [`N_DELAY`]
//!    iterations), `α ← α_start`, `x ← x − dt v / 2`, `v ← 0` for the particles.
//! 3. Semi-implicit Euler: `v ← v + dt F / m`; if `P > 0`, `v ← (1 − α) v + α |v| F / |F|`
//!    (`|v|`, `|F|` from step 1, `|v|/|F|` by an exact integer square root); `x ← x + dt v`.
//!    The wall takes the same `dt` without mixing, and steps back half a step and stops when
//!    its own `P_w ≤ 0` ([`WallPower::Own`]).
//!
//! Why the wall has its own power test: the wall rests on every particle of the top layer, so
//! its force is a sum over ~N^(2/3) contacts and its oscillation on them can carry as much
//! power as all particles together. In the global sum of FIRE 2.0 ([`WallPower::Shared`]) its
//! uphill half-periods then turn `P` negative and stop every particle: in a 25,000-sphere
//! packing 35 times per 1000 iterations, holding `dt` at 3–5× dt0 against its 9.2×, so the
//! packing froze far from balance. Stopping the wall alone removes that coupling; the rest
//! point is the same.
//!
//! `dt` and `α` live on integer ladders (`dt = dt0 · s`, `s` in Q32.32 grown by `s + s/10`
//! and halved by a shift; `α` in Q.32 shrunk by `α · 99 / 100`), so a run is the same bits on
//! any machine and resumes exactly from the [`Fire`] state a checkpoint keeps.
//!
//! The stop test is per body and exact: every particle's `|F_i|` at most its class's limit
//! and the wall's `|F_contact − load|` at most its own, compared as integers.

mod drift;
mod kick;
mod mix_bounds;
mod moves;
mod sums;

pub use drift::{drift_particles, drift_wall};
pub use kick::{kick_particles, kick_wall};
pub use moves::{decide, decide_moves, FireMove};
pub use sums::{particle_sums, wall_sums, FireSums};

use crate::classes::ClassMap;
use crate::error::{Body, Error};
use crate::model::{Model, MAX_CLASSES};
use crate::state::State;
use crate::step::KICK_SHIFT;
use crate::units::{Force, Ratio, KICK_FRAC};

/// Iterations with `P > 0` before `dt` may grow, and at the start before it may shrink.
pub const N_DELAY: u32 = 20;
/// `α` right after a start or a `P ≤ 0` iteration, Q.32 (0.25).
pub const ALPHA_START: u32 = 1 << 30;
/// Fractional bits of the `dt` scale and of `α`.
const SCALE_FRAC: u32 = 32;
/// The smallest `dt` scale, `dt_min = dt0 / 50` (Q32.32).
const SCALE_MIN: u64 = (1 << SCALE_FRAC) / 50;

/// How the top wall takes part in the power test of step 2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WallPower {
    /// The wall has its own test: it stops alone when `F_w v_w ≤ 0`, and the particles' `P`
    /// and norms leave it out.
    #[default]
    Own,
    /// The wall is one more body of the global `P` and of both norms (FIRE 2.0 as published).
    Shared,
}

/// What a relaxation needs besides the [`Model`]: its step ceiling, the masses it moves with
/// and its stop limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FireSpec<'a> {
    /// The largest `dt`, as a multiple of the model's `dt` (at least 1; FIRE's own `P ≤ 0`
    /// test guards stability above the leapfrog bound, but the caller should keep it below).
    pub dt_max: Ratio,
    /// The mass each class moves with, in units of the smallest (empty: the model's own). The
    /// rest points do not depend on the masses, only the path does.
    pub masses: &'a [Ratio],
    /// Per class, the largest `|F_i|` of a relaxed particle.
    pub force_limits: &'a [Force],
    /// The largest `|F_contact − load|` of a relaxed top wall.
    pub wall_limit: Force,
    /// How the wall takes part in the power test.
    pub wall_power: WallPower,
}

/// Derived tables of a [`FireSpec`].
#[derive(Debug, Clone)]
pub struct FireModel {
    /// `dt0 / m` per class, raw Q.60.
    kick: [i64; MAX_CLASSES],
    /// `dt0 / M_wall`, raw Q.60.
    wall_kick: i64,
    /// Force limits per class, raw.
    limit: [i64; MAX_CLASSES],
    /// Their squares.
    limit2: [u128; MAX_CLASSES],
    /// The wall's force limit, raw.
    wall_limit: i64,
    /// The largest `dt` scale, Q32.32.
    scale_max: u64,
    /// How the wall takes part in the power test.
    wall_power: WallPower,
    /// Whether the sums of step 1 run on the IFMA lanes (the model's kernel when built: the
    /// same bits either way).
    lanes: bool,
}

impl FireModel {
    /// The force limit of class `c`'s particles.
    pub fn force_limit(&self, c: usize) -> Force {
        Force::from_bits(self.limit.get(c).copied().unwrap_or(0))
    }

    /// The top wall's force limit.
    pub fn wall_limit(&self) -> Force {
        Force::from_bits(self.wall_limit)
    }

    /// `dt / dt0` of a relaxation in state `fire`.
    pub fn dt_scale(fire: &Fire) -> Ratio {
        Ratio::from_bits(fire.scale as i64)
    }

    /// Checks `spec` against `model` (undamped, no drag: a relaxation has neither) and derives
    /// its tables.
    pub fn new(model: &Model, spec: &FireSpec<'_>) -> Result<FireModel, Error> {
        let invalid = |name, allowed| Err(Error::InvalidParameter { name, allowed });
        if model.damped() || model.drag_dt != 0 {
            return invalid("damping", "zero in a relaxation (no dashpot and no drag)");
        }
        if spec.dt_max < Ratio::ONE || spec.dt_max > Ratio::from_num(1000) {
            return invalid("fire_dt_max", "in [1, 1000] times the model's dt");
        }
        let classes = model.classes();
        if spec.force_limits.len() != classes {
            return invalid("force_limits", "one per class");
        }
        if !spec.masses.is_empty() && spec.masses.len() != classes {
            return invalid("masses", "one per class, or none");
        }
        let mut kick = model.kick;
        for (c, m) in spec.masses.iter().enumerate() {
            if *m <= Ratio::ZERO {
                return invalid("masses", "positive");
            }
            // dt0 / m with dt0 Q32.32 and m Q32.32: Q.60 after the shift.
            let q = ((model.dt as i128) << KICK_FRAC) / m.to_bits() as i128;
            kick[c] = i64::try_from(q).map_err(|_| Error::Overflow {
                quantity: "kick factor",
                body: Body::Scene,
            })?;
        }
        let mut limit = [0i64; MAX_CLASSES];
        let mut limit2 = [0u128; MAX_CLASSES];
        for (c, f) in spec.force_limits.iter().enumerate() {
            if *f < Force::ZERO {
                return invalid("force_limits", "non-negative");
            }
            limit[c] = f.to_bits();
            let b = f.to_bits().unsigned_abs() as u128;
            limit2[c] = b * b;
        }
        if spec.wall_limit < Force::ZERO {
            return invalid("wall_limit", "non-negative");
        }
        Ok(FireModel {
            kick,
            wall_kick: model.wall_kick,
            limit,
            limit2,
            wall_limit: spec.wall_limit.to_bits(),
            scale_max: spec.dt_max.to_bits() as u64,
            wall_power: spec.wall_power,
            lanes: model.lanes,
        })
    }
}

/// The state of a relaxation besides positions and velocities; a checkpoint keeps it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fire {
    /// `dt / dt0`, raw Q32.32.
    pub scale: u64,
    /// The mixing factor `α`, raw Q.32.
    pub alpha: u32,
    /// Iterations with `P > 0` in a row.
    pub positive: u32,
    /// Iterations since the start (saturating): the start's delay is counted in them.
    pub iterations: u64,
}

impl Default for Fire {
    /// A fresh start: `dt = dt0`, `α = α_start`.
    fn default() -> Self {
        Fire {
            scale: 1 << SCALE_FRAC,
            alpha: ALPHA_START,
            positive: 0,
            iterations: 0,
        }
    }
}

impl Fire {
    /// Whether `self` is a state a relaxation can be in (a checkpoint's fields are checked
    /// with it): the scale on its ladder's range and `α` at most `α_start`.
    pub fn is_valid(&self, fm: &FireModel) -> bool {
        (SCALE_MIN..=fm.scale_max.max(1 << SCALE_FRAC)).contains(&self.scale)
            && self.alpha <= ALPHA_START
    }
}

/// What a relaxation iteration found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FireReport {
    /// The neighbour list was rebuilt first.
    pub rebuilt: bool,
    /// The sums of this iteration's state (before it moved).
    pub sums: FireSums,
    /// Every body was within its limit: the state was left as it was.
    pub relaxed: bool,
}

/// One relaxation iteration on one thread of a checked state ([`crate::Stepper::fire_step`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn fire_step<C: ClassMap>(
    model: &Model,
    fm: &FireModel,
    classes: &C,
    fire: &mut Fire,
    state: &mut State<'_>,
    ws: &mut crate::step::Workspace<'_>,
    test: bool,
    checked: crate::step::Checked,
) -> Result<FireReport, Error> {
    let (rebuilt, contact, _) =
        crate::step::forces_on_one_thread(model, classes, state, ws, checked)?;
    let n = state.positions.len();
    let net = contact
        .checked_sub(model.wall_load)
        .ok_or(Error::Overflow {
            quantity: "wall force",
            body: Body::TopWall,
        })?;
    let particles = particle_sums(fm, classes, 0, &ws.forces[..n], state.velocities)?;
    let wall = wall_sums(fm, state.wall, net)?;
    let sums = particles.plus(wall)?;
    if test && sums.over == 0 {
        return Ok(FireReport {
            rebuilt,
            sums,
            relaxed: true,
        });
    }
    let mut next = *fire;
    let (mv, wall_mv) = decide_moves(fm, &mut next, &particles, &wall, &sums);
    kick_particles(
        model,
        fm,
        &mv,
        classes,
        0,
        &mut ws.forces[..n],
        state.velocities,
    )?;
    let vw = kick_wall(model, fm, &wall_mv, state.wall, net)?;
    if drift_particles(
        model,
        &mv,
        &ws.forces[..n],
        state.velocities,
        state.positions,
        ws.neighbors.reference(),
    ) {
        ws.neighbors.invalidate();
    }
    drift_wall(model, &wall_mv, state.wall, vw);
    *fire = next;
    Ok(FireReport {
        rebuilt,
        sums,
        relaxed: false,
    })
}
