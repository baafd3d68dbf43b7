//! Many scenes at once: one per core on the CPU (or several on one GPU), each into its own folder.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::backend::Backend;
use crate::base::error::{Error, Result};
use crate::base::observe::{Observer, Silent, Task};
use crate::engine::Engine;
use crate::model::setup::Setup;
use crate::output::lock::FolderLock;
use crate::output::summary::Summary;
use crate::run::folder::{run_to_folder, RunOptions};
use crate::scene::Scene;

/// Scene files named directly or found (non-recursively, sorted) in named folders.
pub fn scene_files(args: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for a in args {
        if a.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(a)
                .map_err(|source| Error::Read {
                    what: "scene folder",
                    path: a.clone(),
                    source,
                })?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .collect();
            found.sort();
            files.extend(found);
        } else {
            files.push(a.clone());
        }
    }
    Ok(files)
}

/// One scene's result in a sweep.
pub struct Outcome {
    pub name: String,
    pub result: std::result::Result<Summary, String>,
}

/// Amplitude of a replica's perturbation (fraction of d): the largest the scene format allows,
/// still a thousandth of a wall step's effect on a bond.
pub const REPLICA_AMPLITUDE: f64 = 1e-6;

/// Most replicas of one scene: far past any ensemble statistic the paper's runs need, and a
/// sweep of them still fits in memory before its first step.
pub const MAX_REPLICAS: u32 = 1000;
/// Most scenes in one sweep, replicas included (kept with the sweep files, which expand to
/// scenes before the sweep sees them).
pub use crate::run::sweep_file::MAX_SCENES;
/// Most scenes run at once on the CPU.
pub const MAX_JOBS: usize = 1024;

/// The scene itself, or with `replicas` > 0 that many copies named `<name>_r<seed>`, each with
/// its own reproducible perturbation (seeds 1..=replicas). Refused beyond [`MAX_REPLICAS`], and
/// for a scene with a `[perturbation]` of its own, which the replicas' would replace.
pub fn replicate(scene: Scene, replicas: u32) -> Result<Vec<Scene>> {
    if replicas == 0 {
        return Ok(vec![scene]);
    }
    if replicas > MAX_REPLICAS {
        return Err(Error::TooLarge {
            what: "--replicas".into(),
            value: replicas.to_string(),
            allowed: format!("at most {MAX_REPLICAS} replicas of a scene"),
        });
    }
    if let Some(p) = scene.perturbation {
        return Err(Error::Invalid {
            field: "perturbation.seed".into(),
            value: p.seed.to_string(),
            allowed: format!(
                "scene {} has a perturbation of its own, which --replicas would replace with seeds 1 to {replicas}: remove one or the other",
                scene.name
            ),
        });
    }
    Ok((1..=replicas as u64)
        .map(|seed| {
            let mut s = scene.clone();
            s.name = crate::output::folder::replica_name(&scene.name, seed);
            s.perturbation = Some(crate::scene::Perturbation {
                seed,
                amplitude: REPLICA_AMPLITUDE,
            });
            s
        })
        .collect())
}

