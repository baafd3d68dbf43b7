//! The compute pipelines of a scene's switches, and the one binding table their layouts come from.
//!
//! [`BINDINGS`] lists every buffer the kernels bind: group, binding index, the WGSL variable
//! name and how it is bound. The bind-group layouts here and the bind groups of
//! [`super::state::GpuState`] are both built from it, and `tests/shaders.rs` checks it against
//! the global variables naga reports for every entry point.

use super::shaders;
use crate::switches::Switches;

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

/// The entries of [`BINDINGS`] in `group`.
pub fn bindings_of(group: u32) -> impl Iterator<Item = &'static Binding> {
    BINDINGS.iter().filter(move |b| b.group == group)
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
        let group_layout = |group: u32, label: &str| {
            let entries: Vec<wgpu::BindGroupLayoutEntry> =
                bindings_of(group).map(layout_entry).collect();
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(label),
                entries: &entries,
            })
        };
        let state_layout = group_layout(STATE_GROUP, "state");
        let step_ctx_layout = group_layout(STEP_CTX_GROUP, "step ctx");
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
        let pipeline = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &constants,
                    zero_initialize_workgroup_memory: true,
                },
                cache: None,
            })
        };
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
