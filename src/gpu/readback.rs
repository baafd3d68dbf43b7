//! From GPU buffers to the host: buffer copies, and the decoding of a batch's events and
//! measure rows into [`crate::model::records::Event`]s and [`Row`]s.

pub use super::buffers::{read_bytes, read_bytes_at, read_range, read_vec};
use super::layout::{GpuEvent, Measure, EVENT_BREAK_TENSION, EVENT_COMPACTION};
use super::state::GpuState;
use crate::base::device::GpuContext;
use crate::base::error::{Error, Result};
use crate::model::records::Row;
use crate::model::records::{Event, EventKind};
use crate::model::setup::Setup;
use crate::model::state::{status, State, WALL_EVENT};

/// The events a batch appended, in the CPU's order, and the compressive steps the fused path
/// completed (0 on the dispatch path); an overflowed buffer is an error.
pub fn read_events(
    gpu: &GpuContext,
    buffers: &GpuState,
    first: u64,
    count: u64,
) -> Result<(Vec<GpuEvent>, u32)> {
    let meta: Vec<u32> = read_vec(gpu, &buffers.arrays.event_meta, 3)?;
    if meta[1] != 0 {
        return Err(Error::Gpu(format!(
            "the event buffer overflowed: {} events in compressive steps {first}..{}, capacity {}",
            meta[0],
            first + count - 1,
            buffers.event_capacity
        )));
    }
    let mut raw: Vec<GpuEvent> = read_vec(gpu, &buffers.arrays.events, meta[0] as usize)?;
    sort_events(&mut raw);
    Ok((raw, meta[2]))
}

/// The append order depends on scheduling; the CPU logs breaks, then compactions, by index.
pub fn sort_events(raw: &mut [GpuEvent]) {
    raw.sort_by_key(|e| (e.step, e.kind == EVENT_COMPACTION, e.index));
}

/// One compressive step's results, decoded.
pub struct StepResult {
    pub cs: u64,
    pub row: Row,
    pub events: Vec<Event>,
    pub measure: Measure,
}

impl StepResult {
    /// Whether the step's reductions call for the host's full state check
    /// ([`crate::engine::check_state`]): a non-finite value, or |u| or |v| past what any
    /// loading of the scene reaches (the GPU's cheap stand-in for checking every element).
    pub fn needs_state_check(&self, setup: &Setup) -> bool {
        let m = &self.measure;
        let d = setup.lattice.d;
        let vmax = 0.01 * d / setup.scene.loading.dt;
        m.bad != 0 || m.max_u as f64 > d || m.max_v as f64 > vmax
    }

    /// The run guard of a GPU engine: the host's full check of the state `read` fetches, only
    /// where [`StepResult::needs_state_check`] calls for it.
    pub fn guard(
        &self,
        setup: &Setup,
        cs: u64,
        read: impl FnOnce() -> Result<State<f32>>,
    ) -> Result<()> {
        if self.needs_state_check(setup) {
            crate::engine::check_state(setup, &read()?, cs)?;
        }
        Ok(())
    }
}

/// What the rows count from the events: each element's compactions and the broken bonds.
pub struct RowCounts {
    pub compactions: Vec<u32>,
    pub broken: usize,
}

impl RowCounts {
    /// Nothing compacted or broken yet.
    pub fn new(n_elements: usize) -> RowCounts {
        RowCounts {
            compactions: vec![0; n_elements],
            broken: 0,
        }
    }

    /// The counts of `state`.
    pub fn of(state: &State<f32>) -> RowCounts {
        RowCounts {
            compactions: state.flags.iter().map(|f| f.compactions).collect(),
            broken: state
                .bond_status
                .iter()
                .filter(|&&s| s & status::STATE_MASK != status::INTACT)
                .count(),
        }
    }

    fn count(&mut self, e: &Event) {
        if e.kind == EventKind::Compaction {
            self.compactions[e.index] = e.number;
        } else {
            self.broken += 1;
        }
    }
}

/// A GPU event as the CPU logs it; `sigma_yy` (that of the end of the compressive step: the GPU
/// does not measure at the event's own time step) goes into compactions.
pub fn decode_event(e: &GpuEvent, sigma_yy: f64) -> Event {
    let kind = match e.kind {
        EVENT_COMPACTION => EventKind::Compaction,
        EVENT_BREAK_TENSION => EventKind::BreakTension,
        _ => EventKind::BreakShear,
    };
    let compaction = kind == EventKind::Compaction;
    Event {
        step: e.step as u64,
        kind,
        index: e.index as usize,
        number: e.number,
        fn_: e.fn_ as f64,
        fs: e.fs as f64,
        wall: (compaction && e.code & WALL_EVENT != 0).then_some((e.code & 3) as u8),
        sigma_yy: if compaction { sigma_yy } else { f64::NAN },
        trigger: if compaction { e.code } else { 0 },
        runner: e.runner,
        runner_r: e.runner_r as f64,
        settled_fn: f64::NAN,
    }
}

/// The results of compressive steps `first..first + measures.len()`, which start after
/// `steps_done` time steps: each one's events (`events`, sorted, shared out by time step) and
/// its row, counted on from `tally`.
pub fn decode_batch(
    setup: &Setup,
    first: u64,
    steps_done: u64,
    events: Vec<GpuEvent>,
    measures: Vec<Measure>,
    tally: &mut RowCounts,
) -> Vec<StepResult> {
    let substeps = setup.scene.loading.substeps as u64;
    let mut events = events.into_iter().peekable();
    let mut out = Vec::with_capacity(measures.len());
    for (k, m) in measures.into_iter().enumerate() {
        let cs = first + k as u64;
        let last_step = steps_done + (k as u64 + 1) * substeps;
        let disp = setup.wall_disp(cs);
        let (sigma_yy, sigma_xx) =
            crate::model::measure::stress_from_wall_forces(setup, m.wall.map(|x| x as f64), disp);
        let (eps_yy, eps_xx) = crate::model::measure::strains(setup, disp);
        let mut decoded = Vec::new();
        while let Some(e) = events.next_if(|e| e.step as u64 <= last_step) {
            let e = decode_event(&e, sigma_yy);
            tally.count(&e);
            decoded.push(e);
        }
        let row = Row {
            compressive_step: cs,
            eps_yy,
            eps_xx,
            sigma_yy,
            sigma_xx,
            compacted: tally.compactions.iter().filter(|&&c| c > 0).count(),
            compactions: tally.compactions.iter().map(|&c| c as u64).sum(),
            broken_bonds: tally.broken,
            kinetic: m.kinetic as f64,
        };
        out.push(StepResult {
            cs,
            row,
            events: decoded,
            measure: m,
        });
    }
    out
}