/// Runs every scene of `opts` (each as `replicas` perturbed copies when > 0) into
/// `out/<name>/`; `observer` is told each scene as it finishes (its progress: scenes done,
/// labelled with the scene's name and status), and each failure.
///
/// Every scene folder is locked and claimed up front (refused while another process holds
/// one, or while one holds outputs, unless `force`), then locked again while its scene runs;
/// a scene not reached before an interrupt is reported `not run`.
///
/// On the CPU, `jobs` scenes at a time (the longest first), each on one thread. On a GPU every
/// scene submits to one shared device: with `ensemble`, the scenes that suit an ensemble on
/// this adapter ([`crate::gpu::ensemble::suits`]) run as GPU ensembles (each batch of all of
/// them one submission, up to [`ENSEMBLE_SCENES`] at a time, each scene on a thread of its own
/// whatever `jobs` says), the others `jobs` at a time, each its own engine and buffers.
pub fn run_all(
    files: &[PathBuf],
    opts: &SweepOptions,
    observer: &dyn Observer,
) -> Result<Vec<Outcome>> {
    let scenes = task_scenes(files, opts.replicas)?;
    let mut setups = Vec::new();
    for scene in scenes {
        setups.push(Setup::new(scene, false)?);
    }
    let jobs = resolve_jobs(opts.jobs)?;
    // Each scene was checked alone; `jobs` of them run at once, so the largest `jobs` must
    // fit together (four replicas of a 78 MB scene at --jobs 2 under a 100 MB limit were
    // accepted and peaked at 242 MB). A GPU ensemble holds its states on the device and its
    // host copies are counted the same way: an overestimate there, never an under-count.
    let mut sizes: Vec<u64> = setups
        .iter()
        .map(|s| crate::model::memory::MemoryEstimate::of(&s.scene).total())
        .collect();
    sizes.sort_unstable_by(|a, b| b.cmp(a));
    let together: u64 = sizes.iter().take(jobs).sum();
    if let Some(a) = crate::model::memory::memory_available() {
        if together > a.bytes {
            return Err(Error::Flag {
                flag: "--jobs".into(),
                value: jobs.to_string(),
                allowed: format!(
                    "scenes that fit in memory together: the {} largest of this sweep take {} at once, and {} is {} (each scene alone fits); lower --jobs, or split the sweep",
                    jobs.min(sizes.len()),
                    crate::base::error::Bytes(together),
                    a.from,
                    crate::base::error::Bytes(a.bytes),
                ),
            });
        }
    }
    for s in &setups {
        // Released at once: held for the whole sweep, thousands of scenes would be thousands
        // of open files. Each is taken again before its scene runs.
        let lock = FolderLock::take(&opts.out.join(&s.scene.name))?;
        crate::output::folder::claim(&lock, opts.force)?;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| Error::Threads(format!("cannot start {jobs} sweep threads: {e}")))?;
    let finished = AtomicUsize::new(0);
    // On a GPU every scene's engine submits to one device and queue, opened once.
    let device = crate::backend::shared_device(&opts.backend)?;
    observer.begin(Task {
        what: "scenes",
        total: setups.len() as u64,
        first: 0,
        work_per_unit: 0.0,
        work: "",
    });
    let run_one = |i: usize, engine: Result<Box<dyn Engine + '_>>| -> Outcome {
        let setup = &setups[i];
        let result = if crate::base::interrupt::requested() {
            Err(NOT_RUN.to_string())
        } else {
            run_scene_folder(setup, engine, &opts.out.join(&setup.scene.name))
        };
        let label = match &result {
            Ok(s) => format!("{} {}", setup.scene.name, s.status),
            Err(e) if e == NOT_RUN => format!("{} not run", setup.scene.name),
            Err(e) => {
                observer.note(&format!("{}: {e}", setup.scene.name));
                format!("{} failed", setup.scene.name)
            }
        };
        let k = finished.fetch_add(1, Ordering::Relaxed) + 1;
        observer.progress(k as u64, &label);
        Outcome {
            name: setup.scene.name.clone(),
            result,
        }
    };
    let mut outcomes: Vec<(usize, Outcome)> = Vec::new();
    let mut alone: Vec<usize> = (0..setups.len()).collect();
    if let (Some(gpu), true) = (&device, opts.ensemble) {
        let (packed, rest): (Vec<usize>, Vec<usize>) = alone
            .iter()
            .partition(|&&i| crate::gpu::ensemble::suits(&setups[i], &gpu.info));
        alone = rest;
        for chunk in packed.chunks(ENSEMBLE_SCENES) {
            if crate::base::interrupt::requested() {
                // Each scene is reported "not run" below without packing anything.
                alone.extend_from_slice(chunk);
                continue;
            }
            let members: Vec<&Setup> = chunk.iter().map(|&i| &setups[i]).collect();
            match crate::gpu::ensemble::ensemble(gpu.clone(), &members) {
                Ok(engines) => std::thread::scope(|t| {
                    let runs: Vec<_> = chunk
                        .iter()
                        .zip(engines)
                        .map(|(&i, m)| {
                            let run_one = &run_one;
                            t.spawn(move || (i, run_one(i, Ok(Box::new(m)))))
                        })
                        .collect();
                    for r in runs {
                        outcomes.push(r.join().expect("a sweep thread panicked"));
                    }
                }),
                Err(e) => {
                    // Too many for one pack on this adapter, say: these scenes run alone.
                    observer.note(&format!(
                        "GPU ensemble of {} scenes: {e}; running them one by one",
                        chunk.len()
                    ));
                    alone.extend_from_slice(chunk);
                }
            }
        }
    }
    let cost = |s: &Setup| s.lattice.len() as u64 * s.time_steps(s.scene.loading.compressive_steps);
    alone.sort_by_key(|&i| std::cmp::Reverse(cost(&setups[i])));
    outcomes.extend(pool.install(|| {
        alone
            .par_iter()
            .with_max_len(1)
            .map(|&i| {
                let engine =
                    crate::backend::engine_on(&setups[i], &opts.backend, device.as_ref(), observer);
                (i, run_one(i, engine))
            })
            .collect::<Vec<_>>()
    }));
    observer.end();
    outcomes.sort_by_key(|(i, _)| *i);
    Ok(outcomes.into_iter().map(|(_, o)| o).collect())
}

