//! Every run's two final pictures: final_order.png (the compaction-order view of the final
//! state) and final_analysis.png (the band analysis drawn over the final frame).

use std::path::{Path, PathBuf};

use super::frame::write_png;
use super::{order, overlay, ColorBy, FrameStyle, Frames};
use crate::band::run_band;
use crate::base::error::Result;
use crate::model::records::Event;
use crate::model::setup::Setup;
use crate::model::snapshot::Snapshot;

/// Writes both into `out_dir`, with the run's renderer where it has one.
pub fn write(
    setup: &Setup,
    out_dir: &Path,
    snap: &Snapshot,
    events: &[Event],
    band: &run_band::BandReport,
    frames: Option<&Frames>,
    style: FrameStyle,
) -> Result<()> {
    let still;
    let frames = match frames {
        Some(f) => f,
        None => {
            still = Frames::still(snap.extent_mm, style)?;
            &still
        }
    };
    let first = order::first_compaction_steps(setup, events);
    final_order_png_with(frames, out_dir, snap, &first)?;
    overlay::final_analysis_png_with(frames, out_dir, snap, band)?;
    Ok(())
}

/// Writes both for a finished run's folder, from its last snapshot and its events (for a
/// folder of a run from before these pictures).
pub fn write_for_folder(dir: &Path, style: FrameStyle) -> Result<()> {
    let setup = crate::output::resolved::setup_of(dir)?;
    let (_, snap) = crate::output::snapshots::last(dir)?;
    let events = crate::output::events::read(dir)?;
    let rows = crate::output::stress_strain::read(dir)?;
    let band = run_band::analyze(&setup, &snap, &rows, &events);
    write(&setup, dir, &snap, &events, &band, None, style)
}

/// Writes `out_dir/final_order.png`: the snapshot in the order view at `style.width` (its
/// `color_by` and `bonds` are ignored: no broken bonds, the colours are the point), the colour map from the first to the last first compaction. Opens
/// its own renderer; [`final_order_png_with`] reuses a run's.
pub fn final_order_png(
    out_dir: &Path,
    setup: &Setup,
    snap: &Snapshot,
    first_cs: &[Option<u64>],
    style: FrameStyle,
) -> Result<PathBuf> {
    debug_assert_eq!(first_cs.len(), setup.lattice.len(), "one step per element");
    let frames = Frames::still(snap.extent_mm, style)?;
    final_order_png_with(&frames, out_dir, snap, first_cs)
}

/// [`final_order_png`] with the renderer of a run's frames (any colouring, same width).
pub fn final_order_png_with(
    frames: &Frames,
    out_dir: &Path,
    snap: &Snapshot,
    first_cs: &[Option<u64>],
) -> Result<PathBuf> {
    let path = out_dir.join(order::FINAL_ORDER);
    order_png(frames, &path, snap, first_cs)?;
    Ok(path)
}

/// The order view of `snap` into `path`, over the colour map of `frames`' style (its
/// `order_range`, else the first compactions' own span).
pub fn order_png(
    frames: &Frames,
    path: &Path,
    snap: &Snapshot,
    first_cs: &[Option<u64>],
) -> Result<()> {
    let order = order::OrderColors::in_range(first_cs.to_vec(), frames.style().order_range);
    let rgb = frames.image_with(snap, ColorBy::Order, Some(&order), false)?;
    let (w, h) = frames.size();
    write_png(path, w, h, &rgb, png::Compression::Fast)
}
