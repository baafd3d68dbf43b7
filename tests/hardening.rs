//! Issue 10 (hardening): inputs that used to panic, hang or run out of memory now end in a clear
//! error naming the field, flag or file concerned — memory and step-count bounds, the
//! convergence study's degenerate inputs, the lab on tiny lattices, error labels of snapshots
//! and run folders, and adapters named by backend.

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use cbdem::base::device::{self as context, pick_adapter, GpuContext};
use cbdem::base::error::Error;
use cbdem::model::lattice::Lattice;
use cbdem::model::setup::{self, MemoryEstimate, Setup};
use cbdem::model::snapshot::Snapshot;
use cbdem::reports::sweep_report;
use cbdem::scene::Scene;
use cbdem::studies::{convergence, lab};

const GB: u64 = 1_000_000_000;

fn scene(rows: usize, columns: usize, steps: u64) -> Scene {
    Scene::parse(
        &format!("[lattice]\nrows = {rows}\ncolumns = {columns}\n[loading]\ncompressive_steps = {steps}\n"),
        "hard",
    )
    .unwrap()
}

/// A fresh folder for one test.
fn folder(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cbdem-hardening-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the CLI with `args`; a run past `limit` is killed and fails the test as a hang.
/// Returns the exit code and stderr.
fn cli(args: &[&str], limit: Duration) -> (Option<i32>, String) {
    cli_env(args, limit, &[])
}

/// [`cli`] with `env` set for the child.
fn cli_env(args: &[&str], limit: Duration, env: &[(&str, String)]) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_cbdem"))
        .args(args)
        .envs(env.iter().map(|(k, v)| (k, v)))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let out = child.wait_with_output().unwrap();
            return (
                status.code(),
                String::from_utf8_lossy(&out.stderr).into_owned(),
            );
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("cbdem {args:?} ran past {limit:?}: a hang");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

// ---- 1. memory ----

#[test]
fn element_and_bond_counts_are_known_before_the_lattice_is_built() {
    for (r, c) in [
        (1, 2),
        (1, 5),
        (2, 2),
        (3, 4),
        (4, 6),
        (13, 48),
        (27, 96),
        (8, 3),
    ] {
        let lat = Lattice::build(r, c, 1e-3);
        assert_eq!(
            MemoryEstimate::counts(r as u64, c as u64),
            (lat.len() as u64, lat.bonds.len() as u64),
            "{r} × {c}"
        );
    }
}

#[test]
fn the_estimate_follows_the_state_structs_and_the_rows() {
    let small = MemoryEstimate::of(&scene(13, 48, 10));
    let (elements, bonds) = (small.elements, small.bonds);
    // At least the copies of the state the run keeps, and one row per compressive step.
    let state = setup::STATE_COPIES
        * (elements
            * (std::mem::size_of::<cbdem::model::state::Kin<f64>>()
                + std::mem::size_of::<cbdem::model::state::StepContacts<f64>>()
                + std::mem::size_of::<cbdem::model::state::ElemFlags>()) as u64
            + bonds * (std::mem::size_of::<cbdem::model::state::BondForce<f64>>() + 4) as u64);
    assert!(small.lattice_bytes > state, "{small:?}");
    assert!(small.rows_bytes >= 10 * std::mem::size_of::<cbdem::model::measure::Row>() as u64);
    // The documented maximum of 5e7 elements needs tens of GB.
    let max = MemoryEstimate::of(&scene(5000, 10_000, 10));
    println!("5e7 elements: {:.1} GB", max.total() as f64 / 1e9);
    assert!(max.total() > 50 * GB && max.total() < 120 * GB, "{max:?}");
    // Known memory well above it accepts the scene; unknown memory skips the check.
    assert!(max.check(Some(1000 * GB)).is_ok());
    assert!(max.check(None).is_ok());
    // A scene changed after parsing may be beyond any count: the estimate saturates.
    assert_eq!(
        MemoryEstimate::counts(u64::MAX, u64::MAX),
        (u64::MAX, u64::MAX)
    );
}

#[test]
fn a_lattice_beyond_the_memory_available_is_refused_with_both_numbers() {
    let s = scene(5000, 10_000, 10);
    let est = MemoryEstimate::of(&s);
    let e = est.check(Some(16 * GB)).unwrap_err();
    let msg = e.to_string();
    println!("{msg}");
    assert!(matches!(e, Error::Memory { .. }), "{e}");
    for part in [
        "`lattice.rows`",
        "`lattice.columns`",
        &format!("= {} elements", est.elements),
        "16.0 GB is available",
        "(the memory available)",
        "lower `lattice.rows` or `lattice.columns`",
    ] {
        assert!(msg.contains(part), "no {part:?} in: {msg}");
    }
    assert!(
        msg.contains(&format!("{}", cbdem::base::error::Bytes(est.total()))),
        "{msg}"
    );
    // Read from the machine, the refusal names where the number came from.
    let e = est
        .check_against(Some(setup::Available {
            bytes: 16 * GB,
            from: "MemAvailable in /proc/meminfo",
        }))
        .unwrap_err()
        .to_string();
    assert!(e.contains("(MemAvailable in /proc/meminfo)"), "{e}");
    // Through the command line, under a memory limit below the estimate (a cgroup's, stood in
    // for by CBDEM_MEMORY_LIMIT, so this runs on any machine): refused at once, before the
    // lattice (gigabytes) is built.
    let dir = folder("memory");
    let path = dir.join("big.toml");
    std::fs::write(
        &path,
        "[lattice]\nrows = 5000\ncolumns = 10000\n[loading]\ncompressive_steps = 10\n",
    )
    .unwrap();
    let t = Instant::now();
    let (code, err) = cli_env(
        &["check", path.to_str().unwrap()],
        Duration::from_secs(20),
        &[(setup::MEMORY_LIMIT_VAR, (16 * GB).to_string())],
    );
    std::fs::remove_dir_all(&dir).ok();
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("`lattice.rows`")
            && err.contains("the cgroup's memory limit less its usage")
            && !err.contains("panicked"),
        "{err}"
    );
}