/// What a scene the sweep did not reach says.
pub const NOT_RUN: &str = "not run: the sweep was interrupted";

/// A sweep's scene whose run its checks refused (too little disk) is `failed` in its folder
/// with the reason, so that the sweep's report says why instead of `not run`. (A lone `cbdem
/// run` leaves its folder untouched instead, so that the corrected command needs no --force.)
fn failed_in_sweep(dir: &std::path::Path, setup: &Setup, backend: String, e: &Error) {
    let _ = crate::output::summary::write_failed(dir, &setup.scene.name, &backend, &e.to_string());
}

/// One scene of a sweep into its folder, locked again for the run; with checkpoints, so an
/// interrupted scene resumes (`cbdem run --resume DIR`).
fn run_scene_folder(
    setup: &Setup,
    engine: Result<Box<dyn Engine + '_>>,
    dir: &std::path::Path,
) -> std::result::Result<Summary, String> {
    let go = || -> Result<Summary> {
        let lock = FolderLock::take(dir)?;
        let mut engine = engine?;
        // Cleared up front: outputs now are another process's, written since. From here every
        // way out leaves a status (run_to_folder, or `failed` where its checks refuse).
        crate::output::folder::claim(&lock, false)?;
        let opts = RunOptions {
            checkpoint_every: crate::engine::drive::CheckpointEvery::Seconds(120.0),
            ..RunOptions::of_scene(&setup.scene)
        };
        let (out, _) = run_to_folder(
            setup,
            engine.as_mut(),
            setup.scene.loading.compressive_steps,
            &lock,
            opts,
            &Silent,
        )
        .inspect_err(|e| failed_in_sweep(dir, setup, engine.describe(), e))?;
        Ok(out.summary)
    };
    go().map_err(|e| e.to_string())
}

/// Scenes in one GPU ensemble at most (the sweep runs more as several ensembles in turn).
pub const ENSEMBLE_SCENES: usize = 256;

/// `jobs`, or one per core for 0; refused beyond [`MAX_JOBS`].
fn resolve_jobs(jobs: usize) -> Result<usize> {
    if jobs > MAX_JOBS {
        return Err(Error::TooLarge {
            what: "--jobs".into(),
            value: jobs.to_string(),
            allowed: format!(
                "at most {MAX_JOBS} scenes at once (0: one per core, {})",
                std::thread::available_parallelism().map_or(1, |n| n.get())
            ),
        });
    }
    Ok(if jobs == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        jobs
    })
}

