//! Owning a run folder while it is used: an exclusive advisory lock (`flock`) on
//! `.cbdem.lock` in the folder, taken before anything in it is checked or written and held
//! for the life of the [`FolderLock`] (the process, for a run). The kernel drops the lock when
//! its holder exits, however it exits, so the lock of a dead process never blocks; the PID in
//! the file only names the holder in the refusal.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use crate::base::error::{Error, Result};

/// The lock file's name in a run folder.
pub const FILE: &str = ".cbdem.lock";

/// A run folder held by this process; dropping it releases the folder.
#[derive(Debug)]
pub struct FolderLock {
    // Held for its lock: closing the file releases it.
    _file: File,
    dir: PathBuf,
}

impl FolderLock {
    /// Creates `dir` if need be and takes its lock: refused at once, naming the folder and the
    /// holder's PID, while another process holds it; refused where `dir` is a file.
    pub fn take(dir: &Path) -> Result<FolderLock> {
        if dir.exists() && !dir.is_dir() {
            return Err(Error::NotAFolder {
                path: dir.to_path_buf(),
            });
        }
        // A symbolic link to nothing: creating the folder would fail with a bare "File exists".
        if !dir.exists() && std::fs::symlink_metadata(dir).is_ok_and(|m| m.is_symlink()) {
            return Err(Error::Output {
                path: dir.to_path_buf(),
                source: std::io::Error::other(
                    "the output folder is a symbolic link to a folder that does not exist: create its target, or remove the link",
                ),
            });
        }
        super::create_dir(dir)?;
        let path = dir.join(FILE);
        let out = |source| Error::Output {
            path: path.clone(),
            source,
        };
        // Never written through a link: the lock file's first bytes take the PID, and a link
        // planted in its place would have them overwrite its target's (issue 32).
        if std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_symlink()) {
            return Err(out(std::io::Error::other(
                "the folder's lock file is a symbolic link; cbdem does not write through it (remove the link)",
            )));
        }
        let mut options = std::fs::OpenOptions::new();
        options.read(true).write(true).create(true).truncate(false);
        #[cfg(unix)]
        {
            use std::os::unix::fs::OpenOptionsExt;
            options.custom_flags(libc::O_NOFOLLOW);
        }
        let mut file = options.open(&path).map_err(out)?;
        if !try_lock(&file).map_err(out)? {
            let mut text = String::new();
            let _ = file.read_to_string(&mut text);
            return Err(Error::FolderLocked {
                path: dir.to_path_buf(),
                holder: text.trim().parse().ok(),
            });
        }
        write_pid(&file).map_err(out)?;
        Ok(FolderLock {
            _file: file,
            dir: dir.to_path_buf(),
        })
    }

    /// The folder held.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

/// Ours now: the PID for whoever is refused next, in one write of a fixed width, so a reader
/// never finds the file emptied between a truncation and the write.
#[cfg(unix)]
fn write_pid(file: &File) -> std::io::Result<()> {
    use std::os::unix::fs::FileExt;
    file.write_all_at(format!("{:>10}\n", std::process::id()).as_bytes(), 0)
}

#[cfg(not(unix))]
fn write_pid(_file: &File) -> std::io::Result<()> {
    Ok(())
}

/// Takes `file`'s exclusive lock without waiting: `false` where another holds it.
#[cfg(unix)]
fn try_lock(file: &File) -> std::io::Result<bool> {
    use std::os::fd::AsRawFd;
    // SAFETY: flock on a file descriptor this `File` owns and keeps open.
    let r = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if r == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
        Ok(false)
    } else {
        Err(e)
    }
}

/// Elsewhere a folder is not locked (two runs into one folder are the user's to avoid).
#[cfg(not(unix))]
fn try_lock(_file: &File) -> std::io::Result<bool> {
    Ok(true)
}
