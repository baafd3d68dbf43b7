//! Which files make a folder a run's, and claiming a folder for a new run.

use std::path::Path;

use crate::error::{Error, Result};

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

/// Makes `out_dir` this run's own: refused while it holds another run's outputs, unless
/// `force`, which removes them (and only them) first.
pub fn claim(out_dir: &Path, force: bool) -> Result<()> {
    let found: Vec<&str> = RUN_OUTPUTS
        .iter()
        .copied()
        .filter(|n| out_dir.join(n).exists())
        .collect();
    if found.is_empty() {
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
    Ok(())
}
