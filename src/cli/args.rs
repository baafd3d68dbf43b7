//! The command line's arguments (clap).

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

use cbdem::backend::Precision;
use cbdem::base::style::Renderer;
use cbdem::gpu::layout::GpuPath;
use cbdem::render::ColorBy;
use cbdem::run::request::BackendKind as Backend;

#[derive(Parser)]
#[command(
    name = "cbdem",
    version,
    about = "Compaction bands in porous sandstone: a bonded lattice DEM with an elliptical yield cap"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PathArg {
    /// Two dispatches per time step, many workgroups.
    Dispatches,
    /// One dispatch per compressive step in a single workgroup.
    Fused,
}

impl From<PathArg> for GpuPath {
    fn from(p: PathArg) -> GpuPath {
        match p {
            PathArg::Dispatches => GpuPath::Dispatches,
            PathArg::Fused => GpuPath::Fused,
        }
    }
}

#[derive(Subcommand)]
pub enum Command {
    /// Simulate a scene and write its output folder.
    Run(RunArgs),
    /// The band tip of a finished run: which bonds trigger, how close the runner-up is,
    /// which ends shrink, the settled force and the avalanche sizes.
    Tip(TipArgs),
    /// Remake frames (and band.gif) from a finished run's snapshots.
    Render(RenderArgs),
    /// Validate a scene and print its derived parameters.
    Check {
        /// The scene file (a run folder's resolved.toml is one too).
        scene: PathBuf,
    },
    /// Element-steps per second of the backends on the small and large lattices (and larger with --backend gpu).
    Bench(BenchArgs),
    /// List the GPU adapters with the limits that matter here.
    Info,
    /// Error against run time across dt, substeps, backends and precisions, against the finest CPU f64 run.
    Convergence(ConvergenceArgs),
    /// Rank combinations of readings by the observations of the paper they reproduce (docs/results/paper/readings.md).
    Readings(ReadingsArgs),
    /// Virtual lab tests on the scene's lattice: E, ν, tensile strength, UCS, yield stress.
    Lab(LabArgs),
    /// Run many scenes (one per core on the CPU) and write report.md and contact_sheet.png.
    Sweep(SweepArgs),
}

/// The arguments of `cbdem run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// The scene file (not with --resume, which reads the folder's resolved.toml).
    #[arg(required_unless_present = "resume")]
    pub scene: Option<PathBuf>,
    /// Output folder (default: out/<scene name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Where the kernels run.
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: Backend,
    /// GPU adapter whose name contains this (else WGPU_ADAPTER_NAME, else the default).
    #[arg(long)]
    pub adapter: Option<String>,
    /// GPU path (default: fused for small scenes on a real GPU, dispatches otherwise).
    #[arg(long, value_enum)]
    pub gpu_path: Option<PathArg>,
    /// Precision of the CPU backend (default f64, the reference); the GPU runs f32 only.
    #[arg(long, value_enum)]
    pub precision: Option<Precision>,
    /// CPU threads (0: on the fast path, one thread or one per core this process may use,
    /// whichever measures faster as the run goes; on the reference twin, one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Run only the first N compressive steps.
    #[arg(long)]
    pub steps: Option<u64>,
    /// Run a dt above the stability limit (the run is then watched and stopped when it blows up).
    #[arg(long)]
    pub allow_unstable: bool,
    /// No progress bar and no summary.
    #[arg(long)]
    pub quiet: bool,
    /// Clear another run's outputs from the output folder first (otherwise it is refused).
    #[arg(long)]
    pub force: bool,
    /// Compressive steps between frames (default: the scene's output.frames_every; 0: none).
    #[arg(long, value_parser = clap::value_parser!(u64).range(..=i64::MAX as u64))]
    pub frames_every: Option<u64>,
    /// What the frames' colours show (default: state; a resume's are its run's).
    #[arg(long, value_enum)]
    pub color_by: Option<ColorBy>,
    /// Leave broken bonds out of the frames.
    #[arg(long)]
    pub no_bonds: bool,
    /// What draws the frames' discs: the GPU adapter, else the CPU (auto), only a GPU adapter,
    /// or the CPU (a resume may change it: the pictures differ at most at disc edges).
    #[arg(long, value_enum)]
    pub renderer: Option<Renderer>,
    /// The order view's colour map from compressive step LO to HI (as "LO,HI"), the same for
    /// every run given it, so that their order pictures compare.
    #[arg(long, value_name = "LO,HI", value_parser = order_range)]
    pub order_range: Option<[u64; 2]>,
    /// Write OUT/checkpoint.bin every N compressive steps (default: about every 2 minutes
    /// of wall time; 0: never); a run that completes removes it.
    #[arg(long)]
    pub checkpoint_every: Option<u64>,
    /// Write the VTK series (vtu/NNNNNN.vtu, run.pvd) at every frame, for ParaView.
    #[arg(long)]
    pub vtk: bool,
    /// Continue the run in this output folder from its checkpoint.bin, with its scene, its
    /// length and its outputs (frames, their colours, VTK); the backend comes from the flags
    /// (an f64 checkpoint resumes on the CPU in f64, an f32 one on the CPU in f32 or the GPU).
    #[arg(long, value_name = "OUT_DIR", conflicts_with_all = ["scene", "out", "steps", "force", "frames_every", "allow_unstable"])]
    pub resume: Option<PathBuf>,
    /// With --resume: resume a checkpoint written by another build of cbdem (refused
    /// otherwise: its physics may differ).
    #[arg(long, requires = "resume")]
    pub resume_any_version: bool,
}

