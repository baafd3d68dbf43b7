//! The storage buffers of a run, uploaded once from the model and the initial state, and
//! their bind groups (built from [`super::kernels::BINDINGS`]).

use super::arrays::{self, check_sizes, event_capacity, Arrays, Contents};
pub use super::buffers::{buffer_of, buffer_with, STATE_USAGE};
use super::kernels::{bind_group, Kernels, BINDINGS, STATE_GROUP};
use super::layout::{BondStatic, ElemStatic, GpuParams, GpuStepCtx, CTX_STRIDE};
use super::shaders;
use crate::base::device::GpuContext;
use crate::base::error::{Error, Result};
use crate::model::params::Params;
use crate::model::state::{Model, State};

/// The buffers of one run and the bind groups over them.
pub struct GpuState {
    pub params: wgpu::Buffer,
    /// The buffers a pack has too, under the same names.
    pub arrays: Arrays,
    /// One [`GpuStepCtx`] per time step of a batch, [`CTX_STRIDE`] apart: the dynamic uniform
    /// `ctx` and the storage array `step_slots` both view it.
    pub step_ctx: wgpu::Buffer,
    /// Binds every buffer but the step context.
    pub state_group: wgpu::BindGroup,
    /// Binds one step-context slot (at a dynamic offset).
    pub step_ctx_group: wgpu::BindGroup,
    pub n_elements: u32,
    pub n_bonds: u32,
    pub event_capacity: u32,
}

/// The GPU's static data of bonds and elements, packed from the model's arrays: the one place
/// where the model's layout becomes the kernels'.
pub fn pack_statics(model: &Model<f32>) -> (Vec<BondStatic>, Vec<ElemStatic>) {
    let bonds = (0..model.bonds())
        .map(|b| BondStatic {
            i: model.bond_ends[b][0],
            j: model.bond_ends[b][1],
            r0: model.bond_r0[b],
            l0: model.bond_geo[b][0],
            overlap0: model.bond_geo[b][1],
        })
        .collect();
    let elems = (0..model.elements())
        .map(|i| ElemStatic {
            gap: model.elem_gap[i],
            ff: model.elem_ff[i],
            inv_k: model.elem_inv_k[i],
            adj_start: model.adj_start[i],
            adj_end: model.adj_start[i + 1],
            fixed: model.elem_fixed[i],
            ..Default::default()
        })
        .collect();
    (bonds, elems)
}

impl GpuParams {
    /// The model's parameters and the buffer sizes the kernels check indices against.
    pub fn of(model: &Model<f32>, event_capacity: u32) -> GpuParams {
        // Every field of the kernels' record by name, no `..`: a field added to
        // `model::params::Params` and not to `GpuParams` (or the reverse) does not compile.
        let Params {
            kn,
            ks,
            fb,
            fs0,
            mu_p,
            kw,
            eta,
            mass,
            dt,
            shrink,
            gravity,
            inv_k,
            max_compactions,
        } = model.params;
        GpuParams {
            kn,
            ks,
            fb,
            fs0,
            mu_p,
            kw,
            eta,
            mass,
            dt,
            shrink,
            gravity,
            inv_k,
            max_compactions,
            n_elements: model.elements() as u32,
            n_bonds: model.bonds() as u32,
            event_capacity,
        }
    }
}

/// Refuses a scene, with the numbers, if a buffer or a dispatch exceeds the adapter's limits.
fn check_fits(gpu: &GpuContext, n_elements: u32, n_bonds: u32, step_slots: u64) -> Result<()> {
    let capacity = event_capacity(gpu, (n_elements + n_bonds) as u64);
    let mut sizes = arrays::sizes(n_elements as u64, n_bonds as u64, capacity).to_vec();
    sizes.push(("step contexts", step_slots * CTX_STRIDE));
    check_sizes(gpu, &sizes, |what, bytes, limit| {
        format!(
            "scene too large for {}: the {what} buffer needs {bytes} bytes, the adapter allows {limit} \
             ({n_elements} elements, {n_bonds} bonds)",
            gpu.describe(),
        )
    })?;
    let groups = (n_bonds.max(n_elements)).div_ceil(shaders::WORKGROUP);
    if groups > gpu.limits.max_compute_workgroups_per_dimension {
        return Err(Error::Gpu(format!(
            "scene too large for {}: {groups} workgroups per dispatch, the adapter allows {}",
            gpu.describe(),
            gpu.limits.max_compute_workgroups_per_dimension
        )));
    }
    Ok(())
}

impl GpuState {
    /// Refuses `model` with `step_slots` time steps per batch, with the numbers, if a buffer or
    /// a dispatch would exceed the adapter's limits (what [`GpuState::upload`] checks first).
    pub fn check_fits(gpu: &GpuContext, model: &Model<f32>, step_slots: u64) -> Result<()> {
        check_fits(
            gpu,
            model.elements() as u32,
            model.bonds() as u32,
            step_slots,
        )
    }

    /// Uploads the model and `state`, with room for `rows` compressive steps of `step_slots`
    /// time steps in all per batch; refuses the scene if it exceeds the adapter's limits.
    pub fn upload(
        gpu: &GpuContext,
        kernels: &Kernels,
        model: &Model<f32>,
        state: &State<f32>,
        rows: u64,
        step_slots: u64,
    ) -> Result<GpuState> {
        let n_elements = model.elements() as u32;
        let n_bonds = model.bonds() as u32;
        check_fits(gpu, n_elements, n_bonds, step_slots)?;
        let event_capacity = event_capacity(gpu, (n_elements + n_bonds) as u64);
        let device = &gpu.device;
        let (bonds, elems) = pack_statics(model);
        let contents = Contents {
            state,
            bonds: &bonds,
            elems: &elems,
            adj: &model.adj,
        };
        let arrays = Arrays::create(device, "scene", &contents, event_capacity, rows);
        let params = buffer_with(
            device,
            "params",
            bytemuck::bytes_of(&GpuParams::of(model, event_capacity)),
            wgpu::BufferUsages::UNIFORM,
        );
        let step_ctx = buffer_of(
            device,
            "step ctx",
            step_slots * CTX_STRIDE,
            wgpu::BufferUsages::UNIFORM
                | wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_DST,
        );
        let buffer = |name: &str| -> &wgpu::Buffer {
            match name {
                "params" => &params,
                "step_slots" => &step_ctx,
                _ => arrays
                    .named(name)
                    .unwrap_or_else(|| panic!("binding {name} has no buffer")),
            }
        };
        let state_group = bind_group(
            device,
            &kernels.state_layout,
            &BINDINGS,
            STATE_GROUP,
            "state",
            buffer,
        );
        // The step-context group's one binding, `ctx`: one slot's worth of the buffer.
        let step_ctx_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("step ctx"),
            layout: &kernels.step_ctx_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &step_ctx,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<GpuStepCtx>() as u64),
                }),
            }],
        });
        Ok(GpuState {
            params,
            arrays,
            step_ctx,
            state_group,
            step_ctx_group,
            n_elements,
            n_bonds,
            event_capacity,
        })
    }

    /// Writes `state` into the state buffers (the lengths must be the scene's).
    pub fn write_state(&self, queue: &wgpu::Queue, state: &State<f32>) {
        self.arrays.write_state(queue, 0, 0, state);
    }

    /// The whole state.
    pub fn read_state(&self, gpu: &GpuContext) -> Result<State<f32>> {
        let (n, nb) = (self.n_elements as usize, self.n_bonds as usize);
        self.arrays.read_state(gpu, (0, n), (0, nb))
    }
}
