//! Checkpoint and restart: a run killed after a checkpoint and resumed with `--resume` writes
//! the same stress_strain.csv, events.csv and tip.csv, byte for byte, as the run uninterrupted
//! (CPU f64, CPU f32, and the GPU against its own uninterrupted run); an f32 checkpoint resumes
//! on either f32 backend; a damaged or mismatched checkpoint is refused.
//!
//! The GPU trials (and the frames trial, whose renderer needs an adapter) are reported ignored
//! where no adapter opens (libtest-mimic harness, tests/common).

#[macro_use]
mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use cbdem::cpu::engine::CpuEngine;
use cbdem::engine::checkpoint::{self, Checkpoint, Parts};
use cbdem::engine::drive::{drive, CheckpointEvery, Checkpointed, Hooks, Loaded, Plan, Resume};
use cbdem::engine::{Engine, Event, EventKind};
use cbdem::model::measure::Row;
use cbdem::model::setup::Setup;
use cbdem::output::{events, stress_strain};
use cbdem::scene::Scene;
use common::{adapter, gpu, Outcome};

fn main() {
    common::run(trials![
        cpu_f64_killed_and_resumed_matches_the_uninterrupted_run,
        cpu_f32_killed_and_resumed_matches_the_uninterrupted_run,
        a_servo_run_killed_and_resumed_matches_the_uninterrupted_run,
        interrupted_with_sigint_and_resumed_matches_with_frames_and_movie,
        a_checkpoint_with_events_awaiting_their_settled_fn_resumes_bit_identically,
        a_damaged_or_mismatched_checkpoint_is_refused,
        gpu_killed_and_resumed_matches_its_own_uninterrupted_run,
        an_f32_checkpoint_resumes_on_either_f32_backend,
        a_refused_resume_changes_nothing_and_a_resume_keeps_its_cadence,
    ]);
}

/// The small model of tests/run_folder.rs loaded 20× faster per compressive step (as in
/// tests/gpu.rs), so that 1,000 compressive steps bring the onset and a band with well over a
/// thousand events.
const SCENE: &str = "[lattice]\nrows = 13\ncolumns = 48\n[seeds]\nshape = \"diamond\"\n\
    [walls]\nstep_y = 4.08e-8\nstep_x = 1.226e-8\n[loading]\ncompressive_steps = 1000\n\
    [output]\nframes_every = 0\n";
const TOTAL: u64 = 1000;

fn temp(name: &str) -> PathBuf {
    temp_with(name, SCENE)
}

/// A fresh folder holding `scene` as small.toml.
fn temp_with(name: &str, scene: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cbdem-checkpoint-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("small.toml"), scene).unwrap();
    d
}

/// The scene with its side walls held at 10 MPa by the servo (src/model/servo.rs), confined first
/// over 100 compressive steps, so that the checkpoint at 200 or later falls in the loading
/// after the ramp and the servo's path is replayed from the checkpoint's rows.
fn servo_scene() -> String {
    SCENE.replace(
        "[walls]\n",
        "[walls]\nservo = { sides = 10e6, confine_steps = 100, max_move = 5 }\nmoving = [\"bottom\", \"top\"]\n",
    )
}

fn setup() -> Setup {
    Setup::new(Scene::parse(SCENE, "small").unwrap(), false).unwrap()
}

fn cbdem(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_cbdem"));
    c.args(args).stdout(Stdio::null()).stderr(Stdio::piped());
    c
}

