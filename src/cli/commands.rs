//! One function per command: each turns its arguments into one library call and prints what
//! came of it.

use std::path::Path;

use anyhow::{bail, Context, Result};

use super::args::{
    BenchArgs, ConvergenceArgs, LabArgs, ReadingsArgs, RenderArgs, RunArgs, SweepArgs, TipArgs,
};
use super::progress::Bar;
use cbdem::band::tip;
use cbdem::bench;
use cbdem::model::setup::Setup;
use cbdem::output;
use cbdem::render::FrameStyle;
use cbdem::reports::readings_report;
use cbdem::run::request::{self, BackendKind};
use cbdem::run::sweep;
use cbdem::scene::Scene;
use cbdem::studies::{convergence, lab};

/// `cbdem run`.
pub fn run(a: RunArgs) -> Result<()> {
    let RunArgs {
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
        renderer,
        order_range,
        checkpoint_every,
        vtk,
        resume,
        resume_any_version,
    } = a;
    let what = resume.clone().or(scene.clone()).unwrap_or_default();
    let req = request::Request {
        scene,
        resume,
        out,
        backend,
        precision,
        threads,
        adapter,
        gpu_path: gpu_path.map(Into::into),
        steps,
        allow_unstable,
        force,
        frames_every,
        color_by,
        no_bonds,
        renderer,
        order_range,
        checkpoint_every,
        vtk,
        resume_any_version,
    };
    let done = request::run(&req, &Bar::new(quiet))
        .with_context(|| format!("running {}", what.display()))?;
    let (s, dir) = (&done.output.summary, &done.dir);
    if !quiet {
        super::print::summary(&done.output, dir);
        if done.frames.frames > 0 {
            println!(
                "  {} (every {}) in {:.2} s = {:.1} % of the wall time; band.gif closed in {:.2} s",
                super::print::counted(done.frames.frames as u64, "frame"),
                super::print::counted(done.frames_every, "compressive step"),
                s.frame_time_s,
                100.0 * s.frame_time_s / s.wall_time_s,
                done.frames.gif_seconds
            );
        }
    }
    if let Some(why) = &done.output.stopped {
        bail!("{why} (outputs up to there are in {})", dir.display());
    }
    match s.status.as_str() {
        "complete" => Ok(()),
        "interrupted" => bail!(
            "interrupted after compressive step {}; every output up to there is in {} (status \"interrupted\"; continue with cbdem run --resume {})",
            s.compressive_steps,
            dir.display(),
            dir.display()
        ),
        "unstable" => bail!(
            "ran with dt above the stability limit (--allow-unstable, dt = {:.2} × dt_crit): status \"unstable\", its band not analysed as a result; outputs in {}",
            done.dt_fraction,
            dir.display()
        ),
        other => bail!("status \"{other}\"; outputs in {}", dir.display()),
    }
}

/// `cbdem check`.
pub fn check(scene: &Path) -> Result<()> {
    let text = Scene::read_text(scene)?;
    if cbdem::run::sweep_file::is_sweep(&text) {
        // A sweep file: each of its scenes checked, and named with the folder it runs into.
        let scenes = sweep::task_scenes(&[scene.to_path_buf()], 0)?;
        println!("{}: a sweep of {} scenes", scene.display(), scenes.len());
        for s in scenes {
            let name = s.name.clone();
            let setup = Setup::new(s, false)?;
            println!(
                "  {name}: {} elements, {} compressive steps, k = {}",
                setup.lattice.len(),
                setup.scene.loading.compressive_steps,
                setup.scene.cap.k_label()
            );
        }
        return Ok(());
    }
    super::print::check(&Setup::new(Scene::from_file_text(scene, &text)?, false)?);
    Ok(())
}

