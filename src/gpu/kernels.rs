//! The compute pipelines of a scene's switches, and the one binding table their layouts come from.
//!
//! [`BINDINGS`] lists every buffer the kernels bind: group, binding index, the WGSL variable
//! name and how it is bound. The bind-group layouts here and the bind groups of
//! [`super::state::GpuState`] are both built from it, and `tests/shaders.rs` checks it against
//! the global variables naga reports for every entry point.

use super::shaders;
use crate::model::switches::Switches;

/// How a buffer is bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// `var<uniform>`.
    Uniform,
    /// `var<uniform>` at a dynamic offset (one [`super::layout::GpuStepCtx`] slot per time step).
    DynamicUniform,
    /// `var<storage, read>`.
    ReadOnly,
    /// `var<storage, read_write>`.
    ReadWrite,
}

/// One entry of [`BINDINGS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Binding {
    pub group: u32,
    pub binding: u32,
    /// The WGSL global variable (and the [`super::state::GpuState`] buffer) bound there.
    pub name: &'static str,
    pub access: Access,
}

const fn bind(group: u32, binding: u32, name: &'static str, access: Access) -> Binding {
    Binding {
        group,
        binding,
        name,
        access,
    }
}

/// Bind group of the whole-run buffers: parameters, state, statics, events, measures.
pub const STATE_GROUP: u32 = 0;
/// Bind group of the one time step's context (dynamic offset into the step-context buffer).
pub const STEP_CTX_GROUP: u32 = 1;

/// Every binding of the kernels (the `@group @binding var` lines of `shaders/common.wgsl`).
pub const BINDINGS: [Binding; 14] = {
    use Access::*;
    [
        bind(STATE_GROUP, 0, "params", Uniform),
        bind(STATE_GROUP, 1, "kin", ReadWrite),
        bind(STATE_GROUP, 2, "contacts", ReadWrite),
        bind(STATE_GROUP, 3, "flags", ReadWrite),
        bind(STATE_GROUP, 4, "bond", ReadWrite),
        bind(STATE_GROUP, 5, "bond_status", ReadWrite),
        bind(STATE_GROUP, 6, "bond_static", ReadOnly),
        bind(STATE_GROUP, 7, "elem_static", ReadOnly),
        bind(STATE_GROUP, 8, "adj", ReadOnly),
        bind(STATE_GROUP, 9, "events", ReadWrite),
        bind(STATE_GROUP, 10, "event_meta", ReadWrite),
        bind(STATE_GROUP, 11, "measures", ReadWrite),
        bind(STATE_GROUP, 12, "step_slots", ReadOnly),
        bind(STEP_CTX_GROUP, 0, "ctx", DynamicUniform),
    ]
};

/// Every binding of the ensemble kernel (`shaders/ensemble.wgsl`): the table of members where a
/// scene binds its parameters, their time steps densely where a scene binds its slots, each
/// member's progress, the rest as [`BINDINGS`]; and in the second group the batch row one
/// dispatch runs, at a dynamic offset.
pub const ENSEMBLE_BINDINGS: [Binding; 15] = {
    use Access::*;
    [
        bind(STATE_GROUP, 0, "members", ReadOnly),
        BINDINGS[1],
        BINDINGS[2],
        BINDINGS[3],
        BINDINGS[4],
        BINDINGS[5],
        BINDINGS[6],
        BINDINGS[7],
        BINDINGS[8],
        BINDINGS[9],
        BINDINGS[10],
        BINDINGS[11],
        bind(STATE_GROUP, 12, "member_steps", ReadOnly),
        bind(STATE_GROUP, 13, "progress", ReadWrite),
        bind(STEP_CTX_GROUP, 0, "batch_row", DynamicUniform),
    ]
};

/// The bind group of `group` in `table`, each binding the whole of the buffer `buffer` names.
pub fn bind_group<'a>(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    table: &[Binding],
    group: u32,
    label: &str,
    buffer: impl Fn(&str) -> &'a wgpu::Buffer,
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = table
        .iter()
        .filter(|b| b.group == group)
        .map(|b| wgpu::BindGroupEntry {
            binding: b.binding,
            resource: buffer(b.name).as_entire_binding(),
        })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &entries,
    })
}