fn arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `cbdem run` of the scene into `dir/name` to the end, with `flags`.
fn run_whole(dir: &Path, name: &str, flags: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let scene = dir.join("small.toml");
    let mut args = vec![
        "run",
        arg(&scene),
        "--out",
        arg(&out),
        "--threads",
        "1",
        "--quiet",
    ];
    args.extend_from_slice(flags);
    let o = cbdem(&args).output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

/// The last compressive step in a streamed stress_strain.csv.
fn last_row(out: &Path) -> u64 {
    std::fs::read_to_string(out.join("stress_strain.csv"))
        .ok()
        .and_then(|t| {
            t.lines()
                .skip(1)
                .last()
                .and_then(|l| l.split(',').next()?.parse().ok())
        })
        .unwrap_or(0)
}

/// `cbdem run … --checkpoint-every 200` into `dir/name`, stopped with `signal` once a
/// checkpoint exists and the run has streamed 50 compressive steps past it; the checkpoint
/// left and the last streamed row.
fn run_stopped(
    dir: &Path,
    name: &str,
    flags: &[&str],
    signal: libc::c_int,
) -> (PathBuf, Checkpoint, u64) {
    let out = dir.join(name);
    let scene = dir.join("small.toml");
    let mut args = vec![
        "run",
        arg(&scene),
        "--out",
        arg(&out),
        "--threads",
        "1",
        "--quiet",
        "--checkpoint-every",
        "200",
    ];
    args.extend_from_slice(flags);
    let mut child = cbdem(&args).stderr(Stdio::null()).spawn().unwrap();
    let start = Instant::now();
    loop {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "no checkpoint and 50 more steps in 300 s"
        );
        if let Ok(c) = checkpoint::load(&out) {
            if last_row(&out) >= c.mark.cs + 50 {
                break;
            }
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was stopped"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    // SAFETY: sending a signal to our own child process.
    unsafe { libc::kill(child.id() as i32, signal) };
    let status = child.wait().unwrap();
    assert!(!status.success(), "a stopped run exits with an error");
    let c = checkpoint::load(&out).expect("the checkpoint is left");
    assert!(c.mark.cs < TOTAL && c.mark.total == TOTAL, "{:?}", c.mark);
    let last = last_row(&out);
    (out, c, last)
}

/// `cbdem run --resume out` with `flags`.
fn resume(out: &Path, flags: &[&str]) {
    let mut args = vec!["run", "--resume", arg(out), "--threads", "1", "--quiet"];
    args.extend_from_slice(flags);
    let o = cbdem(&args).output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// The CSVs of `b` are those of `a` byte for byte, and both runs are complete.
fn same_outputs(a: &Path, b: &Path) {
    for f in ["stress_strain.csv", "events.csv", "tip.csv"] {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(
            x == y,
            "{f} of the resumed run differs from the uninterrupted run's ({} and {} bytes)",
            y.len(),
            x.len()
        );
    }
    let (sa, sb) = (summary(a), summary(b));
    assert_eq!(sb["status"], "complete");
    for k in [
        "status",
        "compressive_steps",
        "time_steps",
        "compactions",
        "breaks_tension",
        "breaks_shear",
        "peak_sigma_yy",
        "onset_sigma_yy",
        "final_sigma_yy",
        "band",
    ] {
        assert_eq!(sa[k], sb[k], "summary.json {k}");
    }
    assert!(
        !b.join(checkpoint::FILE).exists(),
        "a complete run removes its checkpoint"
    );
}

/// Uninterrupted, and killed after a checkpoint then resumed, with the same `flags`.
fn killed_and_resumed(name: &str, flags: &[&str]) {
    killed_and_resumed_scene(name, SCENE, flags)
}

fn killed_and_resumed_scene(name: &str, scene: &str, flags: &[&str]) {
    let dir = temp_with(name, scene);
    let whole = run_whole(&dir, "whole", flags);
    let events = std::fs::read_to_string(whole.join("events.csv")).unwrap();
    assert!(events.lines().count() > 1000, "the run has its band");
    let (out, c, last) = run_stopped(&dir, "killed", flags, libc::SIGKILL);
    assert_eq!(summary(&out)["status"], "running");
    assert!(c.mark.cs % 200 == 0, "checkpoint at {}", c.mark.cs);
    assert!(last >= c.mark.cs, "streamed to {last}");
    eprintln!(
        "{name}: killed at compressive step {last}, checkpoint of step {} with {} events",
        c.mark.cs,
        c.events.len()
    );
    resume(&out, flags);
    same_outputs(&whole, &out);
}

fn cpu_f64_killed_and_resumed_matches_the_uninterrupted_run() -> Outcome {
    killed_and_resumed("f64", &[]);
    Ok(())
}

fn a_servo_run_killed_and_resumed_matches_the_uninterrupted_run() -> Outcome {
    killed_and_resumed_scene("servo", &servo_scene(), &[]);
    Ok(())
}

fn cpu_f32_killed_and_resumed_matches_the_uninterrupted_run() -> Outcome {
    killed_and_resumed("f32", &["--precision", "f32"]);
    // Resumed without --precision, the checkpoint's f32 is kept (checked by the same bytes).
    Ok(())
}

fn gpu_killed_and_resumed_matches_its_own_uninterrupted_run() -> Outcome {
    adapter()?;
    killed_and_resumed("gpu", &["--backend", "gpu"]);
    Ok(())
}

fn interrupted_with_sigint_and_resumed_matches_with_frames_and_movie() -> Outcome {
    // Frames are rendered on the adapter.
    adapter()?;
    let dir = temp("sigint");
    let flags = ["--frames-every", "100"];
    let whole = run_whole(&dir, "whole", &flags);
    let (out, c, last) = run_stopped(&dir, "interrupted", &flags, libc::SIGINT);
    assert_eq!(summary(&out)["status"], "interrupted");
    assert_eq!(
        c.mark.cs, last,
        "an interrupted run checkpoints its last compressive step"
    );
    resume(&out, &[]);
    same_outputs(&whole, &out);
    let list = |d: &Path, sub: &str| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d.join(sub))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    // One snapshot and one frame every 100 compressive steps, the same in both runs; those
    // before the checkpoint were drawn again into the resumed run's movie.
    let every: Vec<String> = (1..=TOTAL / 100)
        .map(|k| format!("{:06}", k * 100))
        .collect();
    for (sub, ext) in [("snapshots", "json"), ("frames", "png")] {
        let want: Vec<String> = every.iter().map(|s| format!("{s}.{ext}")).collect();
        assert_eq!(list(&whole, sub), want, "{sub}/ of the uninterrupted run");
        assert_eq!(list(&out, sub), want, "{sub}/ of the resumed run");
    }
    for name in &every {
        let json =
            |d: &Path| std::fs::read(d.join("snapshots").join(format!("{name}.json"))).unwrap();
        assert!(
            json(&whole) == json(&out),
            "snapshots/{name}.json of the resumed run differs from the uninterrupted run's"
        );
        let (a, b) = (frame_pixels(&whole, name), frame_pixels(&out, name));
        assert_eq!((a.0, a.1), (b.0, b.1), "frames/{name}.png size");
        let differ =
            a.2.chunks(3)
                .zip(b.2.chunks(3))
                .filter(|(p, q)| p != q)
                .count();
        assert!(
            differ == 0,
            "frames/{name}.png of the resumed run differs from the uninterrupted run's in {differ} pixels"
        );
    }
    let (movie, resumed) = (gif_frames(&whole), gif_frames(&out));
    assert_eq!(movie, every.len(), "band.gif of the uninterrupted run");
    assert_eq!(resumed, every.len(), "band.gif of the resumed run");
    assert!(
        std::fs::read(whole.join("band.gif")).unwrap()
            == std::fs::read(out.join("band.gif")).unwrap(),
        "band.gif differs"
    );
    Ok(())
}

fn a_refused_resume_changes_nothing_and_a_resume_keeps_its_cadence() -> Outcome {
    let dir = temp("refused-resume");
    let (out, c, _) = run_stopped(&dir, "stopped", &[], libc::SIGINT);
    assert_eq!(summary(&out)["status"], "interrupted");
    let files = [
        "summary.json",
        "resolved.toml",
        "stress_strain.csv",
        "events.csv",
    ];
    let bytes = |d: &Path| -> Vec<Vec<u8>> {
        let mut all: Vec<Vec<u8>> = files
            .iter()
            .map(|f| std::fs::read(d.join(f)).unwrap())
            .collect();
        all.push(std::fs::read(checkpoint::path(d)).unwrap());
        all
    };
    let before = bytes(&out);
    // An f64 checkpoint an f32 engine cannot take, and a disk too small: refused, and the
    // folder as it was, its `interrupted` summary byte for byte (it became a `failed` stub).
    let refused = |flags: &[&str], free: Option<&str>, why: &str| {
        let mut args = vec!["run", "--resume", arg(&out), "--threads", "1"];
        args.extend_from_slice(flags);
        let mut cmd = cbdem(&args);
        if let Some(f) = free {
            cmd.env(cbdem::output::disk::FREE_VAR, f);
        }
        let o = cmd.output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(why), "{flags:?}: {err}");
        // A resume cannot take --frames-every: the advice does not name it.
        assert!(!err.contains("--frames-every"), "{err}");
        assert!(bytes(&out) == before, "{flags:?} changed the folder");
    };
    // The cadence below needs room for one more checkpoint before the end.
    assert!(c.mark.cs + 200 < TOTAL, "{:?}", c.mark);
    refused(&["--precision", "f32"], None, "an f64 checkpoint");
    refused(&[], Some("1000"), "free space");
    // The run's --checkpoint-every 200 is recorded and kept: the resume checkpoints 200 steps
    // after the interrupted run's last (it fell back to about every 2 minutes, none in this
    // run's seconds).
    assert_eq!(
        cbdem::output::resolved::checkpoint_every(&out).unwrap(),
        Some(200)
    );
    let mut child = cbdem(&["run", "--resume", arg(&out), "--threads", "1", "--quiet"])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let next = loop {
        if let Ok(k) = checkpoint::load(&out) {
            if k.mark.cs > c.mark.cs {
                break k.mark.cs;
            }
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the resume ended without checkpointing 200 steps on"
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    // SAFETY: sending a signal to our own child process.
    unsafe { libc::kill(child.id() as i32, libc::SIGKILL) };
    child.wait().unwrap();
    assert_eq!(next, c.mark.cs + 200, "the resume's first checkpoint");
    // The checkpoint as another build would have written it, resumed with
    // --resume-any-version: the folder names both builds, not only the current one.
    let ours = cbdem::base::provenance::build();
    let other = ours.replacen("cbdem ", "cbdem~", 1);
    let mut b = std::fs::read(checkpoint::path(&out)).unwrap();
    let at = b
        .windows(ours.len())
        .position(|w| w == ours.as_bytes())
        .unwrap();
    b[at..at + ours.len()].copy_from_slice(other.as_bytes());
    let body = b.len() - 8;
    let sum = b[..body].iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &x| {
        (h ^ x as u64).wrapping_mul(0x0000_0100_0000_01b3)
    });
    b[body..].copy_from_slice(&sum.to_le_bytes());
    std::fs::write(checkpoint::path(&out), &b).unwrap();
    assert_eq!(checkpoint::load(&out).unwrap().build, other);
    resume(&out, &["--resume-any-version"]);
    let s = summary(&out);
    let under = format!("cpu f64 ×1 thread under {other} → cpu f64 ×1 thread");
    assert_eq!(s["status"], "complete");
    assert_eq!(s["backend"], under.as_str());
    let resolved = std::fs::read_to_string(out.join("resolved.toml")).unwrap();
    assert!(resolved.contains(&under), "{resolved}");
    Ok(())
}

/// The frame `frames/NAME.png` of a run: width, height and RGB pixels.
fn frame_pixels(out: &Path, name: &str) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(out.join("frames").join(format!("{name}.png"))).unwrap();
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// The number of frames in a run's band.gif.
fn gif_frames(out: &Path) -> usize {
    let file = std::fs::File::open(out.join("band.gif")).unwrap();
    let mut decoder = gif::DecodeOptions::new()
        .read_info(std::io::BufReader::new(file))
        .unwrap();
    let mut n = 0;
    while decoder.read_next_frame().unwrap().is_some() {
        n += 1;
    }
    n
}

/// Runs the scene through the library with checkpoints handed to `keep`, which says whether
/// to keep one; the run's output and the first checkpoint kept, as bytes.
fn run_keeping(
    setup: &Setup,
    engine: &mut dyn Engine,
    resume: Option<Resume>,
    every: CheckpointEvery,
    keep: &mut dyn FnMut(&Checkpointed<'_>) -> bool,
) -> (Loaded, Option<Vec<u8>>) {
    struct Keep<'a> {
        scene: String,
        backend: String,
        keep: &'a mut dyn FnMut(&Checkpointed<'_>) -> bool,
        kept: Option<Vec<u8>>,
    }
    impl Hooks for Keep<'_> {
        fn on_checkpoint(&mut self, c: Checkpointed<'_>) -> cbdem::Result<()> {
            if self.kept.is_none() && (self.keep)(&c) {
                self.kept = Some(
                    to_bytes(Parts {
                        scene: &self.scene,
                        backend: &self.backend,
                        history: std::slice::from_ref(&self.backend),
                        mark: c.mark,
                        state: c.state,
                        rows: c.rows,
                        events: c.events,
                    })
                    .unwrap(),
                );
            }
            Ok(())
        }
    }
    let mut hooks = Keep {
        scene: toml::to_string(&setup.scene).unwrap(),
        backend: engine.describe(),
        keep,
        kept: None,
    };
    let plan = Plan {
        checkpoint_every: every,
        ..Plan::new(TOTAL)
    };
    let out = drive(setup, engine, &plan, resume, &mut hooks).unwrap();
    (out, hooks.kept)
}

