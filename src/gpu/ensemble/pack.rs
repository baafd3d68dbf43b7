//! Many scenes of the same switches in one set of buffers: their arrays end to end, their
//! statics re-indexed into the packed arrays, one [`GpuMember`] each; one dispatch of one
//! workgroup per member runs one compressive step of all of them, and a batch's dispatches go
//! in one compute pass.
//!
//! Packed indices are the member's own plus its offsets (`e0` for elements, `b0` for bonds,
//! `a0` for bond-list entries). What the kernels write that names a bond (an element's
//! compaction `event` and `runner` codes, a compaction's `code` and `runner`) is therefore
//! packed too, and converted back here on the way out ([`Pack::read_state`],
//! [`Pack::read_batch`]) and forth on the way in ([`Pack::write_state`]), so that a member's
//! state, events and rows are, bit for bit, those of its own single-scene run.

use crate::base::device::GpuContext;
use crate::base::error::{Error, Result};
use crate::gpu::arrays::{self, check_sizes, Arrays, Contents};
use crate::gpu::kernels::{
    bind_group, EnsembleKernels, ENSEMBLE_BINDINGS, STATE_GROUP, STEP_CTX_GROUP,
};
use crate::gpu::layout::{
    BondStatic, ElemStatic, GpuEvent, GpuMember, GpuParams, GpuStepCtx, Measure, CTX_STRIDE,
    EVENT_COMPACTION,
};
use crate::gpu::readback::{self, read_vec};
use crate::gpu::record::step_contexts_at;
use crate::gpu::state::{buffer_of, buffer_with, pack_statics, STATE_USAGE};
use crate::model::setup::Setup;
use crate::model::state::{ElemFlags, State, WALL_EVENT};

/// Where one member sits in the packed buffers.
#[derive(Debug, Clone, Copy)]
pub struct Place {
    pub e0: u32,
    pub b0: u32,
    pub n_elements: u32,
    pub n_bonds: u32,
    /// Its first time step in the step-context buffer (room for a whole batch).
    pub slot0: u32,
    pub substeps: u32,
    pub params: GpuParams,
}

/// One member's events and measure rows of a batch, or why its dispatch did not complete.
pub type MemberBatch = std::result::Result<(Vec<GpuEvent>, Vec<Measure>), String>;

/// What one member runs in a batch: compressive steps `first..first + count`, after
/// `steps_done` time steps.
#[derive(Debug, Clone, Copy)]
pub struct Want {
    pub first: u64,
    pub count: u64,
    pub steps_done: u64,
}

/// The buffers and kernel of one pack.
pub struct Pack {
    kernels: EnsembleKernels,
    pub places: Vec<Place>,
    buffers: Buffers,
    group: wgpu::BindGroup,
    /// Binds one batch row (at a dynamic offset).
    row_group: wgpu::BindGroup,
    event_capacity: u32,
    /// Measure rows per member (a batch's compressive steps at most).
    rows: u64,
}

/// A bond code (`1 + bond`, or a wall's, or 0) moved by `by` bonds.
fn shift_code(code: u32, by: i64) -> u32 {
    if code == 0 || code & WALL_EVENT != 0 {
        code
    } else {
        (code as i64 + by) as u32
    }
}

fn shift_flags(flags: &mut [ElemFlags], by: i64) {
    for f in flags {
        f.event = shift_code(f.event, by);
        f.runner = shift_code(f.runner, by);
    }
}

/// The members' statics and initial states end to end, each re-indexed by its offsets.
struct Gathered {
    places: Vec<Place>,
    bonds: Vec<BondStatic>,
    elems: Vec<ElemStatic>,
    adj: Vec<u32>,
    state: State<f32>,
    /// Step-context slots of all members: a batch's time steps each.
    slots: u64,
    /// Every element and bond of every member.
    want_events: u64,
}

