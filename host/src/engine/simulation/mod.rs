//! An owning simulation: the core's state and scratch buffers in `Vec`s, grown on demand
//! when the core reports a buffer too small (the core fails before touching the state, so a
//! retry is exact).
//!
//! Between calls the particles are in their own order (index = id). While they step they are
//! stored in a spatial order (see [`crate::engine::storage_order`]), kept with the neighbour list
//! between calls and refreshed every [`SORT_EVERY`] steps; every call that steps or counts
//! puts them into it on entry and back on exit.

/// The neighbour list of a simulation's buffers, resumed in its saved state. A macro, not a
/// method: it borrows the list's fields only, so the caller may still use the others.
macro_rules! resumed_list {
    ($sim:expr) => {
        NeighborList::resume(
            NeighborBuffers {
                cell_start: &mut $sim.cell_start,
                cell_items: &mut $sim.cell_items,
                cell_of: &mut $sim.cell_of,
                list_start: &mut $sim.list_start,
                list: &mut $sim.list,
                reference: &mut $sim.reference,
                ids: &$sim.order,
            },
            $sim.list_state,
        )
    };
}

/// `$body` with `$classes` bound to the simulation's class map: [`Uniform`] when every
/// particle is of class 0, else the per-particle classes (taken out of the simulation for the
/// call, so `$body` may borrow it mutably). A macro, so `$body` is monomorphised for each map.
macro_rules! with_classes {
    ($sim:expr, $classes:ident => $body:expr) => {{
        let owned = std::mem::take(&mut $sim.classes);
        let r = if owned.is_empty() {
            let $classes = &Uniform;
            $body
        } else {
            let $classes = &PerParticle(&owned);
            $body
        };
        $sim.classes = owned;
        r
    }};
}

mod relaxation;

use crate::engine::step_error::StepError;
use crate::engine::storage_order::{permute, spatial_order, Direction, SORT_EVERY};
use crate::engine::threaded::thread_share::ThreadShare;
use polypack_core::contacts::{count_contacts, Contact, ContactTotals};
use polypack_core::error::{Body, Buffer, Error};
use polypack_core::{
    ClassMap, ContactPartner, Length, ListState, Model, NeighborBuffers, NeighborList, PerParticle,
    Speed, State, StepReport, Stepper, TopWall, Uniform, Workspace,
};
pub use relaxation::{RelaxOutcome, Residuals};
use std::sync::Arc;

/// All buffers of one packing.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// Derived model tables.
    pub model: Model,
    /// Class of each particle; empty when monodisperse (the core then uses [`Uniform`]).
    pub classes: Vec<u8>,
    /// Particle centres.
    pub positions: Vec<[Length; 3]>,
    /// Particle velocities.
    pub velocities: Vec<[Speed; 3]>,
    /// The top wall.
    pub wall: TopWall,
    /// Steps taken.
    pub steps: u64,
    forces: Vec<[i64; 3]>,
    damp: Vec<i64>,
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    cell_of: Vec<u32>,
    list_start: Vec<u32>,
    list: Vec<u32>,
    reference: Vec<[Length; 3]>,
    list_state: ListState,
    /// The threaded step, when stepping on more than one thread.
    engine: Option<crate::engine::threaded::Engine>,
    /// Threads shared with other packings, followed at every `run` call.
    share: Option<Arc<ThreadShare>>,
    /// The id of the particle at each storage place (empty before the first sort: the
    /// identity). The neighbour buffers index particles by storage place.
    order: Vec<u32>,
    /// Step at which the storage order is refreshed next.
    next_sort: u64,
}

/// Per-particle contact numbers and the contact list of a configuration.
#[derive(Debug, Clone, Default)]
pub struct Census {
    /// Particle–particle contacts of each particle.
    pub pair_counts: Vec<u16>,
    /// Wall contacts of each particle.
    pub wall_counts: Vec<u8>,
    /// Every contact, in particle order.
    pub contacts: Vec<Contact>,
    /// Totals.
    pub totals: ContactTotals,
}

