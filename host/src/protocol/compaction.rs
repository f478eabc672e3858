//! Compaction under constant stress until the packing is at rest and its structure stable,
//! then a settle phase until the top wall carries the load, with checkpoints and progress
//! lines.
//!
//! Why the settle phase: at N = 25,000 the top wall and the packing keep a slow, nearly
//! undamped breathing mode (period ~1000 T) when the compaction tests already pass, and a run
//! stopped there ends with the particles pushing on the wall with 0.7–1.3 times the load.
//! A background drag switched on for the last stretch damps that mode without moving the rest
//! points, and the wall-balance test makes sure it is gone.

use crate::protocol::hooks::Hooks;
use crate::protocol::report::{Detail, Progress};
use crate::protocol::stop::{Phase, StopCriterion, Watch};
use crate::protocol::{Method, RelaxSettings};
use crate::setup::packing::Packing;
use std::fmt;
use std::time::Instant;

/// Why a compaction did not finish.
#[derive(Debug)]
pub enum RunError {
    /// A step failed (the core refused it, or its threads failed).
    Core {
        /// Step at which it happened.
        step: u64,
        /// The error.
        error: crate::engine::step_error::StepError,
    },
    /// The stop criterion was not met within `max_steps`.
    NotConverged {
        /// Steps done.
        steps: u64,
        /// Last packing fraction.
        phi: f64,
        /// Last `KE / σV`.
        ke_ratio: f64,
        /// Last contact changes.
        changes: u64,
    },
    /// Stopped at a check on request (SIGINT or SIGTERM), after writing a checkpoint.
    Interrupted {
        /// Steps done.
        steps: u64,
    },
    /// Writing a checkpoint failed.
    Io(std::io::Error),
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::Core { step, error } => write!(f, "step {step}: {error}"),
            RunError::NotConverged { steps, phi, ke_ratio, changes } => write!(
                f,
                "not converged after {steps} steps (--max-steps): phi {phi:.5}, KE/(sigma V) {ke_ratio:.2e}, contact changes {changes}; the checkpoint is written: rerun with a larger --max-steps to continue, or loosen the stop tolerances"
            ),
            RunError::Interrupted { steps } => write!(
                f,
                "interrupted at step {steps}; the checkpoint is written: rerun the same command to continue"
            ),
            RunError::Io(e) => write!(f, "checkpoint: {e}"),
        }
    }
}

impl std::error::Error for RunError {}

/// Contact number (particle + wall contacts) of every particle, and the wall balance
/// ([`Packing::wall_balance`]).
pub fn contact_numbers(p: &mut Packing) -> Result<(Vec<u16>, f64), polypack_core::Error> {
    let c = p.sim.census()?;
    let counts = c
        .pair_counts
        .iter()
        .zip(&c.wall_counts)
        .map(|(a, b)| a + u16::from(*b))
        .collect();
    Ok((counts, p.wall_balance(&c.totals)))
}

/// Starts the settle phase: its checks count from zero, with its drag on.
fn start_settling(
    p: &mut Packing,
    stop: &StopCriterion,
    watch: &mut Watch,
) -> Result<(), RunError> {
    watch.phase = Phase::Settle;
    watch.calm = 0;
    settle_drag(p, stop)
}

/// Switches the settle phase's drag on, if it has one.
fn settle_drag(p: &mut Packing, stop: &StopCriterion) -> Result<(), RunError> {
    if stop.settle_drag > 0.0 {
        p.set_drag(stop.settle_drag)
            .map_err(|error| RunError::Core {
                step: p.sim.steps,
                error: error.into(),
            })?;
    }
    Ok(())
}

/// `KE / (σ V)` of the current state.
pub fn ke_ratio(p: &Packing) -> f64 {
    let (ke, kw) = p.sim.kinetic_energy(&p.masses, p.wall_mass);
    (ke + kw) / p.stress_volume()
}

