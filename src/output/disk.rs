//! What a run will write, estimated before it starts and checked against the free space at its
//! output folder, so that a run that cannot fit is refused with the numbers instead of failing
//! hours in. The per-item sizes are upper bounds measured on runs of the small model (618
//! elements, 1733 bonds; docs/model.md §7): a snapshot 112 kB, a compressed VTK frame 47 kB
//! (its three files; 136 kB raw), a 1600 × 531 frame 430 kB (0.51 B a pixel; 0.20 for a
//! 9 × 12 lattice's larger discs), its GIF frame 29 kB (0.034 B a pixel of the frame).

use std::path::Path;

use crate::base::error::{Bytes, Error, Result};
use crate::model::setup::Setup;

/// A snapshot's JSON per element and per bond.
const SNAPSHOT: (u64, u64) = (130, 30);
/// A VTK frame (its files) per element and per bond, compressed and raw.
const VTK_COMPRESSED: (u64, u64) = (40, 16);
const VTK_RAW: (u64, u64) = (120, 48);
/// A frame PNG per pixel (fast compression), and its GIF frame at half size per pixel.
const PNG_PER_PIXEL: f64 = 0.6;
const GIF_PER_PIXEL: f64 = 0.05;
/// A stress_strain.csv row, an events.csv line (one event per element, as the memory
/// estimate assumes).
const CSV_ROW: u64 = 160;
const EVENT_LINE: u64 = 200;

/// The environment variable that stands in for the free space at the output folder (bytes):
/// how the tests reach the refusal without filling a disk.
pub const FREE_VAR: &str = "CBDEM_DISK_FREE";

/// Bytes a run will write, by kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DiskEstimate {
    pub frames: u64,
    pub snapshots: u64,
    pub pictures: u64,
    pub vtk: u64,
    /// The checkpoint and the temporary it is written through.
    pub checkpoints: u64,
    pub csv: u64,
}

impl DiskEstimate {
    /// Compressive steps `from + 1 ..= total` of `setup`'s scene, a frame every `frames_every`
    /// (0: none) `width` pixels wide, with the VTK series if `vtk`, with checkpoints if
    /// `checkpoints`.
    pub fn of(
        setup: &Setup,
        from: u64,
        total: u64,
        frames_every: u64,
        width: u32,
        vtk: bool,
        checkpoints: bool,
    ) -> DiskEstimate {
        let (n, b) = (setup.lattice.len() as u64, setup.lattice.bonds.len() as u64);
        let per = |(e, k): (u64, u64)| e.saturating_mul(n).saturating_add(k.saturating_mul(b));
        let steps = total.saturating_sub(from);
        // A frame at every multiple, and one after the last step.
        let frames = steps.checked_div(frames_every).map_or(0, |n| n + 1);
        let aspect = setup.lattice.height / setup.lattice.width.max(f64::MIN_POSITIVE);
        let pixels = width as f64 * (width as f64 * aspect + 200.0);
        let picture = (pixels * (PNG_PER_PIXEL + GIF_PER_PIXEL)) as u64;
        let vtk_frame = match (vtk, setup.scene.output.vtk_compress) {
            (false, _) => 0,
            (true, true) => per(VTK_COMPRESSED),
            (true, false) => per(VTK_RAW),
        };
        let state = crate::model::setup::MemoryEstimate::of(&setup.scene).lattice_bytes
            / crate::model::setup::STATE_COPIES;
        let rows = total.saturating_mul(CSV_ROW);
        // A run with VTK from its start also saves the state before its first step (a
        // snapshot and a VTK frame), which the movie does not show.
        let saved = frames.saturating_add(u64::from(vtk && from == 0 && frames > 0));
        DiskEstimate {
            frames,
            snapshots: saved.saturating_mul(per(SNAPSHOT)),
            // The frames, and final_order.png and final_analysis.png.
            pictures: frames.saturating_add(2).saturating_mul(picture),
            vtk: saved.saturating_mul(vtk_frame),
            checkpoints: if checkpoints {
                2 * state.saturating_add(rows)
            } else {
                0
            },
            csv: rows.saturating_add(n.saturating_mul(EVENT_LINE)),
        }
    }

    pub fn total(&self) -> u64 {
        [
            self.snapshots,
            self.pictures,
            self.vtk,
            self.checkpoints,
            self.csv,
        ]
        .iter()
        .fold(0u64, |a, &b| a.saturating_add(b))
    }

    /// Refuses the run where the estimate exceeds `free` bytes at `dir` (`None`: unknown,
    /// accepted).
    pub fn check(&self, dir: &Path, free: Option<u64>) -> Result<()> {
        self.check_run(dir, free, false)
    }

    /// [`DiskEstimate::check`] for a new run or, `resuming`, a resumed one, whose frames and
    /// VTK are its run's: the advice names only what a resume can change.
    pub fn check_run(&self, dir: &Path, free: Option<u64>, resuming: bool) -> Result<()> {
        let Some(free) = free else { return Ok(()) };
        if self.total() <= free {
            return Ok(());
        }
        let kinds = [
            ("snapshots", self.snapshots),
            ("frames and pictures", self.pictures),
            ("the VTK series", self.vtk),
            ("checkpoints", self.checkpoints),
            ("the CSVs", self.csv),
        ];
        let parts: Vec<String> = kinds
            .iter()
            .filter(|(_, b)| *b > 0)
            .map(|(k, b)| format!("{k} {}", Bytes(*b)))
            .collect();
        let advice = if resuming {
            "free space (a resume keeps its run's frames and VTK; --checkpoint-every 0 leaves out the checkpoints)"
        } else if self.frames > 0 {
            "raise --frames-every (or output.frames_every), leave out --vtk, or free space"
        } else {
            "free space, or write elsewhere with --out"
        };
        Err(Error::Disk {
            path: dir.to_path_buf(),
            needed: Bytes(self.total()),
            available: Bytes(free),
            detail: format!("{} frames; {}; {advice}", self.frames, parts.join(", ")),
        })
    }
}

/// Free space for an unprivileged writer at `dir` (statvfs), or [`FREE_VAR`]'s value where set;
/// `None` where it cannot be read.
pub fn free_space(dir: &Path) -> Option<u64> {
    if let Some(v) = std::env::var(FREE_VAR)
        .ok()
        .and_then(|v| v.trim().parse().ok())
    {
        return Some(v);
    }
    statvfs_free(dir)
}

#[cfg(unix)]
fn statvfs_free(dir: &Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(dir.as_os_str().as_bytes()).ok()?;
    let mut s: libc::statvfs = unsafe { std::mem::zeroed() };
    // SAFETY: a valid NUL-terminated path and a statvfs struct to fill.
    if unsafe { libc::statvfs(c.as_ptr(), &mut s) } != 0 {
        return None;
    }
    (s.f_bavail as u64).checked_mul(s.f_frsize as u64)
}

#[cfg(not(unix))]
fn statvfs_free(_dir: &Path) -> Option<u64> {
    None
}
