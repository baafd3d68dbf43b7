//! Nothing lost when runs collide, sweeps are cut or disks fill (issue 19): a run folder is
//! owned by one process while it is used, every way out of a run leaves an honest status, a
//! resume continues the run it resumes, and resources are checked once, before the run.
//!
//! The races repeat `CBDEM_RACE_REPEATS` times (default 50) on the CPU and on the GPU
//! adapter; the GPU trials, and the disk-full trial where no tmpfs can be mounted (it needs
//! root and a mount namespace that allows it, under CI too), report ignored with the reason
//! (libtest-mimic harness, tests/common).

#[macro_use]
mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{adapter, NoAdapter, Outcome};

fn main() {
    // The children run on Vulkan alone (`cbdem`, below); the adapter probe that decides
    // whether a GPU trial runs must see the same backends, or a machine with GL but no
    // Vulkan would fail these trials instead of ignoring them (seen: llvmpipe on GL found,
    // every child "no GPU adapter found").
    if std::env::var_os("WGPU_BACKEND").is_none() {
        // Before any thread starts: main's first statement.
        std::env::set_var("WGPU_BACKEND", "vulkan");
    }
    common::run(trials![
        two_runs_into_one_folder_leave_one_winner_on_the_cpu,
        two_runs_into_one_folder_leave_one_winner_on_the_gpu,
        a_second_resume_is_refused_on_the_cpu,
        a_second_resume_is_refused_on_the_gpu,
        a_resubmitted_task_leaves_the_live_run_alone_on_the_cpu,
        a_resubmitted_task_leaves_the_live_run_alone_on_the_gpu,
        an_interrupted_sweep_exits_nonzero_reports_its_statuses_and_resumes,
        an_interrupted_task_exits_nonzero,
        a_run_from_outside_the_sweep_is_not_its_complete_result,
        sighup_interrupts_like_sigterm,
        a_resume_continues_the_runs_outputs_and_its_vtk_series,
        a_gpu_checkpoint_resumed_on_the_cpu_is_labelled_with_both,
        a_full_disk_ends_failed_and_resumes,
        a_run_that_cannot_fit_on_disk_is_refused_with_the_numbers,
        a_scene_near_the_memory_limit_is_checked_once_before_the_run,
        an_unstable_run_is_reported_not_analysed,
        a_guard_stopped_run_keeps_none_of_its_diverged_step,
        the_memory_check_counts_the_steps_that_run,
        unbounded_requests_are_refused,
        small_input_mistakes_are_refused_by_name,
    ]);
}

const SCENE: &str = "[lattice]\nrows = 9\ncolumns = 12\n[seeds]\nshape = \"diamond\"\n\
    [walls]\nstep_y = 4.08e-8\nstep_x = 1.226e-8\n[loading]\ncompressive_steps = STEPS\n\
    [output]\nframes_every = 0\n";

