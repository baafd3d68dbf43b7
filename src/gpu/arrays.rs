//! The buffers a scene and an ensemble pack have in common, under the binding names both bind
//! them by ([`super::kernels::BINDINGS`], [`super::kernels::ENSEMBLE_BINDINGS`]): created,
//! named, read and written in one place, so that a new state array is added once for both.
//! One scene's buffers ([`super::state::GpuState`]) add its parameters and step contexts; a
//! pack's ([`super::ensemble::pack`]) its member table, step contexts, progress and batch rows.

use super::buffers::{buffer_of, buffer_with, read_range, STATE_USAGE};
use super::layout::{BondStatic, ElemStatic, GpuEvent, Measure};
use crate::base::device::GpuContext;
use crate::base::error::{Error, Result};
use crate::model::state::{BondForce, ElemFlags, Kin, State, StepContacts};

/// What the arrays are made from: the initial state and the statics, all in the indices the
/// kernels use (a pack's already shifted by each member's offsets).
pub struct Contents<'a> {
    pub state: &'a State<f32>,
    pub bonds: &'a [BondStatic],
    pub elems: &'a [ElemStatic],
    pub adj: &'a [u32],
}

/// The state arrays the kernels write, the statics they read, the event log and the measures.
pub struct Arrays {
    pub kin: wgpu::Buffer,
    pub contacts: wgpu::Buffer,
    pub flags: wgpu::Buffer,
    pub bond: wgpu::Buffer,
    pub bond_status: wgpu::Buffer,
    pub bond_static: wgpu::Buffer,
    pub elem_static: wgpu::Buffer,
    /// The bond lists of the elements ([`crate::model::state::Model::adj`]).
    pub adj: wgpu::Buffer,
    /// The event append buffer (`event_capacity` [`GpuEvent`]s).
    pub events: wgpu::Buffer,
    /// Event count, overflow flag, and the compressive steps a fused batch completed.
    pub event_meta: wgpu::Buffer,
    /// `measure_rows` [`Measure`] rows.
    pub measures: wgpu::Buffer,
}

impl Arrays {
    /// The buffers of `c`, labelled `"{label} kin"` and so on, with room for `event_capacity`
    /// events and `measure_rows` rows.
    pub fn create(
        device: &wgpu::Device,
        label: &str,
        c: &Contents<'_>,
        event_capacity: u32,
        measure_rows: u64,
    ) -> Arrays {
        let name = |what: &str| format!("{label} {what}");
        let rw = STATE_USAGE;
        let init =
            |what: &str, contents: &[u8], usage| buffer_with(device, &name(what), contents, usage);
        let empty = |what: &str, size: u64| buffer_of(device, &name(what), size, rw);
        let statics =
            |what: &str, contents: &[u8]| init(what, contents, wgpu::BufferUsages::STORAGE);
        Arrays {
            kin: init("kin", bytemuck::cast_slice(&c.state.kin), rw),
            contacts: init("contacts", bytemuck::cast_slice(&c.state.contacts), rw),
            flags: init("flags", bytemuck::cast_slice(&c.state.flags), rw),
            bond: init("bond", bytemuck::cast_slice(&c.state.bond), rw),
            bond_status: init("status", bytemuck::cast_slice(&c.state.bond_status), rw),
            bond_static: statics("bond statics", bytemuck::cast_slice(c.bonds)),
            elem_static: statics("element statics", bytemuck::cast_slice(c.elems)),
            adj: statics("bond lists", bytemuck::cast_slice(c.adj)),
            events: empty("events", event_capacity as u64 * EVENT_BYTES),
            event_meta: empty("event meta", 12),
            measures: empty("measures", measure_rows * size_of::<Measure>() as u64),
        }
    }