/// How [`sweep`] runs.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// The folder of the run folders and the report.
    pub out: PathBuf,
    pub backend: Backend,
    /// Scenes at a time (0: one per core).
    pub jobs: usize,
    pub replicas: u32,
    pub force: bool,
    /// Rebuild the report from the folders without running anything.
    pub report_only: bool,
    /// On a GPU, pack the scenes into ensembles (false: each scene its own engine).
    pub ensemble: bool,
    /// A task resumes a checkpoint of another build of cbdem.
    pub resume_any_version: bool,
}

impl SweepOptions {
    /// A sweep into `out` on `backend`, one scene per core (or GPU ensembles), no replicas.
    pub fn new(out: impl Into<PathBuf>, backend: Backend) -> SweepOptions {
        SweepOptions {
            out: out.into(),
            backend,
            jobs: 0,
            replicas: 0,
            force: false,
            report_only: false,
            ensemble: true,
            resume_any_version: false,
        }
    }
}

/// What the sweep's own wall time is kept in, beside its folders, for a later `--report-only`.
pub const SECONDS_FILE: &str = "sweep_seconds.txt";

/// What a sweep did: its report, and each scene that is not `complete` with its status.
#[derive(Debug, Clone)]
pub struct SweepDone {
    pub report: PathBuf,
    /// (scene, status or why it did not run), in task order.
    pub incomplete: Vec<(String, String)>,
}

/// Runs the scenes of `files` (unless `report_only`) and writes the sweep's report. The sweep
/// holds its own folder's lock while it runs, so a second sweep into it is refused at once.
pub fn sweep(files: &[PathBuf], opts: &SweepOptions, observer: &dyn Observer) -> Result<SweepDone> {
    if files.is_empty() {
        return Err(Error::Flag {
            flag: "SCENES".into(),
            value: String::new(),
            allowed: "scene files, or folders holding *.toml scenes".into(),
        });
    }
    let scenes = task_scenes(files, opts.replicas)?;
    let start = std::time::Instant::now();
    let time_file = opts.out.join(SECONDS_FILE);
    let seconds = if opts.report_only {
        std::fs::read_to_string(&time_file)
            .ok()
            .and_then(|t| t.trim().parse::<f64>().ok())
    } else {
        let _held = FolderLock::take(&opts.out)?;
        run_all(files, opts, observer)?;
        let s = start.elapsed().as_secs_f64();
        crate::output::write(&time_file, &format!("{s:.1}\n"))?;
        Some(s)
    };
    let report = crate::reports::sweep_report::write(&opts.out, &scenes, seconds)?;
    let incomplete = scenes
        .iter()
        .filter_map(|scene| {
            let n = &scene.name;
            let dir = opts.out.join(n);
            // A folder's summary is trusted only for the scene the sweep asked for.
            match crate::reports::sweep_report::folder_status(&dir, scene) {
                Some(st) if st == crate::reports::sweep_report::FOREIGN => Some((
                    n.clone(),
                    format!(
                        "{st}: its resolved.toml differs from the sweep's scene (a run from outside the sweep, or an edited scene file)"
                    ),
                )),
                Some(st) if st == "complete" => None,
                Some(st) => Some((n.clone(), st)),
                None => Some((n.clone(), "not run".to_string())),
            }
        })
        .collect();
    Ok(SweepDone { report, incomplete })
}