fn group_layout(
    device: &wgpu::Device,
    table: &[Binding],
    group: u32,
    label: &str,
) -> wgpu::BindGroupLayout {
    let entries: Vec<wgpu::BindGroupLayoutEntry> = table
        .iter()
        .filter(|b| b.group == group)
        .map(layout_entry)
        .collect();
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &entries,
    })
}

pub(crate) fn compute_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    constants: &[(&str, f64)],
    entry: &str,
) -> wgpu::ComputePipeline {
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(entry),
        layout: Some(layout),
        module,
        entry_point: Some(entry),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants,
            zero_initialize_workgroup_memory: true,
        },
        cache: None,
    })
}

fn layout_entry(b: &Binding) -> wgpu::BindGroupLayoutEntry {
    let ty = match b.access {
        Access::Uniform => wgpu::BufferBindingType::Uniform,
        Access::DynamicUniform => wgpu::BufferBindingType::Uniform,
        Access::ReadOnly => wgpu::BufferBindingType::Storage { read_only: true },
        Access::ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
    };
    wgpu::BindGroupLayoutEntry {
        binding: b.binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: b.access == Access::DynamicUniform,
            min_binding_size: None,
        },
        count: None,
    }
}

/// The compute pipelines of one scene (its switches are override constants) and their layouts.
pub struct Kernels {
    pub state_layout: wgpu::BindGroupLayout,
    pub step_ctx_layout: wgpu::BindGroupLayout,
    /// One invocation per bond: forces, break check, front end (dispatch path).
    pub bond_phase: wgpu::ComputePipeline,
    /// One invocation per element: walls, cap, integration, shrink (dispatch path).
    pub element_phase: wgpu::ComputePipeline,
    /// Every time step of a compressive step in one workgroup (fused path).
    pub fused_steps: wgpu::ComputePipeline,
    /// The reductions of one compressive step into its `measures` row.
    pub measure: wgpu::ComputePipeline,
}

impl Kernels {
    pub fn new(device: &wgpu::Device, switches: &Switches) -> Kernels {
        let state_layout = group_layout(device, &BINDINGS, STATE_GROUP, "state");
        let step_ctx_layout = group_layout(device, &BINDINGS, STEP_CTX_GROUP, "step ctx");
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("cbdem"),
            bind_group_layouts: &[Some(&state_layout), Some(&step_ctx_layout)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("cbdem kernels"),
            source: wgpu::ShaderSource::Wgsl(shaders::source().into()),
        });
        let constants = shaders::constants(switches);
        let pipeline = |entry: &str| compute_pipeline(device, &layout, &module, &constants, entry);
        Kernels {
            bond_phase: pipeline("bond_phase"),
            element_phase: pipeline("element_phase"),
            measure: pipeline("measure"),
            fused_steps: pipeline("fused_steps"),
            state_layout,
            step_ctx_layout,
        }
    }
}

/// The ensemble kernel of one set of switches and its layouts ([`ENSEMBLE_BINDINGS`]).
pub struct EnsembleKernels {
    pub layout: wgpu::BindGroupLayout,
    pub row_layout: wgpu::BindGroupLayout,
    /// Each workgroup runs one compressive step of one member, then its measure row.
    pub ensemble_steps: wgpu::ComputePipeline,
}

impl EnsembleKernels {
    pub fn new(device: &wgpu::Device, switches: &Switches) -> EnsembleKernels {
        let layout = group_layout(device, &ENSEMBLE_BINDINGS, STATE_GROUP, "ensemble");
        let row_layout = group_layout(device, &ENSEMBLE_BINDINGS, STEP_CTX_GROUP, "batch row");
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("cbdem ensemble"),
            bind_group_layouts: &[Some(&layout), Some(&row_layout)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("cbdem ensemble kernels"),
            source: wgpu::ShaderSource::Wgsl(shaders::ensemble_source().into()),
        });
        let constants = shaders::constants(switches);
        EnsembleKernels {
            ensemble_steps: compute_pipeline(
                device,
                &pipeline_layout,
                &module,
                &constants,
                "ensemble_steps",
            ),
            layout,
            row_layout,
        }
    }
}
