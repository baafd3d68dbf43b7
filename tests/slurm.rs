//! `cbdem sweep … --emit slurm DIR`: the scripts are valid bash, two of the array's tasks run
//! locally (SLURM_ARRAY_TASK_ID set by hand), a resubmitted task skips its complete scene, and
//! the report job gathers the report.

use std::path::{Path, PathBuf};
use std::process::Command;

const TINY: &str = "[lattice]\nrows = 3\ncolumns = 4\n[loading]\ncompressive_steps = 5\n[output]\nframes_every = 0\n";

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cbdem-slurm-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn bash(args: &[&str], dir: &Path, task: Option<&str>) -> (bool, String) {
    let mut c = Command::new("bash");
    c.args(args)
        .current_dir(dir)
        .env_remove("SLURM_ARRAY_TASK_ID");
    if let Some(t) = task {
        c.env("SLURM_ARRAY_TASK_ID", t);
    }
    let o = c.output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    (o.status.success(), text)
}

#[test]
fn an_emitted_job_array_runs_task_by_task_and_resubmits_safely() {
    let dir = temp("array");
    std::fs::create_dir_all(dir.join("scenes")).unwrap();
    // The report reads each folder's last snapshot: one at the end (step 5) needs
    // frames_every = 5 (with no adapter the frames are skipped, the snapshots kept).
    for (name, k) in [("a", "0.5"), ("b", "1"), ("c", "2")] {
        let scene = TINY.replace("frames_every = 0", "frames_every = 5");
        std::fs::write(
            dir.join("scenes").join(format!("{name}.toml")),
            format!("name = \"{name}\"\n[cap]\nk = {k}\n{scene}"),
        )
        .unwrap();
    }
    let o = Command::new(env!("CARGO_BIN_EXE_cbdem"))
        .args(["sweep", "scenes", "--out", "out", "--jobs", "1"])
        .args(["--emit", "slurm", "jobs", "--max-running", "2"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("3 tasks"));
    let jobs = dir.join("jobs");
    for f in ["array.sbatch", "report.sbatch", "submit.sh"] {
        let (ok, text) = bash(&["-n", jobs.join(f).to_str().unwrap()], &dir, None);
        assert!(ok, "{f} is not valid bash: {text}");
    }
    let array = std::fs::read_to_string(jobs.join("array.sbatch")).unwrap();
    assert!(array.contains("#SBATCH --array=0-2%2"), "{array}");
    assert!(
        !array.contains("--emit") && !array.contains("--max-running"),
        "{array}"
    );
    // Without a task id the array script refuses to guess one.
    let script = jobs.join("array.sbatch");
    let script = script.to_str().unwrap();
    let (ok, text) = bash(&[script], &dir, None);
    assert!(!ok && text.contains("SLURM_ARRAY_TASK_ID"), "{text}");
    // Two tasks, run by hand from another folder (the script changes to the sweep's).
    let elsewhere = temp("elsewhere");
    for (task, name) in [("0", "a"), ("2", "c")] {
        let (ok, text) = bash(&[script], &elsewhere, Some(task));
        assert!(ok, "task {task}: {text}");
        assert!(text.contains(&format!("{name}: complete")), "{text}");
        let summary = std::fs::read_to_string(dir.join("out").join(name).join("summary.json"));
        assert!(summary.unwrap().contains("\"complete\""));
    }
    assert!(!dir.join("out").join("b").exists(), "task 1 did not run");
    // Resubmitted, a complete task leaves its folder as it was.
    let summary = dir.join("out").join("a").join("summary.json");
    let before = std::fs::read(&summary).unwrap();
    let (ok, text) = bash(&[script], &dir, Some("0"));
    assert!(
        ok && text.contains("a: already complete, skipped"),
        "{text}"
    );
    assert_eq!(std::fs::read(&summary).unwrap(), before);
    // A task past the end is refused by name.
    let (ok, text) = bash(&[script], &dir, Some("3"));
    assert!(!ok && text.contains("--task"), "{text}");
    // The report job, with one scene not yet run, reports the two that did and marks the
    // third: it still succeeds (Slurm runs it after any outcome of the array).
    let (ok, text) = bash(&[jobs.join("report.sbatch").to_str().unwrap()], &dir, None);
    assert!(ok, "the report job failed: {text}");
    let report = std::fs::read_to_string(dir.join("out").join("report.md")).unwrap();
    let row = |name: &str| -> Vec<String> {
        let line = report
            .lines()
            .find(|l| l.starts_with(&format!("| {name} |")))
            .unwrap_or_else(|| panic!("no row of {name}: {report}"));
        line.trim_matches('|')
            .split(" | ")
            .map(|c| c.trim().to_string())
            .collect()
    };
    for (name, k) in [("a", "0.5"), ("c", "2")] {
        let cells = row(name);
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join("out").join(name).join("summary.json")).unwrap(),
        )
        .unwrap();
        let num = |key: &str| summary[key].as_f64().unwrap();
        let column = |c: &str| {
            let at = cbdem::reports::report_table::COLUMNS
                .iter()
                .position(|&x| x == c)
                .unwrap();
            cells[at].as_str()
        };
        assert_eq!(cells.len(), 17, "{name}: {cells:?}");
        assert_eq!(column("scene"), name);
        assert_eq!(column("status"), "complete");
        assert_eq!(column("k"), k, "{name}: {cells:?}");
        assert_eq!(column("compactions"), format!("{}", num("compactions")));
        assert_eq!(
            column("breaks"),
            format!("{}", num("breaks_tension") + num("breaks_shear"))
        );
        assert_eq!(
            column("element-steps/s"),
            format!("{:.2e}", num("element_steps_per_s")),
            "{name}: {cells:?}"
        );
        assert!(num("element_steps_per_s") > 0.0);
    }
    // The task not run is marked as such, never read as a result.
    let b = row("b");
    assert!(
        b.len() == 3 && b[1] == "**not run**" && b[2].contains("did not run"),
        "{b:?}"
    );
    assert!(
        report.contains("**1 of 3 scenes are not complete**"),
        "{report}"
    );
}

