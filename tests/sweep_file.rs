//! Table-driven sweeps: a sweep file's 3 × 2 grid runs to six folders named by their values
//! and a summary.csv that Python's csv module reads; adding a value renames nothing; its Slurm
//! job carries the --sbatch-arg options and keeps each scene's array index when re-emitted;
//! a scene at fault is named with its file.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BASE: &str = "name = \"tiny\"\n[lattice]\nrows = 3\ncolumns = 4\n[loading]\ncompressive_steps = 5\n[output]\nframes_every = 5\n";

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cbdem-sweep-file-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn grid(ks: &str) -> String {
    format!(
        "[sweep]\nbase = \"base.toml\"\n[sweep.axes]\n\"cap.k\" = [{ks}]\n\"interelement.fb_factor\" = [1, 2]\n"
    )
}

fn cbdem(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cbdem"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// The command failed and its output says `what`.
fn fails_saying(o: &Output, what: &str) {
    assert!(!o.status.success() && text(o).contains(what), "{}", text(o));
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

const SIX: [&str; 6] = [
    "tiny_k0.5_fb_factor1",
    "tiny_k0.5_fb_factor2",
    "tiny_k1_fb_factor1",
    "tiny_k1_fb_factor2",
    "tiny_k2_fb_factor1",
    "tiny_k2_fb_factor2",
];

#[test]
fn a_three_by_two_grid_runs_to_six_folders_and_a_summary_csv_python_reads() {
    let dir = temp("grid");
    std::fs::write(dir.join("base.toml"), BASE).unwrap();
    std::fs::write(dir.join("grid.toml"), grid("0.5, 1, 2")).unwrap();
    let o = cbdem(&dir, &["sweep", "grid.toml", "--out", "out", "--jobs", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    for name in SIX {
        let summary = std::fs::read_to_string(dir.join("out").join(name).join("summary.json"))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(summary.contains("\"complete\""), "{name}");
    }
    // The csv module's reading of it, as JSON: the table pandas would load.
    let script =
        "import csv, json, sys\nprint(json.dumps(list(csv.DictReader(open(sys.argv[1])))))";
    let py = Command::new("python3")
        .args(["-c", script])
        .arg(dir.join("out/summary.csv"))
        .output()
        .expect("python3 runs");
    assert!(py.status.success(), "{}", text(&py));
    let rows: Vec<serde_json::Value> = serde_json::from_slice(&py.stdout).unwrap();
    assert_eq!(rows.len(), 6);
    for (row, name) in rows.iter().zip(SIX) {
        assert_eq!(row["scene"], name);
        assert_eq!(row["status"], "complete");
        // The two axes are the parameter columns, with the values the names say.
        let k: f64 = row["cap.k"].as_str().unwrap().parse().unwrap();
        let fb: f64 = row["interelement.fb_factor"]
            .as_str()
            .unwrap()
            .parse()
            .unwrap();
        assert!(name.contains(&format!("_k{k}_")) && name.ends_with(&format!("fb_factor{fb}")));
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join("out").join(name).join("summary.json")).unwrap(),
        )
        .unwrap();
        for (column, key) in [
            ("compactions", "compactions"),
            ("peak_sigma_yy_Pa", "peak_sigma_yy"),
        ] {
            let csv: f64 = row[column].as_str().unwrap().parse().unwrap();
            assert_eq!(csv, summary[key].as_f64().unwrap(), "{name} {column}");
        }
        let wall: f64 = row["wall_time_s"].as_str().unwrap().parse().unwrap();
        assert!(wall > 0.0);
    }
    // Nothing else differs between the scenes: no other parameter column.
    let columns: Vec<&String> = rows[0].as_object().unwrap().keys().collect();
    let params: Vec<&&String> = columns.iter().filter(|c| c.contains('.')).collect();
    assert_eq!(params.len(), 2, "{columns:?}");
}

#[test]
fn adding_a_value_renames_nothing_and_keeps_the_task_indices() {
    let dir = temp("emit");
    std::fs::write(dir.join("base.toml"), BASE).unwrap();
    std::fs::write(dir.join("grid.toml"), grid("0.5, 1, 2")).unwrap();
    let emit = |extra: &[&str]| {
        let mut args = vec![
            "sweep",
            "grid.toml",
            "--out",
            "out",
            "--emit",
            "slurm",
            "jobs",
        ];
        args.extend_from_slice(extra);
        cbdem(&dir, &args)
    };
    let o = emit(&[
        "--sbatch-arg=--time=01:00:00",
        "--sbatch-arg",
        "--partition=short",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    for f in ["array.sbatch", "report.sbatch", "submit.sh"] {
        let path = dir.join("jobs").join(f);
        let check = Command::new("bash").arg("-n").arg(&path).output().unwrap();
        assert!(check.status.success(), "{f}: {}", text(&check));
    }
    for f in ["array.sbatch", "report.sbatch"] {
        let script = std::fs::read_to_string(dir.join("jobs").join(f)).unwrap();
        assert!(
            script.contains("#SBATCH --time=01:00:00\n"),
            "{f}: {script}"
        );
        assert!(
            script.contains("#SBATCH --partition=short\n"),
            "{f}: {script}"
        );
        assert!(
            !script.contains("--sbatch-arg"),
            "not passed on to the tasks: {script}"
        );
        assert!(
            !script.contains("--gres"),
            "a CPU sweep asks for no GPU: {script}"
        );
    }
    let map = || std::fs::read_to_string(dir.join("jobs/tasks.tsv")).unwrap();
    let before = map();
    assert_eq!(before.lines().count(), 7, "{before}");
    // k = 3 added in the middle of the axis: the six keep their names and indices.
    std::fs::write(dir.join("grid.toml"), grid("0.5, 1, 3, 2")).unwrap();
    let o = cbdem(&dir, &["check", "grid.toml"]);
    for name in SIX {
        assert!(text(&o).contains(name), "{name}: {}", text(&o));
    }
    let o = emit(&[]);
    assert!(o.status.success(), "{}", text(&o));
    let after = map();
    for line in before.lines() {
        assert!(after.contains(&format!("{line}\n")), "{line} kept: {after}");
    }
    assert!(after.contains("6\ttiny_k3_fb_factor1\n") && after.contains("7\ttiny_k3_fb_factor2\n"));
    let array = std::fs::read_to_string(dir.join("jobs/array.sbatch")).unwrap();
    assert!(array.contains("#SBATCH --array=0-7\n"), "{array}");
    // Task 6 runs the new scene, by the map.
    let o = Command::new("bash")
        .arg(dir.join("jobs/array.sbatch"))
        .env("SLURM_ARRAY_TASK_ID", "6")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("task 6: scene tiny_k3_fb_factor1"),
        "{}",
        text(&o)
    );
    assert!(
        text(&o).contains("tiny_k3_fb_factor1: complete"),
        "{}",
        text(&o)
    );
    // An edited script is not overwritten; the GPU backend asks for a GPU.
    std::fs::write(
        dir.join("jobs/array.sbatch"),
        array.replace("--ntasks=1", "--ntasks=2"),
    )
    .unwrap();
    let o = emit(&[]);
    fails_saying(&o, "edited by hand");
    std::fs::remove_file(dir.join("jobs/array.sbatch")).unwrap();
    let o = emit(&["--backend", "gpu"]);
    assert!(o.status.success(), "{}", text(&o));
    let array = std::fs::read_to_string(dir.join("jobs/array.sbatch")).unwrap();
    assert!(array.contains("#SBATCH --gres=gpu:1\n"), "{array}");
    let o = emit(&["--sbatch-arg", "time=1"]);
    fails_saying(&o, "--sbatch-arg");
}

#[test]
fn a_scene_at_fault_is_named_with_its_file() {
    let dir = temp("fault");
    std::fs::write(dir.join("base.toml"), BASE).unwrap();
    let bad = format!("{}[sweep.set]\n\"material.nu\" = 0.25\n", grid("0.5"));
    std::fs::write(dir.join("grid.toml"), bad).unwrap();
    let o = cbdem(&dir, &["sweep", "grid.toml", "--out", "out"]);
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(
        t.contains("grid.toml") && t.contains("tiny_k0.5_fb_factor1") && t.contains("material.nu"),
        "{t}"
    );
    // A plain scene file of a sweep is named too.
    std::fs::write(
        dir.join("nu.toml"),
        format!("{BASE}[material]\nnu = 0.25\n"),
    )
    .unwrap();
    let o = cbdem(&dir, &["sweep", "nu.toml", "--out", "out2"]);
    let t = text(&o);
    assert!(
        !o.status.success() && t.contains("nu.toml") && t.contains("material.nu"),
        "{t}"
    );
    // Zipped axes of different lengths, and an axis without values, are refused by name.
    let zip = "[sweep]\nbase = \"base.toml\"\n[sweep.zip]\n\"cap.k\" = [1, 2]\n\"loading.substeps\" = [50]\n";
    std::fs::write(dir.join("zip.toml"), zip).unwrap();
    let t = text(&cbdem(&dir, &["check", "zip.toml"]));
    assert!(
        t.contains("loading.substeps") && t.contains("same number"),
        "{t}"
    );
    let empty = "[sweep]\nbase = \"base.toml\"\n[sweep.axes]\n\"cap.k\" = []\n";
    std::fs::write(dir.join("empty.toml"), empty).unwrap();
    let t = text(&cbdem(&dir, &["check", "empty.toml"]));
    assert!(t.contains("cap.k") && t.contains("no values"), "{t}");
}

#[test]
fn a_sweep_draws_its_scenes_frames_as_they_ask_and_a_task_done_is_skipped() {
    let dir = temp("style");
    let base = BASE.replace(
        "frames_every = 5\n",
        "frames_every = 5\ncolor_by = \"stress\"\n",
    );
    std::fs::write(dir.join("base.toml"), base).unwrap();
    std::fs::write(dir.join("grid.toml"), grid("0.5")).unwrap();
    let o = cbdem(
        &dir,
        &[
            "sweep",
            "grid.toml",
            "--out",
            "out",
            "--emit",
            "slurm",
            "jobs",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let task = || {
        Command::new("bash")
            .arg(dir.join("jobs/array.sbatch"))
            .env("SLURM_ARRAY_TASK_ID", "1")
            .output()
            .unwrap()
    };
    let first = task();
    assert!(first.status.success(), "{}", text(&first));
    let run = dir.join("out/tiny_k0.5_fb_factor2");
    assert!(run.join("snapshots").is_dir());
    assert!(
        std::fs::read_to_string(run.join("resolved.toml"))
            .unwrap()
            .contains("stress"),
        "the folder records the colouring it ran with"
    );
    // The folder's scene is the task's: the second time the task finds it complete.
    let again = task();
    assert!(
        again.status.success() && text(&again).contains("already complete, skipped"),
        "{}",
        text(&again)
    );
}

/// What a hostile review found, each refused by name (or, for summary.csv, kept right).
#[test]
fn malformed_sweeps_maps_and_options_are_refused_by_name() {
    let dir = temp("hostile");
    std::fs::write(dir.join("base.toml"), BASE).unwrap();
    let refused = |file: &str, body: &str, args: &[&str], want: &[&str]| {
        std::fs::write(dir.join(file), body).unwrap();
        let o = cbdem(&dir, args);
        let t = text(&o);
        assert!(!o.status.success(), "{file}: accepted: {t}");
        for w in want {
            assert!(t.contains(w), "{file}: no {w:?} in: {t}");
        }
    };
    let axes = "[sweep]\nbase = \"base.toml\"\n[sweep.axes]\n";
    // A base naming some unrelated file is refused by line and column, its text not echoed.
    std::fs::write(dir.join("key.txt"), "ssh-ed25519 AAAAC3Nza secret\n").unwrap();
    refused(
        "u.toml",
        "[sweep]\nbase = \"key.txt\"\n[sweep.axes]\n\"cap.k\" = [1, 2]\n",
        &["check", "u.toml"],
        &["key.txt is not a scene", "line 1, column"],
    );
    let o = cbdem(&dir, &["check", "u.toml"]);
    assert!(!text(&o).contains("AAAAC3Nza"), "{}", text(&o));
    refused(
        "n.toml",
        &format!("{axes}\"name\" = [\"a\", \"b\"]\n"),
        &["check", "n.toml"],
        &["n.toml", "\"name\""],
    );
    refused(
        "o.toml",
        &format!("{axes}\"cap.k\" = [1, 2]\n[sweep.set]\n\"cap.k\" = 3\n"),
        &["check", "o.toml"],
        &["o.toml", "cap.k"],
    );
    refused(
        "p.toml",
        &format!("{axes}\"cap\" = [{{k = 1}}]\n[sweep.set]\n\"cap.k\" = 3\n"),
        &["check", "p.toml"],
        &["p.toml", "\"cap\" and \"cap.k\""],
    );
    refused(
        "c.toml",
        &format!("{axes}\"cap.k\" = [1, 1.0]\n"),
        &["check", "c.toml"],
        &["c.toml", "tiny_k1"],
    );
    refused(
        "s.toml",
        "[sweep]\nbase = \"c.toml\"\n",
        &["check", "s.toml"],
        &["s.toml", "sweep file itself"],
    );
    refused(
        "m.toml",
        "[sweep]\nbase = \"nope.toml\"\n",
        &["check", "m.toml"],
        &["m.toml", "nope.toml"],
    );
    refused(
        "g.toml",
        &grid("1, 2"),
        &["run", "g.toml"],
        &["sweep file", "cbdem sweep"],
    );
    // 5001 scenes once the file's replicas are counted, refused before they are made.
    let many: Vec<String> = (1..=2501).map(|k| k.to_string()).collect();
    let big = format!(
        "[sweep]\nbase = \"base.toml\"\nreplicas = 2\n[sweep.axes]\n\"loading.substeps\" = [{}]\n",
        many.join(", ")
    );
    refused("r.toml", &big, &["check", "r.toml"], &["r.toml", "5002"]);
    refused(
        "nl.toml",
        &BASE.replace("name = \"tiny\"", "name = \"a\\nb\""),
        &["check", "nl.toml"],
        &["name"],
    );
    // The jobs: --task-map belongs to a task, not an emit; sbatch options are one word.
    std::fs::write(dir.join("g.toml"), grid("1, 2")).unwrap();
    let emit = ["sweep", "g.toml", "--out", "out", "--emit", "slurm", "jobs"];
    let o = cbdem(
        &dir,
        &[&emit[..], &["--task-map", "jobs/tasks.tsv"]].concat(),
    );
    fails_saying(&o, "--task-map");
    let o = cbdem(
        &dir,
        &[&emit[..], &["--sbatch-arg=--job-name=my run"]].concat(),
    );
    fails_saying(&o, "white space");
    let o = cbdem(
        &dir,
        &[&emit[..], &["--backend", "gpu", "--sbatch-arg=--gpus=2"]].concat(),
    );
    assert!(o.status.success(), "{}", text(&o));
    let array = std::fs::read_to_string(dir.join("jobs/array.sbatch")).unwrap();
    assert!(
        array.contains("#SBATCH --gpus=2\n") && !array.contains("--gres"),
        "{array}"
    );
    let submit = std::fs::read_to_string(dir.join("jobs/submit.sh")).unwrap();
    assert!(
        submit.contains(&format!("{}/jobs/array.sbatch", dir.display())),
        "absolute: {submit}"
    );
    // A task map with one index given twice is refused, not half run.
    let map = std::fs::read_to_string(dir.join("jobs/tasks.tsv")).unwrap();
    std::fs::write(dir.join("jobs/tasks.tsv"), map.replace("1\t", "0\t")).unwrap();
    let o = cbdem(&dir, &emit);
    fails_saying(&o, "index 0 is given to both");
}

#[test]
fn summary_csv_keeps_its_columns_when_a_folder_is_missing() {
    let dir = temp("missing");
    std::fs::write(dir.join("base.toml"), BASE).unwrap();
    std::fs::write(dir.join("grid.toml"), grid("0.5, 1")).unwrap();
    let o = cbdem(&dir, &["sweep", "grid.toml", "--out", "out", "--jobs", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    std::fs::remove_dir_all(dir.join("out/tiny_k1_fb_factor2")).unwrap();
    let o = cbdem(
        &dir,
        &["sweep", "grid.toml", "--out", "out", "--report-only"],
    );
    assert!(o.status.success(), "{}", text(&o));
    let csv = std::fs::read_to_string(dir.join("out/summary.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.starts_with("scene,cap.k,interelement.fb_factor,status,"),
        "{header}"
    );
    assert!(csv.contains("tiny_k1_fb_factor2,,,not run,"), "{csv}");
}
