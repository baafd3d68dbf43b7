//! What a run's pictures show and how large: the frame style a run records in its
//! resolved.toml and every picture of it is drawn with (by [`crate::render`]).

/// What the disc colours show.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum ColorBy {
    /// Intact, compacted once, compacted twice (or more), seed.
    State,
    /// Element σyy (Love–Weber), MPa.
    Stress,
    /// Compressive step of each element's first compaction (viridis); intact grey, seeds
    /// ringed.
    // The frames need the first-compaction steps for this (`Frames::set_order`).
    Order,
}

/// What draws the discs of a frame (the overlays, legends and plots are drawn on the CPU
/// always, with plotters).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Renderer {
    /// A hardware GPU adapter (the engine's device, or the one asked for); the CPU on a
    /// software adapter (lavapipe: slower, and its threads compete with the run's), and
    /// without one, with a note.
    #[default]
    Auto,
    /// A GPU adapter; a run with frames and without one is refused before it starts.
    Gpu,
    /// The CPU (tiny-skia), with no adapter opened for pictures.
    Cpu,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FrameStyle {
    /// Image width in pixels (the height follows the model's aspect).
    pub width: u32,
    pub color_by: ColorBy,
    /// Draw broken bonds as short segments.
    pub bonds: bool,
    /// What draws the discs (a folder from before this field draws them as `auto` does).
    #[serde(default)]
    pub renderer: Renderer,
    /// The order view's colour map from this compressive step to that one, so that the order
    /// pictures of several runs compare (default: a movie spans the run, final_order.png its
    /// first and last first compaction).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub order_range: Option<[u64; 2]>,
}

impl Default for FrameStyle {
    fn default() -> FrameStyle {
        FrameStyle {
            width: 1600,
            color_by: ColorBy::State,
            bonds: true,
            renderer: Renderer::Auto,
            order_range: None,
        }
    }
}
