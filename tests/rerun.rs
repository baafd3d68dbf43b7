//! A run folder's resolved.toml is itself a scene: `cbdem check` accepts it, it records the
//! options the run was given on the command line, and `cbdem run` of it runs the same run
//! again, byte for byte; summary.json and resolved.toml say what ran it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SCENE: &str =
    "name = \"rerun\"\n[lattice]\nrows = 9\ncolumns = 12\n[seeds]\nshape = \"diamond\"\n\
    [walls]\nstep_y = 4.08e-8\nstep_x = 1.226e-8\n[loading]\ncompressive_steps = 400\n";

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cbdem-rerun-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn cbdem(args: &[&str]) -> Output {
    let o = Command::new(env!("CARGO_BIN_EXE_cbdem"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "cbdem {args:?}: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// resolved.toml's text up to its `[provenance]`: the scene as it ran.
fn scene_part(dir: &Path) -> String {
    let t = std::fs::read_to_string(dir.join("resolved.toml")).unwrap();
    t[..t.find("\n[provenance]\n").expect("a [provenance] table")].to_string()
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&read(&dir.join("summary.json"))).unwrap()
}

fn provenance(dir: &Path) -> toml::Table {
    let t: toml::Table = std::fs::read_to_string(dir.join("resolved.toml"))
        .unwrap()
        .parse()
        .unwrap();
    t["provenance"].as_table().unwrap().clone()
}

/// "2026-12-14T09:30:05Z", and no more than a day from the clock of this test.
fn assert_utc_now(date: &str) {
    let b = date.as_bytes();
    let shape = date.len() == 20
        && date.ends_with('Z')
        && b[10] == b'T'
        && [4, 7].iter().all(|&i| b[i] == b'-')
        && [13, 16].iter().all(|&i| b[i] == b':');
    assert!(shape, "{date:?} is not ISO 8601 UTC to the second");
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs() as i64;
    let today = cbdem::base::provenance::iso8601_utc(now);
    let yesterday = cbdem::base::provenance::iso8601_utc(now - 86_400);
    assert!(
        date[..10] == today[..10] || date[..10] == yesterday[..10],
        "{date} is not today ({today})"
    );
}

#[test]
fn resolved_toml_reruns_the_run_byte_for_byte() {
    let dir = temp("bytes");
    let scene = dir.join("rerun.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let (first, again) = (dir.join("first"), dir.join("again"));
    // Every option that changes what the run writes differs from the scene's default.
    cbdem(&[
        "run",
        arg(&scene),
        "--out",
        arg(&first),
        "--backend",
        "cpu",
        "--threads",
        "1",
        "--steps",
        "300",
        "--frames-every",
        "100",
        "--vtk",
        "--color-by",
        "stress",
        "--no-bonds",
        "--quiet",
    ]);
    let resolved = first.join("resolved.toml");
    let check = cbdem(&["check", arg(&resolved)]);
    assert!(String::from_utf8_lossy(&check.stdout).starts_with("scene rerun is valid"));

    let ran = cbdem::scene::Scene::load(&resolved).unwrap();
    assert_eq!(ran.loading.compressive_steps, 300);
    assert_eq!(ran.output.frames_every, 100);
    assert!(ran.output.vtk);
    assert_eq!(ran.output.color_by, cbdem::render::ColorBy::Stress);
    assert!(!ran.output.broken_bonds);

    cbdem(&[
        "run",
        arg(&resolved),
        "--out",
        arg(&again),
        "--backend",
        "cpu",
        "--threads",
        "1",
        "--quiet",
    ]);
    for f in ["stress_strain.csv", "events.csv", "tip.csv"] {
        let (a, b) = (read(&first.join(f)), read(&again.join(f)));
        assert!(!a.is_empty(), "{f} is empty");
        assert!(a == b, "{f} differs between the run and its rerun");
    }
    let events = String::from_utf8(read(&first.join("events.csv"))).unwrap();
    assert!(
        events.contains(",compaction,"),
        "the run compacts: {events}"
    );
    assert_eq!(scene_part(&first), scene_part(&again));
    // The rerun drew the frames and the VTK series the first run drew.
    for f in ["frames_stress/000300.png", "vtu/000300.vtu", "run.pvd"] {
        assert!(again.join(f).exists(), "{f}");
    }
    assert!(!again.join("frames").exists());
    let style = cbdem::output::resolved::frame_style(&again).unwrap();
    assert_eq!(style.color_by, cbdem::render::ColorBy::Stress);
    assert!(!style.bonds);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn summary_and_resolved_say_what_ran_the_run() {
    let dir = temp("provenance");
    let scene = dir.join("rerun.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let out = dir.join("with spaces");
    cbdem(&[
        "run",
        arg(&scene),
        "--out",
        arg(&out),
        "--threads",
        "1",
        "--steps",
        "20",
        "--quiet",
    ]);
    let s = summary(&out);
    let p = provenance(&out);
    let text = |k: &str| s[k].as_str().unwrap_or_else(|| panic!("summary.json {k}"));
    assert_eq!(s["status"], "complete");
    assert_eq!(text("version"), env!("CARGO_PKG_VERSION"));
    let commit = text("commit");
    assert!(
        commit == "unknown"
            || (commit.len() == 12 && commit.chars().all(|c| c.is_ascii_hexdigit())),
        "{commit}"
    );
    assert_eq!(
        text("build"),
        format!("cbdem {} ({commit})", text("version"))
    );
    assert!(
        text("backend").starts_with("cpu f64"),
        "{}",
        text("backend")
    );
    let command = text("command");
    let expected = format!(
        " run {} --out '{}' --threads 1 --steps 20 --quiet",
        arg(&scene),
        arg(&out)
    );
    assert!(command.ends_with(&expected), "{command:?} ≠ …{expected:?}");
    assert_utc_now(text("date"));
    for k in ["version", "commit", "build", "command", "date", "backend"] {
        assert_eq!(
            p[k].as_str(),
            Some(text(k)),
            "resolved.toml's provenance.{k}"
        );
    }
    assert_eq!(p["compressive_steps"].as_integer(), Some(20));
    assert!(p["derived"].get("Kn").is_some() && p["switches"].get("cap").is_some());
    std::fs::remove_dir_all(&dir).ok();
}