impl Gathered {
    fn of(setups: &[&Setup], rows: u64) -> Gathered {
        let mut places = Vec::with_capacity(setups.len());
        let (mut bonds, mut elems, mut adj) = (Vec::new(), Vec::new(), Vec::new());
        let mut state = State::<f32> {
            kin: Vec::new(),
            contacts: Vec::new(),
            flags: Vec::new(),
            bond: Vec::new(),
            bond_status: Vec::new(),
        };
        let (mut slots, mut want_events) = (0u64, 0u64);
        for s in setups {
            let model = s.model::<f32>();
            let init = s.initial_state(&model);
            let (e0, b0, a0) = (elems.len() as u32, bonds.len() as u32, adj.len() as u32);
            let (mut b, mut e) = pack_statics(&model);
            for x in &mut b {
                x.i += e0;
                x.j += e0;
            }
            for x in &mut e {
                x.adj_start += a0;
                x.adj_end += a0;
            }
            bonds.extend(b);
            elems.extend(e);
            // An entry is `bond << 1 | end`.
            adj.extend(model.adj.iter().map(|&entry| entry + (b0 << 1)));
            let mut flags = init.flags.clone();
            shift_flags(&mut flags, b0 as i64);
            state.kin.extend(init.kin);
            state.contacts.extend(init.contacts);
            state.flags.extend(flags);
            state.bond.extend(init.bond);
            state.bond_status.extend(init.bond_status);
            let substeps = s.scene.loading.substeps;
            places.push(Place {
                e0,
                b0,
                n_elements: model.elements() as u32,
                n_bonds: model.bonds() as u32,
                slot0: slots as u32,
                substeps,
                params: GpuParams::of(&model, 0),
            });
            slots += rows * substeps as u64;
            want_events += (model.elements() + model.bonds()) as u64;
        }
        Gathered {
            places,
            bonds,
            elems,
            adj,
            state,
            slots,
            want_events,
        }
    }

    /// The event buffer's capacity, also written into every member's parameters.
    fn set_event_capacity(&mut self, gpu: &GpuContext) -> u32 {
        // As for one scene: room for every element and bond to have an event in one batch.
        let event_capacity = arrays::event_capacity(gpu, self.want_events);
        for p in &mut self.places {
            p.params.event_capacity = event_capacity;
        }
        event_capacity
    }

    /// Refuses, with the numbers, a pack whose buffers or dispatch exceed the adapter's limits.
    fn check_fits(&self, gpu: &GpuContext, rows: u64, event_capacity: u32) -> Result<()> {
        let n = self.places.len() as u64;
        let (elems, bonds) = (self.elems.len() as u64, self.bonds.len() as u64);
        let mut sizes = arrays::sizes(elems, bonds, event_capacity).to_vec();
        sizes.push((
            "step contexts",
            self.slots * std::mem::size_of::<GpuStepCtx>() as u64,
        ));
        sizes.push(("measures", n * rows * std::mem::size_of::<Measure>() as u64));
        check_sizes(gpu, &sizes, |what, bytes, limit| {
            format!(
                "ensemble of {n} scenes too large for {}: the {what} buffer needs {bytes} bytes, \
                 the adapter allows {limit} (run fewer scenes at a time)",
                gpu.describe()
            )
        })?;
        if n > gpu.limits.max_compute_workgroups_per_dimension as u64 {
            return Err(Error::Gpu(format!(
                "ensemble of {n} scenes: one workgroup each, the adapter allows {} per dispatch",
                gpu.limits.max_compute_workgroups_per_dimension
            )));
        }
        Ok(())
    }
}

/// Every buffer of a pack: the arrays a scene has too, and the pack's own.
struct Buffers {
    arrays: Arrays,
    members: wgpu::Buffer,
    member_steps: wgpu::Buffer,
    progress: wgpu::Buffer,
    batch_rows: wgpu::Buffer,
}

impl Buffers {
    fn create(device: &wgpu::Device, g: &Gathered, event_capacity: u32, rows: u64) -> Buffers {
        let n = g.places.len() as u64;
        let read_only = wgpu::BufferUsages::STORAGE;
        let contents = Contents {
            state: &g.state,
            bonds: &g.bonds,
            elems: &g.elems,
            adj: &g.adj,
        };
        Buffers {
            arrays: Arrays::create(device, "ensemble", &contents, event_capacity, n * rows),
            members: buffer_of(
                device,
                "ensemble members",
                n * std::mem::size_of::<GpuMember>() as u64,
                read_only | wgpu::BufferUsages::COPY_DST,
            ),
            member_steps: buffer_of(
                device,
                "ensemble step contexts",
                g.slots * std::mem::size_of::<GpuStepCtx>() as u64,
                read_only | wgpu::BufferUsages::COPY_DST,
            ),
            progress: buffer_of(device, "ensemble progress", n * 4, STATE_USAGE),
            batch_rows: buffer_with(
                device,
                "ensemble batch rows",
                &batch_row_bytes(rows),
                wgpu::BufferUsages::UNIFORM,
            ),
        }
    }