fn repeats() -> usize {
    std::env::var("CBDEM_RACE_REPEATS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(50)
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cbdem-reliability-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A scene file of `steps` compressive steps named `name` in `dir`, with `extra` tables.
fn scene(dir: &Path, name: &str, steps: u64, extra: &str) -> PathBuf {
    scene_edited(dir, name, steps, |t| t + extra)
}

/// [`scene`] with its text edited by `edit`.
fn scene_edited(dir: &Path, name: &str, steps: u64, edit: impl Fn(String) -> String) -> PathBuf {
    let p = dir.join(format!("{name}.toml"));
    let text = format!(
        "name = \"{name}\"\n{}",
        SCENE.replace("STEPS", &steps.to_string())
    );
    std::fs::write(&p, edit(text)).unwrap();
    p
}

fn with_kw_factor(t: String) -> String {
    t.replace("[walls]\n", "[walls]\nkw_factor = 1000\n")
}

fn arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `cbdem` with `args`; frames and pictures on Vulkan alone unless WGPU_BACKEND says otherwise
/// (no GL probing: a second saved per process), inherited from `main`.
fn cbdem(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_cbdem"));
    c.args(args).stdout(Stdio::piped()).stderr(Stdio::piped());
    c
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn status(dir: &Path) -> Option<String> {
    cbdem::output::summary::status(dir)
}

fn summary(dir: &Path) -> serde_json::Value {
    cbdem::output::summary::read(dir).unwrap()
}

/// Waits until `cond` holds (polled every 2 ms), at most `limit`.
fn wait_until(limit: Duration, what: &str, mut cond: impl FnMut() -> bool) {
    let t = Instant::now();
    while !cond() {
        assert!(t.elapsed() < limit, "waited {limit:?} for {what}");
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn signal(child: &Child, sig: libc::c_int) {
    // SAFETY: kill(2) on the PID of a child this test started and has not yet waited for.
    unsafe { libc::kill(child.id() as libc::pid_t, sig) };
}

/// The last compressive step streamed into a run folder's stress_strain.csv (0: none yet).
fn rows(dir: &Path) -> u64 {
    std::fs::read_to_string(dir.join("stress_strain.csv")).map_or(0, |t| {
        t.lines()
            .skip(1)
            .last()
            .and_then(|l| l.split(',').next()?.parse().ok())
            .unwrap_or(0)
    })
}

/// The compressive steps a finished run's summary.json says it ran.
fn steps_done(dir: &Path) -> u64 {
    summary(dir)["compressive_steps"].as_u64().unwrap()
}

/// Every temporary file under `dir` (one level of subfolders).
fn temporaries(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut look = |d: &Path| {
        for e in std::fs::read_dir(d).into_iter().flatten().flatten() {
            if cbdem::output::is_temp(&e.file_name().to_string_lossy()) {
                out.push(e.path());
            }
        }
    };
    look(dir);
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        if e.path().is_dir() {
            look(&e.path());
        }
    }
    out
}

/// What a refused second process says: the lock's holder, or (it came after the first ended)
/// the finished folder.
fn refused(o: &Output, also: &[&str]) -> bool {
    let t = text(o);
    !o.status.success()
        && (t.contains("is in use by") || also.iter().any(|a| t.contains(a)))
        && !t.contains("panicked")
}

fn backend_flags(gpu: bool) -> Vec<&'static str> {
    if gpu {
        vec!["--backend", "gpu"]
    } else {
        vec!["--threads", "1"]
    }
}

// ---- races ----

/// Two `cbdem args` started together on the folder `out`: exactly one exits 0 with the folder
/// `complete` after `steps` compressive steps and no temporary left; the other is refused, by
/// the lock or (when it came after the first ended) with `late`.
fn one_winner(args: &[&str], out: &Path, k: usize, late: &str, steps: u64) {
    let (a, b) = (cbdem(args).spawn().unwrap(), cbdem(args).spawn().unwrap());
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    let lost = match (a.status.success(), b.status.success()) {
        (true, false) => b,
        (false, true) => a,
        _ => panic!(
            "repeat {k}: not one winner: {:?} {} / {:?} {}",
            a.status,
            text(&a),
            b.status,
            text(&b)
        ),
    };
    assert!(refused(&lost, &[late]), "repeat {k}: {}", text(&lost));
    assert_eq!(status(out).as_deref(), Some("complete"), "repeat {k}");
    assert_eq!(steps_done(out), steps, "repeat {k}: one whole run");
    assert!(temporaries(out).is_empty(), "{:?}", temporaries(out));
}

/// Two `cbdem run` into one folder, started together: one completes, the other is refused
/// (by the lock, or by the finished folder's outputs), and the folder holds one whole run.
fn two_runs_race(gpu: bool) {
    let dir = temp(if gpu { "race-run-gpu" } else { "race-run-cpu" });
    let s = scene(&dir, "race", 60, "");
    for k in 0..repeats() {
        let out = dir.join(format!("out{k}"));
        let mut args = vec!["run", arg(&s), "--out", arg(&out), "--quiet"];
        args.extend(backend_flags(gpu));
        one_winner(&args, &out, k, "holds another run's outputs", 60);
    }
}

fn two_runs_into_one_folder_leave_one_winner_on_the_cpu() -> Outcome {
    two_runs_race(false);
    Ok(())
}

fn two_runs_into_one_folder_leave_one_winner_on_the_gpu() -> Outcome {
    adapter()?;
    two_runs_race(true);
    Ok(())
}

/// A run of `scene` into `out` stopped by SIGINT once it has streamed `after` rows, with a
/// checkpoint every 10 compressive steps: the folder `interrupted`, with its checkpoint.
fn interrupted_run(s: &Path, out: &Path, after: u64, flags: &[&str]) {
    let mut args = vec![
        "run",
        arg(s),
        "--out",
        arg(out),
        "--quiet",
        "--checkpoint-every",
        "10",
    ];
    args.extend_from_slice(flags);
    let child = cbdem(&args).spawn().unwrap();
    wait_until(Duration::from_secs(60), "the rows", || rows(out) >= after);
    signal(&child, libc::SIGINT);
    let o = child.wait_with_output().unwrap();
    assert!(!o.status.success(), "{}", text(&o));
    assert_eq!(status(out).as_deref(), Some("interrupted"), "{}", text(&o));
    assert!(out.join(cbdem::engine::checkpoint::FILE).exists());
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

/// Two `--resume` of one interrupted folder at once: one completes the run, the other is
/// refused (by the lock, or finding the run complete with no checkpoint left).
fn second_resume_race(gpu: bool) {
    let dir = temp(if gpu {
        "race-resume-gpu"
    } else {
        "race-resume-cpu"
    });
    let s = scene(&dir, "resumed", 400, "");
    let template = dir.join("template");
    let flags = if gpu {
        vec!["--backend", "gpu"]
    } else {
        vec!["--threads", "1", "--precision", "f32"]
    };
    interrupted_run(&s, &template, 30, &flags);
    for k in 0..repeats() {
        let out = dir.join(format!("out{k}"));
        copy_dir(&template, &out);
        let mut args = vec!["run", "--resume", arg(&out), "--quiet"];
        args.extend_from_slice(&flags);
        one_winner(&args, &out, k, "holds no checkpoint.bin", 400);
    }
}

fn a_second_resume_is_refused_on_the_cpu() -> Outcome {
    second_resume_race(false);
    Ok(())
}

fn a_second_resume_is_refused_on_the_gpu() -> Outcome {
    adapter()?;
    second_resume_race(true);
    Ok(())
}

/// `sweep --task 0` resubmitted while its first copy runs (a Slurm requeue): the copy is
/// refused at once, and the live run is left alone: interrupted afterwards, it still holds
/// its streamed rows and its snapshots, and resumes.
fn resubmitted_task_race(gpu: bool) {
    let dir = temp(if gpu {
        "race-task-gpu"
    } else {
        "race-task-cpu"
    });
    let scenes = dir.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    // Frames keep snapshots in the folder, which a cleared folder would lose.
    scene_edited(&scenes, "task", 100_000, |t| {
        t.replace("frames_every = 0", "frames_every = 5")
    });
    let backend = if gpu { "gpu" } else { "cpu" };
    for k in 0..repeats() {
        let out = dir.join(format!("out{k}"));
        let args = [
            "sweep",
            arg(&scenes),
            "--out",
            arg(&out),
            "--task",
            "0",
            "--backend",
            backend,
            "--precision",
            "f32",
        ];
        let first = cbdem(&args).spawn().unwrap();
        let run = out.join("task");
        wait_until(
            Duration::from_secs(60),
            "the first copy's snapshots",
            || {
                status(&run).as_deref() == Some("running")
                    && run.join("snapshots").join("000005.json").exists()
            },
        );
        let second = cbdem(&args).output().unwrap();
        assert!(refused(&second, &[]), "repeat {k}: {}", text(&second));
        assert!(
            text(&second).contains(&first.id().to_string()),
            "the refusal names the holder: {}",
            text(&second)
        );
        assert_eq!(status(&run).as_deref(), Some("running"), "repeat {k}");
        signal(&first, libc::SIGTERM);
        let o = first.wait_with_output().unwrap();
        assert!(!o.status.success(), "an interrupted task exits nonzero");
        assert_eq!(
            status(&run).as_deref(),
            Some("interrupted"),
            "repeat {k}: {}",
            text(&o)
        );
        assert!(run.join("snapshots").join("000005.json").exists());
        assert!(run.join(cbdem::engine::checkpoint::FILE).exists());
        assert!(rows(&run) >= 5, "repeat {k}");
    }
}

fn a_resubmitted_task_leaves_the_live_run_alone_on_the_cpu() -> Outcome {
    resubmitted_task_race(false);
    Ok(())
}

fn a_resubmitted_task_leaves_the_live_run_alone_on_the_gpu() -> Outcome {
    adapter()?;
    resubmitted_task_race(true);
    Ok(())
}

// ---- statuses ----

fn an_interrupted_sweep_exits_nonzero_reports_its_statuses_and_resumes() -> Outcome {
    let dir = temp("sweep-cut");
    let scenes = dir.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    // Frames keep the snapshots the report's band columns are measured on.
    for name in ["swA", "swB", "swC"] {
        scene_edited(&scenes, name, 20_000, |t| {
            t.replace("frames_every = 0", "frames_every = 2000")
        });
    }
    let out = dir.join("out");
    let child = cbdem(&["sweep", arg(&scenes), "--out", arg(&out), "--jobs", "1"])
        .spawn()
        .unwrap();
    wait_until(Duration::from_secs(60), "swA's rows", || {
        rows(&out.join("swA")) >= 50
    });
    signal(&child, libc::SIGTERM);
    let o = child.wait_with_output().unwrap();
    let said = text(&o);
    assert!(!o.status.success(), "{said}");
    for line in ["swA: interrupted", "swB: not run", "swC: not run"] {
        assert!(said.contains(line), "no {line:?} in: {said}");
    }
    assert!(
        !said.contains("swB done") && !said.contains("swB complete"),
        "{said}"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("| scene | status |"), "{report}");
    let row = |name: &str| {
        report
            .lines()
            .find(|l| l.starts_with(&format!("| {name} |")))
            .unwrap_or_else(|| panic!("no row of {name}: {report}"))
            .to_string()
    };
    assert!(row("swA").contains("**interrupted** at "), "{}", row("swA"));
    assert!(row("swB").contains("**not run**"), "{}", row("swB"));
    assert!(
        report.contains("**3 of 3 scenes are not complete**"),
        "{report}"
    );
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert_eq!(
        html.matches("<tr class=\"incomplete\">").count(),
        3,
        "{html}"
    );
    // The stopped scene resumes to the end, and the report then says so.
    let o = cbdem(&[
        "run",
        "--resume",
        arg(&out.join("swA")),
        "--quiet",
        "--threads",
        "1",
    ])
    .output()
    .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(steps_done(&out.join("swA")), 20_000);
    let o = cbdem(&["sweep", arg(&scenes), "--out", arg(&out), "--report-only"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let swa = report.lines().find(|l| l.starts_with("| swA |")).unwrap();
    assert!(swa.starts_with("| swA | complete |"), "{swa}");
    assert!(
        report.contains("**2 of 3 scenes are not complete**"),
        "{report}"
    );
    Ok(())
}

/// Issue 32: `cbdem run SCENE --out SWEEP/scene --force --steps 100` into a sweep's folder
/// left a 100-step run that report.md listed as `complete` and a sweep that exited 0.
fn a_run_from_outside_the_sweep_is_not_its_complete_result() -> Outcome {
    let dir = temp("foreign");
    let scenes = dir.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    let a = scene(&scenes, "fA", 200, "");
    scene(&scenes, "fB", 200, "");
    let out = dir.join("out");
    let o = cbdem(&["sweep", arg(&scenes), "--out", arg(&out)])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let o = cbdem(&[
        "run",
        arg(&a),
        "--out",
        arg(&out.join("fA")),
        "--force",
        "--steps",
        "100",
        "--quiet",
    ])
    .output()
    .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(status(&out.join("fA")).as_deref(), Some("complete"));
    let o = cbdem(&["sweep", arg(&scenes), "--out", arg(&out), "--report-only"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let said = text(&o);
    assert!(said.contains("fA: not this sweep's scene"), "{said}");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let row = report.lines().find(|l| l.starts_with("| fA |")).unwrap();
    assert!(row.contains("**not this sweep's scene**"), "{row}");
    assert!(
        report.contains("**1 of 2 scenes are not complete**"),
        "{report}"
    );
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let line = csv.lines().find(|l| l.starts_with("fA,")).unwrap();
    assert!(!line.contains(",complete,"), "{line}");
    // The sweep run again leaves the other run alone unless told to clear it, and fails.
    let o = cbdem(&["sweep", arg(&scenes), "--out", arg(&out)])
        .output()
        .unwrap();
    assert!(
        !o.status.success() && text(&o).contains("--force"),
        "{}",
        text(&o)
    );
    let o = cbdem(&["sweep", arg(&scenes), "--out", arg(&out), "--force"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(steps_done(&out.join("fA")), 200);
    Ok(())
}

fn an_interrupted_task_exits_nonzero() -> Outcome {
    let dir = temp("task-cut");
    let scenes = dir.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    scene(&scenes, "cut", 100_000, "");
    let out = dir.join("out");
    let args = ["sweep", arg(&scenes), "--out", arg(&out), "--task", "0"];
    let child = cbdem(&args).spawn().unwrap();
    wait_until(Duration::from_secs(60), "rows", || {
        rows(&out.join("cut")) >= 20
    });
    signal(&child, libc::SIGTERM);
    let o = child.wait_with_output().unwrap();
    assert!(
        !o.status.success(),
        "Slurm must not record success: {}",
        text(&o)
    );
    assert!(
        text(&o).contains("cut: status \"interrupted\""),
        "{}",
        text(&o)
    );
    Ok(())
}

fn sighup_interrupts_like_sigterm() -> Outcome {
    let dir = temp("sighup");
    let s = scene(&dir, "hup", 100_000, "");
    let out = dir.join("out");
    let child = cbdem(&[
        "run",
        arg(&s),
        "--out",
        arg(&out),
        "--quiet",
        "--threads",
        "1",
    ])
    .spawn()
    .unwrap();
    wait_until(Duration::from_secs(60), "rows", || rows(&out) >= 20);
    signal(&child, libc::SIGHUP);
    let o = child.wait_with_output().unwrap();
    assert!(!o.status.success());
    assert_eq!(status(&out).as_deref(), Some("interrupted"), "{}", text(&o));
    assert!(
        out.join(cbdem::engine::checkpoint::FILE).exists(),
        "resumable"
    );
    Ok(())
}

// ---- resume ----

/// The datasets run.pvd lists, each checked to be a file a VTK reader opens (XML that parses,
/// an UnstructuredGrid).
fn pvd_files(dir: &Path) -> Vec<String> {
    let pvd = std::fs::read_to_string(dir.join("run.pvd")).unwrap();
    let doc = roxmltree::Document::parse(&pvd).unwrap();
    let files: Vec<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name("DataSet"))
        .map(|n| n.attribute("file").unwrap().to_string())
        .collect();
    for f in &files {
        let text = std::fs::read(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        let head = String::from_utf8_lossy(&text[..text.len().min(400)]).into_owned();
        assert!(head.contains("UnstructuredGrid"), "{f}: {head}");
    }
    files
}

fn a_resume_continues_the_runs_outputs_and_its_vtk_series() -> Outcome {
    adapter()?;
    let dir = temp("resume-vtk");
    let s = scene(&dir, "vtk", 120, "");
    let out = dir.join("out");
    interrupted_run(
        &s,
        &out,
        40,
        &[
            "--threads",
            "1",
            "--vtk",
            "--frames-every",
            "20",
            "--color-by",
            "stress",
        ],
    );
    // Flags that would change the run's outputs are refused by name, and change nothing.
    for (flag, why) in [
        (vec!["--color-by", "order"], "--color-by"),
        (vec!["--no-bonds"], "--no-bonds"),
    ] {
        let mut args = vec!["run", "--resume", arg(&out), "--quiet"];
        args.extend(flag);
        let o = cbdem(&args).output().unwrap();
        assert!(
            !o.status.success() && text(&o).contains(why),
            "{}",
            text(&o)
        );
        assert_eq!(status(&out).as_deref(), Some("interrupted"));
    }
    // Resumed without --vtk: the series goes on, and run.pvd lists exactly the files there.
    let o = cbdem(&["run", "--resume", arg(&out), "--quiet", "--threads", "1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let listed = pvd_files(&out);
    let mut on_disk: Vec<String> = std::fs::read_dir(out.join("vtu"))
        .unwrap()
        .map(|e| format!("vtu/{}", e.unwrap().file_name().to_string_lossy()))
        .collect();
    on_disk.sort();
    let mut sorted = listed.clone();
    sorted.sort();
    assert_eq!(sorted, on_disk);
    // Frames at step 0 (the run's start, fed again from its snapshot on resume) and every 20
    // to 120, three files each.
    assert_eq!(listed.len(), 21, "{listed:?}");
    assert!(
        listed.contains(&"vtu/000000_walls.vtu".to_string()),
        "{listed:?}"
    );
    let style = cbdem::output::resolved::frame_style(&out).unwrap();
    assert_eq!(style.color_by, cbdem::render::ColorBy::Stress);
    assert!(out.join("frames_stress").join("000120.png").exists());
    assert!(temporaries(&out).is_empty(), "{:?}", temporaries(&out));
    // A run without VTK refuses --vtk on resume.
    let plain = dir.join("plain");
    interrupted_run(&s, &plain, 40, &["--threads", "1", "--frames-every", "20"]);
    let o = cbdem(&["run", "--resume", arg(&plain), "--vtk", "--quiet"])
        .output()
        .unwrap();
    assert!(
        !o.status.success() && text(&o).contains("--vtk") && text(&o).contains("no VTK series"),
        "{}",
        text(&o)
    );
    Ok(())
}

fn a_gpu_checkpoint_resumed_on_the_cpu_is_labelled_with_both() -> Outcome {
    adapter()?;
    let dir = temp("history");
    let s = scene(&dir, "hist", 200, "");
    let out = dir.join("out");
    interrupted_run(&s, &out, 30, &["--backend", "gpu"]);
    let ck = cbdem::engine::checkpoint::load(&out).unwrap();
    assert_eq!(ck.build, cbdem::base::provenance::build());
    assert_eq!(ck.history.len(), 1);
    assert!(ck.history[0].starts_with("gpu"), "{:?}", ck.history);
    let o = cbdem(&[
        "run",
        "--resume",
        arg(&out),
        "--quiet",
        "--precision",
        "f32",
        "--threads",
        "1",
    ])
    .output()
    .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let s = summary(&out);
    let backend = s["backend"].as_str().unwrap();
    assert!(
        backend.starts_with("gpu") && backend.contains(" → cpu f32"),
        "{backend}"
    );
    assert_eq!(s["build"], cbdem::base::provenance::build());
    Ok(())
}

// ---- resources ----

/// A tmpfs of `size` mounted on `dir`, unmounted when dropped.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(dir: &Path, size: &str) -> Result<Tmpfs, NoAdapter> {
        std::fs::create_dir_all(dir).unwrap();
        let o = Command::new("mount")
            .args([
                "-t",
                "tmpfs",
                "-o",
                &format!("size={size}"),
                "tmpfs",
                arg(dir),
            ])
            .output();
        match o {
            Ok(o) if o.status.success() => Ok(Tmpfs(dir.to_path_buf())),
            // Not a missing adapter: a machine (or container) that may not mount, CI's too.
            Ok(o) => Err(NoAdapter(format!(
                "cannot mount a tmpfs here (needs root): {}",
                String::from_utf8_lossy(&o.stderr).trim()
            ))),
            Err(e) => Err(NoAdapter(format!("no mount command: {e}"))),
        }
    }

    fn resize(&self, size: &str) {
        let o = Command::new("mount")
            .args(["-o", &format!("remount,size={size}"), arg(&self.0)])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).output();
    }
}

fn a_full_disk_ends_failed_and_resumes() -> Outcome {
    adapter()?;
    let dir = temp("disk-full");
    let s = scene(&dir, "full", 400, "");
    let disk = Tmpfs::mount(&dir.join("disk"), "1200k")?;
    let out = disk.0.join("out");
    // The estimate is told the disk is large: this is the disk filling under a run.
    let o = cbdem(&[
        "run",
        arg(&s),
        "--out",
        arg(&out),
        "--quiet",
        "--threads",
        "1",
        "--frames-every",
        "10",
        "--checkpoint-every",
        "10",
    ])
    .env(cbdem::output::disk::FREE_VAR, "1000000000")
    .output()
    .unwrap();
    let said = text(&o);
    assert!(!o.status.success(), "{said}");
    assert!(said.contains("No space left on device"), "{said}");
    let s = summary(&out);
    assert_eq!(s["status"], "failed", "{s}");
    assert!(
        s["error"].as_str().unwrap().contains("No space left"),
        "{s}"
    );
    assert!(temporaries(&out).is_empty(), "{:?}", temporaries(&out));
    let ck = cbdem::engine::checkpoint::load(&out).expect("the last checkpoint is whole");
    assert!(ck.mark.cs >= 10, "{}", ck.mark.cs);
    // Room again: the run resumes from its last checkpoint to the end.
    disk.resize("64m");
    let o = cbdem(&["run", "--resume", arg(&out), "--quiet", "--threads", "1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(status(&out).as_deref(), Some("complete"));
    assert_eq!(steps_done(&out), 400);
    drop(disk);
    Ok(())
}

fn a_run_that_cannot_fit_on_disk_is_refused_with_the_numbers() -> Outcome {
    let dir = temp("disk-estimate");
    let s = scene(&dir, "est", 2000, "");
    let out = dir.join("out");
    let o = cbdem(&[
        "run",
        arg(&s),
        "--out",
        arg(&out),
        "--frames-every",
        "1",
        "--vtk",
    ])
    .env(cbdem::output::disk::FREE_VAR, "50000000")
    .output()
    .unwrap();
    let said = text(&o);
    assert!(!o.status.success(), "{said}");
    for part in [
        "would write an estimated",
        "50.0 MB is free",
        "2001 frames",
        "--frames-every",
    ] {
        assert!(said.contains(part), "no {part:?} in: {said}");
    }
    // Refused before the folder is touched: no `failed` summary.json is left to block the
    // corrected command (it ran only with --force before).
    assert!(!out.join("summary.json").exists() && !out.join("resolved.toml").exists());
    assert!(!out.join("stress_strain.csv").exists() && !out.join("frames").exists());
    let again = cbdem(&[
        "run",
        arg(&s),
        "--out",
        arg(&out),
        "--steps",
        "20",
        "--quiet",
    ])
    .env(cbdem::output::disk::FREE_VAR, "50000000")
    .output()
    .unwrap();
    assert!(again.status.success(), "{}", text(&again));
    assert_eq!(summary(&out)["status"], "complete");
    // --force counts the outputs it clears as room: a disk with less free than the rerun
    // needs, but enough once the old run's files go, takes it (it was refused).
    let setup =
        cbdem::model::setup::Setup::new(cbdem::scene::Scene::load(&s).unwrap(), false).unwrap();
    let need = cbdem::output::disk::DiskEstimate::of(&setup, 0, 20, 0, 1600, false, true).total();
    let have = cbdem::output::folder::outputs_bytes(&out);
    // Measured: 0.87 MB of old outputs against an estimate of 2.77 MB.
    assert!(
        have > 100_000 && have < need,
        "old outputs {have} B against {need} B needed"
    );
    let free = (need - have / 2).to_string();
    let rerun = |force: bool| {
        let mut a = vec![
            "run",
            arg(&s),
            "--out",
            arg(&out),
            "--steps",
            "20",
            "--quiet",
        ];
        a.extend(force.then_some("--force"));
        cbdem(&a)
            .env(cbdem::output::disk::FREE_VAR, &free)
            .output()
            .unwrap()
    };
    let forced = rerun(true);
    assert!(forced.status.success(), "{}", text(&forced));
    // Without the old outputs to clear, the same free space is too little.
    std::fs::remove_dir_all(&out).unwrap();
    let fresh = rerun(false);
    assert!(
        !fresh.status.success() && text(&fresh).contains("would write"),
        "{}",
        text(&fresh)
    );
    // The paper's large model with a frame every step and VTK: tens of GB, refused here.
    let setup = cbdem::model::setup::Setup::new(
        cbdem::scene::Scene::load(Path::new("scenarios/paper/large_k2.toml")).unwrap(),
        false,
    )
    .unwrap();
    let total = setup.scene.loading.compressive_steps;
    let est = cbdem::output::disk::DiskEstimate::of(&setup, 0, total, 1, 1600, true, true);
    println!(
        "large_k2, a frame every step with VTK: {}",
        cbdem::base::error::Bytes(est.total())
    );
    assert!(
        est.total() > 20_000_000_000 && est.total() < 200_000_000_000,
        "{est:?}"
    );
    Ok(())
}

/// A scene estimated just under the memory limit runs to its end: the limit stands in for a
/// cgroup's (`CBDEM_MEMORY_LIMIT`, this process's resident memory its usage), so a second check
/// after the run, the run's own memory then counted against it, would refuse it.
fn a_scene_near_the_memory_limit_is_checked_once_before_the_run() -> Outcome {
    let dir = temp("memory");
    let s = dir.join("big.toml");
    std::fs::write(
        &s,
        "name = \"big\"\n[lattice]\nrows = 300\ncolumns = 900\n[loading]\ncompressive_steps = 1\n[output]\nframes_every = 0\n",
    )
    .unwrap();
    let est =
        cbdem::model::setup::MemoryEstimate::of(&cbdem::scene::Scene::load(&s).unwrap()).total();
    // The process holds about 30 MB when it checks (measured: 27.6 MB for `cbdem check`).
    let limit = (est + 60_000_000).to_string();
    let out = dir.join("out");
    let o = cbdem(&[
        "run",
        arg(&s),
        "--out",
        arg(&out),
        "--quiet",
        "--threads",
        "1",
    ])
    .env(cbdem::model::setup::MEMORY_LIMIT_VAR, &limit)
    .output()
    .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(status(&out).as_deref(), Some("complete"));
    // The same limit below the estimate refuses it at setup, naming the cgroup.
    let o = cbdem(&["check", arg(&s)])
        .env(cbdem::model::setup::MEMORY_LIMIT_VAR, (est / 2).to_string())
        .output()
        .unwrap();
    let said = text(&o);
    assert!(
        !o.status.success() && said.contains("cgroup") && said.contains("`lattice.rows`"),
        "{said}"
    );
    // Issue 32: a sweep runs `--jobs` scenes at once, so two copies that fit one at a time
    // but not together are refused before either runs, naming --jobs.
    let scenes = dir.join("two");
    std::fs::create_dir_all(&scenes).unwrap();
    for n in ["big1", "big2"] {
        std::fs::write(
            scenes.join(format!("{n}.toml")),
            std::fs::read_to_string(&s)
                .unwrap()
                .replace("\"big\"", &format!("{n:?}")),
        )
        .unwrap();
    }
    let o = cbdem(&[
        "sweep",
        arg(&scenes),
        "--out",
        arg(&dir.join("sw")),
        "--jobs",
        "2",
    ])
    .env(cbdem::model::setup::MEMORY_LIMIT_VAR, &limit)
    .output()
    .unwrap();
    let said = text(&o);
    assert!(
        !o.status.success() && said.contains("--jobs") && said.contains("at once"),
        "{said}"
    );
    assert!(!dir.join("sw").join("big1").join("summary.json").exists());
    Ok(())
}

fn an_unstable_run_is_reported_not_analysed() -> Outcome {
    let dir = temp("unstable");
    let s = scene_edited(&dir, "wild", 300, with_kw_factor);
    let out = dir.join("out");
    let refused = cbdem(&["run", arg(&s), "--out", arg(&out)])
        .output()
        .unwrap();
    assert!(
        text(&refused).contains("stability limit"),
        "{}",
        text(&refused)
    );
    let o = cbdem(&[
        "run",
        arg(&s),
        "--out",
        arg(&out),
        "--allow-unstable",
        "--quiet",
        "--threads",
        "1",
    ])
    .output()
    .unwrap();
    assert!(!o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("\"unstable\""), "{}", text(&o));
    let s = summary(&out);
    assert_eq!(s["status"], "unstable");
    assert!(
        s["band"].is_null(),
        "no band of an unstable run: {}",
        s["band"]
    );
    Ok(())
}

/// A run a guard stops keeps its rows and events up to the step before the divergence: the
/// diverged step's breaks (375 of them, an onset at 1e131 MPa) were kept before.
fn a_guard_stopped_run_keeps_none_of_its_diverged_step() -> Outcome {
    let dir = temp("diverged");
    let s = scene_edited(&dir, "div", 300, |t| {
        with_kw_factor(t).replace("[loading]\n", "[loading]\ndt = 1e-5\n")
    });
    let out = dir.join("out");
    let o = cbdem(&[
        "run",
        arg(&s),
        "--out",
        arg(&out),
        "--allow-unstable",
        "--quiet",
    ])
    .output()
    .unwrap();
    assert!(
        !o.status.success() && text(&o).contains("run-away"),
        "{}",
        text(&o)
    );
    let s = summary(&out);
    assert_eq!(s["status"], "stopped");
    let events = std::fs::read_to_string(out.join("events.csv")).unwrap();
    assert_eq!(events.lines().count(), 1, "only the header: {events}");
    assert!(
        s["onset_sigma_yy"].is_null() && s["breaks_tension"] == 0,
        "{s}"
    );
    // Walls that stand still put no work in: the lattice's rounding alone moves it (1.5e-28 J),
    // which was a run-away at step 1 against a limit of 10 × 0 J.
    let still = scene_edited(&dir, "still", 300, |t| {
        t.replace("step_y = 4.08e-8", "step_y = 0")
            .replace("step_x = 1.226e-8", "step_x = 0")
    });
    for precision in ["f64", "f32"] {
        let out = dir.join(format!("still_{precision}"));
        let o = cbdem(&[
            "run",
            arg(&still),
            "--out",
            arg(&out),
            "--quiet",
            "--precision",
            precision,
        ])
        .output()
        .unwrap();
        assert!(o.status.success(), "{precision}: {}", text(&o));
    }
    Ok(())
}

/// The memory check counts the rows of the run `--steps` asks for, not the scene's: a
/// 2e8-step scene (28.8 GB of rows) runs 10 steps under a 1 GB limit.
fn the_memory_check_counts_the_steps_that_run() -> Outcome {
    let dir = temp("memory-steps");
    let s = scene(&dir, "long", 200_000_000, "");
    let limit = [(cbdem::model::setup::MEMORY_LIMIT_VAR, "1000000000")];
    let run = |steps: Option<&str>, out: &str| {
        let out = dir.join(out);
        let mut args = vec!["run", arg(&s), "--out", arg(&out), "--quiet"];
        args.extend(steps.map(|n| ["--steps", n]).into_iter().flatten());
        let mut c = cbdem(&args);
        c.envs(limit);
        (c.output().unwrap(), out)
    };
    let (refused, _) = run(None, "whole");
    assert!(
        !refused.status.success()
            && text(&refused).contains("of memory")
            && text(&refused).contains("loading.compressive_steps"),
        "{}",
        text(&refused)
    );
    let (ran, out) = run(Some("10"), "short");
    assert!(ran.status.success(), "{}", text(&ran));
    assert_eq!(summary(&out)["compressive_steps"], 10);
    Ok(())
}

fn unbounded_requests_are_refused() -> Outcome {
    let dir = temp("bounds");
    let s = scene(&dir, "one", 10, "");
    let out = dir.join("out");
    let quick = |args: &[&str], part: &str| {
        let t = Instant::now();
        let o = cbdem(args).output().unwrap();
        let said = text(&o);
        assert!(
            !o.status.success() && said.contains(part),
            "{args:?}: {said}"
        );
        assert!(!said.contains("panicked"), "{said}");
        assert!(
            t.elapsed() < Duration::from_secs(10),
            "{args:?}: {:?}",
            t.elapsed()
        );
    };
    quick(
        &[
            "sweep",
            arg(&s),
            "--out",
            arg(&out),
            "--replicas",
            "1000000000",
        ],
        "at most 1000 replicas",
    );
    quick(
        &["sweep", arg(&s), "--out", arg(&out), "--jobs", "100000"],
        "at most 1024 scenes at once",
    );
    quick(
        &["run", "/dev/urandom", "--out", arg(&out)],
        "at most 1048576 bytes",
    );
    let many: Vec<PathBuf> = (0..6)
        .map(|k| scene(&dir, &format!("s{k}"), 10, ""))
        .collect();
    let mut args = vec!["sweep"];
    args.extend(many.iter().map(|p| arg(p)));
    args.extend(["--out", arg(&out), "--replicas", "200", "--emit", "slurm"]);
    let jobs = dir.join("jobs");
    args.push(arg(&jobs));
    quick(&args, "MaxArraySize = 1001");
    // The cluster's own limit, where it is larger, is passed in.
    args.extend(["--max-array-size", "5000"]);
    let o = cbdem(&args).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let array = std::fs::read_to_string(jobs.join("array.sbatch")).unwrap();
    assert!(array.contains("--array=0-1199"), "{array}");
    assert!(!array.contains("max-array-size"), "{array}");
    Ok(())
}

fn small_input_mistakes_are_refused_by_name() -> Outcome {
    let dir = temp("small");
    let s = scene_edited(&dir, "layer", 10, |t| {
        with_kw_factor(t) + "[readings]\nwall_stiffness = \"boundary_layer\"\n"
    });
    let o = cbdem(&["check", arg(&s)]).output().unwrap();
    assert!(
        !o.status.success()
            && text(&o).contains("walls.kw_factor")
            && text(&o).contains("no effect"),
        "{}",
        text(&o)
    );
    let s = scene_edited(&dir, "strips", 10, |t| {
        t.replace("columns = 12", "columns = 4") + "[cap]\nk_strips = [1, 2, 1, 2, 1, 2, 1, 2, 1]\n"
    });
    let o = cbdem(&["check", arg(&s)]).output().unwrap();
    assert!(
        !o.status.success() && text(&o).contains("cap.k_strips") && text(&o).contains("4 columns"),
        "{}",
        text(&o)
    );
    // An --out that is a file.
    let file = dir.join("a_file");
    std::fs::write(&file, "x").unwrap();
    let s = scene(&dir, "plain", 10, "");
    let o = cbdem(&["run", arg(&s), "--out", arg(&file)])
        .output()
        .unwrap();
    assert!(text(&o).contains("is a file, not a folder"), "{}", text(&o));
    // `cbdem tip` on a run that did not finish says so.
    let out = dir.join("cut");
    let long = scene(&dir, "long", 100_000, "");
    let child = cbdem(&[
        "run",
        arg(&long),
        "--out",
        arg(&out),
        "--quiet",
        "--threads",
        "1",
    ])
    .spawn()
    .unwrap();
    wait_until(Duration::from_secs(60), "rows", || rows(&out) >= 10);
    signal(&child, libc::SIGKILL);
    let _ = child.wait_with_output();
    let o = cbdem(&["tip", arg(&out)]).output().unwrap();
    assert!(
        text(&o).contains("not a complete run (status \"running\")"),
        "{}",
        text(&o)
    );
    Ok(())
}