/// `cbdem tip`.
pub fn tip(a: TipArgs) -> Result<()> {
    let TipArgs {
        dir,
        plot,
        element,
        decisions,
    } = a;
    let setup = output::resolved::setup_of(&dir)?;
    match output::summary::status(&dir).as_deref() {
        Some("complete") => {}
        st => {
            eprintln!(
            "note: {} is not a complete run (status {}): the tip records cover the steps it ran",
            dir.display(),
            st.map_or("unknown: no summary.json".to_string(), |s| format!("\"{s}\""))
        )
        }
    }
    let events = output::events::read(&dir)?;
    let records = tip::records(&setup, &events);
    let summary = tip::summarize(&setup, &records);
    println!("{} (k = {})", setup.scene.name, setup.scene.cap.k_label());
    print!("{}", tip::describe(&summary, &records));
    let rows = if decisions || plot {
        output::stress_strain::read(&dir)?
    } else {
        Vec::new()
    };
    // The decisions also pick the plot's element where --element does not; where the
    // replay cannot read a scene's decisions, --plot alone falls back to the central onset.
    let study = if decisions || (plot && element.is_none()) {
        use cbdem::studies::decisions::{replay, report, study};
        let r = match replay::replay(&setup, &rows, &events) {
            Ok(r) => r,
            Err(e) if !decisions => {
                println!("no decisions for this scene ({e}): drawing the central onset");
                return tip_plot(&dir, &setup, &rows, &events, &records, element, None);
            }
            Err(e) => return Err(e.into()),
        };
        let s = study::study(&setup, &rows, &events, &r);
        // Written only where asked for: --plot alone uses them to pick its element.
        if decisions {
            print!("{}", report::describe(&s));
            output::write(&dir.join("decisions.csv"), &report::decisions_csv(&s))?;
            output::write(
                &dir.join("counterfactual_k.csv"),
                &report::counterfactual_csv(&s),
            )?;
            let json = serde_json::to_string_pretty(&s).expect("the decisions serialise");
            output::write(&dir.join("decisions.json"), &json)?;
            println!(
                "wrote decisions.csv, counterfactual_k.csv and decisions.json in {}",
                dir.display()
            );
        }
        Some(s)
    } else {
        None
    };
    if plot {
        tip_plot(
            &dir,
            &setup,
            &rows,
            &events,
            &records,
            element,
            study.as_ref(),
        )?;
    }
    Ok(())
}

/// `cbdem tip --plot`: the first decision point away from the walls (or `element`, or the
/// central onset where there is neither) drawn as tip_paths.png and .json.
fn tip_plot(
    dir: &Path,
    setup: &Setup,
    rows: &[cbdem::model::records::Row],
    events: &[cbdem::model::records::Event],
    records: &[tip::TipRecord],
    element: Option<usize>,
    study: Option<&cbdem::studies::decisions::study::Study>,
) -> Result<()> {
    use cbdem::studies::decisions::study::Region;
    // The first decision point away from the walls whose element has a tip record (a
    // first compaction of a regular element): the paper's Fig. 6 is such a choice.
    let first = study.and_then(|s| {
        s.decisions.iter().find(|d| {
            d.region != Region::Wall
                && d.number == 1
                && records.iter().any(|r| r.element == d.element)
        })
    });
    let element = match (element, first) {
        (Some(e), _) => Some(e),
        (None, Some(d)) => Some(d.element),
        (None, None) => {
            if study.is_some() {
                println!("no decision point away from the walls: drawing the central onset");
            }
            None
        }
    };
    let mut t = cbdem::studies::tip_paths::tip_paths(setup, rows, events, element)?;
    let mark = study.and_then(|s| {
        s.decisions
            .iter()
            .find(|d| d.element == t.element && d.number == 1)
    });
    t.decision = mark.and_then(|d| {
        Some(cbdem::studies::tip_paths::DecisionMark {
            winner_bond: cbdem::model::records::Event::bond_of(d.winner.code)?,
            loser_bond: cbdem::model::records::Event::bond_of(d.loser.code)?,
            k_star: d.k_star,
        })
    });
    print!("{}", t.describe());
    let png = dir.join("tip_paths.png");
    let what = if t.decision.is_some() {
        "a decision point"
    } else {
        "the band tip"
    };
    let title = format!(
        "{}: {what} (element {}), k = {}",
        setup.scene.name, t.element, t.k
    );
    cbdem::studies::tip_plot::tip_paths_png(&png, &title, &t)?;
    let json = dir.join("tip_paths.json");
    let text = serde_json::to_string(&t).expect("tip paths serialise");
    output::write(&json, &text)?;
    println!("wrote {} and {}", png.display(), json.display());
    Ok(())
}

