//! One frame of band growth: discs from the GPU, then title, legend, scale bar, walls and bonds drawn over them.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::discs::{Disc, DiscRenderer};
use super::movie::Movie;
use super::order::{OrderColors, ORDER_INTACT};
use super::rasteriser::Rasteriser;
use crate::base::error::{Error, Result};
use crate::gpu::GpuContext;
use crate::model::snapshot::Snapshot;

pub use crate::base::style::{ColorBy, FrameStyle};

pub use super::colors::{INTACT_COLOR, ONCE, SEED, TWICE};

/// Title band, legend band and side margin at the reference width of 1600 px; every size in
/// the overlay scales with the frame's width over this.
const TOP: f64 = 70.0;
const BOTTOM: f64 = 100.0;
const MARGIN: f64 = 40.0;
const REFERENCE_WIDTH: f64 = 1600.0;

/// Pixel mapping of the model: x to the right, y up, 0 at the initial bottom-left corner.
#[derive(Debug, Clone, Copy)]
pub struct Layout {
    pub width: u32,
    pub height: u32,
    pub px_per_mm: f64,
    /// Overlay scale: width / 1600.
    pub scale: f64,
}

impl Layout {
    pub fn new(width: u32, extent_mm: [f64; 2]) -> Layout {
        let scale = width as f64 / REFERENCE_WIDTH;
        let px_per_mm = (width as f64 - 2.0 * MARGIN * scale) / extent_mm[0];
        let model = extent_mm[1] * px_per_mm;
        Layout {
            width,
            height: ((TOP + BOTTOM) * scale + model).ceil() as u32,
            px_per_mm,
            scale,
        }
    }

    fn margin(&self) -> f64 {
        MARGIN * self.scale
    }

    fn bottom(&self) -> f64 {
        BOTTOM * self.scale
    }

    /// Pixel position of a point given in mm.
    pub fn px(&self, x_mm: f64, y_mm: f64) -> (f64, f64) {
        (
            self.margin() + x_mm * self.px_per_mm,
            self.height as f64 - self.bottom() - y_mm * self.px_per_mm,
        )
    }

    /// [`Layout::px`] rounded to the pixel grid, for drawing over the frame.
    pub(crate) fn pixel(&self, x_mm: f64, y_mm: f64) -> (i32, i32) {
        let (a, b) = self.px(x_mm, y_mm);
        (a.round() as i32, b.round() as i32)
    }

    /// A size in pixels given for the reference width, scaled to this frame: at least one.
    pub(crate) fn size(&self, v: f64) -> i32 {
        (v * self.scale).round().max(1.0) as i32
    }
}

fn rgb(c: [u8; 3]) -> [f32; 4] {
    [
        c[0] as f32 / 255.0,
        c[1] as f32 / 255.0,
        c[2] as f32 / 255.0,
        1.0,
    ]
}

/// State colour of an element.
pub fn state_color(compactions: u32, seed: bool) -> [u8; 3] {
    match (seed, compactions) {
        (true, _) => SEED,
        (false, 0) => INTACT_COLOR,
        (false, 1) => ONCE,
        _ => TWICE,
    }
}

/// Range of the stress colour bar (MPa): 0 to the 98th percentile, so a few hot spots don't wash it out.
fn stress_range(s: &Snapshot) -> (f32, f32) {
    let mut v: Vec<f32> = s
        .stress_yy
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .collect();
    v.sort_by(f32::total_cmp);
    let hi = v.get(v.len() * 98 / 100).copied().unwrap_or(1.0).max(1e-3);
    (0.0, hi)
}

/// Renders frames of one run; keeps the time spent so the run can report it.
pub struct Frames {
    renderer: Rasteriser,
    /// Why the discs are drawn on the CPU though the style let the GPU draw them (no adapter
    /// opened), for the run to report once.
    pub fallback: Option<String>,
    layout: Layout,
    style: FrameStyle,
    /// Where `frame` writes; `None` for a still renderer ([`Frames::still`]).
    dir: Option<PathBuf>,
    movie: Option<Movie>,
    /// First-compaction steps for [`ColorBy::Order`].
    order: Option<OrderColors>,
    /// Seconds spent rendering and writing frames.
    pub seconds: f64,
    pub count: usize,
}

