//! What the GPU engine and an ensemble member share, written once: both hand out compressive
//! steps from batches run ahead on the device, keep the step handed out last, and read the
//! state back only when asked. [`Batched`] is what each does its own way (one scene's batches
//! on its own, or in lockstep with the other members of a pack); the [`Engine`] impl over it
//! is the one both run.

use std::sync::Arc;

use super::readback::StepResult;
use crate::base::device::GpuContext;
use crate::base::error::Result;
use crate::engine::{restored, to_f64, Engine};
use crate::model::records::{AnyState, Event, Row};
use crate::model::setup::Setup;
use crate::model::state::State;

/// A GPU engine's own part: where its batches come from and where its state lives.
pub trait Batched {
    /// The engine's description (`gpu f32 …`).
    fn label(&self) -> String;
    /// The last compressive step of the run: batches stop there.
    fn set_last(&mut self, last: u64);
    /// Compressive step `cs`'s result: from the batch run ahead, else from the next batch
    /// (run, or waited for).
    fn next_step(&mut self, setup: &Setup, cs: u64) -> Result<StepResult>;
    /// Whether results of a batch run ahead still wait to be handed out (the buffers then hold
    /// a later state than the step handed out last).
    fn queued(&self) -> bool;
    /// Time steps run so far (those of batches run ahead included).
    fn time_steps(&self) -> u64;
    /// The whole state, read back.
    fn read_state(&self) -> Result<State<f32>>;
    /// Its elements and bonds.
    fn sizes(&self) -> (usize, usize);
    /// Writes `state` as the state after `time_steps` time steps, dropping what was run ahead.
    fn write_state(&mut self, state: &State<f32>, time_steps: u64);
    /// The device it runs on.
    fn device(&self) -> Arc<GpuContext>;
    /// The step handed out last.
    fn current(&self) -> Option<&StepResult>;
    fn set_current(&mut self, step: Option<StepResult>);
    /// The loading has ended (an ensemble member leaves the lockstep).
    fn leave(&mut self) {}
}

impl<B: Batched> Engine for B {
    fn describe(&self) -> String {
        self.label()
    }

    fn set_horizon(&mut self, last: u64) {
        self.set_last(last);
    }

    fn compressive_step(&mut self, setup: &Setup, cs: u64, events: &mut Vec<Event>) -> Result<()> {
        let d = self.next_step(setup, cs)?;
        events.extend_from_slice(&d.events);
        self.set_current(Some(d));
        Ok(())
    }

    fn measure(&mut self, _setup: &Setup, _cs: u64) -> Row {
        self.current()
            .expect("measure after a compressive step")
            .row
    }

    fn state_f64(&mut self) -> State<f64> {
        self.read_state()
            .map(|s| to_f64(&s))
            .expect("GPU state readback")
    }

    fn guard(&mut self, setup: &Setup, cs: u64) -> Result<()> {
        self.current()
            .expect("guard after a compressive step")
            .guard(setup, cs, || self.read_state())
    }

    fn can_save(&mut self) -> bool {
        // The buffers hold the state of the step just handed out only once its batch is used up.
        self.current().is_some() && !self.queued()
    }

    fn saved_state(&mut self) -> Option<Result<(AnyState, u64)>> {
        self.can_save().then(|| {
            self.read_state()
                .map(|s| (AnyState::F32(s), self.time_steps()))
        })
    }

    fn restore(
        &mut self,
        _setup: &Setup,
        cs: u64,
        time_steps: u64,
        state: &AnyState,
    ) -> Result<()> {
        let (elements, bonds) = self.sizes();
        let st = restored::<f32>(state, elements, bonds, cs, &self.label())?;
        self.write_state(&st, time_steps);
        self.set_current(None);
        Ok(())
    }

    fn finish(&mut self) {
        self.leave();
    }

    fn gpu_context(&self) -> Option<Arc<GpuContext>> {
        Some(self.device())
    }
}
