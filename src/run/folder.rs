//! A scene run into its output folder: the loading driver with hooks that stream the CSVs,
//! save snapshots, render frames and write checkpoints; then the band analysis, the error
//! check, and every file of the folder. Shared by `run` and `sweep`, each of which holds the
//! folder's lock ([`FolderLock`]) while it runs.

use std::path::Path;

use crate::base::error::{Error, Result};
use crate::base::observe::{Observer, Task};
use crate::engine::checkpoint::{self, Checkpoint};
use crate::engine::drive::{
    drive, CheckpointEvery, Checkpointed, Flow, Hooks, Loaded, NoHooks, Plan, Resume, StepView,
};
use crate::engine::Engine;
use crate::model::records::Event;
use crate::model::records::Row;
use crate::model::setup::Setup;
use crate::model::snapshot::{FirstCompaction, Snapshot};
use crate::model::state::State;
use crate::output::lock::FolderLock;
use crate::output::vtk::{Layout, VtkSeries};
use crate::output::{self, resolved, stream::Stream, summary::Summary};
use crate::render::order::OrderColors;
use crate::render::{ColorBy, FrameStyle, Frames};

mod finish;
use finish::finish;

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

impl RunOutput {
    fn of(setup: &Setup, run: Loaded) -> RunOutput {
        let summary = Summary::of(setup, &run);
        RunOutput {
            rows: run.rows,
            events: run.events,
            summary,
            stopped: run.stopped,
        }
    }
}

/// The run without a folder: `compressive_steps` compressive steps with the guards on.
pub fn run(setup: &Setup, engine: &mut dyn Engine, compressive_steps: u64) -> Result<RunOutput> {
    let run = drive(
        setup,
        engine,
        &Plan::new(compressive_steps),
        None,
        &mut NoHooks,
    )?;
    Ok(RunOutput::of(setup, run))
}

/// What [`run_to_folder`] did besides the run itself.
#[derive(Debug, Clone, Copy, Default)]
pub struct FrameReport {
    pub frames: usize,
    /// Seconds to close band.gif after the run.
    pub gif_seconds: f64,
}

/// How [`run_to_folder`] runs: frames, checkpoints, and the checkpoint it resumes from.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Compressive steps between frames (0: none); a resumed run takes its checkpoint's.
    pub frames_every: u64,
    pub style: FrameStyle,
    /// How often `out_dir/checkpoint.bin` is written (see [`crate::engine::checkpoint`]).
    pub checkpoint_every: CheckpointEvery,
    /// Continue from this checkpoint of `out_dir` (from [`open_resume`]).
    pub resume: Option<Checkpoint>,
    /// Write the VTK series at every frame (also when the scene's `output.vtk` says so).
    pub vtk: bool,
    /// The adapter frames are drawn on where the engine has no GPU device of its own.
    pub adapter: Option<String>,
    /// Claim the folder for a new run ([`output::folder::claim`], `Some(force)`) once every
    /// check has passed, so that a refused run removes nothing; `None`: no claim here (a
    /// resume, or a caller that claimed the folder itself).
    pub claim: Option<bool>,
}

impl RunOptions {
    /// The options a scene asks for itself: its frame cadence and its frames' colouring and
    /// bonds (`output.color_by`, `output.broken_bonds`), as a sweep runs it.
    pub fn of_scene(scene: &crate::scene::Scene) -> RunOptions {
        RunOptions {
            style: FrameStyle {
                color_by: scene.output.color_by,
                bonds: scene.output.broken_bonds,
                ..FrameStyle::default()
            },
            ..RunOptions::frames(scene.output.frames_every)
        }
    }

    /// Frames every `frames_every` compressive steps in the default style; no checkpoints.
    pub fn frames(frames_every: u64) -> RunOptions {
        RunOptions {
            frames_every,
            style: FrameStyle::default(),
            checkpoint_every: CheckpointEvery::Never,
            resume: None,
            vtk: false,
            adapter: None,
            claim: None,
        }
    }
}

