//! Why a step of the host's simulation failed: the core refused it, or the threads that step
//! it in parallel failed (which the core, with no threads of its own, has no word for).

use std::fmt;

/// A failed step.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StepError {
    /// The core refused the step (overflow, blow-up, excessive overlap, ...).
    Core(polypack_core::Error),
    /// A worker thread of the threaded step panicked.
    WorkerPanicked,
    /// The worker threads could not be started.
    ThreadsNotStarted(String),
}

impl From<polypack_core::Error> for StepError {
    fn from(e: polypack_core::Error) -> Self {
        StepError::Core(e)
    }
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepError::Core(e) => e.fmt(f),
            StepError::WorkerPanicked => {
                f.write_str("a worker thread of the threaded step failed (a bug: please report it)")
            }
            StepError::ThreadsNotStarted(why) => write!(
                f,
                "the worker threads could not be started ({why}); try fewer --threads"
            ),
        }
    }
}

impl std::error::Error for StepError {}
