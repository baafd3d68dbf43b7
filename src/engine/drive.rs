//! The one loading driver: the protocol of docs/model.md §5 — move the walls, run the
//! substeps, measure, check the guards — driving any [`Engine`], for every command (a run, its
//! error check, the lab tests, the convergence study, the benchmark). What a command does
//! besides loading, it does in its [`Hooks`].

use std::ops::Range;
use std::time::Instant;

use crate::base::error::Result;
use crate::engine::checkpoint::Mark;
use crate::engine::Engine;
use crate::model::records::AnyState;
use crate::model::records::Row;
use crate::model::records::{Event, EventKind};
use crate::model::setup::Setup;
use crate::model::state::State;

/// What the driver runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// The last compressive step (the run is `1..=total`, or from a checkpoint to `total`).
    pub total: u64,
    /// Stop the run when the state leaves physics ([`Engine::guard`]) or runs away in energy
    /// ([`crate::engine::guard::energy_runaway`]); off for references run at a known-stable dt.
    pub guards: bool,
    /// Compressive steps between [`Hooks::on_frame`] calls (0: none); a frame also follows
    /// the last step and a step that ends the run early.
    pub frame_every: u64,
    pub checkpoint_every: CheckpointEvery,
    /// A backend that works ahead in batches ends a batch here, so a hook can read the state of
    /// this compressive step exactly (the convergence study's mid-run state, the benchmark's
    /// untimed first step).
    pub sync_at: Option<u64>,
    /// A stop asked for through [`crate::base::interrupt`] ends the run after the current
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

/// What the driver hands out at a checkpoint; the caller writes it ([`crate::engine::checkpoint::save`]).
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
    /// A stop asked for through [`crate::base::interrupt`] ended the run.
    pub interrupted: bool,
    /// The whole loading, a resumed run's time before its checkpoint included (s).
    pub wall_s: f64,
    /// Part of it spent in [`Hooks::on_frame`] (s).
    pub frame_s: f64,
    pub backend: String,
    /// Compressive steps run on one thread and on the whole team, where the engine picked
    /// between them ([`Engine::thread_steps`]).
    pub thread_steps: Option<[u64; 2]>,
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
    let (first, mut run) = Progress::starting(resume, total);
    // The servo's walls go where the rows kept so far put them (none: the start).
    setup.replay_servo(&run.rows);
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
        // A servo moves its walls from each step's row: a backend that works ahead in batches
        // runs one compressive step at a time.
        if setup.servo.is_some() {
            engine.set_horizon(cs);
        }
        let (row, settled) = match run.step(setup, engine, plan, cs)? {
            Ok(stepped) => stepped,
            Err(why) => {
                stopped = Some(why);
                break;
            }
        };
        let view = StepView {
            cs,
            row: &row,
            events: &run.events,
            new: run.pending.clone(),
            settled,
        };
        let flow = hooks.on_step(view, engine)?;
        let last = cs == total || flow == Flow::Stop;
        // A stop asked for during the last compressive step finds the run complete.
        interrupted |= plan.interruptible && !last && crate::base::interrupt::requested();
        // Gone on to the end after an interrupt: the run is complete.
        interrupted &= !last;
        // A backend that works ahead in batches (the GPU) holds a step's state only at its
        // batch's end: an interrupted run that checkpoints goes on to there (at most a batch),
        // so that it stops resumable.
        let stop_here =
            interrupted && (plan.checkpoint_every == CheckpointEvery::Never || engine.can_save());
        if plan.frame_every > 0 && (cs % plan.frame_every == 0 || last || stop_here) {
            run.frame(hooks, &row, engine)?;
        }
        let due = checkpoint_due(plan.checkpoint_every, stop_here, cs, last_checkpoint);
        if due && !last {
            let mark = |time_steps| run.mark(plan, cs, time_steps, start);
            if save(engine, hooks, mark, &run.rows, &run.events)? {
                last_checkpoint = (cs, Instant::now());
            }
        }
        if stop_here || flow == Flow::Stop {
            break;
        }
    }
    // No more steps: an ensemble member stops holding the others up while its run is written.
    engine.finish();
    // A guard's stop draws no last frame: the state it would show is the diverged step's, not
    // the last row's (its snapshot would overwrite that row's good one).
    Ok(Loaded {
        wall_s: run.wall_before + start.elapsed().as_secs_f64(),
        frame_s: run.frame_s,
        rows: run.rows,
        events: run.events,
        stopped,
        interrupted,
        backend: engine.describe(),
        thread_steps: engine.thread_steps(),
    })
}