impl Frames {
    /// Frames of a model of `extent_mm` into `dir/frames/` and, when `movie`, `dir/band.gif`
    /// (`frames_stress/` and `band_stress.gif` when coloured by stress, `frames_order/` and
    /// `band_order.gif` by order: give those frames their first compactions, [`Frames::set_order`]).
    /// The renderer opens the default adapter (WGPU_ADAPTER_NAME's, if set).
    pub fn new(dir: &Path, extent_mm: [f64; 2], style: FrameStyle, movie: bool) -> Result<Frames> {
        Self::build(dir, extent_mm, style, movie, DiscRenderer::new)
    }

    /// [`Frames::new`] on the adapter `adapter` names, for runs without a GPU engine.
    pub fn open(
        adapter: Option<&str>,
        dir: &Path,
        extent_mm: [f64; 2],
        style: FrameStyle,
        movie: bool,
    ) -> Result<Frames> {
        Self::build(dir, extent_mm, style, movie, |w, h| {
            DiscRenderer::open(adapter, w, h)
        })
    }

    /// [`Frames::new`] rendering on an open device: the GPU engine's, so a run opens one device.
    pub fn on(
        gpu: Arc<GpuContext>,
        dir: &Path,
        extent_mm: [f64; 2],
        style: FrameStyle,
        movie: bool,
    ) -> Result<Frames> {
        Self::build(dir, extent_mm, style, movie, |w, h| {
            DiscRenderer::on(gpu, w, h)
        })
    }

    fn build(
        dir: &Path,
        extent_mm: [f64; 2],
        style: FrameStyle,
        movie: bool,
        renderer: impl FnOnce(u32, u32) -> Result<DiscRenderer>,
    ) -> Result<Frames> {
        super::fonts();
        let layout = Layout::new(style.width, extent_mm);
        let (renderer, fallback) =
            Rasteriser::choose(style.renderer, layout.width, layout.height, renderer)?;
        let (folder, gif) = Self::names(style.color_by);
        let frames = dir.join(folder);
        std::fs::create_dir_all(&frames).map_err(|source| Error::Output {
            path: frames.clone(),
            source,
        })?;
        let movie = if movie {
            Some(Movie::create(&dir.join(gif), layout.width, layout.height)?)
        } else {
            None
        };
        Ok(Frames {
            renderer,
            fallback,
            layout,
            style,
            dir: Some(dir.to_path_buf()),
            movie,
            order: None,
            seconds: 0.0,
            count: 0,
        })
    }

    /// A renderer of single pictures (no frame folder, no movie): `image`, `image_as`, the
    /// final order and analysis frames; `frame` refuses.
    pub fn still(extent_mm: [f64; 2], style: FrameStyle) -> Result<Frames> {
        super::fonts();
        let layout = Layout::new(style.width, extent_mm);
        let (renderer, fallback) = Rasteriser::choose(
            style.renderer,
            layout.width,
            layout.height,
            DiscRenderer::new,
        )?;
        Ok(Frames {
            renderer,
            fallback,
            layout,
            style,
            dir: None,
            movie: None,
            order: None,
            seconds: 0.0,
            count: 0,
        })
    }

    /// The first-compaction steps that [`ColorBy::Order`] frames colour by; during a run keep
    /// them current through [`Frames::order_mut`] and [`OrderColors::record`].
    pub fn set_order(&mut self, order: OrderColors) {
        self.order = Some(order);
    }

    pub fn order_mut(&mut self) -> Option<&mut OrderColors> {
        self.order.as_mut()
    }

