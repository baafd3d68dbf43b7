//! An output folder is one run's own: another run's outputs are refused unless forced, sweep
//! names are unique, and the folder says a run is running before its first time step.

use std::path::PathBuf;

use cbdem::backend::{self as pipeline, Backend, Precision};
use cbdem::model::setup::Setup;
use cbdem::output::lock::FolderLock;
use cbdem::render::FrameStyle;
use cbdem::scene::Scene;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cbdem-run-folder-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const TINY: &str = "[lattice]\nrows = 3\ncolumns = 4\n[loading]\ncompressive_steps = 5\n[output]\nframes_every = 0\n";

#[test]
fn a_folder_with_another_runs_outputs_is_refused_unless_forced() {
    let dir = temp("claim");
    let lock = FolderLock::take(&dir).unwrap();
    cbdem::output::folder::claim(&lock, false).expect("an empty folder is free");
    std::fs::write(dir.join("summary.json"), "{}").unwrap();
    std::fs::create_dir_all(dir.join("snapshots")).unwrap();
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    let e = cbdem::output::folder::claim(&lock, false)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("summary.json") && e.contains("snapshots") && e.contains("--force"),
        "{e}"
    );
    cbdem::output::folder::claim(&lock, true).unwrap();
    assert!(!dir.join("summary.json").exists() && !dir.join("snapshots").exists());
    assert!(
        dir.join("notes.txt").exists(),
        "--force clears only run outputs"
    );
}

#[test]
fn a_run_marks_itself_complete() {
    let dir = temp("status");
    let setup = Setup::new(Scene::parse(TINY, "tiny").unwrap(), false).unwrap();
    let backend = Backend::Cpu {
        precision: Precision::F64,
        threads: 1,
    };
    let mut engine = pipeline::engine(&setup, &backend, &cbdem::base::observe::Silent).unwrap();
    // A temporary a killed writer left, which the run's end removes.
    std::fs::write(dir.join(".summary.json.999.0.tmp"), "half").unwrap();
    cbdem::run::folder::run_to_folder(
        &setup,
        engine.as_mut(),
        5,
        &FolderLock::take(&dir).unwrap(),
        cbdem::run::folder::RunOptions {
            frames_every: 0,
            style: FrameStyle::default(),
            ..cbdem::run::folder::RunOptions::frames(0)
        },
        &cbdem::base::observe::Silent,
    )
    .unwrap();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "complete");
    assert!(dir.join("tip.csv").exists());
    let left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| cbdem::output::is_temp(n))
        .collect();
    assert!(left.is_empty(), "temporaries left: {left:?}");
}

/// Every output is written through a temporary and a rename: a reader holding the old file
/// (here a hard link to it) keeps it whole, where a write in place would change it under them.
#[test]
fn outputs_and_frames_are_replaced_by_a_rename_not_written_in_place() {
    let dir = temp("rename");
    let (file, held) = (dir.join("summary.json"), dir.join("held.json"));
    cbdem::output::write(&file, "old").unwrap();
    std::fs::hard_link(&file, &held).unwrap();
    cbdem::output::write(&file, "new").unwrap();
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "new");
    assert_eq!(
        std::fs::read_to_string(&held).unwrap(),
        "old",
        "written in place"
    );
    // A frame PNG, the same way.
    let (png, held) = (dir.join("000100.png"), dir.join("held.png"));
    let write = |rgb: u8| {
        cbdem::render::frame::write_png(&png, 2, 2, &[rgb; 12], png::Compression::Fast).unwrap()
    };
    write(0);
    std::fs::hard_link(&png, &held).unwrap();
    let before = std::fs::read(&held).unwrap();
    write(255);
    assert_eq!(
        std::fs::read(&held).unwrap(),
        before,
        "frame written in place"
    );
    assert_ne!(std::fs::read(&png).unwrap(), before);
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        !names.iter().any(|n| cbdem::output::is_temp(n)),
        "{names:?}"
    );
}

#[test]
fn two_sweep_scenes_with_one_name_are_refused_naming_both_files() {
    let dir = temp("names");
    let (a, b) = (dir.join("a.toml"), dir.join("b.toml"));
    for f in [&a, &b] {
        std::fs::write(f, format!("name = \"same\"\n{TINY}")).unwrap();
    }
    let backend = Backend::Cpu {
        precision: Precision::F64,
        threads: 1,
    };
    let opts = cbdem::run::sweep::SweepOptions {
        jobs: 1,
        ..cbdem::run::sweep::SweepOptions::new(dir.join("out"), backend)
    };
    let e = match cbdem::run::sweep::run_all(&[a, b], &opts, &cbdem::base::observe::Silent) {
        Ok(_) => panic!("a sweep with two scenes named \"same\" ran"),
        Err(e) => e.to_string(),
    };
    assert!(
        e.contains("a.toml") && e.contains("b.toml") && e.contains("\"same\""),
        "{e}"
    );
}

#[test]
fn replicas_are_named_and_perturbed_each_their_own_way() {
    let scene = Scene::parse(TINY, "tiny").unwrap();
    let r = cbdem::run::sweep::replicate(scene.clone(), 3).unwrap();
    let names: Vec<&str> = r.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["tiny_r1", "tiny_r2", "tiny_r3"]);
    assert_eq!(r[1].perturbation.unwrap().seed, 2);
    assert_eq!(cbdem::output::folder::replica_base("tiny_r12"), "tiny");
    assert_eq!(cbdem::output::folder::replica_base("small_k2"), "small_k2");
    assert_eq!(
        cbdem::run::sweep::replicate(scene.clone(), 0).unwrap()[0].perturbation,
        None
    );
    // A scene's own perturbation would be replaced by the replicas' seeds: refused.
    let own = Scene::parse(
        &format!("{TINY}[perturbation]\nseed = 7\namplitude = 1e-7\n"),
        "own",
    )
    .unwrap();
    let e = cbdem::run::sweep::replicate(own, 3)
        .unwrap_err()
        .to_string();
    assert!(e.contains("perturbation.seed") && e.contains("own"), "{e}");
    let e = cbdem::run::sweep::replicate(scene, 1001)
        .unwrap_err()
        .to_string();
    assert!(e.contains("--replicas") && e.contains("1000"), "{e}");
}