/// The scene of a run's folder (its resolved.toml) and the folder's checkpoint, refused where
/// the two are not of the same scene, and where another build of cbdem wrote the checkpoint
/// unless `any_version`. The caller holds the folder's lock.
pub fn open_resume(lock: &FolderLock, any_version: bool) -> Result<(Setup, Checkpoint)> {
    let dir = lock.dir();
    let setup = resolved::setup_of(dir)?;
    if !checkpoint::path(dir).exists() {
        return Err(Error::Checkpoint(format!(
            "{} holds no {} (a run writes one about every 2 minutes unless --checkpoint-every 0, and removes it once complete)",
            dir.display(),
            checkpoint::FILE
        )));
    }
    let ck = checkpoint::load(dir)?;
    checkpoint::check_build(&ck, any_version)?;
    if toml::to_string(&setup.scene).ok().as_deref() != Some(ck.scene.as_str()) {
        return Err(Error::Checkpoint(format!(
            "{} is not of the scene in {}",
            checkpoint::path(dir).display(),
            dir.join(resolved::FILE).display()
        )));
    }
    Ok((setup, ck))
}

/// The driver's hooks of a folder run.
struct FolderHooks<'a> {
    setup: &'a Setup,
    out_dir: &'a Path,
    frames: Option<Frames>,
    vtk: Option<VtkSeries>,
    /// Each element's first compaction, for the snapshots.
    first: FirstCompaction,
    stream: Stream,
    scene_text: String,
    backend: String,
    history: Vec<String>,
    observer: &'a dyn Observer,
}

impl Hooks for FolderHooks<'_> {
    fn on_step(&mut self, step: StepView<'_>, _engine: &mut dyn Engine) -> Result<Flow> {
        self.stream
            .step(step.row, &step.events[step.settled.clone()])?;
        // A first compaction needs no settled Fn: it is known in its own step.
        self.first.record(&step.events[step.new]);
        if step.cs.is_multiple_of(20) {
            self.observer.progress(step.cs, "");
        }
        Ok(Flow::Continue)
    }

    fn on_frame(&mut self, row: &Row, st: &State<f64>) -> Result<()> {
        let mut snap = Snapshot::new(self.setup, st, row);
        snap.with_first_compaction(&self.first);
        let path = crate::output::snapshots::file(self.out_dir, row.compressive_step);
        snap.save(&path)?;
        if let Some(f) = self.frames.as_mut() {
            if let Some(order) = f.order_mut() {
                order.first_cs = self.first.steps();
            }
            f.frame(&snap)?;
        }
        if let Some(v) = self.vtk.as_mut() {
            v.frame(&snap)?;
        }
        Ok(())
    }

    fn on_checkpoint(&mut self, c: Checkpointed<'_>) -> Result<()> {
        checkpoint::save(
            self.out_dir,
            checkpoint::Parts {
                scene: &self.scene_text,
                backend: &self.backend,
                history: &self.history,
                mark: c.mark,
                state: c.state,
                rows: c.rows,
                events: c.events,
            },
        )
    }
}

/// Runs `compressive_steps` of the scene on `engine` and writes every output into the folder
/// `lock` holds (the caller took it; the folder claimed by the caller or by `opts.claim`),
/// with checkpoints, or resumed from one: the resumed run rewrites the streamed stress_strain.csv and events.csv as they stood at
/// the checkpoint, continues them, and ends with the files the run uninterrupted would have
/// written (wall times aside). A run that completes removes its checkpoint.
///
/// A run refused by its checks (`preflight`: the checkpoint, the disk) leaves the folder as
/// it was. After them every way out writes summary.json's status: an error ends the run
/// `failed`, with the error's text, and keeps the last checkpoint to resume from; every
/// temporary file of the folder is removed.
pub fn run_to_folder(
    setup: &Setup,
    engine: &mut dyn Engine,
    compressive_steps: u64,
    lock: &FolderLock,
    opts: RunOptions,
    observer: &dyn Observer,
) -> Result<(RunOutput, FrameReport)> {
    let out_dir = lock.dir();
    preflight(setup, engine, compressive_steps, out_dir, &opts)?;
    if let Some(force) = opts.claim {
        output::folder::claim(lock, force)?;
    }
    let run = run_inner(setup, engine, compressive_steps, out_dir, opts, observer);
    if let Err(e) = &run {
        let backend = engine.describe();
        let _ = output::summary::write_failed(out_dir, &setup.scene.name, &backend, &e.to_string());
    }
    let swept = output::sweep_temps(out_dir);
    let out = run?;
    swept?;
    Ok(out)
}

