//! The one loading driver: the protocol of docs/model.md §5 — move the walls, run the
//! substeps, measure, check the guards — driving any [`Engine`], for every command (a run, its
//! error check, the lab tests, the convergence study, the benchmark). What a command does
//! besides loading, it does in its [`Hooks`].

use std::ops::Range;
use std::time::Instant;

use crate::checkpoint::Mark;
use crate::engine::Engine;
use crate::error::Result;
use crate::records::AnyState;
use crate::records::Row;
use crate::records::{Event, EventKind};
use crate::setup::Setup;
use crate::state::State;

/// What the driver runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// The last compressive step (the run is `1..=total`, or from a checkpoint to `total`).
    pub total: u64,
    /// Stop the run when the state leaves physics ([`Engine::guard`]) or runs away in energy
    /// ([`crate::guard::energy_runaway`]); off for references run at a known-stable dt.
    pub guards: bool,
    /// Compressive steps between [`Hooks::on_frame`] calls (0: none); a frame also follows
    /// the last step and a step that ends the run early.
    pub frame_every: u64,
    pub checkpoint_every: CheckpointEvery,
    /// A backend that works ahead in batches ends a batch here, so a hook can read the state of
    /// this compressive step exactly (the convergence study's mid-run state, the benchmark's
    /// untimed first step).
    pub sync_at: Option<u64>,
    /// A stop asked for through [`crate::interrupt`] ends the run after the current
    /// compressive step, `interrupted`; off where a truncated loading would be a wrong answer
    /// (a reference, a study).
    pub interruptible: bool,
}

impl Plan {
    /// `total` compressive steps with the guards on and nothing else.
    pub fn new(total: u64) -> Plan {
        Plan {
            total,
            guards: true,
            frame_every: 0,
            checkpoint_every: CheckpointEvery::Never,
            sync_at: None,
            interruptible: true,
        }
    }
}

/// How often the driver hands a checkpoint out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CheckpointEvery {
    Never,
    /// Every this many compressive steps (on the GPU at the end of the first batch from there).
    Steps(u64),
    /// At the end of the first compressive step this many seconds of wall time after the last.
    Seconds(f64),
}

/// A compressive step as the hooks see it.
pub struct StepView<'a> {
    pub cs: u64,
    pub row: &'a Row,
    /// Every event so far.
    pub events: &'a [Event],
    /// The events of this compressive step.
    pub new: Range<usize>,
    /// The events that are final by now (those of the step before, once their settled Fn is
    /// read): what a file streamed as the run goes may write.
    pub settled: Range<usize>,
}

/// Whether the run goes on after a hook.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    Continue,
    /// End the run after this compressive step, `complete`.
    Stop,
}

/// What the driver hands out at a checkpoint; the caller writes it ([`crate::checkpoint::save`]).
pub struct Checkpointed<'a> {
    pub mark: &'a Mark,
    pub state: &'a AnyState,
    pub rows: &'a [Row],
    pub events: &'a [Event],
}

/// What a command does besides loading. Every method has a default that does nothing.
pub trait Hooks {
    /// After every compressive step, with its row.
    fn on_step(&mut self, _step: StepView<'_>, _engine: &mut dyn Engine) -> Result<Flow> {
        Ok(Flow::Continue)
    }
    /// Every `frame_every` compressive steps, its time counted apart from the simulation's.
    fn on_frame(&mut self, _row: &Row, _state: &State<f64>) -> Result<()> {
        Ok(())
    }
    /// At the `checkpoint_every` cadence and after a step that an interrupt ends (unless
    /// `Never`), where the backend holds the state of that step, and never after the last.
    fn on_checkpoint(&mut self, _c: Checkpointed<'_>) -> Result<()> {
        Ok(())
    }
}

/// Hooks that do nothing.
pub struct NoHooks;
impl Hooks for NoHooks {}

