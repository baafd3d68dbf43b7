//! A scene run into its output folder: engine, frames and snapshots, files, plot. Shared by `run` and `sweep`.

use std::path::Path;

use crate::checkpoint::{self, Checkpoint};
use crate::engine::{CpuEngine, Engine};
use crate::error::{Error, Result};
use crate::gpu::layout::GpuPath;
use crate::gpu::GpuEngine;
use crate::measure::Row;
use crate::render::{plot, FrameStyle, Frames};
use crate::report;
use crate::run::{run_from, CheckpointEvery, Checkpointed, Observers, Resume, RunOutput};
use crate::setup::Setup;
use crate::snapshot::Snapshot;
use crate::state::State;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Precision {
    F64,
    F32,
}

/// Which backend runs a scene.
#[derive(Debug, Clone)]
pub enum Backend {
    Cpu {
        precision: Precision,
        threads: usize,
    },
    Gpu {
        adapter: Option<String>,
        path: Option<GpuPath>,
    },
    /// The GPU when an adapter is found, else the CPU.
    Auto {
        precision: Precision,
        threads: usize,
        adapter: Option<String>,
        path: Option<GpuPath>,
    },
}

pub fn engine(setup: &Setup, backend: &Backend) -> Result<Box<dyn Engine>> {
    let quasi = setup.switches.cap_quasi_static;
    let cpu = |precision: Precision, threads: usize| -> Box<dyn Engine> {
        match (precision, quasi) {
            (Precision::F64, false) => Box::new(CpuEngine::<f64>::new(setup, threads)),
            (Precision::F32, false) => Box::new(CpuEngine::<f32>::new(setup, threads)),
            (Precision::F64, true) => {
                Box::new(crate::quasi_static::QuasiStatic::<f64>::new(setup, threads))
            }
            (Precision::F32, true) => {
                Box::new(crate::quasi_static::QuasiStatic::<f32>::new(setup, threads))
            }
        }
    };
    let gpu = |g: GpuEngine| -> Box<dyn Engine> {
        if quasi {
            Box::new(crate::quasi_static::GpuQuasiStatic::new(g, setup))
        } else {
            Box::new(g)
        }
    };
    Ok(match backend {
        Backend::Cpu { precision, threads } => cpu(*precision, *threads),
        Backend::Gpu { adapter, path } => {
            gpu(GpuEngine::with_path(setup, adapter.as_deref(), *path)?)
        }
        Backend::Auto {
            precision,
            threads,
            adapter,
            path,
        } => match GpuEngine::with_path(setup, adapter.as_deref(), *path) {
            Ok(g) => gpu(g),
            Err(e) => {
                eprintln!("auto backend: {e}; using the CPU");
                cpu(*precision, *threads)
            }
        },
    })
}

/// What `run_to_folder` did besides the run itself.
#[derive(Debug, Clone, Copy, Default)]
pub struct FrameReport {
    pub frames: usize,
    pub frames_every: u64,
    /// Seconds to close band.gif after the run.
    pub gif_seconds: f64,
}

/// stress_strain.csv and events.csv written line by line and flushed every compressive step.
struct Stream {
    rows: std::io::BufWriter<std::fs::File>,
    events: std::io::BufWriter<std::fs::File>,
    rows_path: std::path::PathBuf,
    events_path: std::path::PathBuf,
}

impl Stream {
    fn open(dir: &Path) -> Result<Stream> {
        let open = |name: &str,
                    header: &str|
         -> Result<(std::io::BufWriter<std::fs::File>, std::path::PathBuf)> {
            let path = dir.join(name);
            let err = |source| Error::Output {
                path: path.clone(),
                source,
            };
            let mut w = std::io::BufWriter::new(std::fs::File::create(&path).map_err(err)?);
            std::io::Write::write_all(&mut w, header.as_bytes()).map_err(err)?;
            Ok((w, path))
        };
        let (rows, rows_path) = open("stress_strain.csv", report::STRESS_STRAIN_HEADER)?;
        let (events, events_path) = open("events.csv", report::EVENTS_HEADER)?;
        Ok(Stream {
            rows,
            events,
            rows_path,
            events_path,
        })
    }

