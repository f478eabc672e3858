//! Progress of long runs on stderr: a live line per packing on a terminal (indicatif), plain
//! lines otherwise (logs, pipes, batch jobs), nothing with `--quiet`.

use crate::protocol::Progress;
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// Where progress goes.
#[derive(Debug, Clone)]
pub struct Reporter {
    /// `None`: quiet. `Some(None)`: plain lines. `Some(Some(m))`: live bars.
    sink: Option<Option<MultiProgress>>,
}

impl Reporter {
    /// Live bars if stderr is a terminal, plain lines if not, nothing if `quiet`.
    pub fn new(quiet: bool) -> Reporter {
        let sink = if quiet {
            None
        } else if std::io::stderr().is_terminal() {
            Some(Some(MultiProgress::with_draw_target(
                ProgressDrawTarget::stderr(),
            )))
        } else {
            Some(None)
        };
        Reporter { sink }
    }

    /// A one-off message (above the bars on a terminal).
    pub fn note(&self, msg: &str) {
        match &self.sink {
            None => {}
            Some(None) => eprintln!("{msg}"),
            Some(Some(m)) => {
                let _ = m.println(msg);
            }
        }
    }

    /// The progress of one packing that may take up to `max_steps` steps.
    pub fn packing(&self, max_steps: u64) -> PackingProgress {
        let bar = match &self.sink {
            Some(Some(m)) => {
                let bar = m.add(ProgressBar::new(max_steps));
                // The message carries the line (with its ETA bound); the bar adds liveness.
                let style = ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner());
                bar.set_style(style);
                Some(bar)
            }
            _ => None,
        };
        PackingProgress {
            bar,
            lines: matches!(self.sink, Some(None)),
        }
    }
}

/// Progress of one packing.
#[derive(Debug)]
pub struct PackingProgress {
    bar: Option<ProgressBar>,
    lines: bool,
}

impl PackingProgress {
    /// Reports a check.
    pub fn update(&self, pr: &Progress) {
        if let Some(bar) = &self.bar {
            bar.set_position(pr.step);
            bar.set_message(pr.to_string());
        } else if self.lines {
            eprintln!("{pr}");
        }
    }
}

impl Drop for PackingProgress {
    fn drop(&mut self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
