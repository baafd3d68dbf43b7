//! The run folder's files: one module per file, its writer and its reader side by side, so
//! the schema of each file is written down once.
//!
//! | file | module |
//! |---|---|
//! | resolved.toml | [`resolved`] |
//! | stress_strain.csv | [`stress_strain`] |
//! | events.csv | [`events`] |
//! | summary.json | [`summary`] |
//! | the two CSVs while a run goes | [`stream`] |
//! | which files make a folder a run's | [`folder`] |

pub mod events;
pub mod folder;
pub mod resolved;
pub mod snapshots;
pub mod stream;
pub mod stress_strain;
pub mod summary;

use std::path::Path;

use crate::error::{Error, Result};

/// Writes `text` to `path` through a temporary file and a rename, so a reader (or an
/// interrupted run) never sees half a file.
pub fn write(path: &Path, text: &str) -> Result<()> {
    write_bytes(path, text.as_bytes())
}

/// [`write`] for bytes.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path
        .file_name()
        .map_or("out".into(), |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    let err = |source| Error::Output {
        path: path.to_path_buf(),
        source,
    };
    std::fs::write(&tmp, bytes).map_err(err)?;
    std::fs::rename(&tmp, path).map_err(err)
}

/// What a run folder's files are called in error messages.
pub(crate) const RUN_FILE: &str = "run folder file";

/// The error of reading a run folder's `path`.
pub(crate) fn read_error(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Read {
        what: RUN_FILE,
        path: path.to_path_buf(),
        source,
    }
}

/// Reads a run folder's file whole.
pub(crate) fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(read_error(path))
}

/// Creates `dir` (and its parents) for output.
pub fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Output {
        path: dir.to_path_buf(),
        source,
    })
}
