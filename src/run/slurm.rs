//! A sweep past one machine: `cbdem sweep … --emit slurm DIR` writes a Slurm job array, one
//! scene per array task, and the job that gathers the report once every task has ended.
//! Each task runs `cbdem sweep … --task $SLURM_ARRAY_TASK_ID --task-map DIR/tasks.tsv`, which
//! skips a scene whose folder is already `complete`, so resubmitting the array after a failure
//! is safe, and exits nonzero unless its scene is complete, so Slurm records an interrupted or
//! failed task as failed.
//!
//! `tasks.tsv` maps each array index to its scene. Emitting again into the same folder keeps
//! every index it has and gives a new scene the next free one, so adding a scene to a sweep
//! shifts no task; a scene gone from the sweep leaves its index unused. The cluster's own
//! options (`--time`, `--mem`, `--partition`, `--account`, …) come as `--sbatch-arg`, written
//! into both scripts; `--gres=gpu:1` is the GPU backend's default. A script edited by hand
//! since it was emitted is not overwritten: each carries the hash of what was written.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::base::error::{Error, Result};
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
    /// The sweep's scenes in task order (replicas included), by name.
    pub scenes: Vec<String>,
    /// Lines for both scripts' `#SBATCH` headers, as given (`--time=02:00:00`).
    pub sbatch_args: Vec<String>,
    /// The tasks run on a GPU: each asks for one (`--gres=gpu:1`) unless an `--sbatch-arg`
    /// says otherwise.
    pub gpu: bool,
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
    /// Array index → scene.
    pub tasks: PathBuf,
    /// How many tasks the array runs (the scenes of the sweep).
    pub count: usize,
}

/// The task map's file name in the jobs folder.
pub const TASKS: &str = "tasks.tsv";
const TASKS_HEADER: &str = "index\tscene";

/// Array indices of `scenes`: those `earlier` gave them (a task map read back), the next free
/// index for a scene it does not have.
pub fn assign(scenes: &[String], earlier: &[(usize, String)]) -> Vec<(usize, String)> {
    let mut next = earlier.iter().map(|(i, _)| i + 1).max().unwrap_or(0);
    scenes
        .iter()
        .map(|name| match earlier.iter().find(|(_, n)| n == name) {
            Some(&(i, _)) => (i, name.clone()),
            None => {
                next += 1;
                (next - 1, name.clone())
            }
        })
        .collect()
}

/// A task map's rows (index, scene); refused, naming the line, where one is not `N<TAB>name`.
pub fn read_tasks(path: &Path) -> Result<Vec<(usize, String)>> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
        what: "task map",
        path: path.to_path_buf(),
        source,
    })?;
    let bad = |message: String| Error::Malformed {
        what: "task map",
        path: path.to_path_buf(),
        message,
    };
    let mut lines = text.lines();
    if lines.next() != Some(TASKS_HEADER) {
        return Err(bad(format!(
            "its first line is not the header {TASKS_HEADER:?}"
        )));
    }
    let mut rows: Vec<(usize, String)> = Vec::new();
    // Its own indices are below MaxArraySize; far above any is a corrupted file.
    const MOST: usize = 1 << 32;
    for (n, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let parsed = line
            .split_once('\t')
            .and_then(|(i, name)| Some((i.parse::<usize>().ok()?, name.to_string())))
            .filter(|(i, name)| *i < MOST && !name.is_empty());
        let Some((i, name)) = parsed else {
            return Err(bad(format!(
                "line {}: not \"index<TAB>scene\": {line:?}",
                n + 2
            )));
        };
        if let Some((_, other)) = rows.iter().find(|(j, _)| *j == i) {
            return Err(bad(format!(
                "line {}: index {i} is given to both {other} and {name}",
                n + 2
            )));
        }
        if let Some((j, _)) = rows.iter().find(|(_, other)| *other == name) {
            return Err(bad(format!(
                "line {}: scene {name} has both index {j} and {i}",
                n + 2
            )));
        }
        rows.push((i, name));
    }
    Ok(rows)
}