/// The run so far: what [`drive`] keeps from step to step, and what a checkpoint saves of it.
struct Progress {
    rows: Vec<Row>,
    events: Vec<Event>,
    /// Work done on the walls, for the energy guard.
    work: f64,
    /// The last step's events, whose settled forces come at the end of the next.
    pending: Range<usize>,
    /// Wall and frame seconds a resumed run spent before its checkpoint (the frame seconds
    /// grow as the run goes).
    wall_before: f64,
    frame_s: f64,
}

impl Progress {
    /// A fresh run's start at step 1, or a resumed one's from its checkpoint: the first step
    /// to run, and the run so far.
    fn starting(resume: Option<Resume>, total: u64) -> (u64, Progress) {
        match resume {
            Some(r) => (
                r.mark.cs + 1,
                Progress {
                    pending: r.mark.pending_from..r.events.len(),
                    rows: r.rows,
                    events: r.events,
                    work: r.mark.work,
                    wall_before: r.mark.wall_seconds,
                    frame_s: r.mark.frame_seconds,
                },
            ),
            None => (
                1,
                Progress {
                    // Grown as the run goes: a long run must not reserve its whole history up front.
                    rows: Vec::with_capacity(total.min(1 << 16) as usize),
                    events: Vec::new(),
                    work: 0.0,
                    pending: 0..0,
                    wall_before: 0.0,
                    frame_s: 0.0,
                },
            ),
        }
    }

    /// Compressive step `cs`: its row (kept) and the range of events whose settled forces it
    /// recorded, or why a guard stopped the run before its row was kept.
    fn step(
        &mut self,
        setup: &Setup,
        engine: &mut dyn Engine,
        plan: &Plan,
        cs: u64,
    ) -> Result<std::result::Result<(Row, Range<usize>), String>> {
        let before = self.events.len();
        engine.compressive_step(setup, cs, &mut self.events)?;
        // A step a guard stops is not the run's: its events (breaks and compactions of a
        // diverging state, an onset at 1e131 MPa) go with its row, and the previous step's
        // events keep no settled Fn read from it.
        let stopped = |events: &mut Vec<Event>, why: String| {
            events.truncate(before);
            Ok(Err(why))
        };
        if plan.guards {
            if let Err(e) = engine.guard(setup, cs) {
                return stopped(&mut self.events, e.to_string());
            }
        }
        let row = engine.measure(setup, cs);
        if plan.guards {
            let work = self.work + crate::engine::guard::wall_work(setup, &row);
            if let Some(why) = crate::engine::guard::energy_runaway(setup, engine, &row, work, cs) {
                return stopped(&mut self.events, why);
            }
            self.work = work;
        }
        record_settled_fn(engine, &mut self.events[self.pending.clone()]);
        let settled = std::mem::replace(&mut self.pending, before..self.events.len());
        self.rows.push(row);
        setup.record_servo(&row);
        Ok(Ok((row, settled)))
    }

    /// One frame, its time counted apart from the simulation's.
    fn frame(&mut self, hooks: &mut dyn Hooks, row: &Row, engine: &mut dyn Engine) -> Result<()> {
        let t = Instant::now();
        hooks.on_frame(row, &engine.state_f64())?;
        self.frame_s += t.elapsed().as_secs_f64();
        Ok(())
    }

    /// The checkpoint mark after step `cs`, at the engine's `time_steps`.
    fn mark(&self, plan: &Plan, cs: u64, time_steps: u64, start: Instant) -> Mark {
        Mark {
            total: plan.total,
            cs,
            time_steps,
            pending_from: self.pending.start,
            frames_every: plan.frame_every,
            work: self.work,
            wall_seconds: self.wall_before + start.elapsed().as_secs_f64(),
            frame_seconds: self.frame_s,
        }
    }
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