/// Starts `cbdem run` on the small model and waits until its streamed stress_strain.csv has
/// `rows` data lines.
fn start_run(dir: &std::path::Path, rows: usize) -> std::process::Child {
    let scene = dir.join("small.toml");
    std::fs::write(
        &scene,
        "[lattice]\nrows = 13\ncolumns = 48\n[seeds]\nshape = \"diamond\"\n[loading]\ncompressive_steps = 18000\n[output]\nframes_every = 500\n",
    )
    .unwrap();
    let out = dir.join("out");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_cbdem"))
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "1",
            "--quiet",
        ])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let csv = out.join("stress_strain.csv");
    let start = std::time::Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count().saturating_sub(1)) < rows {
        assert!(
            start.elapsed().as_secs() < 120,
            "the run did not stream {rows} rows in 120 s"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    child
}

#[test]
fn sigint_leaves_a_complete_folder_marked_interrupted() {
    let dir = temp("sigint");
    let mut child = start_run(&dir, 30);
    // SAFETY: sending a signal to our own child process.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let status = child.wait().unwrap();
    assert!(!status.success(), "an interrupted run exits with an error");
    let out = dir.join("out");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "interrupted");
    let done = s["compressive_steps"].as_u64().unwrap();
    assert!(
        (300..18000).contains(&done),
        "stopped after {done} compressive steps"
    );
    let rows = std::fs::read_to_string(out.join("stress_strain.csv")).unwrap();
    let last: u64 = rows
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(last, done, "the last row is the last compressive step run");
    for f in [
        "resolved.toml",
        "events.csv",
        "tip.csv",
        "stress_strain.png",
        "band.gif",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let gif = std::fs::read(out.join("band.gif")).unwrap();
    assert_eq!(gif.last(), Some(&0x3b), "band.gif ends with its trailer");
}

#[test]
fn sigkill_leaves_the_streamed_history_and_a_running_status() {
    let dir = temp("sigkill");
    let mut child = start_run(&dir, 20);
    child.kill().unwrap();
    child.wait().unwrap();
    let out = dir.join("out");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(
        s["status"], "running",
        "a killed run says it never finished"
    );
    let rows = std::fs::read_to_string(out.join("stress_strain.csv")).unwrap();
    assert!(rows.lines().count() > 20, "the streamed rows are kept");
    assert!(
        rows.lines().all(|l| l.split(',').count() == 9),
        "no half-written line"
    );
    assert!(out.join("resolved.toml").exists());
}

fn cbdem(args: &[&str]) -> (bool, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_cbdem"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned() + &String::from_utf8_lossy(&out.stdout),
    )
}

#[test]
fn bad_flags_are_refused_with_the_flag_named() {
    let dir = temp("flags");
    let scene = dir.join("tiny.toml");
    std::fs::write(&scene, TINY).unwrap();
    let s = scene.to_str().unwrap();
    let out = dir.join("o");
    let o = out.to_str().unwrap();
    for (args, want) in [
        (
            vec!["run", s, "--out", o, "--steps", "18446744073709551615"],
            "--steps",
        ),
        (
            vec!["run", s, "--out", o, "--steps", "6"],
            "longer than the scene",
        ),
        (
            vec![
                "run",
                s,
                "--out",
                o,
                "--backend",
                "gpu",
                "--precision",
                "f64",
            ],
            "float32 only",
        ),
        (vec!["render", o, "--width", "0"], "--width"),
        (vec!["render", o, "--width", "100000"], "--width"),
        (
            vec![
                "readings",
                dir.to_str().unwrap(),
                "--doc",
                dir.join("r.md").to_str().unwrap(),
            ],
            "no report was written",
        ),
    ] {
        let (ok, text) = cbdem(&args);
        assert!(!ok, "{args:?} succeeded");
        assert!(text.contains(want), "{args:?}: {text}");
        assert!(!text.contains("panicked"), "{args:?} panicked: {text}");
    }
    assert!(!dir.join("r.md").exists(), "no report from garbage");
    // Far more threads than elements: capped with a note, and the run completes.
    let (ok, text) = cbdem(&["run", s, "--out", o, "--threads", "1000", "--quiet"]);
    assert!(ok, "{text}");
    assert!(text.contains("capped at 1"), "{text}");
}

/// Issue 32: the lock file was followed through a symbolic link (its PID overwrote the
/// target's first bytes), and an output folder that is a link to nothing said only "File
/// exists".
#[cfg(unix)]
#[test]
fn the_lock_is_never_written_through_a_link_and_a_dangling_folder_link_is_named() {
    let d = temp("links");
    let target = d.join("target.txt");
    std::fs::write(&target, "precious\n").unwrap();
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::os::unix::fs::symlink(&target, out.join(".cbdem.lock")).unwrap();
    let e = FolderLock::take(&out).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("symbolic link"), "{e}");
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "precious\n");
    let dangling = d.join("dangling");
    std::os::unix::fs::symlink(d.join("nowhere"), &dangling).unwrap();
    let e = FolderLock::take(&dangling)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("does not exist"), "{e}");
    let _ = std::fs::remove_dir_all(&d);
}