/// The sweep's scenes in task order: the scene files in order, each file's replicas after it;
/// refused where two of them (replicas included) would share a folder.
pub fn task_scenes(files: &[PathBuf], replicas: u32) -> Result<Vec<Scene>> {
    let mut out = Vec::new();
    let mut names = std::collections::HashMap::<String, PathBuf>::new();
    let scenes = files.len().saturating_mul((replicas as usize).max(1));
    if replicas <= MAX_REPLICAS && scenes > MAX_SCENES {
        return Err(Error::TooLarge {
            what: "the sweep's scenes".into(),
            value: format!(
                "{} files × {} replicas = {scenes}",
                files.len(),
                replicas.max(1)
            ),
            allowed: format!("at most {MAX_SCENES} scenes in one sweep: split it into several"),
        });
    }
    // The sweep writes these beside its scene folders: a scene of the same name would run,
    // then the report would fail to write over its folder.
    const SWEEP_FILES: [&str; 6] = [
        "report.md",
        "report.html",
        "summary.csv",
        "contact_sheet.png",
        "contact_sheet_order",
        SECONDS_FILE,
    ];
    for f in files {
        for scene in file_scenes(f, replicas)? {
            if SWEEP_FILES.contains(&scene.name.as_str()) {
                return Err(Error::SweepScene {
                    file: f.clone(),
                    scene: scene.name.clone(),
                    message: format!(
                        "the name is one of the sweep's own files ({}): give the scene another `name`",
                        SWEEP_FILES.join(", ")
                    ),
                });
            }
            if let Some(other) = names.insert(scene.name.clone(), f.clone()) {
                return Err(Error::DuplicateName {
                    name: scene.name,
                    first: other,
                    second: f.clone(),
                });
            }
            out.push(scene);
        }
    }
    if out.len() > MAX_SCENES {
        return Err(Error::TooLarge {
            what: "the sweep's scenes".into(),
            value: out.len().to_string(),
            allowed: format!("at most {MAX_SCENES} scenes in one sweep: split it into several"),
        });
    }
    Ok(out)
}

/// The scenes of one file of a sweep: a scene file's scene, or a sweep file's
/// ([`crate::run::sweep_file`]), each as `replicas` perturbed copies when > 0 (a sweep file's own
/// `replicas` where `replicas` is 0). An error names the file.
fn file_scenes(f: &std::path::Path, replicas: u32) -> Result<Vec<Scene>> {
    let in_file = |e: Error| match e {
        e @ (Error::SweepScene { .. }
        | Error::Toml { .. }
        | Error::Io { .. }
        | Error::Read { .. }) => e,
        e => Error::SweepScene {
            file: f.to_path_buf(),
            scene: f
                .file_stem()
                .map_or_else(String::new, |s| s.to_string_lossy().into_owned()),
            message: e.to_string(),
        },
    };
    let text = Scene::read_text(f).map_err(in_file)?;
    if !crate::run::sweep_file::is_sweep(&text) {
        return replicate(Scene::from_file_text(f, &text).map_err(in_file)?, replicas);
    }
    let expanded = crate::run::sweep_file::expand(f, &text)?;
    let replicas = if replicas > 0 {
        replicas
    } else {
        expanded.replicas
    };
    // Refused before the copies are made: a large grid of many replicas would fill memory.
    let total = expanded
        .scenes
        .len()
        .saturating_mul((replicas as usize).max(1));
    if replicas <= MAX_REPLICAS && total > MAX_SCENES {
        return Err(Error::TooLarge {
            what: format!("sweep file {}", f.display()),
            value: format!(
                "{} scenes × {} replicas = {total} scenes",
                expanded.scenes.len(),
                replicas.max(1)
            ),
            allowed: format!("at most {MAX_SCENES} scenes in one sweep: split it into several"),
        });
    }
    let mut out = Vec::new();
    for scene in expanded.scenes {
        out.extend(replicate(scene, replicas)?);
    }
    Ok(out)
}

/// The precision a backend resumes a checkpoint in (`None`: it picks one as it runs).
fn resumes_in(backend: &Backend) -> Option<&'static str> {
    use crate::backend::Precision;
    match backend {
        Backend::Cpu { precision, .. } | Backend::CpuReference { precision, .. } => {
            Some(match precision {
                Precision::F64 => "f64",
                Precision::F32 => "f32",
            })
        }
        Backend::Gpu { .. } => Some("f32"),
        Backend::Auto { .. } => None,
    }
}