impl Simulation {
    /// A simulation of `positions` (velocities zero) with the given classes (empty if the
    /// model has a single class).
    pub fn new(model: Model, classes: Vec<u8>, positions: Vec<[Length; 3]>, wall: TopWall) -> Self {
        let n = positions.len();
        let damp = if model.damped() {
            vec![0; n]
        } else {
            Vec::new()
        };
        Simulation {
            model,
            classes,
            velocities: vec![[Speed::ZERO; 3]; n],
            wall,
            steps: 0,
            forces: vec![[0; 3]; n],
            damp,
            cell_start: Vec::new(),
            cell_items: vec![0; n],
            cell_of: vec![0; n],
            list_start: vec![0; n + 1],
            list: vec![0; 8 * n + 64],
            reference: vec![[Length::ZERO; 3]; n],
            positions,
            list_state: ListState::default(),
            engine: None,
            share: None,
            order: Vec::new(),
            next_sort: 0,
        }
    }

    /// Threads the step runs on.
    pub fn threads(&self) -> usize {
        self.engine.as_ref().map_or(1, |e| e.threads())
    }

    /// Steps on `threads` threads from now on (1: the core's single-threaded step), no longer
    /// following a thread share. The results are the same bits for any number.
    pub fn set_threads(&mut self, threads: usize) {
        self.share = None;
        self.use_threads(threads);
    }

    fn use_threads(&mut self, threads: usize) {
        let t = threads.max(1);
        self.engine = (t > 1).then(|| crate::engine::threaded::Engine::new(t));
    }