/// The arguments of `cbdem tip`.
#[derive(clap::Args)]
pub struct TipArgs {
    /// A run's output folder.
    pub dir: PathBuf,
    /// Also replay the run on the CPU (f64) to the tip element's compaction and draw the
    /// force-state paths of its bonds with the cap, beside the σyy field (tip_paths.png
    /// and tip_paths.json in the folder).
    #[arg(long)]
    pub plot: bool,
    /// With --plot: the tip element (default: the first decision point of --decisions away
    /// from the walls; the central onset's element is `--element` of the onset).
    #[arg(long, requires = "plot")]
    pub element: Option<usize>,
    /// Replay the run on the CPU (f64) and find the decision points: compactions whose trigger
    /// and runner-up were within 3 % in cap ratio and differed in |Fs|/Fn by more than 0.05,
    /// with the k* at which their order flips; the counterfactual k (which contact would have
    /// won at k = 0.5 … ∞ from the same force state), the trigger mix, the front's races and
    /// the mirror symmetry (decisions.csv, counterfactual_k.csv and decisions.json).
    #[arg(long)]
    pub decisions: bool,
}

/// The arguments of `cbdem render`.
#[derive(clap::Args)]
pub struct RenderArgs {
    /// The run's output folder.
    pub dir: PathBuf,
    /// Only the snapshot of this compressive step (no movie).
    #[arg(long)]
    pub step: Option<u64>,
    /// What the frames' colours show.
    #[arg(long, value_enum, default_value = "state")]
    pub color_by: ColorBy,
    /// Leave broken bonds out of the frames.
    #[arg(long)]
    pub no_bonds: bool,
    /// What draws the discs: the GPU adapter, else the CPU (auto), only a GPU adapter, or the CPU.
    #[arg(long, value_enum, default_value = "auto")]
    pub renderer: Renderer,
    /// The order view's colour map from compressive step LO to HI (as "LO,HI"; default: the
    /// run's first to last first compaction), so that several runs' order pictures compare.
    #[arg(long, value_name = "LO,HI", value_parser = order_range)]
    pub order_range: Option<[u64; 2]>,
    /// Frame width in pixels (200 to 8192).
    #[arg(long, default_value_t = 1600, value_parser = clap::value_parser!(u32).range(200..=8192))]
    pub width: u32,
    /// Write the VTK series (vtu/, run.pvd) from the snapshots instead of frames.
    #[arg(long, conflicts_with_all = ["step", "color_by", "no_bonds", "width"])]
    pub vtk: bool,
    /// With --vtk: raw (uncompressed) VTK files.
    #[arg(long, requires = "vtk")]
    pub no_compress: bool,
    /// Only final_order.png and final_analysis.png, from the last snapshot and the events
    /// (for a folder of a run from before these pictures).
    #[arg(long, conflicts_with_all = ["step", "color_by", "vtk"])]
    pub finals: bool,
}

