//! When a packing counts as finished, and the memory of that decision a checkpoint keeps.

/// When a packing counts as finished. Every field is a flag.
///
/// A run first compacts until the KE, ΔΦ and network tests pass for `window` checks in a
/// row. If `settle_drag` or `wall_tol` is set, a settle phase follows: the drag is set to
/// `settle_drag`, and the run stops when all four tests (the three and the wall balance) pass
/// for `window` checks in a row. With both zero the run stops after the compaction phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopCriterion {
    /// Steps between checks.
    pub check_every: u64,
    /// Kinetic energy (particles + wall) below `ke_tol · σzz V`.
    pub ke_tol: f64,
    /// Packing fraction change between two checks below this.
    pub phi_tol: f64,
    /// The contact network counts as stable when the contact-number changes between two
    /// checks (sum over particles of |Δc| / 2) are at most `net_tol · N` ...
    pub net_tol: f64,
    /// ... or when the contact-number distribution P_c moved by at most `pc_tol` between two
    /// checks (total-variation distance: the fraction of particles that would have to change
    /// their contact number). In a large packing weak contacts keep opening and closing long
    /// after the structure is settled (at N = 25,000, ~3.5 % of N per 1000 steps, against
    /// 1 % at N = 3000), but up and down alike, so P_c stands still.
    pub pc_tol: f64,
    /// Consecutive checks that must all pass.
    pub window: u32,
    /// Give up (an error) after this many steps.
    pub max_steps: u64,
    /// Background drag of the settle phase, `γ` times the smallest-pair contact time like
    /// `--drag` (0 leaves the drag as it was).
    pub settle_drag: f64,
    /// Wall balance of the settle phase: the particles' elastic force on the top wall within
    /// `wall_tol` of the load, as a fraction (0 = no wall test).
    pub wall_tol: f64,
}

impl Default for StopCriterion {
    fn default() -> Self {
        StopCriterion {
            check_every: 1000,
            ke_tol: 1e-5,
            phi_tol: 2e-5,
            net_tol: 0.01,
            pc_tol: 5e-3,
            window: 5,
            max_steps: 20_000_000,
            settle_drag: 0.2,
            wall_tol: 0.01,
        }
    }
}

impl StopCriterion {
    /// Refuses settings that could never stop or make no sense.
    pub fn validate(&self) -> Result<(), crate::error::InputError> {
        let bad = |name: &str, v: String, allowed: &str| {
            Err(crate::error::InputError(format!(
                "{name} = {v} is not allowed: must be {allowed}"
            )))
        };
        if self.check_every == 0 {
            return bad("--check-every", "0".into(), "at least 1");
        }
        for (name, v) in [
            ("--ke-tol", self.ke_tol),
            ("--phi-tol", self.phi_tol),
            ("--net-tol", self.net_tol),
            ("--pc-tol", self.pc_tol),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, crate::error::show(v), "a finite number >= 0");
            }
        }
        if self.window == 0 {
            return bad("--window", "0".into(), "at least 1");
        }
        if !(self.settle_drag.is_finite() && (0.0..=10.0).contains(&self.settle_drag)) {
            return bad(
                "--settle-drag",
                crate::error::show(self.settle_drag),
                "in [0, 10] (0 = keep the drag)",
            );
        }
        if !(self.wall_tol.is_finite() && (0.0..1.0).contains(&self.wall_tol)) {
            return bad(
                "--wall-tol",
                crate::error::show(self.wall_tol),
                "in [0, 1) (0 = no wall test)",
            );
        }
        Ok(())
    }

    /// Whether a settle phase follows the compaction.
    pub fn settles(&self) -> bool {
        self.settle_drag > 0.0 || self.wall_tol > 0.0
    }
}

/// Where a run is in the protocol.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Phase {
    /// Compacting under the load until the KE, ΔΦ and network tests pass.
    #[default]
    Compaction,
    /// With the settle drag on, until the wall balance passes as well.
    Settle,
    /// FIRE relaxation at constant stress, until every body is within its force limit.
    Relax,
    /// The restart test of a relaxed packing: from zero velocities, FIRE steps on for a
    /// check interval, and the packing must still be relaxed at its end.
    Verify,
    /// Relaxed, and the restart test passed: finished.
    Relaxed,
}

impl Phase {
    /// The phase's number in a checkpoint.
    pub fn code(self) -> u64 {
        match self {
            Phase::Compaction => 0,
            Phase::Settle => 1,
            Phase::Relax => 2,
            Phase::Verify => 3,
            Phase::Relaxed => 4,
        }
    }

    /// The phase of a checkpoint's number.
    pub fn from_code(code: u64) -> Option<Phase> {
        [
            Phase::Compaction,
            Phase::Settle,
            Phase::Relax,
            Phase::Verify,
            Phase::Relaxed,
        ]
        .into_iter()
        .find(|p| p.code() == code)
    }

    /// How a person calls the stage.
    pub fn stage(self) -> &'static str {
        match self {
            Phase::Compaction => "compaction",
            Phase::Settle => "settling",
            Phase::Relax => "relaxation",
            Phase::Verify => "restart test",
            Phase::Relaxed => "relaxed",
        }
    }
}

/// The stop criterion's memory, saved in checkpoints so a resume decides exactly as an
/// uninterrupted run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Watch {
    /// Consecutive passing checks.
    pub calm: u32,
    /// Packing fraction at the previous check.
    pub prev_phi: f64,
    /// Contact number of each particle at the previous check.
    pub prev_counts: Vec<u16>,
    /// The protocol phase.
    pub phase: Phase,
    /// The step at which the phase began (the restart test ends a check interval after it).
    pub since: u64,
    /// The FIRE relaxation's state (its start value outside the relaxation).
    pub fire: polypack_core::Fire,
}

impl Watch {
    /// Whether the packing is finished under `stop` and `method`. Under the damped method a
    /// packing that finished the compaction under a protocol without a settle phase is not,
    /// if `stop` has one: it goes on to settle.
    pub fn finished(&self, stop: &StopCriterion, method: crate::protocol::Method) -> bool {
        match method {
            crate::protocol::Method::Fire => self.phase == Phase::Relaxed,
            crate::protocol::Method::Damped => {
                self.calm >= stop.window && (self.phase == Phase::Settle || !stop.settles())
            }
        }
    }
}
