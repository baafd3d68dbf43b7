//! The storage buffers of a run, uploaded once from the model and the initial state, and
//! their bind groups (built from [`super::kernels::BINDINGS`]).

use wgpu::util::DeviceExt;

use super::kernels::{bind_group, Kernels, BINDINGS, STATE_GROUP};
use super::layout::{BondStatic, ElemStatic, GpuEvent, GpuParams, GpuStepCtx, Measure, CTX_STRIDE};
use super::shaders;
use crate::device::GpuContext;
use crate::error::{Error, Result};
use crate::state::{BondForce, Kin, Model, State};

/// The buffers of one run and the bind groups over them.
pub struct GpuState {
    pub params: wgpu::Buffer,
    pub kin: wgpu::Buffer,
    pub contacts: wgpu::Buffer,
    pub flags: wgpu::Buffer,
    pub bond: wgpu::Buffer,
    pub bond_status: wgpu::Buffer,
    pub bond_static: wgpu::Buffer,
    pub elem_static: wgpu::Buffer,
    /// The bond lists of the elements ([`Model::adj`]).
    pub adj: wgpu::Buffer,
    /// The event append buffer (`event_capacity` [`GpuEvent`]s).
    pub events: wgpu::Buffer,
    /// Event count and overflow flag.
    pub event_meta: wgpu::Buffer,
    /// One [`Measure`] row per compressive step of a batch.
    pub measures: wgpu::Buffer,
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

/// How the state arrays the kernels write are created: bound as storage, read back, written.
pub(crate) const STATE_USAGE: wgpu::BufferUsages = wgpu::BufferUsages::STORAGE
    .union(wgpu::BufferUsages::COPY_SRC)
    .union(wgpu::BufferUsages::COPY_DST);

/// A buffer holding `contents`; 16 zero bytes for none (an empty array still needs a buffer to bind).
pub(crate) fn buffer_with(
    device: &wgpu::Device,
    label: &str,
    contents: &[u8],
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: if contents.is_empty() {
            &[0; 16]
        } else {
            contents
        },
        usage,
    })
}

/// A buffer of `size` bytes, at least 16, its contents left to the first write.
pub(crate) fn buffer_of(
    device: &wgpu::Device,
    label: &str,
    size: u64,
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16),
        usage,
        mapped_at_creation: false,
    })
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
        let p = &model.params;
        GpuParams {
            kn: p.kn,
            ks: p.ks,
            fb: p.fb,
            fs0: p.fs0,
            mu_p: p.mu_p,
            kw: p.kw,
            eta: p.eta,
            mass: p.mass,
            dt: p.dt,
            shrink: p.shrink,
            gravity: p.gravity,
            inv_k: p.inv_k,
            max_compactions: p.max_compactions,
            n_elements: model.elements() as u32,
            n_bonds: model.bonds() as u32,
            event_capacity,
        }
    }
}

/// Events one batch may append: more raise the overflow flag, which is an error, never a silent loss.
fn event_capacity(gpu: &GpuContext, n_elements: u32, n_bonds: u32) -> u32 {
    let event_bytes = std::mem::size_of::<GpuEvent>() as u64;
    ((n_elements + n_bonds) as u64)
        .max(65536)
        .min(gpu.limits.max_storage_buffer_binding_size / event_bytes) as u32
}

/// Refuses a scene, with the numbers, if a buffer or a dispatch exceeds the adapter's limits.
fn check_fits(gpu: &GpuContext, n_elements: u32, n_bonds: u32, step_slots: u64) -> Result<()> {
    let event_capacity = event_capacity(gpu, n_elements, n_bonds);
    let sizes = [
        (
            "bond forces",
            n_bonds as u64 * std::mem::size_of::<BondForce<f32>>() as u64,
        ),
        (
            "element kinematics",
            n_elements as u64 * std::mem::size_of::<Kin<f32>>() as u64,
        ),
        (
            "element statics",
            n_elements as u64 * std::mem::size_of::<ElemStatic>() as u64,
        ),
        (
            "events",
            event_capacity as u64 * std::mem::size_of::<GpuEvent>() as u64,
        ),
        ("step contexts", step_slots * CTX_STRIDE),
    ];
    for (what, bytes) in sizes {
        let limit = gpu
            .limits
            .max_storage_buffer_binding_size
            .min(gpu.limits.max_buffer_size);
        if bytes > limit {
            return Err(Error::Gpu(format!(
                "scene too large for {}: the {what} buffer needs {bytes} bytes, the adapter allows {limit} \
                 ({} elements, {} bonds)",
                gpu.describe(),
                n_elements,
                n_bonds
            )));
        }
    }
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
        let event_capacity = event_capacity(gpu, n_elements, n_bonds);
        let device = &gpu.device;
        let init =
            |label: &str, contents: &[u8], usage| buffer_with(device, label, contents, usage);
        let rw = STATE_USAGE;
        let empty = |label: &str, size: u64, usage| buffer_of(device, label, size, usage);
        let statics =
            |label: &str, contents: &[u8]| init(label, contents, wgpu::BufferUsages::STORAGE);
        let (bonds, elems) = pack_statics(model);
        let params = init(
            "params",
            bytemuck::bytes_of(&GpuParams::of(model, event_capacity)),
            wgpu::BufferUsages::UNIFORM,
        );
        let kin = init("kin", bytemuck::cast_slice(&state.kin), rw);
        let contacts = init("contacts", bytemuck::cast_slice(&state.contacts), rw);
        let flags = init("flags", bytemuck::cast_slice(&state.flags), rw);
        let bond = init("bond", bytemuck::cast_slice(&state.bond), rw);
        let bond_status = init("status", bytemuck::cast_slice(&state.bond_status), rw);
        let events = empty(
            "events",
            event_capacity as u64 * std::mem::size_of::<GpuEvent>() as u64,
            rw,
        );
        let event_meta = empty("event meta", 12, rw);
        let measures = empty("measures", rows * std::mem::size_of::<Measure>() as u64, rw);
        let step_ctx = empty(
            "step ctx",
            step_slots * CTX_STRIDE,
            wgpu::BufferUsages::UNIFORM
                | wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_DST,
        );
        let bond_static = statics("bond statics", bytemuck::cast_slice(&bonds));
        let elem_static = statics("element statics", bytemuck::cast_slice(&elems));
        let adj = statics("bond lists", bytemuck::cast_slice(&model.adj));
        let buffer = |name: &str| -> &wgpu::Buffer {
            match name {
                "params" => &params,
                "kin" => &kin,
                "contacts" => &contacts,
                "flags" => &flags,
                "bond" => &bond,
                "bond_status" => &bond_status,
                "bond_static" => &bond_static,
                "elem_static" => &elem_static,
                "adj" => &adj,
                "events" => &events,
                "event_meta" => &event_meta,
                "measures" => &measures,
                "step_slots" => &step_ctx,
                _ => panic!("binding {name} has no buffer"),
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
            kin,
            contacts,
            flags,
            bond,
            bond_status,
            bond_static,
            elem_static,
            adj,
            events,
            event_meta,
            measures,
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
        let write = |buf: &wgpu::Buffer, bytes: &[u8]| {
            if !bytes.is_empty() {
                queue.write_buffer(buf, 0, bytes);
            }
        };
        write(&self.kin, bytemuck::cast_slice(&state.kin));
        write(&self.contacts, bytemuck::cast_slice(&state.contacts));
        write(&self.flags, bytemuck::cast_slice(&state.flags));
        write(&self.bond, bytemuck::cast_slice(&state.bond));
        write(&self.bond_status, bytemuck::cast_slice(&state.bond_status));
    }
}
