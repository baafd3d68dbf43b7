//! The members of an ensemble as engines that advance in lockstep.
//!
//! Each scene keeps its own loading driver, run folder and thread; its [`Member`] is an
//! [`crate::engine::Engine`] like any other. A batch runs when every member still running has asked for its
//! next compressive step: the member that asks last records every pack's dispatch into one
//! command buffer, submits it once, and shares the results out. A member that ends (its run is
//! over, a guard stopped it, it failed) leaves the ensemble as it is dropped, so the others
//! never wait on it. Between batches no dispatch runs, so each member may read its own state
//! back (frames, checkpoints, the guard) while the others wait.

use std::collections::VecDeque;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};

use super::pack::{Pack, Want};
use crate::base::device::GpuContext;
use crate::base::error::{Error, Result};
use crate::gpu::batched::Batched;
use crate::gpu::engine::BATCH;
use crate::gpu::readback::{decode_batch, RowCounts, StepResult};
use crate::model::setup::Setup;
use crate::model::state::State;

/// One member's seat at the table.
struct Seat {
    setup: Arc<Setup>,
    pack: usize,
    /// Its index within its pack.
    index: usize,
    /// Still running: a batch waits for it.
    active: bool,
    /// The compressive step it waits for.
    want: Option<u64>,
    horizon: u64,
    /// Time steps run (those of results not handed out yet included).
    steps_done: u64,
    ready: VecDeque<StepResult>,
    tally: RowCounts,
    /// This member's batch failed (its dispatch cut short): it alone stops, with these words.
    error: Option<String>,
}

struct Table {
    packs: Vec<Pack>,
    seats: Vec<Seat>,
    /// A failed batch fails every member, with its words.
    failed: Option<String>,
    /// Batches submitted so far.
    batches: u64,
}

struct Shared {
    gpu: Arc<GpuContext>,
    table: Mutex<Table>,
    turn: Condvar,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, Table> {
        self.table.lock().unwrap_or_else(|p| {
            // A member panicked holding the table, perhaps in the middle of a batch whose
            // results it had not shared out: no member can trust the buffers any more.
            let mut t = p.into_inner();
            t.failed
                .get_or_insert_with(|| "a member of the GPU ensemble panicked mid-batch".into());
            t
        })
    }
}