/// Where a resumed run starts: what the driver had kept at a checkpoint. The engine must
/// already hold the checkpoint's state ([`Engine::restore`]).
#[derive(Debug, Clone)]
pub struct Resume {
    pub mark: Mark,
    pub rows: Vec<Row>,
    pub events: Vec<Event>,
}

/// Everything the loading produced.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// One row per compressive step.
    pub rows: Vec<Row>,
    pub events: Vec<Event>,
    /// Set when a guard stopped the run early; the rows and events up to there are kept.
    pub stopped: Option<String>,
    /// A stop asked for through [`crate::interrupt`] ended the run.
    pub interrupted: bool,
    /// The whole loading, a resumed run's time before its checkpoint included (s).
    pub wall_s: f64,
    /// Part of it spent in [`Hooks::on_frame`] (s).
    pub frame_s: f64,
    pub backend: String,
}

impl Loaded {
    /// Wall time of the simulation alone (s).
    pub fn sim_s(&self) -> f64 {
        self.wall_s - self.frame_s
    }
}

/// Runs the plan on `engine` from compressive step 1, or from a checkpoint (`resume`), in
/// which case it returns the whole run's rows and events, as the run uninterrupted would have.
pub fn drive(
    setup: &Setup,
    engine: &mut dyn Engine,
    plan: &Plan,
    resume: Option<Resume>,
    hooks: &mut dyn Hooks,
) -> Result<Loaded> {
    let start = Instant::now();
    let total = plan.total;
    let (first, mut rows, mut events, mut work, mut pending, wall_before, mut frame_s) =
        starting_point(resume, total);
    let mut stopped = None;
    let mut interrupted = false;
    engine.set_horizon(
        plan.sync_at
            .filter(|&s| s >= first && s < total)
            .unwrap_or(total),
    );
    let mut last_checkpoint = (first - 1, Instant::now());
    for cs in first..=total {
        if plan.sync_at == Some(cs - 1) {
            engine.set_horizon(total);
        }
        let before = events.len();
        engine.compressive_step(setup, cs, &mut events)?;
        record_settled_fn(engine, &mut events[pending.clone()]);
        let settled = pending.clone();
        pending = before..events.len();
        if plan.guards {
            if let Err(e) = engine.guard(setup, cs) {
                stopped = Some(e.to_string());
                break;
            }
        }
        let row = engine.measure(setup, cs);
        if plan.guards {
            work += crate::guard::wall_work(setup, &row);
            if let Some(why) = crate::guard::energy_runaway(setup, engine, &row, work, cs) {
                stopped = Some(why);
                break;
            }
        }
        rows.push(row);
        let view = StepView {
            cs,
            row: &row,
            events: &events,
            new: pending.clone(),
            settled,
        };
        let flow = hooks.on_step(view, engine)?;
        let last = cs == total || flow == Flow::Stop;
        // A stop asked for during the last compressive step finds the run complete.
        if plan.interruptible && !last && crate::interrupt::requested() {
            interrupted = true;
        }
        // Gone on to the end after an interrupt: the run is complete.
        if last {
            interrupted = false;
        }
        // A backend that works ahead in batches (the GPU) holds a step's state only at its
        // batch's end: an interrupted run that checkpoints goes on to there (at most a batch),
        // so that it stops resumable.
        let stop_here =
            interrupted && (plan.checkpoint_every == CheckpointEvery::Never || engine.can_save());
        if plan.frame_every > 0 && (cs % plan.frame_every == 0 || last || stop_here) {
            let t = Instant::now();
            hooks.on_frame(&row, &engine.state_f64())?;
            frame_s += t.elapsed().as_secs_f64();
        }
        let due = checkpoint_due(plan.checkpoint_every, stop_here, cs, last_checkpoint);
        if due && !last {
            let mark = |time_steps| Mark {
                total,
                cs,
                time_steps,
                pending_from: pending.start,
                frames_every: plan.frame_every,
                work,
                wall_seconds: wall_before + start.elapsed().as_secs_f64(),
                frame_seconds: frame_s,
            };
            if save(engine, hooks, mark, &rows, &events)? {
                last_checkpoint = (cs, Instant::now());
            }
        }
        if stop_here || flow == Flow::Stop {
            break;
        }
    }
    // No more steps: an ensemble member stops holding the others up while its run is written.
    engine.finish();
    if plan.frame_every > 0 && stopped.is_some() {
        if let Some(row) = rows.last() {
            let t = Instant::now();
            hooks.on_frame(row, &engine.state_f64())?;
            frame_s += t.elapsed().as_secs_f64();
        }
    }
    Ok(Loaded {
        rows,
        events,
        stopped,
        interrupted,
        wall_s: wall_before + start.elapsed().as_secs_f64(),
        frame_s,
        backend: engine.describe(),
    })
}