/// The scene task `index` runs by the map at `path`.
pub fn task_scene(path: &Path, index: usize) -> Result<String> {
    let rows = read_tasks(path)?;
    rows.iter()
        .find(|(i, _)| *i == index)
        .map(|(_, n)| n.clone())
        .ok_or_else(|| Error::Flag {
            flag: "--task".into(),
            value: index.to_string(),
            allowed: format!(
                "an index of {}: {}",
                path.display(),
                ranges(&rows.iter().map(|r| r.0).collect::<Vec<_>>())
            ),
        })
}

/// Sorted indices as Slurm's `--array` list: `0-4,7,9-10`.
pub fn ranges(indices: &[usize]) -> String {
    let mut sorted = indices.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    let mut parts = Vec::new();
    let mut i = 0;
    while i < sorted.len() {
        let mut j = i;
        while j + 1 < sorted.len() && sorted[j + 1] == sorted[j] + 1 {
            j += 1;
        }
        parts.push(if i == j {
            sorted[i].to_string()
        } else {
            format!("{}-{}", sorted[i], sorted[j])
        });
        i = j + 1;
    }
    parts.join(",")
}

/// FNV-1a of a script's body, the line that records it left out: what tells a script edited
/// by hand from one as emitted.
fn body_hash(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for line in text.lines().filter(|l| !l.starts_with(HASH_LINE)) {
        for b in line.bytes().chain([b'\n']) {
            h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

const HASH_LINE: &str = "# cbdem emitted, hash ";

/// `text` with the hash line after its first line.
fn stamped(text: &str) -> String {
    let (first, rest) = text.split_once('\n').unwrap_or((text, ""));
    format!("{first}\n{HASH_LINE}{}\n{rest}", body_hash(text))
}

/// Refuses to overwrite a script at `path` edited since it was emitted (its hash line missing
/// or not its body's).
fn check_unedited(path: &Path) -> Result<()> {
    let Ok(old) = std::fs::read_to_string(path) else {
        return Ok(());
    };
    let recorded = old
        .lines()
        .find_map(|l| l.strip_prefix(HASH_LINE))
        .map(str::to_string);
    if recorded.as_deref() == Some(body_hash(&old).as_str()) {
        return Ok(());
    }
    Err(Error::Flag {
        flag: "--emit".into(),
        value: path.display().to_string(),
        allowed: "a jobs folder whose scripts are as cbdem wrote them: this one was edited by hand \
                  (give the cluster's options as --sbatch-arg, e.g. --sbatch-arg=--time=02:00:00, or \
                  remove the script to emit it again)"
            .into(),
    })
}

/// Refuses an `--sbatch-arg` that is not one `--option` (an `#SBATCH` line takes one).
fn check_sbatch_arg(arg: &str) -> Result<()> {
    // sbatch splits an #SBATCH line at white space: "--job-name=my run" would name the job
    // "my" and pass "run" on. One option, one word.
    let option = arg.trim_start_matches('-');
    if arg.starts_with('-') && !option.is_empty() && !arg.contains(char::is_whitespace) {
        return Ok(());
    }
    Err(Error::Flag {
        flag: "--sbatch-arg".into(),
        value: arg.into(),
        allowed: "one sbatch option such as --time=02:00:00 or --partition=gpu, one per flag, without white space"
            .into(),
    })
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

/// Writes `array.sbatch`, `report.sbatch`, `submit.sh` and `tasks.tsv` into `dir`.
pub fn emit(job: &Job, dir: &Path) -> Result<Emitted> {
    if job.scenes.is_empty() {
        return Err(Error::Flag {
            flag: "--emit".into(),
            value: "slurm".into(),
            allowed: "a sweep of at least one scene".into(),
        });
    }
    for a in &job.sbatch_args {
        check_sbatch_arg(a)?;
    }
    let paths = Emitted {
        array: dir.join("array.sbatch"),
        report: dir.join("report.sbatch"),
        submit: dir.join("submit.sh"),
        tasks: dir.join(TASKS),
        count: job.scenes.len(),
    };
    let earlier = if paths.tasks.exists() {
        read_tasks(&paths.tasks)?
    } else {
        Vec::new()
    };
    let tasks = assign(&job.scenes, &earlier);
    let last = tasks.iter().map(|t| t.0).max().unwrap_or(0);
    // Slurm refuses an index at or past MaxArraySize, however few the tasks.
    if last >= job.max_array_size {
        return Err(Error::TooLarge {
            what: "the job array".into(),
            value: format!("{} tasks, indices up to {last}", tasks.len()),
            allowed: format!(
                "indices below MaxArraySize = {} (Slurm's default 1001; pass --max-array-size with your cluster's value from `scontrol show config`, or split the sweep)",
                job.max_array_size
            ),
        });
    }
    for p in [&paths.array, &paths.report, &paths.submit] {
        check_unedited(p)?;
    }
    output::create_dir(dir)?;
    // Slurm opens the tasks' logs there before any task runs, and does not create folders.
    output::create_dir(&job.out)?;
    let limit = if job.max_running > 0 {
        format!("%{}", job.max_running)
    } else {
        String::new()
    };
    let mut header = String::new();
    for a in &job.sbatch_args {
        writeln!(header, "#SBATCH {a}").unwrap();
    }
    // Any way of asking for GPUs replaces the default one.
    let asks_gres = job
        .sbatch_args
        .iter()
        .any(|a| ["--gres", "--gpus", "-G"].iter().any(|p| a.starts_with(p)));
    let gres = if job.gpu && !asks_gres {
        "#SBATCH --gres=gpu:1\n"
    } else {
        ""
    };
    let logs = quote(&job.out.join("slurm-%A_%a.out").to_string_lossy());
    let map = quote(&paths.tasks.to_string_lossy());
    let mut array = String::new();
    writeln!(array, "#!/usr/bin/env bash").unwrap();
    writeln!(
        array,
        "# cbdem sweep as a Slurm job array: task N runs the scene tasks.tsv gives index N"
    )
    .unwrap();
    writeln!(
        array,
        "# and skips it when its folder is already complete, so resubmitting is safe."
    )
    .unwrap();
    writeln!(array, "#SBATCH --job-name=cbdem-sweep").unwrap();
    writeln!(
        array,
        "#SBATCH --array={}{limit}",
        ranges(&tasks.iter().map(|t| t.0).collect::<Vec<_>>())
    )
    .unwrap();
    writeln!(array, "#SBATCH --ntasks=1").unwrap();
    writeln!(array, "#SBATCH --cpus-per-task=1").unwrap();
    write!(array, "{gres}{header}").unwrap();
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
        command_line(
            job,
            &["--task", "\"$SLURM_ARRAY_TASK_ID\"", "--task-map", &map]
        )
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
    write!(report, "{header}").unwrap();
    writeln!(
        report,
        "#SBATCH --output={}",
        quote(&job.out.join("slurm-report-%j.out").to_string_lossy())
    )
    .unwrap();
    writeln!(report, "set -euo pipefail").unwrap();
    writeln!(report, "cd {}", quote(&job.workdir.to_string_lossy())).unwrap();
    writeln!(report, "exec {}", command_line(job, &["--report-only"])).unwrap();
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
    // The map keeps every index it ever gave, a scene gone from the sweep included, so that
    // its index is never given to another.
    let mut map_text = format!("{TASKS_HEADER}\n");
    let mut rows: Vec<(usize, String)> = tasks.clone();
    rows.extend(
        earlier
            .into_iter()
            .filter(|(i, _)| !tasks.iter().any(|t| t.0 == *i)),
    );
    rows.sort();
    for (i, name) in &rows {
        writeln!(map_text, "{i}\t{name}").unwrap();
    }
    output::write(&paths.tasks, &map_text)?;
    for (path, text) in [
        (&paths.array, &array),
        (&paths.report, &report),
        (&paths.submit, &submit),
    ] {
        output::write(path, &stamped(text))?;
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
