//! The `cbdem` command line: parse, call the library, print.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};

use cbdem::bench;
use cbdem::gpu::layout::GpuPath;
use cbdem::gpu::GpuEngine;
use cbdem::pipeline::{self, Precision};
use cbdem::render::{plot, ColorBy, FrameStyle, Frames};
use cbdem::run::RunOutput;
use cbdem::scene::Scene;
use cbdem::setup::Setup;
use cbdem::snapshot::Snapshot;
use cbdem::sweep;

#[derive(Parser)]
#[command(
    name = "cbdem",
    version,
    about = "Compaction bands in porous sandstone: a bonded lattice DEM with an elliptical yield cap"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Backend {
    /// The CPU reference (f64 or f32).
    Cpu,
    /// WGSL kernels on a wgpu adapter (f32).
    Gpu,
    /// The GPU when an adapter is found, else the CPU.
    Auto,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum PathArg {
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
enum Command {
    /// Simulate a scene and write its output folder.
    Run {
        /// The scene file (not with --resume, which reads the folder's resolved.toml).
        #[arg(required_unless_present = "resume")]
        scene: Option<PathBuf>,
        /// Output folder (default: out/<scene name>).
        #[arg(long)]
        out: Option<PathBuf>,
        #[arg(long, value_enum, default_value = "cpu")]
        backend: Backend,
        /// GPU adapter whose name contains this (else WGPU_ADAPTER_NAME, else the default).
        #[arg(long)]
        adapter: Option<String>,
        /// GPU path (default: fused for small scenes on a real GPU, dispatches otherwise).
        #[arg(long, value_enum)]
        gpu_path: Option<PathArg>,
        /// Precision of the CPU backend (default f64, the reference); the GPU runs f32 only.
        #[arg(long, value_enum)]
        precision: Option<Precision>,
        /// CPU threads (0: one per core).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Run only the first N compressive steps.
        #[arg(long)]
        steps: Option<u64>,
        /// Run a dt above the stability limit (the run is then watched and stopped when it blows up).
        #[arg(long)]
        allow_unstable: bool,
        /// No progress bar and no summary.
        #[arg(long)]
        quiet: bool,
        /// Clear another run's outputs from the output folder first (otherwise it is refused).
        #[arg(long)]
        force: bool,
        /// Compressive steps between frames (default: the scene's output.frames_every; 0: none).
        #[arg(long)]
        frames_every: Option<u64>,
        /// What the frames' colours show.
        #[arg(long, value_enum, default_value = "state")]
        color_by: ColorBy,
        /// Leave broken bonds out of the frames.
        #[arg(long)]
        no_bonds: bool,
        /// Write OUT/checkpoint.bin every N compressive steps (default: about every 2 minutes
        /// of wall time; 0: never); a run that completes removes it.
        #[arg(long)]
        checkpoint_every: Option<u64>,
        /// Continue the run in this output folder from its checkpoint.bin, with its scene, its
        /// length and its frames; the backend comes from the flags (an f64 checkpoint resumes on
        /// the CPU in f64, an f32 one on the CPU in f32 or the GPU).
        #[arg(long, value_name = "OUT_DIR", conflicts_with_all = ["scene", "out", "steps", "force", "frames_every", "allow_unstable"])]
        resume: Option<PathBuf>,
    },
    /// The band tip of a finished run: which bonds trigger, how close the runner-up is,
    /// which ends shrink, the settled force and the avalanche sizes.
    Tip {
        /// A run's output folder.
        dir: PathBuf,
    },
    /// Remake frames (and band.gif) from a finished run's snapshots.
    Render {
        /// The run's output folder.
        dir: PathBuf,
        /// Only the snapshot of this compressive step (no movie).
        #[arg(long)]
        step: Option<u64>,
        #[arg(long, value_enum, default_value = "state")]
        color_by: ColorBy,
        #[arg(long)]
        no_bonds: bool,
        /// Frame width in pixels (200 to 8192).
        #[arg(long, default_value_t = 1600, value_parser = clap::value_parser!(u32).range(200..=8192))]
        width: u32,
    },
    /// Validate a scene and print its derived parameters.
    Check { scene: PathBuf },
    /// Element-steps per second of the backends on the small and large lattices (and larger with --backend gpu).
    Bench {
        /// Compressive steps (of 50 time steps) to time per configuration.
        #[arg(long, default_value_t = 40)]
        steps: u64,
        #[arg(long, value_enum, default_value = "cpu")]
        backend: Backend,
        #[arg(long)]
        adapter: Option<String>,
    },
    /// List the GPU adapters with the limits that matter here.
    Info,
    /// Error against run time across dt, substeps, backends and precisions, against the finest CPU f64 run.
    Convergence {
        scene: PathBuf,
        /// Compressive steps of each run (default: the scene's).
        #[arg(long)]
        steps: Option<u64>,
        #[arg(long)]
        out: PathBuf,
        /// Leave the GPU runs out.
        #[arg(long)]
        no_gpu: bool,
        /// Only rebuild convergence.md and error_vs_time.png from DIR/convergence.csv.
        #[arg(long)]
        report_only: bool,
    },
    /// Rank combinations of readings by the observations of the paper they reproduce (docs/paper/readings.md).
    Readings {
        /// Sweep output folders holding `<combination>_k<k>[_r<seed>]` runs.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Markdown file to write (final frames go to a `readings/` folder beside it).
        #[arg(long)]
        doc: PathBuf,
        /// Wall time of the sweep to state in the report (s).
        #[arg(long)]
        sweep_seconds: Option<f64>,
    },
    /// Virtual lab tests on the scene's lattice: E, ν, tensile strength, UCS, yield stress.
    Lab {
        scene: PathBuf,
        /// Output folder (default: out/<scene name>_lab).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run many scenes (one per core on the CPU) and write report.md and contact_sheet.png.
    Sweep {
        /// Scene files and folders of scene files.
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        #[arg(long)]
        out: PathBuf,
        #[arg(long, value_enum, default_value = "cpu")]
        backend: Backend,
        #[arg(long, value_enum, default_value = "f64")]
        precision: Precision,
        /// Scenes at a time (0: one per core).
        #[arg(long, default_value_t = 0)]
        jobs: usize,
        /// Only rebuild report.md and contact_sheet.png from the folders of an earlier sweep.
        #[arg(long)]
        report_only: bool,
        /// Clear earlier outputs from the scenes' folders first (otherwise they are refused).
        #[arg(long)]
        force: bool,
        /// Run each scene this many times, each with its own tiny reproducible perturbation
        /// of the initial positions (folders `<name>_r1` …); 0: once, unperturbed.
        #[arg(long, default_value_t = 0)]
        replicas: u32,
    },
}

fn main() {
    // Die quietly on a closed pipe (`cbdem check … | head`) instead of panicking in println!.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    cbdem::interrupt::install();
    if let Err(e) = real_main() {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn real_main() -> Result<()> {
    match Cli::parse().command {
        Command::Run {
            scene,
            out,
            backend,
            adapter,
            gpu_path,
            precision,
            threads,
            steps,
            allow_unstable,
            quiet,
            force,
            frames_every,
            color_by,
            no_bonds,
            checkpoint_every,
            resume,
        } => {
            let (setup, checkpoint) = match &resume {
                Some(dir) => {
                    let (setup, c) = pipeline::open_resume(dir)
                        .with_context(|| format!("resuming the run in {}", dir.display()))?;
                    (setup, Some(c))
                }
                None => {
                    let scene = scene.expect("clap requires SCENE without --resume");
                    (Setup::new(Scene::load(&scene)?, allow_unstable)?, None)
                }
            };
            let total = match &checkpoint {
                Some(c) => c.mark.total,
                None => steps.unwrap_or(setup.scene.loading.compressive_steps),
            };
            if total == 0 {
                bail!("--steps 0: a run needs at least one compressive step");
            }
            if total > setup.scene.loading.compressive_steps {
                bail!(
                    "--steps {total} is longer than the scene ({} compressive steps in loading.compressive_steps); lengthen the scene instead",
                    setup.scene.loading.compressive_steps
                );
            }
            if matches!(backend, Backend::Gpu) && precision == Some(Precision::F64) {
                bail!("--precision f64 with --backend gpu: the GPU backend runs float32 only (f64 transcendentals are wrong on lavapipe and many GPUs lack f64); use --backend cpu for f64");
            }
            // A resumed run keeps its checkpoint's precision unless told otherwise.
            let precision =
                precision.unwrap_or(match checkpoint.as_ref().map(|c| c.state.precision()) {
                    Some("f32") => Precision::F32,
                    _ => Precision::F64,
                });
            // More threads than a few thousand elements' worth only wait at the barriers.
            let cap = (setup.lattice.len() / 256).max(1);
            let threads = if threads > cap {
                eprintln!("--threads {threads}: capped at {cap} for {} elements (at least 256 elements a thread)", setup.lattice.len());
                cap
            } else {
                threads
            };
            let out_dir = match &resume {
                Some(dir) => dir.clone(),
                None => out.unwrap_or_else(|| Path::new("out").join(&setup.scene.name)),
            };
            let path = gpu_path.map(Into::into);
            let backend = match backend {
                Backend::Cpu => pipeline::Backend::Cpu { precision, threads },
                Backend::Gpu => pipeline::Backend::Gpu { adapter, path },
                Backend::Auto => pipeline::Backend::Auto {
                    precision,
                    threads,
                    adapter,
                    path,
                },
            };
            if checkpoint.is_none() {
                pipeline::claim_folder(&out_dir, force)?;
            }
            let mut engine = pipeline::engine(&setup, &backend)?;
            let frames_every = match &checkpoint {
                Some(c) => c.mark.frames_every,
                None => frames_every.unwrap_or(setup.scene.output.frames_every),
            };
            let style = FrameStyle {
                color_by,
                bonds: !no_bonds,
                ..Default::default()
            };
            let first = checkpoint.as_ref().map_or(0, |c| c.mark.cs);
            let opts = pipeline::RunOptions {
                frames_every,
                style,
                checkpoint_every: match checkpoint_every {
                    None => cbdem::run::CheckpointEvery::Seconds(120.0),
                    Some(0) => cbdem::run::CheckpointEvery::Never,
                    Some(n) => cbdem::run::CheckpointEvery::Steps(n),
                },
                resume: checkpoint,
            };
            let bar = progress_bar(total, first, quiet, &setup);
            let (output, frames) = pipeline::run_to_folder_with(
                &setup,
                engine.as_mut(),
                total,
                &out_dir,
                opts,
                |cs| bar.tick(cs),
            )
            .with_context(|| format!("running {} into {}", setup.scene.name, out_dir.display()))?;
            bar.done();
            if !quiet {
                print_summary(&output, &out_dir);
                if frames.frames > 0 {
                    let s = &output.summary;
                    println!(
                        "  {} frames (every {frames_every} compressive steps) in {:.2} s = {:.1} % of the wall time; band.gif closed in {:.2} s",
                        frames.frames,
                        s.frame_time_s,
                        100.0 * s.frame_time_s / s.wall_time_s,
                        frames.gif_seconds
                    );
                }
            }
            if let Some(why) = output.stopped {
                bail!("{why} (outputs up to there are in {})", out_dir.display());
            }
            if output.summary.status == "interrupted" {
                bail!(
                    "interrupted after compressive step {}; every output up to there is in {} (status \"interrupted\")",
                    output.summary.compressive_steps,
                    out_dir.display()
                );
            }
            Ok(())
        }
        Command::Check { scene } => {
            let setup = Setup::new(Scene::load(&scene)?, false)?;
            let d = &setup.derived;
            println!(
                "scene {} is valid: {} elements, {} bonds",
                setup.scene.name, d.elements, d.bonds
            );
            println!(
                "  Kn = {:.4e} N/m   Ks = {:.4e} N/m   Kw = {:.4e} N/m",
                d.kn, d.ks, d.kw
            );
            println!(
                "  Fb = {:.4} N   Fs0 = {:.4} N   mu_p = {:.4}   Ff = {:.4} N   Xb = {:.4e} m",
                d.fb, d.fs0, d.mu_p, d.ff, d.xb
            );
            println!(
                "  m = {:.4e} kg   R0 = {:.4e} m   shrink per compaction = {:.4e} m",
                d.mass, d.radius, d.shrink
            );
            println!(
                "  dt = {:.3e} s = {:.3} of the critical step {:.3e} s",
                setup.scene.loading.dt, d.dt_fraction, d.dt_crit
            );
            let on: Vec<&str> = setup
                .switches
                .list()
                .iter()
                .filter(|s| s.1)
                .map(|s| s.0)
                .collect();
            println!("  kernel features on: {}", on.join(", "));
            Ok(())
        }
        Command::Tip { dir } => {
            let setup = cbdem::analysis::sweep_report::setup_of(&dir)?;
            let events = cbdem::analysis::sweep_report::read_events(&dir)?;
            let records = cbdem::analysis::tip::records(&setup, &events);
            let summary = cbdem::analysis::tip::summarize(&setup, &records);
            println!("{} (k = {})", setup.scene.name, setup.scene.cap.k);
            print!("{}", cbdem::analysis::tip::describe(&summary, &records));
            Ok(())
        }
        Command::Render {
            dir,
            step,
            color_by,
            no_bonds,
            width,
        } => {
            let snap_dir = dir.join("snapshots");
            let mut paths: Vec<PathBuf> = std::fs::read_dir(&snap_dir)
                .with_context(|| {
                    format!(
                        "{} has no snapshots (run with --frames-every N)",
                        dir.display()
                    )
                })?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "json"))
                .collect();
            paths.sort();
            if let Some(s) = step {
                let want = snap_dir.join(format!("{s:06}.json"));
                if !paths.contains(&want) {
                    let have: Vec<String> = paths
                        .iter()
                        .filter_map(|p| {
                            p.file_stem()
                                .map(|s| s.to_string_lossy().trim_start_matches('0').to_string())
                        })
                        .collect();
                    bail!(
                        "no snapshot of compressive step {s}; there are: {}",
                        have.join(", ")
                    );
                }
                paths = vec![want];
            }
            if paths.is_empty() {
                bail!("{} holds no snapshots", snap_dir.display());
            }
            let first = Snapshot::load(&paths[0])?;
            let style = FrameStyle {
                width,
                color_by,
                bonds: !no_bonds,
            };
            let mut frames = Frames::new(&dir, first.extent_mm, style, step.is_none())?;
            for p in &paths {
                let out = frames.frame(&Snapshot::load(p)?)?;
                if step.is_some() {
                    println!("{}", out.display());
                }
            }
            let n = frames.count;
            let seconds = frames.finish()?;
            println!(
                "{n} frame(s) in {seconds:.2} s into {}",
                dir.join(Frames::names(color_by).0).display()
            );
            Ok(())
        }
        Command::Sweep {
            scenes,
            out,
            backend,
            precision,
            jobs,
            report_only,
            replicas,
            force,
        } => {
            let files = sweep::scene_files(&scenes)?;
            if files.is_empty() {
                bail!("no scene files in {scenes:?}");
            }
            let jobs = if jobs == 0 {
                std::thread::available_parallelism().map_or(1, |n| n.get())
            } else {
                jobs
            };
            let start = std::time::Instant::now();
            if !report_only {
                let backend = match backend {
                    Backend::Cpu => pipeline::Backend::Cpu {
                        precision,
                        threads: 1,
                    },
                    Backend::Gpu => pipeline::Backend::Gpu {
                        adapter: None,
                        path: None,
                    },
                    Backend::Auto => pipeline::Backend::Auto {
                        precision,
                        threads: 1,
                        adapter: None,
                        path: None,
                    },
                };
                let bar = if std::io::stderr().is_terminal() {
                    indicatif::ProgressBar::new(files.len() as u64)
                } else {
                    indicatif::ProgressBar::hidden()
                };
                bar.set_style(
                    indicatif::ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} scenes, ETA {eta} {msg}")
                        .expect("valid template"),
                );
                let outcomes = sweep::run_all(
                    &files,
                    &out,
                    &backend,
                    jobs,
                    replicas,
                    force,
                    &|name, k, n| {
                        bar.set_position(k as u64);
                        bar.set_message(name.to_string());
                        if bar.is_hidden() {
                            eprintln!("[{k}/{n}] {name} done");
                        }
                    },
                )?;
                bar.finish_and_clear();
                for o in &outcomes {
                    if let Err(e) = &o.result {
                        eprintln!("{}: {e}", o.name);
                    }
                }
            }
            // The sweep's own wall time, kept beside its folders for a later --report-only.
            let time_file = out.join("sweep_seconds.txt");
            let seconds = if report_only {
                std::fs::read_to_string(&time_file)
                    .ok()
                    .and_then(|t| t.trim().parse::<f64>().ok())
            } else {
                let s = start.elapsed().as_secs_f64();
                std::fs::write(&time_file, format!("{s:.1}\n"))?;
                Some(s)
            };
            let mut names: Vec<String> = Vec::new();
            for f in &files {
                names.extend(
                    sweep::replicate(Scene::load(f)?, replicas)
                        .into_iter()
                        .map(|s| s.name),
                );
            }
            let report = cbdem::analysis::sweep_report::write(&out, &names, seconds)?;
            println!("{}", report.display());
            Ok(())
        }
        Command::Lab { scene, out } => {
            let scene = Scene::load(&scene)?;
            let dir = out.unwrap_or_else(|| Path::new("out").join(format!("{}_lab", scene.name)));
            std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
            let t = std::time::Instant::now();
            let r = cbdem::analysis::lab::run(&scene)?;
            std::fs::write(dir.join("lab.json"), serde_json::to_string_pretty(&r)?)?;
            let pct = |c: &cbdem::analysis::lab::Curve| -> Vec<(f64, f64)> {
                c.eps_yy
                    .iter()
                    .zip(&c.sigma_yy)
                    .map(|(e, s)| (e * 100.0, s * 1e-6))
                    .collect()
            };
            let curves = [
                (
                    "lab_ucs.png",
                    "uniaxial compression, cap off, sides free",
                    &r.ucs_curve,
                ),
                (
                    "lab_tension.png",
                    "uniaxial tension, walls gripping the outer rows",
                    &r.tension_curve,
                ),
                (
                    "lab_yield.png",
                    "compression, cap on, side walls fixed",
                    &r.yield_curve,
                ),
            ];
            for (file, title, c) in curves {
                plot::curves_png(
                    &dir.join(file),
                    &format!("{} — {title}", scene.name),
                    "|εyy| (%)",
                    "|σyy| (MPa)",
                    &[("σyy", pct(c))],
                )?;
            }
            println!(
                "virtual lab tests of {} ({:.1} s); results in {}",
                scene.name,
                t.elapsed().as_secs_f64(),
                dir.display()
            );
            let table = cbdem::analysis::lab::table(&r);
            std::fs::write(dir.join("lab.md"), &table)?;
            print!("{table}");
            Ok(())
        }
        Command::Readings {
            dirs,
            doc,
            sweep_seconds,
        } => {
            let path = cbdem::analysis::readings_report::write(&dirs, &doc, sweep_seconds)?;
            println!("{}", path.display());
            Ok(())
        }
        Command::Convergence {
            scene,
            steps,
            out,
            no_gpu,
            report_only,
        } => {
            use cbdem::analysis::convergence as conv;
            let scene = Scene::load(&scene)?;
            let steps = steps.unwrap_or(scene.loading.compressive_steps);
            std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
            let runs = if report_only {
                conv::read_csv(&out.join("convergence.csv"))?
            } else {
                conv::study(&scene, steps, !no_gpu, &mut |r| {
                    println!("{}", conv::line(r))
                })?
            };
            // --report-only reads the user's table; it never writes it.
            if !report_only {
                std::fs::write(out.join("convergence.csv"), conv::csv(&runs))?;
            }
            let mut md = format!(
                "# Error against run time: {} ({} compressive steps)

Reference: CPU f64 with dt/4 and 4× the substeps (the same time per compressive step).

",
                scene.name, steps
            );
            md += &conv::table(&runs);
            for s in ["CPU f64 dt series", "CPU f32 dt series"] {
                if let Some(p) = conv::order(&runs, s) {
                    md += &format!(
                        "
Observed order in dt ({s}, elastic σyy error against the reference): {p:.2}
"
                    );
                    println!("observed order in dt ({s}): {p:.2}");
                }
            }
            std::fs::write(out.join("convergence.md"), &md)?;
            conv::plot(
                &out.join("error_vs_time.png"),
                &format!("{}: error against run time", scene.name),
                &runs,
            )?;
            println!("{}", out.join("convergence.md").display());
            Ok(())
        }
        Command::Info => {
            let all = cbdem::gpu::context::adapters();
            if all.is_empty() {
                println!("no GPU adapters (install a Vulkan driver, e.g. mesa-vulkan-drivers)");
            }
            for (info, limits, features) in all {
                println!(
                    "{} ({:?}, {:?}, driver {})",
                    info.name, info.backend, info.device_type, info.driver_info
                );
                println!(
                    "  max storage buffer binding {} B, max buffer {} B, {} storage buffers per stage, {} workgroups per dimension, {} invocations per workgroup",
                    limits.max_storage_buffer_binding_size,
                    limits.max_buffer_size,
                    limits.max_storage_buffers_per_shader_stage,
                    limits.max_compute_workgroups_per_dimension,
                    limits.max_compute_invocations_per_workgroup
                );
                println!(
                    "  f64 in shaders: {}",
                    features.contains(wgpu::Features::SHADER_F64)
                );
            }
            Ok(())
        }
        Command::Bench {
            steps,
            backend,
            adapter,
        } => {
            let mut rows = Vec::new();
            if backend != Backend::Cpu {
                for (r, c) in [(13, 48), (27, 96), (224, 448), (708, 1414)] {
                    let cs = if r * c > 100_000 { 2 } else { steps };
                    let setup = Setup::new(bench::reference_scene(r, c, cs + 2), false)?;
                    let before = rows.len();
                    let paths: &[GpuPath] = if r * c <= 8192 {
                        &[GpuPath::Dispatches, GpuPath::Fused]
                    } else {
                        &[GpuPath::Dispatches]
                    };
                    for &path in paths {
                        let mut gpu = GpuEngine::with_path(&setup, adapter.as_deref(), Some(path))?;
                        rows.push(bench::time_engine(&setup, &mut gpu, cs));
                    }
                    rows.push(bench::bench_cpu::<f32>(r, c, 2, cs));
                    for row in &rows[before..] {
                        eprintln!(
                            "{} {}: {:.3e} element-steps/s",
                            row.lattice, row.backend, row.element_steps_per_s
                        );
                    }
                }
                print!("{}", bench::table(&rows));
                return Ok(());
            }
            for (r, c) in [(13, 48), (27, 96)] {
                for threads in [1, 2] {
                    rows.push(bench::bench_cpu::<f64>(r, c, threads, steps));
                    rows.push(bench::bench_cpu::<f32>(r, c, threads, steps));
                    eprintln!(
                        "{}",
                        rows.last()
                            .map(|r| format!(
                                "{} {}: {:.3e} element-steps/s",
                                r.lattice, r.backend, r.element_steps_per_s
                            ))
                            .unwrap_or_default()
                    );
                }
            }
            print!("{}", bench::table(&rows));
            Ok(())
        }
    }
}

/// A progress bar with ETA and element-steps/s; hidden when stderr is not a terminal or with --quiet.
struct Progress {
    bar: indicatif::ProgressBar,
    start: std::time::Instant,
    /// The compressive step the run starts after (a resumed run's checkpoint).
    first: u64,
    element_steps_per_cs: f64,
}

fn progress_bar(total: u64, first: u64, quiet: bool, setup: &Setup) -> Progress {
    let bar = if quiet || !std::io::stderr().is_terminal() {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(total)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} compressive steps, ETA {eta} {msg}",
        )
        .expect("valid template"),
    );
    Progress {
        bar,
        start: std::time::Instant::now(),
        first,
        element_steps_per_cs: setup.lattice.len() as f64 * setup.scene.loading.substeps as f64,
    }
}