    /// The state group: every buffer but the batch rows, by binding name.
    fn state_group(&self, device: &wgpu::Device, kernels: &EnsembleKernels) -> wgpu::BindGroup {
        let buffer = |name: &str| -> &wgpu::Buffer {
            match name {
                "members" => &self.members,
                "progress" => &self.progress,
                "member_steps" => &self.member_steps,
                _ => self
                    .arrays
                    .named(name)
                    .unwrap_or_else(|| panic!("binding {name} has no ensemble buffer")),
            }
        };
        bind_group(
            device,
            &kernels.layout,
            &ENSEMBLE_BINDINGS,
            STATE_GROUP,
            "ensemble",
            buffer,
        )
    }

    /// The row group's one binding, `batch_row`: one row's slot of the buffer.
    fn row_group(&self, device: &wgpu::Device, kernels: &EnsembleKernels) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("ensemble batch row"),
            layout: &kernels.row_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &self.batch_rows,
                    offset: 0,
                    size: wgpu::BufferSize::new(16),
                }),
            }],
        })
    }
}

/// Batch row k's index at k · CTX_STRIDE, the minimum dynamic-offset alignment.
fn batch_row_bytes(rows: u64) -> Vec<u8> {
    let mut row_bytes = vec![0u8; (rows * CTX_STRIDE) as usize];
    for k in 0..rows {
        let at = (k * CTX_STRIDE) as usize;
        row_bytes[at..at + 4].copy_from_slice(&(k as u32).to_le_bytes());
    }
    row_bytes
}

impl Pack {
    /// Packs `setups` (all of the same switches) with their initial states and room for `rows`
    /// compressive steps per member per batch; refuses, with the numbers, a pack whose buffers
    /// exceed the adapter's limits.
    pub fn upload(gpu: &GpuContext, setups: &[&Setup], rows: u64) -> Result<Pack> {
        let switches = &setups[0].switches;
        debug_assert!(setups.iter().all(|s| &s.switches == switches));
        let mut gathered = Gathered::of(setups, rows);
        let event_capacity = gathered.set_event_capacity(gpu);
        gathered.check_fits(gpu, rows, event_capacity)?;
        let device = &gpu.device;
        let kernels = EnsembleKernels::new(device, switches);
        let buffers = Buffers::create(device, &gathered, event_capacity, rows);
        let group = buffers.state_group(device, &kernels);
        let row_group = buffers.row_group(device, &kernels);
        Ok(Pack {
            kernels,
            places: gathered.places,
            buffers,
            group,
            row_group,
            event_capacity,
            rows,
        })
    }

    /// Writes the member table and step contexts of a batch (`wants[m]`: what member `m` runs,
    /// None: it sits the batch out) and records its one dispatch.
    pub fn record(
        &self,
        gpu: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        setups: &[&Setup],
        wants: &[Option<Want>],
    ) {
        let q = &gpu.queue;
        let stride = std::mem::size_of::<GpuStepCtx>() as u64;
        let mut table = Vec::with_capacity(self.places.len());
        for (m, (p, w)) in self.places.iter().zip(wants).enumerate() {
            let rows = w.map_or(0, |w| w.count);
            debug_assert!(rows <= self.rows);
            if let Some(w) = w {
                let ctx = step_contexts_at(setups[m], w.first, w.count, w.steps_done, stride);
                q.write_buffer(&self.buffers.member_steps, p.slot0 as u64 * stride, &ctx);
            }
            table.push(GpuMember {
                params: p.params,
                e0: p.e0,
                b0: p.b0,
                slot0: p.slot0,
                substeps: p.substeps,
                rows: rows as u32,
                row0: (m as u64 * self.rows) as u32,
                ..Default::default()
            });
        }
        let rows = table.iter().map(|m| m.rows).max().unwrap_or(0);
        q.write_buffer(&self.buffers.members, 0, bytemuck::cast_slice(&table));
        q.write_buffer(
            &self.buffers.arrays.event_meta,
            0,
            bytemuck::cast_slice(&[0u32; 3]),
        );
        q.write_buffer(&self.buffers.progress, 0, &vec![0u8; table.len() * 4]);
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("ensemble batch"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&self.kernels.ensemble_steps);
        pass.set_bind_group(STATE_GROUP, &self.group, &[]);
        for k in 0..rows {
            pass.set_bind_group(
                STEP_CTX_GROUP,
                &self.row_group,
                &[(k as u64 * CTX_STRIDE) as u32],
            );
            pass.dispatch_workgroups(self.places.len() as u32, 1, 1);
        }
    }