    /// The buffer bound as `binding`, if it is one of these.
    pub fn named(&self, binding: &str) -> Option<&wgpu::Buffer> {
        Some(match binding {
            "kin" => &self.kin,
            "contacts" => &self.contacts,
            "flags" => &self.flags,
            "bond" => &self.bond,
            "bond_status" => &self.bond_status,
            "bond_static" => &self.bond_static,
            "elem_static" => &self.elem_static,
            "adj" => &self.adj,
            "events" => &self.events,
            "event_meta" => &self.event_meta,
            "measures" => &self.measures,
            _ => return None,
        })
    }

    /// Elements `e0..e0 + ne` and bonds `b0..b0 + nb` of the state, as stored (a pack's bond
    /// codes still shifted).
    pub fn read_state(
        &self,
        gpu: &GpuContext,
        (e0, ne): (usize, usize),
        (b0, nb): (usize, usize),
    ) -> Result<State<f32>> {
        Ok(State {
            kin: read_range::<Kin<f32>>(gpu, &self.kin, e0, ne)?,
            contacts: read_range::<StepContacts<f32>>(gpu, &self.contacts, e0, ne)?,
            flags: read_range::<ElemFlags>(gpu, &self.flags, e0, ne)?,
            bond: read_range::<BondForce<f32>>(gpu, &self.bond, b0, nb)?,
            bond_status: read_range::<u32>(gpu, &self.bond_status, b0, nb)?,
        })
    }

    /// Writes `state` from element `e0` and bond `b0` on (a pack's bond codes already shifted).
    pub fn write_state(&self, queue: &wgpu::Queue, e0: u32, b0: u32, state: &State<f32>) {
        fn write<T: bytemuck::Pod>(q: &wgpu::Queue, buf: &wgpu::Buffer, first: u32, items: &[T]) {
            if !items.is_empty() {
                let at = first as u64 * size_of::<T>() as u64;
                q.write_buffer(buf, at, bytemuck::cast_slice(items));
            }
        }
        write(queue, &self.kin, e0, &state.kin);
        write(queue, &self.contacts, e0, &state.contacts);
        write(queue, &self.flags, e0, &state.flags);
        write(queue, &self.bond, b0, &state.bond);
        write(queue, &self.bond_status, b0, &state.bond_status);
    }
}

const EVENT_BYTES: u64 = size_of::<GpuEvent>() as u64;

/// The largest buffer the adapter lets a kernel bind.
pub fn buffer_limit(gpu: &GpuContext) -> u64 {
    gpu.limits
        .max_storage_buffer_binding_size
        .min(gpu.limits.max_buffer_size)
}

/// Events one batch may append when `want` could happen in it (every element and bond of the
/// scene or pack): more raise the overflow flag, which is an error, never a silent loss.
pub fn event_capacity(gpu: &GpuContext, want: u64) -> u32 {
    want.max(65_536).min(buffer_limit(gpu) / EVENT_BYTES) as u32
}

/// The sizes of the arrays that grow with the scene, for the adapter check: bond forces,
/// element kinematics and statics, events.
pub fn sizes(n_elements: u64, n_bonds: u64, event_capacity: u32) -> [(&'static str, u64); 4] {
    [
        ("bond forces", n_bonds * size_of::<BondForce<f32>>() as u64),
        (
            "element kinematics",
            n_elements * size_of::<Kin<f32>>() as u64,
        ),
        (
            "element statics",
            n_elements * size_of::<ElemStatic>() as u64,
        ),
        ("events", event_capacity as u64 * EVENT_BYTES),
    ]
}

/// The first of `sizes` over the adapter's buffer limit, as the error `refuse` words.
pub fn check_sizes(
    gpu: &GpuContext,
    sizes: &[(&str, u64)],
    refuse: impl Fn(&str, u64, u64) -> String,
) -> Result<()> {
    let limit = buffer_limit(gpu);
    match sizes.iter().find(|(_, bytes)| *bytes > limit) {
        Some(&(what, bytes)) => Err(Error::Gpu(refuse(what, bytes, limit))),
        None => Ok(()),
    }
}