fn resume_of(c: &Checkpoint) -> Resume {
    Resume {
        mark: c.mark,
        rows: c.rows.clone(),
        events: c.events.clone(),
    }
}

/// Every float of the rows and events, as bits (NaN payloads included).
fn bits(rows: &[Row], events: &[Event]) -> Vec<u64> {
    let mut v = Vec::new();
    for r in rows {
        v.extend([r.eps_yy, r.eps_xx, r.sigma_yy, r.sigma_xx, r.kinetic].map(f64::to_bits));
        v.extend([
            r.compressive_step,
            r.compacted as u64,
            r.compactions,
            r.broken_bonds as u64,
        ]);
    }
    for e in events {
        v.extend([e.fn_, e.fs, e.sigma_yy, e.runner_r, e.settled_fn].map(f64::to_bits));
        v.extend([
            e.step,
            e.index as u64,
            e.number as u64,
            e.trigger as u64,
            e.runner as u64,
            e.wall.map_or(9, |w| w as u64),
            e.kind as u64,
        ]);
    }
    v
}

fn a_checkpoint_with_events_awaiting_their_settled_fn_resumes_bit_identically() -> Outcome {
    let setup = setup();
    let plain =
        cbdem::run::folder::run(&setup, &mut CpuEngine::<f64>::new(&setup, 1), TOTAL).unwrap();
    // A checkpoint after every compressive step; kept: the first whose step compacted an
    // element through a bond, so the settled Fn of that event is still to be read.
    let (whole, kept) = run_keeping(
        &setup,
        &mut CpuEngine::<f64>::new(&setup, 1),
        None,
        CheckpointEvery::Steps(1),
        &mut |c| {
            c.mark.cs > 100
                && c.events[c.mark.pending_from..]
                    .iter()
                    .any(|e| e.kind == EventKind::Compaction && Event::bond_of(e.trigger).is_some())
        },
    );
    assert_eq!(
        bits(&plain.rows, &plain.events),
        bits(&whole.rows, &whole.events),
        "checkpointing changed the run"
    );
    let c = checkpoint::from_bytes(&kept.expect("a step with a compaction")).unwrap();
    assert!(c.events[c.mark.pending_from..]
        .iter()
        .all(|e| e.settled_fn.is_nan()));
    let mut engine = CpuEngine::<f64>::new(&setup, 1);
    engine
        .restore(&setup, c.mark.cs, c.mark.time_steps, &c.state)
        .unwrap();
    let (resumed, _) = run_keeping(
        &setup,
        &mut engine,
        Some(resume_of(&c)),
        CheckpointEvery::Never,
        &mut |_| false,
    );
    eprintln!(
        "resumed after compressive step {} with {} events awaiting their settled Fn",
        c.mark.cs,
        c.events.len() - c.mark.pending_from
    );
    assert_eq!(
        bits(&whole.rows, &whole.events),
        bits(&resumed.rows, &resumed.events),
        "the resumed run differs"
    );
    let every = setup.scene.output.every;
    assert_eq!(
        stress_strain::csv(&whole.rows, every),
        stress_strain::csv(&resumed.rows, every)
    );
    assert_eq!(events::csv(&whole.events), events::csv(&resumed.events));
    Ok(())
}

