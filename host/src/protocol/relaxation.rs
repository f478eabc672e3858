//! A packing from start to finish: the compaction, then the end its method asks for. Under
//! FIRE that is the relaxation at constant stress and its restart test.
//!
//! The relaxation steps in whole check intervals counted from the step it began at, removing
//! a horizontal drift after each (a change of frame: no force moves), so where a run stops or
//! resumes never changes where its intervals fall. A relaxed state (every body within its
//! limit, tested at every iteration) ends the interval early and starts the restart test:
//! velocities zero, FIRE afresh, a check interval of iterations without the test, then the
//! test once more. A state that is only balanced by a hair (a saddle) moves off in that
//! interval and relaxes on; a packing that passes is finished, and its census is taken there.

use crate::protocol::compaction::{compact, ke_ratio, RunError};
use crate::protocol::hooks::Hooks;
use crate::protocol::report::{Detail, Progress};
use crate::protocol::stop::{Phase, StopCriterion, Watch};
use crate::protocol::{Method, RelaxSettings};
use crate::setup::packing::Packing;
use polypack_core::{FireModel, Speed};
use std::time::Instant;

/// Steps a packing to its end under `relax`'s method: as [`compact`] for the damped method;
/// for FIRE, the compaction until the trigger, then the relaxation and its restart test.
/// `hooks` are called as [`Hooks`] says.
pub fn pack(
    p: &mut Packing,
    stop: &StopCriterion,
    relax: &RelaxSettings,
    watch: &mut Watch,
    hooks: &mut Hooks<'_>,
) -> Result<(), RunError> {
    if relax.method == Method::Damped {
        return compact(p, stop, None, watch, hooks);
    }
    compact(p, stop, Some(relax), watch, hooks)?;
    if watch.phase == Phase::Relaxed {
        return Ok(());
    }
    let core = |p: &Packing, error: crate::engine::step_error::StepError| RunError::Core {
        step: p.sim.steps,
        error,
    };
    let masses = relax.masses.of(&p.reduced.diameters);
    let fm = p
        .start_relaxation(relax.tol, relax.dt_max, &masses, relax.wall_power)
        .map_err(|e| core(p, e.into()))?;
    if !watch.fire.is_valid(&fm) {
        // A checkpoint's FIRE state is checked against the scene it is resumed in.
        watch.fire = polypack_core::Fire::default();
    }
    let start = Instant::now();
    let start_step = p.sim.steps;
    let first = p.sim.residuals(&fm).map_err(|e| core(p, e))?.worst();
    let mut checks = 0u64;
    loop {
        let step = p.sim.steps;
        let every = stop.check_every;
        let (n, test) = match watch.phase {
            Phase::Verify if step >= watch.since + every => (1, true),
            Phase::Verify => (watch.since + every - step, false),
            _ => (every - (step - watch.since) % every, true),
        };
        if step.saturating_add(n) > stop.max_steps {
            (hooks.checkpoint)(p, watch).map_err(RunError::Io)?;
            return Err(RunError::NotConverged {
                steps: step,
                phi: p.phi(),
                ke_ratio: ke_ratio(p),
                changes: 0,
            });
        }
        let out = p
            .sim
            .relax(&fm, &mut watch.fire, n, test)
            .map_err(|e| core(p, e))?;
        let verified = watch.phase == Phase::Verify && test;
        if out.relaxed {
            watch.phase = if verified {
                Phase::Relaxed
            } else {
                start_verify(p, watch);
                Phase::Verify
            };
        } else if verified {
            // Something grew back: relax on from here.
            watch.phase = Phase::Relax;
            watch.since = p.sim.steps;
        }
        p.sim.remove_horizontal_drift();
        let residuals = p.sim.residuals(&fm).map_err(|e| core(p, e))?;
        checks += 1;
        let elapsed = start.elapsed().as_secs_f64().max(1e-9);
        (hooks.progress)(&Progress {
            alpha: p.alpha,
            seed: p.seed,
            step: p.sim.steps,
            phase: watch.phase,
            approach: false,
            phi: p.phi(),
            ke_ratio: ke_ratio(p),
            fraction: relax_fraction(watch, first, residuals.worst(), every, p.sim.steps),
            detail: Detail::Relax {
                residual: residuals.particles,
                wall_residual: residuals.wall,
                over: out.sums.over,
                dt_scale: FireModel::dt_scale(&watch.fire).to_num::<f64>(),
            },
            rate: (p.sim.steps - start_step) as f64 / elapsed,
            threads: p.sim.threads(),
        });
        if watch.phase == Phase::Relaxed {
            return Ok(());
        }
        hooks.at_check(p, watch, checks)?;
    }
}

/// The restart test begins: from rest, FIRE afresh.
fn start_verify(p: &mut Packing, watch: &mut Watch) {
    for v in &mut p.sim.velocities {
        *v = [Speed::ZERO; 3];
    }
    p.sim.wall.vz = Speed::ZERO;
    watch.since = p.sim.steps;
    watch.fire = polypack_core::Fire::default();
}

/// The relaxation's progress: the residual on a log scale from where it began to the limit;
/// the restart test's by its steps.
fn relax_fraction(watch: &Watch, first: f64, now: f64, every: u64, step: u64) -> f64 {
    match watch.phase {
        Phase::Verify => (step - watch.since) as f64 / every.max(1) as f64,
        Phase::Relaxed => 1.0,
        _ if first <= 1.0 => 1.0,
        _ => (first.ln() - now.max(1.0).ln()) / first.ln(),
    }
    .clamp(0.0, 1.0)
}