/// `cbdem render`.
pub fn render(a: RenderArgs) -> Result<()> {
    let RenderArgs {
        dir,
        step,
        color_by,
        no_bonds,
        renderer,
        order_range,
        width,
        vtk,
        no_compress,
        finals,
    } = a;
    if vtk {
        let n = cbdem::output::vtk::render_folder(&dir, !no_compress)?;
        let pvd = dir.join(cbdem::output::vtk::PVD);
        println!(
            "{}; open with: paraview {}",
            super::print::counted(n as u64, "VTK frame"),
            pvd.display()
        );
        return Ok(());
    }
    let style = FrameStyle {
        width,
        color_by,
        bonds: !no_bonds,
        renderer,
        order_range,
    };
    if finals {
        cbdem::render::final_pictures::write_for_folder(&dir, style)?;
        println!("{}", dir.join("final_order.png").display());
        return Ok(());
    }
    let r = cbdem::render::replay::render_folder(&dir, step, style)?;
    if step.is_some() {
        r.frames.iter().for_each(|f| println!("{}", f.display()));
    }
    println!(
        "{} in {:.2} s into {}",
        super::print::counted(r.frames.len() as u64, "frame"),
        r.seconds,
        r.folder.display()
    );
    Ok(())
}

/// `cbdem sweep`.
pub fn sweep(a: SweepArgs) -> Result<()> {
    let SweepArgs {
        scenes,
        out,
        backend,
        precision,
        jobs,
        report_only,
        force,
        replicas,
        task,
        emit,
        max_running,
        max_array_size,
        resume_any_version,
        no_ensemble,
        sbatch_arg,
        task_map,
    } = a;
    let files = sweep::scene_files(&scenes)?;
    if let [kind, dir] = emit.as_slice() {
        let job = EmitJob {
            files: &files,
            replicas,
            max_running,
            max_array_size,
            out: &out,
            sbatch_args: sbatch_arg,
            gpu: matches!(backend, BackendKind::Gpu),
        };
        return emit_job(kind, Path::new(dir), job);
    }
    let opts = sweep::SweepOptions {
        out,
        // One thread a scene: the sweep runs one scene per core.
        backend: backend.backend(precision, 1, None, None),
        jobs,
        replicas,
        force,
        report_only,
        ensemble: !no_ensemble,
        resume_any_version,
    };
    if let Some(task) = task {
        // The task's log (Slurm's slurm-%A_%a.out): which scene, how it ended, its summary.
        let outcome = sweep::run_task(&files, &opts, task, task_map.as_deref(), &Bar::new(false))
            .with_context(|| format!("task {task}"))?;
        return match outcome {
            sweep::TaskOutcome::Ran {
                name,
                status,
                output,
                dir,
            } => {
                println!("task {task}: scene {name} into {}", dir.display());
                super::print::summary(&output, &dir);
                if status == "complete" {
                    println!("{name}: complete");
                    Ok(())
                } else {
                    // Slurm records the task as failed, and a resubmission resumes it.
                    bail!("{name}: status \"{status}\", not complete")
                }
            }
            sweep::TaskOutcome::Skipped { name } => {
                println!("{name}: already complete, skipped");
                Ok(())
            }
        };
    }
    let done = sweep::sweep(&files, &opts, &Bar::new(false))?;
    println!("{}", done.report.display());
    for (name, status) in &done.incomplete {
        eprintln!("{name}: {status}");
    }
    // Rebuilding the report is done whatever the runs' state; a sweep that ran is
    // complete only when each of its scenes is.
    if !done.incomplete.is_empty() && !report_only {
        bail!(
            "{} of the sweep's scenes are not complete (listed above; marked in {})",
            done.incomplete.len(),
            done.report.display()
        );
    }
    Ok(())
}

