//! The GPU backend: state in storage buffers for the whole run, many time steps per submission.
//!
//! A batch of compressive steps is one compute pass: per time step a
//! `bond_phase` and an `element_phase` dispatch (the per-step context comes
//! through a dynamic uniform offset), per compressive step one `measure`
//! dispatch. The host reads back only the measure rows and the events.

use std::collections::VecDeque;

use wgpu::util::DeviceExt;

use super::context::GpuContext;
use super::layout::{self, GpuPath, CTX_STRIDE};
use super::shaders;
use crate::checkpoint::AnyState;
use crate::engine::{check_state, step_ctx, Engine, Event, EventKind};
use crate::error::{Error, Result};
use crate::measure::Row;
use crate::setup::Setup;
use crate::state::{status, Aux, BondForce, ElemFlags, Kin, Model, State, WALL_EVENT};

/// Compressive steps per submission.
const BATCH: u64 = 20;

struct Buffers {
    params: wgpu::Buffer,
    kin: wgpu::Buffer,
    aux: wgpu::Buffer,
    flags: wgpu::Buffer,
    bond: wgpu::Buffer,
    status: wgpu::Buffer,
    events: wgpu::Buffer,
    meta: wgpu::Buffer,
    measures: wgpu::Buffer,
    ctx: wgpu::Buffer,
}

/// One compressive step's results waiting to be handed out.
struct Done {
    cs: u64,
    row: Row,
    events: Vec<Event>,
    measure: layout::Measure,
}

pub struct GpuEngine {
    gpu: GpuContext,
    bond_pipe: wgpu::ComputePipeline,
    elem_pipe: wgpu::ComputePipeline,
    measure_pipe: wgpu::ComputePipeline,
    fused_pipe: wgpu::ComputePipeline,
    path: GpuPath,
    bg0: wgpu::BindGroup,
    bg1: wgpu::BindGroup,
    buf: Buffers,
    n_elements: u32,
    n_bonds: u32,
    event_capacity: u32,
    steps_done: u64,
    horizon: u64,
    done: VecDeque<Done>,
    current: Option<Done>,
    compactions: Vec<u32>,
    broken: usize,
}

fn storage(read_only: bool, binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn uniform(binding: u32, dynamic: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: dynamic,
            min_binding_size: None,
        },
        count: None,
    }
}

impl GpuEngine {
    /// Uploads the scene with the path [`GpuEngine::choose_path`] picks.
    pub fn new(setup: &Setup, adapter: Option<&str>) -> Result<GpuEngine> {
        Self::with_path(setup, adapter, None)
    }

    /// The fused path where the scene fits one workgroup's reach and the adapter is a real GPU
    /// (small scenes are then bound by dispatch latency); many dispatches otherwise. On a CPU
    /// adapter such as lavapipe one workgroup runs on one core, so dispatches win there.
    pub fn choose_path(info: &wgpu::AdapterInfo, elements: usize) -> GpuPath {
        if info.device_type != wgpu::DeviceType::Cpu && elements <= 8192 {
            GpuPath::Fused
        } else {
            GpuPath::Dispatches
        }
    }

