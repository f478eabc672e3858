//! A run of steps on one state: the state is checked once, the positions wrapped once.
//!
//! The force kernel reads speeds and the wall without bounds checks, on the proof that the
//! state was checked ([`crate::step::Checked`]); steps leave positions unwrapped between
//! list builds ([`crate::image`]). A `Stepper` holds the state for its run, so nothing else
//! can change it in between, checks it when made and wraps the positions back into the box
//! when dropped, so the caller only ever sees positions in `[0, L)`.

use crate::classes::ClassMap;
use crate::error::Error;
use crate::fire::{Fire, FireModel, FireReport};
use crate::model::Model;
use crate::state::State;
use crate::step::{check_state, step_checked, Checked, StepReport, Workspace};

/// Steps one state (dynamic steps, FIRE iterations, in any mix) until dropped.
#[derive(Debug)]
pub struct Stepper<'r, 's, 'w, C: ClassMap> {
    model: &'r Model,
    classes: &'r C,
    state: &'r mut State<'s>,
    ws: &'r mut Workspace<'w>,
    checked: Checked,
}

impl<'r, 's, 'w, C: ClassMap> Stepper<'r, 's, 'w, C> {
    /// Checks the state ([`check_state`]) and takes it for a run of steps.
    pub fn new(
        model: &'r Model,
        classes: &'r C,
        state: &'r mut State<'s>,
        ws: &'r mut Workspace<'w>,
    ) -> Result<Self, Error> {
        let checked = check_state(
            model,
            &state.positions[..],
            &state.velocities[..],
            state.wall,
        )?;
        Ok(Stepper {
            model,
            classes,
            state,
            ws,
            checked,
        })
    }

    /// One dynamic step (contact forces, the implicit dashpot, leapfrog: [`mod@crate::step`]).
    /// On error the state is left as it was.
    pub fn step(&mut self) -> Result<StepReport, Error> {
        step_checked(self.model, self.classes, self.state, self.ws, self.checked)
    }

    /// One FIRE relaxation iteration on one thread ([`crate::fire`]). When every body is
    /// within its limit nothing moves and the report says `relaxed` (unless `test` is
    /// false: the restart test steps on anyway). On error the state is left as it was.
    pub fn fire_step(
        &mut self,
        fm: &FireModel,
        fire: &mut Fire,
        test: bool,
    ) -> Result<FireReport, Error> {
        crate::fire::fire_step(
            self.model,
            fm,
            self.classes,
            fire,
            self.state,
            self.ws,
            test,
            self.checked,
        )
    }
}

impl<C: ClassMap> Drop for Stepper<'_, '_, '_, C> {
    fn drop(&mut self) {
        self.ws
            .neighbors
            .wrap_into_box(self.model, &mut self.state.positions[..]);
    }
}
