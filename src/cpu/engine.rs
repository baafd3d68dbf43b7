//! The CPU reference engine: the twins of the WGSL kernels ([`crate::cpu::step`]) stepping a scene
//! in float64 or float32, on one thread or a team.

use crate::base::error::Result;
use crate::base::real::Real;
use crate::cpu::step::TwinTeam;
use crate::engine::{check_state, log_events, restored, step_ctx, to_f64, Engine};
use crate::model::measure;
use crate::model::records::StepCounts;
use crate::model::records::{AnyState, Event, Row};
use crate::model::setup::Setup;
use crate::model::state::{Model, State};

/// The CPU reference backend in precision `T`.
pub struct CpuEngine<T: Real> {
    pub model: Model<T>,
    pub state: State<T>,
    pub exec: TwinTeam,
    /// Time steps done.
    pub steps: u64,
}

impl<T: Real> CpuEngine<T> {
    pub fn new(setup: &Setup, threads: usize) -> CpuEngine<T> {
        let model = setup.model::<T>();
        let state = setup.initial_state(&model);
        CpuEngine {
            model,
            state,
            exec: TwinTeam::new(threads),
            steps: 0,
        }
    }

    /// Runs the substeps of compressive step `cs`, logging events.
    pub fn advance(&mut self, setup: &Setup, cs: u64, events: &mut Vec<Event>) {
        let first = self.steps;
        let disp = setup.wall_disp(cs);
        let ctx = |s: u32| step_ctx::<T>(setup, cs, s).1;
        let substeps = setup.scene.loading.substeps;
        let mut log = |s: u32, counts: StepCounts, st: &mut State<T>| {
            log_events(setup, st, first + s as u64 + 1, disp, counts, events)
        };
        self.exec.run_steps(
            &self.model,
            &setup.switches,
            &mut self.state,
            substeps,
            &ctx,
            &mut log,
        );
        self.steps += substeps as u64;
    }
}

impl<T: Real> Engine for CpuEngine<T> {
    fn describe(&self) -> String {
        format!(
            "cpu {} ×{} thread{}",
            T::NAME,
            self.exec.threads(),
            if self.exec.threads() == 1 { "" } else { "s" }
        )
    }

    fn compressive_step(&mut self, setup: &Setup, cs: u64, events: &mut Vec<Event>) -> Result<()> {
        self.advance(setup, cs, events);
        Ok(())
    }

    fn measure(&mut self, setup: &Setup, cs: u64) -> Row {
        measure::measure(setup, &self.state, cs)
    }

    fn state_f64(&mut self) -> State<f64> {
        to_f64(&self.state)
    }

    fn bond_normal_forces(&mut self, bonds: &[usize]) -> Option<Vec<f64>> {
        Some(
            bonds
                .iter()
                .map(|&b| self.state.bond[b].fn_.to_f64())
                .collect(),
        )
    }

    fn guard(&mut self, setup: &Setup, cs: u64) -> Result<()> {
        check_state(setup, &self.state, cs)
    }

    fn saved_state(&mut self) -> Option<Result<(AnyState, u64)>> {
        Some(Ok((AnyState::of(&self.state), self.steps)))
    }

    fn restore(
        &mut self,
        _setup: &Setup,
        cs: u64,
        time_steps: u64,
        state: &AnyState,
    ) -> Result<()> {
        let on = self.describe();
        self.state = restored(state, self.model.elements(), self.model.bonds(), cs, &on)?;
        self.steps = time_steps;
        Ok(())
    }
}
