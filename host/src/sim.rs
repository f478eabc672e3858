//! An owning simulation: the core's state and scratch buffers in `Vec`s, grown on demand
//! when the core reports a buffer too small (the core fails before touching the state, so a
//! retry is exact).

use polypack_core::contacts::{count_contacts, Contact, ContactTotals};
use polypack_core::error::{Buffer, Error};
use polypack_core::{
    ClassMap, Length, ListState, Model, NeighborBuffers, NeighborList, PerParticle, Speed, State,
    StepReport, TopWall, Uniform, Workspace,
};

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
    scratch: Vec<crate::parallel::Scratch>,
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
            scratch: Vec::new(),
        }
    }

    /// Threads the step runs on.
    pub fn threads(&self) -> usize {
        self.scratch.len().max(1)
    }

    /// Steps on `threads` threads from now on (1: the core's single-threaded step). The
    /// results are the same bits for any number.
    pub fn set_threads(&mut self, threads: usize) {
        let t = threads.max(1);
        self.scratch = if t > 1 {
            vec![crate::parallel::Scratch::default(); t]
        } else {
            Vec::new()
        };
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

    /// Bytes held per particle by state, scratch and neighbour structures.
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
                + self.list.len());
        b as f64 / n
    }

    /// Forces a neighbour-list rebuild at the next step (after editing positions).
    pub fn invalidate(&mut self) {
        self.list_state = ListState::default();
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
    pub fn run(&mut self, n: u64) -> Result<StepReport, Error> {
        if self.classes.is_empty() {
            self.run_with(&Uniform, n)
        } else {
            let classes = std::mem::take(&mut self.classes);
            let r = self.run_with(&PerParticle(&classes), n);
            self.classes = classes;
            r
        }
    }

    fn run_with<C: ClassMap + Sync>(&mut self, classes: &C, n: u64) -> Result<StepReport, Error> {
        let mut report = StepReport::default();
        let mut done = 0;
        while done < n {
            let result = {
                let mut state = State {
                    positions: &mut self.positions,
                    velocities: &mut self.velocities,
                    wall: &mut self.wall,
                };
                let neighbors = NeighborList::resume(
                    NeighborBuffers {
                        cell_start: &mut self.cell_start,
                        cell_items: &mut self.cell_items,
                        cell_of: &mut self.cell_of,
                        list_start: &mut self.list_start,
                        list: &mut self.list,
                        reference: &mut self.reference,
                    },
                    self.list_state,
                );
                let mut ws = Workspace {
                    forces: &mut self.forces,
                    damp: &mut self.damp,
                    neighbors,
                };
                let mut r = Ok(report);
                if self.scratch.len() > 1 {
                    let mut parts = crate::parallel::Parts {
                        positions: &mut *state.positions,
                        velocities: &mut *state.velocities,
                        wall: &mut *state.wall,
                        neighbors: &mut ws.neighbors,
                        scratch: &mut self.scratch,
                    };
                    let (k, result) =
                        crate::parallel::run(&self.model, classes, &mut parts, n - done);
                    done += k;
                    self.steps += k;
                    match result {
                        Ok(rep) => report = rep,
                        Err(e) => r = Err(e),
                    }
                }
                while done < n && r.is_ok() {
                    match polypack_core::step(&self.model, classes, &mut state, &mut ws) {
                        Ok(rep) => {
                            report = rep;
                            done += 1;
                            self.steps += 1;
                        }
                        Err(e) => {
                            r = Err(e);
                            break;
                        }
                    }
                }
                self.list_state = ws.neighbors.state();
                r
            };
            match result {
                Ok(_) => {}
                Err(e) if self.grow(&e) => continue,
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

    /// Contact census of the current configuration.
    pub fn census(&mut self) -> Result<Census, Error> {
        let classes = std::mem::take(&mut self.classes);
        let r = if classes.is_empty() {
            self.census_with(&Uniform)
        } else {
            self.census_with(&PerParticle(&classes))
        };
        self.classes = classes;
        r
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
            let mut neighbors = NeighborList::resume(
                NeighborBuffers {
                    cell_start: &mut self.cell_start,
                    cell_items: &mut self.cell_items,
                    cell_of: &mut self.cell_of,
                    list_start: &mut self.list_start,
                    list: &mut self.list,
                    reference: &mut self.reference,
                },
                self.list_state,
            );
            let built = neighbors.ensure(&self.model, classes, &self.positions);
            self.list_state = neighbors.state();
            match built {
                Ok(_) => {}
                Err(e) if self.grow(&e) => continue,
                Err(e) => return Err(e),
            }
            let neighbors = NeighborList::resume(
                NeighborBuffers {
                    cell_start: &mut self.cell_start,
                    cell_items: &mut self.cell_items,
                    cell_of: &mut self.cell_of,
                    list_start: &mut self.list_start,
                    list: &mut self.list,
                    reference: &mut self.reference,
                },
                self.list_state,
            );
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
        if self.classes.is_empty() {
            polypack_core::drift::remove_horizontal_drift(
                &self.model,
                &Uniform,
                &mut self.velocities,
            );
        } else {
            polypack_core::drift::remove_horizontal_drift(
                &self.model,
                &PerParticle(&self.classes),
                &mut self.velocities,
            );
        }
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
