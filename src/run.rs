//! The loading protocol of docs/model.md §5 driving any [`Engine`], with the guard and the onset bookkeeping.

use std::time::Instant;

use serde::Serialize;

use crate::checkpoint::{AnyState, Mark};
use crate::engine::{Engine, Event, EventKind};
use crate::error::Result;
use crate::measure::Row;
use crate::setup::Setup;

/// Everything a run produced.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// One row per compressive step.
    pub rows: Vec<Row>,
    pub events: Vec<Event>,
    pub summary: Summary,
    /// Set when the guard stopped the run early; the rows and events up to there are kept.
    pub stopped: Option<String>,
}

/// summary.json.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub scene: String,
    pub backend: String,
    pub elements: usize,
    pub bonds: usize,
    pub compressive_steps: u64,
    pub time_steps: u64,
    pub compactions: u64,
    pub compacted_elements: usize,
    pub breaks_tension: usize,
    pub breaks_shear: usize,
    pub peak_sigma_yy: f64,
    pub peak_eps_yy: f64,
    /// σyy at the first compaction of an element that is not a seed (Pa).
    pub onset_sigma_yy: Option<f64>,
    pub onset_time_step: Option<u64>,
    pub onset_element: Option<usize>,
    /// εyy at the end of the compressive step of that compaction.
    pub onset_eps_yy: Option<f64>,
    pub final_sigma_yy: f64,
    pub final_eps_yy: f64,
    /// Whole run, frames included (s).
    pub wall_time_s: f64,
    /// Part of the wall time spent on snapshots and frames (s).
    pub frame_time_s: f64,
    /// Element-steps per second of the simulation alone (frames excluded).
    pub element_steps_per_s: f64,
    pub stopped: Option<String>,
    /// `complete`; `stopped` when the guard ended the run early; `interrupted` by a signal.
    pub status: String,
    /// Band geometry and onset of the final state (filled in by the pipeline).
    pub band: Option<crate::analysis::run_band::BandReport>,
    /// The run's first compressive steps against CPU f64 at dt/2 (filled in by the pipeline).
    pub error_check: Option<crate::analysis::error_check::ErrorCheck>,
}

/// Runs `compressive_steps` compressive steps, calling `progress(done)` after each.
pub fn run(
    setup: &Setup,
    engine: &mut dyn Engine,
    compressive_steps: u64,
    progress: impl FnMut(u64),
) -> Result<RunOutput> {
    run_observed(
        setup,
        engine,
        compressive_steps,
        progress,
        0,
        &mut |_, _| Ok(()),
        &mut |_, _| Ok(()),
    )
}

/// Like [`run`], and calls `on_frame(row, state)` every `frame_every` compressive steps
/// (0: never) and after the last one, its time counted apart from the simulation's; and
/// `on_step(row, events)` after every compressive step with its row and the events that are
/// final by then (those of the step before, once their settled Fn is read). A stop asked for
/// through [`crate::interrupt`] ends the run after the current compressive step, `interrupted`.
pub fn run_observed(
    setup: &Setup,
    engine: &mut dyn Engine,
    compressive_steps: u64,
    mut progress: impl FnMut(u64),
    frame_every: u64,
    on_frame: &mut dyn FnMut(&Row, &crate::state::State<f64>) -> Result<()>,
    on_step: &mut dyn FnMut(&Row, &[Event]) -> Result<()>,
) -> Result<RunOutput> {
    run_from(
        setup,
        engine,
        compressive_steps,
        None,
        Observers {
            progress: &mut progress,
            frame_every,
            on_frame,
            on_step,
            checkpoint_every: CheckpointEvery::Never,
            on_checkpoint: &mut |_| Ok(()),
        },
    )
}

/// How often the loop hands a checkpoint out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CheckpointEvery {
    Never,
    /// Every this many compressive steps (on the GPU at the end of the first batch from there).
    Steps(u64),
    /// At the end of the first compressive step this many seconds of wall time after the last.
    Seconds(f64),
}

/// What the loop hands out at a checkpoint; the caller writes it ([`crate::checkpoint::save`]).
pub struct Checkpointed<'a> {
    pub mark: &'a Mark,
    pub state: &'a AnyState,
    pub rows: &'a [Row],
    pub events: &'a [Event],
}

/// The loop's callbacks (see [`run_observed`]) and its checkpoints: `on_checkpoint` at the
/// cadence `checkpoint_every`, and after a compressive step that an interrupt ends unless
/// `Never` — where the backend holds the state of that step, and never after the last one.
pub struct Observers<'a> {
    pub progress: &'a mut dyn FnMut(u64),
    pub frame_every: u64,
    pub on_frame: &'a mut dyn FnMut(&Row, &crate::state::State<f64>) -> Result<()>,
    pub on_step: &'a mut dyn FnMut(&Row, &[Event]) -> Result<()>,
    pub checkpoint_every: CheckpointEvery,
    pub on_checkpoint: &'a mut dyn FnMut(Checkpointed<'_>) -> Result<()>,
}