/// Compacts until `stop` holds, or, with a `trigger` (the FIRE method), until the top wall
/// carries about the load and Φ has plateaued: the relaxation then starts from rest
/// ([`Phase::Relax`]). `hooks` are called as [`Hooks`] says.
///
/// A run steps in whole check intervals only, and gives up at the last check that does not
/// pass `max_steps`: where a run stops never changes where its checks fall, so a run resumed
/// with a larger `max_steps` gives the bits of one that had it from the start.
pub fn compact(
    p: &mut Packing,
    stop: &StopCriterion,
    trigger: Option<&RelaxSettings>,
    watch: &mut Watch,
    hooks: &mut Hooks<'_>,
) -> Result<(), RunError> {
    let start = Instant::now();
    let start_step = p.sim.steps;
    let mut checks = 0u64;
    // Contact changes at the latest check (the watch already holds its counts).
    let mut last_changes = 0u64;
    let method = if trigger.is_some() {
        Method::Fire
    } else {
        Method::Damped
    };
    if watch.finished(stop, method) || watch.phase != Phase::Compaction && trigger.is_some() {
        // Restored from the checkpoint of a finished packing: it is finished, not one check on.
        return Ok(());
    }
    if watch.calm >= stop.window && trigger.is_none() {
        // Compacted under a protocol without a settle phase: settle now, as a run of this
        // protocol would have from here.
        start_settling(p, stop, watch)?;
    } else if watch.phase == Phase::Settle {
        // Restored in the middle of settling: the drag is not part of the checkpoint.
        settle_drag(p, stop)?;
    }
    let approach = trigger.filter(|t| t.approach_speed > 0.0);
    let cruise_cap = p.spec.wall_speed_cap;
    let approach_cap = approach.map(|t| p.reduced_speed(t.approach_speed));
    if let Some(cap) = approach_cap.filter(|_| approaching(approach, watch, p.phi())) {
        p.set_wall_speed_cap(cap).map_err(|e| scene(p, e))?;
    }
    loop {
        let step = p.sim.steps;
        if step.saturating_add(stop.check_every) > stop.max_steps {
            (hooks.checkpoint)(p, watch).map_err(RunError::Io)?;
            return Err(RunError::NotConverged {
                steps: step,
                phi: p.phi(),
                ke_ratio: ke_ratio(p),
                changes: last_changes,
            });
        }
        p.sim
            .run(stop.check_every)
            .map_err(|error| RunError::Core {
                step: p.sim.steps,
                error,
            })?;
        p.sim.remove_horizontal_drift();
        let (counts, wall_balance) = contact_numbers(p).map_err(|error| RunError::Core {
            step: p.sim.steps,
            error: error.into(),
        })?;
        let phi = p.phi();
        let ke = ke_ratio(p);
        let ch = changes(&watch.prev_counts, &counts);
        let pc_shift = distribution_shift(&watch.prev_counts, &counts);
        last_changes = ch;
        let phi_change = (phi - watch.prev_phi).abs();
        let wall_tested = watch.phase == Phase::Settle && stop.wall_tol > 0.0;
        let passed = [
            ke < stop.ke_tol,
            phi_change < stop.phi_tol,
            (ch as f64) <= stop.net_tol * p.sim.len() as f64 || pc_shift <= stop.pc_tol,
            !wall_tested || (wall_balance - 1.0).abs() <= stop.wall_tol,
        ];
        let ok = passed.iter().all(|&b| b);
        watch.calm = if ok { watch.calm + 1 } else { 0 };
        watch.prev_phi = phi;
        watch.prev_counts = counts;
        checks += 1;
        let elapsed = start.elapsed().as_secs_f64().max(1e-9);
        let triggered = trigger.is_some_and(|t| {
            (wall_balance - 1.0).abs() <= t.trigger_wall
                && phi_change < t.trigger_phi
                && ke < t.trigger_ke
        });
        (hooks.progress)(&Progress {
            alpha: p.alpha,
            seed: p.seed,
            step: p.sim.steps,
            phase: watch.phase,
            approach: watch.since == 0 && wall_balance < APPROACH_END,
            phi,
            ke_ratio: ke,
            fraction: stage_fraction(trigger, stop, watch, phi, phi_change, wall_balance),
            detail: Detail::Dynamic {
                changes: ch,
                pc_shift,
                phi_change,
                wall_balance,
                passed,
                wall_tested,
                calm: (watch.calm, stop.window),
            },
            rate: (p.sim.steps - start_step) as f64 / elapsed,
            threads: p.sim.threads(),
        });
        if triggered {
            start_relaxing(p, watch);
            return Ok(());
        }
        if watch.since == 0 && wall_balance >= APPROACH_END {
            watch.since = p.sim.steps;
        }
        if let Some(fast) = approach_cap {
            let cap = if approaching(approach, watch, phi) {
                fast
            } else {
                cruise_cap
            };
            if cap != p.spec.wall_speed_cap {
                p.set_wall_speed_cap(cap).map_err(|e| scene(p, e))?;
            }
        }
        if watch.finished(stop, method) {
            return Ok(());
        }
        if watch.calm >= stop.window && trigger.is_none() {
            start_settling(p, stop, watch)?;
        }
        hooks.at_check(p, watch, checks)?;
    }
}