    /// Appends `events` to events.csv and flushes it.
    fn write_events(&mut self, events: &[crate::engine::Event]) -> Result<()> {
        use std::io::Write;
        let err = |source| Error::Output {
            path: self.events_path.clone(),
            source,
        };
        for e in events {
            self.events
                .write_all(report::event_line(e).as_bytes())
                .map_err(err)?;
        }
        self.events.flush().map_err(err)
    }

    /// Appends the rows to stress_strain.csv and flushes it.
    fn write_rows<'r>(&mut self, rows: impl Iterator<Item = &'r Row>) -> Result<()> {
        use std::io::Write;
        let err = |source| Error::Output {
            path: self.rows_path.clone(),
            source,
        };
        for r in rows {
            self.rows
                .write_all(report::stress_strain_line(r).as_bytes())
                .map_err(err)?;
        }
        self.rows.flush().map_err(err)
    }

    /// Writes what a run had streamed by its checkpoint: the rows every `every` compressive
    /// steps and the events that were final.
    fn replay(&mut self, rows: &[Row], events: &[crate::engine::Event], every: u64) -> Result<()> {
        self.write_events(events)?;
        self.write_rows(
            rows.iter()
                .filter(|r| r.compressive_step.is_multiple_of(every)),
        )
    }

    fn step(&mut self, row: &Row, events: &[crate::engine::Event], every: u64) -> Result<()> {
        if !events.is_empty() {
            self.write_events(events)?;
        }
        if row.compressive_step.is_multiple_of(every) {
            self.write_rows(std::iter::once(row))?;
        }
        Ok(())
    }
}

/// What a run writes into its folder; another run's copies of these make the folder taken.
pub const RUN_OUTPUTS: [&str; 12] = [
    "resolved.toml",
    "checkpoint.bin",
    "summary.json",
    "stress_strain.csv",
    "events.csv",
    "tip.csv",
    "stress_strain.png",
    "band.gif",
    "band_stress.gif",
    "frames",
    "frames_stress",
    "snapshots",
];

/// Makes `out_dir` this run's own: refused while it holds another run's outputs, unless
/// `force`, which removes them (and only them) first.
pub fn claim_folder(out_dir: &Path, force: bool) -> Result<()> {
    let found: Vec<&str> = RUN_OUTPUTS
        .iter()
        .copied()
        .filter(|n| out_dir.join(n).exists())
        .collect();
    if found.is_empty() {
        return Ok(());
    }
    if !force {
        return Err(Error::FolderInUse {
            path: out_dir.to_path_buf(),
            found: found.join(", "),
        });
    }
    for n in found {
        let p = out_dir.join(n);
        let r = if p.is_dir() {
            std::fs::remove_dir_all(&p)
        } else {
            std::fs::remove_file(&p)
        };
        r.map_err(|source| Error::Output { path: p, source })?;
    }
    Ok(())
}

/// Runs `compressive_steps` of the scene on `engine` and writes every output into `out_dir`.
pub fn run_to_folder(
    setup: &Setup,
    engine: &mut dyn Engine,
    compressive_steps: u64,
    frames_every: u64,
    style: FrameStyle,
    out_dir: &Path,
    progress: impl FnMut(u64),
) -> Result<(RunOutput, FrameReport)> {
    let opts = RunOptions {
        frames_every,
        style,
        checkpoint_every: CheckpointEvery::Never,
        resume: None,
    };
    run_to_folder_with(setup, engine, compressive_steps, out_dir, opts, progress)
}