/// Packs `setups` (one pack per set of switches, in first-seen order) onto `gpu` and returns
/// one engine per scene, in the order given. The scenes must fit the fused reach
/// ([`fits`]) and run the dynamic loading (no quasi-static cap).
pub fn ensemble(gpu: Arc<GpuContext>, setups: &[&Setup]) -> Result<Vec<Member>> {
    if let Some(s) = setups.iter().find(|s| !fits(s)) {
        return Err(Error::Gpu(format!(
            "{} cannot run in a GPU ensemble: it is quasi-static, has a reading of the CPU reference alone, or is past one workgroup's reach \
             ({} elements, at most {})",
            s.scene.name,
            s.lattice.len(),
            super::FUSED_REACH
        )));
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (i, s) in setups.iter().enumerate() {
        match groups
            .iter_mut()
            .find(|g| setups[g[0]].switches == s.switches)
        {
            Some(g) => g.push(i),
            None => groups.push(vec![i]),
        }
    }
    let mut packs = Vec::with_capacity(groups.len());
    let mut seats: Vec<Option<Seat>> = setups.iter().map(|_| None).collect();
    for (p, g) in groups.iter().enumerate() {
        let members: Vec<&Setup> = g.iter().map(|&i| setups[i]).collect();
        packs.push(Pack::upload(&gpu, &members, BATCH)?);
        for (index, &i) in g.iter().enumerate() {
            let setup = Arc::new(setups[i].clone());
            seats[i] = Some(Seat {
                pack: p,
                index,
                active: true,
                want: None,
                horizon: setup.scene.loading.compressive_steps,
                steps_done: 0,
                ready: VecDeque::new(),
                tally: RowCounts::new(setup.lattice.len()),
                error: None,
                setup,
            });
        }
    }
    let n = setups.len();
    let shared = Arc::new(Shared {
        gpu,
        table: Mutex::new(Table {
            packs,
            seats: seats
                .into_iter()
                .map(|s| s.expect("every scene seated"))
                .collect(),
            failed: None,
            batches: 0,
        }),
        turn: Condvar::new(),
    });
    Ok((0..n)
        .map(|id| Member {
            shared: shared.clone(),
            id,
            members: n,
            current: None,
        })
        .collect())
}

/// Whether a scene can run as an ensemble member: the dynamic loading, within the reach of
/// one workgroup (as [`crate::gpu::GpuEngine::choose_path`] picks the fused path). Members
/// must each be driven from a thread of their own: a batch waits for all of them.
pub fn fits(setup: &Setup) -> bool {
    !setup.switches.cap_quasi_static
        && setup.scene.readings.twin_only().is_none()
        && setup.lattice.len() <= super::FUSED_REACH
}

/// Whether a scene that [`fits`] should join an ensemble on this adapter. On a CPU adapter
/// (lavapipe) loops end after 65,535 iterations, one count shared by every loop of an
/// invocation (Mesa gallivm's `LP_MAX_TGSI_LOOP_ITERATIONS`; measured: the cut point of the
/// 618-element front-end scene moves with the work per time step, the same place each time),
/// so there a member's compressive step must stay well inside that: [`loop_iterations`] at
/// most half of it.
pub fn suits(setup: &Setup, info: &wgpu::AdapterInfo) -> bool {
    // A servo's walls follow each compressive step's row: such a scene runs alone.
    setup.servo.is_none()
        && fits(setup)
        && (info.device_type != wgpu::DeviceType::Cpu || loop_iterations(setup) <= 32_768)
}

/// An upper bound on the loop iterations one invocation of the ensemble kernel runs in one
/// compressive step: per time step its share of the bonds (with the front-end search over
/// both ends' neighbours) and of the elements (the cap over its bonds, a tie's loads, the
/// gather, the walls), then the measure.
pub fn loop_iterations(setup: &Setup) -> u64 {
    let threads = crate::gpu::shaders::ENSEMBLE_WORKGROUP as u64;
    let model = &setup.lattice;
    let (ne, nb) = (model.len() as u64, model.bonds.len() as u64);
    let deg = 6;
    let sw = &setup.switches;
    let per_bond = 1 + if sw.shrink_front_end { 2 * deg } else { 0 };
    let per_elem = 1 + 4 * deg + 8;
    let per_step = 1 + nb.div_ceil(threads) * per_bond + ne.div_ceil(threads) * per_elem;
    per_step * setup.scene.loading.substeps as u64 + ne.div_ceil(threads) + 8
}

impl Table {
    fn all_waiting(&self) -> bool {
        self.seats.iter().any(|s| s.active)
            && self.seats.iter().all(|s| !s.active || s.want.is_some())
    }

    /// One batch of every waiting member: one command buffer, one submission.
    fn run_batch(&mut self, gpu: &GpuContext) -> Result<()> {
        let mut wants: Vec<Vec<Option<Want>>> = self
            .packs
            .iter()
            .map(|p| vec![None; p.places.len()])
            .collect();
        let mut setups: Vec<Vec<&Setup>> = self.packs.iter().map(|_| Vec::new()).collect();
        for s in &self.seats {
            setups[s.pack].push(&s.setup);
        }
        for s in &self.seats {
            if let (true, Some(cs)) = (s.active, s.want) {
                wants[s.pack][s.index] = Some(Want {
                    first: cs,
                    count: BATCH.min(s.horizon.max(cs) - cs + 1),
                    steps_done: s.steps_done,
                });
            }
        }
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("ensemble batch"),
            });
        for (p, pack) in self.packs.iter().enumerate() {
            if wants[p].iter().any(|w| w.is_some()) {
                pack.record(gpu, &mut enc, &setups[p], &wants[p]);
            }
        }
        gpu.queue.submit([enc.finish()]);
        self.batches += 1;
        let mut results = Vec::with_capacity(self.packs.len());
        for (p, pack) in self.packs.iter().enumerate() {
            results.push(if wants[p].iter().any(|w| w.is_some()) {
                pack.read_batch(gpu, &wants[p])?
            } else {
                Vec::new()
            });
        }
        for s in &mut self.seats {
            let Some(w) = s.want.take().and(wants[s.pack][s.index]) else {
                continue;
            };
            match std::mem::replace(&mut results[s.pack][s.index], Ok(Default::default())) {
                Ok((events, rows)) => {
                    let decoded =
                        decode_batch(&s.setup, w.first, w.steps_done, events, rows, &mut s.tally);
                    s.ready.extend(decoded);
                    s.steps_done += w.count * s.setup.scene.loading.substeps as u64;
                }
                Err(e) => s.error = Some(e),
            }
        }
        Ok(())
    }
}

