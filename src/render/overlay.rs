//! What the band analysis measured, drawn over a frame: `final_analysis.png` of a run.
//!
//! * limbs ([`crate::band::limbs`]): black lines with a white halo from end to end, each
//!   labelled with its γ (angle to σ1) beside its middle;
//! * arms ([`crate::band::arms`], the set of the first 48 non-seed compactions, quadrants
//!   of three points or more, the ones the arm γ averages): purple arrows from the seed centre
//!   along each quadrant's principal direction, 8 mm long (shortened to stay 0.5 mm inside the
//!   walls), γ at the tip;
//! * turns between limbs: a green ring, or a filled green diamond for a turn at a wall.
//!
//! The base picture is the state colouring without the broken bonds (their short black
//! segments would compete with the limbs); a strip below the frame's legend explains the
//! marks and gives the limbs' and arms' mean γ.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::frame::{write_png, ColorBy, FrameStyle, Frames, Layout};
use crate::band::limbs::{Limb, Turn};
use crate::band::run_band::BandReport;
use crate::base::error::{Error, Result};
use crate::model::setup::Setup;
use crate::model::snapshot::Snapshot;

/// File name of the final analysis frame in a run folder.
pub const FINAL_ANALYSIS: &str = "final_analysis.png";

pub const LIMB: RGBColor = RGBColor(0, 0, 0);
pub const ARM: RGBColor = RGBColor(150, 0, 170);
pub const TURN: RGBColor = RGBColor(0, 125, 60);
const HALO: RGBColor = RGBColor(255, 255, 255);

/// Arm arrows' length (mm) before clipping at the walls.
pub const ARM_MM: f64 = 8.0;

/// Height of the legend strip added below the frame, at the reference width of 1600 px.
const STRIP: f64 = 60.0;

type Draw = std::result::Result<(), Box<dyn std::error::Error>>;

fn drawing(e: Box<dyn std::error::Error>) -> Error {
    Error::Picture(format!("drawing the analysis overlay: {e}"))
}

/// One arm arrow: from the seed centre to the tip (mm), with its γ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arrow {
    pub from: [f64; 2],
    pub to: [f64; 2],
    pub gamma_deg: f64,
}

/// The arm arrows of a band report: quadrants of the first-48 set with three points or more,
/// each pointing into its quadrant, clipped 0.5 mm inside `walls_mm` (left, right, bottom, top).
pub fn arm_arrows(band: &BandReport, walls_mm: [f64; 4]) -> Vec<Arrow> {
    let set = &band.arms.first_48;
    let c = band.arms.centre_mm;
    let [wl, wr, wb, wt] = walls_mm;
    let mut out = Vec::new();
    for (q, diag) in [
        (&set.upper_left, [-1.0, 1.0]),
        (&set.upper_right, [1.0, 1.0]),
        (&set.lower_left, [-1.0, -1.0]),
        (&set.lower_right, [1.0, -1.0]),
    ] {
        let (Some(slope), Some(gamma)) = (q.slope_deg, q.gamma_deg) else {
            continue;
        };
        if q.count < 3 {
            continue;
        }
        let s = slope.to_radians();
        let mut u = [s.cos(), s.sin()];
        if u[0] * diag[0] + u[1] * diag[1] < 0.0 {
            u = [-u[0], -u[1]];
        }
        let mut len = ARM_MM;
        let inset = 0.5;
        for (comp, lo, hi, at) in [(u[0], wl, wr, c[0]), (u[1], wb, wt, c[1])] {
            if comp > 1e-9 {
                len = len.min((hi - inset - at) / comp);
            } else if comp < -1e-9 {
                len = len.min((lo + inset - at) / comp);
            }
        }
        let len = len.max(0.0);
        out.push(Arrow {
            from: c,
            to: [c[0] + u[0] * len, c[1] + u[1] * len],
            gamma_deg: gamma,
        });
    }
    out
}

/// Draws the limbs, arm arrows and turns of `band` over an RGB image `width × height` whose
/// top `layout.height` rows are a frame of `layout` (rows below it are left as they are).
pub fn analysis(
    rgb: &mut [u8],
    height: u32,
    layout: &Layout,
    band: &BandReport,
    walls_mm: [f64; 4],
) -> Result<()> {
    super::fonts();
    draw_analysis(rgb, height, layout, band, walls_mm).map_err(drawing)
}