    /// Width and height of the frames in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.layout.width, self.layout.height)
    }

    pub fn layout(&self) -> Layout {
        self.layout
    }

    pub fn style(&self) -> FrameStyle {
        self.style
    }

    /// What draws the discs: "gpu" or "cpu".
    pub fn renderer(&self) -> &'static str {
        self.renderer.kind()
    }

    /// Renders, writes `frames/NNNNNN.png` (NNNNNN = compressive step) and adds it to the movie.
    pub fn frame(&mut self, snap: &Snapshot) -> Result<PathBuf> {
        let start = Instant::now();
        let dir = self.dir.as_ref().ok_or_else(|| {
            Error::Picture("a still renderer (Frames::still) writes no frame series".into())
        })?;
        let rgb = self.image(snap)?;
        let path = dir
            .join(Self::names(self.style.color_by).0)
            .join(format!("{:06}.png", snap.compressive_step));
        write_png(
            &path,
            self.layout.width,
            self.layout.height,
            &rgb,
            png::Compression::Fast,
        )?;
        if let Some(m) = &mut self.movie {
            m.add(&rgb)?;
        }
        self.seconds += start.elapsed().as_secs_f64();
        self.count += 1;
        Ok(path)
    }

    /// Frame folder and movie file for a colouring.
    pub fn names(color_by: ColorBy) -> (&'static str, &'static str) {
        match color_by {
            ColorBy::State => ("frames", "band.gif"),
            ColorBy::Stress => ("frames_stress", "band_stress.gif"),
            ColorBy::Order => ("frames_order", "band_order.gif"),
        }
    }

    pub fn finish(self) -> Result<f64> {
        let start = Instant::now();
        if let Some(m) = self.movie {
            m.finish()?;
        }
        Ok(self.seconds + start.elapsed().as_secs_f64())
    }

    /// The frame as tightly packed RGB rows.
    pub fn image(&self, snap: &Snapshot) -> Result<Vec<u8>> {
        self.image_as(snap, self.style.color_by, self.order.as_ref())
    }

    /// The frame in another colouring than the style's (same size and bonds); `order` is
    /// needed for [`ColorBy::Order`] (`None` there is refused).
    pub fn image_as(
        &self,
        snap: &Snapshot,
        color_by: ColorBy,
        order: Option<&OrderColors>,
    ) -> Result<Vec<u8>> {
        self.image_with(snap, color_by, order, self.style.bonds)
    }

    pub(crate) fn image_with(
        &self,
        snap: &Snapshot,
        color_by: ColorBy,
        order: Option<&OrderColors>,
        bonds: bool,
    ) -> Result<Vec<u8>> {
        let l = self.layout;
        let range = stress_range(snap);
        if color_by == ColorBy::Order && order.is_none() {
            return Err(Error::Picture(
                "frames coloured by order need each element's first-compaction step \
                 (Frames::set_order), and none were given"
                    .into(),
            ));
        }
        let discs: Vec<Disc> = (0..snap.x.len())
            .map(|i| {
                let (px, py) = l.px(snap.x[i] as f64, snap.y[i] as f64);
                let color = match color_by {
                    ColorBy::Order => {
                        rgb(order.map_or(ORDER_INTACT, |o| o.color(i, snap.compressive_step)))
                    }
                    ColorBy::State => rgb(state_color(snap.compactions[i], snap.seed[i])),
                    ColorBy::Stress => {
                        let c = ViridisRGB.get_color_normalized(
                            snap.stress_yy[i].clamp(range.0, range.1),
                            range.0,
                            range.1,
                        );
                        rgb([c.0, c.1, c.2])
                    }
                };
                Disc {
                    center: [px as f32, py as f32],
                    radius: (snap.r[i] as f64 * l.px_per_mm) as f32,
                    color,
                }
            })
            .collect();
        let rgba = self.renderer.render(&discs)?;
        let mut rgb: Vec<u8> = rgba.chunks(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
        let order_range = order.map_or((1, 1), |o| (o.lo, o.hi));
        self.overlay(&mut rgb, snap, color_by, bonds, range, order_range)
            .map_err(|e| Error::Picture(format!("drawing the frame overlay: {e}")))?;
        Ok(rgb)
    }

    fn overlay(
        &self,
        rgb: &mut [u8],
        s: &Snapshot,
        color_by: ColorBy,
        bonds: bool,
        range: (f32, f32),
        order_range: (u64, u64),
    ) -> Drawn {
        let l = &self.layout;
        let root = BitMapBackend::with_buffer(rgb, (l.width, l.height)).into_drawing_area();
        draw_walls(&root, l, s.walls_mm)?;
        if bonds {
            draw_broken_bonds(&root, l, s)?;
        }
        draw_title(&root, l, s)?;
        // Every size is for a 1600-px frame, scaled to this one.
        let text = TextStyle::from(("sans-serif", l.size(24.0) as u32).into_font()).color(&BLACK);
        let y0 = (l.height as f64 - l.bottom()) as i32 + l.size(45.0);
        match color_by {
            ColorBy::State => state_legend(&root, l, &text, y0)?,
            ColorBy::Stress => {
                let top = s
                    .stress_yy
                    .iter()
                    .copied()
                    .filter(|x| x.is_finite())
                    .fold(f32::NEG_INFINITY, f32::max);
                stress_legend(&root, l, &text, y0, range, top)?
            }
            ColorBy::Order => {
                order_legend(&root, l, &text, y0, order_range)?;
                ring_seeds(&root, l, s)?;
            }
        }
        scale_bar(&root, l, &text, y0)?;
        root.present()?;
        Ok(())
    }
}