    /// Uploads the scene; refuses it with the numbers if a buffer exceeds the adapter's limits.
    pub fn with_path(
        setup: &Setup,
        adapter: Option<&str>,
        path: Option<GpuPath>,
    ) -> Result<GpuEngine> {
        let gpu = GpuContext::new(adapter)?;
        let path = path.unwrap_or_else(|| Self::choose_path(&gpu.info, setup.lattice.len()));
        let model = setup.model::<f32>();
        let state = setup.initial_state(&model);
        let n_elements = model.elements() as u32;
        let n_bonds = model.bonds() as u32;
        let substeps = setup.scene.loading.substeps as u64;
        // Events of one batch; more raise the overflow flag, which is an error, never a silent loss.
        let event_bytes = std::mem::size_of::<layout::Event>() as u64;
        let event_capacity = ((n_elements + n_bonds) as u64)
            .max(65536)
            .min(gpu.limits.max_storage_buffer_binding_size / event_bytes)
            as u32;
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
                n_elements as u64 * std::mem::size_of::<layout::ElemStatic>() as u64,
            ),
            (
                "events",
                event_capacity as u64 * std::mem::size_of::<layout::Event>() as u64,
            ),
            ("step contexts", BATCH * substeps * CTX_STRIDE),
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
        let buf = Self::buffers(&gpu, &model, &state, event_capacity, substeps);
        let device = &gpu.device;
        let mut entries = vec![uniform(0, false)];
        for b in 1..=12 {
            entries.push(storage(matches!(b, 6..=8 | 12), b));
        }
        let bgl0 = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("state"),
            entries: &entries,
        });
        let bgl1 = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("step ctx"),
            entries: &[uniform(0, true)],
        });
        let statics = Self::statics(device, &model);
        fn bind(b: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding: b,
                resource: buffer.as_entire_binding(),
            }
        }
        let bg0 = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("state"),
            layout: &bgl0,
            entries: &[
                bind(0, &buf.params),
                bind(1, &buf.kin),
                bind(2, &buf.aux),
                bind(3, &buf.flags),
                bind(4, &buf.bond),
                bind(5, &buf.status),
                bind(6, &statics[0]),
                bind(7, &statics[1]),
                bind(8, &statics[2]),
                bind(9, &buf.events),
                bind(10, &buf.meta),
                bind(11, &buf.measures),
                bind(12, &buf.ctx),
            ],
        });
        let bg1 = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("step ctx"),
            layout: &bgl1,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &buf.ctx,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<layout::StepCtx>() as u64),
                }),
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("cbdem"),
            bind_group_layouts: &[Some(&bgl0), Some(&bgl1)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("cbdem kernels"),
            source: wgpu::ShaderSource::Wgsl(shaders::source().into()),
        });
        let constants = shaders::constants(&setup.switches);
        let pipe = |entry: &str| {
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
        let (bond_pipe, elem_pipe, measure_pipe, fused_pipe) = (
            pipe("bond_phase"),
            pipe("element_phase"),
            pipe("measure"),
            pipe("fused_steps"),
        );
        Ok(GpuEngine {
            bond_pipe,
            elem_pipe,
            measure_pipe,
            fused_pipe,
            path,
            bg0,
            bg1,
            buf,
            n_elements,
            n_bonds,
            event_capacity,
            steps_done: 0,
            horizon: setup.scene.loading.compressive_steps,
            done: VecDeque::new(),
            current: None,
            compactions: vec![0; n_elements as usize],
            broken: 0,
            gpu,
        })
    }

    fn buffers(
        gpu: &GpuContext,
        model: &Model<f32>,
        state: &State<f32>,
        event_capacity: u32,
        substeps: u64,
    ) -> Buffers {
        let device = &gpu.device;
        let p = &model.params;
        let params = layout::Params {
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
        };
        let init = |label: &str, contents: &[u8], usage: wgpu::BufferUsages| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let rw = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST;
        let empty = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage,
                mapped_at_creation: false,
            })
        };
        Buffers {
            params: init(
                "params",
                bytemuck::bytes_of(&params),
                wgpu::BufferUsages::UNIFORM,
            ),
            kin: init("kin", bytemuck::cast_slice(&state.kin), rw),
            aux: init("aux", bytemuck::cast_slice(&state.aux), rw),
            flags: init("flags", bytemuck::cast_slice(&state.flags), rw),
            bond: init("bond", bytemuck::cast_slice(&state.bond), rw),
            status: init("status", bytemuck::cast_slice(&state.bond_status), rw),
            events: empty("events", event_capacity as u64 * 32, rw),
            meta: empty("event meta", 8, rw),
            measures: empty(
                "measures",
                BATCH * std::mem::size_of::<layout::Measure>() as u64,
                rw,
            ),
            ctx: empty(
                "step ctx",
                BATCH * substeps * CTX_STRIDE,
                wgpu::BufferUsages::UNIFORM
                    | wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST,
            ),
        }
    }

    /// Bond statics, element statics and the bond lists, packed from the model.
    fn statics(device: &wgpu::Device, model: &Model<f32>) -> [wgpu::Buffer; 3] {
        let bonds: Vec<layout::BondStatic> = (0..model.bonds())
            .map(|b| layout::BondStatic {
                i: model.bond_ends[b][0],
                j: model.bond_ends[b][1],
                r0: model.bond_r0[b],
                l0: model.bond_geo[b][0],
                overlap0: model.bond_geo[b][1],
            })
            .collect();
        let elems: Vec<layout::ElemStatic> = (0..model.elements())
            .map(|i| layout::ElemStatic {
                gap: model.elem_gap[i],
                ff: model.elem_ff[i],
                inv_k: model.elem_inv_k[i],
                adj_start: model.adj_start[i],
                adj_end: model.adj_start[i + 1],
                fixed: model.elem_fixed[i],
                ..Default::default()
            })
            .collect();
        let init = |label: &str, contents: &[u8]| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: if contents.is_empty() {
                    &[0; 16]
                } else {
                    contents
                },
                usage: wgpu::BufferUsages::STORAGE,
            })
        };
        [
            init("bond statics", bytemuck::cast_slice(&bonds)),
            init("element statics", bytemuck::cast_slice(&elems)),
            init("bond lists", bytemuck::cast_slice(&model.adj)),
        ]
    }

    /// Copies `bytes` bytes of `src` to the host.
    fn read(&self, src: &wgpu::Buffer, bytes: u64) -> Result<Vec<u8>> {
        let device = &self.gpu.device;
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: bytes.max(4),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(src, 0, &staging, 0, bytes);
        self.gpu.queue.submit([enc.finish()]);
        let slice = staging.slice(..);
        slice.map_async(wgpu::MapMode::Read, |_| {});
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(format!("waiting for the device: {e}")))?;
        let data = slice
            .get_mapped_range()
            .map_err(|e| Error::Gpu(format!("mapping a readback buffer: {e:?}")))?
            .to_vec();
        Ok(data)
    }

    fn read_vec<P: bytemuck::Pod>(&self, src: &wgpu::Buffer, count: usize) -> Result<Vec<P>> {
        let bytes = self.read(src, (count * std::mem::size_of::<P>()) as u64)?;
        Ok(bytemuck::pod_collect_to_vec(
            &bytes[..count * std::mem::size_of::<P>()],
        ))
    }

    /// Runs compressive steps `first..first + count` in one submission and queues their results.
    fn run_batch(&mut self, setup: &Setup, first: u64, count: u64) -> Result<()> {
        let substeps = setup.scene.loading.substeps;
        let mut ctx_bytes = vec![0u8; (count * substeps as u64 * CTX_STRIDE) as usize];
        for k in 0..count {
            for s in 0..substeps {
                let (_, c) = step_ctx::<f32>(setup, first + k, s);
                let idx = k * substeps as u64 + s as u64;
                let entry = layout::StepCtx {
                    wall_disp: c.wall_disp,
                    wall_disp_next: c.wall_disp_next,
                    check_cap: c.check_cap as u32,
                    step: (self.steps_done + idx + 1) as u32,
                    row: k as u32,
                    slot: idx as u32,
                };
                let at = (idx * CTX_STRIDE) as usize;
                ctx_bytes[at..at + std::mem::size_of::<layout::StepCtx>()]
                    .copy_from_slice(bytemuck::bytes_of(&entry));
            }
        }
        let q = &self.gpu.queue;
        q.write_buffer(&self.buf.ctx, 0, &ctx_bytes);
        q.write_buffer(&self.buf.meta, 0, bytemuck::cast_slice(&[0u32, 0u32]));
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("compressive steps"),
                timestamp_writes: None,
            });
            pass.set_bind_group(0, &self.bg0, &[]);
            let bond_groups = self.n_bonds.div_ceil(shaders::WORKGROUP);
            let elem_groups = self.n_elements.div_ceil(shaders::WORKGROUP);
            for k in 0..count {
                let offset = |s: u32| ((k * substeps as u64 + s as u64) * CTX_STRIDE) as u32;
                match self.path {
                    GpuPath::Dispatches => {
                        for s in 0..substeps {
                            pass.set_bind_group(1, &self.bg1, &[offset(s)]);
                            if bond_groups > 0 {
                                pass.set_pipeline(&self.bond_pipe);
                                pass.dispatch_workgroups(bond_groups, 1, 1);
                            }
                            pass.set_pipeline(&self.elem_pipe);
                            pass.dispatch_workgroups(elem_groups, 1, 1);
                        }
                    }
                    GpuPath::Fused => {
                        pass.set_bind_group(1, &self.bg1, &[offset(0)]);
                        pass.set_pipeline(&self.fused_pipe);
                        pass.dispatch_workgroups(1, 1, 1);
                    }
                }
                pass.set_pipeline(&self.measure_pipe);
                pass.dispatch_workgroups(1, 1, 1);
            }
        }
        q.submit([enc.finish()]);
        let meta: Vec<u32> = self.read_vec(&self.buf.meta, 2)?;
        if meta[1] != 0 {
            return Err(Error::Gpu(format!(
                "the event buffer overflowed: {} events in compressive steps {first}..{}, capacity {}",
                meta[0],
                first + count - 1,
                self.event_capacity
            )));
        }
        let mut raw: Vec<layout::Event> = self.read_vec(&self.buf.events, meta[0] as usize)?;
        // The append order depends on scheduling; the CPU logs breaks, then compactions, by index.
        raw.sort_by_key(|e| (e.step, e.kind == 0, e.index));
        let measures: Vec<layout::Measure> = self.read_vec(&self.buf.measures, count as usize)?;
        let mut raw = raw.into_iter().peekable();
        for (k, m) in measures.into_iter().enumerate() {
            let cs = first + k as u64;
            let last_step = self.steps_done + (k as u64 + 1) * substeps as u64;
            let disp = setup.wall_disp(cs);
            let (sigma_yy, sigma_xx) = sigma(setup, &m, disp);
            let (eps_yy, eps_xx) = crate::measure::strains(setup, disp);
            let mut events = Vec::new();
            while let Some(e) = raw.next_if(|e| e.step as u64 <= last_step) {
                let kind = match e.kind {
                    0 => EventKind::Compaction,
                    1 => EventKind::BreakTension,
                    _ => EventKind::BreakShear,
                };
                if kind == EventKind::Compaction {
                    self.compactions[e.index as usize] = e.number;
                } else {
                    self.broken += 1;
                }
                events.push(Event {
                    step: e.step as u64,
                    kind,
                    index: e.index as usize,
                    number: e.number,
                    fn_: e.fn_ as f64,
                    fs: e.fs as f64,
                    wall: (kind == EventKind::Compaction && e.wall & WALL_EVENT != 0)
                        .then_some((e.wall & 3) as u8),
                    // The GPU reports σyy at the end of the compressive step, not at the event's time step.
                    sigma_yy: if kind == EventKind::Compaction {
                        sigma_yy
                    } else {
                        f64::NAN
                    },
                    trigger: if kind == EventKind::Compaction {
                        e.wall
                    } else {
                        0
                    },
                    runner: e.runner,
                    runner_r: e.runner_r as f64,
                    settled_fn: f64::NAN,
                });
            }
            let row = Row {
                compressive_step: cs,
                eps_yy,
                eps_xx,
                sigma_yy,
                sigma_xx,
                compacted: self.compactions.iter().filter(|&&c| c > 0).count(),
                compactions: self.compactions.iter().map(|&c| c as u64).sum(),
                broken_bonds: self.broken,
                kinetic: m.kinetic as f64,
            };
            self.done.push_back(Done {
                cs,
                row,
                events,
                measure: m,
            });
        }
        self.steps_done += count * substeps as u64;
        Ok(())
    }

    /// Time steps run so far (those of batches run ahead included).
    pub fn time_steps_done(&self) -> u64 {
        self.steps_done
    }

    pub fn adapter(&self) -> String {
        self.gpu.describe()
    }
}