/// Whether the approach's speed cap holds for the next check interval: while Φ is below
/// `approach_phi`, or, at 0, until the wall first carries half the load. Decided from the
/// state at a check only, so a resumed run decides as the uninterrupted one did.
fn approaching(approach: Option<&RelaxSettings>, watch: &Watch, phi: f64) -> bool {
    approach.is_some_and(|t| {
        if t.approach_phi > 0.0 {
            phi < t.approach_phi
        } else {
            watch.since == 0
        }
    })
}

/// The approach through the gas ends at the first check at which the top wall carries this
/// fraction of the load (the gas pushed ahead of it carries up to ~0.15 of it on the way).
pub const APPROACH_END: f64 = 0.5;

/// A scene the core refuses mid-run, as a run error.
fn scene(p: &Packing, e: polypack_core::Error) -> RunError {
    RunError::Core {
        step: p.sim.steps,
        error: e.into(),
    }
}

/// The relaxation starts from rest, at the step the compaction ended.
fn start_relaxing(p: &mut Packing, watch: &mut Watch) {
    for v in &mut p.sim.velocities {
        *v = [polypack_core::Speed::ZERO; 3];
    }
    p.sim.wall.vz = polypack_core::Speed::ZERO;
    watch.phase = Phase::Relax;
    watch.since = p.sim.steps;
    watch.fire = polypack_core::Fire::default();
}

/// How far a dynamic stage is: the approach by Φ against a typical jammed 0.64; the FIRE
/// method's compaction by the wall balance and, on a log scale, ΔΦ against the trigger; the
/// damped method's by its calm checks.
fn stage_fraction(
    trigger: Option<&RelaxSettings>,
    stop: &StopCriterion,
    watch: &Watch,
    phi: f64,
    phi_change: f64,
    wall_balance: f64,
) -> f64 {
    if watch.since == 0 && wall_balance < APPROACH_END && watch.phase == Phase::Compaction {
        return (phi / 0.64).clamp(0.0, 1.0);
    }
    match trigger {
        Some(t) => {
            let plateau = ((1e-2 / phi_change.max(1e-300)).ln() / (1e-2 / t.trigger_phi).ln())
                .clamp(0.0, 1.0);
            0.5 * wall_balance.clamp(0.0, 1.0) + 0.5 * plateau
        }
        None => f64::from(watch.calm) / f64::from(stop.window.max(1)),
    }
}

/// Contact-number changes between `prev` and `now` (sum over particles of |Δc| / 2, the
/// `net_tol` measure; all of `now` when they are not the same particles).
pub fn changes(prev: &[u16], now: &[u16]) -> u64 {
    if prev.len() != now.len() {
        return now.len() as u64;
    }
    let d: u64 = prev
        .iter()
        .zip(now)
        .map(|(a, b)| u64::from(a.abs_diff(*b)))
        .sum();
    d.div_ceil(2)
}

