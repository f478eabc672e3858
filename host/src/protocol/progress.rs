//! Progress of long runs on stderr: a live line per packing on a terminal (indicatif) with
//! its stage, a bar of the stage's progress and the stage's ETA, cut to the terminal's width;
//! the full line of every check (each stop test with its value) in logs, pipes and batch jobs,
//! and above the live lines with `--verbose`; nothing with `--quiet`.

use crate::protocol::Progress;
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::Instant;

/// Cells of a live line's bar.
const BAR: usize = 20;

/// How much progress a run shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Verbosity {
    /// Nothing.
    Quiet,
    /// A live line per packing on a terminal, full lines otherwise.
    #[default]
    Normal,
    /// The live lines and, above them, every check's full line.
    Verbose,
}

/// Where progress goes.
#[derive(Debug, Clone)]
pub struct Reporter {
    /// `None`: quiet. `Some(None)`: plain lines. `Some(Some(m))`: live lines.
    sink: Option<Option<MultiProgress>>,
    verbose: bool,
}

impl Reporter {
    /// Live lines if stderr is a terminal, plain lines if not, nothing if quiet.
    pub fn new(verbosity: Verbosity) -> Reporter {
        let sink = if verbosity == Verbosity::Quiet {
            None
        } else if std::io::stderr().is_terminal() {
            Some(Some(MultiProgress::with_draw_target(
                ProgressDrawTarget::stderr(),
            )))
        } else {
            Some(None)
        };
        Reporter {
            sink,
            verbose: verbosity == Verbosity::Verbose,
        }
    }

    /// A one-off message (above the live lines on a terminal).
    pub fn note(&self, msg: &str) {
        match &self.sink {
            None => {}
            Some(None) => eprintln!("{msg}"),
            Some(Some(m)) => {
                let _ = m.println(msg);
            }
        }
    }

    /// The progress of one packing.
    pub fn packing(&self) -> PackingProgress {
        let bar = match &self.sink {
            Some(Some(m)) => {
                let bar = m.add(ProgressBar::new_spinner());
                // `wide_msg` cuts the line to the terminal's width.
                let style = ProgressStyle::with_template("{wide_msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner());
                bar.set_style(style);
                Some((bar, m.clone()))
            }
            _ => None,
        };
        PackingProgress {
            bar,
            lines: matches!(self.sink, Some(None)),
            verbose: self.verbose,
            stage: Mutex::new(None),
        }
    }
}

/// Where the current stage began: its name, the time and its fraction then.
type StageStart = (&'static str, Instant, f64);

/// Progress of one packing.
#[derive(Debug)]
pub struct PackingProgress {
    bar: Option<(ProgressBar, MultiProgress)>,
    lines: bool,
    verbose: bool,
    stage: Mutex<Option<StageStart>>,
}

impl PackingProgress {
    /// Reports a check.
    pub fn update(&self, pr: &Progress) {
        if let Some((bar, multi)) = &self.bar {
            let eta = self.eta(pr);
            bar.set_message(pr.short(usize::MAX, BAR, eta));
            if self.verbose {
                let _ = multi.println(pr.to_string());
            }
        } else if self.lines {
            eprintln!("{pr}");
        }
    }

    /// Seconds to the end of the stage, extrapolated from its progress since it began.
    fn eta(&self, pr: &Progress) -> Option<f64> {
        let mut stage = self.stage.lock().ok()?;
        let now = Instant::now();
        match *stage {
            Some((name, since, f0)) if name == pr.stage() => {
                stage_eta(now.duration_since(since).as_secs_f64(), f0, pr.fraction)
            }
            _ => {
                *stage = Some((pr.stage(), now, pr.fraction));
                None
            }
        }
    }
}

/// The time left of a stage that went from `f0` to `f` in `elapsed` seconds, if it moved.
fn stage_eta(elapsed: f64, f0: f64, f: f64) -> Option<f64> {
    (f > f0 && elapsed > 0.0).then(|| elapsed * (1.0 - f).max(0.0) / (f - f0))
}

impl Drop for PackingProgress {
    fn drop(&mut self) {
        if let Some((bar, _)) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stage a quarter done after 10 s of going from 0 has 30 s left; one that has not
    /// moved has no estimate.
    #[test]
    fn the_eta_extrapolates_the_stage() {
        assert_eq!(stage_eta(10.0, 0.0, 0.25), Some(30.0));
        assert_eq!(stage_eta(10.0, 0.5, 0.5), None);
        assert_eq!(stage_eta(10.0, 0.5, 1.0), Some(0.0));
    }
}
