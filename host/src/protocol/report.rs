//! What a packing reports at each check: a short line a person can read (stage, a bar of the
//! stage's progress, the state), and the full detail of every stop test for logs and
//! `--verbose`.

use crate::protocol::stop::Phase;
use std::fmt;

/// The stop tests of a check, by stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Detail {
    /// A dynamic check (compaction or settling).
    Dynamic {
        /// Contact-number changes since the previous check.
        changes: u64,
        /// Total-variation distance of P_c from the previous check.
        pc_shift: f64,
        /// |ΔΦ| since the previous check.
        phi_change: f64,
        /// Elastic force on the top wall over the load.
        wall_balance: f64,
        /// Which of the four tests passed: KE, ΔΦ, contact network, wall balance (always
        /// passed when it is not tested).
        passed: [bool; 4],
        /// Whether the wall balance is tested at this check.
        wall_tested: bool,
        /// Passing checks in a row, and how many are needed.
        calm: (u32, u32),
    },
    /// A relaxation check.
    Relax {
        /// The largest particle force over its limit (relaxed at ≤ 1).
        residual: f64,
        /// The top wall's net force over its limit.
        wall_residual: f64,
        /// Bodies above their limit.
        over: u64,
        /// The time step over the compaction's.
        dt_scale: f64,
    },
}

/// One progress report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Size ratio.
    pub alpha: f64,
    /// Placement seed (a sweep over seeds runs several packings of one α at once).
    pub seed: u64,
    /// Steps so far.
    pub step: u64,
    /// The protocol phase.
    pub phase: Phase,
    /// Before the top wall first carries half the load (the approach through the gas).
    pub approach: bool,
    /// Packing fraction.
    pub phi: f64,
    /// `KE / (σzz V)`.
    pub ke_ratio: f64,
    /// How far the current stage is, in [0, 1] (its bar).
    pub fraction: f64,
    /// The stop tests.
    pub detail: Detail,
    /// Steps per second of this run.
    pub rate: f64,
    /// Threads the packing steps on now.
    pub threads: usize,
}

impl Progress {
    /// The stage's name.
    pub fn stage(&self) -> &'static str {
        if self.approach && self.phase == Phase::Compaction {
            "approach"
        } else {
            self.phase.stage()
        }
    }

    /// The short line: at most `width` characters, with a bar of `bar` cells and the ETA of
    /// the stage (`None` while unknown).
    pub fn short(&self, width: usize, bar: usize, eta: Option<f64>) -> String {
        let filled = ((self.fraction.clamp(0.0, 1.0) * bar as f64).round() as usize).min(bar);
        let cells = format!("{}{}", "#".repeat(filled), "-".repeat(bar - filled));
        let state = match self.detail {
            Detail::Dynamic { wall_balance, .. } => {
                format!("phi {:.4} wall/load {:.3}", self.phi, wall_balance)
            }
            Detail::Relax { residual, .. } => {
                format!("phi {:.5} force/limit {:.2e}", self.phi, residual)
            }
        };
        let eta = eta.map_or_else(|| "ETA ?".to_string(), |s| format!("ETA {}", clock(s)));
        let line = format!(
            "a{} s{} {:<12} [{cells}] {eta} step {} {state}",
            self.alpha,
            self.seed,
            self.stage(),
            self.step
        );
        line.chars().take(width).collect()
    }
}

/// `s` seconds as `1h02m`, `3m05s` or `42s`.
fn clock(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    match s {
        0..60 => format!("{s}s"),
        60..3600 => format!("{}m{:02}s", s / 60, s % 60),
        _ => format!("{}h{:02}m", s / 3600, (s % 3600) / 60),
    }
}

impl fmt::Display for Progress {
    /// The full line: every stop test with its value and whether it passed.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mark = |ok: bool| if ok { "ok" } else { "no" };
        write!(
            f,
            "alpha {} seed {} {} step {} phi {:.5} KE/(sigma V) {:.2e}",
            self.alpha,
            self.seed,
            self.stage(),
            self.step,
            self.phi,
            self.ke_ratio
        )?;
        match self.detail {
            Detail::Dynamic {
                changes,
                pc_shift,
                phi_change,
                wall_balance,
                passed,
                wall_tested,
                calm,
            } => write!(
                f,
                " [{}] dphi {:.1e} [{}] contact changes {} P_c shift {:.1e} [{}] wall/load {:.4} [{}] calm {}/{}",
                mark(passed[0]),
                phi_change,
                mark(passed[1]),
                changes,
                pc_shift,
                mark(passed[2]),
                wall_balance,
                if wall_tested { mark(passed[3]) } else { "-" },
                calm.0,
                calm.1
            )?,
            Detail::Relax {
                residual,
                wall_residual,
                over,
                dt_scale,
            } => write!(
                f,
                " max force/limit {residual:.3e} wall {wall_residual:.3e} over limit {over} dt/dt0 {dt_scale:.2}"
            )?,
        }
        write!(
            f,
            " {:.0} steps/s on {} thread{}",
            self.rate,
            self.threads,
            if self.threads == 1 { "" } else { "s" }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn relaxing() -> Progress {
        Progress {
            alpha: 3.0,
            seed: 12,
            step: 123_456,
            phase: Phase::Relax,
            approach: false,
            phi: 0.66321,
            ke_ratio: 1e-9,
            fraction: 0.5,
            detail: Detail::Relax {
                residual: 12.5,
                wall_residual: 0.5,
                over: 40,
                dt_scale: 9.2,
            },
            rate: 5000.0,
            threads: 1,
        }
    }

    /// The short line fits the width it is given and names the stage, the bar and the ETA.
    #[test]
    fn the_short_line_fits_the_terminal() {
        let p = relaxing();
        let line = p.short(80, 20, Some(125.0));
        assert!(line.chars().count() <= 80, "{line}");
        assert!(line.contains("relaxation") && line.contains("[##########----------]"));
        assert!(line.contains("ETA 2m05s"), "{line}");
        assert_eq!(p.short(30, 20, None).chars().count(), 30);
        assert_eq!(clock(7300.0), "2h01m");
    }

    /// The full line carries every test's value.
    #[test]
    fn the_full_line_names_every_test() {
        let line = relaxing().to_string();
        for part in ["max force/limit 1.250e1", "over limit 40", "dt/dt0 9.20"] {
            assert!(line.contains(part), "{line} lacks {part}");
        }
    }
}
