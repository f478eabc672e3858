//! What a run calls back to at its checks: checkpoints, progress and the interrupt test.

use crate::protocol::report::Progress;
use crate::protocol::stop::Watch;
use crate::setup::packing::Packing;

/// The callbacks of a run. `checkpoint` is called every `checkpoint_every` checks (0 =
/// never on that account), when the run gives up at its step limit and when `interrupted`
/// says so at a check; `progress` at every check.
pub struct Hooks<'a> {
    /// Checks between regular checkpoints (0 = only at the limit and on interrupts).
    pub checkpoint_every: u64,
    /// Writes a checkpoint of the packing and its watch.
    pub checkpoint: &'a mut dyn FnMut(&Packing, &Watch) -> std::io::Result<()>,
    /// Reports a check.
    pub progress: &'a mut dyn FnMut(&Progress),
    /// Whether the run is asked to stop (SIGINT, SIGTERM).
    pub interrupted: &'a dyn Fn() -> bool,
}

impl std::fmt::Debug for Hooks<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Hooks")
            .field("checkpoint_every", &self.checkpoint_every)
            .finish_non_exhaustive()
    }
}

impl Hooks<'_> {
    /// Writes a checkpoint at the `checks`-th check if one is due then, or if the run is
    /// interrupted (then the run stops: `Err(Interrupted)`).
    pub fn at_check(
        &mut self,
        p: &Packing,
        watch: &Watch,
        checks: u64,
    ) -> Result<(), crate::protocol::RunError> {
        use crate::protocol::RunError;
        if (self.interrupted)() {
            (self.checkpoint)(p, watch).map_err(RunError::Io)?;
            return Err(RunError::Interrupted { steps: p.sim.steps });
        }
        if self.checkpoint_every > 0 && checks.is_multiple_of(self.checkpoint_every) {
            (self.checkpoint)(p, watch).map_err(RunError::Io)?;
        }
        Ok(())
    }
}