impl Progress {
    fn tick(&self, cs: u64) {
        if cs.is_multiple_of(20) {
            self.bar.set_position(cs);
            let rate = self.element_steps_per_cs * (cs - self.first.min(cs)) as f64
                / self.start.elapsed().as_secs_f64().max(1e-9);
            self.bar.set_message(format!("{rate:.2e} element-steps/s"));
        }
    }

    fn done(&self) {
        self.bar.finish_and_clear();
    }
}

fn print_summary(out: &RunOutput, dir: &Path) {
    let s = &out.summary;
    println!(
        "{} on {}: {} compressive steps, {} time steps",
        s.scene, s.backend, s.compressive_steps, s.time_steps
    );
    println!(
        "  compactions {} ({} elements), bond breaks {} tension + {} shear",
        s.compactions, s.compacted_elements, s.breaks_tension, s.breaks_shear
    );
    println!(
        "  peak σyy {:.2} MPa at εyy {:.4} %",
        s.peak_sigma_yy / 1e6,
        s.peak_eps_yy * 100.0
    );
    match (s.onset_sigma_yy, s.onset_time_step) {
        (Some(sig), Some(step)) => println!(
            "  first non-seed compaction (boundary elements included) σyy {:.2} MPa at time step {step}",
            sig / 1e6
        ),
        _ => println!("  no non-seed element compacted"),
    }
    if let Some(b) = &s.band {
        if b.band.segments.is_empty() {
            println!("  no band segment of 5 or more elements");
        } else {
            let segs: Vec<String> = b
                .band
                .segments
                .iter()
                .map(|g| format!("γ {:.0}° over {:.1} mm", g.gamma_deg, g.length_mm))
                .collect();
            println!(
                "  band: {} elements, {} (mean thickness {:.1} elements), {} turn(s)",
                b.band_elements,
                segs.join("; "),
                b.band.mean_thickness,
                b.band.turns.len()
            );
        }
        let deg = |g: Option<f64>| g.map_or("—".to_string(), |g| format!("{g:.0}°"));
        let l = &b.limbs;
        println!(
            "  band angle γ (90° = perpendicular to σ1): arms of the first 48 compactions {}, limbs {} ({} limbs, {} turns, {} at a wall)",
            deg(b.arms.first_48.arm_gamma_deg),
            deg(l.mean_gamma_deg),
            l.limbs.len(),
            l.turns.len(),
            l.turns.iter().filter(|t| t.at_wall).count()
        );
        let c = &b.central_onset;
        if let Some(sig) = c.sigma_yy {
            println!(
                "  central onset (band leaves the seeds) σyy {:.2} MPa at εyy {:.4} %; {} boundary compactions before it{}",
                sig * 1e-6,
                c.eps_yy.unwrap_or(f64::NAN) * 100.0,
                c.boundary_compactions,
                if c.boundary_first { " (boundary first)" } else { "" }
            );
        }
    }
    if let Some(c) = &s.error_check {
        println!(
            "  error check, first {} compressive steps (start-up, where dt matters most): σyy {:.1e} from CPU f64 at this dt, {:.1e} at dt/2 ({:.2} s)",
            c.compressive_steps, c.precision_rel_l2, c.sigma_yy_rel_l2, c.seconds
        );
    }
    println!(
        "  wall time {:.2} s, {:.3e} element-steps/s (simulation alone)",
        s.wall_time_s, s.element_steps_per_s
    );
    println!("  outputs in {}", dir.display());
}