/// How [`run_to_folder_with`] runs: frames, checkpoints, and the checkpoint it resumes from.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Compressive steps between frames (0: none); a resumed run takes its checkpoint's.
    pub frames_every: u64,
    pub style: FrameStyle,
    /// How often `out_dir/checkpoint.bin` is written (see [`crate::checkpoint`]).
    pub checkpoint_every: CheckpointEvery,
    /// Continue from this checkpoint of `out_dir` (from [`open_resume`]).
    pub resume: Option<Checkpoint>,
}

/// The scene of a run's folder (its resolved.toml) and the folder's checkpoint, refused where
/// the two are not of the same scene.
pub fn open_resume(dir: &Path) -> Result<(Setup, Checkpoint)> {
    let setup = crate::analysis::sweep_report::setup_of(dir)?;
    if !checkpoint::path(dir).exists() {
        return Err(Error::Checkpoint(format!(
            "{} holds no {} (a run writes one with --checkpoint-every, and removes it once complete)",
            dir.display(),
            checkpoint::FILE
        )));
    }
    let ck = checkpoint::load(dir)?;
    if toml::to_string(&setup.scene).ok().as_deref() != Some(ck.scene.as_str()) {
        return Err(Error::Checkpoint(format!(
            "{} is not of the scene in {}",
            checkpoint::path(dir).display(),
            dir.join("resolved.toml").display()
        )));
    }
    Ok((setup, ck))
}

/// [`run_to_folder`] with checkpoints, or resumed from one: the resumed run rewrites the
/// streamed stress_strain.csv and events.csv as they stood at the checkpoint, continues
/// them, and ends with the files the run uninterrupted would have written (wall times
/// aside). A run that completes removes its checkpoint.
pub fn run_to_folder_with(
    setup: &Setup,
    engine: &mut dyn Engine,
    compressive_steps: u64,
    out_dir: &Path,
    opts: RunOptions,
    mut progress: impl FnMut(u64),
) -> Result<(RunOutput, FrameReport)> {
    let RunOptions {
        frames_every,
        style,
        checkpoint_every,
        resume,
    } = opts;
    if let Some(c) = &resume {
        if c.mark.total != compressive_steps {
            return Err(Error::Checkpoint(format!(
                "the checkpoint is of a run of {} compressive steps, not {compressive_steps}",
                c.mark.total
            )));
        }
        engine.restore(setup, c.mark.cs, c.mark.time_steps, &c.state)?;
    }
    report::write_start(out_dir, setup, &engine.describe(), compressive_steps)?;
    let extent = [setup.lattice.width * 1e3, setup.lattice.height * 1e3];
    let mut frames = if frames_every > 0 {
        match Frames::sharing(engine.gpu_context(), out_dir, extent, style, true) {
            Ok(f) => Some(f),
            Err(e) => {
                eprintln!("{}: frames skipped: {e}", setup.scene.name);
                None
            }
        }
    } else {
        None
    };
    let snap_dir = out_dir.join("snapshots");
    if frames_every > 0 {
        std::fs::create_dir_all(&snap_dir).map_err(|source| Error::Output {
            path: snap_dir.clone(),
            source,
        })?;
        if let Some(c) = &resume {
            refeed_frames(
                out_dir,
                &snap_dir,
                frames_every,
                c.mark.cs,
                style,
                &mut frames,
            )?;
        }
    }
    let mut on_frame = |row: &Row, st: &State<f64>| -> Result<()> {
        let snap = Snapshot::new(setup, st, row);
        snap.save(&snap_dir.join(format!("{:06}.json", row.compressive_step)))?;
        if let Some(f) = frames.as_mut() {
            f.frame(&snap)?;
        }
        Ok(())
    };
    // Streamed as the run goes, so a killed run leaves its history; rewritten whole at the end.
    let mut stream = Stream::open(out_dir)?;
    let every = setup.scene.output.every;
    if let Some(c) = &resume {
        stream.replay(&c.rows, &c.events[..c.mark.pending_from], every)?;
    }
    let mut on_step = |row: &Row, events: &[crate::engine::Event]| -> Result<()> {
        stream.step(row, events, every)
    };
    let scene_text = toml::to_string(&setup.scene).expect("the scene is plain data");
    let backend = engine.describe();
    let mut on_checkpoint = |c: Checkpointed<'_>| -> Result<()> {
        checkpoint::save(
            out_dir,
            checkpoint::Parts {
                scene: &scene_text,
                backend: &backend,
                mark: c.mark,
                state: c.state,
                rows: c.rows,
                events: c.events,
            },
        )
    };
    let run = run_from(
        setup,
        engine,
        compressive_steps,
        resume.map(|c| Resume {
            mark: c.mark,
            rows: c.rows,
            events: c.events,
        }),
        Observers {
            progress: &mut progress,
            frame_every: frames_every,
            on_frame: &mut on_frame,
            on_step: &mut on_step,
            checkpoint_every,
            on_checkpoint: &mut on_checkpoint,
        },
    );
    // The movie gets its trailer on every exit path.
    let mut output = match run {
        Ok(o) => o,
        Err(e) => {
            if let Some(f) = frames.take() {
                let _ = f.finish();
            }
            return Err(e);
        }
    };
    if let Some(last) = output.rows.last() {
        let snap = Snapshot::new(setup, &engine.state_f64(), last);
        output.summary.band = Some(crate::analysis::run_band::analyze(
            setup,
            &snap,
            &output.rows,
            &output.events,
        ));
    }
    // What the run cost is in the summary; how far it is from float64 at a finer dt is this.
    output.summary.error_check = crate::analysis::error_check::check(setup, &output.rows, 0.05)?;
    let mut rep = FrameReport {
        frames: frames.as_ref().map_or(0, |f| f.count),
        frames_every,
        gif_seconds: 0.0,
    };
    let gif_start = std::time::Instant::now();
    if let Some(f) = frames {
        f.finish()?;
    }
    rep.gif_seconds = gif_start.elapsed().as_secs_f64();
    report::write_outputs(out_dir, setup, &output)?;
    let tips = crate::analysis::tip::records(setup, &output.events);
    report::write(&out_dir.join("tip.csv"), &crate::analysis::tip::csv(&tips))?;
    let onset = output
        .summary
        .onset_eps_yy
        .zip(output.summary.onset_sigma_yy);
    plot::stress_strain_png(
        &out_dir.join("stress_strain.png"),
        &format!("{} — {}", setup.scene.name, output.summary.backend),
        &output.rows,
        onset,
    )?;
    if output.summary.status == "complete" {
        let path = checkpoint::path(out_dir);
        match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(Error::Output { path, source: e })
            }
            _ => {}
        }
    }
    Ok((output, rep))
}