type Drawn = std::result::Result<(), Box<dyn std::error::Error>>;

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

fn draw_walls(root: &Area, l: &Layout, [wl, wr, wb, wt]: [f64; 4]) -> Drawn {
    let wall = ShapeStyle::from(&RGBColor(60, 60, 60)).stroke_width(l.size(3.0) as u32);
    for pts in [
        [(wl, wb), (wl, wt)],
        [(wr, wb), (wr, wt)],
        [(wl, wb), (wr, wb)],
        [(wl, wt), (wr, wt)],
    ] {
        root.draw(&PathElement::new(
            pts.map(|(x, y)| l.pixel(x, y)).to_vec(),
            wall,
        ))?;
    }
    Ok(())
}

fn draw_broken_bonds(root: &Area, l: &Layout, s: &Snapshot) -> Drawn {
    let bond = ShapeStyle::from(&BLACK).stroke_width(l.size(2.0) as u32);
    for &[i, j] in &s.broken {
        let (i, j) = (i as usize, j as usize);
        // A short segment across the gap: the middle third of the centre line.
        let (xi, yi, xj, yj) = (s.x[i] as f64, s.y[i] as f64, s.x[j] as f64, s.y[j] as f64);
        let a = (xi + (xj - xi) / 3.0, yi + (yj - yi) / 3.0);
        let b = (xi + 2.0 * (xj - xi) / 3.0, yi + 2.0 * (yj - yi) / 3.0);
        root.draw(&PathElement::new(
            vec![l.pixel(a.0, a.1), l.pixel(b.0, b.1)],
            bond,
        ))?;
    }
    Ok(())
}

fn draw_title(root: &Area, l: &Layout, s: &Snapshot) -> Drawn {
    let title = TextStyle::from(("sans-serif", l.size(30.0) as u32).into_font()).color(&BLACK);
    root.draw_text(
        &format!(
            "{}   k = {}   σyy = {:.2} MPa   εyy = {:.3} %   compressive step {}",
            s.scene,
            s.k,
            s.sigma_yy * 1e-6,
            s.eps_yy * 100.0,
            s.compressive_step
        ),
        &title,
        (l.size(MARGIN), l.size(20.0)),
    )?;
    Ok(())
}

