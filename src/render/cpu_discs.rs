//! The discs of a frame rasterised on the CPU (tiny-skia), for a machine where no GPU adapter
//! opens (a CPU cluster node) or on request (`--renderer cpu`).
//!
//! It draws what `shaders/render.wgsl` draws: each disc in order over the ones before, its rim
//! (about 1.2 px) at 0.45 of its colour, its colour written as it is (no blending, as the
//! render pass has none), without antialiasing, each pixel coloured by whether its centre lies
//! inside, so that a CPU frame differs from a GPU one only where a circle's edge passes within
//! rounding of a pixel centre (tests/render.rs measures how many pixels that is).

use tiny_skia::{BlendMode, Color, FillRule, Paint, PathBuilder, Pixmap, Transform};

use super::discs::{Disc, RIM_PX, RIM_SHADE};
use crate::base::error::{Error, Result};

/// Frames of `width`×`height` drawn on the CPU.
pub struct CpuDiscs {
    width: u32,
    height: u32,
}

impl CpuDiscs {
    pub fn new(width: u32, height: u32) -> CpuDiscs {
        CpuDiscs { width, height }
    }

    /// Renders `discs` on a white background; returns tightly packed RGBA rows, as
    /// [`super::discs::DiscRenderer::render`] does.
    pub fn render(&self, discs: &[Disc]) -> Result<Vec<u8>> {
        let mut pixmap = Pixmap::new(self.width, self.height).ok_or_else(|| {
            Error::Gpu(format!(
                "a {}×{} frame is too large to draw on the CPU",
                self.width, self.height
            ))
        })?;
        pixmap.fill(Color::WHITE);
        let mut paint = Paint {
            blend_mode: BlendMode::Source,
            anti_alias: false,
            ..Paint::default()
        };
        for d in discs {
            // The shader's rim: the part of the disc beyond 1 − 1.2 / r of its radius.
            let rim = 1.0 - RIM_PX / d.radius.max(1.0);
            let [r, g, b, a] = d.color;
            let dark = Color::from_rgba(r * RIM_SHADE, g * RIM_SHADE, b * RIM_SHADE, 1.0);
            let own = Color::from_rgba(r, g, b, a);
            for (radius, color) in [(d.radius, dark), (d.radius * rim, own)] {
                let (Some(path), Some(color)) = (
                    PathBuilder::from_circle(d.center[0], d.center[1], radius),
                    color,
                ) else {
                    continue;
                };
                paint.set_color(color);
                pixmap.fill_path(
                    &path,
                    &paint,
                    FillRule::Winding,
                    Transform::identity(),
                    None,
                );
            }
        }
        // Opaque everywhere the discs are (alpha 1), so the premultiplied pixels are the
        // straight ones the GPU path returns.
        Ok(pixmap.take())
    }
}