/// Total-variation distance between the contact-number distributions of `prev` and `now`
/// (1 when they are not the same particles, as at the first check).
pub fn distribution_shift(prev: &[u16], now: &[u16]) -> f64 {
    if prev.len() != now.len() || now.is_empty() {
        return 1.0;
    }
    let top = prev.iter().chain(now).copied().max().unwrap_or(0) as usize;
    let mut diff = vec![0i64; top + 1];
    for (a, b) in prev.iter().zip(now) {
        diff[usize::from(*a)] -= 1;
        diff[usize::from(*b)] += 1;
    }
    let moved: u64 = diff.iter().map(|d| d.unsigned_abs()).sum();
    moved as f64 / (2.0 * now.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A compaction that passed its tests is finished only under a protocol without a
    /// settle phase; a settle phase that passed is finished.
    #[test]
    fn a_compacted_packing_is_finished_only_without_a_settle_phase() {
        let settles = StopCriterion::default();
        let stops = StopCriterion {
            settle_drag: 0.0,
            wall_tol: 0.0,
            ..settles
        };
        assert!(settles.settles() && !stops.settles());
        let mut w = Watch {
            calm: settles.window,
            ..Watch::default()
        };
        assert!(w.finished(&stops, Method::Damped));
        assert!(!w.finished(&settles, Method::Damped));
        w.phase = Phase::Settle;
        assert!(w.finished(&settles, Method::Damped));
        w.calm -= 1;
        assert!(!w.finished(&settles, Method::Damped) && !w.finished(&stops, Method::Damped));
    }

    /// The settle flags refuse what they cannot mean, naming the flag.
    #[test]
    fn settle_flags_out_of_range_are_refused() {
        for (stop, flag) in [
            (
                StopCriterion {
                    settle_drag: -1.0,
                    ..StopCriterion::default()
                },
                "--settle-drag = -1",
            ),
            (
                StopCriterion {
                    settle_drag: f64::NAN,
                    ..StopCriterion::default()
                },
                "--settle-drag = NaN",
            ),
            (
                StopCriterion {
                    wall_tol: 1.0,
                    ..StopCriterion::default()
                },
                "--wall-tol = 1",
            ),
            (
                StopCriterion {
                    wall_tol: -0.1,
                    ..StopCriterion::default()
                },
                "--wall-tol = -0.1",
            ),
        ] {
            let e = stop.validate().expect_err(flag);
            assert!(e.0.contains(flag), "{} should name {flag}", e.0);
        }
    }

    /// Contacts that move between particles change the network but not its distribution.
    #[test]
    fn flicker_that_cancels_out_leaves_the_distribution_in_place() {
        let prev = [4, 5, 6, 6];
        let swapped = [5, 4, 6, 6];
        assert_eq!(changes(&prev, &swapped), 1);
        assert_eq!(distribution_shift(&prev, &swapped), 0.0);
    }

    /// One particle of four going from 5 to 6 contacts: a quarter of the particles would
    /// have to change, and the shift is exactly that.
    #[test]
    fn a_shifted_particle_counts_as_its_fraction_of_all() {
        let prev = [4, 5, 6, 6];
        let now = [4, 6, 6, 6];
        assert_eq!(distribution_shift(&prev, &now), 0.25);
        // Everything moved from 0 to 12: the distributions are disjoint.
        assert_eq!(distribution_shift(&[0; 3], &[12; 3]), 1.0);
        // No previous check yet.
        assert_eq!(distribution_shift(&[], &now), 1.0);
    }

    #[test]
    fn the_approach_lasts_until_half_the_load_or_while_phi_is_below_its_end() {
        let by_load = RelaxSettings {
            approach_speed: 10.0,
            approach_phi: 0.0,
            ..RelaxSettings::default()
        };
        let by_phi = RelaxSettings {
            approach_phi: 0.5,
            ..by_load
        };
        let before = Watch::default();
        let after = Watch {
            since: 5000,
            ..Watch::default()
        };
        // Until the wall first carries half the load, whatever Φ.
        assert!(approaching(Some(&by_load), &before, 0.6));
        assert!(!approaching(Some(&by_load), &after, 0.3));
        // While Φ < approach_phi, whatever the wall carried.
        assert!(approaching(Some(&by_phi), &after, 0.49));
        assert!(!approaching(Some(&by_phi), &before, 0.5));
        // No approach speed: no approach.
        assert!(!approaching(None, &before, 0.3));
    }
}
