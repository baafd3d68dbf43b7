//! What draws a frame's discs: the wgpu render pass ([`DiscRenderer`]) or the CPU
//! ([`CpuDiscs`]), chosen by [`Renderer`]. With `auto`, a machine where no adapter opens still
//! gets every picture, drawn on the CPU, and the reason is kept for the run to report.

use super::cpu_discs::CpuDiscs;
use super::discs::{Disc, DiscRenderer};
use crate::base::error::Result;
use crate::base::style::Renderer;

pub enum Rasteriser {
    Gpu(DiscRenderer),
    Cpu(CpuDiscs),
}

impl Rasteriser {
    /// The rasteriser `choice` asks for, frames of `width`×`height`; `open_gpu` opens the GPU
    /// one. Under `auto` a GPU that does not open falls back to the CPU, and the second value
    /// says why.
    pub fn choose(
        choice: Renderer,
        width: u32,
        height: u32,
        open_gpu: impl FnOnce(u32, u32) -> Result<DiscRenderer>,
    ) -> Result<(Rasteriser, Option<String>)> {
        Ok(match choice {
            Renderer::Cpu => (Rasteriser::Cpu(CpuDiscs::new(width, height)), None),
            Renderer::Gpu => (Rasteriser::Gpu(open_gpu(width, height)?), None),
            // A software adapter (lavapipe) draws slower than tiny-skia and its render threads
            // take the cores from the run's team: measured on the 2-core VM, 36 frames of the
            // small model took 0.84–0.94 s on lavapipe against 0.71–0.77 s on the CPU.
            Renderer::Auto => match open_gpu(width, height) {
                Ok(gpu) if gpu.is_software() => {
                    (Rasteriser::Cpu(CpuDiscs::new(width, height)), None)
                }
                Ok(gpu) => (Rasteriser::Gpu(gpu), None),
                Err(e) => (
                    Rasteriser::Cpu(CpuDiscs::new(width, height)),
                    Some(format!("pictures drawn on the CPU: {e}")),
                ),
            },
        })
    }

    /// Tightly packed RGBA rows of `discs` on white.
    pub fn render(&self, discs: &[Disc]) -> Result<Vec<u8>> {
        match self {
            Rasteriser::Gpu(r) => r.render(discs),
            Rasteriser::Cpu(r) => r.render(discs),
        }
    }

    /// "gpu" or "cpu", for the summary.
    pub fn kind(&self) -> &'static str {
        match self {
            Rasteriser::Gpu(_) => "gpu",
            Rasteriser::Cpu(_) => "cpu",
        }
    }
}