fn a_damaged_or_mismatched_checkpoint_is_refused() -> Outcome {
    let setup = setup();
    let short = 150;
    let mut engine = CpuEngine::<f64>::new(&setup, 1);
    let mut events = Vec::new();
    for cs in 1..=short {
        engine.compressive_step(&setup, cs, &mut events).unwrap();
    }
    let rows: Vec<Row> = (1..=short)
        .map(|cs| cbdem::model::measure::measure(&setup, &engine.state, cs))
        .collect();
    let (state, time_steps) = engine.saved_state().unwrap().unwrap();
    assert_eq!(time_steps, setup.time_steps(short));
    let mark = checkpoint::Mark {
        total: TOTAL,
        cs: short,
        time_steps: setup.time_steps(short),
        pending_from: events.len(),
        frames_every: 0,
        work: 1.5,
        wall_seconds: 2.0,
        frame_seconds: 0.0,
    };
    let bytes = to_bytes(Parts {
        scene: "s",
        backend: "cpu f64",
        history: &["gpu f32".to_string(), "cpu f64".to_string()],
        mark: &mark,
        state: &state,
        rows: &rows,
        events: &events,
    })
    .unwrap();
    let c = checkpoint::from_bytes(&bytes).unwrap();
    assert!(c.state == state && c.mark == mark && c.rows == rows);
    assert_eq!(c.history, ["gpu f32", "cpu f64"]);
    assert_eq!(c.build, cbdem::base::provenance::build());
    // Another build's checkpoint is refused unless the user says otherwise.
    let other = checkpoint::Checkpoint {
        build: "cbdem 0.0.9 (0123456789ab)".into(),
        ..c.clone()
    };
    let e = checkpoint::check_build(&other, false)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("cbdem 0.0.9") && e.contains("--resume-any-version"),
        "{e}"
    );
    checkpoint::check_build(&other, true).unwrap();
    checkpoint::check_build(&c, false).unwrap();
    let refused = |b: &[u8], why: &str| {
        let e = checkpoint::from_bytes(b).unwrap_err().to_string();
        assert!(e.contains(why), "{e}");
    };
    let mut b = bytes.clone();
    b[bytes.len() / 2] ^= 1;
    refused(&b, "checksum");
    let mut b = bytes.clone();
    b[8] = 9;
    refused(&b, "version 9");
    refused(&bytes[..bytes.len() - 100], "checksum");
    refused(b"PNG\r\n\x1a\n0000000000000000", "not a cbdem checkpoint");
    // f64 resumes on the CPU in f64 only.
    let e = CpuEngine::<f32>::new(&setup, 1)
        .restore(&setup, short, mark.time_steps, &c.state)
        .unwrap_err()
        .to_string();
    assert!(e.contains("f64") && e.contains("cpu f32"), "{e}");
    // Another lattice's state.
    let other = Setup::new(
        Scene::parse(&SCENE.replace("columns = 48", "columns = 40"), "other").unwrap(),
        false,
    )
    .unwrap();
    let e = CpuEngine::<f64>::new(&other, 1)
        .restore(&other, short, mark.time_steps, &c.state)
        .unwrap_err()
        .to_string();
    assert!(e.contains("elements"), "{e}");
    // A folder holding a checkpoint is another run's; a finished run has none to resume.
    let dir = temp("refused");
    let out = run_whole(&dir, "done", &["--checkpoint-every", "100"]);
    assert!(!out.join(checkpoint::FILE).exists());
    let o = cbdem(&["run", "--resume", arg(&out)]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("holds no checkpoint.bin"),
        "{err}"
    );
    std::fs::create_dir_all(dir.join("only")).unwrap();
    std::fs::write(dir.join("only").join(checkpoint::FILE), &bytes).unwrap();
    let lock = cbdem::output::lock::FolderLock::take(&dir.join("only")).unwrap();
    let e = cbdem::output::folder::claim(&lock, false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("checkpoint.bin"), "{e}");
    Ok(())
}

