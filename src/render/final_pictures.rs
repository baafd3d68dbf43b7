//! Every run's two final pictures: final_order.png (the compaction-order view of the final
//! state) and final_analysis.png (the band analysis drawn over the final frame).

use std::path::Path;

use super::{order, overlay, FrameStyle, Frames};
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
    order::final_order_png_with(frames, out_dir, snap, &first)?;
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
