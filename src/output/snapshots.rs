//! The snapshots/ folder: one `NNNNNN.json` ([`crate::model::snapshot::Snapshot`]) per frame, named
//! by compressive step.

use std::path::{Path, PathBuf};

use crate::base::error::{Error, Result};
use crate::model::snapshot::Snapshot;

pub const DIR: &str = "snapshots";

/// The file of compressive step `cs`.
pub fn file(dir: &Path, cs: u64) -> PathBuf {
    dir.join(DIR).join(format!("{cs:06}.json"))
}

/// Every snapshot of a run folder, in compressive-step order.
pub fn list(dir: &Path) -> Result<Vec<PathBuf>> {
    let snaps = dir.join(DIR);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&snaps)
        .map_err(super::read_error(&snaps))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(Error::Malformed {
            what: "run folder",
            path: snaps,
            message: "holds no snapshots (*.json)".into(),
        });
    }
    Ok(files)
}

/// The snapshot of compressive step `cs`, refused with the steps there are when it is missing.
pub fn of_step(dir: &Path, cs: u64) -> Result<PathBuf> {
    let all = list(dir)?;
    let want = file(dir, cs);
    if all.contains(&want) {
        return Ok(want);
    }
    let have: Vec<String> = all
        .iter()
        .filter_map(|p| {
            p.file_stem()
                .map(|s| s.to_string_lossy().trim_start_matches('0').to_string())
        })
        .collect();
    Err(Error::Flag {
        flag: "--step".into(),
        value: cs.to_string(),
        allowed: format!(
            "a compressive step with a snapshot; there are: {}",
            have.join(", ")
        ),
    })
}

/// The last snapshot of a run folder, with its path.
pub fn last(dir: &Path) -> Result<(PathBuf, Snapshot)> {
    let last = list(dir)?.pop().expect("list refuses an empty folder");
    let snap = Snapshot::load(&last)?;
    Ok((last, snap))
}
