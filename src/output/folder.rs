//! Which files make a folder a run's, and claiming a folder for a new run.

use std::path::Path;

use super::lock::FolderLock;
use crate::base::error::{Error, Result};

/// What a run writes into its folder; another run's copies of these make the folder taken.
pub const RUN_OUTPUTS: [&str; 18] = [
    "resolved.toml",
    "checkpoint.bin",
    "summary.json",
    "stress_strain.csv",
    "events.csv",
    "tip.csv",
    "stress_strain.png",
    "band.gif",
    "band_stress.gif",
    "band_order.gif",
    "frames",
    "frames_stress",
    "frames_order",
    "final_order.png",
    "final_analysis.png",
    "snapshots",
    "vtu",
    "run.pvd",
];

/// Makes the locked folder this run's own: refused while it holds another run's outputs,
/// unless `force`, which removes them (and only them) first, with every temporary file a
/// killed writer left.
pub fn claim(lock: &FolderLock, force: bool) -> Result<()> {
    let out_dir = lock.dir();
    let found: Vec<&str> = RUN_OUTPUTS
        .iter()
        .copied()
        .filter(|n| out_dir.join(n).exists())
        .collect();
    if found.is_empty() {
        super::sweep_temps(out_dir)?;
        return Ok(());
    }
    if !force {
        return Err(Error::FolderInUse {
            path: out_dir.to_path_buf(),
            found: found.join(", "),
        });
    }
    for n in found {
        let p = out_dir.join(n);
        let r = if p.is_dir() {
            std::fs::remove_dir_all(&p)
        } else {
            std::fs::remove_file(&p)
        };
        r.map_err(|source| Error::Output { path: p, source })?;
    }
    super::sweep_temps(out_dir)?;
    Ok(())
}

/// The bytes of the run outputs in `out_dir` (what [`claim`] with `force` removes).
pub fn outputs_bytes(out_dir: &Path) -> u64 {
    fn size(p: &Path) -> u64 {
        match std::fs::symlink_metadata(p) {
            Ok(m) if m.is_dir() => std::fs::read_dir(p)
                .map(|d| d.flatten().map(|e| size(&e.path())).sum())
                .unwrap_or(0),
            Ok(m) => m.len(),
            Err(_) => 0,
        }
    }
    RUN_OUTPUTS.iter().map(|n| size(&out_dir.join(n))).sum()
}

/// Whether `out_dir` holds any of a run's outputs (an empty or new folder does not).
pub fn holds_outputs(out_dir: &Path) -> bool {
    RUN_OUTPUTS.iter().any(|n| out_dir.join(n).exists())
}

/// The folder name of replica `seed` of scene `base` (`small_k2`, 3 → `small_k2_r3`), as
/// `sweep --replicas` names them.
pub fn replica_name(base: &str, seed: u64) -> String {
    format!("{base}_r{seed}")
}

/// The base scene name of a replica folder (`small_k2_r3` → `small_k2`), or the name itself.
pub fn replica_base(name: &str) -> &str {
    match name.rsplit_once("_r") {
        Some((base, seed)) if !seed.is_empty() && seed.bytes().all(|b| b.is_ascii_digit()) => base,
        _ => name,
    }
}