fn run_inner(
    setup: &Setup,
    engine: &mut dyn Engine,
    compressive_steps: u64,
    out_dir: &Path,
    opts: RunOptions,
    observer: &dyn Observer,
) -> Result<(RunOutput, FrameReport)> {
    let RunOptions {
        frames_every,
        style,
        checkpoint_every,
        resume,
        vtk,
        adapter,
        claim: _,
    } = opts;
    let opened = open(
        setup,
        engine,
        compressive_steps,
        out_dir,
        resume.as_ref(),
        frames_every,
        style,
        vtk,
        checkpoint_every,
    )?;
    let mut hooks = replay(
        setup,
        engine,
        compressive_steps,
        out_dir,
        resume.as_ref(),
        frames_every,
        style,
        adapter.as_deref(),
        &opened,
        observer,
    )?;
    let (output, frames) = drive_folder(
        setup,
        engine,
        compressive_steps,
        resume,
        frames_every,
        checkpoint_every,
        &opened,
        &mut hooks,
        observer,
    )?;
    finish(
        setup, engine, out_dir, style, &opened, output, frames, observer,
    )
}

/// What the run's start decided: the scene as the folder records it, the backends in turn,
/// where it starts, whether it writes VTK, when it started.
struct Opened {
    recorded: crate::scene::Scene,
    history: Vec<String>,
    backend: String,
    from: u64,
    vtk: bool,
    date: String,
    checkpoint_every: CheckpointEvery,
}

/// Whether the run writes the VTK series: asked for (`--vtk` or `output.vtk`) and with frames
/// to write it at. One rule for the disk estimate and for the run itself.
fn writes_vtk(setup: &Setup, frames_every: u64, asked: bool) -> bool {
    frames_every > 0 && (asked || setup.scene.output.vtk)
}

/// Every check of the run before its folder is touched: the checkpoint's length and the
/// engine's restore from it (an f64 checkpoint refuses an f32 engine), the disk's room. A run
/// refused here leaves the folder as it found it, a resumed run's summary.json byte for byte.
fn preflight(
    setup: &Setup,
    engine: &mut dyn Engine,
    compressive_steps: u64,
    out_dir: &Path,
    opts: &RunOptions,
) -> Result<()> {
    let resume = opts.resume.as_ref();
    if let Some(c) = resume {
        if c.mark.total != compressive_steps {
            return Err(Error::Checkpoint(format!(
                "the checkpoint is of a run of {} compressive steps, not {compressive_steps}",
                c.mark.total
            )));
        }
        engine.restore(setup, c.mark.cs, c.mark.time_steps, &c.state)?;
    }
    let vtk = writes_vtk(setup, opts.frames_every, opts.vtk);
    // What `--force` clears before the run is room the run will have.
    let cleared = match opts.claim {
        Some(true) => output::folder::outputs_bytes(out_dir),
        _ => 0,
    };
    let free = output::disk::free_space(out_dir).map(|f| f.saturating_add(cleared));
    output::disk::DiskEstimate::of(
        setup,
        resume.map_or(0, |c| c.mark.cs),
        compressive_steps,
        opts.frames_every,
        opts.style.width,
        vtk,
        opts.checkpoint_every != CheckpointEvery::Never,
    )
    .check_run(out_dir, free, resume.is_some())
}

/// The run's start in its folder, checked ([`preflight`]): resolved.toml and a `running`
/// summary written.
#[expect(clippy::too_many_arguments, reason = "the run's options, taken apart")]
fn open(
    setup: &Setup,
    engine: &mut dyn Engine,
    compressive_steps: u64,
    out_dir: &Path,
    resume: Option<&Checkpoint>,
    frames_every: u64,
    style: FrameStyle,
    vtk: bool,
    checkpoint_every: CheckpointEvery,
) -> Result<Opened> {
    let vtk = writes_vtk(setup, frames_every, vtk);
    // What the run does is what its folder records, so that the recorded scene runs it again:
    // a resume reads its output options back.
    let mut recorded = setup.scene.clone();
    recorded.loading.compressive_steps = compressive_steps;
    recorded.output.frames_every = frames_every;
    recorded.output.vtk = vtk;
    recorded.output.color_by = style.color_by;
    recorded.output.broken_bonds = style.bonds;
    let from = resume.map_or(0, |c| c.mark.cs);
    let history = crate::base::provenance::extend(
        resume.map_or_else(Vec::new, |c| {
            crate::base::provenance::under_build(c.history.clone(), &c.build)
        }),
        &engine.describe(),
    );
    let backend = crate::base::provenance::label(&history);
    output::create_dir(out_dir)?;
    let date = crate::base::provenance::now_utc();
    let ran = resolved::Ran {
        backend: &backend,
        compressive_steps,
        style,
        date: &date,
        checkpoint_every,
    };
    resolved::write(out_dir, setup, &recorded, ran)?;
    output::summary::write_running(out_dir, &setup.scene.name, &backend)?;
    Ok(Opened {
        recorded,
        history,
        backend,
        from,
        vtk,
        date,
        checkpoint_every,
    })
}

