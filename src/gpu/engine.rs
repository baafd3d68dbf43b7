//! The GPU backend: state in storage buffers for the whole run, many compressive steps per submission.
//!
//! [`GpuEngine`] orchestrates the parts: [`Kernels`] (the pipelines), [`GpuState`] (the
//! buffers), [`record`] (one compressive step into a compute pass) and [`readback`] (events
//! and measure rows back to the host). A batch of compressive steps is one compute pass; per
//! compressive step either a `bond_phase` and an `element_phase` dispatch per time step, many
//! workgroups, the time step's context at a dynamic uniform offset ([`GpuPath::Dispatches`]),
//! or one `fused_steps` dispatch, a single workgroup looping over the time steps
//! ([`GpuPath::Fused`]); then one `measure` dispatch. The host reads back only the measure rows
//! and the events, and the whole state only for checks, checkpoints and pictures.

use std::collections::VecDeque;
use std::sync::Arc;

use super::batched::Batched;
use super::kernels::Kernels;
use super::layout::GpuPath;
use super::readback::{self, RowCounts, StepResult};
use super::record;
use super::state::GpuState;
use crate::base::device::GpuContext;
use crate::base::error::{Error, Result};
use crate::model::setup::Setup;
use crate::model::state::State;

/// Compressive steps per submission (an ensemble's too).
pub const BATCH: u64 = 20;

pub struct GpuEngine {
    gpu: Arc<GpuContext>,
    kernels: Kernels,
    buffers: GpuState,
    path: GpuPath,
    /// Time steps run so far (those of batches run ahead included).
    steps_done: u64,
    /// The last compressive step of the run: batches stop there.
    horizon: u64,
    /// Results of the batch run ahead, not handed out yet.
    done: VecDeque<StepResult>,
    /// The compressive step handed out last.
    current: Option<StepResult>,
    tally: RowCounts,
}

impl GpuEngine {
    /// Opens the adapter `adapter` names and uploads the scene with the path
    /// [`GpuEngine::choose_path`] picks.
    pub fn new(setup: &Setup, adapter: Option<&str>) -> Result<GpuEngine> {
        Self::with_path(setup, adapter, None)
    }

    /// The fused path where the scene fits one workgroup's reach and the adapter is a real GPU
    /// (small scenes are then bound by dispatch latency); many dispatches otherwise. On a CPU
    /// adapter such as lavapipe one workgroup runs on one core, so dispatches win there.
    pub fn choose_path(info: &wgpu::AdapterInfo, elements: usize) -> GpuPath {
        if info.device_type != wgpu::DeviceType::Cpu && elements <= super::shaders::FUSED_REACH {
            GpuPath::Fused
        } else {
            GpuPath::Dispatches
        }
    }

    /// Opens the adapter `adapter` names and uploads the scene ([`GpuEngine::on`]).
    pub fn with_path(
        setup: &Setup,
        adapter: Option<&str>,
        path: Option<GpuPath>,
    ) -> Result<GpuEngine> {
        Self::on(Arc::new(GpuContext::new(adapter)?), setup, path)
    }

    /// Uploads the scene to an open device (shared with the frame renderer, say); refuses it
    /// with the numbers if a buffer exceeds the adapter's limits. `path` None: [`GpuEngine::choose_path`].
    pub fn on(gpu: Arc<GpuContext>, setup: &Setup, path: Option<GpuPath>) -> Result<GpuEngine> {
        let path = path.unwrap_or_else(|| Self::choose_path(&gpu.info, setup.lattice.len()));
        let model = setup.model::<f32>();
        let state = setup.initial_state(&model);
        let substeps = setup.scene.loading.substeps as u64;
        // Before compiling anything: a scene too large is refused at once.
        GpuState::check_fits(&gpu, &model, BATCH * substeps)?;
        let kernels = Kernels::new(&gpu.device, &setup.switches);
        let buffers = GpuState::upload(&gpu, &kernels, &model, &state, BATCH, BATCH * substeps)?;
        Ok(GpuEngine {
            kernels,
            path,
            tally: RowCounts::new(buffers.n_elements as usize),
            buffers,
            steps_done: 0,
            horizon: setup.scene.loading.compressive_steps,
            done: VecDeque::new(),
            current: None,
            gpu,
        })
    }