/// What one task of a job array did.
#[derive(Debug, Clone)]
pub enum TaskOutcome {
    /// The scene ran (or resumed from its checkpoint and ran) to its end or its status.
    Ran {
        name: String,
        status: String,
        output: Box<crate::run::folder::RunOutput>,
        dir: PathBuf,
    },
    /// Its folder was already complete.
    Skipped { name: String },
}

/// Runs scene `task` of the sweep into its folder, unless that folder is already `complete`;
/// a folder an earlier task left interrupted (or failed) with a checkpoint resumes from it,
/// any other earlier attempt is cleared and run again. The folder's lock is taken first: a
/// task resubmitted while its first copy runs (a Slurm requeue) is refused at once, and the
/// live run is left alone.
pub fn run_task(
    files: &[PathBuf],
    opts: &SweepOptions,
    task: usize,
    task_map: Option<&std::path::Path>,
    observer: &dyn Observer,
) -> Result<TaskOutcome> {
    let scenes = task_scenes(files, opts.replicas)?;
    let n = scenes.len();
    let scene = match task_map {
        // The map's scene: indices stay put as scenes are added (crate::run::slurm).
        Some(map) => {
            let name = crate::run::slurm::task_scene(map, task)?;
            scenes.into_iter().find(|s| s.name == name).ok_or_else(|| Error::Flag {
                flag: "--task".into(),
                value: task.to_string(),
                allowed: format!(
                    "a task of a scene the sweep has: {} gives it scene {name}, which the sweep no longer has",
                    map.display()
                ),
            })?
        }
        None => scenes.into_iter().nth(task).ok_or_else(|| Error::Flag {
            flag: "--task".into(),
            value: task.to_string(),
            allowed: format!("a scene of the sweep: 0 to {}", n.saturating_sub(1)),
        })?,
    };
    let dir = opts.out.join(&scene.name);
    let lock = FolderLock::take(&dir)?;
    let name = scene.name.clone();
    // The folder's own scene: a complete run of an edited scene file is run again.
    let same_scene = crate::output::resolved::setup_of(&dir)
        .is_ok_and(|ran| crate::reports::sweep_report::same_scene(&ran.scene, &scene));
    if same_scene && crate::output::summary::status(&dir).as_deref() == Some("complete") {
        return Ok(TaskOutcome::Skipped { name });
    }
    let total = scene.loading.compressive_steps;
    let (setup, resume) = match crate::run::folder::open_resume(&lock, opts.resume_any_version) {
        // Only a checkpoint this backend can continue to this scene's end is resumed.
        Ok((setup, c))
            if same_scene
                && c.mark.total == total
                && resumes_in(&opts.backend).is_none_or(|p| p == c.state.precision()) =>
        {
            (setup, Some(c))
        }
        // Another build's checkpoint is not thrown away unasked: the task says so.
        Err(e @ Error::OtherBuild { .. }) if same_scene => return Err(e),
        _ => (Setup::new(scene, false)?, None),
    };
    let mut engine = crate::backend::engine(&setup, &opts.backend, observer)?;
    let opts = RunOptions {
        // Any earlier attempt is cleared only once every check has passed (run_to_folder):
        // from there every way out leaves a status.
        claim: resume.is_none().then_some(true),
        resume,
        checkpoint_every: crate::engine::drive::CheckpointEvery::Seconds(120.0),
        ..RunOptions::of_scene(&setup.scene)
    };
    let (out, _) = run_to_folder(&setup, engine.as_mut(), total, &lock, opts, observer)
        .inspect_err(|e| failed_in_sweep(lock.dir(), &setup, engine.describe(), e))?;
    Ok(TaskOutcome::Ran {
        name,
        status: out.summary.status.clone(),
        output: Box::new(out),
        dir: dir.clone(),
    })
}
