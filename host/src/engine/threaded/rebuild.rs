//! The neighbour-list rebuild on several threads: worker 0 bins the particles, every worker
//! searches the partners of the particles of the blocks it takes (the search is nearly all of
//! a build: a whole build on one thread kept the other idle for ~30 ms at 27,000 spheres),
//! and worker 0 puts the blocks' lists together in particle order. A list searched in parts
//! has the same entries as one built whole ([`NeighborList::search`]), so no bit changes.

use super::{Shared, Work, WORKER_PANICKED};
use crate::engine::step_error::StepError;
use polypack_core::{ClassMap, Model, NeighborList};

/// The list of one search block: where each particle's entries start, and the entries.
#[derive(Debug, Clone, Default)]
pub(super) struct Found {
    starts: Vec<u32>,
    /// Room for the entries: its length is a capacity, `starts` says how many are used.
    entries: Vec<u32>,
}

impl Found {
    /// Bytes held.
    pub(super) fn bytes(&self) -> usize {
        4 * (self.starts.len() + self.entries.len())
    }
}

/// Worker `t`'s part of a rebuild, once worker 0 has binned the particles: the lists of the
/// blocks it takes.
pub(super) fn search_phase<C: ClassMap>(
    model: &Model,
    classes: &C,
    sh: &Shared<'_, '_>,
    work: &Work<'_>,
    t: usize,
) -> Result<(), StepError> {
    let list: &NeighborList<'_> = sh.neighbors;
    for b in work.search.taken_by(t) {
        let range = work.kick_blocks[b].clone();
        let mut f = work.found(b)?;
        let f = &mut *f;
        f.starts.resize(range.len() + 1, 0);
        if f.entries.is_empty() {
            // The room the whole list starts with (`Simulation::new`): 8 entries per particle,
            // so a first rebuild searches once.
            f.entries.resize(8 * range.len() + 64, 0);
        }
        let search = |f: &mut Found| {
            list.search(
                model,
                classes,
                sh.positions,
                range.clone(),
                &mut f.starts,
                &mut f.entries,
            )
        };
        let count = search(f);
        if count > f.entries.len() {
            // A quarter more than needed, so a list that grows slowly is not searched twice
            // at every rebuild.
            f.entries.resize(count + count / 4, 0);
            search(f);
        }
    }
    Ok(())
}

/// Worker 0, after every worker's search phase: puts the blocks' lists into the neighbour
/// list, in particle order.
pub(super) fn install(sh: &mut Shared<'_, '_>, work: &Work<'_>) -> Result<(), StepError> {
    let found = (0..work.kick_blocks.len())
        .map(|b| work.found(b))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|_| WORKER_PANICKED)?;
    sh.neighbors
        .install(
            sh.positions,
            found
                .iter()
                .zip(&work.kick_blocks)
                .map(|(f, r)| (r.clone(), &f.starts[..], &f.entries[..])),
        )
        .map_err(StepError::Core)
}
