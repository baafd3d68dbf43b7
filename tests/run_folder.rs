//! An output folder is one run's own: another run's outputs are refused unless forced, sweep
//! names are unique, and the folder says a run is running before its first time step.

use std::path::PathBuf;

use cbdem::pipeline::{self, Backend, Precision};
use cbdem::render::FrameStyle;
use cbdem::scene::Scene;
use cbdem::setup::Setup;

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
    pipeline::claim_folder(&dir, false).expect("an empty folder is free");
    std::fs::write(dir.join("summary.json"), "{}").unwrap();
    std::fs::create_dir_all(dir.join("snapshots")).unwrap();
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    let e = pipeline::claim_folder(&dir, false).unwrap_err().to_string();
    assert!(
        e.contains("summary.json") && e.contains("snapshots") && e.contains("--force"),
        "{e}"
    );
    pipeline::claim_folder(&dir, true).unwrap();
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
    let mut engine = pipeline::engine(&setup, &backend).unwrap();
    pipeline::run_to_folder(
        &setup,
        engine.as_mut(),
        5,
        0,
        FrameStyle::default(),
        &dir,
        |_| {},
    )
    .unwrap();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "complete");
    assert!(dir.join("tip.csv").exists());
    assert!(
        !dir.join(".summary.json.tmp").exists(),
        "written through a rename"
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
    let e = match cbdem::sweep::run_all(
        &[a, b],
        &dir.join("out"),
        &backend,
        1,
        0,
        false,
        &|_, _, _| {},
    ) {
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
    let r = cbdem::sweep::replicate(scene.clone(), 3);
    let names: Vec<&str> = r.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["tiny_r1", "tiny_r2", "tiny_r3"]);
    assert_eq!(r[1].perturbation.unwrap().seed, 2);
    assert_eq!(cbdem::sweep::replica_base("tiny_r12"), "tiny");
    assert_eq!(cbdem::sweep::replica_base("small_k2"), "small_k2");
    assert_eq!(cbdem::sweep::replicate(scene, 0)[0].perturbation, None);
}