/// Where a resumed run starts: what the loop had kept at a checkpoint. The engine must already
/// hold the checkpoint's state ([`Engine::restore`]).
#[derive(Debug, Clone)]
pub struct Resume {
    pub mark: Mark,
    pub rows: Vec<Row>,
    pub events: Vec<Event>,
}

/// The loading loop of [`run_observed`], from the start or from a checkpoint (`resume`): a
/// resumed run continues with compressive step `mark.cs + 1` and returns the whole run's rows,
/// events and summary, as the run uninterrupted would have.
pub fn run_from(
    setup: &Setup,
    engine: &mut dyn Engine,
    compressive_steps: u64,
    resume: Option<Resume>,
    obs: Observers<'_>,
) -> Result<RunOutput> {
    let Observers {
        progress,
        frame_every,
        on_frame,
        on_step,
        checkpoint_every,
        on_checkpoint,
    } = obs;
    let start = Instant::now();
    let (first, mut rows, mut events, mut work, mut pending, wall_before, mut frame_seconds) =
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
                Vec::with_capacity(compressive_steps.min(1 << 16) as usize),
                Vec::new(),
                0.0,
                0..0,
                0.0,
                0.0,
            ),
        };
    let mut stopped = None;
    engine.set_horizon(compressive_steps);
    let mut interrupted = false;
    let mut last_checkpoint = (first - 1, Instant::now());
    for cs in first..=compressive_steps {
        let before = events.len();
        engine.compressive_step(setup, cs, &mut events)?;
        record_settled_fn(engine, &mut events[pending.clone()]);
        let settled = pending.clone();
        pending = before..events.len();
        if let Err(e) = engine.guard(setup, cs) {
            stopped = Some(e.to_string());
            break;
        }
        let row = engine.measure(setup, cs);
        work += wall_work(setup, &row);
        if let Some(why) = energy_runaway(setup, engine, &row, work, cs) {
            stopped = Some(why);
            break;
        }
        rows.push(row);
        on_step(&row, &events[settled])?;
        if crate::interrupt::requested() {
            interrupted = true;
        }
        if frame_every > 0 && (cs % frame_every == 0 || cs == compressive_steps || interrupted) {
            let t = Instant::now();
            on_frame(&row, &engine.state_f64())?;
            frame_seconds += t.elapsed().as_secs_f64();
        }
        let due = match checkpoint_every {
            CheckpointEvery::Never => false,
            CheckpointEvery::Steps(n) => interrupted || cs - last_checkpoint.0 >= n.max(1),
            CheckpointEvery::Seconds(s) => {
                interrupted || last_checkpoint.1.elapsed().as_secs_f64() >= s
            }
        };
        if due && cs < compressive_steps {
            if let Some(saved) = engine.saved_state() {
                let (state, time_steps) = saved?;
                let mark = Mark {
                    total: compressive_steps,
                    cs,
                    time_steps,
                    pending_from: pending.start,
                    frames_every: frame_every,
                    work,
                    wall_seconds: wall_before + start.elapsed().as_secs_f64(),
                    frame_seconds,
                };
                on_checkpoint(Checkpointed {
                    mark: &mark,
                    state: &state,
                    rows: &rows,
                    events: &events,
                })?;
                last_checkpoint = (cs, Instant::now());
            }
        }
        progress(cs);
        if interrupted {
            break;
        }
    }
    if frame_every > 0 && stopped.is_some() {
        if let Some(row) = rows.last() {
            on_frame(row, &engine.state_f64())?;
        }
    }
    let wall = wall_before + start.elapsed().as_secs_f64();
    let sim = wall - frame_seconds;
    let done = rows.len() as u64;
    let time_steps = setup.time_steps(done);
    let onset = events
        .iter()
        .find(|e| e.kind == EventKind::Compaction && !setup.seeds[e.index]);
    let peak = rows
        .iter()
        .copied()
        .max_by(|a, b| a.sigma_yy.total_cmp(&b.sigma_yy));
    let last = rows.last().copied();
    let summary = Summary {
        scene: setup.scene.name.clone(),
        backend: engine.describe(),
        elements: setup.lattice.len(),
        bonds: setup.lattice.bonds.len(),
        compressive_steps: done,
        time_steps,
        compactions: last.map_or(0, |r| r.compactions),
        compacted_elements: last.map_or(0, |r| r.compacted),
        breaks_tension: events
            .iter()
            .filter(|e| e.kind == EventKind::BreakTension)
            .count(),
        breaks_shear: events
            .iter()
            .filter(|e| e.kind == EventKind::BreakShear)
            .count(),
        peak_sigma_yy: peak.map_or(0.0, |r| r.sigma_yy),
        peak_eps_yy: peak.map_or(0.0, |r| r.eps_yy),
        onset_sigma_yy: onset.map(|e| e.sigma_yy),
        onset_time_step: onset.map(|e| e.step),
        onset_element: onset.map(|e| e.index),
        onset_eps_yy: onset.and_then(|e| {
            let cs = e.step.div_ceil(setup.scene.loading.substeps as u64);
            rows.iter()
                .find(|r| r.compressive_step == cs)
                .map(|r| r.eps_yy)
        }),
        final_sigma_yy: last.map_or(0.0, |r| r.sigma_yy),
        final_eps_yy: last.map_or(0.0, |r| r.eps_yy),
        wall_time_s: wall,
        frame_time_s: frame_seconds,
        element_steps_per_s: (setup.lattice.len() as f64 * time_steps as f64) / sim.max(1e-9),
        stopped: stopped.clone(),
        status: if stopped.is_some() {
            "stopped"
        } else if interrupted {
            "interrupted"
        } else {
            "complete"
        }
        .into(),
        band: None,
        error_check: None,
    };
    Ok(RunOutput {
        rows,
        events,
        summary,
        stopped,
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

/// Work done by the walls in one compressive step (J): wall forces times wall moves.
fn wall_work(setup: &Setup, row: &Row) -> f64 {
    let w = &setup.scene.walls;
    let d = setup.lattice.d;
    let disp = setup.wall_disp(row.compressive_step);
    let width = setup.lattice.width - disp[0] - disp[1];
    let height = setup.lattice.height - disp[2] - disp[3];
    let moves = |k: usize| if setup.scene.wall_moves(k) { 1.0 } else { 0.0 };
    row.sigma_yy * width * d * (moves(2) + moves(3)) * w.step_y
        + row.sigma_xx * height * d * (moves(0) + moves(1)) * w.step_x
}

/// Energy one wall step can put into the elements touching the moving walls (J): ½·Kw·step²
/// for each of them.
fn wall_kick(setup: &Setup) -> f64 {
    let w = &setup.scene.walls;
    let step = [w.step_x, w.step_x, w.step_y, w.step_y];
    let gaps = setup.lattice.wall_gaps();
    (0..4)
        .filter(|&k| setup.scene.wall_moves(k))
        .map(|k| {
            let touching = gaps.iter().filter(|g| g[k] == 0.0).count() as f64;
            0.5 * setup.derived.kw * step[k] * step[k] * touching
        })
        .sum()
}

/// The energy guard: no correct run holds more kinetic energy than ten times what was put in —
/// the walls' work, the energy of every element moving at the wall speed, and for each
/// compaction at most the energy of its six bonds stretched by the radius lost (a shrink can
/// put intact bonds into tension). Names the fastest element.
fn energy_runaway(
    setup: &Setup,
    engine: &mut dyn Engine,
    row: &Row,
    work: f64,
    cs: u64,
) -> Option<String> {
    let l = &setup.scene.loading;
    let v_wall =
        setup.scene.walls.step_y.max(setup.scene.walls.step_x) / (l.substeps as f64 * l.dt);
    let floor = 0.5 * setup.derived.mass * setup.lattice.len() as f64 * v_wall * v_wall;
    // A wall step is a sudden overlap: against a stiff wall it puts up to ½·Kw·step² into each
    // touching element at once, before the wall's force (and so its measured work) has risen.
    let kick = wall_kick(setup) * cs as f64;
    let per_compaction = 3.0 * setup.derived.kn * setup.derived.shrink * setup.derived.shrink;
    let limit = 10.0 * (work.abs() + floor + kick + row.compactions as f64 * per_compaction);
    if row.kinetic.is_finite() && row.kinetic <= limit {
        return None;
    }
    let st = engine.state_f64();
    let (element, speed) = st
        .kin
        .iter()
        .enumerate()
        .map(|(i, k)| (i, (k.v[0] * k.v[0] + k.v[1] * k.v[1]).sqrt()))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((0, f64::NAN));
    Some(
        crate::error::Error::Diverged {
            step: setup.time_steps(cs),
            compressive_step: cs,
            element,
            quantity: "speed".into(),
            value: format!(
                "{speed:.3e} m/s, with a kinetic energy of {:.3e} J, more than 10× the {:.3e} J the walls have put in: run-away",
                row.kinetic, work
            ),
        }
        .to_string(),
    )
}