fn sigma(setup: &Setup, m: &layout::Measure, disp: [f64; 4]) -> (f64, f64) {
    crate::measure::stress_from_wall_forces(setup, m.wall.map(|x| x as f64), disp)
}

impl Engine for GpuEngine {
    fn describe(&self) -> String {
        let path = match self.path {
            GpuPath::Dispatches => "dispatches",
            GpuPath::Fused => "fused",
        };
        format!("gpu f32 {path} {}", self.gpu.describe())
    }

    fn set_horizon(&mut self, last: u64) {
        self.horizon = last;
    }

    fn compressive_step(&mut self, setup: &Setup, cs: u64, events: &mut Vec<Event>) -> Result<()> {
        if self.done.front().is_none_or(|d| d.cs != cs) {
            self.done.clear();
            let count = BATCH.min(self.horizon.max(cs) - cs + 1);
            self.run_batch(setup, cs, count)?;
        }
        let d = self.done.pop_front().expect("a batch was just run");
        events.extend_from_slice(&d.events);
        self.current = Some(d);
        Ok(())
    }

    fn measure(&mut self, _setup: &Setup, _cs: u64) -> Row {
        self.current
            .as_ref()
            .expect("measure after a compressive step")
            .row
    }

    fn state_f64(&mut self) -> State<f64> {
        self.state_f32()
            .map(|s| crate::engine::to_f64(&s))
            .expect("GPU state readback")
    }