fn an_f32_checkpoint_resumes_on_either_f32_backend() -> Outcome {
    let setup = setup();
    let at200 = |c: &Checkpointed<'_>| c.mark.cs == 200;
    let relative = |a: f64, b: f64| (a - b).abs() / a.abs().max(b.abs());
    // CPU f32 → GPU, and GPU → CPU f32: each resumed run completes, keeps the checkpoint's
    // history, and its first step after the checkpoint is close to the writer's own.
    let (cpu, cpu_kept) = run_keeping(
        &setup,
        &mut CpuEngine::<f32>::new(&setup, 1),
        None,
        CheckpointEvery::Steps(200),
        &mut |c| at200(c),
    );
    let mut g = gpu(&setup)?;
    let (gpu_whole, gpu_kept) = run_keeping(
        &setup,
        &mut g,
        None,
        CheckpointEvery::Steps(200),
        &mut |c| at200(c),
    );
    for (writer, kept, mut engine) in [
        (&cpu, cpu_kept, Box::new(gpu(&setup)?) as Box<dyn Engine>),
        (
            &gpu_whole,
            gpu_kept,
            Box::new(CpuEngine::<f32>::new(&setup, 1)) as Box<dyn Engine>,
        ),
    ] {
        let c = checkpoint::from_bytes(&kept.expect("a checkpoint at 200")).unwrap();
        assert_eq!(c.state.precision(), "f32");
        engine
            .restore(&setup, c.mark.cs, c.mark.time_steps, &c.state)
            .unwrap();
        let (out, _) = run_keeping(
            &setup,
            engine.as_mut(),
            Some(resume_of(&c)),
            CheckpointEvery::Never,
            &mut |_| false,
        );
        assert!(
            out.stopped.is_none() && !out.interrupted,
            "{}: not complete",
            engine.describe()
        );
        assert_eq!(out.rows.len() as u64, TOTAL);
        assert_eq!(bits(&out.rows[..200], &[]), bits(&writer.rows[..200], &[]));
        let (a, b) = (out.rows[200].sigma_yy, writer.rows[200].sigma_yy);
        assert!(
            relative(a, b) < 1e-3,
            "{} from a {} checkpoint: σyy {a} after it, the writer {b}",
            engine.describe(),
            c.backend
        );
    }
    // f64 does not resume on the GPU.
    let mut f64_engine = CpuEngine::<f64>::new(&setup, 1);
    let mut events = Vec::new();
    f64_engine.compressive_step(&setup, 1, &mut events).unwrap();
    let (st, _) = f64_engine.saved_state().unwrap().unwrap();
    let e = gpu(&setup)?
        .restore(&setup, 1, setup.time_steps(1), &st)
        .unwrap_err()
        .to_string();
    assert!(e.contains("f64"), "{e}");
    Ok(())
}

/// The checkpoint as bytes, as [`checkpoint::encode`] writes it to a file.
fn to_bytes(p: Parts<'_>) -> cbdem::Result<Vec<u8>> {
    let mut v = Vec::new();
    checkpoint::encode(&mut v, p)?;
    Ok(v)
}