    /// Steps on this packing's part of `share` from now on, and at every later `run` call
    /// on its part then (see `engine::threaded::thread_share`), until [`Simulation::set_threads`].
    pub(crate) fn share_threads(&mut self, share: Arc<ThreadShare>) {
        self.use_threads(share.per_packing());
        self.share = Some(share);
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Entries of the current neighbour list (a half list: each pair once).
    pub fn neighbor_entries(&self) -> usize {
        self.list_start.last().map_or(0, |&e| e as usize)
    }

    /// Neighbour-list builds so far.
    pub fn builds(&self) -> u64 {
        self.list_state.builds()
    }

    /// Bytes held per particle by state, scratch and neighbour structures (the threaded
    /// step's buffers included).
    pub fn bytes_per_particle(&self) -> f64 {
        let n = self.len().max(1) as f64;
        let b = self.classes.len()
            + 24 * (self.positions.len()
                + self.velocities.len()
                + self.reference.len()
                + self.forces.len())
            + 8 * self.damp.len()
            + 4 * (self.cell_start.len()
                + self.cell_items.len()
                + self.cell_of.len()
                + self.list_start.len()
                + self.list.len()
                + self.order.len())
            + self.engine.as_ref().map_or(0, |e| e.bytes());
        b as f64 / n
    }

    /// Forces a neighbour-list rebuild at the next step (after editing positions).
    pub fn invalidate(&mut self) {
        self.list_state.invalidate();
    }

    fn grow(&mut self, err: &Error) -> bool {
        match *err {
            Error::BufferTooSmall {
                buffer: Buffer::NeighborList,
                needed,
                ..
            } => {
                self.list.resize(needed + needed / 4 + 64, 0);
                true
            }
            Error::BufferTooSmall {
                buffer: Buffer::GridCells,
                needed,
                ..
            } => {
                self.cell_start.resize(needed + needed / 4 + 16, 0);
                true
            }
            _ => false,
        }
    }

    /// Runs up to `n` steps, stopping at the first error. Returns the last report.
    pub fn run(&mut self, n: u64) -> Result<StepReport, StepError> {
        self.follow_share();
        self.reorder(Direction::Gather);
        let mut report = Ok(StepReport::default());
        let mut done = 0;
        while done < n {
            if self.steps >= self.next_sort {
                self.sort();
            }
            let k = (n - done).min(self.next_sort - self.steps);
            report = self.run_stored(k);
            if report.is_err() {
                break;
            }
            done += k;
        }
        self.reorder(Direction::Scatter);
        match report {
            Ok(r) => Ok(r),
            Err(e) => Err(self.error_in_id_order(e)),
        }
    }

    /// Takes this packing's current part of its thread share, if it follows one.
    pub(super) fn follow_share(&mut self) {
        if let Some(threads) = self.share.as_ref().map(|s| s.per_packing()) {
            if threads != self.threads() {
                self.use_threads(threads);
            }
        }
    }

    /// Up to `n` steps in the current storage order.
    fn run_stored(&mut self, n: u64) -> Result<StepReport, StepError> {
        with_classes!(self, classes => self.run_with(classes, n))
    }

    /// The error of the failed step, `e` in storage order, as the step meets it with the
    /// particles in id order: which of several faults a step meets first depends on the
    /// order, and the storage order on when the particles were last sorted (a run resumed from
    /// a checkpoint sorts at other steps), so the failing step is replayed in id order (the
    /// state is left as it was). Every thread count then reports the fault of the lowest
    /// particle id.
    fn error_in_id_order(&mut self, e: StepError) -> StepError {
        let by_id = match e {
            StepError::Core(e) => StepError::Core(self.error_by_id(e)),
            other => return other,
        };
        let saved = (self.positions.clone(), self.velocities.clone(), self.wall);
        let steps = self.steps;
        self.order.clear();
        self.next_sort = steps;
        self.invalidate();
        let replay = self.run_stored(1);
        (self.positions, self.velocities, self.wall) = saved;
        self.steps = steps;
        self.invalidate();
        replay.err().unwrap_or(by_id)
    }

    /// Puts the particles into storage order (`Gather`) or back into their own order
    /// (`Scatter`).
    fn reorder(&mut self, direction: Direction) {
        if !self.order.is_empty() {
            let order = std::mem::take(&mut self.order);
            self.permute(&order, direction);
            self.order = order;
        }
    }

    /// Reorders every per-particle array of the state by `perm`; the force buffer, idle
    /// between steps, lends its space.
    fn permute(&mut self, perm: &[u32], how: Direction) {
        let bits = |x: [Length; 3]| x.map(|c| c.to_bits());
        let length = |b: [i64; 3]| b.map(Length::from_bits);
        permute(
            &mut self.positions,
            perm,
            how,
            &mut self.forces,
            bits,
            length,
        );
        let bits = |x: [Speed; 3]| x.map(|c| c.to_bits());
        let speed = |b: [i64; 3]| b.map(Speed::from_bits);
        permute(
            &mut self.velocities,
            perm,
            how,
            &mut self.forces,
            bits,
            speed,
        );
        if !self.classes.is_empty() {
            let mut scratch = vec![0u8; self.classes.len()];
            permute(&mut self.classes, perm, how, &mut scratch, |c| c, |c| c);
        }
    }

    /// Re-sorts the stored particles (in storage order) into the spatial order of their
    /// current positions; the neighbour list is rebuilt at the next step.
    fn sort(&mut self) {
        let perm = spatial_order(&self.model, &self.positions);
        self.permute(&perm, Direction::Gather);
        self.order = if self.order.is_empty() {
            perm
        } else {
            perm.iter().map(|&p| self.order[p as usize]).collect()
        };
        self.next_sort = self.steps + SORT_EVERY;
        self.invalidate();
    }

    /// The id of the particle at storage place `k`.
    fn id(&self, k: usize) -> usize {
        self.order.get(k).map_or(k, |&id| id as usize)
    }

    /// `e` with storage places replaced by particle ids.
    fn error_by_id(&self, e: Error) -> Error {
        let body = |b: Body| match b {
            Body::Particle(k) => Body::Particle(self.id(k)),
            other => other,
        };
        match e {
            Error::Overflow { quantity, body: b } => Error::Overflow {
                quantity,
                body: body(b),
            },
            Error::BlowUp {
                body: b,
                speed_bits,
                limit_bits,
            } => Error::BlowUp {
                body: body(b),
                speed_bits,
                limit_bits,
            },
            Error::ExcessiveOverlap { i, with } => Error::ExcessiveOverlap {
                i: self.id(i),
                with: body(with),
            },
            Error::OutOfBox { body: b, axis } => Error::OutOfBox {
                body: body(b),
                axis,
            },
            other => other,
        }
    }

    fn run_with<C: ClassMap + Sync>(
        &mut self,
        classes: &C,
        n: u64,
    ) -> Result<StepReport, StepError> {
        let mut report = StepReport::default();
        let mut done = 0;
        while done < n {
            let result = {
                let mut state = State {
                    positions: &mut self.positions,
                    velocities: &mut self.velocities,
                    wall: &mut self.wall,
                };
                let neighbors = resumed_list!(self);
                let mut ws = Workspace {
                    forces: &mut self.forces,
                    damp: &mut self.damp,
                    neighbors,
                };
                let mut r = Ok(report);
                if let Some(engine) = &mut self.engine {
                    let mut parts =
                        crate::engine::threaded::Parts::of(&mut state, &mut ws.neighbors);
                    let (k, result) = engine.run(&self.model, classes, &mut parts, n - done);
                    done += k;
                    self.steps += k;
                    match result {
                        Ok(rep) => report = rep,
                        Err(e) => r = Err(e),
                    }
                }
                if done < n && r.is_ok() {
                    match Stepper::new(&self.model, classes, &mut state, &mut ws) {
                        Ok(mut stepper) => {
                            while done < n {
                                match stepper.step() {
                                    Ok(rep) => {
                                        report = rep;
                                        done += 1;
                                        self.steps += 1;
                                    }
                                    Err(e) => {
                                        r = Err(StepError::Core(e));
                                        break;
                                    }
                                }
                            }
                        }
                        Err(e) => r = Err(StepError::Core(e)),
                    }
                }
                self.list_state = ws.neighbors.state();
                r
            };
            match result {
                Ok(_) => {}
                Err(StepError::Core(e)) if self.grow(&e) => continue,
                Err(e) => return Err(e),
            }
        }
        Ok(report)
    }

    /// Rebuilds the neighbour list now (bins and the Verlet list), whatever its state.
    pub fn rebuild_neighbors(&mut self) -> Result<(), Error> {
        self.invalidate();
        self.census().map(|_| ())
    }

    /// Contact census of the current configuration, by particle id; contacts sorted by
    /// particle, then partner.
    pub fn census(&mut self) -> Result<Census, Error> {
        self.reorder(Direction::Gather);
        let r = with_classes!(self, classes => self.census_with(classes));
        self.reorder(Direction::Scatter);
        let mut census = r.map_err(|e| self.error_by_id(e))?;
        if !self.order.is_empty() {
            let mut scratch = vec![0u16; self.len()];
            let back = Direction::Scatter;
            permute(
                &mut census.pair_counts,
                &self.order,
                back,
                &mut scratch,
                |c| c,
                |c| c,
            );
            let (into, narrow) = (u16::from, |c: u16| c as u8);
            permute(
                &mut census.wall_counts,
                &self.order,
                back,
                &mut scratch,
                into,
                narrow,
            );
            for c in &mut census.contacts {
                c.i = self.order[c.i as usize];
                if let ContactPartner::Particle(j) = &mut c.partner {
                    *j = self.order[*j as usize];
                }
            }
        }
        census.contacts.sort_unstable_by_key(|c| (c.i, c.partner));
        Ok(census)
    }

    fn census_with<C: ClassMap>(&mut self, classes: &C) -> Result<Census, Error> {
        let n = self.len();
        let mut census = Census {
            pair_counts: vec![0; n],
            wall_counts: vec![0; n],
            contacts: vec![],
            totals: ContactTotals::default(),
        };
        loop {
            let mut neighbors = resumed_list!(self);
            let built = neighbors.ensure(&self.model, classes, &mut self.positions[..]);
            self.list_state = neighbors.state();
            match built {
                Ok(_) => {}
                Err(e) if self.grow(&e) => continue,
                Err(e) => return Err(e),
            }
            let neighbors = resumed_list!(self);
            let r = count_contacts(
                &self.model,
                classes,
                &self.positions,
                self.wall.z,
                &neighbors,
                &mut census.pair_counts,
                &mut census.wall_counts,
                Some(&mut census.contacts),
            );
            match r {
                Ok(t) => {
                    census.totals = t;
                    return Ok(census);
                }
                Err(Error::BufferTooSmall {
                    buffer: Buffer::Contacts,
                    needed,
                    ..
                }) => {
                    census.contacts = vec![
                        Contact {
                            i: 0,
                            partner: polypack_core::ContactPartner::BottomWall,
                            overlap: Length::ZERO
                        };
                        needed
                    ];
                }
                Err(e) => return Err(e),
            }
        }
    }

    /// Removes a uniform horizontal drift (see [`mod@polypack_core::drift`]).
    pub fn remove_horizontal_drift(&mut self) {
        with_classes!(self, classes => polypack_core::drift::remove_horizontal_drift(
            &self.model,
            classes,
            &mut self.velocities,
        ));
    }

    /// Class of particle `i`.
    pub fn class_of(&self, i: usize) -> usize {
        self.classes.get(i).map_or(0, |&c| c as usize)
    }

    /// Kinetic energy in reduced units (`m_min d_min² / T²`), particles and wall apart.
    pub fn kinetic_energy(&self, masses: &[f64], wall_mass: f64) -> (f64, f64) {
        let mut ke = 0.0;
        for (i, v) in self.velocities.iter().enumerate() {
            let m = masses[self.class_of(i)];
            ke += 0.5 * m * v.iter().map(|c| c.to_num::<f64>().powi(2)).sum::<f64>();
        }
        let vw = self.wall.vz.to_num::<f64>();
        (ke, 0.5 * wall_mass * vw * vw)
    }
}
