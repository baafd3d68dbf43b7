//! Files written whole through a temporary and a rename, read with errors that name them: the
//! primitives every writer of a run folder uses (the checkpoint, the snapshots, the frames, the
//! VTK, the CSVs), at the bottom of the module graph.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::base::error::{Error, Result};

/// Writes `text` to `path` through a temporary file and a rename, so a reader (or an
/// interrupted run) never sees half a file.
pub fn write(path: &Path, text: &str) -> Result<()> {
    write_bytes(path, text.as_bytes())
}

/// [`write`](fn@write) for bytes.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temp_beside(path);
    let err = |source| Error::Output {
        path: path.to_path_buf(),
        source,
    };
    let written = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if written.is_err() {
        // A full disk leaves no half-written temporary behind.
        let _ = std::fs::remove_file(&tmp);
    }
    written.map_err(err)
}

/// What every temporary file's name ends with (its name also starts with a dot).
pub const TEMP_SUFFIX: &str = ".tmp";

/// A temporary name beside `path` that no other writer uses: `.NAME.PID.N.tmp`, this
/// process's id and a counter, so two writers of one file (two threads, or two processes
/// where a lock was bypassed) never write into each other's temporary.
pub fn temp_beside(path: &Path) -> PathBuf {
    static N: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .map_or("out".into(), |n| n.to_string_lossy().into_owned());
    let n = N.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!(".{name}.{}.{n}{TEMP_SUFFIX}", std::process::id()))
}

/// Whether `name` is one of [`temp_beside`]'s (or an earlier cbdem's `.NAME.tmp`).
pub fn is_temp(name: &str) -> bool {
    name.starts_with('.') && name.ends_with(TEMP_SUFFIX)
}

/// Removes every temporary file from `dir` and its subfolders (one level: frames/,
/// snapshots/, vtu/): those of a killed writer, which only the folder's owner may remove.
/// The number removed.
pub fn sweep_temps(dir: &Path) -> Result<usize> {
    let mut removed = 0;
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(0);
    };
    for e in entries.flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if p.is_dir() && !name.starts_with('.') {
            let Ok(inner) = std::fs::read_dir(&p) else {
                continue;
            };
            for f in inner.flatten() {
                if is_temp(&f.file_name().to_string_lossy()) {
                    remove(&f.path())?;
                    removed += 1;
                }
            }
        } else if is_temp(&name) {
            remove(&p)?;
            removed += 1;
        }
    }
    Ok(removed)
}

fn remove(p: &Path) -> Result<()> {
    match std::fs::remove_file(p) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::Output {
            path: p.to_path_buf(),
            source: e,
        }),
        _ => Ok(()),
    }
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