/// One scene of an ensemble, as an engine.
pub struct Member {
    shared: Arc<Shared>,
    id: usize,
    members: usize,
    /// The compressive step handed out last.
    current: Option<StepResult>,
}

impl Member {
    /// Batches the ensemble has submitted so far.
    pub fn batches(&self) -> u64 {
        self.shared.lock().batches
    }

    fn state_f32(&self) -> Result<State<f32>> {
        let t = self.shared.lock();
        let s = &t.seats[self.id];
        t.packs[s.pack].read_state(&self.shared.gpu, s.index)
    }
}

impl Member {
    /// Leaves the lockstep: batches no longer wait for this member (its buffers stay readable).
    fn leave(&self) {
        let mut t = self.shared.lock();
        let s = &mut t.seats[self.id];
        s.active = false;
        s.want = None;
        drop(t);
        self.shared.turn.notify_all();
    }
}

impl Drop for Member {
    fn drop(&mut self) {
        self.leave();
    }
}

impl Batched for Member {
    fn label(&self) -> String {
        format!(
            "gpu f32 ensemble of {} {}",
            self.members,
            self.shared.gpu.describe()
        )
    }

    fn set_last(&mut self, last: u64) {
        self.shared.lock().seats[self.id].horizon = last;
    }

    fn next_step(&mut self, _setup: &Setup, cs: u64) -> Result<StepResult> {
        let mut t = self.shared.lock();
        loop {
            if let Some(f) = &t.failed {
                return Err(Error::Gpu(f.clone()));
            }
            let s = &mut t.seats[self.id];
            if let Some(e) = &s.error {
                return Err(Error::Gpu(e.clone()));
            }
            if !s.active {
                return Err(Error::Gpu(format!(
                    "compressive step {cs} asked of an ensemble member whose loading has finished"
                )));
            }
            if s.ready.front().is_some_and(|d| d.cs == cs) {
                return Ok(s.ready.pop_front().expect("just looked"));
            }
            // After a restore the queue holds steps of another course.
            s.ready.clear();
            s.want = Some(cs);
            if t.all_waiting() {
                if let Err(e) = t.run_batch(&self.shared.gpu) {
                    t.failed = Some(e.to_string());
                }
                self.shared.turn.notify_all();
                continue;
            }
            t = self.shared.turn.wait(t).unwrap_or_else(|p| p.into_inner());
        }
    }

    fn queued(&self) -> bool {
        !self.shared.lock().seats[self.id].ready.is_empty()
    }

    fn time_steps(&self) -> u64 {
        self.shared.lock().seats[self.id].steps_done
    }

    fn read_state(&self) -> Result<State<f32>> {
        self.state_f32()
    }

    fn sizes(&self) -> (usize, usize) {
        let t = self.shared.lock();
        let s = &t.seats[self.id];
        let p = t.packs[s.pack].places[s.index];
        (p.n_elements as usize, p.n_bonds as usize)
    }

    fn write_state(&mut self, state: &State<f32>, time_steps: u64) {
        let mut t = self.shared.lock();
        let (pack, index) = (t.seats[self.id].pack, t.seats[self.id].index);
        t.packs[pack].write_state(&self.shared.gpu, index, state);
        let s = &mut t.seats[self.id];
        s.steps_done = time_steps;
        s.ready.clear();
        s.tally = RowCounts::of(state);
    }

    fn device(&self) -> Arc<GpuContext> {
        self.shared.gpu.clone()
    }

    fn current(&self) -> Option<&StepResult> {
        self.current.as_ref()
    }

    fn set_current(&mut self, step: Option<StepResult>) {
        self.current = step;
    }

    fn leave(&mut self) {
        Member::leave(self);
    }
}