/// Before a resumed run's first step: drops the snapshots and frames that the run resumed
/// would not have (those after the checkpoint, and those of an earlier interruption off the
/// `frames_every` schedule) and renders the checkpoint's frames into the new movie again.
fn refeed_frames(
    out_dir: &Path,
    snap_dir: &Path,
    frames_every: u64,
    cs: u64,
    style: FrameStyle,
    frames: &mut Option<Frames>,
) -> Result<()> {
    let frame_dir = out_dir.join(Frames::names(style.color_by).0);
    for dir in [snap_dir, frame_dir.as_path()] {
        let Ok(entries) = std::fs::read_dir(dir) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            let step = p
                .file_stem()
                .and_then(|s| s.to_str())
                .and_then(|s| s.parse::<u64>().ok());
            if step.is_some_and(|s| s > cs || !s.is_multiple_of(frames_every)) {
                std::fs::remove_file(&p).map_err(|source| Error::Output { path: p, source })?;
            }
        }
    }
    if let Some(f) = frames.as_mut() {
        for step in (frames_every..=cs).step_by(frames_every as usize) {
            let p = snap_dir.join(format!("{step:06}.json"));
            if p.exists() {
                f.frame(&Snapshot::load(&p)?)?;
            }
        }
    }
    Ok(())
}