fn draw_analysis(
    rgb: &mut [u8],
    height: u32,
    l: &Layout,
    band: &BandReport,
    walls_mm: [f64; 4],
) -> Draw {
    let root = BitMapBackend::with_buffer(rgb, (l.width, height)).into_drawing_area();
    let text = TextStyle::from(("sans-serif", l.size(24.0) as u32).into_font()).color(&BLACK);
    // Lines first, then the marks and labels over them.
    for limb in &band.limbs.limbs {
        halo_line(
            &root,
            l,
            l.pixel(limb.start[0], limb.start[1]),
            l.pixel(limb.end[0], limb.end[1]),
            LIMB,
            l.size(4.0),
        )?;
    }
    let arrows = arm_arrows(band, walls_mm);
    for a in &arrows {
        draw_arrow(&root, l, a)?;
    }
    for t in &band.limbs.turns {
        draw_turn(&root, l, t)?;
    }
    let mut labels = Labels {
        root: &root,
        l,
        height,
        text: &text,
        boxes: Vec::new(),
    };
    // The arms' labels beyond their tips, the limbs' beside their middles.
    for a in &arrows {
        labels.put(
            &[arm_label_at(l, a)],
            &format!("γ {:.0}°", a.gamma_deg),
            ARM,
        )?;
    }
    for limb in &band.limbs.limbs {
        labels.put(
            &limb_label_spots(l, limb),
            &format!("γ {:.0}°", limb.gamma_deg),
            LIMB,
        )?;
    }
    root.present()?;
    Ok(())
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// A line of `color` over a wider white one, so that it reads over any disc colour.
fn halo_line(
    root: &Area,
    l: &Layout,
    a: (i32, i32),
    b: (i32, i32),
    color: RGBColor,
    width: i32,
) -> Draw {
    root.draw(&PathElement::new(
        vec![a, b],
        ShapeStyle::from(&HALO).stroke_width((width + l.size(4.0)) as u32),
    ))?;
    root.draw(&PathElement::new(
        vec![a, b],
        ShapeStyle::from(&color).stroke_width(width as u32),
    ))?;
    Ok(())
}

fn draw_arrow(root: &Area, l: &Layout, a: &Arrow) -> Draw {
    let (p0, p1) = (l.pixel(a.from[0], a.from[1]), l.pixel(a.to[0], a.to[1]));
    halo_line(root, l, p0, p1, ARM, l.size(4.0))?;
    let (dx, dy) = ((p1.0 - p0.0) as f64, (p1.1 - p0.1) as f64);
    let n = (dx * dx + dy * dy).sqrt().max(1e-9);
    let (ux, uy) = (dx / n, dy / n);
    let head = l.size(20.0) as f64;
    let wing = |sign: f64| {
        let (c, s) = (25f64.to_radians().cos(), sign * 25f64.to_radians().sin());
        let (bx, by) = (-ux * c + uy * s, -uy * c - ux * s);
        (
            p1.0 + (bx * head).round() as i32,
            p1.1 + (by * head).round() as i32,
        )
    };
    root.draw(&Polygon::new(vec![p1, wing(1.0), wing(-1.0)], ARM.filled()))?;
    Ok(())
}

/// A green ring, or a filled diamond for a turn at a wall.
fn draw_turn(root: &Area, l: &Layout, t: &Turn) -> Draw {
    let c = l.pixel(t.at[0], t.at[1]);
    let r = l.size(11.0);
    if t.at_wall {
        let diamond = |r: i32| {
            vec![
                (c.0, c.1 - r),
                (c.0 + r, c.1),
                (c.0, c.1 + r),
                (c.0 - r, c.1),
            ]
        };
        root.draw(&Polygon::new(diamond(r + l.size(3.0)), HALO.filled()))?;
        root.draw(&Polygon::new(diamond(r), TURN.filled()))?;
    } else {
        root.draw(&Circle::new(
            c,
            (r + l.size(2.0)) as u32,
            HALO.stroke_width(l.size(7.0) as u32),
        ))?;
        root.draw(&Circle::new(
            c,
            r as u32,
            TURN.stroke_width(l.size(3.0) as u32),
        ))?;
    }
    Ok(())
}

/// Where an arm's label goes: beyond its tip, along it.
fn arm_label_at(l: &Layout, a: &Arrow) -> (i32, i32) {
    let (p0, p1) = (l.pixel(a.from[0], a.from[1]), l.pixel(a.to[0], a.to[1]));
    let (dx, dy) = ((p1.0 - p0.0) as f64, (p1.1 - p0.1) as f64);
    let n = (dx * dx + dy * dy).sqrt().max(1e-9);
    let off = l.size(34.0) as f64;
    (
        p1.0 + (dx / n * off).round() as i32,
        p1.1 + (dy / n * off).round() as i32,
    )
}

/// Where a limb's label may go, best first: beside its middle, off the line, upwards on the
/// picture, else below it, else a third of the way along.
fn limb_label_spots(l: &Layout, limb: &Limb) -> Vec<(i32, i32)> {
    let (a, b) = (
        l.pixel(limb.start[0], limb.start[1]),
        l.pixel(limb.end[0], limb.end[1]),
    );
    let (dx, dy) = ((b.0 - a.0) as f64, (b.1 - a.1) as f64);
    let n = (dx * dx + dy * dy).sqrt().max(1e-9);
    let (mut nx, mut ny) = (-dy / n, dx / n);
    if ny > 0.0 {
        (nx, ny) = (-nx, -ny);
    }
    let off = l.size(26.0) as f64;
    let mut spots = Vec::new();
    for t in [0.5, 0.3, 0.7] {
        for side in [1.0, -1.0] {
            spots.push((
                (a.0 as f64 + t * dx + side * nx * off).round() as i32,
                (a.1 as f64 + t * dy + side * ny * off).round() as i32,
            ));
        }
    }
    spots
}

/// The labels drawn so far, so that a new one avoids them.
struct Labels<'a, 'b> {
    root: &'a Area<'b>,
    l: &'a Layout,
    height: u32,
    text: &'a TextStyle<'a>,
    boxes: Vec<[i32; 4]>,
}

impl Labels<'_, '_> {
    /// A label at the first of `spots` where its box overlaps no label drawn before (the
    /// first spot when every one does), on a translucent white box.
    fn put(&mut self, spots: &[(i32, i32)], s: &str, color: RGBColor) -> Draw {
        let (root, l, height) = (self.root, self.l, self.height);
        let style = self.text.color(&color);
        let (w, h) = root.estimate_text_size(s, &style)?;
        let (w, h) = (w as i32, h as i32);
        let pad = l.size(3.0);
        let place = |at: (i32, i32)| {
            let x = (at.0 - w / 2).clamp(pad, (l.width as i32 - w - pad).max(pad));
            let y = (at.1 - h / 2).clamp(pad, (height as i32 - h - pad).max(pad));
            [x - pad, y - pad, x + w + pad, y + h + pad]
        };
        let free = |b: &[i32; 4]| {
            self.boxes
                .iter()
                .all(|o| b[2] <= o[0] || o[2] <= b[0] || b[3] <= o[1] || o[3] <= b[1])
        };
        let b = spots
            .iter()
            .map(|&at| place(at))
            .find(|b| free(b))
            .unwrap_or_else(|| place(spots[0]));
        root.draw(&Rectangle::new(
            [(b[0], b[1]), (b[2], b[3])],
            HALO.mix(0.85).filled(),
        ))?;
        root.draw_text(s, &style, (b[0] + pad, b[1] + pad))?;
        self.boxes.push(b);
        Ok(())
    }
}

/// The final analysis frame: `snap` in the state colouring without broken bonds, the analysis
/// over it and a legend strip below; returns width, height and RGB rows.
pub fn analysis_image(
    frames: &Frames,
    snap: &Snapshot,
    band: &BandReport,
) -> Result<(u32, u32, Vec<u8>)> {
    let base = frames.image_with(snap, ColorBy::State, None, false)?;
    let l = frames.layout();
    let strip = (STRIP * l.scale).round() as u32;
    let height = l.height + strip;
    let mut rgb = base;
    rgb.resize((l.width * height * 3) as usize, 255);
    analysis(&mut rgb, height, &l, band, snap.walls_mm)?;
    legend(&mut rgb, height, &l, band).map_err(drawing)?;
    Ok((l.width, height, rgb))
}

fn legend(rgb: &mut [u8], height: u32, l: &Layout, band: &BandReport) -> Draw {
    let root = BitMapBackend::with_buffer(rgb, (l.width, height)).into_drawing_area();
    let sz = |v: f64| (v * l.scale).round().max(1.0) as i32;
    let text = TextStyle::from(("sans-serif", sz(24.0) as u32).into_font()).color(&BLACK);
    let y = l.height as i32 + sz(10.0);
    let mid = y + sz(12.0);
    let mut x = sz(40.0);
    let gap = sz(36.0);
    let item = |x: &mut i32, s: &str| -> Draw {
        root.draw_text(s, &text, (*x, y))?;
        let (w, _) = root.estimate_text_size(s, &text)?;
        *x += w as i32 + gap;
        Ok(())
    };
    root.draw(&PathElement::new(
        vec![(x, mid), (x + sz(40.0), mid)],
        LIMB.stroke_width(sz(4.0) as u32),
    ))?;
    x += sz(50.0);
    item(&mut x, "limb")?;
    root.draw(&PathElement::new(
        vec![(x, mid), (x + sz(30.0), mid)],
        ARM.stroke_width(sz(4.0) as u32),
    ))?;
    let tip = x + sz(44.0);
    root.draw(&Polygon::new(
        vec![
            (tip, mid),
            (tip - sz(16.0), mid - sz(8.0)),
            (tip - sz(16.0), mid + sz(8.0)),
        ],
        ARM.filled(),
    ))?;
    x += sz(54.0);
    item(&mut x, "arm (first 48 compactions)")?;
    let r = sz(11.0);
    root.draw(&Circle::new(
        (x + r, mid),
        r as u32,
        TURN.stroke_width(sz(3.0) as u32),
    ))?;
    x += 2 * r + sz(10.0);
    item(&mut x, "turn")?;
    root.draw(&Polygon::new(
        vec![
            (x + r, mid - r),
            (x + 2 * r, mid),
            (x + r, mid + r),
            (x, mid),
        ],
        TURN.filled(),
    ))?;
    x += 2 * r + sz(10.0);
    item(&mut x, "turn at a wall")?;
    let deg = |g: Option<f64>| g.map_or("—".to_string(), |g| format!("{g:.0}°"));
    let summary = format!(
        "γ to σ1: limbs {} ({} limbs, {} turns at a wall), arms {}",
        deg(band.limbs.mean_gamma_deg),
        band.limbs.limbs.len(),
        band.limbs.turns.iter().filter(|t| t.at_wall).count(),
        deg(band.arms.first_48.arm_gamma_deg),
    );
    let (w, _) = root.estimate_text_size(&summary, &text)?;
    let xs = (l.width as i32 - sz(40.0) - w as i32).max(x);
    root.draw_text(&summary, &text, (xs, y))?;
    root.present()?;
    Ok(())
}

/// Writes `out_dir/final_analysis.png` (see the module's description) at `style.width`.
/// Opens its own renderer; [`final_analysis_png_with`] reuses a run's.
pub fn final_analysis_png(
    out_dir: &Path,
    setup: &Setup,
    snap: &Snapshot,
    band: &BandReport,
    style: FrameStyle,
) -> Result<PathBuf> {
    debug_assert_eq!(
        snap.x.len(),
        setup.lattice.len(),
        "a snapshot of this setup"
    );
    let frames = Frames::still(snap.extent_mm, style)?;
    final_analysis_png_with(&frames, out_dir, snap, band)
}

/// [`final_analysis_png`] with the renderer of a run's frames.
pub fn final_analysis_png_with(
    frames: &Frames,
    out_dir: &Path,
    snap: &Snapshot,
    band: &BandReport,
) -> Result<PathBuf> {
    let (w, h, rgb) = analysis_image(frames, snap, band)?;
    let path = out_dir.join(FINAL_ANALYSIS);
    write_png(&path, w, h, &rgb, png::Compression::Fast)?;
    Ok(path)
}