    /// The device the engine runs on, to share (with [`crate::render::Frames::on`]).
    pub fn context(&self) -> &Arc<GpuContext> {
        &self.gpu
    }

    /// Runs compressive steps `first..first + count` in one submission and queues their results.
    fn run_batch(&mut self, setup: &Setup, first: u64, count: u64) -> Result<()> {
        let substeps = setup.scene.loading.substeps;
        let contexts = record::step_contexts(setup, first, count, self.steps_done);
        let q = &self.gpu.queue;
        q.write_buffer(&self.buffers.step_ctx, 0, &contexts);
        q.write_buffer(
            &self.buffers.arrays.event_meta,
            0,
            bytemuck::cast_slice(&[0u32; 3]),
        );
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        record::record_batch(
            &mut enc,
            &self.kernels,
            &self.buffers,
            self.path,
            count,
            substeps,
        );
        q.submit([enc.finish()]);
        let (events, fused_rows) = readback::read_events(&self.gpu, &self.buffers, first, count)?;
        if self.path == GpuPath::Fused && fused_rows as u64 != count {
            return Err(Error::Gpu(format!(
                "the adapter cut a fused dispatch short: {fused_rows} of {count} compressive steps \
                 ({substeps} time steps each) completed in compressive steps {first}..{}; \
                 run with --gpu-path dispatches",
                first + count - 1
            )));
        }
        let measures =
            readback::read_vec(&self.gpu, &self.buffers.arrays.measures, count as usize)?;
        let results = readback::decode_batch(
            setup,
            first,
            self.steps_done,
            events,
            measures,
            &mut self.tally,
        );
        self.done.extend(results);
        self.steps_done += count * substeps as u64;
        Ok(())
    }

    /// Time steps run so far (those of batches run ahead included).
    pub fn time_steps_done(&self) -> u64 {
        self.steps_done
    }

    /// Writes `state` into the state buffers as the state after `time_steps` time steps: the
    /// next batch starts from it, its rows count compactions and broken bonds from it, and
    /// the results of a batch run ahead are dropped. The lengths must be the scene's.
    pub fn upload_state(&mut self, state: &State<f32>, time_steps: u64) {
        self.buffers.write_state(&self.gpu.queue, state);
        self.steps_done = time_steps;
        self.done.clear();
        self.current = None;
        self.tally = RowCounts::of(state);
    }

    /// Reads the whole state back.
    pub fn state_f32(&self) -> Result<State<f32>> {
        self.buffers.read_state(&self.gpu)
    }
}

impl Batched for GpuEngine {
    fn label(&self) -> String {
        let path = match self.path {
            GpuPath::Dispatches => "dispatches",
            GpuPath::Fused => "fused",
        };
        format!("gpu f32 {path} {}", self.gpu.describe())
    }

    fn set_last(&mut self, last: u64) {
        self.horizon = last;
    }

    fn next_step(&mut self, setup: &Setup, cs: u64) -> Result<StepResult> {
        if self.done.front().is_none_or(|d| d.cs != cs) {
            self.done.clear();
            let count = BATCH.min(self.horizon.max(cs) - cs + 1);
            self.run_batch(setup, cs, count)?;
        }
        Ok(self.done.pop_front().expect("a batch was just run"))
    }

    fn queued(&self) -> bool {
        !self.done.is_empty()
    }

    fn time_steps(&self) -> u64 {
        self.steps_done
    }

    fn read_state(&self) -> Result<State<f32>> {
        self.state_f32()
    }

    fn sizes(&self) -> (usize, usize) {
        (
            self.buffers.n_elements as usize,
            self.buffers.n_bonds as usize,
        )
    }

    fn write_state(&mut self, state: &State<f32>, time_steps: u64) {
        self.upload_state(state, time_steps);
    }

    fn device(&self) -> Arc<GpuContext> {
        self.gpu.clone()
    }

    fn current(&self) -> Option<&StepResult> {
        self.current.as_ref()
    }

    fn set_current(&mut self, step: Option<StepResult>) {
        self.current = step;
    }
}