fn state_legend(root: &Area, l: &Layout, text: &TextStyle, y0: i32) -> Drawn {
    let mut x = l.size(MARGIN);
    let r = l.size(12.0);
    for (c, label) in [
        (INTACT_COLOR, "intact"),
        (ONCE, "compacted once"),
        (TWICE, "compacted twice"),
        (SEED, "seed"),
    ] {
        let fill = ShapeStyle::from(&RGBColor(c[0], c[1], c[2])).filled();
        root.draw(&Circle::new((x + r, y0 + r), r as u32, fill))?;
        root.draw(&Circle::new(
            (x + r, y0 + r),
            r as u32,
            ShapeStyle::from(&RGBColor(60, 60, 60)).stroke_width(1),
        ))?;
        root.draw_text(label, text, (x + l.size(32.0), y0))?;
        x += l.size(60.0) + l.size(14.0) * label.len() as i32;
    }
    Ok(())
}

/// The stress colour bar over `range`; where the largest element σyy (`top`) lies above it
/// (the bar ends at the 98th percentile), a triangle in the bar's top colour past its end says
/// that those elements are clipped to it, labelled with the largest value.
fn stress_legend(
    root: &Area,
    l: &Layout,
    text: &TextStyle,
    y0: i32,
    range: (f32, f32),
    top: f32,
) -> Drawn {
    let (x0, w, h) = (l.size(MARGIN), l.size(400.0), l.size(24.0));
    for i in 0..w {
        let v = range.0 + (range.1 - range.0) * i as f32 / w as f32;
        let c = ViridisRGB.get_color_normalized(v, range.0, range.1);
        root.draw(&Rectangle::new(
            [(x0 + i, y0), (x0 + i + 1, y0 + h)],
            c.filled(),
        ))?;
    }
    root.draw_text(&format!("{:.0}", range.0), text, (x0, y0 + l.size(28.0)))?;
    let clipped = top > range.1;
    let hi_label = if clipped {
        format!("{:.0}", range.1)
    } else {
        format!("{:.0} MPa", range.1)
    };
    let (hw, _) = root.estimate_text_size(&hi_label, text)?;
    root.draw_text(&hi_label, text, (x0 + w - hw as i32, y0 + l.size(28.0)))?;
    let mut label_x = x0 + w + l.size(20.0);
    if clipped {
        let c = ViridisRGB.get_color_normalized(range.1, range.0, range.1);
        let tip = x0 + w + l.size(22.0);
        root.draw(&Polygon::new(
            vec![(x0 + w, y0), (tip, y0 + h / 2), (x0 + w, y0 + h)],
            c.filled(),
        ))?;
        root.draw_text(
            &format!("MPa; above: up to {top:.1}, clipped"),
            text,
            (tip + l.size(8.0), y0 + l.size(28.0)),
        )?;
        label_x = tip + l.size(20.0);
    }
    root.draw_text("element σyy (Love–Weber)", text, (label_x, y0))?;
    Ok(())
}