/// `cbdem lab`.
pub fn lab(a: LabArgs) -> Result<()> {
    let LabArgs {
        scene,
        out,
        envelope,
        threads,
    } = a;
    let scene = Scene::load(&scene)?;
    if let Some(sigma3) = envelope {
        return lab_envelope(&scene, &sigma3, threads, out);
    }
    let dir = out.unwrap_or_else(|| Path::new("out").join(format!("{}_lab", scene.name)));
    let t = std::time::Instant::now();
    let (_, table) = lab::write_folder(&scene, &dir)?;
    println!(
        "virtual lab tests of {} ({:.1} s); results in {}",
        scene.name,
        t.elapsed().as_secs_f64(),
        dir.display()
    );
    print!("{table}");
    Ok(())
}

/// `cbdem lab --envelope`.
fn lab_envelope(
    scene: &Scene,
    sigma3: &[f64],
    threads: usize,
    out: Option<std::path::PathBuf>,
) -> Result<()> {
    use cbdem::studies::{envelope, envelope_plot};
    let dir = out.unwrap_or_else(|| Path::new("out").join(format!("{}_envelope", scene.name)));
    let (e, table) = envelope_plot::write_folder(scene, sigma3, threads, &dir)?;
    println!(
        "yield envelope of {} at {} confining pressure{} ({:.1} s, {} test{} at a time); results in {}",
        scene.name,
        sigma3.len(),
        if sigma3.len() == 1 { "" } else { "s" },
        e.wall_s,
        e.threads,
        if e.threads == 1 { "" } else { "s" },
        dir.display()
    );
    for p in &e.points {
        let show = |y: Option<envelope::Yield>| {
            y.map_or("—".to_string(), |y| {
                format!("σ1 {:.1} σ3 {:.1} MPa", y.sigma1 * 1e-6, y.sigma3 * 1e-6)
            })
        };
        println!(
            "  σ3 = {:.1} MPa: first compaction {}, inside {}, first stress drop {}",
            p.sigma3_target * 1e-6,
            show(p.first_compaction),
            show(p.first_interior_compaction),
            show(p.first_drop)
        );
    }
    print!("{table}");
    Ok(())
}

/// `cbdem readings`.
pub fn readings(a: ReadingsArgs) -> Result<()> {
    let ReadingsArgs {
        dirs,
        doc,
        gamma_k,
        sweep_seconds,
    } = a;
    if let Some(png) = gamma_k {
        for p in cbdem::reports::gamma_k::write(&dirs, &png, sweep_seconds)? {
            println!("{}", p.display());
        }
    }
    if let Some(doc) = doc {
        let path = readings_report::write(&dirs, &doc, sweep_seconds)?;
        println!("{}", path.display());
    }
    Ok(())
}

/// `cbdem convergence`.
pub fn convergence(a: ConvergenceArgs) -> Result<()> {
    let ConvergenceArgs {
        scene,
        steps,
        out,
        no_gpu,
        report_only,
    } = a;
    let scene = Scene::load(&scene)?;
    let steps = steps.unwrap_or(scene.loading.compressive_steps);
    let bar = Bar::new(false);
    let md = convergence::write_study(&scene, steps, &out, !no_gpu, report_only, &bar)?;
    println!("{}", md.display());
    Ok(())
}

/// `cbdem info`.
pub fn info() -> Result<()> {
    super::print::adapters();
    Ok(())
}

