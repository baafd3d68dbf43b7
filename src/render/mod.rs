//! Pictures of a run: frames (discs drawn on the GPU, or on the CPU where no adapter opens) with overlays, the GIF movie, the stress–strain plot,
//! the compaction-order view ([`order`]) and the band analysis drawn over the final frame ([`overlay`]).

pub mod colors;
pub mod cpu_discs;
pub mod discs;
pub mod final_pictures;
pub mod frame;
pub mod movie;
pub mod order;
pub mod overlay;
pub mod plot;
pub mod rasteriser;
pub mod replay;

pub use frame::{ColorBy, FrameStyle, Frames};

/// Registers the embedded DejaVu Sans as plotters' "sans-serif", once.
pub(crate) fn fonts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        use plotters::style::FontStyle;
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}