/// The run's pictures and streams opened: the frames (on the engine's device where it has
/// one), each element's first compaction, the VTK series, a resumed run's kept snapshots drawn
/// again and its rows and events streamed again.
#[expect(clippy::too_many_arguments, reason = "the run's options, taken apart")]
fn replay<'a>(
    setup: &'a Setup,
    engine: &mut dyn Engine,
    compressive_steps: u64,
    out_dir: &'a Path,
    resume: Option<&Checkpoint>,
    frames_every: u64,
    style: FrameStyle,
    adapter: Option<&str>,
    opened: &Opened,
    observer: &'a dyn Observer,
) -> Result<FolderHooks<'a>> {
    let extent = [setup.lattice.width * 1e3, setup.lattice.height * 1e3];
    let mut frames = if frames_every > 0 {
        // On the GPU engine's device where it has one, else on the adapter asked for.
        let opened = match engine.gpu_context() {
            Some(gpu) => Frames::on(gpu, out_dir, extent, style, true),
            None => Frames::open(adapter, out_dir, extent, style, true),
        };
        match opened {
            Ok(f) => {
                if let Some(why) = &f.fallback {
                    observer.note(&format!("{}: {why}", setup.scene.name));
                }
                Some(f)
            }
            Err(e) => {
                observer.note(&format!("{}: frames skipped: {e}", setup.scene.name));
                None
            }
        }
    } else {
        None
    };
    // Each element's first compaction, for the snapshots and the order colours.
    let mut first = FirstCompaction::new(setup);
    if let Some(c) = resume {
        first.record(&c.events);
    }
    if let Some(f) = frames
        .as_mut()
        .filter(|f| f.style().color_by == ColorBy::Order)
    {
        // One colour map across the movie: from the first compressive step to the last.
        let [lo, hi] = style.order_range.unwrap_or([1, compressive_steps]);
        f.set_order(OrderColors::with_range(first.steps(), lo, hi));
    }
    let mut vtk = if opened.vtk {
        Some(VtkSeries::new(
            out_dir,
            setup.scene.output.vtk_compress,
            Layout::of(setup),
        )?)
    } else {
        None
    };
    let snap_dir = out_dir.join("snapshots");
    if frames_every > 0 {
        output::create_dir(&snap_dir)?;
        if let Some(c) = resume {
            let mut again = Redraw {
                frames: &mut frames,
                vtk: &mut vtk,
            };
            refeed_frames(
                out_dir,
                &snap_dir,
                frames_every,
                c.mark.cs,
                style,
                &mut again,
            )?;
        }
    }
    if let Some(v) = vtk.as_mut().filter(|_| resume.is_none()) {
        initial_frame(setup, engine, out_dir, v)?;
    }
    let mut stream = Stream::open(out_dir, setup.scene.output.every)?;
    if let Some(c) = resume {
        stream.replay(&c.rows, &c.events[..c.mark.pending_from])?;
    }
    Ok(FolderHooks {
        setup,
        out_dir,
        frames,
        vtk,
        first,
        stream,
        scene_text: toml::to_string(&opened.recorded).expect("the scene is plain data"),
        backend: engine.describe(),
        history: opened.history.clone(),
        observer,
    })
}