    /// After the batch's submission: each member's events (sorted as a scene's, in its own
    /// indices) and measure rows (`wants[m].count` of them).
    /// A member whose dispatch the adapter cut short gets its own error (the others' results
    /// stand: their ranges of the buffers are untouched); an overflowed event buffer fails
    /// the whole pack.
    pub fn read_batch(&self, gpu: &GpuContext, wants: &[Option<Want>]) -> Result<Vec<MemberBatch>> {
        let meta: Vec<u32> = read_vec(gpu, &self.buffers.arrays.event_meta, 2)?;
        if meta[1] != 0 {
            return Err(Error::Gpu(format!(
                "the ensemble's event buffer overflowed: {} events in one batch, capacity {}",
                meta[0], self.event_capacity
            )));
        }
        let done: Vec<u32> = read_vec(gpu, &self.buffers.progress, self.places.len())?;
        let raw: Vec<GpuEvent> = read_vec(gpu, &self.buffers.arrays.events, meta[0] as usize)?;
        let all_rows: Vec<Measure> = read_vec(
            gpu,
            &self.buffers.arrays.measures,
            self.places.len() * self.rows as usize,
        )?;
        let mut out: Vec<(Vec<GpuEvent>, Vec<Measure>)> = wants
            .iter()
            .enumerate()
            .map(|(m, w)| {
                let first = m * self.rows as usize;
                let n = w.map_or(0, |w| w.count) as usize;
                (Vec::new(), all_rows[first..first + n].to_vec())
            })
            .collect();
        for mut e in raw {
            let compaction = e.kind == EVENT_COMPACTION;
            // Places are in packed order: the member is the last one starting at or below the index.
            let m = self
                .places
                .partition_point(|p| if compaction { p.e0 } else { p.b0 } <= e.index)
                - 1;
            let p = &self.places[m];
            if compaction {
                e.index -= p.e0;
                e.code = shift_code(e.code, -(p.b0 as i64));
                e.runner = shift_code(e.runner, -(p.b0 as i64));
            } else {
                e.index -= p.b0;
            }
            out[m].0.push(e);
        }
        for (events, _) in &mut out {
            readback::sort_events(events);
        }
        Ok(out
            .into_iter()
            .enumerate()
            .map(|(m, r)| {
                let rows = wants[m].map_or(0, |w| w.count) as u32;
                if done[m] == rows {
                    Ok(r)
                } else {
                    Err(format!(
                        "the adapter cut an ensemble dispatch short: {} of {rows} compressive \
                         steps ({} time steps each) completed in a batch; run the sweep with \
                         --no-ensemble",
                        done[m], self.places[m].substeps
                    ))
                }
            })
            .collect())
    }

    /// Member `m`'s state, in its own indices.
    pub fn read_state(&self, gpu: &GpuContext, m: usize) -> Result<State<f32>> {
        let p = &self.places[m];
        let elements = (p.e0 as usize, p.n_elements as usize);
        let bonds = (p.b0 as usize, p.n_bonds as usize);
        let mut state = self.buffers.arrays.read_state(gpu, elements, bonds)?;
        shift_flags(&mut state.flags, -(p.b0 as i64));
        Ok(state)
    }

    /// Writes `state` (in member `m`'s own indices, of its sizes) into its place.
    pub fn write_state(&self, gpu: &GpuContext, m: usize, state: &State<f32>) {
        let p = &self.places[m];
        let mut packed = state.clone();
        shift_flags(&mut packed.flags, p.b0 as i64);
        self.buffers
            .arrays
            .write_state(&gpu.queue, p.e0, p.b0, &packed);
    }
}
