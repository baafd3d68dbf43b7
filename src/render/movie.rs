//! band.gif: the frames at half size, appended as they are rendered.
//!
//! Each frame has a palette of its own: the colours the legend and the state colouring use,
//! reserved exactly ([`RESERVED`]), then the frame's other colours exactly where they fit,
//! else NeuQuant's choice for the rest. Quantised alone, a
//! colour few pixels have (the legend's "compacted twice" swatch before any element has
//! compacted twice) is merged into a neighbour and the legend shows the wrong colour.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::base::error::{Error, Result};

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

    /// Adds an RGB frame of the full size, at half size: every other pixel of every other row,
    /// so that the movie's colours are the frame's own (a 2×2 average blends the edges of
    /// discs into new colours, past the 256 a GIF palette holds, and then needs the
    /// quantiser, which was a frame's largest cost).
    pub fn add(&mut self, rgb: &[u8]) -> Result<()> {
        let (w, h) = (self.width / 2, self.height / 2);
        let mut small = Vec::with_capacity((w * h * 3) as usize);
        let stride = (self.width * 3) as usize;
        for y in 0..h as usize {
            let row = &rgb[2 * y * stride..];
            for x in 0..w as usize {
                small.extend_from_slice(&row[6 * x..6 * x + 3]);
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
    use super::colors::{INTACT_COLOR, ONCE, SEED, TWICE};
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

/// One GIF frame of `rgb` (`w`×`h`): [`RESERVED`] first in its palette, then the frame's
/// other colours exactly where they fit in 256, else NeuQuant's choice for the rest; a pixel
/// of a reserved colour keeps it exactly.
pub fn quantised(w: u16, h: u16, rgb: &[u8]) -> gif::Frame<'static> {
    let (palette, indices) = exact(rgb).unwrap_or_else(|| neuquant(rgb));
    let mut frame = gif::Frame::from_palette_pixels(w, h, indices, palette, None);
    frame.delay = 12;
    frame
}

/// The index of `c` among `colours`, looked up from the last pixel's first: a frame is runs
/// of one colour, so most pixels cost one comparison.
fn lookup(colours: &[[u8; 3]], c: [u8; 3], last: &mut (usize, [u8; 3])) -> Option<usize> {
    if last.1 == c {
        return Some(last.0);
    }
    let i = colours.iter().position(|&k| k == c)?;
    *last = (i, c);
    Some(i)
}

/// The palette of every colour in `rgb` (the reserved ones first) and its indices, where
/// there are 256 or fewer: a frame of flat discs and a legend has far fewer, and needs no
/// quantiser (NeuQuant was a frame's largest cost).
fn exact(rgb: &[u8]) -> Option<(Vec<u8>, Vec<u8>)> {
    let mut colours: Vec<[u8; 3]> = RESERVED.to_vec();
    let mut last = (0, RESERVED[0]);
    let mut indices = Vec::with_capacity(rgb.len() / 3);
    for p in rgb.chunks(3) {
        let c = [p[0], p[1], p[2]];
        let i = match lookup(&colours, c, &mut last) {
            Some(i) => i,
            None if colours.len() < 256 => {
                colours.push(c);
                last = (colours.len() - 1, c);
                colours.len() - 1
            }
            None => return None,
        };
        indices.push(i as u8);
    }
    Some((colours.into_iter().flatten().collect(), indices))
}

/// [`RESERVED`] and NeuQuant's colours for the rest (a frame of more than 256 colours),
/// NeuQuant learning from the other pixels alone: the reserved ones are kept as they are.
fn neuquant(rgb: &[u8]) -> (Vec<u8>, Vec<u8>) {
    let mut last = (0, RESERVED[0]);
    let reserved: Vec<Option<usize>> = rgb
        .chunks(3)
        .map(|p| lookup(&RESERVED, [p[0], p[1], p[2]], &mut last))
        .collect();
    let others: Vec<u8> = rgb
        .chunks(3)
        .zip(&reserved)
        .filter(|(_, r)| r.is_none())
        .flat_map(|(p, _)| [p[0], p[1], p[2], 255])
        .collect();
    // Speed 20 of 1..30, as the movie used before: a frame's palette costs milliseconds.
    let nq = color_quant::NeuQuant::new(20, 256 - RESERVED.len(), &others);
    let mut palette: Vec<u8> = RESERVED.iter().flatten().copied().collect();
    palette.extend(nq.color_map_rgb());
    let indices: Vec<u8> = rgb
        .chunks(3)
        .zip(&reserved)
        .map(|(p, r)| match r {
            Some(i) => *i as u8,
            None => (RESERVED.len() + nq.index_of(&[p[0], p[1], p[2], 255])) as u8,
        })
        .collect();
    (palette, indices)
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

#[cfg(test)]
mod exact_tests {
    use super::*;

    /// A frame of few colours keeps every one exactly, with no quantiser; one of more than
    /// 256 falls back to NeuQuant with the reserved colours kept.
    #[test]
    fn a_frame_of_few_colours_is_kept_exactly() {
        let (w, h) = (40u16, 10u16);
        let colours = [[255, 255, 255], [10, 200, 30], RESERVED[2], [1, 2, 3]];
        let rgb: Vec<u8> = (0..w as usize * h as usize)
            .flat_map(|i| colours[(i / 7) % colours.len()])
            .collect();
        let frame = quantised(w, h, &rgb);
        let palette = frame.palette.as_ref().unwrap();
        assert!(palette.len() <= 3 * (RESERVED.len() + colours.len()));
        for (i, px) in rgb.chunks(3).enumerate() {
            let k = frame.buffer[i] as usize;
            assert_eq!(&palette[3 * k..3 * k + 3], px, "pixel {i}");
        }
        let many: Vec<u8> = (0..300u32)
            .flat_map(|i| [i as u8, (i >> 8) as u8, 7])
            .collect();
        assert!(exact(&many).is_none());
    }
}
