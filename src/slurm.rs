//! A sweep past one machine: `cbdem sweep … --emit slurm DIR` writes a Slurm job array, one
//! scene per array task, and the job that gathers the report once every task has ended.
//! Each task runs `cbdem sweep … --task $SLURM_ARRAY_TASK_ID`, which skips a scene whose
//! folder is already `complete`, so resubmitting the array after a failure is safe.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::output;

/// Slurm's default MaxArraySize (slurm.conf): an array's indices run from 0 to one less.
pub const DEFAULT_MAX_ARRAY_SIZE: usize = 1001;

/// What the scripts run.
#[derive(Debug, Clone)]
pub struct Job {
    /// The cbdem binary the tasks call (absolute).
    pub binary: PathBuf,
    /// The working folder the tasks start in (absolute), where relative paths resolve.
    pub workdir: PathBuf,
    /// The arguments of `cbdem sweep` as given (scene files, --out, --backend …), without
    /// `--emit` and its folder.
    pub sweep_args: Vec<String>,
    /// Array tasks: one per scene (replicas included).
    pub tasks: usize,
    /// At most this many tasks at once (Slurm's `%K`; 0: no limit).
    pub max_running: usize,
    /// The folder of the run folders (for the tasks' logs).
    pub out: PathBuf,
    /// The cluster's MaxArraySize: an array of more tasks is refused.
    pub max_array_size: usize,
}

/// The files [`emit`] writes.
#[derive(Debug, Clone)]
pub struct Emitted {
    /// The array job: one scene per task.
    pub array: PathBuf,
    /// The report job, run after the array.
    pub report: PathBuf,
    /// Submits both, the report depending on the array.
    pub submit: PathBuf,
}

/// A word quoted for bash (single quotes, each inner `'` closed, escaped and reopened).
pub fn quote(word: &str) -> String {
    if !word.is_empty()
        && word
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"/._-=:+,@%".contains(&b))
    {
        return word.to_string();
    }
    format!("'{}'", word.replace('\'', r"'\''"))
}

fn command_line(job: &Job, extra: &[&str]) -> String {
    let mut words = vec![quote(&job.binary.to_string_lossy()), "sweep".to_string()];
    words.extend(job.sweep_args.iter().map(|a| quote(a)));
    words.extend(extra.iter().map(|a| a.to_string()));
    words.join(" ")
}

/// Writes `array.sbatch`, `report.sbatch` and `submit.sh` into `dir`.
pub fn emit(job: &Job, dir: &Path) -> Result<Emitted> {
    if job.tasks == 0 {
        return Err(Error::Flag {
            flag: "--emit".into(),
            value: "slurm".into(),
            allowed: "a sweep of at least one scene".into(),
        });
    }
    if job.tasks > job.max_array_size {
        return Err(Error::TooLarge {
            what: "the job array".into(),
            value: format!("{} tasks", job.tasks),
            allowed: format!(
                "at most MaxArraySize = {} tasks (Slurm's default 1001; pass --max-array-size with your cluster's value from `scontrol show config`, or split the sweep)",
                job.max_array_size
            ),
        });
    }
    output::create_dir(dir)?;
    // Slurm opens the tasks' logs there before any task runs, and does not create folders.
    output::create_dir(&job.out)?;
    let limit = if job.max_running > 0 {
        format!("%{}", job.max_running)
    } else {
        String::new()
    };
    let logs = quote(&job.out.join("slurm-%A_%a.out").to_string_lossy());
    let mut array = String::new();
    writeln!(array, "#!/usr/bin/env bash").unwrap();
    writeln!(array, "# cbdem sweep as a Slurm job array: task N runs scene N of the sweep (sorted, replicas expanded)").unwrap();
    writeln!(
        array,
        "# and skips it when its folder is already complete, so resubmitting is safe."
    )
    .unwrap();
    writeln!(array, "#SBATCH --job-name=cbdem-sweep").unwrap();
    writeln!(array, "#SBATCH --array=0-{}{limit}", job.tasks - 1).unwrap();
    writeln!(array, "#SBATCH --ntasks=1").unwrap();
    writeln!(array, "#SBATCH --cpus-per-task=1").unwrap();
    writeln!(array, "#SBATCH --output={logs}").unwrap();
    writeln!(array, "set -euo pipefail").unwrap();
    writeln!(array, "cd {}", quote(&job.workdir.to_string_lossy())).unwrap();
    writeln!(
        array,
        ": \"${{SLURM_ARRAY_TASK_ID:?this script is a Slurm array job (set SLURM_ARRAY_TASK_ID to run one task by hand)}}\""
    )
    .unwrap();
    writeln!(
        array,
        "exec {}",
        command_line(job, &["--task", "\"$SLURM_ARRAY_TASK_ID\""])
    )
    .unwrap();
    let mut report = String::new();
    writeln!(report, "#!/usr/bin/env bash").unwrap();
    writeln!(
        report,
        "# The sweep's report from its folders, once the array has ended."
    )
    .unwrap();
    writeln!(report, "#SBATCH --job-name=cbdem-report").unwrap();
    writeln!(report, "#SBATCH --ntasks=1").unwrap();
    writeln!(
        report,
        "#SBATCH --output={}",
        quote(&job.out.join("slurm-report-%j.out").to_string_lossy())
    )
    .unwrap();
    writeln!(report, "set -euo pipefail").unwrap();
    writeln!(report, "cd {}", quote(&job.workdir.to_string_lossy())).unwrap();
    writeln!(report, "exec {}", command_line(job, &["--report-only"])).unwrap();
    let paths = Emitted {
        array: dir.join("array.sbatch"),
        report: dir.join("report.sbatch"),
        submit: dir.join("submit.sh"),
    };
    let mut submit = String::new();
    writeln!(submit, "#!/usr/bin/env bash").unwrap();
    writeln!(
        submit,
        "# Submits the array, then the report to run after it (whatever its tasks' outcome)."
    )
    .unwrap();
    writeln!(submit, "set -euo pipefail").unwrap();
    writeln!(
        submit,
        "array=$(sbatch --parsable {})",
        quote(&paths.array.to_string_lossy())
    )
    .unwrap();
    writeln!(
        submit,
        "sbatch --dependency=afterany:\"${{array%%;*}}\" {}",
        quote(&paths.report.to_string_lossy())
    )
    .unwrap();
    for (path, text) in [
        (&paths.array, &array),
        (&paths.report, &report),
        (&paths.submit, &submit),
    ] {
        output::write(path, text)?;
        make_executable(path)?;
    }
    Ok(paths)
}

#[cfg(unix)]
fn make_executable(path: &Path) -> Result<()> {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).map_err(|source| {
        Error::Output {
            path: path.to_path_buf(),
            source,
        }
    })
}

#[cfg(not(unix))]
fn make_executable(_: &Path) -> Result<()> {
    Ok(())
}
