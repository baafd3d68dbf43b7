//! The library's error type: every message names the field, the step or the limit concerned.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("cannot read scene file {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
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
    #[error("GPU: {0}")]
    Gpu(String),
    #[error("two scenes of the sweep are named {name:?}: {first} and {second}; each needs its own `name`")]
    DuplicateName {
        name: String,
        first: PathBuf,
        second: PathBuf,
    },
    #[error("output folder {path} holds another run's outputs ({found}); pass --force to clear them first")]
    FolderInUse { path: PathBuf, found: String },
    #[error("output {path}: {source}")]
    Output {
        path: PathBuf,
        source: std::io::Error,
    },
}

pub type Result<T> = std::result::Result<T, Error>;