    fn guard(&mut self, setup: &Setup, cs: u64) -> Result<()> {
        let m = self
            .current
            .as_ref()
            .expect("guard after a compressive step")
            .measure;
        let d = setup.lattice.d;
        let vmax = 0.01 * d / setup.scene.loading.dt;
        if m.bad != 0 || m.max_u as f64 > d || m.max_v as f64 > vmax {
            // Find the element and the quantity on the host.
            let st = self.state_f32()?;
            check_state(setup, &st, cs)?;
        }
        Ok(())
    }

    fn saved_state(&mut self) -> Option<Result<(AnyState, u64)>> {
        // The buffers hold the state of the step just handed out only once its batch is used up.
        (self.current.is_some() && self.done.is_empty()).then(|| {
            self.state_f32()
                .map(|s| (AnyState::F32(s), self.steps_done))
        })
    }

    fn restore(
        &mut self,
        _setup: &Setup,
        cs: u64,
        time_steps: u64,
        state: &AnyState,
    ) -> Result<()> {
        let AnyState::F32(st) = state else {
            return Err(Error::Checkpoint(format!(
                "an {} checkpoint does not resume on the GPU, which runs f32 (resume it with --backend cpu --precision {})",
                state.precision(),
                state.precision()
            )));
        };
        crate::engine::check_sizes(self.n_elements as usize, self.n_bonds as usize, state, cs)?;
        self.upload_state(st, time_steps);
        Ok(())
    }
}