#[test]
fn words_are_quoted_for_bash() {
    assert_eq!(cbdem::run::slurm::quote("scenes/a.toml"), "scenes/a.toml");
    assert_eq!(cbdem::run::slurm::quote("my scenes"), "'my scenes'");
    assert_eq!(cbdem::run::slurm::quote("it's"), r"'it'\''s'");
    assert_eq!(cbdem::run::slurm::quote(""), "''");
}

#[test]
fn the_attached_flag_form_is_dropped_and_shared_names_are_refused() {
    let dir = temp("forms");
    std::fs::create_dir_all(dir.join("scenes")).unwrap();
    for name in ["a", "b"] {
        std::fs::write(
            dir.join("scenes").join(format!("{name}.toml")),
            format!("name = \"{name}\"\n{TINY}"),
        )
        .unwrap();
    }
    let emit = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_cbdem"))
            .args(["sweep", "scenes", "--out", "out"])
            .args(["--emit", "slurm", "jobs", "--max-running=1"])
            .args(extra)
            .current_dir(&dir)
            .output()
            .unwrap()
    };
    let o = emit(&[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let array = std::fs::read_to_string(dir.join("jobs/array.sbatch")).unwrap();
    assert!(array.contains("#SBATCH --array=0-1%1"), "{array}");
    assert!(!array.contains("--max-running"), "{array}");
    // Slurm writes the tasks' logs into the sweep's folder: it exists before any task.
    assert!(dir.join("out").is_dir());
    // Two scene files of one name would share a folder: two tasks writing it at once.
    std::fs::write(dir.join("scenes/c.toml"), format!("name = \"a\"\n{TINY}")).unwrap();
    let o = emit(&[]);
    let text = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && text.contains("c.toml"), "{text}");
}

/// Issue 32: `--emit slurm` wrote a job array for a scene whose dt is above its stability
/// limit, which then failed on the cluster; a scene named like one of the sweep's own files
/// ran and then broke the report.
#[test]
fn emit_makes_the_run_checks_and_sweep_file_names_are_refused() {
    let dir = temp("checks");
    std::fs::create_dir_all(dir.join("scenes")).unwrap();
    std::fs::write(
        dir.join("scenes/fast.toml"),
        TINY.replace("compressive_steps = 5", "compressive_steps = 5\ndt = 1e-3"),
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_cbdem"))
        .args(["sweep", "scenes", "--out", "out", "--emit", "slurm", "jobs"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(err.contains("stability") && err.contains("fast"), "{err}");
    assert!(!dir.join("jobs").exists(), "no job array written");
    std::fs::remove_file(dir.join("scenes/fast.toml")).unwrap();
    std::fs::write(
        dir.join("scenes/a.toml"),
        format!("name = \"report.md\"\n{TINY}"),
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_cbdem"))
        .args(["sweep", "scenes", "--out", "out"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("report.md") && err.contains("the sweep's own files"),
        "{err}"
    );
    assert!(!dir.join("out/report.md").exists(), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