/// The arguments of `cbdem bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Compressive steps (of 50 time steps) to time per configuration.
    #[arg(long, default_value_t = 40)]
    pub steps: u64,
    /// Time these scenes (files or folders) whole instead, end to end through the loading
    /// driver: the fast CPU path in f64 and f32 and the reference in f64, on 1 and 2 threads.
    #[arg(long, num_args = 1..)]
    pub scenes: Vec<PathBuf>,
    /// Time the sweep of these scenes (files or folders) whole, four ways in one run: the
    /// fast CPU path in f64 and f32 a scene per core, the GPU each scene its own engine,
    /// and GPU ensembles; the folders go under DIR/bench_sweep (see --out).
    #[arg(long, num_args = 1.., conflicts_with = "scenes")]
    pub sweep: Vec<PathBuf>,
    /// Where --sweep writes its folders.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Which grid to time: cpu (or cpu-reference) the CPU paths on the small and large
    /// lattices; gpu (or auto) the GPU paths against CPU f32, up to 10⁶ elements.
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: Backend,
    /// GPU adapter whose name contains this (else WGPU_ADAPTER_NAME, else the default).
    #[arg(long)]
    pub adapter: Option<String>,
    /// With --scenes: time `cbdem run SCENE` as a user runs it, frames included, beside the
    /// thread and frame variants, each --repeat times, interleaved (folders under --out).
    #[arg(long, requires = "scenes")]
    pub as_run: bool,
    /// Rounds of --as-run (the median, min and max are reported).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub repeat: u64,
    /// With --as-run: also time every variant beside a competing busy process (a child
    /// spinning on one core).
    #[arg(long, requires = "as_run")]
    pub busy: bool,
    /// Spin until killed (the competing busy process of --busy).
    #[arg(long, hide = true)]
    pub spin: bool,
}

/// The arguments of `cbdem convergence`.
#[derive(clap::Args)]
pub struct ConvergenceArgs {
    /// The scene file whose runs are compared.
    pub scene: PathBuf,
    /// Compressive steps of each run (default: the scene's).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Output folder: convergence.csv, convergence.md, error_vs_time.png.
    #[arg(long)]
    pub out: PathBuf,
    /// Leave the GPU runs out.
    #[arg(long)]
    pub no_gpu: bool,
    /// Only rebuild convergence.md and error_vs_time.png from DIR/convergence.csv.
    #[arg(long)]
    pub report_only: bool,
}

/// The arguments of `cbdem readings`.
#[derive(clap::Args)]
pub struct ReadingsArgs {
    /// Sweep output folders holding `<combination>_k<k>[_r<seed>]` runs.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Markdown file to write (final frames go to a `readings/` folder beside it).
    #[arg(long, required_unless_present = "gamma_k")]
    pub doc: Option<PathBuf>,
    /// Also (or only) plot γ(k), one line per reading, from runs named `<reading>_k<k>` at any
    /// k: this PNG, with its table as .md and .csv beside it.
    #[arg(long, value_name = "PNG")]
    pub gamma_k: Option<PathBuf>,
    /// Wall time of the sweep to state in the report (s).
    #[arg(long)]
    pub sweep_seconds: Option<f64>,
}