/// The order colour bar from `lo` to `hi`, then the marks of an intact element and a seed.
fn order_legend(root: &Area, l: &Layout, text: &TextStyle, y0: i32, (lo, hi): (u64, u64)) -> Drawn {
    let sz = |v: f64| l.size(v);
    let (x0, w) = (sz(MARGIN), sz(400.0));
    for i in 0..w {
        let cs = lo as f64 + (hi.saturating_sub(lo)) as f64 * i as f64 / w as f64;
        let c = super::order::order_color(cs.round() as u64, lo, hi);
        root.draw(&Rectangle::new(
            [(x0 + i, y0), (x0 + i + 1, y0 + sz(24.0))],
            RGBColor(c[0], c[1], c[2]).filled(),
        ))?;
    }
    root.draw_text(&format!("{lo}"), text, (x0, y0 + sz(28.0)))?;
    let hi_label = format!("{hi}");
    let (hw, _) = root.estimate_text_size(&hi_label, text)?;
    root.draw_text(&hi_label, text, (x0 + w - hw as i32, y0 + sz(28.0)))?;
    // Three ticks between, so that a step can be read off the bar, not only its ends.
    if hi > lo + 3 {
        for f in [0.25, 0.5, 0.75] {
            let x = x0 + (w as f64 * f).round() as i32;
            let step = lo as f64 + (hi - lo) as f64 * f;
            root.draw(&PathElement::new(
                vec![(x, y0 + sz(18.0)), (x, y0 + sz(24.0))],
                BLACK.stroke_width(1),
            ))?;
            let label = format!("{:.0}", step);
            let (tw, _) = root.estimate_text_size(&label, text)?;
            root.draw_text(&label, text, (x - tw as i32 / 2, y0 + sz(28.0)))?;
        }
    }
    let label = "compressive step of first compaction";
    root.draw_text(label, text, (x0 + w + sz(20.0), y0))?;
    let (lw, _) = root.estimate_text_size(label, text)?;
    let mut x = x0 + w + sz(20.0) + lw as i32 + sz(40.0);
    let r = sz(12.0);
    let grey = ORDER_INTACT;
    root.draw(&Circle::new(
        (x + r, y0 + r),
        r as u32,
        RGBColor(grey[0], grey[1], grey[2]).filled(),
    ))?;
    root.draw(&Circle::new(
        (x + r, y0 + r),
        r as u32,
        ShapeStyle::from(&RGBColor(60, 60, 60)).stroke_width(1),
    ))?;
    root.draw_text("intact", text, (x + sz(32.0), y0))?;
    x += sz(60.0) + sz(14.0) * 6;
    root.draw(&Circle::new(
        (x + r, y0 + r),
        r as u32,
        ShapeStyle::from(&RGBColor(SEED[0], SEED[1], SEED[2])).stroke_width(sz(4.0) as u32),
    ))?;
    root.draw_text("seed", text, (x + sz(32.0), y0))?;
    Ok(())
}

/// Seeds in the order colouring: a ring inside the disc's edge, the order colour left in its
/// middle.
fn ring_seeds(root: &Area, l: &Layout, s: &Snapshot) -> Drawn {
    let ring =
        ShapeStyle::from(&RGBColor(SEED[0], SEED[1], SEED[2])).stroke_width(l.size(4.0) as u32);
    for i in (0..s.x.len()).filter(|&i| s.seed[i]) {
        let rpx = s.r[i] as f64 * l.px_per_mm - l.size(4.0) as f64;
        root.draw(&Circle::new(
            l.pixel(s.x[i] as f64, s.y[i] as f64),
            rpx.max(1.0).round() as u32,
            ring,
        ))?;
    }
    Ok(())
}

/// A 5 mm bar at the right of the legend band.
fn scale_bar(root: &Area, l: &Layout, text: &TextStyle, y0: i32) -> Drawn {
    let bar = (5.0 * l.px_per_mm).round() as i32;
    let xe = l.width as i32 - l.size(MARGIN);
    root.draw(&Rectangle::new(
        [(xe - bar, y0 + l.size(8.0)), (xe, y0 + l.size(16.0))],
        BLACK.filled(),
    ))?;
    root.draw_text(
        "5 mm",
        text,
        (xe - bar / 2 - l.size(25.0), y0 + l.size(22.0)),
    )?;
    Ok(())
}

/// Writes RGB rows as a PNG; frames use `Compression::Fast` (~15 ms a frame instead of ~500 ms),
/// single plots the default for files half the size.
pub fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    rgb: &[u8],
    compression: png::Compression,
) -> Result<()> {
    let out = |source| Error::Output {
        path: path.to_path_buf(),
        source,
    };
    // Encoded in memory, then written through a temporary and a rename like every output, so
    // a frame is whole or absent (a reader, a killed run, a full disk).
    let mut bytes = Vec::with_capacity(rgb.len() / 2);
    {
        let mut enc = png::Encoder::new(&mut bytes, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(compression);
        let to_io = |e: png::EncodingError| out(std::io::Error::other(e.to_string()));
        let mut w = enc.write_header().map_err(to_io)?;
        w.write_image_data(rgb).map_err(to_io)?;
    }
    crate::base::files::write_bytes(path, &bytes)
}
