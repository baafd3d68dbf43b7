//! `cbdem render`: frames drawn again from a run folder's snapshots, without re-running it.

use std::path::{Path, PathBuf};

use super::{FrameStyle, Frames};
use crate::base::error::Result;
use crate::model::snapshot::Snapshot;
use crate::output::snapshots;

/// What [`render_folder`] wrote.
#[derive(Debug, Clone)]
pub struct Replay {
    /// The frames written (one for a single step).
    pub frames: Vec<PathBuf>,
    /// The frame folder.
    pub folder: PathBuf,
    pub seconds: f64,
}

/// Renders every snapshot of `dir` in `style` (frames and the movie), or only that of
/// compressive step `step` (one frame, no movie).
pub fn render_folder(dir: &Path, step: Option<u64>, style: FrameStyle) -> Result<Replay> {
    let paths = match step {
        Some(s) => vec![snapshots::of_step(dir, s)?],
        None => snapshots::list(dir)?,
    };
    let first = Snapshot::load(&paths[0])?;
    let mut frames = Frames::new(dir, first.extent_mm, style, step.is_none())?;
    if style.color_by == super::ColorBy::Order {
        let setup = crate::output::resolved::setup_of(dir)?;
        let events = crate::output::events::read(dir)?;
        frames.set_order(super::order::OrderColors::in_range(
            super::order::first_compaction_steps(&setup, &events),
            style.order_range,
        ));
    }
    let mut written = Vec::new();
    for p in &paths {
        written.push(frames.frame(&Snapshot::load(p)?)?);
    }
    let seconds = frames.finish()?;
    Ok(Replay {
        frames: written,
        folder: dir.join(Frames::names(style.color_by).0),
        seconds,
    })
}
