//! The `run` command as one library call: a scene file (or a folder to resume) through its
//! checks, its backend and the loading driver to a finished output folder.

use std::path::{Path, PathBuf};

use crate::backend::{self, Backend, Precision};
use crate::base::error::{Error, Result};
use crate::base::observe::Observer;
use crate::base::style::Renderer;
use crate::engine::drive::CheckpointEvery;
use crate::gpu::layout::GpuPath;
use crate::model::setup::Setup;
use crate::output::lock::FolderLock;
use crate::render::{ColorBy, FrameStyle};
use crate::run::folder::{open_resume, run_to_folder, FrameReport, RunOptions, RunOutput};
use crate::scene::Scene;

/// Which kind of backend a run asks for; its precision and threads come with [`Request`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum BackendKind {
    /// The CPU (f64 or f32): the fast structure-of-arrays path, bit for bit the reference
    Cpu,
    /// The CPU reference itself: the scalar twins of the WGSL kernels
    CpuReference,
    /// WGSL kernels on a wgpu adapter (f32)
    Gpu,
    /// The GPU when an adapter is found, else the CPU
    Auto,
}

impl BackendKind {
    /// The backend of this kind; `precision` and `threads` serve the CPU, `adapter` and `path`
    /// the GPU.
    pub fn backend(
        self,
        precision: Precision,
        threads: usize,
        adapter: Option<String>,
        path: Option<GpuPath>,
    ) -> Backend {
        match self {
            BackendKind::Cpu => Backend::Cpu { precision, threads },
            BackendKind::CpuReference => Backend::CpuReference { precision, threads },
            BackendKind::Gpu => Backend::Gpu { adapter, path },
            BackendKind::Auto => Backend::Auto {
                precision,
                threads,
                adapter,
                path,
            },
        }
    }
}

/// What a `run` asks for.
#[derive(Debug, Clone)]
pub struct Request {
    /// The scene file; `None` with `resume`, which reads the folder's resolved.toml.
    pub scene: Option<PathBuf>,
    /// Continue the interrupted run in this folder from its checkpoint.
    pub resume: Option<PathBuf>,
    /// The output folder (default `out/<scene name>`).
    pub out: Option<PathBuf>,
    pub backend: BackendKind,
    /// CPU precision (default f64, or a resumed checkpoint's).
    pub precision: Option<Precision>,
    pub threads: usize,
    pub adapter: Option<String>,
    pub gpu_path: Option<GpuPath>,
    /// Run only the first N compressive steps.
    pub steps: Option<u64>,
    pub allow_unstable: bool,
    pub force: bool,
    /// Compressive steps between frames (default the scene's `output.frames_every`).
    pub frames_every: Option<u64>,
    /// What the frames' colours show (default the scene's `output.color_by`; a resume's, its
    /// run's).
    pub color_by: Option<ColorBy>,
    /// Leave broken bonds out of the frames (as the scene's `output.broken_bonds = false`).
    pub no_bonds: bool,
    /// What draws the frames' discs (default auto; a resume's, its run's unless given).
    pub renderer: Option<Renderer>,
    /// The order view's colour map (default the run's span; a resume's, its run's unless given).
    pub order_range: Option<[u64; 2]>,
    /// Compressive steps between checkpoints (default every 120 s of wall time; 0: never).
    pub checkpoint_every: Option<u64>,
    /// Write the VTK series at every frame (as the scene's `output.vtk`).
    pub vtk: bool,
    /// Resume a checkpoint written by another build of cbdem.
    pub resume_any_version: bool,
}

/// A finished (or guard-stopped, or interrupted) run.
#[derive(Debug, Clone)]
pub struct Finished {
    pub output: RunOutput,
    pub frames: FrameReport,
    pub frames_every: u64,
    pub dir: PathBuf,
    /// The scene's dt over its stability limit (above 1 only with `allow_unstable`).
    pub dt_fraction: f64,
}

/// More threads than this many elements each only wait at the barriers.
const ELEMENTS_PER_THREAD: usize = 256;