/// The VTK series' frame at compressive step 0, the state before the first compressive step,
/// saved as a snapshot too so that a resume and `cbdem render --vtk` have it (the movie has
/// no frame there).
fn initial_frame(
    setup: &Setup,
    engine: &mut dyn Engine,
    out_dir: &Path,
    vtk: &mut VtkSeries,
) -> Result<()> {
    let st = engine.state_f64();
    // Not Engine::measure: the GPU's measures a compressive step it ran, and none has run.
    let row = crate::model::measure::measure(setup, &st, 0);
    let mut snap = Snapshot::new(setup, &st, &row);
    snap.with_first_compaction(&FirstCompaction::new(setup));
    snap.save(&crate::output::snapshots::file(out_dir, 0))?;
    vtk.frame(&snap)
}

/// The loading driven with the folder's hooks; the movie's trailer and the VTK series' run.pvd
/// written on every way out.
#[expect(clippy::too_many_arguments, reason = "the run's options, taken apart")]
fn drive_folder(
    setup: &Setup,
    engine: &mut dyn Engine,
    compressive_steps: u64,
    resume: Option<Checkpoint>,
    frames_every: u64,
    checkpoint_every: CheckpointEvery,
    opened: &Opened,
    hooks: &mut FolderHooks<'_>,
    observer: &dyn Observer,
) -> Result<(RunOutput, Option<Frames>)> {
    let plan = Plan {
        total: compressive_steps,
        guards: true,
        frame_every: frames_every,
        checkpoint_every,
        sync_at: None,
        interruptible: true,
    };
    observer.begin(Task {
        what: "compressive steps",
        total: compressive_steps,
        first: opened.from,
        work_per_unit: setup.lattice.len() as f64 * setup.scene.loading.substeps as f64,
        work: "element-steps",
    });
    let resume = resume.map(|c| Resume {
        mark: c.mark,
        rows: c.rows,
        events: c.events,
    });
    let run = drive(setup, engine, &plan, resume, hooks);
    observer.end();
    let frames = hooks.frames.take();
    // The movie gets its trailer, and the VTK series its run.pvd, on every exit path.
    let vtk = hooks.vtk.take().map(VtkSeries::finish).transpose();
    let run = match run {
        Ok(o) => o,
        Err(e) => {
            if let Some(f) = frames {
                let _ = f.finish();
            }
            return Err(e);
        }
    };
    vtk?;
    let mut output = RunOutput::of(setup, run);
    output.summary.backend = opened.backend.clone();
    output.summary.date = opened.date.clone();
    Ok((output, frames))
}

/// What a resumed run draws its kept snapshots into again.
struct Redraw<'a> {
    frames: &'a mut Option<Frames>,
    vtk: &'a mut Option<VtkSeries>,
}

/// Before a resumed run's first step: drops the snapshots and frames that the run resumed
/// would not have (those after the checkpoint, and those of an earlier interruption off the
/// `frames_every` schedule) and renders the checkpoint's frames into the new movie (and VTK
/// series) again.
fn refeed_frames(
    out_dir: &Path,
    snap_dir: &Path,
    frames_every: u64,
    cs: u64,
    style: FrameStyle,
    again: &mut Redraw<'_>,
) -> Result<()> {
    let frame_dir = out_dir.join(Frames::names(style.color_by).0);
    let vtk_dir = out_dir.join(crate::output::vtk::DIR);
    for dir in [snap_dir, frame_dir.as_path(), vtk_dir.as_path()] {
        let Ok(entries) = std::fs::read_dir(dir) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            let step = p
                .file_stem()
                .and_then(|s| s.to_str())
                .map(crate::output::vtk::frame_stem)
                .and_then(|s| s.parse::<u64>().ok());
            if step.is_some_and(|s| s > cs || !s.is_multiple_of(frames_every)) {
                std::fs::remove_file(&p).map_err(|source| Error::Output { path: p, source })?;
            }
        }
    }
    // The VTK series' step-0 frame (runs before it have none) has no movie frame.
    let initial = snap_dir.join("000000.json");
    if let Some(v) = again.vtk.as_mut().filter(|_| initial.exists()) {
        v.frame(&Snapshot::load(&initial)?)?;
    }
    for step in (frames_every..=cs).step_by(frames_every as usize) {
        let p = snap_dir.join(format!("{step:06}.json"));
        if !p.exists() {
            continue;
        }
        let snap = Snapshot::load(&p)?;
        if let Some(f) = again.frames.as_mut() {
            f.frame(&snap)?;
        }
        if let Some(v) = again.vtk.as_mut() {
            v.frame(&snap)?;
        }
    }
    Ok(())
}
