//! band.gif: the frames at half size, appended as they are rendered.
//!
//! Each frame has a palette of its own: the colours the legend and the state colouring use,
//! reserved exactly ([`RESERVED`]), and NeuQuant's choice for the rest. Quantised alone, a
//! colour few pixels have (the legend's "compacted twice" swatch before any element has
//! compacted twice) is merged into a neighbour and the legend shows the wrong colour.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

pub struct Movie {
    encoder: gif::Encoder<BufWriter<File>>,
    path: PathBuf,
    width: u32,
    height: u32,
}

fn gif_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Output {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    }
}

impl Movie {
    /// A looping GIF for frames of `width` × `height` (stored at half size).
    pub fn create(path: &Path, width: u32, height: u32) -> Result<Movie> {
        let file = File::create(path).map_err(|source| Error::Output {
            path: path.to_path_buf(),
            source,
        })?;
        let (w, h) = (width / 2, height / 2);
        let mut encoder = gif::Encoder::new(BufWriter::new(file), w as u16, h as u16, &[])
            .map_err(|e| gif_err(path, e))?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(|e| gif_err(path, e))?;
        Ok(Movie {
            encoder,
            path: path.to_path_buf(),
            width,
            height,
        })
    }

    /// Adds an RGB frame of the full size.
    pub fn add(&mut self, rgb: &[u8]) -> Result<()> {
        let (w, h) = (self.width / 2, self.height / 2);
        // 2×2 box filter down to half size.
        let mut small = Vec::with_capacity((w * h * 3) as usize);
        let stride = (self.width * 3) as usize;
        for y in 0..h as usize {
            for x in 0..w as usize {
                for c in 0..3 {
                    let at = |dy: usize, dx: usize| {
                        rgb[(2 * y + dy) * stride + (2 * x + dx) * 3 + c] as u32
                    };
                    small.push(((at(0, 0) + at(0, 1) + at(1, 0) + at(1, 1) + 2) / 4) as u8);
                }
            }
        }
        let frame = quantised(w as u16, h as u16, &small);
        self.encoder
            .write_frame(&frame)
            .map_err(|e| gif_err(&self.path, e))
    }

    pub fn finish(self) -> Result<()> {
        let path = self.path.clone();
        self.encoder.into_inner().map_err(|e| gif_err(&path, e))?;
        Ok(())
    }
}

/// The colours every frame's palette holds exactly: white, the overlay's black and greys, the
/// state colours and their rims, the order view's intact grey.
pub const RESERVED: [[u8; 3]; 14] = {
    use super::frame::{INTACT_COLOR, ONCE, SEED, TWICE};
    const fn rim(c: [u8; 3]) -> [u8; 3] {
        // The disc rim of render.wgsl (super::discs::RIM_SHADE = 0.45 of the colour), rounded
        // half up in whole numbers.
        [
            ((c[0] as u32 * 45 + 50) / 100) as u8,
            ((c[1] as u32 * 45 + 50) / 100) as u8,
            ((c[2] as u32 * 45 + 50) / 100) as u8,
        ]
    }
    [
        [255, 255, 255],
        [0, 0, 0],
        [60, 60, 60],
        INTACT_COLOR,
        ONCE,
        TWICE,
        SEED,
        rim(INTACT_COLOR),
        rim(ONCE),
        rim(TWICE),
        rim(SEED),
        super::order::ORDER_INTACT,
        rim(super::order::ORDER_INTACT),
        [128, 128, 128],
    ]
};

/// One GIF frame of `rgb` (`w`×`h`): [`RESERVED`] first in its palette, NeuQuant's colours
/// for the rest; a pixel of a reserved colour keeps it exactly.
pub fn quantised(w: u16, h: u16, rgb: &[u8]) -> gif::Frame<'static> {
    let rgba: Vec<u8> = rgb
        .chunks(3)
        .flat_map(|p| [p[0], p[1], p[2], 255])
        .collect();
    // Speed 20 of 1..30, as the movie used before: a frame's palette costs milliseconds.
    let nq = color_quant::NeuQuant::new(20, 256 - RESERVED.len(), &rgba);
    let mut palette: Vec<u8> = RESERVED.iter().flatten().copied().collect();
    palette.extend(nq.color_map_rgb());
    let exact: std::collections::HashMap<[u8; 3], u8> = RESERVED
        .iter()
        .enumerate()
        .map(|(i, &c)| (c, i as u8))
        .collect();
    let indices: Vec<u8> = rgba
        .chunks(4)
        .map(|p| match exact.get(&[p[0], p[1], p[2]]) {
            Some(&i) => i,
            None => (RESERVED.len() + nq.index_of(p)) as u8,
        })
        .collect();
    let mut frame = gif::Frame::from_palette_pixels(w, h, indices, palette, None);
    frame.delay = 12;
    frame
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame of a smooth gradient with a small patch of each reserved colour: the patches
    /// come back exactly, where NeuQuant alone merges a rare colour into its neighbours.
    #[test]
    fn reserved_colours_survive_among_many() {
        let (w, h) = (256u16, 64u16);
        let mut rgb = Vec::with_capacity(w as usize * h as usize * 3);
        for y in 0..h as u32 {
            for x in 0..w as u32 {
                rgb.extend([x as u8, (y * 4) as u8, (255 - x) as u8]);
            }
        }
        for (k, c) in RESERVED.iter().enumerate() {
            let at = (10 * w as usize + 4 + 12 * k) * 3;
            rgb[at..at + 3].copy_from_slice(c);
        }
        let frame = quantised(w, h, &rgb);
        let palette = frame.palette.as_ref().unwrap();
        for (k, c) in RESERVED.iter().enumerate() {
            let i = frame.buffer[10 * w as usize + 4 + 12 * k] as usize;
            assert_eq!(&palette[3 * i..3 * i + 3], c, "reserved colour {k}");
        }
        // Without the reservation the rare colours are lost: the test can tell.
        let plain = gif::Frame::from_rgb_speed(w, h, &rgb, 10);
        let p = plain.palette.as_ref().unwrap();
        let lost = RESERVED.iter().enumerate().filter(|(k, c)| {
            let i = plain.buffer[10 * w as usize + 4 + 12 * k] as usize;
            &&p[3 * i..3 * i + 3] != c
        });
        assert!(
            lost.count() > 0,
            "NeuQuant alone keeps every rare colour here"
        );
    }
}