/// Runs the request into its folder. The folder's lock comes first ([`FolderLock`], refused at
/// once while another process holds it), then every check, then the claim of the folder, after
/// which every way out leaves a status in summary.json ([`run_to_folder`]).
pub fn run(req: &Request, observer: &dyn Observer) -> Result<Finished> {
    // A new run's scene is read once, first: its name is the default folder's. Nothing in the
    // folder is looked at before the folder's lock is held.
    let scene = match (&req.resume, &req.scene) {
        (None, Some(path)) => Some(Scene::load(path)?),
        _ => None,
    };
    let lock = take_lock(req, scene.as_ref())?;
    let scene_steps = scene.as_ref().map(|s| s.loading.compressive_steps);
    let (setup, checkpoint, style) = match scene {
        None => {
            let (setup, c) = open_resume(&lock, req.resume_any_version)?;
            let style = resumed_style(req, &lock, &setup)?;
            (setup, Some(c), style)
        }
        Some(mut scene) => {
            // The run's output options, as its folder will record them.
            if let Some(n) = req.frames_every {
                scene.output.frames_every = n;
            }
            scene.output.vtk |= req.vtk;
            // The run is `--steps` long: the memory check counts its rows, not the scene's
            // (a 2e8-step scene runs 10 under --steps 10). Longer is refused below.
            if let Some(n) = req
                .steps
                .filter(|&n| n > 0 && n <= scene.loading.compressive_steps)
            {
                scene.loading.compressive_steps = n;
            }
            let style = FrameStyle {
                color_by: req.color_by.unwrap_or(scene.output.color_by),
                bonds: !req.no_bonds && scene.output.broken_bonds,
                renderer: req.renderer.unwrap_or_default(),
                order_range: req.order_range,
                ..FrameStyle::default()
            };
            (Setup::new(scene, req.allow_unstable)?, None, style)
        }
    };
    let scene_steps = scene_steps.unwrap_or(setup.scene.loading.compressive_steps);
    let total = match &checkpoint {
        Some(c) => c.mark.total,
        None => req.steps.unwrap_or(scene_steps),
    };
    let steps_flag = |allowed: String| Error::Flag {
        flag: "--steps".into(),
        value: total.to_string(),
        allowed,
    };
    if total == 0 {
        return Err(steps_flag(
            "a run needs at least one compressive step".into(),
        ));
    }
    if total > scene_steps {
        return Err(steps_flag(format!(
            "longer than the scene's {scene_steps} compressive steps (loading.compressive_steps); lengthen the scene instead"
        )));
    }
    if req.backend == BackendKind::Gpu && req.precision == Some(Precision::F64) {
        return Err(Error::Flag {
            flag: "--precision".into(),
            value: "f64".into(),
            allowed: "f32 with --backend gpu: the GPU backend runs float32 only (f64 transcendentals are wrong on lavapipe and many GPUs lack f64); use --backend cpu for f64".into(),
        });
    }
    // A resumed run keeps its checkpoint's precision unless told otherwise.
    let precision =
        req.precision
            .unwrap_or(match checkpoint.as_ref().map(|c| c.state.precision()) {
                Some("f32") => Precision::F32,
                _ => Precision::F64,
            });
    let cap = (setup.lattice.len() / ELEMENTS_PER_THREAD).max(1);
    let threads = if req.threads > cap {
        observer.note(&format!(
            "--threads {}: capped at {cap} for {} elements (at least {ELEMENTS_PER_THREAD} elements a thread)",
            req.threads,
            setup.lattice.len()
        ));
        cap
    } else {
        req.threads
    };
    let backend = req
        .backend
        .backend(precision, threads, req.adapter.clone(), req.gpu_path);
    let mut engine = backend::engine(&setup, &backend, observer)?;
    let frames_every = match &checkpoint {
        Some(c) => c.mark.frames_every,
        None => setup.scene.output.frames_every,
    };
    // Pictures asked for on a GPU adapter, and none opens: refused before the folder is
    // touched, rather than a run without the pictures it was asked for.
    if style.renderer == Renderer::Gpu && frames_every > 0 && engine.gpu_context().is_none() {
        if let Err(e) = crate::base::device::GpuContext::new(req.adapter.as_deref()) {
            return Err(Error::Flag {
                flag: "--renderer".into(),
                value: "gpu".into(),
                allowed: format!(
                    "a GPU adapter to draw the pictures on ({e}); --renderer auto or cpu draws them on the CPU"
                ),
            });
        }
    }
    // The VTK series is written at the frames: a run with none would write none, silently.
    if req.vtk && frames_every == 0 {
        return Err(Error::Flag {
            flag: "--vtk".into(),
            value: "with no frames".into(),
            allowed: "a run with frames: the VTK series is written at each frame, and this run has none (--frames-every 0 or output.frames_every = 0); give --frames-every N > 0 with --vtk".into(),
        });
    }
    // A resume keeps the cadence its run recorded unless told another.
    let checkpoint_every = match &checkpoint {
        Some(_) if req.checkpoint_every.is_none() => {
            crate::output::resolved::checkpoint_every(lock.dir())?
        }
        _ => req.checkpoint_every,
    };
    let opts = RunOptions {
        frames_every,
        style,
        checkpoint_every: match checkpoint_every {
            None => CheckpointEvery::Seconds(120.0),
            Some(0) => CheckpointEvery::Never,
            Some(n) => CheckpointEvery::Steps(n),
        },
        // A new run's folder is claimed once every check has passed: a refused run (a disk
        // too small, say) removes nothing, even with --force.
        claim: checkpoint.is_none().then_some(req.force),
        resume: checkpoint,
        vtk: setup.scene.output.vtk,
        adapter: req.adapter.clone(),
    };
    let (output, frames) = run_to_folder(&setup, engine.as_mut(), total, &lock, opts, observer)?;
    Ok(Finished {
        output,
        frames,
        frames_every,
        dir: lock.dir().to_path_buf(),
        dt_fraction: setup.derived.dt_fraction,
    })
}

