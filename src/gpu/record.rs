//! Recording compressive steps into a compute pass, on either path, and the step contexts they read.
//!
//! Each compressive step is a debug group ("compressive step N") holding a group for its time
//! steps (`bond_phase` and `element_phase` per time step, or one `fused_steps` dispatch) and
//! one for its `measure` dispatch, so a GPU debugger shows the batch step by step.

use super::kernels::{Kernels, STATE_GROUP, STEP_CTX_GROUP};
use super::layout::{GpuPath, GpuStepCtx, CTX_STRIDE};
use super::shaders;
use super::state::GpuState;
use crate::engine::step_ctx;
use crate::model::setup::Setup;

/// The step contexts of compressive steps `first..first + count`, which start after
/// `steps_done` time steps, [`CTX_STRIDE`] apart: slot `k · substeps + s` holds time step `s`
/// of compressive step `first + k`, which writes measure row `k`.
pub fn step_contexts(setup: &Setup, first: u64, count: u64, steps_done: u64) -> Vec<u8> {
    step_contexts_at(setup, first, count, steps_done, CTX_STRIDE)
}

/// [`step_contexts`] `stride` bytes apart (an ensemble packs them densely, a
/// [`GpuStepCtx`] each).
pub fn step_contexts_at(
    setup: &Setup,
    first: u64,
    count: u64,
    steps_done: u64,
    stride: u64,
) -> Vec<u8> {
    let substeps = setup.scene.loading.substeps;
    let mut bytes = vec![0u8; (count * substeps as u64 * stride) as usize];
    for k in 0..count {
        for s in 0..substeps {
            let (_, c) = step_ctx::<f32>(setup, first + k, s);
            let idx = k * substeps as u64 + s as u64;
            let entry = GpuStepCtx {
                wall_disp: c.wall_disp,
                wall_disp_next: c.wall_disp_next,
                check_cap: c.check_cap as u32,
                step: (steps_done + idx + 1) as u32,
                row: k as u32,
                slot: idx as u32,
            };
            let at = (idx * stride) as usize;
            bytes[at..at + std::mem::size_of::<GpuStepCtx>()]
                .copy_from_slice(bytemuck::bytes_of(&entry));
        }
    }
    bytes
}

/// Records the compressive step of measure row `row` (its time steps are the step-context
/// slots `row · substeps ..`), then its measure.
pub fn record_compressive_step(
    pass: &mut wgpu::ComputePass,
    kernels: &Kernels,
    buffers: &GpuState,
    path: GpuPath,
    row: u64,
    substeps: u32,
) {
    let offset = |s: u32| ((row * substeps as u64 + s as u64) * CTX_STRIDE) as u32;
    pass.push_debug_group(&format!("compressive step {row}"));
    pass.set_bind_group(STATE_GROUP, &buffers.state_group, &[]);
    match path {
        GpuPath::Dispatches => {
            pass.push_debug_group("time steps (dispatches)");
            let bond_groups = buffers.n_bonds.div_ceil(shaders::WORKGROUP);
            let elem_groups = buffers.n_elements.div_ceil(shaders::WORKGROUP);
            for s in 0..substeps {
                pass.set_bind_group(STEP_CTX_GROUP, &buffers.step_ctx_group, &[offset(s)]);
                if bond_groups > 0 {
                    pass.set_pipeline(&kernels.bond_phase);
                    pass.dispatch_workgroups(bond_groups, 1, 1);
                }
                pass.set_pipeline(&kernels.element_phase);
                pass.dispatch_workgroups(elem_groups, 1, 1);
            }
            pass.pop_debug_group();
        }
        GpuPath::Fused => {
            pass.push_debug_group("time steps (fused)");
            pass.set_bind_group(STEP_CTX_GROUP, &buffers.step_ctx_group, &[offset(0)]);
            pass.set_pipeline(&kernels.fused_steps);
            pass.dispatch_workgroups(1, 1, 1);
            pass.pop_debug_group();
        }
    }
    pass.push_debug_group("measure");
    pass.set_pipeline(&kernels.measure);
    pass.dispatch_workgroups(1, 1, 1);
    pass.pop_debug_group();
    pass.pop_debug_group();
}

/// Records `count` compressive steps (measure rows `0..count`) in one labelled compute pass.
pub fn record_batch(
    encoder: &mut wgpu::CommandEncoder,
    kernels: &Kernels,
    buffers: &GpuState,
    path: GpuPath,
    count: u64,
    substeps: u32,
) {
    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: Some(match path {
            GpuPath::Dispatches => "compressive steps (dispatches)",
            GpuPath::Fused => "compressive steps (fused)",
        }),
        timestamp_writes: None,
    });
    for row in 0..count {
        record_compressive_step(&mut pass, kernels, buffers, path, row, substeps);
    }
}