/// The tip record's "Fn of the trigger bond once the compaction has settled": read at the end
/// of the compressive step after the compaction's (a full settling period later, also for a
/// compaction in a step's last time step), where the backend can tell.
fn record_settled_fn(engine: &mut dyn Engine, new: &mut [Event]) {
    let bonds: Vec<usize> = new
        .iter()
        .filter(|e| e.kind == EventKind::Compaction)
        .filter_map(|e| Event::bond_of(e.trigger))
        .collect();
    if bonds.is_empty() {
        return;
    }
    let Some(fns) = engine.bond_normal_forces(&bonds) else {
        return;
    };
    let mut fns = fns.into_iter();
    for e in new
        .iter_mut()
        .filter(|e| e.kind == EventKind::Compaction && Event::bond_of(e.trigger).is_some())
    {
        e.settled_fn = fns.next().unwrap_or(f64::NAN);
    }
}

/// Where a run starts: its first compressive step, rows, events, guard work, events whose
/// settled forces are still to come, and the wall and frame seconds spent before.
type Start = (
    u64,
    Vec<Row>,
    Vec<Event>,
    f64,
    std::ops::Range<usize>,
    f64,
    f64,
);

/// A fresh run's start, or a resumed one's from its checkpoint.
fn starting_point(resume: Option<Resume>, total: u64) -> Start {
    match resume {
        Some(r) => {
            let pending = r.mark.pending_from..r.events.len();
            (
                r.mark.cs + 1,
                r.rows,
                r.events,
                r.mark.work,
                pending,
                r.mark.wall_seconds,
                r.mark.frame_seconds,
            )
        }
        // Grown as the run goes: a long run must not reserve its whole history up front.
        None => (
            1,
            Vec::with_capacity(total.min(1 << 16) as usize),
            Vec::new(),
            0.0,
            0..0,
            0.0,
            0.0,
        ),
    }
}

/// Whether compressive step `cs` checkpoints: the run stops here resumable, or the interval
/// since the last checkpoint (`last`: its step and time) has passed.
fn checkpoint_due(every: CheckpointEvery, stop_here: bool, cs: u64, last: (u64, Instant)) -> bool {
    match every {
        CheckpointEvery::Never => false,
        CheckpointEvery::Steps(n) => stop_here || cs - last.0 >= n.max(1),
        CheckpointEvery::Seconds(s) => stop_here || last.1.elapsed().as_secs_f64() >= s,
    }
}

/// Hands the engine's state to the checkpoint hook where the engine can save it now (`mark`
/// made with its time steps); whether it did.
fn save(
    engine: &mut dyn Engine,
    hooks: &mut dyn Hooks,
    mark: impl FnOnce(u64) -> Mark,
    rows: &[Row],
    events: &[Event],
) -> Result<bool> {
    let Some(saved) = engine.saved_state() else {
        return Ok(false);
    };
    let (state, time_steps) = saved?;
    hooks.on_checkpoint(Checkpointed {
        mark: &mark(time_steps),
        state: &state,
        rows,
        events,
    })?;
    Ok(true)
}