impl GpuEngine {
    /// Writes `state` into the state buffers as the state after `time_steps` time steps: the
    /// next batch starts from it, its rows count compactions and broken bonds from it, and
    /// the results of a batch run ahead are dropped. The lengths must be the scene's.
    pub fn upload_state(&mut self, state: &State<f32>, time_steps: u64) {
        let q = &self.gpu.queue;
        let write = |buf: &wgpu::Buffer, bytes: &[u8]| {
            if !bytes.is_empty() {
                q.write_buffer(buf, 0, bytes);
            }
        };
        write(&self.buf.kin, bytemuck::cast_slice(&state.kin));
        write(&self.buf.aux, bytemuck::cast_slice(&state.aux));
        write(&self.buf.flags, bytemuck::cast_slice(&state.flags));
        write(&self.buf.bond, bytemuck::cast_slice(&state.bond));
        write(&self.buf.status, bytemuck::cast_slice(&state.bond_status));
        self.steps_done = time_steps;
        self.done.clear();
        self.current = None;
        self.compactions = state.flags.iter().map(|f| f.compactions).collect();
        self.broken = state
            .bond_status
            .iter()
            .filter(|&&s| s & status::STATE_MASK != status::INTACT)
            .count();
    }

    /// Reads the whole state back.
    pub fn state_f32(&self) -> Result<State<f32>> {
        let n = self.n_elements as usize;
        let nb = self.n_bonds as usize;
        Ok(State {
            kin: self.read_vec::<Kin<f32>>(&self.buf.kin, n)?,
            aux: self.read_vec::<Aux<f32>>(&self.buf.aux, n)?,
            flags: self.read_vec::<ElemFlags>(&self.buf.flags, n)?,
            bond: self.read_vec::<BondForce<f32>>(&self.buf.bond, nb)?,
            bond_status: self.read_vec::<u32>(&self.buf.status, nb)?,
        })
    }
}