/// The arguments of `cbdem lab`.
#[derive(clap::Args)]
pub struct LabArgs {
    /// The scene file whose lattice and material are tested.
    pub scene: PathBuf,
    /// Output folder (default: out/<scene name>_lab, or out/<scene name>_envelope).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Instead of the lab tests: the yield envelope, from compressions of the intact lattice
    /// with the side walls held at each of these confining pressures σ3 (Pa, comma-separated,
    /// e.g. 0,10e6,20e6) — envelope.csv, envelope.png and the fitted cap.
    #[arg(long, value_delimiter = ',', value_name = "SIGMA3,...")]
    pub envelope: Option<Vec<f64>>,
    /// Tests run side by side for --envelope, each on one thread (default: the cores this
    /// process may use).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

/// The arguments of `cbdem sweep`.
#[derive(clap::Args)]
pub struct SweepArgs {
    /// Scene files and folders of scene files.
    #[arg(required = true)]
    pub scenes: Vec<PathBuf>,
    /// Output folder: one folder per scene, with report.md, report.html and contact_sheet.png.
    #[arg(long)]
    pub out: PathBuf,
    /// Where the kernels run.
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: Backend,
    /// Precision of the CPU backend; the GPU runs f32 only.
    #[arg(long, value_enum, default_value = "f64")]
    pub precision: Precision,
    /// Scenes at a time (0: one per core).
    #[arg(long, default_value_t = 0)]
    pub jobs: usize,
    /// Only rebuild report.md and contact_sheet.png from the folders of an earlier sweep.
    #[arg(long)]
    pub report_only: bool,
    /// Clear earlier outputs from the scenes' folders first (otherwise they are refused).
    #[arg(long)]
    pub force: bool,
    /// Run each scene this many times, each with its own tiny reproducible perturbation
    /// of the initial positions (folders `<name>_r1` …); 0: once, unperturbed.
    #[arg(long, default_value_t = 0)]
    pub replicas: u32,
    /// Run only scene N of the sweep (scene files in order, replicas expanded; from 0),
    /// skipping it when its folder is already complete: one task of a job array.
    #[arg(long, value_name = "N", conflicts_with = "report_only")]
    pub task: Option<usize>,
    /// Write a job array for a scheduler instead of running: `--emit slurm DIR` writes
    /// DIR/array.sbatch (one scene per task), DIR/report.sbatch and DIR/submit.sh.
    #[arg(long, num_args = 2, value_names = ["KIND", "DIR"], conflicts_with_all = ["task", "report_only"])]
    pub emit: Vec<String>,
    /// With --emit: an sbatch option for both scripts' headers, as one word
    /// (--sbatch-arg=--time=02:00:00, --sbatch-arg=--account=geo); repeatable. The GPU
    /// backend's tasks ask for --gres=gpu:1 unless one of these names --gres.
    #[arg(
        long,
        value_name = "OPTION",
        allow_hyphen_values = true,
        requires = "emit"
    )]
    pub sbatch_arg: Vec<String>,
    /// With --task: the task map (tasks.tsv of an --emit folder) that names each task's scene.
    #[arg(long, value_name = "TSV", requires = "task", conflicts_with = "emit")]
    pub task_map: Option<PathBuf>,
    /// With --emit: at most this many array tasks at once (Slurm's %K; 0: no limit).
    #[arg(long, default_value_t = 0, requires = "emit")]
    pub max_running: usize,
    /// With --emit: the cluster's MaxArraySize (slurm.conf; Slurm's default is 1001), the
    /// most tasks an array may have.
    #[arg(long, default_value_t = cbdem::run::slurm::DEFAULT_MAX_ARRAY_SIZE, requires = "emit")]
    pub max_array_size: usize,
    /// With --task: resume a checkpoint written by another build of cbdem.
    #[arg(long, requires = "task")]
    pub resume_any_version: bool,
    /// On the GPU, run each scene as its own engine instead of packing the scenes one
    /// workgroup reaches into ensembles (each batch of all of them one submission).
    #[arg(long)]
    pub no_ensemble: bool,
}

/// "LO,HI", two compressive steps with LO < HI.
fn order_range(text: &str) -> Result<[u64; 2], String> {
    let (lo, hi) = text
        .split_once(',')
        .ok_or_else(|| format!("{text:?}: give two compressive steps as LO,HI"))?;
    // At most i64::MAX: the run folder records it in TOML, whose integers are i64.
    let step = |s: &str| {
        s.trim()
            .parse::<u64>()
            .ok()
            .filter(|&v| v <= i64::MAX as u64)
            .ok_or_else(|| format!("{s:?} is not a compressive step"))
    };
    let (lo, hi) = (step(lo)?, step(hi)?);
    if lo >= hi {
        return Err(format!("LO ({lo}) must be below HI ({hi})"));
    }
    Ok([lo, hi])
}
