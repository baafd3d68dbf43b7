//! One kernel alone on the GPU, from a given model and state: the WGSL side of the per-kernel
//! differential tests (tests/kernels.rs), so that a difference from the twin names its kernel.
//! `shaders/probe.wgsl` has one entry point per kernel of the pass table
//! ([`crate::engine::passes::PASSES`]), composed with the scene's bindings and kernels.

use std::sync::Arc;

use super::kernels::{compute_pipeline, Kernels, STATE_GROUP, STEP_CTX_GROUP};
use super::layout::GpuStepCtx;
use super::shaders;
use super::state::GpuState;
use crate::base::device::GpuContext;
use crate::base::error::Result;
use crate::engine::passes::{Kernel, BOND_PASSES, ELEMENT_PASSES};
use crate::model::state::{Model, State, StepCtx};
use crate::model::switches::Switches;

/// The probe pipelines of one set of switches.
pub struct Probe {
    gpu: Arc<GpuContext>,
    kernels: Kernels,
    pipelines: Vec<(Kernel, wgpu::ComputePipeline)>,
}

impl Probe {
    pub fn new(gpu: Arc<GpuContext>, sw: &Switches) -> Probe {
        let device = &gpu.device;
        // The scene's kernels give the layouts the state's bind groups are made with.
        let kernels = Kernels::new(device, sw);
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("cbdem probe"),
            bind_group_layouts: &[Some(&kernels.state_layout), Some(&kernels.step_ctx_layout)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("cbdem probe kernels"),
            source: wgpu::ShaderSource::Wgsl(shaders::probe_source().into()),
        });
        let constants = shaders::constants(sw);
        let pipelines = BOND_PASSES
            .iter()
            .chain(ELEMENT_PASSES.iter())
            .map(|&k| {
                let entry = format!("probe_{}", k.name());
                (
                    k,
                    compute_pipeline(device, &layout, &module, &constants, &entry),
                )
            })
            .collect();
        Probe {
            gpu,
            kernels,
            pipelines,
        }
    }

    /// `kernel` once over every bond (or element) of `state` under `model` and `ctx` (as time
    /// step 1): the state it leaves.
    pub fn run(
        &self,
        kernel: Kernel,
        model: &Model<f32>,
        state: &State<f32>,
        ctx: &StepCtx<f32>,
    ) -> Result<State<f32>> {
        let buffers = GpuState::upload(&self.gpu, &self.kernels, model, state, 1, 1)?;
        let entry = GpuStepCtx {
            wall_disp: ctx.wall_disp,
            wall_disp_next: ctx.wall_disp_next,
            check_cap: ctx.check_cap as u32,
            step: 1,
            row: 0,
            slot: 0,
        };
        let q = &self.gpu.queue;
        q.write_buffer(&buffers.step_ctx, 0, bytemuck::bytes_of(&entry));
        let (_, pipeline) = self
            .pipelines
            .iter()
            .find(|(k, _)| *k == kernel)
            .expect("a probe pipeline per kernel");
        let items = if BOND_PASSES.contains(&kernel) {
            buffers.n_bonds
        } else {
            buffers.n_elements
        };
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(kernel.name()),
                timestamp_writes: None,
            });
            pass.set_bind_group(STATE_GROUP, &buffers.state_group, &[]);
            pass.set_bind_group(STEP_CTX_GROUP, &buffers.step_ctx_group, &[0]);
            pass.set_pipeline(pipeline);
            if items > 0 {
                pass.dispatch_workgroups(items.div_ceil(shaders::WORKGROUP), 1, 1);
            }
        }
        q.submit([enc.finish()]);
        buffers.read_state(&self.gpu)
    }
}
