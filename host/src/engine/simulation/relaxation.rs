//! FIRE relaxation iterations of a [`Simulation`] (the core's [`polypack_core::fire`]), in
//! the same storage order and with the same buffer growth as its dynamic steps.
//!
//! The iterations run on the packing's threads, as its dynamic steps do: their sums are
//! exact integers, so the bits are those of one thread (`engine::threaded::fire_phases`). A
//! failed iteration leaves the state as it was, and is done again on one thread, which meets
//! the error a one-thread run meets.

use super::Simulation;
use crate::engine::step_error::StepError;
use crate::engine::storage_order::Direction;
use polypack_core::{
    accumulate_forces, check_state, ClassMap, Fire, FireModel, FireSums, NeighborBuffers,
    NeighborList, PerParticle, SliceSums, State, Stepper, Uniform, Workspace,
};

/// How a call of [`Simulation::relax`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RelaxOutcome {
    /// Iterations done (each counts as a step).
    pub iterations: u64,
    /// It stopped because every body was within its limit (the state did not move then).
    pub relaxed: bool,
    /// The sums of the last state looked at.
    pub sums: FireSums,
}

/// How far a state is from relaxed: each body's net force over its limit, the largest.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Residuals {
    /// The largest `|F_i| / limit_i` over the particles.
    pub particles: f64,
    /// The top wall's `|F_contact − load| / limit`.
    pub wall: f64,
}

impl Residuals {
    /// The larger of the two: relaxed at ≤ 1.
    pub fn worst(&self) -> f64 {
        self.particles.max(self.wall)
    }
}

impl Simulation {
    /// The residuals of the current state under `fm` (a force evaluation; nothing moves).
    pub fn residuals(&mut self, fm: &FireModel) -> Result<Residuals, StepError> {
        self.reorder(Direction::Gather);
        let r = with_classes!(self, classes => self.residuals_with(classes, fm));
        self.reorder(Direction::Scatter);
        r.map_err(|e| StepError::Core(self.error_by_id(e)))
    }

    fn residuals_with<C: ClassMap>(
        &mut self,
        classes: &C,
        fm: &FireModel,
    ) -> Result<Residuals, polypack_core::Error> {
        let n = self.len();
        loop {
            let mut neighbors = resumed_list!(self);
            let built = neighbors.ensure(&self.model, classes, &mut self.positions[..]);
            let checked = check_state(
                &self.model,
                &self.positions[..],
                &self.velocities[..],
                &self.wall,
            );
            let forces = built.and(checked).and_then(|checked| {
                self.forces[..n].fill([0; 3]);
                accumulate_forces(
                    &self.model,
                    classes,
                    &self.positions[..],
                    &self.velocities[..],
                    &self.wall,
                    checked,
                    &neighbors,
                    {
                        let mut all = Some(0..n);
                        move || all.take()
                    },
                    &mut SliceSums {
                        forces: &mut self.forces[..n],
                        damp: &mut [],
                    },
                )
            });
            self.list_state = neighbors.state();
            match forces {
                Ok((contact, _)) => {
                    let raw = |f: i64| f as f64;
                    let mut worst = 0f64;
                    for (i, f) in self.forces[..n].iter().enumerate() {
                        let limit = raw(fm.force_limit(classes.class_of(i)).to_bits()).max(1.0);
                        let norm = f.iter().map(|&x| raw(x).powi(2)).sum::<f64>().sqrt();
                        worst = worst.max(norm / limit);
                    }
                    let net = raw(contact) - raw(self.model.wall_load().to_bits());
                    return Ok(Residuals {
                        particles: worst,
                        wall: net.abs() / raw(fm.wall_limit().to_bits()).max(1.0),
                    });
                }
                Err(e) if self.grow(&e) => continue,
                Err(e) => return Err(e),
            }
        }
    }

    /// Runs up to `n` FIRE iterations, or until every body is within its limit when `test`
    /// (the restart test steps on without it). Each iteration counts as a step.
    pub fn relax(
        &mut self,
        fm: &FireModel,
        fire: &mut Fire,
        n: u64,
        test: bool,
    ) -> Result<RelaxOutcome, StepError> {
        self.follow_share();
        self.reorder(Direction::Gather);
        let mut outcome = Ok(RelaxOutcome::default());
        while let Ok(done) = outcome {
            if done.iterations >= n || done.relaxed {
                break;
            }
            if self.steps >= self.next_sort {
                self.sort();
            }
            let k = (n - done.iterations).min(self.next_sort - self.steps);
            outcome = self.relax_stored(fm, fire, k, test).map(|o| RelaxOutcome {
                iterations: done.iterations + o.iterations,
                ..o
            });
        }
        self.reorder(Direction::Scatter);
        outcome.map_err(|e| match e {
            StepError::Core(e) => StepError::Core(self.error_by_id(e)),
            other => other,
        })
    }

    fn relax_stored(
        &mut self,
        fm: &FireModel,
        fire: &mut Fire,
        n: u64,
        test: bool,
    ) -> Result<RelaxOutcome, StepError> {
        with_classes!(self, classes => self.relax_with(classes, fm, fire, n, test))
    }

    fn relax_with<C: ClassMap + Sync>(
        &mut self,
        classes: &C,
        fm: &FireModel,
        fire: &mut Fire,
        n: u64,
        test: bool,
    ) -> Result<RelaxOutcome, StepError> {
        let mut outcome = RelaxOutcome::default();
        while outcome.iterations < n {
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
                let mut threaded = Ok(());
                if let Some(engine) = &mut self.engine {
                    let mut parts =
                        crate::engine::threaded::Parts::of(&mut state, &mut ws.neighbors);
                    let (k, result) = engine.relax(
                        &self.model,
                        classes,
                        fm,
                        fire,
                        &mut parts,
                        n - outcome.iterations,
                        test,
                    );
                    outcome.iterations += k;
                    self.steps += k;
                    match result {
                        Ok(report) => {
                            outcome.sums = report.sums;
                            outcome.relaxed = report.relaxed;
                        }
                        // The one-thread iteration below meets the core's error itself.
                        Err(StepError::Core(_)) => {}
                        Err(e) => threaded = Err(e),
                    }
                }
                if let Err(e) = threaded {
                    self.list_state = ws.neighbors.state();
                    return Err(e);
                }
                if outcome.relaxed || outcome.iterations >= n {
                    self.list_state = ws.neighbors.state();
                    return Ok(outcome);
                }
                let r = Stepper::new(&self.model, classes, &mut state, &mut ws).and_then(
                    |mut stepper| {
                        while outcome.iterations < n {
                            let report = stepper.fire_step(fm, fire, test)?;
                            outcome.sums = report.sums;
                            if report.relaxed {
                                outcome.relaxed = true;
                                break;
                            }
                            outcome.iterations += 1;
                            self.steps += 1;
                        }
                        Ok(())
                    },
                );
                self.list_state = ws.neighbors.state();
                r
            };
            match result {
                Ok(()) => return Ok(outcome),
                Err(e) if self.grow(&e) => continue,
                Err(e) => return Err(StepError::Core(e)),
            }
        }
        Ok(outcome)
    }
}