/// The lock of the request's folder: the resumed one, `--out`, or `out/<name>` of the new run's
/// `scene`.
fn take_lock(req: &Request, scene: Option<&Scene>) -> Result<FolderLock> {
    match (&req.resume, scene) {
        (Some(dir), _) => {
            if !dir.is_dir() {
                return Err(Error::Checkpoint(format!(
                    "--resume {}: not a run folder (no such folder)",
                    dir.display()
                )));
            }
            FolderLock::take(dir)
        }
        (None, Some(scene)) => match &req.out {
            Some(d) => FolderLock::take(d),
            None => FolderLock::take(&Path::new("out").join(&scene.name)),
        },
        (None, None) => Err(Error::Flag {
            flag: "SCENE".into(),
            value: String::new(),
            allowed: "a scene file, or --resume with a run folder".into(),
        }),
    }
}

/// A resumed run's frame style, its folder's; a flag that would change the run's outputs is
/// refused by name (the frame cadence is refused by the command line itself).
fn resumed_style(req: &Request, lock: &FolderLock, setup: &Setup) -> Result<FrameStyle> {
    let mut style = crate::output::resolved::frame_style(lock.dir())?;
    // Only what draws the discs may change: the pictures differ at most at disc edges.
    style.renderer = req.renderer.unwrap_or(style.renderer);
    let refuse = |flag: &str, value: String, ran: String| {
        Error::Flag {
        flag: flag.into(),
        value,
        allowed: format!(
            "a resume continues its run's outputs as they began ({ran}); leave the flag out, or start a new run"
        ),
    }
    };
    if req.vtk && !setup.scene.output.vtk {
        return Err(refuse(
            "--vtk",
            "on".into(),
            "the run wrote no VTK series".into(),
        ));
    }
    if let Some(c) = req.color_by.filter(|&c| c != style.color_by) {
        return Err(refuse(
            "--color-by",
            format!("{c:?}").to_lowercase(),
            format!("its frames are coloured by {:?}", style.color_by).to_lowercase(),
        ));
    }
    if let Some([lo, hi]) = req.order_range.filter(|&r| Some(r) != style.order_range) {
        return Err(refuse(
            "--order-range",
            format!("{lo},{hi}"),
            match style.order_range {
                Some([a, b]) => format!("its order colours span steps {a} to {b}"),
                None => "its order colours span the run".into(),
            },
        ));
    }
    if req.no_bonds && style.bonds {
        return Err(refuse(
            "--no-bonds",
            "on".into(),
            "its frames draw the broken bonds".into(),
        ));
    }
    Ok(style)
}