/// `cbdem bench`.
pub fn bench(a: BenchArgs) -> Result<()> {
    let BenchArgs {
        steps,
        scenes,
        sweep: sweep_scenes,
        out,
        backend,
        adapter,
        as_run,
        repeat,
        busy,
        spin,
    } = a;
    if spin {
        cbdem::bench::as_run::spin();
    }
    if as_run {
        use cbdem::bench::as_run;
        let files = sweep::scene_files(&scenes)?;
        let busy: &[bool] = if busy { &[false, true] } else { &[false] };
        for f in &files {
            let rows = as_run::time_as_run(
                f,
                &as_run::variants(),
                repeat as usize,
                busy,
                &out,
                &Bar::new(false),
            )?;
            println!("{}:", f.display());
            print!("{}", as_run::table(&rows));
        }
        return Ok(());
    }
    if !sweep_scenes.is_empty() {
        let files = sweep::scene_files(&sweep_scenes)?;
        let scratch = out.join("bench_sweep");
        let rows = cbdem::bench::sweep::sweep_ways(
            &files,
            &scratch,
            adapter.as_deref(),
            &Bar::new(false),
        )?;
        print!("{}", cbdem::bench::sweep::table(&rows));
        return Ok(());
    }
    if !scenes.is_empty() {
        let files = sweep::scene_files(&scenes)?;
        let rows = bench::scenes(&files, &bench::scene_backends(), &Bar::new(false))?;
        print!("{}", bench::scene_table(&rows));
        return Ok(());
    }
    let grid = match backend {
        BackendKind::Cpu | BackendKind::CpuReference => bench::Grid::Cpu,
        BackendKind::Gpu | BackendKind::Auto => bench::Grid::Gpu,
    };
    let rows = bench::grid(grid, steps, adapter.as_deref(), &Bar::new(false))?;
    print!("{}", bench::table(&rows));
    Ok(())
}

/// `cbdem sweep … --emit slurm DIR`: the job array of this very sweep, its arguments as given.
/// What `--emit` writes a job for.
struct EmitJob<'a> {
    files: &'a [std::path::PathBuf],
    replicas: u32,
    max_running: usize,
    max_array_size: usize,
    out: &'a Path,
    sbatch_args: Vec<String>,
    gpu: bool,
}

fn emit_job(kind: &str, dir: &Path, e: EmitJob<'_>) -> Result<()> {
    if kind != "slurm" {
        bail!("--emit {kind}: the one scheduler cbdem writes jobs for is slurm");
    }
    // The sweep's own arguments, without --emit and --max-running and their values.
    let mut args: Vec<String> = Vec::new();
    let mut raw = std::env::args().skip_while(|a| a != "sweep").skip(1);
    while let Some(a) = raw.next() {
        match a.as_str() {
            "--emit" => drop((raw.next(), raw.next())),
            "--max-running" | "--max-array-size" | "--sbatch-arg" => drop(raw.next()),
            s if ["--max-running=", "--max-array-size=", "--sbatch-arg="]
                .iter()
                .any(|p| s.starts_with(p)) => {}
            _ => args.push(a),
        }
    }
    let scenes = sweep::task_scenes(e.files, e.replicas)?;
    // The checks a run makes before it starts (dt against its stability limit, damping,
    // sizes), made here: a job array of scenes that would fail on the cluster is refused on
    // the login node instead. Not the memory check: the login node's memory is not the
    // compute nodes'.
    for scene in &scenes {
        cbdem::model::setup::Setup::within_run(scene.clone(), false)
            .with_context(|| format!("--emit slurm: scene {}", scene.name))?;
    }
    let workdir = std::env::current_dir()?;
    let job = cbdem::run::slurm::Job {
        binary: std::env::current_exe()?,
        out: workdir.join(e.out),
        workdir,
        sweep_args: args,
        scenes: scenes.into_iter().map(|s| s.name).collect(),
        sbatch_args: e.sbatch_args,
        gpu: e.gpu,
        max_running: e.max_running,
        max_array_size: e.max_array_size,
    };
    // Absolute, so that submit.sh works from any folder.
    let done = cbdem::run::slurm::emit(&job, &job.workdir.join(dir))?;
    println!(
        "{} tasks: submit with {} (or sbatch {} and then {}); {} maps each index to its scene",
        done.count,
        done.submit.display(),
        done.array.display(),
        done.report.display(),
        done.tasks.display()
    );
    Ok(())
}
