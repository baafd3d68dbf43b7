//! The library's error type: every message names the field, the step or the limit concerned.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("cannot read scene file {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A file other than a scene that cannot be read; `what` names its kind
    /// ("snapshot", "run folder file", "convergence table", …).
    #[error("cannot read {what} {path}: {source}")]
    Read {
        what: &'static str,
        path: PathBuf,
        source: std::io::Error,
    },
    /// A JSON file (snapshot, summary.json) that is not what it should be.
    #[error("{what} {path}: {message}")]
    Json {
        what: &'static str,
        path: PathBuf,
        message: String,
    },
    /// A readable file of another kind (a run folder's CSV or TOML, a PNG, a report table)
    /// whose content is not what it should be.
    #[error("{what} {path}: {message}")]
    Malformed {
        what: &'static str,
        path: PathBuf,
        message: String,
    },
    /// A command-line value out of range.
    #[error("`{flag}` = {value} is out of range: {allowed}")]
    Flag {
        flag: String,
        value: String,
        allowed: String,
    },
    /// The run would need more memory than the machine has available.
    #[error(
        "the scene needs an estimated {needed} of memory but only {available} is available \
         ({from}): {detail}"
    )]
    Memory {
        needed: Bytes,
        available: Bytes,
        /// Where `available` was read (MemAvailable, the cgroup's limit).
        from: &'static str,
        /// What the estimate is made of, by field, and which field to lower.
        detail: String,
    },
    /// Malformed TOML, an unknown key or a value of the wrong type; `message`
    /// is the TOML parser's, which names the key and the line.
    #[error("scene file {path}: {message}")]
    Toml { path: PathBuf, message: String },
    #[error("scene field `{field}` is missing: {allowed}")]
    Missing { field: String, allowed: String },
    #[error("scene field `{field}` = {value} is out of range: {allowed}")]
    Invalid {
        field: String,
        value: String,
        allowed: String,
    },
    #[error(
        "loading.dt = {dt:.4e} s is above the stability limit {dt_crit:.4e} s of the stiffest contact \
         (velocity Verlet needs dt ≤ 2/ω_max; ω_max bounded from {stiffest}); \
         lower dt or pass --allow-unstable to run it anyway under watch"
    )]
    Unstable {
        dt: f64,
        dt_crit: f64,
        stiffest: String,
    },
    /// The run was stopped because the state stopped being physical.
    #[error(
        "run stopped at time step {step} (compressive step {compressive_step}): {quantity} of element {element} is {value}"
    )]
    Diverged {
        step: u64,
        compressive_step: u64,
        element: usize,
        quantity: String,
        value: String,
    },
    /// A reading under exploration that only the CPU reference implements.
    #[error(
        "{reading} is implemented in the CPU reference only (a reading under exploration): \
         the {backend} refuses it; run with --backend cpu-reference"
    )]
    TwinOnly {
        reading: String,
        backend: &'static str,
    },
    #[error("GPU: {0}")]
    Gpu(String),
    /// A frame's drawing (plotters) or encoding (PNG, GIF) failed.
    #[error("picture: {0}")]
    Picture(String),
    /// The operating system refused the threads a command asked for.
    #[error("threads: {0}")]
    Threads(String),
    /// A run of a study was stopped by a guard, so the study cannot use it.
    #[error("stopped: {0}")]
    Stopped(String),
    /// A scene of a sweep is at fault: the file it comes from, and which scene of it.
    #[error("{}: scene {scene}: {message}", file.display())]
    SweepScene {
        file: PathBuf,
        scene: String,
        message: String,
    },
    #[error("two scenes of the sweep are named {name:?}: {first} and {second}; each needs its own `name`")]
    DuplicateName {
        name: String,
        first: PathBuf,
        second: PathBuf,
    },
    #[error("output folder {path} holds another run's outputs ({found}); pass --force to clear them first")]
    FolderInUse { path: PathBuf, found: String },
    /// Another process holds the folder's lock ([`crate::output::lock`]).
    #[error("output folder {path} is in use by {}: wait for it to end, or choose another folder", match holder { Some(pid) => format!("process {pid}"), None => "another process".to_string() })]
    FolderLocked { path: PathBuf, holder: Option<u32> },
    #[error("output folder {path} is a file, not a folder: choose another --out")]
    NotAFolder { path: PathBuf },
    /// The run would write more than the output folder's file system has free.
    #[error("the run would write an estimated {needed} into {path} but only {available} is free there: {detail}")]
    Disk {
        path: PathBuf,
        needed: Bytes,
        available: Bytes,
        /// What the estimate is made of, and which option to change.
        detail: String,
    },
    /// A count beyond what cbdem accepts (replicas, jobs, array tasks, a file's size).
    #[error("{what} = {value} is too large: {allowed}")]
    TooLarge {
        what: String,
        value: String,
        allowed: String,
    },
    /// A checkpoint of another build of cbdem, whose physics may differ.
    #[error("checkpoint: written by {written_by}, not by this {ours}: its physics may differ; pass --resume-any-version to resume it anyway")]
    OtherBuild { written_by: String, ours: String },
    /// A checkpoint that cannot be read, or does not fit the run or backend resuming it.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    #[error("output {path}: {source}")]
    Output {
        path: PathBuf,
        source: std::io::Error,
    },
}

pub type Result<T> = std::result::Result<T, Error>;

/// A byte count, shown in B, kB, MB, GB or TB (powers of 1000) with its exact value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Bytes(pub u64);

impl std::fmt::Display for Bytes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let b = self.0 as f64;
        let (v, unit) = [(1e12, "TB"), (1e9, "GB"), (1e6, "MB"), (1e3, "kB")]
            .into_iter()
            .find(|(u, _)| b >= *u)
            .map_or((b, "B"), |(u, n)| (b / u, n));
        if unit == "B" {
            write!(f, "{} B", self.0)
        } else {
            write!(f, "{v:.1} {unit}")
        }
    }
}
