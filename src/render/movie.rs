//! band.gif: the frames at half size, appended as they are rendered.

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
        let mut frame = gif::Frame::from_rgb_speed(w as u16, h as u16, &small, 20);
        frame.delay = 12;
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
