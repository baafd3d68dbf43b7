//! A scene run into its output folder: engine, frames and snapshots, files, plot. Shared by `run` and `sweep`.

use std::path::Path;

use crate::engine::{CpuEngine, Engine};
use crate::error::{Error, Result};
use crate::gpu::layout::GpuPath;
use crate::gpu::GpuEngine;
use crate::measure::Row;
use crate::render::{plot, FrameStyle, Frames};
use crate::report;
use crate::run::{run_observed, RunOutput};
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
    let cpu = |precision: Precision, threads: usize| -> Box<dyn Engine> {
        match precision {
            Precision::F64 => Box::new(CpuEngine::<f64>::new(setup, threads)),
            Precision::F32 => Box::new(CpuEngine::<f32>::new(setup, threads)),
        }
    };
    Ok(match backend {
        Backend::Cpu { precision, threads } => cpu(*precision, *threads),
        Backend::Gpu { adapter, path } => {
            Box::new(GpuEngine::with_path(setup, adapter.as_deref(), *path)?)
        }
        Backend::Auto {
            precision,
            threads,
            adapter,
            path,
        } => match GpuEngine::with_path(setup, adapter.as_deref(), *path) {
            Ok(g) => Box::new(g),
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

    fn step(&mut self, row: &Row, events: &[crate::engine::Event], every: u64) -> Result<()> {
        use std::io::Write;
        let err = |path: &std::path::PathBuf| {
            let path = path.clone();
            move |source| Error::Output { path, source }
        };
        for e in events {
            self.events
                .write_all(report::event_line(e).as_bytes())
                .map_err(err(&self.events_path))?;
        }
        if !events.is_empty() {
            self.events.flush().map_err(err(&self.events_path))?;
        }
        if row.compressive_step.is_multiple_of(every) {
            self.rows
                .write_all(report::stress_strain_line(row).as_bytes())
                .map_err(err(&self.rows_path))?;
            self.rows.flush().map_err(err(&self.rows_path))?;
        }
        Ok(())
    }
}

/// What a run writes into its folder; another run's copies of these make the folder taken.
pub const RUN_OUTPUTS: [&str; 11] = [
    "resolved.toml",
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
    report::write_start(out_dir, setup, &engine.describe(), compressive_steps)?;
    let extent = [setup.lattice.width * 1e3, setup.lattice.height * 1e3];
    let mut frames = if frames_every > 0 {
        match Frames::new(out_dir, extent, style, true) {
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
    let mut on_step = |row: &Row, events: &[crate::engine::Event]| -> Result<()> {
        stream.step(row, events, every)
    };
    let run = run_observed(
        setup,
        engine,
        compressive_steps,
        progress,
        frames_every,
        &mut on_frame,
        &mut on_step,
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
    Ok((output, rep))
}