#[test]
fn mem_available_is_read_in_bytes() {
    let text =
        "MemTotal:       24683588 kB\nMemFree:         1000 kB\nMemAvailable:   24104400 kB\n";
    assert_eq!(setup::parse_mem_available(text), Some(24104400 * 1024));
    assert_eq!(setup::parse_mem_available("MemTotal: 5 kB\n"), None);
    assert_eq!(setup::parse_mem_available("MemAvailable: lots\n"), None);
    if cfg!(target_os = "linux") {
        assert!(setup::available_memory().is_some_and(|b| b > 0));
    }
}

// ---- 2. step counts ----

#[test]
fn a_run_of_more_than_1e10_time_steps_is_refused_by_name() {
    let text = "[lattice]\nrows = 13\ncolumns = 48\n[loading]\ncompressive_steps = 4294967295\n";
    let e = Scene::parse(text, "long").unwrap_err();
    let msg = e.to_string();
    println!("{msg}");
    assert!(matches!(e, Error::Invalid { .. }), "{e}");
    assert!(
        msg.contains("`loading.compressive_steps`") && msg.contains("1e10 time steps"),
        "{msg}"
    );
    // Exactly 1e10 parses; its 2e8 rows are then the memory estimate's business.
    let s = Scene::parse(
        "[lattice]\nrows = 13\ncolumns = 48\n[loading]\ncompressive_steps = 200000000\n",
        "at_limit",
    )
    .unwrap();
    let e = MemoryEstimate::of(&s).check(Some(8 * GB)).unwrap_err();
    assert!(
        e.to_string().contains("lower `loading.compressive_steps`"),
        "{e}"
    );
    // A scene changed after parsing is checked again in Setup::new, before any allocation.
    let mut s = scene(13, 48, 10);
    s.loading.compressive_steps = u64::MAX / 2;
    let e = Setup::new(s, false).unwrap_err();
    assert!(e.to_string().contains("`loading.compressive_steps`"), "{e}");
    // And the CLI says so, without a panic.
    let dir = folder("steps");
    let path = dir.join("long.toml");
    std::fs::write(&path, text).unwrap();
    let (code, err) = cli(&["check", path.to_str().unwrap()], Duration::from_secs(20));
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("loading.compressive_steps") && !err.contains("panicked"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

// ---- 3. convergence ----

fn conv_run(label: &str, wall_s: f64, err: f64) -> convergence::ConvRun {
    convergence::ConvRun {
        label: label.into(),
        series: "CPU f64 dt series".into(),
        dt: 4e-8,
        substeps: 50,
        wall_s,
        sigma_l2_elastic: err,
        sigma_l2: err,
        rms_u: err,
        first_regular: Some(12),
        first_regular_error: Some(-1),
        overlap: 1.0,
        asymmetry: 0.0,
    }
}

#[test]
fn convergence_refuses_zero_steps_by_flag() {
    let e = convergence::study(&scene(13, 48, 10), 0, false, &cbdem::base::observe::Silent)
        .unwrap_err();
    assert!(matches!(e, Error::Flag { .. }), "{e}");
    assert!(e.to_string().contains("`--steps` = 0"), "{e}");
    let dir = folder("conv-steps");
    let path = dir.join("s.toml");
    std::fs::write(
        &path,
        "[lattice]\nrows = 13\ncolumns = 48\n[loading]\ncompressive_steps = 10\n",
    )
    .unwrap();
    let out = dir.join("out");
    let (code, err) = cli(
        &[
            "convergence",
            path.to_str().unwrap(),
            "--steps",
            "0",
            "--no-gpu",
            "--out",
            out.to_str().unwrap(),
        ],
        Duration::from_secs(30),
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("--steps") && !err.contains("panicked"),
        "{err}"
    );
    assert!(!out.join("convergence.csv").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_convergence_table_round_trips() {
    let runs = vec![
        conv_run("cpu f64 dt×0.25 (reference)", 1.5, 0.0),
        conv_run("cpu f64 dt×1", 0.4, 3.2e-4),
        conv_run("cpu f64 dt×2", 0.2, 1.3e-3),
    ];
    let dir = folder("conv-ok");
    let path = dir.join("convergence.csv");
    std::fs::write(&path, convergence::csv(&runs)).unwrap();
    let back = convergence::read_csv(&path).unwrap();
    assert_eq!(convergence::csv(&back), convergence::csv(&runs));
    convergence::plot(&dir.join("error_vs_time.png"), "ok", &back).unwrap();
    assert!(dir.join("error_vs_time.png").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn degenerate_convergence_data_is_refused_not_plotted() {
    let dir = folder("conv-degenerate");
    // Nothing positive, one point, equal values: no log extent on an axis.
    for runs in [
        vec![],
        vec![conv_run("a", 0.0, 0.0)],
        vec![conv_run("a", 0.5, 1e-3)],
        vec![conv_run("a", 0.5, 1e-3), conv_run("b", 0.5, 1e-3)],
        vec![conv_run("a", 0.5, 1e-3), conv_run("b", 0.7, 1e-3)],
    ] {
        let t = Instant::now();
        let e = convergence::plot(&dir.join("p.png"), "degenerate", &runs).unwrap_err();
        assert!(t.elapsed() < Duration::from_secs(5));
        let msg = e.to_string();
        assert!(msg.contains("p.png") && msg.contains("log"), "{msg}");
    }
    assert!(!dir.join("p.png").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn report_only_refuses_a_degenerate_or_malformed_table_and_leaves_it_untouched() {
    let dir = folder("conv-report");
    let scene_path = dir.join("s.toml");
    std::fs::write(
        &scene_path,
        "[lattice]\nrows = 13\ncolumns = 48\n[loading]\ncompressive_steps = 10\n",
    )
    .unwrap();
    let header = convergence::csv(&[]);
    let good = convergence::csv(&[
        conv_run("cpu f64 dt×1", 0.4, 3.2e-4),
        conv_run("cpu f64 dt×2", 0.2, 1.3e-3),
    ]);
    let cases = [
        ("header only", header.clone(), "no runs"),
        (
            "one all-zero row",
            convergence::csv(&[conv_run("reference", 0.0, 0.0)]),
            "log",
        ),
        (
            "equal values",
            convergence::csv(&[conv_run("a", 0.5, 1e-3), conv_run("b", 0.5, 1e-3)]),
            "log",
        ),
        (
            "a short line",
            format!("{good}cpu f32 dt×1,CPU f32 dt series,4e-8,50\n"),
            "line 4 has 4 field(s)",
        ),
        (
            "a bad number",
            good.replace("0.400", "fast"),
            "line 2: wall_s",
        ),
        ("another file", "a,b,c\n1,2,3\n".to_string(), "line 1"),
        ("empty", String::new(), "empty"),
    ];
    for (what, text, hint) in cases {
        let out = dir.join(what.replace(' ', "_"));
        std::fs::create_dir_all(&out).unwrap();
        let csv = out.join("convergence.csv");
        std::fs::write(&csv, &text).unwrap();
        let e = convergence::read_csv(&csv).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("convergence table") && msg.contains(csv.to_str().unwrap()),
            "{what}: {msg}"
        );
        assert!(msg.contains(hint), "{what}: no {hint:?} in {msg}");
        let (code, err) = cli(
            &[
                "convergence",
                scene_path.to_str().unwrap(),
                "--report-only",
                "--out",
                out.to_str().unwrap(),
            ],
            Duration::from_secs(30),
        );
        assert_eq!(code, Some(1), "{what}: {err}");
        assert!(
            err.contains("convergence table") && !err.contains("panicked"),
            "{what}: {err}"
        );
        assert_eq!(
            std::fs::read_to_string(&csv).unwrap(),
            text,
            "{what}: the table was overwritten"
        );
        assert!(!out.join("error_vs_time.png").exists(), "{what}");
    }
    let missing = convergence::read_csv(&dir.join("none.csv")).unwrap_err();
    assert!(
        missing
            .to_string()
            .starts_with("cannot read convergence table"),
        "{missing}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

// ---- 4. lab ----

#[test]
fn the_lab_refuses_lattices_too_small_for_its_tests() {
    for (rows, columns, field) in [
        (1, 2, "lattice.rows"),
        (3, 48, "lattice.rows"),
        (4, 5, "lattice.columns"),
        (13, 2, "lattice.columns"),
    ] {
        let t = Instant::now();
        let e = lab::run(&scene(rows, columns, 1)).unwrap_err();
        assert!(t.elapsed() < Duration::from_secs(1));
        let msg = e.to_string();
        assert!(
            matches!(&e, Error::Invalid { field: f, .. } if f == field),
            "{rows} × {columns}: {msg}"
        );
        assert!(
            msg.contains(&format!("`{field}`"))
                && msg.contains("at least 4 rows and 6 columns")
                && msg.contains(&format!("{rows} × {columns}")),
            "{msg}"
        );
    }
    let dir = folder("lab");
    let path = dir.join("tiny.toml");
    std::fs::write(
        &path,
        "[lattice]\nrows = 1\ncolumns = 2\n[loading]\ncompressive_steps = 1\n",
    )
    .unwrap();
    let (code, err) = cli(
        &[
            "lab",
            path.to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
        ],
        Duration::from_secs(20),
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("lattice.rows") && !err.contains("panicked"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

// ---- 5. error labels ----

#[test]
fn snapshot_errors_name_a_snapshot() {
    let dir = folder("snap");
    let e = Snapshot::load(&dir.join("000010.json")).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, Error::Read { .. }), "{msg}");
    assert!(
        msg.starts_with("cannot read snapshot ") && msg.contains("000010.json"),
        "{msg}"
    );
    assert!(!msg.contains("scene file"), "{msg}");
    let bad = dir.join("000020.json");
    std::fs::write(&bad, "{\"scene\": 3").unwrap();
    let e = Snapshot::load(&bad).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, Error::Json { .. }), "{msg}");
    assert!(
        msg.starts_with("snapshot ")
            && msg.contains("000020.json")
            && msg.contains("not a cbdem snapshot"),
        "{msg}"
    );
    assert!(!msg.contains("scene file"), "{msg}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A run folder holding a resolved.toml of `scene`.
fn run_folder(name: &str, s: &Scene) -> PathBuf {
    let dir = folder(name);
    let mut t = toml::Table::new();
    t.insert("scene".into(), toml::Value::try_from(s).unwrap());
    std::fs::write(dir.join("resolved.toml"), toml::to_string(&t).unwrap()).unwrap();
    dir
}

#[test]
fn run_folder_errors_name_a_run_folder_file() {
    let empty = folder("run-empty");
    let msg = sweep_report::facts(&empty).err().unwrap().to_string();
    assert!(
        msg.starts_with("cannot read run folder file ") && msg.contains("resolved.toml"),
        "{msg}"
    );
    std::fs::write(empty.join("resolved.toml"), "[scene\n").unwrap();
    let msg = cbdem::output::resolved::setup_of(&empty)
        .err()
        .unwrap()
        .to_string();
    assert!(
        msg.starts_with("run folder file ") && msg.contains("not valid TOML"),
        "{msg}"
    );
    std::fs::write(empty.join("resolved.toml"), "[other]\nx = 1\n").unwrap();
    let msg = cbdem::output::resolved::setup_of(&empty)
        .err()
        .unwrap()
        .to_string();
    // A table no scene has: the file is read as a scene of the current layout, and refused.
    assert!(
        msg.starts_with("run folder file ") && msg.contains("unknown field `other`"),
        "{msg}"
    );
    std::fs::remove_dir_all(&empty).ok();

    let dir = run_folder("run-json", &scene(5, 6, 2));
    assert!(cbdem::output::resolved::setup_of(&dir).is_ok());
    std::fs::write(dir.join("summary.json"), "{\"scene\": ").unwrap();
    let e = sweep_report::facts(&dir).err().unwrap();
    let msg = e.to_string();
    assert!(matches!(e, Error::Json { .. }), "{msg}");
    assert!(
        msg.starts_with("run folder file ")
            && msg.contains("summary.json")
            && msg.contains("not valid JSON"),
        "{msg}"
    );
    std::fs::write(dir.join("summary.json"), "{}").unwrap();
    let msg = sweep_report::facts(&dir).err().unwrap().to_string();
    assert!(
        msg.starts_with("cannot read run folder file ") && msg.contains("snapshots"),
        "{msg}"
    );
    std::fs::create_dir_all(dir.join("snapshots")).unwrap();
    let msg = cbdem::output::snapshots::last(&dir)
        .err()
        .unwrap()
        .to_string();
    assert!(
        msg.starts_with("run folder ") && msg.contains("holds no snapshots"),
        "{msg}"
    );
    std::fs::write(dir.join("snapshots").join("000002.json"), "[]").unwrap();
    let msg = sweep_report::facts(&dir).err().unwrap().to_string();
    assert!(
        msg.starts_with("snapshot ") && msg.contains("000002.json"),
        "{msg}"
    );
    assert!(!msg.contains("scene file"), "{msg}");
    std::fs::remove_dir_all(&dir).ok();
}

// ---- 6. adapters ----

#[test]
fn adapters_are_picked_by_backend_name_or_both() {
    use wgpu::Backend::{Gl, Vulkan};
    let name = "llvmpipe (LLVM 15.0.6, 256 bits)".to_string();
    let both = vec![(name.clone(), Vulkan), (name.clone(), Gl)];
    for (wanted, k) in [
        ("gl", 1),
        ("GL", 1),
        ("opengl", 1),
        ("vulkan", 0),
        ("Vulkan", 0),
        ("vk", 0),
        ("gl:llvmpipe", 1),
        ("GL:LLVMpipe", 1),
        ("vulkan:llvmpipe", 0),
        ("gl:", 1),
        ("llvmpipe", 0),
        ("LLVM 15", 0),
    ] {
        assert_eq!(pick_adapter(wanted, &both), Ok(k), "{wanted}");
    }
    let e = pick_adapter("gl:nvidia", &both).unwrap_err();
    assert!(
        e.contains("gl:nvidia")
            && e.contains("vulkan:llvmpipe (LLVM 15.0.6, 256 bits)")
            && e.contains("gl:llvmpipe (LLVM 15.0.6, 256 bits)"),
        "{e}"
    );
    let e = pick_adapter("metal", &both).unwrap_err();
    assert!(
        e.contains("backend metal") && e.contains("vulkan:llvmpipe"),
        "{e}"
    );
    // A prefix that is no backend is part of the name.
    let odd = vec![("Device 00:02".to_string(), Vulkan)];
    assert_eq!(pick_adapter("00:02", &odd), Ok(0));
    assert!(pick_adapter("x", &[])
        .unwrap_err()
        .contains("adapters: none"));
}

#[test]
fn the_gl_and_vulkan_adapters_here_are_told_apart() {
    let all = context::adapters();
    for (info, _, _) in &all {
        println!("{}", context::adapter_label(&info.name, info.backend));
    }
    let has = |b| all.iter().any(|(i, _, _)| i.backend == b);
    if !(has(wgpu::Backend::Gl) && has(wgpu::Backend::Vulkan)) {
        println!("skipped: this machine lacks a GL or a Vulkan adapter");
        return;
    }
    for (wanted, backend) in [
        ("gl", wgpu::Backend::Gl),
        ("vulkan", wgpu::Backend::Vulkan),
        ("gl:llvmpipe", wgpu::Backend::Gl),
        ("Vulkan:LLVMPIPE", wgpu::Backend::Vulkan),
    ] {
        let ctx = GpuContext::new(Some(wanted)).unwrap_or_else(|e| panic!("{wanted}: {e}"));
        assert_eq!(ctx.info.backend, backend, "{wanted}: {}", ctx.describe());
    }
    let e = GpuContext::new(Some("no-such-adapter-xyz")).err().unwrap();
    let msg = e.to_string();
    assert!(
        msg.contains("no-such-adapter-xyz") && msg.contains("vulkan:") && msg.contains("gl:"),
        "{msg}"
    );
}
